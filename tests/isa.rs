//! The stepping loop is compiled twice, for baseline x86-64 and for AVX2 (`Simulation::run`
//! picks by CPU). Rust never contracts `a * b + c` into a fused multiply-add, so the two must
//! agree bit for bit: every channel of every recorded step, the metrics and the final state.
//! On a CPU without AVX2 both runs take the baseline code and the test passes trivially (it
//! says so).

use crate::common;

use geardyn::model::Model;
use geardyn::solver::{Isa, Simulation};

/// Every channel of every recorded step (as bits), the final state and the run's metrics.
fn run_bits(model: &Model, isa: Isa) -> (Vec<u64>, Vec<u64>, String) {
    let layout = geardyn::sample::ChannelLayout::of(model);
    let channels = layout.channels();
    let mut rows = Vec::new();
    let mut sim = Simulation::new(model).unwrap();
    let mut metrics = sim
        .run_on(isa, &mut |s: &geardyn::sample::Sample| {
            rows.extend(channels.iter().map(|c| s.value(c.source).to_bits()));
            Ok::<(), std::convert::Infallible>(())
        })
        .expect("run succeeds");
    let state = sim.state().iter().map(|x| x.to_bits()).collect();
    // Everything but the wall time, which differs by nature; as text, so NaN equals NaN and
    // every float is compared by its shortest round-trip digits (its bits).
    metrics.wall_time_s = 0.0;
    let metrics = format!("{metrics:?}");
    (rows, state, metrics)
}

fn assert_same(name: &str, model: &Model) {
    if Isa::detect() == Isa::Baseline {
        eprintln!("{name}: no AVX2 on this CPU, both runs take the baseline code");
    }
    let (rows_a, state_a, metrics_a) = run_bits(model, Isa::Avx2);
    let (rows_b, state_b, metrics_b) = run_bits(model, Isa::Baseline);
    assert!(!rows_a.is_empty(), "{name}: recorded rows");
    let first = rows_a.iter().zip(&rows_b).position(|(a, b)| a != b);
    assert_eq!(
        first, None,
        "{name}: first differing value (index over rows, then channels)"
    );
    assert_eq!(rows_a.len(), rows_b.len(), "{name}: rows");
    assert_eq!(state_a, state_b, "{name}: final state");
    assert_eq!(metrics_a, metrics_b, "{name}: metrics");
}

#[test]
fn avx2_and_baseline_loops_agree_bit_for_bit() {
    let short = common::s(&["solver.discard_cycles=20", "solver.record_cycles=10"]);
    // The wave with eq. (5) ramps and contact loss (events located inside steps), the per-pair
    // potential-energy pair with tip relief, and the adaptive integrator.
    let mut wave = short.clone();
    wave.push("meshes.*.modification.rho_um=8".into());
    assert_same("reference, rho 8 um", &common::model("reference", &wave));
    assert_same("spur pair", &common::example_model("spur_pair", &short));
    let mut dopri = short;
    dopri.push("solver.integrator=\"dopri5\"".into());
    assert_same("reference, dopri5", &common::model("reference", &dopri));
}
