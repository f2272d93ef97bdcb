//! Scenario -> compiled model: M, K, C, external load and mesh descriptors (MODEL.md sections 1-3).

use super::mesh::{MeshModel, RunoutTerm};
use super::topology::{self, Topology};
use super::{DOFS_PER_GEAR, GearInfo, Model, Structure};
use crate::scenario::{LoadedScenario, RotationSense, Scenario};

const X: usize = 0;
const Y: usize = 1;
const Z: usize = 2;
const THETA: usize = 3;

/// Build the immutable model. The scenario must have passed validation.
pub fn compile(loaded: &LoadedScenario) -> anyhow::Result<Model> {
    let sc = &loaded.scenario;
    let topo = topology::analyze(sc).map_err(|e| anyhow::anyhow!("{}: {}", e.path, e.message))?;
    let n_gears = sc.gears.len();
    let n_dof = n_gears * DOFS_PER_GEAR;

    let mut mass = vec![0.0; n_dof];
    for (g, gear) in sc.gears.values().enumerate() {
        for d in [X, Y, Z] {
            mass[Model::dof(g, d)] = gear.mass_kg;
        }
        mass[Model::dof(g, THETA)] = gear.polar_inertia_kgm2;
    }
    let inv_mass = mass.iter().map(|m| 1.0 / m).collect();

    let gears = gear_infos(sc, &topo);
    let structure = structure(sc, n_dof);
    let meshes = mesh_models(sc, &topo, &gears);

    let output_torque = sc
        .operating
        .output_torque_Nm
        .unwrap_or(topo.balanced_output_torque_nm);
    let mut f_ext = vec![0.0; n_dof];
    f_ext[Model::dof(topo.input, THETA)] += sc.operating.input_torque_Nm;
    f_ext[Model::dof(topo.output, THETA)] -= output_torque;

    let mut rigid_mode = vec![0.0; n_dof];
    for g in 0..n_gears {
        rigid_mode[Model::dof(g, THETA)] = topo.rigid_rotation[g];
    }
    let norm = rigid_mode.iter().map(|r| r * r).sum::<f64>().sqrt();
    rigid_mode.iter_mut().for_each(|r| *r /= norm);

    Ok(Model {
        scenario: sc.clone(),
        resolved_toml: loaded.resolved_toml.clone(),
        gears,
        meshes,
        n_dof,
        mass,
        inv_mass,
        structure,
        f_ext,
        rigid_mode,
        reference_mesh: topo.reference_mesh,
        input_gear: topo.input,
        output_gear: topo.output,
        reference_period_s: topo.mesh_period_s[topo.reference_mesh],
        output_torque_nm: output_torque,
        settings: sc.solver.clone(),
    })
}

fn gear_infos(sc: &Scenario, topo: &Topology) -> Vec<GearInfo> {
    sc.gears
        .iter()
        .enumerate()
        .map(|(g, (id, gear))| GearInfo {
            id: id.clone(),
            pitch_radius_m: gear.teeth as f64 * gear.module_m / 2.0,
            base_radius_m: gear.base_radius_m,
            center_m: gear.center_m,
            teeth: gear.teeth,
            speed_rad_s: topo.speed_rad_s[g],
            sense: match gear.rotation {
                RotationSense::Ccw => 1.0,
                RotationSense::Cw => -1.0,
            },
        })
        .collect()
}

