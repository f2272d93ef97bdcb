//! Subcommands. Each parses its arguments, calls the library, and prints for humans (or JSON).

mod bench;
mod campaign;
mod modes;
mod plot;
mod query;
mod run;

use clap::{Parser, Subcommand};
use geardyn::scenario::{self, Override};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "geardyn",
    version,
    about = "Nonlinear dynamics of gear transmissions, and simulation campaigns archived in open formats"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one scenario and write its trajectory and summary.
    Run(run::Args),
    /// Linearised natural frequencies (mean mesh stiffness, no backlash).
    Modes(modes::Args),
    /// Time the standard run and one right-hand-side evaluation.
    Bench(bench::Args),
    /// Scenario matrices: run in parallel, resume, status.
    #[command(subcommand)]
    Campaign(campaign::Command),
    /// Answers from the archive: peak Kv, spectra.
    #[command(subcommand)]
    Query(query::Command),
    /// Figures: Kv time series, peak-Kv contour maps, spectra (PNG or SVG).
    #[command(subcommand)]
    Plot(plot::Command),
}

pub fn dispatch(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run(a) => run::main(a),
        Command::Modes(a) => modes::main(a),
        Command::Bench(a) => bench::main(a),
        Command::Campaign(c) => campaign::main(c),
        Command::Query(c) => query::main(c),
        Command::Plot(c) => plot::main(c),
    }
}

/// `--set KEY=VALUE`, repeatable.
#[derive(clap::Args, Clone)]
pub struct SetArgs {
    /// Override a scenario field by its dotted path, e.g. meshes.m1.modification.rho_um=9;
    /// `*` matches every key of a table (meshes.*.modification.rho_um=6).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_override)]
    pub set: Vec<Override>,
}

fn parse_override(s: &str) -> Result<Override, String> {
    s.parse()
}

/// Load, override, validate and compile a scenario; input errors are printed in full.
pub fn load_model(path: &Path, overrides: &[Override]) -> anyhow::Result<geardyn::model::Model> {
    let loaded =
        scenario::load(path, overrides).map_err(|e| anyhow::anyhow!("invalid scenario\n{e}"))?;
    geardyn::model::compile(&loaded)
}

pub fn reference_scenario() -> PathBuf {
    PathBuf::from("runs/dong2016/reference.toml")
}

/// What a spectrum is taken of: shared by `query spectrum` and `plot spectrum`.
#[derive(clap::Args)]
pub struct SpectrumInput {
    /// Run directory (or its trajectory.parquet).
    pub run: PathBuf,
    /// Trajectory columns [default: every <mesh>_kv].
    #[arg(long, num_args = 1..)]
    pub signal: Vec<String>,
    #[arg(long, value_enum, default_value_t = geardyn::analysis::spectrum::Window::Hann)]
    pub window: geardyn::analysis::spectrum::Window,
    /// Welch averaging over this many equal segments.
    #[arg(long, default_value_t = 1)]
    pub segments: usize,
    /// Start of the analysed window [s].
    #[arg(long)]
    pub from: Option<f64>,
    /// End of the analysed window [s].
    #[arg(long)]
    pub to: Option<f64>,
}

impl SpectrumInput {
    pub fn options(&self, harmonics: usize, peaks: usize) -> geardyn::query::spectrum::Options {
        geardyn::query::spectrum::Options {
            signals: self.signal.clone(),
            window: self.window,
            segments: self.segments,
            from_s: self.from,
            to_s: self.to,
            harmonics,
            peaks,
        }
    }
}

/// `--formats parquet,mcap,rrd` (or `none`: summaries only).
pub fn parse_formats(list: &[String]) -> anyhow::Result<Vec<geardyn::run::Format>> {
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
