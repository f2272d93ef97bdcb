//! The RK4 grid stays within its stability limit on the train's highest mode (issue 21, part
//! 0): at low speed the mesh period is long, and 100 steps per period would put omega h beyond
//! RK4's 2.83, where the run reports made-up numbers or "diverged". The grid then takes more
//! steps, says so, and agrees with dopri5 and with step halving; at the standard speed it is as
//! asked.

use crate::common;
use geardyn::model::{MAX_OMEGA_H, Model, StepChoice};

/// Peak Kv per mesh.
fn peaks(model: &Model) -> Vec<f64> {
    common::simulate(model)
        .meshes
        .iter()
        .map(|m| m.peak_kv)
        .collect()
}

/// The largest relative difference of two peak lists.
fn worst(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs())
        .fold(0.0, f64::max)
}

/// Peak Kv agreement at low speed: RK4 on its stable grid against dopri5 (1e-8 relative
/// tolerance) and against RK4 on twice the grid. Bound: 1 % (the issue's), which the
/// calibrated set meets with 0.1 % and the example pair with 0.01 %.
const AGREEMENT: f64 = 0.01;

fn check_low_speed(make: &dyn Fn(&[String]) -> Model, name: &str) {
    for rpm in [300.0, 100.0] {
        let speed = format!("operating.input_speed_rpm={rpm}");
        let rk4 = make(std::slice::from_ref(&speed));
        let StepChoice::Stability { requested, .. } = rk4.grid.choice else {
            panic!("{name} at {rpm} rpm: the grid should need more steps than asked");
        };
        let steps = rk4.grid.steps_per_mesh_period;
        assert!(steps > requested);
        let omega_h = rk4.highest_mode_rad_s() * rk4.grid_step_s();
        assert!(omega_h <= MAX_OMEGA_H, "{name}: omega h = {omega_h}");
        let dopri = make(&[speed.clone(), "solver.integrator=\"dopri5\"".into()]);
        let halved = make(&[speed, format!("solver.steps_per_mesh_period={}", 2 * steps)]);
        let (p, d, h) = (peaks(&rk4), peaks(&dopri), peaks(&halved));
        assert!(
            worst(&p, &d) < AGREEMENT,
            "{name} at {rpm} rpm: rk4 {p:?}, dopri5 {d:?}"
        );
        assert!(
            worst(&p, &h) < AGREEMENT,
            "{name} at {rpm} rpm: {p:?}, halved {h:?}"
        );
    }
}

#[test]
fn low_speeds_take_a_stable_step_and_agree_with_dopri5_and_step_halving() {
    check_low_speed(&|sets| common::model("calibrated", sets), "calibrated");
    check_low_speed(
        &|sets| common::example_model("spur_pair", sets),
        "spur pair",
    );
}

#[test]
fn the_standard_run_keeps_the_grid_it_asks_for() {
    for name in ["reference", "calibrated"] {
        let m = common::model(name, &[]);
        assert_eq!(m.grid.choice, StepChoice::Requested, "{name}");
        assert_eq!(m.grid.steps_per_mesh_period, 100);
        assert!(
            m.highest_mode_rad_s() * m.grid_step_s() < 0.3 * MAX_OMEGA_H,
            "{name}: far inside"
        );
    }
    // dopri5 controls its own step: its grid is only the output's.
    let d = common::model(
        "calibrated",
        &common::s(&[
            "operating.input_speed_rpm=100",
            "solver.integrator=\"dopri5\"",
        ]),
    );
    assert_eq!(d.grid.choice, StepChoice::Requested);
}

#[test]
fn a_low_speed_sweep_shows_no_spurious_resonance() {
    // 200 to 1000 rpm on the calibrated set: with 100 steps per period the points below about
    // 475 rpm were unstable (m1 peak Kv 16.65 at 300 rpm, 53 % separated). Every point is now
    // a quasi-static 2.0 to 2.3.
    for rpm in (200..=1000).step_by(200) {
        let m = common::model("calibrated", &[format!("operating.input_speed_rpm={rpm}")]);
        let r = common::simulate(&m);
        for mesh in &r.meshes {
            assert!(
                mesh.peak_kv > 1.7 && mesh.peak_kv < 2.4 && mesh.separation_fraction == 0.0,
                "{rpm} rpm {}: peak Kv {}, separated {}",
                mesh.id,
                mesh.peak_kv,
                mesh.separation_fraction
            );
        }
    }
}

#[test]
fn the_highest_mode_bounds_every_mode() {
    let m = common::model("calibrated", &[]);
    let top = geardyn::model::modes::modes(&m)
        .unwrap()
        .iter()
        .map(|x| x.frequency_hz)
        .fold(0.0, f64::max);
    // With every mesh at its stiffest (k_double here) the top mode can only rise.
    let highest_hz = m.highest_mode_rad_s() / std::f64::consts::TAU;
    assert!(
        highest_hz >= top && highest_hz < 1.2 * top,
        "{highest_hz} vs {top}"
    );
}

/// A run that reports its progress stops and resumes its loop between chunks: its results are
/// those of the uninterrupted run bit for bit (every metric but the wall time, every recorded
/// sample), with RK4 and with dopri5, and the reports rise to 1. Only dopri5's count of
/// right-hand-side evaluations grows: each resumption evaluates the first stage afresh (the
/// same value its first-same-as-last reuse held), at most once per chunk.
#[test]
fn progress_reports_leave_the_run_bit_identical() {
    use geardyn::solver::Simulation;
    for sets in [
        vec!["solver.record_cycles=30".to_string()],
        vec![
            "solver.record_cycles=10".to_string(),
            "solver.integrator=\"dopri5\"".to_string(),
        ],
    ] {
        let model = common::model("reference", &sets);
        let record = |progress: bool| {
            let mut sim = Simulation::new(&model).unwrap();
            let shares = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
            if progress {
                let s = shares.clone();
                sim.set_progress(Box::new(move |f| s.lock().unwrap().push(f)));
            }
            let mut kv = Vec::new();
            let mut metrics = sim
                .run(&mut |s: &geardyn::sample::Sample| {
                    kv.push(s.meshes[0].kv.to_bits());
                    Ok::<(), std::convert::Infallible>(())
                })
                .unwrap();
            metrics.wall_time_s = 0.0;
            let evals = std::mem::take(&mut metrics.rhs_evals);
            let shares = shares.lock().unwrap().clone();
            (format!("{metrics:?}"), kv, shares, evals)
        };
        let (plain, chunked) = (record(false), record(true));
        assert_eq!(plain.0, chunked.0, "{sets:?}: metrics differ");
        let extra = chunked.3 - plain.3;
        let dopri = sets.iter().any(|s| s.contains("dopri5"));
        assert!(
            extra
                <= if dopri {
                    geardyn::solver::PROGRESS_CHUNKS
                } else {
                    0
                },
            "{sets:?}: {extra} more evaluations"
        );
        assert!(plain.1 == chunked.1, "{sets:?}: the samples differ");
        let shares = chunked.2;
        assert_eq!(
            shares.len() as u64,
            geardyn::solver::PROGRESS_CHUNKS,
            "{sets:?}"
        );
        assert!(shares.windows(2).all(|w| w[0] < w[1]) && shares.last() == Some(&1.0));
    }
}
