use geardyn::campaign::{self, Campaign, CampaignOptions, Shard};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Expand a campaign into runs and run the incomplete ones in parallel.
    Run(RunArgs),
    /// Counts of done, failed and missing runs of a campaign directory.
    Status(StatusArgs),
    /// Build summary.parquet and manifest.json from the runs of all shards.
    Merge(StatusArgs),
    /// Write (and with --submit, submit) a Slurm array job, one shard per task, and a merge job.
    Slurm(SlurmArgs),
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
    #[arg(long, default_value_t = 0)]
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
}

#[derive(clap::Args)]
pub struct StatusArgs {
    /// Campaign directory.
    dir: PathBuf,
    /// List the missing run ids.
    #[arg(long)]
    list: bool,
}

pub fn main(cmd: Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Run(a) => run(a),
        Command::Status(a) => status(a),
        Command::Merge(a) => merge(a),
        Command::Slurm(a) => slurm(a),
    }
}

fn run(a: RunArgs) -> anyhow::Result<ExitCode> {
    let mut c =
        Campaign::load(&a.campaign).map_err(|e| anyhow::anyhow!("invalid campaign\n{e}"))?;
    if let Some(list) = &a.formats {
        c.output.formats = super::parse_formats(list)?;
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("geardyn-out").join(&c.name));
    let shard = match a.shard.as_deref() {
        None => Shard::ALL,
        Some("auto") => geardyn::campaign::shard::from_slurm(|v| std::env::var(v).ok())?,
        Some(s) => s.parse()?,
    };
    let opts = CampaignOptions {
        out: out.clone(),
        jobs: a.jobs,
        resume: a.resume,
        quiet: a.quiet,
        shard,
    };
    let r = campaign::run_campaign(&c, &opts)?;
    if shard != Shard::ALL {
        println!(
            "{} shard {shard}: {} ok, {} failed, {} missing; {} run now in {:.1} s (merge with `geardyn campaign merge {}`)",
            c.name,
            r.counts.ok,
            r.counts.failed,
            r.counts.missing,
            r.ran,
            r.wall_time_s,
            out.display()
        );
        return Ok(if r.counts.failed > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        });
    }
    println!(
        "{}: {} runs ({} ok, {} failed, {} missing); {} run now in {:.1} s",
        c.name,
        c.points.len(),
        r.counts.ok,
        r.counts.failed,
        r.counts.missing,
        r.ran,
        r.wall_time_s
    );
    println!("wrote {}/summary.parquet", out.display());
    if r.counts.failed > 0 {
        eprintln!(
            "some runs failed: see the `error` column of summary.parquet or `geardyn campaign status {}`",
            out.display()
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn status(a: StatusArgs) -> anyhow::Result<ExitCode> {
    let (m, counts, missing) = campaign::status(&a.dir)?;
    println!(
        "campaign  {} ({} runs, geardyn {})",
        m.campaign, m.run_count, m.geardyn_version
    );
    println!("done      {}", counts.ok);
    println!("failed    {}", counts.failed);
    println!("missing   {}", counts.missing);
    if a.list && !missing.is_empty() {
        println!("missing runs: {}", missing.join(" "));
    }
    Ok(if counts.missing == 0 && counts.failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn merge(a: StatusArgs) -> anyhow::Result<ExitCode> {
    let (counts, missing) = campaign::merge(&a.dir)?;
    println!(
        "merged {}: {} ok, {} failed, {} missing; wrote {}/summary.parquet",
        a.dir.display(),
        counts.ok,
        counts.failed,
        counts.missing,
        a.dir.display()
    );
    if !missing.is_empty() {
        eprintln!(
            "missing runs (rerun their shards, or `geardyn campaign run` into this directory): {}",
            missing.join(" ")
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

fn slurm(a: SlurmArgs) -> anyhow::Result<ExitCode> {
    use geardyn::campaign::slurm::{SlurmOptions, submit, write_scripts};
    let c = Campaign::load(&a.campaign).map_err(|e| anyhow::anyhow!("invalid campaign\n{e}"))?;
    let opts = SlurmOptions {
        out: a.out.clone(),
        tasks: a.tasks,
        partition: a.partition,
        time: a.time,
        cpus: a.cpus,
    };
    let scripts = write_scripts(&c, &a.campaign, &opts)?;
    println!(
        "wrote {} and {}",
        scripts.array.display(),
        scripts.merge.display()
    );
    if a.submit {
        let (array, merge) = submit(&scripts)?;
        println!(
            "submitted array job {array} ({} tasks) and merge job {merge} (afterok:{array})",
            a.tasks
        );
    } else {
        println!(
            "submit: jid=$(sbatch --parsable {}) && sbatch --dependency=afterok:$jid {}",
            scripts.array.display(),
            scripts.merge.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
