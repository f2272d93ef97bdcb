//! `geardyn sweep`: a speed sweep with continuation, written as an ordinary campaign directory
//! (campaign.toml, base.toml, runs, summary.parquet), so status, query, plot and merge work on
//! it unchanged. The campaign it writes is the one a user would write by hand: one axis over
//! `operating.input_speed_rpm` with `continuation`, the `--set`s as its `[set]` table.

use super::WorkArgs;
use geardyn::campaign::Continuation;
use geardyn::campaign::{Campaign, CampaignOptions, Shard};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The override `--record-periods` makes.
const RECORD_KEY: &str = "solver.record_cycles";
/// At most this many speeds (the campaign's own bound applies too).
const MAX_SPEEDS: f64 = 100_000.0;
/// At most this many periods per point for `--record-periods` (the work estimate bounds the
/// whole sweep as well).
const MAX_RECORD_PERIODS: u64 = 100_000;

#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML): the base of every point.
    scenario: PathBuf,
    /// Input speeds FROM:TO:STEP in rpm, e.g. 1000:12000:50 (FROM < TO, STEP > 0).
    #[arg(long, value_name = "FROM:TO:STEP")]
    speed: String,
    /// Sweep up and then down (the default is up only).
    #[arg(long)]
    both: bool,
    /// Sweep down only.
    #[arg(long, conflicts_with = "both")]
    down: bool,
    /// Reference-mesh cycles a continued point discards [default: the scenario's
    /// solver.discard_cycles]; rounded up to whole excitation periods.
    #[arg(long, value_name = "CYCLES")]
    continued_discard_cycles: Option<u64>,
    /// Record this many whole excitation periods T_e per point (sets solver.record_cycles
    /// to N x T_e): a bifurcation diagram draws one section point per period.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=MAX_RECORD_PERIODS))]
    record_periods: Option<u64>,
    #[command(flatten)]
    set: super::SetArgs,
    /// Campaign directory to write.
    #[arg(long)]
    out: PathBuf,
    /// Trajectory formats per point, comma-separated [default: none, summaries only].
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "none",
        hide_default_value = true
    )]
    formats: Vec<String>,
    /// Parallel chains [default: all cores] (the points of one chain run in order).
    #[arg(long, default_value_t = 0, hide_default_value = true)]
    jobs: usize,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
    #[command(flatten)]
    work: WorkArgs,
}

/// `FROM:TO:STEP` as the list of speeds, snapped to 12 significant digits.
pub fn speeds(spec: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = spec.split(':').collect();
    let [from, to, step] = parts.as_slice() else {
        return Err(format!("--speed `{spec}`: expected FROM:TO:STEP in rpm"));
    };
    let num = |s: &str, what: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("--speed `{spec}`: {what} `{s}` is not a finite number"))
    };
    let (from, to, step) = (num(from, "FROM")?, num(to, "TO")?, num(step, "STEP")?);
    if !(from > 0.0 && to > from && step > 0.0) {
        return Err(format!(
            "--speed `{spec}`: needs 0 < FROM < TO and STEP > 0"
        ));
    }
    let n = ((to - from) / step * (1.0 + 1e-12)).floor() + 1.0;
    if n > MAX_SPEEDS {
        return Err(format!(
            "--speed `{spec}`: {n} speeds; at most {MAX_SPEEDS}"
        ));
    }
    Ok((0..n as usize)
        .map(|k| {
            let v = from + k as f64 * step;
            format!("{v:.11e}").parse().unwrap_or(v)
        })
        .collect())
}

