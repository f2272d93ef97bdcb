use super::WorkArgs;
use crate::outln;
use geardyn::campaign::{self, Campaign, CampaignOptions, Shard};
use geardyn::work::Work;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Expand a campaign into runs and run the incomplete ones in parallel.
    Run(RunArgs),
    /// Counts of done, failed and missing runs of a campaign directory.
    Status(StatusArgs),
    /// Build summary.parquet and manifest.json from the runs of all shards.
    Merge(MergeArgs),
    /// Write (and with --submit, submit) a Slurm array job, one shard per task, and a merge job.
    Slurm(SlurmArgs),
    /// Print the resolved scenario of one run (base.toml with the run's overrides).
    Scenario(ScenarioArgs),
}

#[derive(clap::Args)]
pub struct ScenarioArgs {
    /// Campaign directory.
    dir: PathBuf,
    /// Run id, e.g. r00042.
    run_id: String,
}

#[derive(clap::Args)]
pub struct SlurmArgs {
    /// Campaign file (TOML).
    campaign: PathBuf,
    /// Campaign directory, on a filesystem every node sees.
    #[arg(long)]
    out: PathBuf,
    /// Array tasks = shards.
    #[arg(long)]
    tasks: usize,
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per task, in sbatch's format (e.g. 02:00:00).
    #[arg(long)]
    time: Option<String>,
    /// CPUs per task (the runs of a shard run in parallel on them).
    #[arg(long, default_value_t = 1)]
    cpus: usize,
    /// Submit with sbatch: the array, then the merge with --dependency=afterok.
    #[arg(long)]
    submit: bool,
}

#[derive(clap::Args)]
pub struct RunArgs {
    /// Campaign file (TOML).
    campaign: PathBuf,
    /// Campaign directory [default: geardyn-out/<campaign name>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Parallel runs [default: all cores].
    #[arg(long, default_value_t = 0, hide_default_value = true)]
    jobs: usize,
    /// Resume an existing campaign directory (re-running into one resumes as well).
    #[arg(long)]
    resume: bool,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
    /// Run only shard K of N (K in 0..N-1), or `auto` inside a Slurm array job.
    #[arg(long)]
    shard: Option<String>,
    /// Trajectory formats per run, comma-separated (overrides the file's [output] formats;
    /// `none` for summaries only).
    #[arg(long, value_delimiter = ',')]
    formats: Option<Vec<String>>,
    /// Floating-point precision of the trajectory files (overrides [output] precision).
    #[arg(long, value_enum)]
    precision: Option<super::PrecisionArg>,
    #[command(flatten)]
    work: WorkArgs,
    #[command(flatten)]
    live: super::LiveArgs,
}

#[derive(clap::Args)]
pub struct StatusArgs {
    /// Campaign directory.
    dir: PathBuf,
    /// List the missing run ids.
    #[arg(long)]
    list: bool,
    /// List the failed runs, each with its error.
    #[arg(long)]
    failed: bool,
}

#[derive(clap::Args)]
pub struct MergeArgs {
    /// Campaign directory.
    dir: PathBuf,
}

pub fn main(cmd: Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Run(a) => run(a),
        Command::Status(a) => status(a),
        Command::Merge(a) => merge(a),
        Command::Slurm(a) => slurm(a),
        Command::Scenario(a) => scenario(a),
    }
}

fn load(path: &std::path::Path) -> anyhow::Result<Campaign> {
    Campaign::load(path).map_err(|e| anyhow::anyhow!("invalid campaign\n{e}"))
}

/// The work of every point of `c` (estimated from its first and last point), checked.
fn check_work(c: &Campaign, work: &WorkArgs) -> anyhow::Result<()> {
    let per_run = [c.points.first(), c.points.last()]
        .into_iter()
        .flatten()
        .filter_map(|p| c.point_scenario(p).ok())
        .map(|v| {
            let m = geardyn::model::compile(v).model;
            Work::of_run(&m, &c.output.formats, c.output.every, c.output.precision)
        })
        .max_by_key(|w| w.steps)
        .unwrap_or_default();
    work.check(&per_run.times(c.points.len() as u64))
}

