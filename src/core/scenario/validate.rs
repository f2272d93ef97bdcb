//! Physical plausibility of a scenario, checked field by field before anything runs, then its
//! topology. Every error names the field and where it is.

use super::check::{Checker, PLAUSIBLE};
use super::derive::{Derived, DerivedGear, DerivedMesh};
use super::{InputErrors, PitchErrors, Scenario, SourceMap};
use crate::topology::{self, Edge, GearNode, Graph, Topology};

/// A given output torque must balance the input to this relative tolerance: 1e-6 admits a value
/// rounded to 7 digits, while the rigid drift of a larger imbalance is visible in a standard run.
pub const TORQUE_BALANCE: f64 = 1e-6;
/// The divergence bound on mesh deflections: from a picometre to a metre.
const MAX_DEFLECTION_M: (f64, f64) = (1e-12, 1.0);

/// Check `sc`; returns its topology (`known` is reused when the caller knows the overrides did
/// not touch it) and what the geometry determines. `touched` are the paths set by `--set`.
pub fn validate(
    sc: &Scenario,
    map: &SourceMap,
    touched: &[String],
    known: Option<&Topology>,
) -> Result<(Topology, Derived), InputErrors> {
    let mut c = Checker::new(map, touched);
    check_ids(&mut c, sc);
    check_operating(&mut c, sc);
    check_gears(&mut c, sc);
    check_shafts(&mut c, sc);
    check_meshes(&mut c, sc);
    check_tooth_errors(&mut c, sc);
    check_solver(&mut c, sc);
    let gears = super::derive::gears(&mut c, sc);
    super::helix::check_pairs(&mut c, sc, &gears);
    if !c.is_clean() {
        return Err(c.into_errors());
    }
    // Topology after the fields: it divides by the values checked above.
    let topology = match known {
        Some(t) => t.clone(),
        None => match topology::analyze(&graph(sc, &gears)) {
            Ok(t) => t,
            Err(e) => {
                c.fail(&e.path, e.message);
                return Err(c.into_errors());
            }
        },
    };
    check_output_torque(&mut c, sc, &topology);
    check_section(&mut c, sc, &topology);
    let meshes = super::derive::meshes(&mut c, sc, &gears, &topology);
    // A pass that gives no mesh has said why; the check below is for a pass that forgot to.
    let meshes: Vec<DerivedMesh> = meshes
        .into_iter()
        .zip(sc.meshes.keys())
        .filter_map(|(m, id)| {
            if m.is_none() && c.is_clean() {
                c.fail(&format!("meshes.{id}"), "could not be derived".into());
            }
            m
        })
        .collect();
    check_pitch_steps(&mut c, sc, &gears, &meshes);
    if !c.is_clean() {
        return Err(c.into_errors());
    }
    Ok((topology, Derived { gears, meshes }))
}

/// The scenario as the topology sees it.
fn graph<'a>(sc: &'a Scenario, gears: &[DerivedGear]) -> Graph<'a> {
    Graph {
        gears: sc
            .gears
            .iter()
            .zip(gears)
            .map(|((id, g), d)| GearNode {
                id,
                teeth: g.teeth,
                base_radius_m: d.base_radius_m,
                sense: g.rotation,
            })
            .collect(),
        shafts: sc
            .shafts
            .iter()
            .map(|(id, s)| Edge {
                id,
                gears: [&s.gears[0], &s.gears[1]],
            })
            .collect(),
        meshes: sc
            .meshes
            .iter()
            .map(|(id, m)| Edge {
                id,
                gears: [&m.driver, &m.driven],
            })
            .collect(),
        input_gear: &sc.operating.input_gear,
        output_gear: &sc.operating.output_gear,
    }
}

/// Every id is a valid name, and unique across gears, shafts and meshes (they share column
/// names, entity paths and `--set` paths).
fn check_ids(c: &mut Checker, sc: &Scenario) {
    let mut seen: Vec<(&str, &str)> = Vec::new();
    let tables = [
        ("gears", sc.gears.keys().collect::<Vec<_>>()),
        ("shafts", sc.shafts.keys().collect()),
        ("meshes", sc.meshes.keys().collect()),
    ];
    for (table, ids) in &tables {
        for id in ids {
            let path = format!("{table}.{id}");
            c.name(&path, id);
            // A mesh id owns summary columns (`<mesh>_peak_kv`) beside the stages' own.
            if *table == "meshes"
                && let Some(m) = crate::vocab::ambiguous_owner(id)
            {
                c.fail(&path, format!("invalid id: {m}"));
            }
            if let Some((other, _)) = seen.iter().find(|(_, s)| *s == id.as_str()) {
                c.fail(
                    &path,
                    format!("id `{id}` is used in [{other}] too; ids must be unique across gears, shafts and meshes"),
                );
            }
            seen.push((table, id));
        }
    }
}

