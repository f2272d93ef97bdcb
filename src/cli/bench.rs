//! `geardyn bench`: wall time of the standard run and of one right-hand-side evaluation.
//! A benchmark, not a test: it reports numbers and asserts nothing.

use super::{SetArgs, load_model, reference_scenario};
use crate::outln;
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
    /// Also time writing each output format (and all together) and report file sizes.
    #[arg(long)]
    formats: bool,
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let path = a.scenario.unwrap_or_else(reference_scenario);
    let compiled = load_model(&path, &a.set.set)?;
    let model = &compiled.model;
    let _warm = geardyn::run::simulate(model)?;
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..a.repeat.max(1) {
        let t0 = Instant::now();
        last = Some(geardyn::run::simulate(model)?);
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let Some(m) = last else {
        anyhow::bail!("no repetition ran")
    };
    let s = &model.settings;
    outln!(
        "scenario        {} ({})",
        compiled.provenance.name,
        path.display()
    )?;
    outln!(
        "standard run    {} + {} cycles of {} at {} steps/cycle, {:?}",
        s.discard_cycles,
        s.record_cycles,
        model.meshes[model.reference_mesh].id,
        s.steps_per_mesh_period,
        s.integrator
    )?;
    outln!(
        "steps           {} ({} rejected), {} rhs evaluations",
        m.steps,
        m.rejected_steps,
        m.rhs_evals
    )?;
    outln!(
        "wall time       median {:.2} ms, min {:.2} ms, max {:.2} ms over {} runs",
        1e3 * times[times.len() / 2],
        1e3 * times[0],
        1e3 * times[times.len() - 1],
        times.len()
    )?;

    // One right-hand-side evaluation at the static state.
    let n = model.n_dof;
    let mut y = vec![0.0; 2 * n];
    y[..n].copy_from_slice(&model.static_solution()?);
    let segs: Vec<Segment> = model.meshes.iter().map(|m| m.segment_at(1e-7)).collect();
    let mut exc = vec![(0.0, 0.0); model.meshes.len()];
    let mut dy = vec![0.0; 2 * n];
    let evals = 2_000_000;
    let t0 = Instant::now();
    for i in 0..evals {
        let t = 1e-7 + i as f64 * 1e-9;
        rhs::excitations(&model.meshes, t, &mut exc);
        rhs::rhs(model, &segs, t, &exc, std::hint::black_box(&y), &mut dy);
    }
    let with_exc = t0.elapsed().as_secs_f64() / evals as f64;
    let t0 = Instant::now();
    for _ in 0..evals {
        rhs::rhs(model, &segs, 1e-7, &exc, std::hint::black_box(&y), &mut dy);
    }
    let bare = t0.elapsed().as_secs_f64() / evals as f64;
    std::hint::black_box(&dy);
    outln!(
        "rhs evaluation  {:.1} ns ({:.1} ns with the excitation terms)",
        bare * 1e9,
        with_exc * 1e9
    )?;
    outln!(
        "rhs share       {:.0} % of the run",
        100.0 * bare * m.rhs_evals as f64 / times[times.len() / 2]
    )?;
    if a.formats {
        bench_formats(&compiled, times[times.len() / 2], a.repeat.clamp(1, 5))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Wall time of `geardyn run` per format against the simulation alone, and file sizes.
fn bench_formats(
    compiled: &geardyn::model::Compiled,
    sim_s: f64,
    repeat: usize,
) -> anyhow::Result<()> {
    use geardyn::run::{Format, RunOptions, run_in_folder};
    let dir = std::env::temp_dir().join(format!("geardyn-bench-{}", std::process::id()));
    let cases: Vec<(String, Vec<Format>)> = Format::ALL
        .iter()
        .map(|f| (format!("{f:?}").to_lowercase(), vec![*f]))
        .chain([("all three".to_string(), Format::ALL.to_vec())])
        .collect();
    outln!(
        "{:<12} {:>10} {:>12} {:>10} {:>12}",
        "format",
        "run [ms]",
        "write [ms]",
        "x sim",
        "size [MB]"
    )?;
    let mut parquet_size = None;
    for (name, formats) in cases {
        let opts = RunOptions {
            formats: formats.clone(),
            ..Default::default()
        };
        let mut t = Vec::new();
        for _ in 0..repeat {
            let _ = std::fs::remove_dir_all(&dir);
            let t0 = Instant::now();
            run_in_folder(compiled, &dir, &opts)?;
            t.push(t0.elapsed().as_secs_f64());
        }
        t.sort_by(f64::total_cmp);
        let run_s = t[t.len() / 2];
        let size: u64 = formats
            .iter()
            .map(|f| std::fs::metadata(dir.join(f.file_name())).map_or(0, |m| m.len()))
            .sum();
        if formats == [Format::Parquet] {
            parquet_size = Some(size as f64);
        }
        let rel = parquet_size.map_or(String::new(), |p| {
            format!(" ({:.2}x parquet)", size as f64 / p)
        });
        outln!(
            "{:<12} {:>10.1} {:>12.1} {:>10.2} {:>12.2}{rel}",
            name,
            1e3 * run_s,
            1e3 * (run_s - sim_s),
            run_s / sim_s,
            size as f64 / 1e6
        )?;
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
