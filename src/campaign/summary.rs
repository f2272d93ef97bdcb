//! `summary.parquet`: one row per run, built from the per-run summaries (so a merge of shards
//! and a single-process run produce the same table).
//!
//! The layout: the fixed columns, one typed column per axis, and the metric columns, which
//! come from exhaustive destructuring of the metrics structs (a new metric does not compile
//! until it has a column). Every name comes from the vocabulary ([`crate::vocab`]), which also
//! gives the reserved names an axis may not take.

use super::definition::{Axis, Campaign, RunPoint};
use crate::archive::names::{
    META_CAMPAIGN, META_FINGERPRINT, META_MESHES, META_VERSION, SECTIONS_PARQUET, SUMMARY_PARQUET,
};
use crate::archive::section::{concat_sections, section_table};
use crate::archive::{AxisValue, Column, RunState, RunStatus, StatusCounts, Table};
use crate::error::OutputError;
use crate::metrics::{RunMetrics, RunValue};
use crate::response::Section;
use crate::vocab::{AxialStat, Column as Col, LscStat, MeshMetric, PeakStat, RUN_ID, STATUS};
use std::path::Path;

/// Column type of an axis: booleans, integers, numbers (mixed int/float) or strings.
fn axis_column(values: &[&AxisValue]) -> Column {
    let all = |f: fn(&AxisValue) -> bool| values.iter().all(|v| f(v));
    if all(|v| matches!(v, AxisValue::Bool(_))) {
        Column::Bool(
            values
                .iter()
                .map(|v| Some(matches!(v, AxisValue::Bool(true))))
                .collect(),
        )
    } else if all(|v| matches!(v, AxisValue::Int(_))) {
        Column::I64(
            values
                .iter()
                .map(|v| {
                    if let AxisValue::Int(i) = v {
                        Some(*i)
                    } else {
                        None
                    }
                })
                .collect(),
        )
    } else if all(|v| matches!(v, AxisValue::Int(_) | AxisValue::Float(_))) {
        Column::F64(values.iter().map(|v| v.as_f64()).collect())
    } else {
        Column::Str(values.iter().map(|v| Some(v.text())).collect())
    }
}

/// The summary table of `points` in `states` (same order), and its column units.
pub fn summary_table(
    c: &Campaign,
    points: &[(&RunPoint, &RunState)],
) -> (Table, Vec<&'static str>) {
    let mut t = Table::default();
    let mut units = Vec::new();
    let mut push = |t: &mut Table, name: String, col: Column, unit: &'static str| {
        t.push(name, col);
        units.push(unit);
    };
    let run_points: Vec<&RunPoint> = points.iter().map(|(p, _)| *p).collect();
    for (name, col) in identity_columns(c, &run_points) {
        push(&mut t, name, col, "");
    }
    fn summary(s: &RunState) -> Option<&crate::archive::RunSummary> {
        match s {
            RunState::Done(s) => Some(s.as_ref()),
            RunState::NotDone { .. } => None,
        }
    }
    let status = points
        .iter()
        .map(|(_, s)| summary(s).map(|s| s.status.as_str().to_string()))
        .collect();
    push(&mut t, Col::Status.name(), Column::Str(status), "");
    let errors = points
        .iter()
        .map(|(_, s)| summary(s).and_then(|s| s.error.clone()))
        .collect();
    push(&mut t, Col::Error.name(), Column::Str(errors), "");
    let responses: Vec<Option<&crate::response::Response>> = points
        .iter()
        .map(|(_, s)| summary(s).and_then(|s| s.metrics.as_ref()?.response.as_ref()))
        .collect();
    for (name, col) in response_columns(&responses) {
        push(&mut t, name, col, "");
    }
    let metrics: Vec<Option<&RunMetrics>> = points
        .iter()
        .map(|(_, s)| summary(s).and_then(|s| s.metrics.as_ref()))
        .collect();
    for (name, col) in lyapunov_columns(&metrics) {
        push(&mut t, name, col, "1/s");
    }
    for (name, col, unit) in metric_columns(c, &metrics) {
        push(&mut t, name, col, unit);
    }
    (t, units)
}

/// The columns that name a run: its id, its axis values and, along continuation axes, its
/// direction.
fn identity_columns(c: &Campaign, points: &[&RunPoint]) -> Vec<(String, Column)> {
    let mut out = vec![(
        Col::RunId.name(),
        Column::Str(points.iter().map(|p| Some(p.id.clone())).collect()),
    )];
    for (k, a) in c.axes.iter().enumerate() {
        let values: Vec<&AxisValue> = points.iter().map(|p| &p.values[k]).collect();
        out.push((a.name.clone(), axis_column(&values)));
    }
    if c.has_directions() {
        let dirs = points
            .iter()
            .map(|p| p.direction.map(|d| d.name()))
            .collect();
        out.push((Col::Direction.name(), Column::Str(dirs)));
    }
    out
}

