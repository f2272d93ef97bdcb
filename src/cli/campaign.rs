use geardyn::campaign::{self, Campaign, CampaignOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Expand a campaign into runs and run the incomplete ones in parallel.
    Run(RunArgs),
    /// Counts of done, failed and missing runs of a campaign directory.
    Status(StatusArgs),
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
    }
}

fn run(a: RunArgs) -> anyhow::Result<ExitCode> {
    let mut c =
        Campaign::load(&a.campaign).map_err(|e| anyhow::anyhow!("invalid campaign\n{e}"))?;
    if let Some(list) = &a.formats {
        c.output.formats = parse_formats(list)?;
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("geardyn-out").join(&c.name));
    let opts = CampaignOptions {
        out: out.clone(),
        jobs: a.jobs,
        resume: a.resume,
        quiet: a.quiet,
    };
    let r = campaign::run_campaign(&c, &opts)?;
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

fn parse_formats(list: &[String]) -> anyhow::Result<Vec<geardyn::run::Format>> {
    use clap::ValueEnum;
    if list.iter().any(|f| f == "none") {
        return Ok(Vec::new());
    }
    list.iter()
        .map(|f| {
            geardyn::run::Format::from_str(f, true).map_err(|_| {
                anyhow::anyhow!("--formats: unknown format `{f}` (parquet, mcap, rrd or none)")
            })
        })
        .collect()
}
