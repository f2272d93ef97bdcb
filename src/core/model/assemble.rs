//! Valid scenario -> compiled model: M, K, C, external load and mesh descriptors (MODEL.md
//! sections 1-3). Compilation consumes a [`ValidScenario`] and cannot fail: everything that can
//! be wrong was found by validation, and the topology was analysed there, once.

use super::law::{ForceLaw, Modification, PairModel, PerPairLaw, TableLaw, WaveLaw};
use super::mesh::{Axial, Flank, MeshCommon, MeshModel, RunoutTerm, pair_force_slots};
use super::{Dof, GearInfo, Grid, MAX_OMEGA_H, Model, StepChoice, Structure, dof_index};
use crate::gear::contact::{PairMesh, PairStiffness, Relief};
use crate::gear::helical::HelicalMesh;
use crate::gear::slices::Lead;
use crate::scenario::IntegratorKind;
use crate::scenario::Mesh;
use crate::scenario::pitch::backlash_closing_m;
use crate::scenario::{Derived, DerivedLaw};
use crate::scenario::{Provenance, Scenario, ValidScenario};
use crate::topology::Topology;

/// A compiled model and where it came from.
#[derive(Debug, Clone)]
pub struct Compiled {
    pub model: Model,
    pub provenance: Provenance,
}

/// Build the immutable model.
pub fn compile(valid: ValidScenario) -> Compiled {
    let (sc, topo, derived, provenance) = valid.into_parts();
    let n_gears = sc.gears.len();
    let n_dof = n_gears * Dof::PER_GEAR;

    let mut mass = vec![0.0; n_dof];
    for (g, gear) in derived.gears.iter().enumerate() {
        for d in [Dof::X, Dof::Y, Dof::Z] {
            mass[dof_index(g, d)] = gear.mass_kg;
        }
        mass[dof_index(g, Dof::Theta)] = gear.polar_inertia_kgm2;
    }
    let inv_mass = mass.iter().map(|m| 1.0 / m).collect();

    let omega_in = sc.operating.input_speed_rpm * std::f64::consts::TAU / 60.0;
    let speeds = topo.speeds_rad_s(omega_in);
    let gears = gear_infos(&sc, &derived, &speeds);
    let structure = structure(&sc, n_dof);
    let meshes = mesh_models(&sc, &topo, &derived, &gears);
    let warnings = derived
        .meshes
        .iter()
        .flat_map(|m| m.warnings.clone())
        .collect();

    let output_torque = sc
        .operating
        .output_torque_Nm
        .unwrap_or_else(|| topo.balanced_output_torque_nm(sc.operating.input_torque_Nm));
    let mut f_ext = vec![0.0; n_dof];
    f_ext[dof_index(topo.input, Dof::Theta)] += sc.operating.input_torque_Nm;
    f_ext[dof_index(topo.output, Dof::Theta)] -= output_torque;

    let mut rigid_mode = vec![0.0; n_dof];
    for g in 0..n_gears {
        rigid_mode[dof_index(g, Dof::Theta)] = topo.rigid_rotation[g];
    }
    let norm = rigid_mode.iter().map(|r| r * r).sum::<f64>().sqrt();
    rigid_mode.iter_mut().for_each(|r| *r /= norm);
    let excitation_period_cycles = topo.common_period_cycles(rotating_gears(&gears, &meshes));
    let reference_period_s = meshes[topo.reference_mesh].common.period_s;
    let model = Model {
        gears,
        helical_meshes: meshes.iter().filter(|m| m.is_helical()).count(),
        general_meshes: meshes.iter().filter(|m| m.needs_general_loop()).count(),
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
        reference_period_s,
        input_torque_nm: sc.operating.input_torque_Nm,
        input_speed_rpm: sc.operating.input_speed_rpm,
        output_torque_nm: output_torque,
        excitation_period_cycles,
        settings: sc.solver.clone(),
        analysis: sc.analysis,
        section_mesh: section_mesh(&sc, &topo),
        grid: Grid {
            steps_per_mesh_period: sc.solver.steps_per_mesh_period,
            choice: StepChoice::Requested,
        },
        warnings,
    };
    let model = Model {
        grid: stable_grid(&model),
        ..model
    };
    Compiled { model, provenance }
}

/// Gears with run-out or pitch errors: they excite once per revolution; the others only
/// through their meshes.
fn rotating_gears<'a>(
    gears: &'a [GearInfo],
    meshes: &'a [MeshModel],
) -> impl Iterator<Item = usize> + 'a {
    (0..gears.len()).filter(move |&g| {
        let pitch = meshes.iter().any(|m| {
            let p = &m.common.pitch;
            (m.common.driver == g && !p.teeth_m[0].is_empty())
                || (m.common.driven == g && !p.teeth_m[1].is_empty())
        });
        gears[g].runout_m > 0.0 || pitch
    })
}

