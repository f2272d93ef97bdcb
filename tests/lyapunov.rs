//! The largest Lyapunov exponent (issue 21, part 5): the decay rate of the slowest mode for a
//! linear train, negative for the periodic Dong cases, positive for the non-periodic one; and
//! asking for it leaves the run itself unchanged.

use crate::common;
use geardyn::metrics::RunMetrics;
use geardyn::model::Model;
use geardyn::solver::lyapunov::Lyapunov;

fn with_lyapunov(model: &Model) -> (RunMetrics, Lyapunov) {
    let m = common::simulate(model);
    let l = m.lyapunov.expect("asked for");
    (m, l)
}

fn dong(name: &str, rho_um: f64, extra: &[&str]) -> Model {
    let mut sets = common::s(&["analysis.lyapunov=true", "solver.record_cycles=540"]);
    sets.push(format!("meshes.*.modification.rho_um={rho_um}"));
    sets.extend(extra.iter().map(|s| s.to_string()));
    common::model(name, &sets)
}

#[test]
fn a_linear_train_decays_at_its_slowest_modes_rate() {
    // The single pair has constant stiffness and stays in contact: linear, time-invariant.
    let m = common::model_from_str(
        common::trains::SINGLE_PAIR,
        &common::s(&["analysis.lyapunov=true", "solver.record_cycles=2000"]),
    );
    let slowest = geardyn::model::modes::modes(&m)
        .unwrap()
        .iter()
        .filter_map(|md| {
            md.damping_ratio
                .map(|z| -z * std::f64::consts::TAU * md.frequency_hz)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let (_, l) = with_lyapunov(&m);
    // 5 %: two modes of nearly the same rate (axial and lateral, -0.049 1/s) share the
    // separation, and 0.8 s of record is 3 of their periods.
    assert!(
        (l.exponent_per_s - slowest).abs() < 0.05 * slowest.abs(),
        "{l:?} against {slowest}"
    );
    assert_eq!(
        l.intervals, 2000,
        "one per reference mesh period of the record"
    );
}

#[test]
fn periodic_dong_cases_are_stable_and_the_unmodified_set_is_chaotic() {
    for (name, rho, extra) in [
        ("reference", 9.0, &[][..]),
        ("calibrated", 6.0, &[][..]),
        ("calibrated", 6.0, &["solver.integrator=\"dopri5\""][..]),
    ] {
        let (m, l) = with_lyapunov(&dong(name, rho, extra));
        assert_eq!(m.response.unwrap().class.name(), "periodic");
        // Both halves negative: the estimate has converged in sign (measured: -26.6 and
        // -32.9 1/s, the halves within 2 % of each other).
        for x in [
            l.exponent_per_s,
            l.first_half_per_s.unwrap(),
            l.second_half_per_s.unwrap(),
        ] {
            assert!(x < -10.0, "{name} rho {rho} {extra:?}: {l:?}");
        }
    }
    let (m, l) = with_lyapunov(&dong("calibrated", 0.0, &[]));
    assert_eq!(m.response.unwrap().class.name(), "non_periodic");
    // Measured 741 1/s (666 and 815 over the halves): the separation grows by e every 1.3 ms,
    // three mesh periods.
    for x in [
        l.exponent_per_s,
        l.first_half_per_s.unwrap(),
        l.second_half_per_s.unwrap(),
    ] {
        assert!(x > 100.0, "{l:?}");
    }
}

#[test]
fn the_twin_does_not_change_the_run() {
    let on = dong("calibrated", 6.0, &["solver.record_cycles=108"]);
    let sets = common::s(&["solver.record_cycles=108", "meshes.*.modification.rho_um=6"]);
    let off = common::model("calibrated", &sets);
    let (a, _) = with_lyapunov(&on);
    let b = common::simulate(&off);
    assert!(b.lyapunov.is_none());
    for (x, y) in a.meshes.iter().zip(&b.meshes) {
        assert_eq!(x.peak_kv, y.peak_kv);
        assert_eq!(x.rms_kv, y.rms_kv);
    }
    assert_eq!(a.steps, b.steps);
    assert_eq!(a.response, b.response);
}
