//! `geardyn bench`: wall time of the standard run and of one right-hand-side evaluation.
//! A benchmark, not a test: it reports numbers and asserts nothing.

use super::{SetArgs, load_model, reference_scenario};
use geardyn::model::Segment;
use geardyn::solver::rhs;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file [default: runs/dong2016/reference.toml].
    scenario: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    /// Timed repetitions of the standard run (the median is reported).
    #[arg(long, default_value_t = 15)]
    repeat: usize,
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let path = a.scenario.unwrap_or_else(reference_scenario);
    let model = load_model(&path, &a.set.set)?;
    let _warm = geardyn::run::simulate(&model)?;
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..a.repeat.max(1) {
        let t0 = Instant::now();
        last = Some(geardyn::run::simulate(&model)?);
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let m = last.expect("at least one repetition");
    let s = &model.settings;
    println!(
        "scenario        {} ({})",
        model.scenario.meta.name,
        path.display()
    );
    println!(
        "standard run    {} + {} cycles of {} at {} steps/cycle, {:?}",
        s.discard_cycles,
        s.record_cycles,
        model.meshes[model.reference_mesh].id,
        s.steps_per_mesh_period,
        s.integrator
    );
    println!(
        "steps           {} ({} rejected), {} rhs evaluations",
        m.steps, m.rejected_steps, m.rhs_evals
    );
    println!(
        "wall time       median {:.2} ms, min {:.2} ms, max {:.2} ms over {} runs",
        1e3 * times[times.len() / 2],
        1e3 * times[0],
        1e3 * times[times.len() - 1],
        times.len()
    );

    // One right-hand-side evaluation at the static state.
    let n = model.n_dof;
    let mut y = vec![0.0; 2 * n];
    y[..n].copy_from_slice(&model.static_solution());
    let segs: Vec<Segment> = model.meshes.iter().map(|m| m.segment_at(1e-7)).collect();
    let mut exc = vec![(0.0, 0.0); model.meshes.len()];
    let mut dy = vec![0.0; 2 * n];
    let evals = 2_000_000;
    let t0 = Instant::now();
    for i in 0..evals {
        let t = 1e-7 + i as f64 * 1e-9;
        rhs::excitations(&model.meshes, t, &mut exc);
        rhs::rhs(&model, &segs, t, &exc, std::hint::black_box(&y), &mut dy);
    }
    let with_exc = t0.elapsed().as_secs_f64() / evals as f64;
    let t0 = Instant::now();
    for _ in 0..evals {
        rhs::rhs(&model, &segs, 1e-7, &exc, std::hint::black_box(&y), &mut dy);
    }
    let bare = t0.elapsed().as_secs_f64() / evals as f64;
    std::hint::black_box(&dy);
    println!(
        "rhs evaluation  {:.1} ns ({:.1} ns with the excitation terms)",
        bare * 1e9,
        with_exc * 1e9
    );
    println!(
        "rhs share       {:.0} % of the run",
        100.0 * bare * m.rhs_evals as f64 / times[times.len() / 2]
    );
    Ok(ExitCode::SUCCESS)
}