/// The scenario's steps per mesh period, or as many more as RK4 needs to keep omega h on the
/// highest mode within [`MAX_OMEGA_H`]. dopri5 controls its own step: its grid is the output's.
fn stable_grid(model: &Model) -> Grid {
    let requested = model.settings.steps_per_mesh_period;
    let as_asked = Grid {
        steps_per_mesh_period: requested,
        choice: StepChoice::Requested,
    };
    if model.settings.integrator != IntegratorKind::Rk4 {
        return as_asked;
    }
    let omega = model.highest_mode_rad_s();
    let needed = (model.reference_period_s * omega / MAX_OMEGA_H).ceil();
    // A run too long for the step count is refused by the work estimate and the solver.
    if needed.is_nan() || needed <= requested as f64 || needed.is_infinite() {
        return as_asked;
    }
    // A section at a mesh's period needs a whole number of steps per period (validation
    // checked the steps asked for; the stable count is rounded up to it).
    let multiple = model.section_mesh.map_or(1, |s| s.den.max(1));
    let needed = (needed.min(u64::MAX as f64) as u64).div_ceil(multiple) * multiple;
    Grid {
        steps_per_mesh_period: needed,
        choice: StepChoice::Stability {
            requested,
            highest_mode_hz: omega / std::f64::consts::TAU,
        },
    }
}

/// The stored section's mesh and its period, when `output.section` names one (validation
/// found both).
fn section_mesh(sc: &Scenario, topo: &crate::topology::Topology) -> Option<super::SectionMesh> {
    match &sc.output.section {
        crate::scenario::SectionClock::Excitation => None,
        crate::scenario::SectionClock::Mesh(id) => {
            let s = sc.meshes.get_index_of(id)?;
            let r = topo.mesh_period_cycles(s)?;
            Some(super::SectionMesh {
                mesh: s,
                num: r.num,
                den: r.den,
            })
        }
    }
}

fn gear_infos(sc: &Scenario, derived: &Derived, speeds: &[f64]) -> Vec<GearInfo> {
    sc.gears
        .iter()
        .zip(&derived.gears)
        .zip(speeds)
        .map(|(((id, gear), d), &speed_rad_s)| GearInfo {
            id: id.clone(),
            // In the transverse section (a helical gear's module m_n / cos(beta)).
            pitch_radius_m: d.tooth.pitch_radius_m(),
            base_radius_m: d.base_radius_m,
            center_m: gear.center_m,
            teeth: gear.teeth,
            speed_rad_s,
            sense: gear.rotation.sign(),
            runout_m: gear.runout_m,
            axial_support: [gear.support.kz_N_m, gear.support.cz_Ns_m],
            trace: d.trace,
            face_width_m: gear.face_width_m,
        })
        .collect()
}

/// Supports (to ground) and shafts (k [[1,-1],[-1,1]] per direction), stiffness and damping,
/// assembled straight into the sparse layout (a diagonal and one entry per shaft coupling).
fn structure(sc: &Scenario, n_dof: usize) -> Structure {
    let mut st = Structure {
        diag_k: vec![0.0; n_dof],
        diag_c: vec![0.0; n_dof],
        pairs: Vec::new(),
    };
    for (g, gear) in sc.gears.values().enumerate() {
        let s = &gear.support;
        for (d, kv, cv) in [
            (Dof::X, s.kx_N_m, s.cx_Ns_m),
            (Dof::Y, s.ky_N_m, s.cy_Ns_m),
            (Dof::Z, s.kz_N_m, s.cz_Ns_m),
        ] {
            let i = dof_index(g, d);
            st.diag_k[i] += kv;
            st.diag_c[i] += cv;
        }
    }
    let gear_index = |id: &str| sc.gears.get_index_of(id).unwrap_or(0);
    let mut coupling: std::collections::BTreeMap<(usize, usize), (f64, f64)> = Default::default();
    for shaft in sc.shafts.values() {
        let (a, b) = (gear_index(&shaft.gears[0]), gear_index(&shaft.gears[1]));
        let elements = [
            (Dof::X, shaft.kb_N_m, shaft.cb_Ns_m),
            (Dof::Y, shaft.kb_N_m, shaft.cb_Ns_m),
            (Dof::Z, shaft.kte_N_m, shaft.cte_Ns_m),
            // The torsional damper is c_t (the paper's eq. 3 writes c_te; correction 2).
            (Dof::Theta, shaft.kt_Nm_rad, shaft.ct_Nms_rad),
        ];
        for (d, kv, cv) in elements {
            let (i, j) = (dof_index(a, d), dof_index(b, d));
            st.diag_k[i] += kv;
            st.diag_k[j] += kv;
            st.diag_c[i] += cv;
            st.diag_c[j] += cv;
            let e = coupling.entry((i.min(j), i.max(j))).or_insert((0.0, 0.0));
            e.0 -= kv;
            e.1 -= cv;
        }
    }
    st.pairs = coupling
        .into_iter()
        .filter(|(_, (k, c))| *k != 0.0 || *c != 0.0)
        .map(|((i, j), (k, c))| (i, j, k, c))
        .collect();
    st
}

