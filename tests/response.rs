//! The response class of a run (issue 21, part 1): periodic, subharmonic, non-periodic or
//! undetermined, from the section points at every common excitation period T_e, and the
//! transient residue that tells whether `discard_cycles` was enough.

use crate::common;
use geardyn::model::Model;
use geardyn::response::{Response, ResponseClass};

fn response(model: &Model) -> Response {
    common::simulate(model)
        .response
        .expect("every run is classified")
}

#[test]
fn the_dong_cases_get_one_class_from_both_integrators_and_every_step_count() {
    // From a 540-cycle record (10 T_e): the unmodified calibrated set separates and never
    // repeats; the reference set with and without modification and the calibrated set at 6 um
    // settle to period 1.
    let cases = [
        ("reference", 0.0, "periodic"),
        ("reference", 9.0, "periodic"),
        ("calibrated", 6.0, "periodic"),
        ("calibrated", 0.0, "non_periodic"),
    ];
    for (name, rho, class) in cases {
        for solver in [
            "solver.steps_per_mesh_period=100",
            "solver.steps_per_mesh_period=200",
            "solver.steps_per_mesh_period=400",
            "solver.integrator=\"dopri5\"",
        ] {
            let m = common::model(
                name,
                &[
                    format!("meshes.*.modification.rho_um={rho}"),
                    "solver.record_cycles=540".into(),
                    solver.into(),
                ],
            );
            let r = response(&m);
            assert_eq!(r.class.name(), class, "{name} rho {rho} {solver}: {r:?}");
            assert_eq!(r.periods, 10);
            let residue = r.residue.unwrap();
            match class {
                // Measured 2e-7 to 2e-6 (the tolerance SAME_STATE is 1e-3).
                "periodic" => assert!(residue < 1e-5, "{name} rho {rho} {solver}: {residue}"),
                // Measured 0.65 to 2.3: the last two periods are different states.
                _ => assert!(residue > 0.1, "{name} rho {rho} {solver}: {residue}"),
            }
        }
    }
}

#[test]
fn a_linear_train_is_periodic_to_round_off() {
    let m = common::model_from_str(common::trains::SINGLE_PAIR, &[]);
    let r = response(&m);
    assert_eq!(r.class, ResponseClass::Periodic);
    assert!(r.residue.unwrap() < 1e-9, "{r:?}");
}

#[test]
fn a_parametrically_excited_pair_has_a_period_two_section() {
    // The single pair with its stiffness stepping between 4e8 and 8e8 N/m (mean 6.8e8: the
    // torsional mode at about 5.6 kHz) and little damping, run where the mesh frequency is
    // about twice that mode: the principal parametric resonance, bounded by the backlash into
    // a period-2 orbit.
    let sets = common::s(&[
        "operating.input_speed_rpm=27000",
        "meshes.m1.k_single_N_m=4e8",
        "meshes.m1.k_double_N_m=8e8",
        "meshes.m1.damping_Ns_m=700",
        "solver.record_cycles=40",
    ]);
    let m = common::model_from_str(common::trains::SINGLE_PAIR, &sets);
    assert_eq!(m.excitation_period_cycles, Some(1), "T_e is one mesh cycle");
    let r = response(&m);
    assert_eq!(r.class, ResponseClass::Subharmonic { n: 2 }, "{r:?}");
    // The section itself: lambda at every T_e (every grid period) alternates between two
    // values 17 um apart, each repeated to 1e-3 of that (a slow drift of 3 nm is left).
    let lambda = common::series(&m, "m1_lambda");
    let steps = m.grid.steps_per_mesh_period as usize;
    let section: Vec<f64> = lambda.iter().step_by(steps).copied().collect();
    let n = section.len();
    let gap = (section[n - 1] - section[n - 2]).abs();
    assert!(gap > 1e-7, "two distinct states: {section:?}");
    for k in n - 10..n {
        assert!(
            (section[k] - section[k - 2]).abs() < 1e-3 * gap,
            "{k}: {section:?}"
        );
    }
    // The section the run keeps for the archive is that state, less the backlash.
    let mut sim = geardyn::solver::Simulation::new(&m).unwrap();
    sim.run(&mut geardyn::solver::Discard).unwrap();
    let kept = sim.section().expect("T_e exists");
    let b = m.meshes[0].common.half_backlash_m;
    assert_eq!(
        kept.len(),
        n + 1,
        "record / T_e + 1 points, the last at the record's end"
    );
    for ((period, t_s, v), lambda) in kept.points().zip(&section) {
        assert_eq!(v[0], lambda - b, "period {period} at {t_s} s");
    }
    // 1000 rpm higher the orbit is period 1, and still settling there: not settled, so not
    // periodic, and not mistaken for period 2 either.
    let mut higher = sets.clone();
    higher[0] = "operating.input_speed_rpm=28000".into();
    let r = response(&common::model_from_str(
        common::trains::SINGLE_PAIR,
        &higher,
    ));
    assert!(
        matches!(r.class, ResponseClass::NonPeriodic { .. }),
        "{r:?}"
    );
}

