//! Subcommands. Each parses its arguments, calls the library, and prints for humans (or JSON).
//! Output goes through [`outln!`], which returns the write error: a closed pipe (`geardyn ...
//! | head`) ends the program cleanly, as in ripgrep.

mod bench;
mod bench_campaign;
mod campaign;
mod modes;
mod plot;
mod query;
mod run;
mod share;
mod ste;
mod sweep;
mod view;

use clap::{Parser, Subcommand};
use geardyn::archive::format::{Format, Precision};
use geardyn::scenario::{self, Override};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `println!` that returns the error instead of panicking on a closed pipe.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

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
    /// Browse a campaign (every run one segment of a Rerun dataset) or a run in the Rerun viewer.
    View(view::Args),
    /// Static transmission error of a mesh under its design load, and the relief that
    /// minimises it.
    Ste(ste::Args),
    /// Speed sweep with continuation (up, down or both) into a campaign directory.
    Sweep(sweep::Args),
    /// Static load sharing between parallel branches, and over a shaft's clocking error: the
    /// clocking that equalises them and the band that keeps a limit.
    Share(share::Args),
}

pub fn dispatch(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Run(a) => run::main(a),
        Command::Modes(a) => modes::main(a),
        Command::Bench(a) => bench::main(a),
        Command::Campaign(c) => campaign::main(c),
        Command::Query(c) => query::main(c),
        Command::Plot(c) => plot::main(c),
        Command::View(a) => view::main(a),
        Command::Ste(a) => ste::main(a),
        Command::Sweep(a) => sweep::main(a),
        Command::Share(a) => share::main(a),
    }
}

/// The error and its causes, each cause once: a typed error often prints its source in its
/// own message (thiserror's `{0}` with `#[from]`), and `{:#}` would then print it twice.
pub fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

/// Is this error (anywhere in its chain) a closed output pipe?
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// A scenario file and the `--set`s on it: what `run`, `modes` and `ste` take.
#[derive(clap::Args, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    #[command(flatten)]
    pub set: SetArgs,
}

impl ScenarioArgs {
    /// Load, override, validate and compile it.
    pub fn load(&self) -> anyhow::Result<geardyn::model::Compiled> {
        load_model(&self.scenario, &self.set.set)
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

/// The work estimate's limits, and the way past them.
#[derive(clap::Args, Clone)]
pub struct WorkArgs {
    /// Run even if the estimated work exceeds the limits.
    #[arg(long)]
    pub yes: bool,
    /// Refuse beyond this many integration steps in all (unless --yes).
    #[arg(long, value_name = "STEPS", default_value_t = geardyn::work::WorkLimits::default().max_steps)]
    pub limit_steps: u64,
    /// Refuse beyond this many bytes of trajectory files in all (unless --yes).
    #[arg(long, value_name = "BYTES", default_value_t = geardyn::work::WorkLimits::default().max_bytes)]
    pub limit_bytes: u64,
}

impl WorkArgs {
    /// Refuse `work` that cannot finish, and work beyond the limits unless --yes.
    pub fn check(&self, work: &geardyn::work::Work) -> anyhow::Result<()> {
        let limits = geardyn::work::WorkLimits {
            max_steps: self.limit_steps,
            max_bytes: self.limit_bytes,
        };
        work.check((!self.yes).then_some(&limits))
            .map_err(anyhow::Error::msg)
    }
}

/// Load, override, validate and compile a scenario; input errors are printed in full.
pub fn load_model(path: &Path, overrides: &[Override]) -> anyhow::Result<geardyn::model::Compiled> {
    let valid =
        scenario::load(path, overrides).map_err(|e| anyhow::anyhow!("invalid scenario\n{e}"))?;
    Ok(geardyn::model::compile(valid))
}

pub fn reference_scenario() -> PathBuf {
    PathBuf::from("runs/dong2016/reference.toml")
}

/// Precision of the trajectory files on the command line (the library's `Precision` knows no
/// clap).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PrecisionArg {
    /// Full double precision: the files equal the simulation to the bit.
    F64,
    /// Single precision in Parquet and MCAP (half the size): relative error at most 2^-24
    /// (6e-8) per value, so Kv to 7 significant digits. Time stays f64 (its spacing, not its
    /// size, matters). Rerun stores doubles either way.
    F32,
}

impl From<PrecisionArg> for Precision {
    fn from(p: PrecisionArg) -> Self {
        match p {
            PrecisionArg::F64 => Precision::F64,
            PrecisionArg::F32 => Precision::F32,
        }
    }
}

/// The spectral window on the command line (the library's `Window` knows no clap).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WindowArg {
    Hann,
    Hamming,
    Rect,
}