/// Each gear's clocking error [rad, in its running sense]: the sum of those of the shafts
/// that hold it as their second gear.
fn clocking_rad(sc: &Scenario) -> Vec<f64> {
    sc.gears
        .keys()
        .map(|id| {
            sc.shafts
                .values()
                .filter(|s| s.gears[1] == *id)
                .map(|s| s.clocking_rad(sc.gears[id].teeth))
                .sum()
        })
        .collect()
}

/// What clocking errors do to a mesh: gear g turned by delta_g brings its teeth delta_g z_g /
/// 2 pi of a mesh period early (phase), and moves lambda by G_s's theta coefficient of g times
/// delta_g (+r_b for the driver, -r_b for the driven: eq. 2 with theta_g + delta_g). Returns
/// (phase shift, lambda offset [m]).
fn clocking_shift(
    clocking: &[f64],
    (i, j): (usize, usize),
    coef: &[f64; 6],
    gears: &[GearInfo],
) -> (f64, f64) {
    let mut phase = 0.0;
    let mut offset = 0.0;
    for (g, c) in [(i, coef[2]), (j, coef[5])] {
        let delta = clocking[g];
        if delta != 0.0 {
            phase += delta * f64::from(gears[g].teeth) / std::f64::consts::TAU;
            offset += c * delta;
        }
    }
    (phase, offset)
}

/// The deflection change of mesh (i, j) from its gears' centre errors: (d_i - d_j) . n_s
/// (eq. 2's run-out term, held constant) [m]; exactly 0 without errors.
fn center_offset_m(sc: &Scenario, (i, j): (usize, usize), line_of_action_rad: f64) -> f64 {
    let d = |g: usize| sc.gears[g].center_error_um;
    let (di, dj) = (d(i), d(j));
    if di == [0.0; 2] && dj == [0.0; 2] {
        return 0.0;
    }
    let (sin, cos) = line_of_action_rad.sin_cos();
    1e-6 * ((di[0] - dj[0]) * cos + (di[1] - dj[1]) * sin)
}

fn mesh_models(
    sc: &Scenario,
    topo: &Topology,
    derived: &Derived,
    gears: &[GearInfo],
) -> Vec<MeshModel> {
    let static_force = topo.static_forces_n(sc.operating.input_torque_Nm);
    let clocking = clocking_rad(sc);
    sc.meshes
        .iter()
        .zip(&derived.meshes)
        .enumerate()
        .map(|(s, ((id, m), dm))| {
            let (i, j) = topo.mesh_gears[s];
            let (dofs, coef) = mesh_coupling(m.line_of_action_rad, (i, j), gears);
            let (phase_shift, clocking_offset_m) = clocking_shift(&clocking, (i, j), &coef, gears);
            let assembly_offset_m =
                clocking_offset_m + center_offset_m(sc, (i, j), m.line_of_action_rad);
            let eps = dm.contact_ratio;
            let period_s = std::f64::consts::TAU / (gears[i].teeth as f64 * gears[i].speed_rad_s);
            let law = force_law(&dm.law, m, eps, period_s);
            let runout_term = |g: usize, sign: f64| {
                let gear = &sc.gears[g];
                RunoutTerm {
                    signed_amplitude_m: sign * gear.runout_m,
                    omega_rad_s: gears[g].sense * gears[g].speed_rad_s,
                    phase_rad: gear.runout_phase_rad - m.line_of_action_rad,
                }
            };
            let common = MeshCommon {
                id: id.clone(),
                stage: topo.stage[s],
                driver: i,
                driven: j,
                // dofs/coef list x, y, theta of each gear: mesh::COUPLED's order.
                gear_coef: [[coef[0], coef[1], coef[2]], [coef[3], coef[4], coef[5]]],
                dofs,
                coef,
                period_s,
                // Nothing added without an error: the phase stays the given one bit for bit.
                phase: if phase_shift == 0.0 {
                    m.phase
                } else {
                    m.phase + phase_shift
                },
                contact_ratio: eps,
                damping_ns_m: m.damping_Ns_m,
                // Validated: thickness errors leave some backlash.
                half_backlash_m: match backlash_closing_m(&sc.gears[i], &sc.gears[j]) {
                    0.0 => m.half_backlash_m,
                    closing => m.half_backlash_m - closing,
                },
                te_amplitude_m: m.te_amplitude_m,
                te_phase_rad: m.te_phase_rad,
                static_force_n: static_force[s],
                runout: [runout_term(i, 1.0), runout_term(j, -1.0)],
                flank: flank(dm.helix.as_ref(), (i, j), gears),
                assembly_offset_m,
                pitch: super::tooth_errors::mesh_pitch(&derived.gears, gears, &topo.mesh_gears, s),
                breakpoints: law.breakpoints(eps),
            };
            MeshModel { common, law }
        })
        .collect()
}

