//! `geardyn bench --campaign N`: the cost of a campaign of N short summary-only runs beyond
//! their simulations. Runs the campaign in a scratch folder (removed after) and reports per
//! run: the CPU and wall time beyond the simulations (as the runs timed them), the
//! files and folders the campaign leaves, the read and write system calls (Linux's
//! /proc/self/io) and the directory entries geardyn read. A benchmark: it asserts nothing.

use crate::outln;
use geardyn::campaign::{Campaign, CampaignOptions, Shard, run_campaign};
use std::path::{Path, PathBuf};

/// Cycles of each run: short runs, where the per-run overhead shows.
const DISCARD_CYCLES: u32 = 20;
const RECORD_CYCLES: u32 = 10;
/// The default base: the spur pair example (a run of a millisecond or two).
const DEFAULT_BASE: &str = "runs/examples/spur_pair.toml";

/// The campaign: `n` runs over the input torque, summary only.
fn campaign_text(base: &Path, n: u32) -> String {
    format!(
        "[campaign]\nname = \"bench\"\nbase = {base:?}\n\
         [set]\n\"solver.discard_cycles\" = {DISCARD_CYCLES}\n\"solver.record_cycles\" = {RECORD_CYCLES}\n\
         [output]\nformats = []\n\
         [[axis]]\nname = \"torque_Nm\"\nkeys = [\"operating.input_torque_Nm\"]\n\
         from = 100.0\nto = 300.0\nsteps = {n}\n",
        base = base.display().to_string()
    )
}

/// Read and write system calls of this process so far, where Linux exposes them.
fn syscalls() -> Option<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/self/io").ok()?;
    let field = |name: &str| -> Option<u64> {
        text.lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().parse().ok())
    };
    Some((field("syscr:")?, field("syscw:")?))
}

/// Files and folders below `dir` (itself not counted).
fn count_entries(dir: &Path) -> (u64, u64) {
    let (mut files, mut folders) = (0, 0);
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                folders += 1;
                stack.push(e.path());
            } else {
                files += 1;
            }
        }
    }
    (files, folders)
}

/// The simulations' own time in the campaign: the sum of its runs' `wall_time_s` (each
/// run's solver, timed by the solver), read back from summary.parquet. Measured inside the
/// campaign, it is paired with it: a simulation timed alone, at one point and at another
/// moment, differed from the campaign's mean by 20 % and more (another torque takes other
/// steps; this machine's neighbours change its speed).
fn simulation_time_s(out: &Path) -> anyhow::Result<f64> {
    let t = geardyn::archive::read_table(&out.join(geardyn::archive::names::SUMMARY_PARQUET))?;
    let name = geardyn::vocab::Column::Run(geardyn::vocab::RunMetric::WallTimeS).name();
    let col = t
        .column(&name)
        .ok_or_else(|| anyhow::anyhow!("summary.parquet has no {name} column"))?;
    Ok((0..col.len()).filter_map(|i| col.f64(i)).sum())
}

pub fn main(n: u32, jobs: usize, scenario: Option<PathBuf>) -> anyhow::Result<()> {
    let base = std::path::absolute(scenario.unwrap_or_else(|| PathBuf::from(DEFAULT_BASE)))?;
    let scratch =
        std::env::temp_dir().join(format!("geardyn-bench-campaign-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;
    let c = Campaign::from_str(&campaign_text(&base, n), "bench.toml", &scratch)?;
    let opts = CampaignOptions {
        out: scratch.join("out"),
        jobs,
        resume: false,
        quiet: true,
        shard: Shard::ALL,
        live: None,
    };
    let (entries0, calls0) = (geardyn::archive::dirs::dir_entries_read(), syscalls());
    let (wall_s, cpu_s) = super::bench::once(|| {
        run_campaign(&c, &opts)?;
        Ok(())
    })?;
    let entries = geardyn::archive::dirs::dir_entries_read() - entries0;
    let calls = calls0.zip(syscalls()).map(|(a, b)| (b.0 - a.0, b.1 - a.1));
    let (files, folders) = count_entries(&opts.out);
    let sim = simulation_time_s(&opts.out);
    let _ = std::fs::remove_dir_all(&scratch);
    let sim_s = sim? / f64::from(n);
    let workers = geardyn::campaign::worker_count(jobs) as f64;
    let per = |x: f64| x / f64::from(n);
    let ms = |s: f64| 1e3 * s;
    outln!(
        "campaign bench  {n} runs of {} ({DISCARD_CYCLES} + {RECORD_CYCLES} cycles, summary only), {workers} workers",
        base.display()
    )?;
    outln!(
        "wall            {wall_s:.2} s, {:.0} runs/s",
        f64::from(n) / wall_s
    )?;
    outln!(
        "CPU             {:.3} ms per run; its simulation {:.3} ms (the runs' own wall_time_s)",
        ms(per(cpu_s)),
        ms(sim_s)
    )?;
    outln!(
        "overhead        {:.3} ms CPU per run beyond the simulation; {:.3} ms wall per run and worker",
        ms(per(cpu_s) - sim_s),
        ms(per(wall_s * workers) - sim_s)
    )?;
    outln!(
        "files           {files} files and {folders} folders left: {:.2} per run",
        per((files + folders) as f64)
    )?;
    match calls {
        Some((r, w)) => outln!(
            "syscalls        {:.1} read and {:.1} write calls per run (/proc/self/io)",
            per(r as f64),
            per(w as f64)
        )?,
        None => outln!("syscalls        not exposed by this OS")?,
    }
    outln!(
        "dir entries     {entries} read: {:.2} per run",
        per(entries as f64)
    )?;
    Ok(())
}