/// Write DIR/sections.parquet: the section points of every ok run that has them, each with
/// its identity columns (DuckDB: `SELECT speed, m1_deflection FROM 'sections.parquet'`).
/// Returns the table (the campaign overview draws it).
pub fn write_sections_table(
    store: &super::store::RunStore,
    states: &[(&RunPoint, RunState)],
) -> Result<Table, crate::error::Error> {
    let (c, dir) = (store.campaign, store.dir);
    let mut rows = Vec::new();
    let mut sections = Vec::new();
    for (p, s) in states {
        let RunState::Done(summary) = s else { continue };
        if summary.status != RunStatus::Ok {
            continue;
        }
        if let Some(t) = store.section(p)? {
            rows.push(p.index);
            sections.push(t);
        }
    }
    // The columns a run's section has, and their units: when no run stored one (every run
    // failed, or the excitations have no common period) the table still has them, and no row.
    let meshes: Vec<&str> = c.meshes.iter().map(|m| m.id.as_str()).collect();
    let (template, section_units) = section_table(&Section::empty(meshes.len()), &meshes);
    if sections.is_empty() {
        sections.push(template);
    }
    // Typed over every point, as summary.parquet's columns are, then the runs with sections.
    let all: Vec<&RunPoint> = c.points.iter().collect();
    let mut ident = Table::default();
    for (name, col) in identity_columns(c, &all) {
        ident.push(name, col.reordered(&rows));
    }
    let table = concat_sections(&ident, &sections, dir)?;
    let mut units: Vec<&'static str> = vec![""; ident.names.len()];
    units.extend(section_units);
    let metadata = vec![
        (META_VERSION.to_string(), crate::VERSION.to_string()),
        (META_CAMPAIGN.to_string(), c.name.clone()),
        (META_FINGERPRINT.to_string(), c.fingerprint.clone()),
    ];
    crate::archive::table::write_table(
        &dir.join(SECTIONS_PARQUET),
        &table,
        &units,
        |_| false,
        &metadata,
    )?;
    Ok(table)
}

/// The response class, period (in T_e) and transient residue of each run.
fn response_columns(responses: &[Option<&crate::response::Response>]) -> [(String, Column); 3] {
    [
        (
            Col::Response.name(),
            Column::Str(
                responses
                    .iter()
                    .map(|r| r.map(|r| r.class.name()))
                    .collect(),
            ),
        ),
        (
            Col::ResponsePeriod.name(),
            Column::I64(
                responses
                    .iter()
                    .map(|r| r.and_then(|r| r.class.period()).map(i64::from))
                    .collect(),
            ),
        ),
        (
            Col::TransientResidue.name(),
            Column::F64(
                responses
                    .iter()
                    .map(|r| r.and_then(|r| r.residue))
                    .collect(),
            ),
        ),
    ]
}

/// The largest Lyapunov exponent and its halves (null where not asked for).
fn lyapunov_columns(metrics: &[Option<&RunMetrics>]) -> [(String, Column); 3] {
    use crate::solver::lyapunov::Lyapunov;
    let col = |f: fn(&Lyapunov) -> Option<f64>| {
        Column::F64(
            metrics
                .iter()
                .map(|m| m.and_then(|m| m.lyapunov.as_ref()).and_then(f))
                .collect(),
        )
    };
    [
        (Col::Lyapunov.name(), col(|l| Some(l.exponent_per_s))),
        (Col::LyapunovFirstHalf.name(), col(|l| l.first_half_per_s)),
        (Col::LyapunovSecondHalf.name(), col(|l| l.second_half_per_s)),
    ]
}