/// The campaign file of a sweep; `record_cycles` sets solver.record_cycles (`--record-periods`).
fn campaign_text(
    a: &Args,
    base: &Path,
    name: &str,
    record_cycles: Option<u64>,
) -> Result<String, String> {
    let mut doc = toml_edit::DocumentMut::new();
    let mut head = toml_edit::Table::new();
    head["name"] = toml_edit::value(name);
    head["description"] = toml_edit::value(format!(
        "speed sweep {} rpm of {}",
        a.speed,
        a.scenario.display()
    ));
    head["base"] = toml_edit::value(base.display().to_string());
    if let Some(c) = a.continued_discard_cycles {
        head["continued_discard_cycles"] = toml_edit::value(
            i64::try_from(c).map_err(|_| "--continued-discard-cycles: too large")?,
        );
    }
    doc["campaign"] = toml_edit::Item::Table(head);
    let mut set = toml_edit::Table::new();
    for o in &a.set.set {
        set[&o.key()] = toml_edit::Item::Value(o.value.clone());
    }
    if let Some(cycles) = record_cycles {
        set[RECORD_KEY] = toml_edit::value(
            i64::try_from(cycles).map_err(|_| "--record-periods: too many cycles")?,
        );
    }
    doc["set"] = toml_edit::Item::Table(set);
    let mut axis = toml_edit::Table::new();
    axis["name"] = toml_edit::value("input_speed_rpm");
    let mut keys = toml_edit::Array::new();
    keys.push("operating.input_speed_rpm");
    axis["keys"] = toml_edit::value(keys);
    let mut values = toml_edit::Array::new();
    for v in speeds(&a.speed)? {
        values.push(v);
    }
    axis["values"] = toml_edit::value(values);
    let continuation = match (a.both, a.down) {
        (true, _) => Continuation::Both,
        (_, true) => Continuation::Down,
        _ => Continuation::Up,
    };
    axis["continuation"] = toml_edit::value(geardyn::vocab::serde_name(&continuation));
    let mut axes = toml_edit::ArrayOfTables::new();
    axes.push(axis);
    doc["axis"] = toml_edit::Item::ArrayOfTables(axes);
    let mut output = toml_edit::Table::new();
    let mut formats = toml_edit::Array::new();
    for f in super::parse_formats(&a.formats).map_err(|e| e.to_string())? {
        formats.push(f.name());
    }
    output["formats"] = toml_edit::value(formats);
    doc["output"] = toml_edit::Item::Table(output);
    Ok(doc.to_string())
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let base = std::path::absolute(&a.scenario)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.scenario.display()))?;
    if !base.is_file() {
        anyhow::bail!("{}: no such scenario file", a.scenario.display());
    }
    let stem = a
        .scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| geardyn::names::check(s).is_ok())
        .unwrap_or_else(|| "scenario".into());
    let name = format!("{stem}_sweep");
    let origin = format!("sweep of {}", a.scenario.display());
    let load = |record_cycles| {
        let text = campaign_text(&a, &base, &name, record_cycles).map_err(anyhow::Error::msg)?;
        Campaign::from_str(&text, &origin, Path::new("."))
            .map_err(|e| anyhow::anyhow!("invalid sweep\n{e}"))
    };
    if a.set
        .set
        .iter()
        .any(|o| o.key() == "operating.input_speed_rpm")
    {
        anyhow::bail!(
            "--set operating.input_speed_rpm: the sweep sets the speed of every run (--speed)"
        );
    }
    let mut c = load(None)?;
    if let Some(periods) = a.record_periods {
        if a.set.set.iter().any(|o| o.key() == RECORD_KEY) {
            anyhow::bail!("--record-periods sets {RECORD_KEY}: give one or the other");
        }
        // The period is the base's (a sweep's axis cannot change it).
        let period = c.chain_discard.map_or(1, |d| d.period_cycles);
        let cycles = periods
            .checked_mul(period)
            .ok_or_else(|| anyhow::anyhow!("--record-periods {periods}: too many cycles"))?;
        c = load(Some(cycles))?;
    }
    if let Some(d) = c.chain_discard.filter(|_| !a.quiet) {
        geardyn::errln!(
            "sweep: {} points per chain; discard {} cycles cold, {} continued, record {} (whole excitation periods of {} cycles)",
            c.axes[0].values.len(),
            d.cold,
            d.continued,
            d.record_cycles,
            d.period_cycles
        );
    }
    let opts = CampaignOptions {
        out: a.out.clone(),
        jobs: a.jobs,
        resume: false,
        quiet: a.quiet,
        shard: Shard::ALL,
        live: None,
    };
    super::campaign::run_loaded(&c, &opts, &a.work)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_lists() {
        assert_eq!(
            speeds("1000:1200:100").unwrap(),
            vec![1000.0, 1100.0, 1200.0]
        );
        // TO need not be on the grid; 0.1 steps do not drift.
        let s = speeds("1:1.35:0.1").unwrap();
        assert_eq!(s, vec![1.0, 1.1, 1.2, 1.3]);
        for bad in [
            "1000:900:10",
            "0:10:1",
            "1:2",
            "1:2:0",
            "a:2:1",
            "1:inf:1",
            "1:1e9:1e-3",
        ] {
            assert!(speeds(bad).is_err(), "{bad}");
        }
    }
}