impl From<WindowArg> for geardyn::analysis::spectrum::Window {
    fn from(w: WindowArg) -> Self {
        use geardyn::analysis::spectrum::Window;
        match w {
            WindowArg::Hann => Window::Hann,
            WindowArg::Hamming => Window::Hamming,
            WindowArg::Rect => Window::Rect,
        }
    }
}

/// What a spectrum is taken of: shared by `query spectrum` and `plot spectrum`.
#[derive(clap::Args)]
pub struct SpectrumInput {
    /// Run directory (or its trajectory.parquet).
    pub run: PathBuf,
    /// Trajectory columns [default: every <mesh>_kv].
    #[arg(long, num_args = 1..)]
    pub signal: Vec<String>,
    #[arg(long, value_enum, default_value_t = WindowArg::Hann)]
    pub window: WindowArg,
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
            window: self.window.into(),
            segments: self.segments,
            from_s: self.from,
            to_s: self.to,
            harmonics,
            peaks,
        }
    }
}

/// `--formats parquet,mcap,rrd` (or `none`: summaries only), each at most once.
pub fn parse_formats(list: &[String]) -> anyhow::Result<Vec<Format>> {
    if list.iter().any(|f| f == "none") {
        if list.len() > 1 {
            anyhow::bail!("--formats: `none` cannot be combined with other formats");
        }
        return Ok(Vec::new());
    }
    let formats = list
        .iter()
        .map(|f| {
            Format::from_name(&f.to_ascii_lowercase()).ok_or_else(|| {
                anyhow::anyhow!("--formats: unknown format `{f}` (parquet, mcap, rrd or none)")
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    Format::check_unique(&formats).map_err(|m| anyhow::anyhow!("--formats: {m}"))?;
    Ok(formats)
}

/// `--connect [URL]` / `--spawn`: stream the recording to a viewer while it is written. The
/// live view is an extra: a viewer that cannot be started, reached or kept up with is a
/// warning, and the files are written either way.
#[derive(clap::Args, Clone)]
pub struct LiveArgs {
    /// Stream to a running Rerun viewer or server too (default URL: rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = "")]
    pub connect: Option<String>,
    /// Start a Rerun viewer and stream to it too (needs a display).
    #[arg(long, conflicts_with = "connect")]
    pub spawn: bool,
}

impl LiveArgs {
    /// The live view asked for, its URL checked before anything runs.
    pub fn live(&self) -> anyhow::Result<Option<geardyn::rerun::Live>> {
        use geardyn::rerun::Live;
        if self.spawn {
            return Ok(Some(Live::Spawn));
        }
        let Some(url) = &self.connect else {
            return Ok(None);
        };
        Ok(Some(Live::connect(
            (!url.is_empty()).then_some(url.as_str()),
        )?))
    }

    /// The live view of a run that writes `formats`: it streams the Rerun recording, so it
    /// needs `rrd` among them.
    pub fn live_for(
        &self,
        formats: &[geardyn::archive::format::Format],
    ) -> anyhow::Result<Option<geardyn::rerun::Live>> {
        let live = self.live()?;
        if live.is_some() && !formats.contains(&geardyn::archive::format::Format::Rrd) {
            let flag = if self.spawn { "--spawn" } else { "--connect" };
            anyhow::bail!("{flag} streams the Rerun recording: add rrd to --formats");
        }
        Ok(live)
    }
}

/// Model warnings (a stiffness method used outside its validity) on stderr, before a run.
pub fn print_warnings(warnings: &[String]) {
    use std::io::Write as _;
    let mut err = std::io::stderr().lock();
    for w in warnings {
        let _ = writeln!(err, "warning: {w}");
    }
}

#[cfg(test)]
mod error_tests {
    #[derive(Debug, thiserror::Error)]
    #[error("invalid input\n{0}")]
    struct Outer(#[from] Inner);
    #[derive(Debug, thiserror::Error)]
    #[error("--tasks: must be >= 1")]
    struct Inner;

    #[test]
    fn a_cause_its_error_already_prints_is_not_printed_again() {
        let e = anyhow::Error::from(Outer(Inner));
        assert_eq!(
            super::error_text(&e),
            "invalid input\n--tasks: must be >= 1"
        );
        let e = anyhow::Error::from(Inner).context("spectrum");
        assert_eq!(super::error_text(&e), "spectrum: --tasks: must be >= 1");
    }
}