#[test]
fn the_residue_falls_as_the_transient_dies_out() {
    let residue = |discard: u64| -> f64 {
        let m = common::model("reference", &[format!("solver.discard_cycles={discard}")]);
        let r = response(&m);
        assert_eq!(r.class, ResponseClass::Periodic, "discard {discard}: {r:?}");
        r.residue.unwrap()
    };
    // Measured 1.7e-5, 3.7e-7 and 1.2e-11.
    let (a, b, c) = (residue(432), residue(864), residue(1728));
    assert!(a > 10.0 * b && b > 10.0 * c, "{a:e} {b:e} {c:e}");
    // After 108 discarded cycles the transient is still 2.4e-2 of the fluctuation: too little
    // discard shows as a response that has not settled, not as periodic.
    let m = common::model("reference", &common::s(&["solver.discard_cycles=108"]));
    let r = response(&m);
    assert!(
        matches!(r.class, ResponseClass::NonPeriodic { .. }),
        "{r:?}"
    );
    assert!(r.residue.unwrap() > 1e-3, "{r:?}");
}

#[test]
fn a_record_shorter_than_two_periods_is_undetermined_and_says_what_would_tell() {
    let m = common::model("calibrated", &common::s(&["solver.record_cycles=60"]));
    let r = response(&m);
    assert_eq!(
        r.class,
        ResponseClass::Undetermined {
            cycles_needed: Some(108)
        }
    );
    assert!(r.caution().is_some());
    assert!(
        r.describe(Some(54)).contains("record at least 108 cycles"),
        "{}",
        r.describe(Some(54))
    );
}

#[test]
fn per_cycle_peaks_bracket_the_record_peak() {
    // The non-periodic case over 540 cycles: median <= p95 <= max of the whole cycles' peaks
    // <= the record's peak; the reference mesh's 540 cycles less the first (begun at the
    // record's start, which the tracker cannot know was whole).
    let m = common::model("calibrated", &common::s(&["solver.record_cycles=540"]));
    let r = common::simulate(&m);
    for mesh in &r.meshes {
        let c = r.cycle_peaks_of(&mesh.id).expect("whole cycles");
        assert!(
            c.p50 <= c.p95 && c.p95 <= c.max && c.max <= mesh.peak_kv,
            "{c:?} {}",
            mesh.peak_kv
        );
    }
    // 539 of them, or 538 when the record's end falls a rounding short of the next cycle.
    let cycles = r.cycle_peaks_of("m1").unwrap().cycles;
    assert!((538..=539).contains(&cycles), "{cycles}");
    // A linear pair repeats every mesh cycle: every cycle has the same peak.
    let lin = common::simulate(&common::model_from_str(common::trains::SINGLE_PAIR, &[]));
    let c = lin.cycle_peaks_of("m1").unwrap();
    assert!((c.max - c.p50) < 1e-9 * c.max, "{c:?}");
}