fn check_operating(c: &mut Checker, sc: &Scenario) {
    let op = &sc.operating;
    let p = PLAUSIBLE;
    // Kv divides by the nominal force, which is proportional to the input torque.
    if op.input_torque_Nm.is_finite() && op.input_torque_Nm <= 0.0 {
        c.fail(
            "operating.input_torque_Nm",
            format!(
                "must be > 0 (the dynamic factor Kv is force / nominal force, undefined at no load), got {}",
                op.input_torque_Nm
            ),
        );
    } else {
        c.range(
            "operating.input_torque_Nm",
            op.input_torque_Nm,
            p.torque_nm,
            "N m",
        );
    }
    c.range(
        "operating.input_speed_rpm",
        op.input_speed_rpm,
        p.speed_rpm,
        "rpm",
    );
    if let Some(t) = op.output_torque_Nm {
        c.finite("operating.output_torque_Nm", t);
    }
}

fn check_gears(c: &mut Checker, sc: &Scenario) {
    let p = PLAUSIBLE;
    for (id, g) in &sc.gears {
        let at = |f: &str| format!("gears.{id}.{f}");
        if !(p.teeth.0..=p.teeth.1).contains(&g.teeth) {
            c.fail(
                &at("teeth"),
                format!("must be in [{}, {}], got {}", p.teeth.0, p.teeth.1, g.teeth),
            );
        }
        c.range(&at("module_m"), g.module_m, p.size_m, "m");
        c.range(&at("face_width_m"), g.face_width_m, p.size_m, "m");
        if let Some(r) = g.base_radius_m {
            c.range(&at("base_radius_m"), r, p.size_m, "m");
        }
        if let Some(m) = g.mass_kg {
            c.range(&at("mass_kg"), m, p.mass_kg, "kg");
        }
        if let Some(j) = g.polar_inertia_kgm2 {
            c.range(&at("polar_inertia_kgm2"), j, p.inertia_kgm2, "kg m^2");
        }
        for (k, v) in g.center_m.iter().enumerate() {
            c.range(
                &at("center_m"),
                *v,
                (-p.position_m, p.position_m),
                &format!("m (coordinate {k})"),
            );
        }
        c.range(&at("runout_m"), g.runout_m, p.small_length_m, "m");
        c.finite(&at("runout_phase_rad"), g.runout_phase_rad);
        for (k, v) in g.center_error_um.iter().enumerate() {
            let (lo, hi) = p.small_length_m;
            c.range(
                &at("center_error_um"),
                v.abs() * 1e-6,
                (lo, hi),
                &format!("m (coordinate {k}, given in um)"),
            );
        }
        let s = &g.support;
        for (f, v) in [
            ("kx_N_m", s.kx_N_m),
            ("ky_N_m", s.ky_N_m),
            ("kz_N_m", s.kz_N_m),
        ] {
            c.range(&at(&format!("support.{f}")), v, p.stiffness_n_m, "N/m");
        }
        for (f, v) in [
            ("cx_Ns_m", s.cx_Ns_m),
            ("cy_Ns_m", s.cy_Ns_m),
            ("cz_Ns_m", s.cz_Ns_m),
        ] {
            c.range(&at(&format!("support.{f}")), v, p.damping, "N s/m");
        }
    }
}

