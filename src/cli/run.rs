use super::PrecisionArg;
use super::{LiveArgs, ScenarioArgs, WorkArgs};
use crate::outln;
use geardyn::archive::chain_state::ChainStart;
use geardyn::run::{RunOptions, default_out_dir, run_in_folder};
use geardyn::work::Work;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Output folder [default: geardyn-out/<scenario name>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Keep every K-th recorded step in the trajectory (metrics use every step).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    every: u32,
    /// Trajectory formats, comma-separated: parquet, mcap, rrd, or none.
    #[arg(long, value_delimiter = ',', default_value = "parquet,mcap,rrd")]
    formats: Vec<String>,
    /// Floating-point precision of the trajectory files (f32 halves Parquet and MCAP).
    #[arg(long, value_enum, default_value_t = PrecisionArg::F64)]
    precision: PrecisionArg,
    /// Start from a stored final state (a sweep point's state.json) instead of at rest: this
    /// reproduces a continued point (see `campaign scenario`). The run stores its own final
    /// state beside its summary.
    #[arg(long, value_name = "STATE_JSON")]
    start_state: Option<PathBuf>,
    #[command(flatten)]
    live: LiveArgs,
    #[command(flatten)]
    work: WorkArgs,
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let formats = super::parse_formats(&a.formats)?;
    let live = a.live.live_for(&formats)?;
    let compiled = a.scenario.load()?;
    let chain = a
        .start_state
        .as_deref()
        .map(|p| start_state(p, &compiled.model))
        .transpose()?;
    super::print_warnings(&compiled.model.warnings);
    // Part of the run's report (stdout): the steps it takes, when not the ones asked.
    if let Some(note) = compiled.model.grid.note() {
        outln!("note: {note}")?;
    }
    a.work.check(&Work::of_run(
        &compiled.model,
        &formats,
        a.every,
        a.precision.into(),
    ))?;
    let out = a
        .out
        .unwrap_or_else(|| default_out_dir(&a.scenario.scenario));
    let opts = RunOptions {
        every: a.every,
        formats: formats.clone(),
        precision: a.precision.into(),
        live,
        chain,
        step_limit: (!a.work.yes).then_some(a.work.limit_steps),
        progress: true,
        ..Default::default()
    };
    let summary = run_in_folder(&compiled, &out, &opts)?;
    // The run is complete on disk: a report that cannot be written (a full or closed stdout)
    // costs it nothing.
    match report(&compiled, &summary, &formats, &out) {
        Err(e) if !super::is_broken_pipe(&e) => geardyn::errln!(
            "warning: the run is complete in {}, but its report could not be written: {}",
            out.display(),
            super::error_text(&e)
        ),
        _ => {}
    }
    Ok(ExitCode::SUCCESS)
}

/// The run's report on stdout: steps, start, mesh table, qualifiers, files.
fn report(
    compiled: &geardyn::model::Compiled,
    summary: &geardyn::archive::RunSummary,
    formats: &[geardyn::archive::format::Format],
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let metrics = summary.metrics.clone().unwrap_or_default();
    let facts = summary.facts.clone();
    outln!(
        "{}: {} steps, {} rhs evaluations, {:.1} ms",
        compiled.provenance.name,
        metrics.steps,
        metrics.rhs_evals,
        metrics.wall_time_s * 1e3
    )?;
    if let Some(links) = &summary.chain {
        outln!("start: {}", links.origin)?;
    }
    print_meshes(&metrics, facts.as_ref())?;
    print_load_sharing(&metrics)?;
    print_axial_forces(&metrics)?;
    print_qualifiers(&metrics, facts.as_ref())?;
    let mut files: Vec<&str> = formats.iter().map(|f| f.file_name()).collect();
    let section = geardyn::archive::names::SECTION_FILE;
    if out.join(section).is_file() {
        files.push(section);
    }
    files.push(geardyn::archive::names::SUMMARY_FILE);
    outln!("wrote {} in {}", files.join(", "), out.display())?;
    Ok(())
}

/// The axial forces of a train with helical meshes (none printed for spur): per gear its
/// support's, per helical mesh its axial component on the driven gear.
fn print_axial_forces(metrics: &geardyn::metrics::RunMetrics) -> anyhow::Result<()> {
    if metrics.axial_forces.is_empty() {
        return Ok(());
    }
    outln!(
        "axial forces [N] along +z over the record: gear = its axial support's, mesh = on its driven gear"
    )?;
    outln!(
        "{:<8} {:<5} {:>10} {:>10} {:>10}",
        "id",
        "owner",
        "mean",
        "min",
        "max"
    )?;
    for a in &metrics.axial_forces {
        outln!(
            "{:<8} {:<5} {:>10.1} {:>10.1} {:>10.1}",
            a.id,
            geardyn::vocab::serde_name(&a.owner),
            a.mean_n,
            a.min_n,
            a.max_n
        )?;
    }
    Ok(())
}

