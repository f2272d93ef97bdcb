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