/// The axial coupling of a helical mesh (i, j): lambda gains h sigma_j tan(beta_b) (z_j -
/// z_i), h the driven gear's hand and sigma_j its running sense. Why: the flank of a
/// right-hand gear turning counter-clockwise leans so that the normal force pushing it on
/// has an axial component along -z, tan(beta_b) times the transverse one, and -dV/dz of the
/// mesh spring must be that force.
fn flank(helix: Option<&HelicalMesh>, (i, j): (usize, usize), gears: &[GearInfo]) -> Flank {
    let Some(h) = helix else {
        return Flank::Spur;
    };
    let c = h.driven_hand.sign() * gears[j].sense * h.base_helix_rad.tan();
    let axial = Axial {
        dofs: [dof_index(i, Dof::Z), dof_index(j, Dof::Z)],
        coef: [-c, c],
    };
    if h.double {
        Flank::DoubleHelical(axial)
    } else {
        Flank::Helical(axial)
    }
}

/// G_s from d lambda / d q (eq. 2 with base radii; MODEL.md section 2): the DOFs and
/// coefficients of x, y, theta of the driver (i) and the driven gear (j).
fn mesh_coupling(
    line_of_action_rad: f64,
    (i, j): (usize, usize),
    gears: &[GearInfo],
) -> ([usize; 6], [f64; 6]) {
    let (sin, cos) = line_of_action_rad.sin_cos();
    let dofs = [
        dof_index(i, Dof::X),
        dof_index(i, Dof::Y),
        dof_index(i, Dof::Theta),
        dof_index(j, Dof::X),
        dof_index(j, Dof::Y),
        dof_index(j, Dof::Theta),
    ];
    let coef = [
        cos,
        sin,
        gears[i].base_radius_m,
        -cos,
        -sin,
        -gears[j].base_radius_m,
    ];
    (dofs, coef)
}

/// The derived law with its mesh's kinematics: the pair tables get the mesh period, the
/// whole-mesh laws the eq. (5) modification.
fn force_law(derived: &DerivedLaw, m: &Mesh, eps: f64, period_s: f64) -> ForceLaw {
    let modification = Modification {
        rho_m: m.modification.rho_um * 1e-6,
        xi: m.modification.xi.unwrap_or(eps - 1.0),
        shape: m.modification.shape,
    };
    let pairs = |stiffness: &PairStiffness, reliefs: &[Relief], lead: Lead| {
        PairModel::new(PairMesh {
            eps,
            stiffness: stiffness.clone(),
            reliefs: reliefs.to_vec(),
            period_s,
            lead,
        })
    };
    match derived {
        DerivedLaw::Wave {
            k_single_n_m,
            k_double_n_m,
        } => ForceLaw::Wave(WaveLaw {
            k_single_n_m: *k_single_n_m,
            k_double_n_m: *k_double_n_m,
            modification,
        }),
        DerivedLaw::WholeMeshTable(stiffness) => ForceLaw::WholeMeshTable(TableLaw {
            pairs: pairs(stiffness, &[], Lead::Whole),
            modification,
        }),
        DerivedLaw::PerPair {
            stiffness,
            reliefs,
            lead,
        } => {
            let law = PerPairLaw {
                pairs: pairs(stiffness, reliefs, *lead),
                force_slots: if m.contact.pair_forces {
                    pair_force_slots(eps)
                } else {
                    0
                },
            };
            match lead {
                Lead::Whole => ForceLaw::PerPair(law),
                Lead::Slices { .. } => ForceLaw::PerSlice(law),
            }
        }
    }
}