fn scenario(a: ScenarioArgs) -> anyhow::Result<ExitCode> {
    let (_, c) = campaign::read_archive(&a.dir)?;
    let p = c.points.iter().find(|p| p.id == a.run_id).ok_or_else(|| {
        anyhow::anyhow!(
            "{}: no run {} (runs {} to {})",
            a.dir.display(),
            a.run_id,
            c.points[0].id,
            c.points[c.points.len() - 1].id
        )
    })?;
    let text = c.point_text(p).map_err(|e| anyhow::anyhow!("{e}"))?;
    if let Some(note) = chain_note(&c, &a.dir, p) {
        outln!("{note}")?;
    }
    outln!("{text}")?;
    Ok(ExitCode::SUCCESS)
}

/// For a point of a continuation chain, TOML comments saying how it started (as its summary
/// recorded it) and how to reproduce it alone: run at rest, a continued point differs.
fn chain_note(c: &Campaign, dir: &std::path::Path, p: &campaign::RunPoint) -> Option<String> {
    use geardyn::archive::chain_state::ChainOrigin;
    let (_, pos) = p.chain?;
    let run_dir = c.run_dir(dir, p);
    let recorded = geardyn::archive::read_run_summary(&run_dir)
        .ok()
        .flatten()
        .and_then(|s| s.chain)
        .map(|l| l.origin);
    let head = format!(
        "# {}: point {pos} of a continuation chain{}.",
        p.id,
        p.direction
            .map(|d| format!(" ({})", d.name()))
            .unwrap_or_default()
    );
    let body = match (pos, recorded) {
        (0, _) | (_, Some(ChainOrigin::First)) => {
            "# It starts at rest, as this scenario does when run alone.".to_string()
        }
        (_, Some(ChainOrigin::AfterFailure { run_id })) => format!(
            "# It started at rest, because its predecessor {run_id} failed: run alone, it is the same."
        ),
        (_, recorded) => {
            let prev = &c.points[p.index - 1];
            let state = c
                .run_dir(dir, prev)
                .join(geardyn::archive::names::STATE_FILE);
            let how = recorded.map_or("will start (it has not run yet)".into(), |o| {
                format!("started {o}")
            });
            format!(
                "# It {how}, not at rest: run alone, it starts at rest and gives another result.\n\
                 # To reproduce it: geardyn run THIS.toml --start-state {}",
                state.display()
            )
        }
    };
    Some(format!("{head}\n{body}"))
}

fn run(a: RunArgs) -> anyhow::Result<ExitCode> {
    let mut c = load(&a.campaign)?;
    if let Some(list) = &a.formats {
        c.output.formats = super::parse_formats(list)?;
    }
    if let Some(p) = a.precision {
        c.output.precision = p.into();
    }
    // The name was validated: the default folder stays below geardyn-out/.
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("geardyn-out").join(&c.name));
    let shard = match a.shard.as_deref() {
        None => Shard::ALL,
        Some("auto") => geardyn::campaign::shard::from_slurm(|v| std::env::var(v).ok())
            .map_err(anyhow::Error::msg)?,
        Some(s) => s.parse().map_err(anyhow::Error::msg)?,
    };
    let opts = CampaignOptions {
        out,
        jobs: a.jobs,
        resume: a.resume,
        quiet: a.quiet,
        shard,
        live: a.live.live()?,
    };
    run_loaded(&c, &opts, &a.work)
}