fn check_shafts(c: &mut Checker, sc: &Scenario) {
    let p = PLAUSIBLE;
    for (id, s) in &sc.shafts {
        let at = |f: &str| format!("shafts.{id}.{f}");
        c.range(
            &at("kt_Nm_rad"),
            s.kt_Nm_rad,
            p.torsional_stiffness_nm_rad,
            "N m/rad",
        );
        c.range(&at("kb_N_m"), s.kb_N_m, p.stiffness_n_m, "N/m");
        c.range(&at("kte_N_m"), s.kte_N_m, p.stiffness_n_m, "N/m");
        c.range(&at("ct_Nms_rad"), s.ct_Nms_rad, p.damping, "N m s/rad");
        c.range(&at("cb_Ns_m"), s.cb_Ns_m, p.damping, "N s/m");
        c.range(&at("cte_Ns_m"), s.cte_Ns_m, p.damping, "N s/m");
        check_clocking(c, sc, id, s);
        let [a, b] = &s.gears;
        if let (Some(ga), Some(gb)) = (sc.gears.get(a), sc.gears.get(b))
            && ga.center_error_um != gb.center_error_um
        {
            c.fail(
                &format!("gears.{b}.center_error_um"),
                format!(
                    "{:?} um, but gears.{a}.center_error_um is {:?} um: gears {a} and {b} are on shaft {id}, whose seats move together; give both the same",
                    gb.center_error_um, ga.center_error_um
                ),
            );
        }
    }
}

/// A clocking error is a fraction of a pitch of the gear it turns: half a pitch or more is a
/// tooth off (another assembly), not an error.
fn check_clocking(c: &mut Checker, sc: &Scenario, id: &str, s: &crate::scenario::schema::Shaft) {
    let rad_at = format!("shafts.{id}.clocking_error_rad");
    let pitch_at = format!("shafts.{id}.clocking_error_pitch");
    if !c.finite(&rad_at, s.clocking_error_rad) || !c.finite(&pitch_at, s.clocking_error_pitch) {
        return;
    }
    if s.clocking_error_rad != 0.0 && s.clocking_error_pitch != 0.0 {
        c.fail(
            &pitch_at,
            format!(
                "{} pitches, and {rad_at} is {} rad: give the clocking error one way",
                s.clocking_error_pitch, s.clocking_error_rad
            ),
        );
        return;
    }
    let Some(gear) = sc.gears.get(&s.gears[1]) else {
        return;
    };
    let delta = s.clocking_rad(gear.teeth);
    let at = if s.clocking_error_pitch != 0.0 {
        pitch_at
    } else {
        rad_at
    };
    let half_pitch_rad = std::f64::consts::PI / f64::from(gear.teeth.max(1));
    if delta.abs() >= half_pitch_rad {
        c.fail(
            &at,
            format!(
                "{delta} rad turns gear {} ({} teeth) by half a pitch ({half_pitch_rad:.6} rad) or more: that is a tooth off, another assembly, not a clocking error",
                s.gears[1], gear.teeth
            ),
        );
    }
}

/// Tooth thickness and pitch errors: plausible sizes, one pitch value per tooth, and no
/// thickness that closes a mesh's backlash (its teeth would interfere at rest).
fn check_tooth_errors(c: &mut Checker, sc: &Scenario) {
    let p = PLAUSIBLE;
    let (lo, hi) = p.small_length_m;
    for (id, g) in &sc.gears {
        let at = |f: &str| format!("gears.{id}.{f}");
        let t = g.tooth_thickness_error_um;
        c.range(
            &at("tooth_thickness_error_um"),
            t.abs() * 1e-6,
            (lo, hi),
            "m (given in um)",
        );
        match &g.pitch_errors {
            None => {}
            Some(PitchErrors::Values { um }) => {
                if um.len() != g.teeth as usize {
                    c.fail(
                        &at("pitch_errors.um"),
                        format!(
                            "{} values for a gear of {} teeth: give one per tooth",
                            um.len(),
                            g.teeth
                        ),
                    );
                }
                for v in um {
                    c.range(
                        &at("pitch_errors.um"),
                        v.abs() * 1e-6,
                        (lo, hi),
                        "m (given in um)",
                    );
                }
            }
            Some(PitchErrors::Normal { std_um, .. })
                if !(std_um.is_finite() && *std_um > 0.0 && std_um * 1e-6 <= hi) =>
            {
                c.fail(
                    &at("pitch_errors.std_um"),
                    format!("must be > 0 and at most {} um, got {std_um}", hi * 1e6),
                );
            }
            Some(PitchErrors::Normal { .. }) => {}
        }
    }
    for (id, m) in &sc.meshes {
        let (Some(a), Some(b)) = (sc.gears.get(&m.driver), sc.gears.get(&m.driven)) else {
            continue;
        };
        let closing_m = super::pitch::backlash_closing_m(a, b);
        if closing_m > 0.0 && closing_m >= m.half_backlash_m {
            c.fail(
                &format!("gears.{}.tooth_thickness_error_um", m.driver),
                format!(
                    "with gears.{}.tooth_thickness_error_um, the teeth of mesh {id} are {:.3} um thicker in all, which closes its half backlash of {:.3} um: they would interfere at rest",
                    m.driven,
                    2e6 * closing_m,
                    1e6 * m.half_backlash_m
                ),
            );
        }
    }
}