/// The load-sharing coefficients of the meshes of stages shared by parallel branches (none
/// printed for a train without).
fn print_load_sharing(metrics: &geardyn::metrics::RunMetrics) -> anyhow::Result<()> {
    if metrics.load_sharing.is_empty() {
        return Ok(());
    }
    let repeats = metrics
        .response
        .as_ref()
        .is_none_or(|r| r.class.kind().caution().is_none());
    outln!(
        "load sharing (LSC: the branch's load over its equal share): static, mean over the record, max and min over the record's windows of a mesh period{}",
        if repeats {
            ""
        } else {
            " (extremes of a response that does not repeat: levels, not results)"
        }
    )?;
    // The summary's column names (its `load_sharing` table), the mesh's id as "mesh".
    let names = <geardyn::load_sharing::MeshLoadSharing as geardyn::rows::Row>::columns();
    let name = |k: usize| if k == 0 { "mesh" } else { names[k] };
    outln!(
        "{:<6} {:>5} {:>8} {:>9} {:>9} {:>9} {:>9} {:>8}",
        name(0),
        name(1),
        name(2),
        name(3),
        name(4),
        name(5),
        name(6),
        name(7)
    )?;
    let cell = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4}"));
    for l in &metrics.load_sharing {
        outln!(
            "{:<6} {:>5} {:>8} {:>9} {:>9} {:>9} {:>9} {:>8}",
            l.id,
            l.stage,
            l.branches,
            cell(l.static_lsc),
            cell(l.mean_lsc),
            cell(l.max_lsc),
            cell(l.min_lsc),
            l.windows
        )?;
    }
    Ok(())
}

/// What qualifies the run's numbers: its response class, the auto record, the Lyapunov
/// exponent.
fn print_qualifiers(
    metrics: &geardyn::metrics::RunMetrics,
    facts: Option<&geardyn::archive::run_summary::RunFacts>,
) -> anyhow::Result<()> {
    if let Some(r) = &metrics.response {
        let te = facts.and_then(|f| f.excitation_period_cycles);
        outln!("response: {}", r.describe(te))?;
        if let Some(c) = r.caution() {
            geardyn::errln!("warning: {c}");
        }
    }
    if let Some(a) = &metrics.auto_record {
        let line = format!(
            "record = \"auto\": {} cycles recorded; the per-cycle p95 moved by {:.2} % over the last chunk",
            a.record_cycles,
            100.0 * a.p95_change
        );
        if a.settled {
            outln!("{line} (settled)")?;
        } else {
            geardyn::errln!(
                "warning: {line}, and the record reached its bound ({} x record_cycles) before it settled",
                geardyn::solver::MAX_AUTO_RECORD_FACTOR
            );
        }
    }
    if let Some(l) = &metrics.lyapunov {
        let halves = match (l.first_half_per_s, l.second_half_per_s) {
            (Some(a), Some(b)) => {
                format!(", {a:.4} and {b:.4} 1/s over the two halves of the record")
            }
            _ => String::new(),
        };
        outln!(
            "largest Lyapunov exponent: {:.4} 1/s ({} intervals of {:.3e} s{halves})",
            l.exponent_per_s,
            l.intervals,
            l.interval_s
        )?;
    }
    Ok(())
}

/// `--start-state`: the stored state, checked against the model before anything runs.
fn start_state(
    path: &std::path::Path,
    model: &geardyn::model::Model,
) -> anyhow::Result<ChainStart> {
    let stored = geardyn::archive::chain_state::read_state_file(path)
        .map_err(|e| anyhow::anyhow!("--start-state: {e}"))?;
    stored
        .state
        .start_vector(&geardyn::run::dof_labels(model))
        .map_err(|e| anyhow::anyhow!("--start-state {}: {e}", path.display()))?;
    Ok(ChainStart::State(stored))
}

/// The run's table of mesh metrics, one row per mesh.
fn print_meshes(
    metrics: &geardyn::metrics::RunMetrics,
    facts: Option<&geardyn::archive::run_summary::RunFacts>,
) -> anyhow::Result<()> {
    outln!(
        "{:<6} {:>5} {:>9} {:>9} {:>9} {:>9} {:>9} {:>11} {:>11}",
        "mesh",
        "stage",
        "peak Kv",
        "p95",
        "p50",
        "min Kv",
        "mean Kv",
        "separated",
        "back side"
    )?;
    for (k, m) in metrics.meshes.iter().enumerate() {
        let stage = facts.map_or(0, |f| f.meshes[k].stage);
        // The per-cycle peaks' 95th percentile and median (blank: no whole mesh cycle).
        let cycle = |stat| {
            metrics
                .cycle_peaks_of(&m.id)
                .map_or(String::new(), |c| format!("{:.4}", c.get(stat)))
        };
        outln!(
            "{:<6} {:>5} {:>9.4} {:>9} {:>9} {:>9.4} {:>9.4} {:>10.2}% {:>10.2}%",
            m.id,
            stage,
            m.peak_kv,
            cycle(geardyn::vocab::PeakStat::P95),
            cycle(geardyn::vocab::PeakStat::P50),
            m.min_kv,
            m.mean_kv,
            100.0 * m.separation_fraction,
            100.0 * m.back_contact_fraction
        )?;
    }
    Ok(())
}