/// Run a campaign already loaded (`campaign run`, `sweep`), after the work check, and report.
pub(super) fn run_loaded(
    c: &Campaign,
    opts: &CampaignOptions,
    work: &WorkArgs,
) -> anyhow::Result<ExitCode> {
    check_work(c, work)?;
    let (out, shard) = (&opts.out, opts.shard);
    let r = campaign::run_campaign(c, opts)?;
    for note in &r.redone {
        geardyn::errln!("redone: {note}");
    }
    if r.busy > 0 {
        geardyn::errln!(
            "{} run(s) were being written by another process and were left to it",
            r.busy
        );
    }
    if shard != Shard::ALL {
        outln!(
            "{} shard {shard}: {} ok, {} failed, {} missing; this call ran {} in {:.1} s (merge with `geardyn campaign merge {}`)",
            c.name,
            r.counts.ok,
            r.counts.failed,
            r.counts.missing,
            r.ran,
            r.wall_time_s,
            out.display()
        )?;
        return Ok(if r.counts.failed > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        });
    }
    outln!(
        "{}: {} runs ({} ok, {} failed, {} missing); this call ran {} in {:.1} s",
        c.name,
        c.points.len(),
        r.counts.ok,
        r.counts.failed,
        r.counts.missing,
        r.ran,
        r.wall_time_s
    )?;
    outln!("wrote {}/summary.parquet", out.display())?;
    if r.counts.failed > 0 {
        geardyn::errln!(
            "some runs failed: `geardyn campaign status --failed {}` lists them with their errors (also the `error` column of summary.parquet)",
            out.display()
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn status(a: StatusArgs) -> anyhow::Result<ExitCode> {
    let (m, counts, missing) = campaign::status(&a.dir)?;
    outln!(
        "campaign  {} ({} runs, geardyn {})",
        m.campaign,
        m.run_count,
        m.geardyn_version
    )?;
    outln!("done      {}", counts.ok)?;
    outln!("failed    {}", counts.failed)?;
    outln!("missing   {}", counts.missing)?;
    if a.list && !missing.is_empty() {
        outln!("missing runs: {}", missing.join(" "))?;
    }
    if a.failed {
        for (id, error) in campaign::failed_runs(&a.dir)? {
            outln!("failed {id}: {error}")?;
        }
    }
    Ok(if counts.missing == 0 && counts.failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn merge(a: MergeArgs) -> anyhow::Result<ExitCode> {
    let campaign::Merged {
        counts,
        missing,
        rebuilt_manifest,
    } = campaign::merge(&a.dir)?;
    if let Some(why) = rebuilt_manifest {
        geardyn::errln!(
            "note: manifest.json was rebuilt from campaign.toml, base.toml and the runs ({why})"
        );
    }
    outln!(
        "merged {}: {} ok, {} failed, {} missing; wrote {}/summary.parquet",
        a.dir.display(),
        counts.ok,
        counts.failed,
        counts.missing,
        a.dir.display()
    )?;
    if !missing.is_empty() {
        geardyn::errln!(
            "missing runs (rerun their shards, or `geardyn campaign run` into this directory): {}",
            missing.join(" ")
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn slurm(a: SlurmArgs) -> anyhow::Result<ExitCode> {
    use geardyn::campaign::slurm::{SlurmOptions, submit, write_scripts};
    let c = load(&a.campaign)?;
    let opts = SlurmOptions {
        out: a.out.clone(),
        tasks: a.tasks,
        partition: a.partition,
        time: a.time,
        cpus: a.cpus,
    };
    let scripts = write_scripts(&c, &a.campaign, &opts)?;
    outln!(
        "wrote {} and {}",
        scripts.array.display(),
        scripts.merge.display()
    )?;
    if a.submit {
        let (array, merge) = submit(&scripts).map_err(anyhow::Error::msg)?;
        outln!(
            "submitted array job {array} ({} tasks) and merge job {merge} (afterok:{array})",
            a.tasks
        )?;
    } else {
        outln!(
            "submit: jid=$(sbatch --parsable {}) && sbatch --dependency=afterok:$jid {}",
            scripts.array.display(),
            scripts.merge.display()
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
