//! The distribution of a metric over a campaign's random axes (`geardyn query quantiles`): its
//! quantiles per point of the fixed axes, and the probability that it exceeds a limit, with the
//! binomial uncertainty of that estimate (a fraction of 1,000 draws is known to about 1 %, and
//! the table says how well). Failed runs and runs without the metric are counted, not hidden.

use crate::archive::names::SUMMARY_PARQUET;
use crate::archive::{Manifest, RunStatus, Table, read_manifest, read_table};
use crate::error::{ArchiveError, Error};
use crate::response::ResponseKind;
use crate::vocab::{Column as Col, DIRECTION, DistributionColumn as D, RESPONSE, STATUS};
use std::path::Path;

/// Largest number of quantiles one query lists.
pub const MAX_QUANTILES: usize = 99;
/// z of the two-sided 95 % interval of the normal distribution (Wilson's score interval).
const Z95: f64 = 1.959_963_984_540_054;

/// What to report.
#[derive(Debug, Clone)]
pub struct Options {
    /// A numeric summary column, or a stage's load-sharing coefficient (`stage1_lsc_max`).
    pub metric: String,
    /// Quantiles in (0, 1), in steps of 0.001.
    pub quantiles: Vec<f64>,
    /// Report the fraction of runs above this value.
    pub above: Option<f64>,
}

/// The runs of one point of the fixed axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// (fixed axis or `direction`, its value as text), in axis order.
    pub key: Vec<(String, String)>,
    /// The metric of the group's ok runs, in run order.
    pub values: Vec<f64>,
    /// Failed runs and runs without the metric.
    pub failed: usize,
    /// Ok runs whose response is not periodic.
    pub not_periodic: usize,
}

impl Group {
    /// `a = 1, b = x`, or `all runs` for a campaign with random axes only.
    pub fn label(&self) -> String {
        if self.key.is_empty() {
            return "all runs".into();
        }
        let parts: Vec<String> = self.key.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        parts.join(", ")
    }
}

/// The groups of a campaign's runs and their values of `metric`.
pub fn groups(dir: &Path, metric: &str) -> Result<(Manifest, Vec<Group>), Error> {
    let manifest = read_manifest(dir)?;
    let random: Vec<&str> = manifest
        .axes
        .iter()
        .filter(|a| a.random.is_some())
        .map(|a| a.name.as_str())
        .collect();
    if random.is_empty() {
        return Err(ArchiveError::invalid(
            dir,
            "the campaign has no random axis (`kind = \"random\"`): there is no distribution to report; `query peak-kv` lists its runs",
        )
        .into());
    }
    let path = dir.join(SUMMARY_PARQUET);
    let summary = read_table(&path)?;
    let values = metric_values(&summary, &manifest, metric, &path)?;
    let mut fixed: Vec<&str> = manifest
        .axes
        .iter()
        .filter(|a| a.random.is_none())
        .map(|a| a.name.as_str())
        .collect();
    if summary.column(DIRECTION).is_some() {
        fixed.push(DIRECTION);
    }
    // Columns looked up once, not per row.
    let fixed_cols: Vec<(&str, Option<&crate::archive::Column>)> =
        fixed.iter().map(|&a| (a, summary.column(a))).collect();
    let (status, response) = (summary.column(STATUS), summary.column(RESPONSE));
    let text =
        |c: Option<&crate::archive::Column>, i: usize| c.map_or(String::new(), |c| c.text(i));
    let (ok, periodic) = (RunStatus::Ok.as_str(), ResponseKind::Periodic.name());
    let mut out: Vec<Group> = Vec::new();
    for (i, value) in values.iter().enumerate() {
        let key: Vec<(String, String)> = fixed_cols
            .iter()
            .map(|&(a, c)| (a.to_string(), text(c, i)))
            .collect();
        let at = match out.iter().position(|g| g.key == key) {
            Some(at) => at,
            None => {
                out.push(Group {
                    key,
                    values: Vec::new(),
                    failed: 0,
                    not_periodic: 0,
                });
                out.len() - 1
            }
        };
        let g = &mut out[at];
        match value {
            Some(v) if text(status, i) == ok => {
                g.values.push(*v);
                if text(response, i) != periodic {
                    g.not_periodic += 1;
                }
            }
            _ => g.failed += 1,
        }
    }
    Ok((manifest, out))
}