/// Supports (to ground) and shafts (k [[1,-1],[-1,1]] per direction), stiffness and damping.
fn structure(sc: &Scenario, n_dof: usize) -> Structure {
    let mut k = vec![vec![0.0; n_dof]; n_dof];
    let mut c = vec![vec![0.0; n_dof]; n_dof];
    for (g, gear) in sc.gears.values().enumerate() {
        let s = &gear.support;
        for (d, kv, cv) in [
            (X, s.kx_N_m, s.cx_Ns_m),
            (Y, s.ky_N_m, s.cy_Ns_m),
            (Z, s.kz_N_m, s.cz_Ns_m),
        ] {
            let i = Model::dof(g, d);
            k[i][i] += kv;
            c[i][i] += cv;
        }
    }
    let gear_index = |id: &str| sc.gears.get_index_of(id).expect("validated gear id");
    for shaft in sc.shafts.values() {
        let (a, b) = (gear_index(&shaft.gears[0]), gear_index(&shaft.gears[1]));
        let elements = [
            (X, shaft.kb_N_m, shaft.cb_Ns_m),
            (Y, shaft.kb_N_m, shaft.cb_Ns_m),
            (Z, shaft.kte_N_m, shaft.cte_Ns_m),
            // The torsional damper is c_t (the paper's eq. 3 writes c_te; correction 2).
            (THETA, shaft.kt_Nm_rad, shaft.ct_Nms_rad),
        ];
        for (d, kv, cv) in elements {
            let (i, j) = (Model::dof(a, d), Model::dof(b, d));
            for (r, col, sign) in [(i, i, 1.0), (j, j, 1.0), (i, j, -1.0), (j, i, -1.0)] {
                k[r][col] += sign * kv;
                c[r][col] += sign * cv;
            }
        }
    }
    let mut st = Structure {
        diag_k: (0..n_dof).map(|i| k[i][i]).collect(),
        diag_c: (0..n_dof).map(|i| c[i][i]).collect(),
        pairs: Vec::new(),
    };
    for i in 0..n_dof {
        for j in i + 1..n_dof {
            debug_assert!(
                k[i][j] == k[j][i] && c[i][j] == c[j][i],
                "K and C are symmetric"
            );
            if k[i][j] != 0.0 || c[i][j] != 0.0 {
                st.pairs.push((i, j, k[i][j], c[i][j]));
            }
        }
    }
    st
}

fn mesh_models(sc: &Scenario, topo: &Topology, gears: &[GearInfo]) -> Vec<MeshModel> {
    sc.meshes
        .iter()
        .enumerate()
        .map(|(s, (id, m))| {
            let (i, j) = topo.mesh_gears[s];
            let psi = m.line_of_action_rad;
            let (sin, cos) = psi.sin_cos();
            // G_s from d lambda / d q (eq. 2 with base radii; MODEL.md section 2).
            let dofs = [
                Model::dof(i, X),
                Model::dof(i, Y),
                Model::dof(i, THETA),
                Model::dof(j, X),
                Model::dof(j, Y),
                Model::dof(j, THETA),
            ];
            let coef = [
                cos,
                sin,
                gears[i].base_radius_m,
                -cos,
                -sin,
                -gears[j].base_radius_m,
            ];
            let xi = m.modification.xi.unwrap_or(m.contact_ratio - 1.0);
            let start = 2.0 - m.contact_ratio;
            let mut breakpoints = vec![0.0, start];
            // The end of the ramp is a kink of g, a breakpoint only where there is a ramp.
            if m.modification.rho_um > 0.0 && start + xi < 1.0 {
                breakpoints.push(start + xi);
            }
            let runout_term = |g: usize, sign: f64| {
                let gear = &sc.gears[g];
                RunoutTerm {
                    signed_amplitude_m: sign * gear.runout_m,
                    omega_rad_s: gears[g].sense * gears[g].speed_rad_s,
                    phase_rad: gear.runout_phase_rad - psi,
                }
            };
            MeshModel {
                id: id.clone(),
                stage: topo.stage[s],
                driver: i,
                driven: j,
                dofs,
                coef,
                period_s: topo.mesh_period_s[s],
                phase: m.phase,
                contact_ratio: m.contact_ratio,
                k_single_n_m: m.k_single_N_m,
                k_double_n_m: m.k_double_N_m,
                damping_ns_m: m.damping_Ns_m,
                half_backlash_m: m.half_backlash_m,
                te_amplitude_m: m.te_amplitude_m,
                te_phase_rad: m.te_phase_rad,
                rho_m: m.modification.rho_um * 1e-6,
                xi,
                shape: m.modification.shape,
                static_force_n: topo.static_force_n[s],
                runout: [runout_term(i, 1.0), runout_term(j, -1.0)],
                breakpoints,
            }
        })
        .collect()
}
