//! `geardyn bench`: wall and CPU time of the standard run, of one right-hand-side evaluation,
//! and of writing each output format. A benchmark, not a test: it reports numbers and asserts
//! nothing.

use super::{SetArgs, load_model, reference_scenario};
use crate::outln;
use geardyn::archive::format::{Format, Precision};
use geardyn::model::{Compiled, Model, Segment};
use geardyn::rerun::view::SeriesLayout;
use geardyn::run::{RunOptions, run_in_folder};
use geardyn::solver::{Isa, rhs};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file [default: runs/dong2016/reference.toml].
    scenario: Option<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    /// Timed repetitions of the standard run (the median is reported), 1 to 1000.
    #[arg(long, default_value_t = 15, value_parser = clap::value_parser!(u16).range(1..=MAX_REPEAT))]
    repeat: u16,
    /// Also time writing each output format (and all together) and report file sizes.
    #[arg(long)]
    formats: bool,
    /// Instead, run a campaign of N short summary-only runs (of SCENARIO, default the spur
    /// pair example) and report its cost per run beyond the simulations: CPU, wall, files,
    /// system calls, directory entries read.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=MAX_CAMPAIGN_RUNS))]
    campaign: Option<u32>,
    /// Parallel runs of --campaign (0: all cores).
    #[arg(long, default_value_t = 2, requires = "campaign")]
    jobs: usize,
}

/// The largest --campaign: a million runs, the upper case.
const MAX_CAMPAIGN_RUNS: i64 = 1_000_000;

/// More repetitions than this measure nothing a median of fewer would not (and each keeps
/// its timings in memory).
const MAX_REPEAT: i64 = 1000;

/// CPU time of this process so far, every thread, user and system [s]
/// (CLOCK_PROCESS_CPUTIME_ID: nanosecond resolution, unlike /proc's 10 ms ticks).
fn cpu_time_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid pointer it is given.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64
}