/// The metric columns of runs with these metrics (None: the run has none): every metric of
/// every mesh, then the run-level ones; (name, column, unit).
fn metric_columns(
    c: &Campaign,
    metrics: &[Option<&RunMetrics>],
) -> Vec<(String, Column, &'static str)> {
    let mut out = Vec::new();
    for (k, m) in c.meshes.iter().map(|m| &m.id).enumerate() {
        for metric in MeshMetric::ALL {
            let col = metrics
                .iter()
                .map(|r| r.and_then(|r| r.meshes.get(k)).map(|mm| mm.value(metric)))
                .collect();
            out.push((Col::mesh(m, metric).name(), Column::F64(col), metric.unit()));
        }
        for stat in [PeakStat::P50, PeakStat::P95] {
            let col = metrics
                .iter()
                .map(|r| r.and_then(|r| r.cycle_peaks_of(m)).map(|c| c.get(stat)))
                .collect();
            out.push((stat.mesh_column(m).name(), Column::F64(col), "1"));
        }
        // Only a mesh of a stage shared by parallel branches has a load-sharing coefficient.
        let shares = |r: &RunMetrics| r.load_sharing.iter().any(|l| l.id == *m);
        if metrics.iter().flatten().any(|r| shares(r)) {
            for stat in LscStat::ALL {
                let col = metrics
                    .iter()
                    .map(|r| {
                        r.and_then(|r| r.load_sharing.iter().find(|l| l.id == *m))
                            .and_then(|l| l.get(stat))
                    })
                    .collect();
                out.push((stat.mesh_column(m).name(), Column::F64(col), "1"));
            }
        }
    }
    out.extend(axial_columns(metrics));
    let fields: Vec<Option<[_; 7]>> = metrics.iter().map(|r| r.map(RunMetrics::fields)).collect();
    for (j, (metric, kind)) in RunMetrics::default().fields().into_iter().enumerate() {
        let values = fields.iter().map(|f| f.map(|f| f[j].1));
        let col = match kind {
            RunValue::Count(_) => Column::I64(
                values
                    .map(|v| match v {
                        Some(RunValue::Count(n)) => Some(i64::try_from(n).unwrap_or(i64::MAX)),
                        _ => None,
                    })
                    .collect(),
            ),
            RunValue::Real(_) => Column::F64(
                values
                    .map(|v| match v {
                        Some(RunValue::Real(x)) => Some(x),
                        _ => None,
                    })
                    .collect(),
            ),
        };
        out.push((Col::Run(metric).name(), col, metric.unit()));
    }
    out
}

/// The axial forces of the runs' helical gears and meshes (`<owner>_axial_force_<stat>`), owners
/// in the order they first appear (null where a run has none: a spur run of a campaign over
/// the helix angle).
fn axial_columns(metrics: &[Option<&RunMetrics>]) -> Vec<(String, Column, &'static str)> {
    let mut owners: Vec<&str> = Vec::new();
    for a in metrics.iter().flatten().flat_map(|r| &r.axial_forces) {
        if !owners.contains(&a.id.as_str()) {
            owners.push(&a.id);
        }
    }
    let mut out = Vec::new();
    for owner in owners {
        for stat in AxialStat::ALL {
            let col = metrics
                .iter()
                .map(|r| {
                    let a = (*r)?.axial_forces.iter().find(|a| a.id == owner)?;
                    Some(match stat {
                        AxialStat::Mean => a.mean_n,
                        AxialStat::Min => a.min_n,
                        AxialStat::Max => a.max_n,
                    })
                })
                .collect();
            out.push((stat.column(owner).name(), Column::F64(col), "N"));
        }
    }
    out
}

/// Counts by status.
pub fn counts<'a>(states: impl IntoIterator<Item = &'a RunState>) -> StatusCounts {
    let mut c = StatusCounts::default();
    for s in states {
        match s {
            RunState::Done(s) if s.status == RunStatus::Ok => c.ok += 1,
            RunState::Done(_) => c.failed += 1,
            RunState::NotDone { .. } => c.missing += 1,
        }
    }
    c
}

/// Write DIR/summary.parquet from the complete runs of `states` (rows of missing runs left out).
pub fn write_summary_table(
    c: &Campaign,
    dir: &Path,
    states: &[(&RunPoint, RunState)],
) -> Result<Table, OutputError> {
    let done: Vec<(&RunPoint, &RunState)> = states
        .iter()
        .filter(|(_, s)| s.is_done())
        .map(|(p, s)| (*p, s))
        .collect();
    let (table, units) = summary_table(c, &done);
    let meshes = serde_json::to_string(&c.meshes).unwrap_or_default();
    let metadata = vec![
        (META_VERSION.to_string(), crate::VERSION.to_string()),
        (META_CAMPAIGN.to_string(), c.name.clone()),
        (META_FINGERPRINT.to_string(), c.fingerprint.clone()),
        (META_MESHES.to_string(), meshes),
    ];
    let nullable = |name: &str| {
        name != RUN_ID && name != STATUS && !c.axes.iter().any(|a: &Axis| a.name == name)
    };
    crate::archive::table::write_table(
        &dir.join(SUMMARY_PARQUET),
        &table,
        &units,
        nullable,
        &metadata,
    )?;
    Ok(table)
}