/// The metric per summary row: a numeric column, or a stage's coefficient folded from its
/// branches' columns.
fn metric_values(
    summary: &Table,
    manifest: &Manifest,
    metric: &str,
    path: &Path,
) -> Result<Vec<Option<f64>>, Error> {
    let meshes: Vec<&str> = manifest.meshes.iter().map(|m| m.id.as_str()).collect();
    let numeric = |name: &str| {
        summary
            .column(name)
            .filter(|c| !matches!(c, crate::archive::Column::Str(_)))
    };
    if let Some(Col::StageLsc { stage, stat }) = Col::parse(metric, &meshes) {
        let columns: Vec<_> = manifest
            .meshes
            .iter()
            .filter(|m| m.stage == stage)
            .filter_map(|m| numeric(&stat.mesh_column(&m.id).name()))
            .collect();
        if columns.is_empty() {
            return Err(ArchiveError::invalid(
                path,
                format!("`{metric}`: stage {stage} has no branch meshes with load-sharing columns"),
            )
            .into());
        }
        let fold = stat.stage_fold();
        return Ok((0..summary.rows())
            .map(|i| fold.apply(columns.iter().map(|c| c.f64(i))))
            .collect());
    }
    match numeric(metric) {
        Some(c) => Ok((0..summary.rows()).map(|i| c.f64(i)).collect()),
        None => Err(ArchiveError::invalid(
            path,
            format!(
                "--metric `{metric}` is no numeric column of the summary (nor a stage's `stage<N>_lsc_<stat>`); numeric columns: {}",
                numeric_names(summary).join(", ")
            ),
        )
        .into()),
    }
}

fn numeric_names(t: &Table) -> Vec<String> {
    t.names
        .iter()
        .zip(&t.columns)
        .filter(|(_, c)| !matches!(c, crate::archive::Column::Str(_)))
        .map(|(n, _)| n.clone())
        .collect()
}

/// The quantiles as per-mille steps, or why not.
pub fn permilles(quantiles: &[f64]) -> Result<Vec<u32>, String> {
    if quantiles.is_empty() || quantiles.len() > MAX_QUANTILES {
        return Err(format!("--q takes 1 to {MAX_QUANTILES} quantiles"));
    }
    quantiles
        .iter()
        .map(|&q| {
            let p = (q * 1000.0).round();
            if q > 0.0 && q < 1.0 && (q * 1000.0 - p).abs() < 1e-6 {
                Ok(p as u32)
            } else {
                Err(format!(
                    "--q {q}: a quantile is a number in (0, 1) in steps of 0.001"
                ))
            }
        })
        .collect()
}

/// The nearest-rank quantile of sorted values: the smallest value with at least a fraction q
/// of the values at or below it (a value that was drawn, as the peak-Kv statistics).
pub fn nearest_rank(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    (n > 0).then(|| sorted[((q * n as f64).ceil() as usize).clamp(1, n) - 1])
}