/// Pitch errors whose step from one tooth to the next exceeds the overlap of a mesh's tooth
/// pairs, (eps - 1) base pitches along the line of action, would carry a pair beyond its path
/// of contact before the next one takes over (the steps of both gears add, in the worst case).
fn check_pitch_steps(
    c: &mut Checker,
    sc: &Scenario,
    gears: &[DerivedGear],
    meshes: &[DerivedMesh],
) {
    if gears.iter().all(|g| g.cumulative_pitch_m.is_empty()) {
        return;
    }
    let step = |g: usize| super::pitch::largest_step_m(&gears[g].cumulative_pitch_m);
    for ((id, m), dm) in sc.meshes.iter().zip(meshes) {
        let (Some(i), Some(j)) = (
            sc.gears.get_index_of(&m.driver),
            sc.gears.get_index_of(&m.driven),
        ) else {
            continue;
        };
        let base_pitch_m =
            std::f64::consts::TAU * gears[i].base_radius_m / f64::from(sc.gears[i].teeth.max(1));
        let overlap_m = (dm.contact_ratio - 1.0) * base_pitch_m;
        let steps_m = step(i) + step(j);
        if steps_m > overlap_m {
            let blame = if step(i) >= step(j) {
                &m.driver
            } else {
                &m.driven
            };
            c.fail(
                &format!("gears.{blame}.pitch_errors"),
                format!(
                    "pitch steps of up to {:.2} um between neighbouring teeth (both gears of mesh {id}) exceed the overlap of its tooth pairs, (eps - 1) base pitches = {:.2} um: a pair would run beyond its path of contact before the next takes over",
                    steps_m * 1e6,
                    overlap_m * 1e6
                ),
            );
        }
    }
}

fn check_meshes(c: &mut Checker, sc: &Scenario) {
    let p = PLAUSIBLE;
    for (id, m) in &sc.meshes {
        let at = |f: &str| format!("meshes.{id}.{f}");
        c.finite(&at("line_of_action_rad"), m.line_of_action_rad);
        if let Some(eps) = m.contact_ratio
            && c.finite(&at("contact_ratio"), eps)
            && !(eps > 1.0 && eps < crate::gear::geometry::MAX_PAIRS as f64)
        {
            c.fail(
                &at("contact_ratio"),
                format!(
                    "contact ratio must be in (1, {}), got {eps}",
                    crate::gear::geometry::MAX_PAIRS
                ),
            );
        }
        for (f, v) in [
            ("k_single_N_m", m.k_single_N_m),
            ("k_double_N_m", m.k_double_N_m),
        ] {
            if let Some(v) = v {
                c.range(&at(f), v, p.stiffness_n_m, "N/m");
            }
        }
        if c.finite(&at("phase"), m.phase) && !(0.0..1.0).contains(&m.phase) {
            c.fail(
                &at("phase"),
                format!(
                    "meshing phase is a fraction of the period in [0, 1), got {}",
                    m.phase
                ),
            );
        }
        c.range(&at("damping_Ns_m"), m.damping_Ns_m, p.damping, "N s/m");
        c.range(
            &at("half_backlash_m"),
            m.half_backlash_m,
            p.small_length_m,
            "m",
        );
        c.range(
            &at("te_amplitude_m"),
            m.te_amplitude_m,
            p.small_length_m,
            "m",
        );
        c.finite(&at("te_phase_rad"), m.te_phase_rad);
        c.range(
            &at("modification.rho_um"),
            m.modification.rho_um,
            p.modification_um,
            "um",
        );
        if let Some(xi) = m.modification.xi
            && c.finite(&at("modification.xi"), xi)
            && !(xi > 0.0 && xi <= 1.0)
        {
            c.fail(
                &at("modification.xi"),
                format!("relative modification length must be in (0, 1], got {xi}"),
            );
        }
    }
}