/// Median wall time and median CPU time of `f` over `n` repetitions (medians: this machine's
/// neighbours make single runs vary by 2x; the median of 10 is stable to about 10 %).
pub(super) fn timed(
    n: usize,
    mut f: impl FnMut() -> anyhow::Result<()>,
) -> anyhow::Result<(f64, f64)> {
    let (mut wall, mut cpu) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n.max(1) {
        let (w, c) = once(&mut f)?;
        wall.push(w);
        cpu.push(c);
    }
    Ok((median(wall), median(cpu)))
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    if let Some(n) = a.campaign {
        super::bench_campaign::main(n, a.jobs, a.scenario)?;
        return Ok(ExitCode::SUCCESS);
    }
    let path = a.scenario.unwrap_or_else(reference_scenario);
    let compiled = load_model(&path, &a.set.set)?;
    let model = &compiled.model;
    let repeat = usize::from(a.repeat);
    let _warm = geardyn::run::simulate(model)?;
    let mut last = None;
    let (sim_s, sim_cpu_s) = timed(repeat, || {
        last = Some(geardyn::run::simulate(model)?);
        Ok(())
    })?;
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
        model.meshes[model.reference_mesh].common.id,
        model.grid.steps_per_mesh_period,
        s.integrator
    )?;
    outln!(
        "steps           {} ({} rejected), {} rhs evaluations",
        m.steps,
        m.rejected_steps,
        m.rhs_evals
    )?;
    outln!(
        "wall time       median {:.2} ms over {} runs; CPU {:.1} ms per run",
        1e3 * sim_s,
        a.repeat.max(1),
        1e3 * sim_cpu_s
    )?;
    let baseline_s = isa_line(model, repeat)?.unwrap_or(sim_s);
    let bare = rhs_time_s(model)?;
    // The evaluation is timed in baseline code, so its share is of the baseline run.
    outln!(
        "rhs share       {:.0} % of the baseline run",
        100.0 * bare * m.rhs_evals as f64 / baseline_s
    )?;
    if a.formats {
        bench_formats(&compiled, repeat.clamp(3, 15))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Which instruction set the stepping loop ran on and, for AVX2, what the baseline code costs
/// against it: paired by repetition (one run of each), so the machine's drift cancels.
/// Returns the baseline run's median [s] when it was timed.
fn isa_line(model: &Model, repeat: usize) -> anyhow::Result<Option<f64>> {
    let isa = Isa::detect();
    if isa == Isa::Baseline {
        outln!("stepping loop   {} (no AVX2 on this CPU)", isa.name())?;
        return Ok(None);
    }
    let mut ratios = Vec::with_capacity(repeat);
    let mut base = Vec::with_capacity(repeat);
    for _ in 0..repeat.max(1) {
        let (fast, _) = once(|| Ok(geardyn::run::simulate_on(model, isa).map(drop)?))?;
        let (slow, _) = once(|| Ok(geardyn::run::simulate_on(model, Isa::Baseline).map(drop)?))?;
        ratios.push(slow / fast);
        base.push(slow);
    }
    let base = median(base);
    outln!(
        "stepping loop   {}; the baseline x86-64 code: median {:.2} ms, {:.2}x (the same \
         trajectory bit for bit)",
        isa.name(),
        1e3 * base,
        median(ratios)
    )?;
    Ok(Some(base))
}

/// One right-hand-side evaluation at the static state, without and with the excitation terms.
fn rhs_time_s(model: &Model) -> anyhow::Result<f64> {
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
    Ok(bare)
}

/// Wall and CPU time of one call of `f`.
pub(super) fn once(f: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<(f64, f64)> {
    let (t0, c0) = (Instant::now(), cpu_time_s());
    f()?;
    Ok((t0.elapsed().as_secs_f64(), cpu_time_s() - c0))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Wall and CPU time of `geardyn run` per format against the simulation alone, and file sizes.
///
/// Paired: every repetition times the simulation alone and then each format, and the write
/// CPU is the median of the per-repetition differences. This machine's neighbours change its
/// speed by 2x within a minute; timing the simulation in one block and the formats in another
/// put that drift into the ratio.
fn bench_formats(compiled: &Compiled, repeat: usize) -> anyhow::Result<()> {
    let dir = std::env::temp_dir().join(format!("geardyn-bench-{}", std::process::id()));
    let opts = |formats: &[Format], precision, rrd_layout| RunOptions {
        formats: formats.to_vec(),
        precision,
        rrd_layout,
        ..Default::default()
    };
    let (q, o) = (SeriesLayout::PerQuantity, SeriesLayout::PerOwner);
    let cases = [
        ("parquet", opts(&[Format::Parquet], Precision::F64, q)),
        ("parquet f32", opts(&[Format::Parquet], Precision::F32, q)),
        ("mcap", opts(&[Format::Mcap], Precision::F64, q)),
        ("rrd", opts(&[Format::Rrd], Precision::F64, q)),
        ("rrd by owner", opts(&[Format::Rrd], Precision::F64, o)),
        ("all three", opts(&Format::ALL, Precision::F64, q)),
    ];
    let mut sim_cpu = Vec::with_capacity(repeat);
    let mut write_cpu = vec![Vec::with_capacity(repeat); cases.len()];
    let mut wall = vec![Vec::with_capacity(repeat); cases.len()];
    let mut sizes = vec![0u64; cases.len()];
    for _ in 0..repeat {
        let (_, sim) = once(|| {
            geardyn::run::simulate(&compiled.model)?;
            Ok(())
        })?;
        sim_cpu.push(sim);
        for (i, (_, o)) in cases.iter().enumerate() {
            let (w, cpu) = once(|| {
                run_in_folder(compiled, &dir, o)?;
                Ok(())
            })?;
            write_cpu[i].push(cpu - sim);
            wall[i].push(w);
            sizes[i] = o
                .formats
                .iter()
                .map(|f| std::fs::metadata(dir.join(f.file_name())).map_or(0, |m| m.len()))
                .sum();
        }
    }
    let sim = median(sim_cpu);
    outln!(
        "{:<13} {:>9} {:>10} {:>9} {:>10} {:>10}",
        "format",
        "run [ms]",
        "write CPU",
        "x sim CPU",
        "size [MB]",
        "x parquet"
    )?;
    let parquet_size = sizes[0] as f64;
    for (i, (name, _)) in cases.iter().enumerate() {
        let write = median(std::mem::take(&mut write_cpu[i]));
        outln!(
            "{:<13} {:>9.1} {:>8.1}ms {:>9.2} {:>10.2} {:>10.2}",
            name,
            1e3 * median(std::mem::take(&mut wall[i])),
            1e3 * write,
            write / sim,
            sizes[i] as f64 / 1e6,
            sizes[i] as f64 / parquet_size
        )?;
    }
    outln!(
        "(write CPU: median over {repeat} repetitions of the run's CPU time with the file(s) minus \
         the simulation's alone in the same repetition; the simulation's median {:.1} ms)",
        1e3 * sim
    )?;
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
