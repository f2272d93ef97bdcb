use super::SpectrumInput;
use geardyn::query::output::{OutputFormat, render_text, write_file};
use geardyn::query::{peak_kv, spectrum};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Subcommand)]
pub enum Command {
    /// Peak Kv per mesh and per stage of every run, with its axis values, and the optimum.
    PeakKv(PeakArgs),
    /// One-sided amplitude spectrum of trajectory columns, with mesh-frequency lines.
    Spectrum(SpectrumArgs),
    /// Where the response is periodic, subharmonic or not periodic over one axis: bands of
    /// consecutive runs of one class, per continuation direction.
    Responses(ResponsesArgs),
    /// The distribution of a metric over the random axes, per point of the fixed axes:
    /// quantiles, and with --above the probability of exceeding a limit.
    Quantiles(QuantilesArgs),
    /// Load-sharing coefficients of every branch mesh of every run (static, mean, max, min)
    /// and each stage's most loaded branch, with the axis values and response class.
    LoadSharing(LoadSharingArgs),
}

#[derive(clap::Args)]
pub struct LoadSharingArgs {
    /// Campaign or run directory.
    path: PathBuf,
    #[arg(long, value_enum, default_value_t = FormatArg::Table)]
    format: FormatArg,
    /// Write to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct QuantilesArgs {
    /// Campaign directory (a campaign with random axes).
    campaign: PathBuf,
    /// A numeric summary column (`m1_lsc_max`), or a stage's worst branch (`stage1_lsc_max`).
    #[arg(long)]
    metric: String,
    /// Quantiles to list, in (0, 1).
    #[arg(long, num_args = 1.., value_delimiter = ',', default_values_t = [0.05, 0.5, 0.95])]
    q: Vec<f64>,
    /// Also report the fraction of runs above this value, with its 95 % interval.
    #[arg(long)]
    above: Option<f64>,
    #[arg(long, value_enum, default_value_t = FormatArg::Table)]
    format: FormatArg,
    /// Write to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct ResponsesArgs {
    /// Campaign directory.
    campaign: PathBuf,
    /// The axis [default: the continuation axis, or the only axis].
    #[arg(long)]
    x: Option<String>,
    #[arg(long, value_enum, default_value_t = FormatArg::Table)]
    format: FormatArg,
    /// Write to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct PeakArgs {
    /// Campaign directories and/or run directories.
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// Group by these axes (the best peak of each group).
    #[arg(long, num_args = 1..)]
    by: Vec<String>,
    /// Sort by this column (ascending).
    #[arg(long)]
    sort: Option<String>,
    /// Recompute peaks from the trajectory files (output resolution, so it may miss the
    /// values just after stiffness jumps that the summaries include).
    #[arg(long)]
    from_trajectories: bool,
    /// Which peak the table lists and the optimum is taken on.
    #[arg(long, value_enum, default_value_t = StatArg::Max)]
    stat: StatArg,
    #[arg(long, value_enum, default_value_t = FormatArg::Table)]
    format: FormatArg,
    /// Write to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The peak statistic on the command line (the library's `PeakStat` knows no clap).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StatArg {
    /// The record's peak (`<mesh>_peak_kv`).
    Max,
    /// The 95th percentile of the per-mesh-cycle peaks (`<mesh>_peak_kv_p95`): settles where
    /// the response does not repeat.
    P95,
    /// Their median (`<mesh>_peak_kv_p50`).
    P50,
}

impl From<StatArg> for geardyn::vocab::PeakStat {
    fn from(s: StatArg) -> Self {
        use geardyn::vocab::PeakStat;
        match s {
            StatArg::Max => PeakStat::Max,
            StatArg::P95 => PeakStat::P95,
            StatArg::P50 => PeakStat::P50,
        }
    }
}

/// The result's format on the command line (the library's `OutputFormat` knows no clap).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    Table,
    Csv,
    Json,
    Parquet,
}

impl From<FormatArg> for OutputFormat {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Table => OutputFormat::Table,
            FormatArg::Csv => OutputFormat::Csv,
            FormatArg::Json => OutputFormat::Json,
            FormatArg::Parquet => OutputFormat::Parquet,
        }
    }
}

#[derive(clap::Args)]
pub struct SpectrumArgs {
    #[command(flatten)]
    input: SpectrumInput,
    /// Mesh harmonics listed per stage.
    #[arg(long, default_value_t = 3)]
    harmonics: usize,
    /// Other peaks listed per signal.
    #[arg(long, default_value_t = 5)]
    peaks: usize,
    /// table: the line report; csv, json, parquet: the full spectrum.
    #[arg(long, value_enum, default_value_t = FormatArg::Table)]
    format: FormatArg,
    #[arg(long)]
    out: Option<PathBuf>,
}

/// The table to a file, or (text formats) to standard output; notes on standard error unless
/// they are part of a text table.
fn emit(
    table: &geardyn::archive::Table,
    format: OutputFormat,
    out: Option<&Path>,
    notes: &[String],
) -> anyhow::Result<()> {
    let inline = if format == OutputFormat::Table {
        notes
    } else {
        &[]
    };
    match out {
        Some(p) => write_file(table, format, p, inline)?,
        None => std::io::stdout()
            .lock()
            .write_all(&render_text(table, format, inline)?)?,
    }
    if format != OutputFormat::Table {
        notes.iter().for_each(|n| geardyn::errln!("{n}"));
    }
    Ok(())
}

pub fn main(cmd: Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::PeakKv(a) => {
            let opts = peak_kv::Options {
                by: a.by,
                from_trajectories: a.from_trajectories,
                sort: a.sort,
                stat: a.stat.into(),
            };
            let (table, notes) = peak_kv::peak_kv(&a.paths, &opts)?;
            emit(&table, a.format.into(), a.out.as_deref(), &notes)?;
        }
        Command::Responses(a) => {
            let dir = &a.campaign;
            let manifest = geardyn::archive::read_manifest(dir)?;
            let summary =
                geardyn::archive::read_table(&dir.join(geardyn::archive::names::SUMMARY_PARQUET))?;
            let axes: Vec<String> = manifest.axes.iter().map(|x| x.name.clone()).collect();
            let x = geardyn::query::bifurcation::one_axis(&manifest, dir, a.x.as_deref())?;
            let table = geardyn::query::bifurcation::response_bands(&summary, &axes, &x)?;
            emit(&table, a.format.into(), a.out.as_deref(), &[])?;
        }
        Command::LoadSharing(a) => {
            let (table, notes) = geardyn::query::load_sharing::load_sharing(&a.path)?;
            emit(&table, a.format.into(), a.out.as_deref(), &notes)?;
        }
        Command::Quantiles(a) => {
            let opts = geardyn::query::quantiles::Options {
                metric: a.metric,
                quantiles: a.q,
                above: a.above,
            };
            let (table, notes) = geardyn::query::quantiles::quantiles(&a.campaign, &opts)?;
            emit(&table, a.format.into(), a.out.as_deref(), &notes)?;
        }
        Command::Spectrum(a) => {
            let opts = a.input.options(a.harmonics, a.peaks);
            let spectrum::SpectrumReport { table, notes, .. } =
                spectrum::spectrum(&a.input.run, &opts)?;
            let format = OutputFormat::from(a.format);
            if format == OutputFormat::Table {
                let text = notes.join("\n") + "\n";
                match a.out {
                    Some(p) => geardyn::archive::atomic::write(&p, text.as_bytes())?,
                    None => std::io::stdout().lock().write_all(text.as_bytes())?,
                }
            } else {
                emit(&table, a.format.into(), a.out.as_deref(), &notes)?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