fn check_solver(c: &mut Checker, sc: &Scenario) {
    let s = &sc.solver;
    let p = PLAUSIBLE;
    let (lo, hi) = p.steps_per_mesh_period;
    if !(lo..=hi).contains(&s.steps_per_mesh_period) {
        c.fail(
            "solver.steps_per_mesh_period",
            format!("must be in [{lo}, {hi}], got {}", s.steps_per_mesh_period),
        );
    }
    if s.record_cycles == 0 {
        c.fail("solver.record_cycles", "must be >= 1".into());
    }
    match s.discard_cycles.checked_add(s.record_cycles) {
        Some(n) if n <= p.cycles => {}
        // The larger of the two is the one to blame.
        _ => c.fail(
            if s.record_cycles > s.discard_cycles {
                "solver.record_cycles"
            } else {
                "solver.discard_cycles"
            },
            format!(
                "discard_cycles + record_cycles = {} + {} exceeds {} cycles",
                s.discard_cycles, s.record_cycles, p.cycles
            ),
        ),
    }
    if s.record == super::RecordMode::Auto {
        let most = s
            .record_cycles
            .checked_mul(super::MAX_AUTO_RECORD_FACTOR)
            .and_then(|r| r.checked_add(s.discard_cycles));
        if most.is_none_or(|n| n > p.cycles) {
            c.fail(
                "solver.record",
                format!(
                    "\"auto\" may record {} x record_cycles = {} cycles, over {} with the discard",
                    super::MAX_AUTO_RECORD_FACTOR,
                    s.record_cycles
                        .saturating_mul(super::MAX_AUTO_RECORD_FACTOR),
                    p.cycles
                ),
            );
        }
        if sc.analysis.lyapunov {
            c.fail(
                "solver.record",
                "\"auto\" and analysis.lyapunov = true together: the exponent is estimated over a fixed record; choose one".into(),
            );
        }
    }
    c.range("solver.rtol", s.rtol, p.rtol, "");
    c.range("solver.atol", s.atol, p.atol, "");
    c.range(
        "solver.max_deflection_m",
        s.max_deflection_m,
        MAX_DEFLECTION_M,
        "m",
    );
}

/// A section at a mesh's period needs that mesh and a grid whose step divides the period.
fn check_section(c: &mut Checker, sc: &Scenario, t: &Topology) {
    let super::SectionClock::Mesh(id) = &sc.output.section else {
        return;
    };
    let Some(s) = sc.meshes.get_index_of(id) else {
        let known: Vec<&str> = sc.meshes.keys().map(String::as_str).collect();
        c.fail(
            "output.section",
            format!("no mesh `{id}` (meshes: {})", known.join(", ")),
        );
        return;
    };
    let n = sc.solver.steps_per_mesh_period;
    match t.mesh_period_cycles(s) {
        Some(r) if n.is_multiple_of(r.den) => {}
        Some(r) => c.fail(
            "output.section",
            format!(
                "mesh {id}'s period is {}/{} reference cycles: a section at it needs solver.steps_per_mesh_period to be a multiple of {} (it is {n}; {} would do)",
                r.num,
                r.den,
                r.den,
                n.div_ceil(r.den) * r.den
            ),
        ),
        None => c.fail(
            "output.section",
            format!("mesh {id}'s period is no exact multiple of the grid step"),
        ),
    }
}

/// A given output torque must balance the input along the free rigid rotation.
fn check_output_torque(c: &mut Checker, sc: &Scenario, t: &Topology) {
    let balanced = t.balanced_output_torque_nm(sc.operating.input_torque_Nm);
    if let Some(given) = sc.operating.output_torque_Nm
        && (given - balanced).abs() > TORQUE_BALANCE * balanced.abs().max(f64::MIN_POSITIVE)
    {
        c.fail(
            "operating.output_torque_Nm",
            format!(
                "unbalanced output torque: {given} N m given, but {balanced:.9} N m (input torque x overall ratio {:.9}) balances the input; \
                 an unbalanced train accelerates along its free rotation. Omit the field to use the balanced value",
                t.overall_ratio
            ),
        );
    }
}