/// Wilson's 95 % score interval of a binomial fraction k / n (n > 0).
pub fn wilson95(k: usize, n: usize) -> (f64, f64) {
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // At k = 0 (k = n) the bound is 0 (1) exactly; the difference above leaves round-off.
    let lo = if k == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// The quantile table: one row per group.
pub fn quantiles(dir: &Path, opts: &Options) -> Result<(Table, Vec<String>), Error> {
    let permille = permilles(&opts.quantiles).map_err(|m| ArchiveError::invalid(dir, m))?;
    let (_, groups) = groups(dir, &opts.metric)?;
    let mut t = Table::default();
    for (k, (name, _)) in groups[0].key.iter().enumerate() {
        let values = groups.iter().map(|g| Some(g.key[k].1.clone())).collect();
        t.push(name.clone(), crate::archive::Column::Str(values));
    }
    let count = |f: fn(&Group) -> usize| {
        crate::archive::Column::I64(groups.iter().map(|g| Some(f(g) as i64)).collect())
    };
    t.push(Col::Runs.name(), count(|g| g.values.len()));
    t.push(D::Failed.name(), count(|g| g.failed));
    t.push(D::NotPeriodic.name(), count(|g| g.not_periodic));
    let stats: Vec<Stats> = groups
        .iter()
        .map(|g| Stats::of(g, &permille, opts.above))
        .collect();
    let real = |f: &dyn Fn(&Stats) -> Option<f64>| {
        crate::archive::Column::F64(stats.iter().map(f).collect())
    };
    t.push(D::Mean.name(), real(&|s| s.mean));
    t.push(D::Std.name(), real(&|s| s.std));
    t.push(D::Min.name(), real(&|s| s.sorted.first().copied()));
    for (j, &p) in permille.iter().enumerate() {
        t.push(
            D::Quantile { permille: p }.name(),
            real(&|s| s.quantiles[j]),
        );
    }
    t.push(D::Max.name(), real(&|s| s.sorted.last().copied()));
    if opts.above.is_some() {
        let exceeding = stats.iter().map(|s| s.exceeding.map(|e| e as i64));
        t.push(
            D::Exceeding.name(),
            crate::archive::Column::I64(exceeding.collect()),
        );
        t.push(D::PAbove.name(), real(&|s| s.p_above.map(|p| p.0)));
        t.push(D::PAboveLow.name(), real(&|s| s.p_above.map(|p| p.1)));
        t.push(D::PAboveHigh.name(), real(&|s| s.p_above.map(|p| p.2)));
    }
    Ok((t, notes(&groups, opts)))
}

/// One group's statistics.
struct Stats {
    sorted: Vec<f64>,
    mean: Option<f64>,
    std: Option<f64>,
    quantiles: Vec<Option<f64>>,
    exceeding: Option<usize>,
    /// Fraction above the limit, and its 95 % interval.
    p_above: Option<(f64, f64, f64)>,
}

impl Stats {
    fn of(g: &Group, permille: &[u32], above: Option<f64>) -> Self {
        let mut sorted = g.values.clone();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let mean = (n > 0).then(|| sorted.iter().sum::<f64>() / n as f64);
        let std = mean
            .filter(|_| n > 1)
            .map(|m| (sorted.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt());
        let quantiles = permille
            .iter()
            .map(|&p| nearest_rank(&sorted, f64::from(p) / 1000.0))
            .collect();
        let exceeding = above.map(|limit| sorted.iter().filter(|&&x| x > limit).count());
        let p_above = exceeding.filter(|_| n > 0).map(|k| {
            let (lo, hi) = wilson95(k, n);
            (k as f64 / n as f64, lo, hi)
        });
        Self {
            sorted,
            mean,
            std,
            quantiles,
            exceeding,
            p_above,
        }
    }
}

/// What the table's numbers are: the estimator, the failed runs, the non-periodic responses.
fn notes(groups: &[Group], opts: &Options) -> Vec<String> {
    let runs: usize = groups.iter().map(|g| g.values.len()).sum();
    let failed: usize = groups.iter().map(|g| g.failed).sum();
    let wandering: usize = groups.iter().map(|g| g.not_periodic).sum();
    let mut notes = vec![format!(
        "{} over the random axes: {runs} runs in {} group(s); quantiles are nearest-rank (a drawn run's value){}",
        opts.metric,
        groups.len(),
        if opts.above.is_some() {
            "; p_above is the fraction of the group's runs above the limit, with its 95 % Wilson interval"
        } else {
            ""
        }
    )];
    if failed > 0 {
        notes.push(format!(
            "{failed} run(s) failed or have no {}: left out of every statistic (the `failed` column)",
            opts.metric
        ));
    }
    if wandering > 0 {
        notes.push(format!(
            "{wandering} run(s) did not settle to a periodic response (the `not_periodic` column): their extremes are samples that move with round-off, so the tail of the distribution is less certain than its count says"
        ));
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_quantiles() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(nearest_rank(&v, 0.5), Some(5.0));
        assert_eq!(nearest_rank(&v, 0.95), Some(10.0));
        assert_eq!(nearest_rank(&v, 0.05), Some(1.0));
        assert_eq!(nearest_rank(&v, 0.11), Some(2.0));
        assert_eq!(nearest_rank(&[], 0.5), None);
    }

    #[test]
    fn wilson_interval() {
        // 0 of 1000: the interval still has width (the "rule of three" gives ~0.3 %).
        let (lo, hi) = wilson95(0, 1000);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.00383).abs() < 1e-4, "{hi}");
        // 500 of 1000: p +- 1.96 sqrt(p q / n) = 0.5 +- 0.031.
        let (lo, hi) = wilson95(500, 1000);
        assert!(
            (lo - 0.4691).abs() < 1e-3 && (hi - 0.5309).abs() < 1e-3,
            "{lo} {hi}"
        );
    }

    #[test]
    fn quantile_names_and_steps() {
        assert_eq!(permilles(&[0.05, 0.5, 0.975]).unwrap(), [50, 500, 975]);
        assert!(permilles(&[1.0]).is_err());
        assert!(permilles(&[0.0005]).is_err());
        let names: Vec<String> = [50, 500, 975]
            .map(|permille| D::Quantile { permille }.name())
            .to_vec();
        assert_eq!(names, ["p5", "p50", "p97_5"]);
    }
}