/// `[solver] record = "auto"`: the non-periodic case records on until its per-cycle p95
/// settles, in whole periods, every step of it a row; a periodic case keeps its record, and
/// the setting's conflicts are refused at its field.
#[test]
fn an_automatic_record_grows_until_the_p95_settles() {
    let sets = |rho: &str| {
        common::s(&[
            "solver.record=\"auto\"",
            &format!("meshes.*.modification.rho_um={rho}"),
        ])
    };
    let m = common::model("calibrated", &sets("0"));
    let mut rows = 0u64;
    let mut sim = geardyn::solver::Simulation::new(&m).unwrap();
    let metrics = sim
        .run(&mut |_: &geardyn::sample::Sample| {
            rows += 1;
            Ok::<(), std::convert::Infallible>(())
        })
        .unwrap();
    let a = metrics.auto_record.expect("non-periodic: extended");
    assert!(
        a.settled && a.p95_change < geardyn::solver::AUTO_RECORD_TOLERANCE,
        "{a:?}"
    );
    assert!(
        a.record_cycles > 108 && a.record_cycles.is_multiple_of(54),
        "{a:?}"
    );
    assert!(a.record_cycles <= 108 * geardyn::solver::MAX_AUTO_RECORD_FACTOR);
    assert_eq!(
        rows,
        a.record_cycles * m.grid.steps_per_mesh_period,
        "every step a row"
    );
    let span = metrics.record_end_s - metrics.record_start_s;
    assert!((span / m.reference_period_s - a.record_cycles as f64).abs() < 1e-6);
    assert_eq!(
        metrics.response.unwrap().periods as u64,
        a.record_cycles / 54,
        "the class is of the whole record"
    );
    // Periodic: the record as asked, and the run as without the setting.
    let auto = common::simulate(&common::model("calibrated", &sets("6")));
    let fixed = common::simulate(&common::model(
        "calibrated",
        &common::s(&["meshes.*.modification.rho_um=6"]),
    ));
    assert!(auto.auto_record.is_none());
    assert_eq!(auto.meshes[0].peak_kv, fixed.meshes[0].peak_kv);
    assert_eq!(auto.steps, fixed.steps);
    let refused = |extra: &str| {
        let path = common::scenario_path("calibrated");
        let out = common::geardyn(&[
            "run",
            path.to_str().unwrap(),
            "--set",
            "solver.record=\"auto\"",
            "--set",
            extra,
            "--formats",
            "none",
        ]);
        common::refused(&out, "solver.record")
    };
    assert!(refused("analysis.lyapunov=true").contains("choose one"));
    assert!(refused("solver.record_cycles=100000000").contains("16 x record_cycles"));
}

/// `output.section = "mesh:m3"`: the stored section is at every period of m3 (54/25 reference
/// cycles, 216 grid steps) instead of T_e, and its points are the trajectory's state there; the
/// class is still read at T_e; a mesh that does not exist or a grid whose step does not divide
/// the period is refused at the field.
#[test]
fn a_section_at_one_meshs_period() {
    let sets = common::s(&["output.section=\"mesh:m3\"", "solver.record_cycles=108"]);
    let m = common::model("calibrated", &sets);
    let lambda = common::series(&m, "m3_lambda");
    let mut sim = geardyn::solver::Simulation::new(&m).unwrap();
    let metrics = sim.run(&mut geardyn::solver::Discard).unwrap();
    let section = sim.section().unwrap();
    assert_eq!(section.period_steps, 216);
    assert_eq!(section.len() as u64, 108 * 25 / 54 + 1);
    let b = m.meshes[2].common.half_backlash_m;
    for (period, _, v) in section.points().take(section.len() - 1) {
        assert_eq!(v[4], lambda[period as usize * 216] - b, "period {period}");
    }
    // The class is the response's at T_e: two periods of 54 cycles.
    assert_eq!(metrics.response.unwrap().periods, 2);
    let path = common::scenario_path("calibrated");
    for (set, what) in [
        ("output.section=\"mesh:m9\"", "no mesh `m9`"),
        ("solver.steps_per_mesh_period=110", "a multiple of 25"),
    ] {
        let out = common::geardyn(&[
            "run",
            path.to_str().unwrap(),
            "--set",
            "output.section=\"mesh:m3\"",
            "--set",
            set,
            "--formats",
            "none",
        ]);
        common::refused(&out, what);
    }
}
