//! `summary.parquet`: one row per run, built from the per-run summaries (so a merge of shards
//! and a single-process run produce the same table).
//!
//! One column spec owns the layout: the fixed columns, one typed column per axis, and the
//! metric columns, which come from exhaustive destructuring of the metrics structs (a new
//! metric does not compile until it has a column). The same spec yields the reserved names an
//! axis may not take.

use super::definition::{Axis, Campaign, RunPoint};
use crate::archive::names::{
    META_CAMPAIGN, META_FINGERPRINT, META_MESHES, META_VERSION, SUMMARY_PARQUET,
};
use crate::archive::{AxisValue, Column, RunState, RunStatus, StatusCounts, Table};
use crate::error::OutputError;
use crate::metrics::{MeshMetrics, RunMetrics};
use std::path::Path;

/// Columns before the axes and after them, whatever the campaign.
pub const RUN_ID: &str = "run_id";
pub const STATUS: &str = "status";
pub const ERROR: &str = "error";
pub const DIRECTION: &str = "direction";

/// A metric column's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Metric {
    F64(f64),
    I64(i64),
}

impl Metric {
    fn as_i64(self) -> Option<i64> {
        match self {
            Metric::I64(v) => Some(v),
            Metric::F64(_) => None,
        }
    }

    fn as_f64(self) -> Option<f64> {
        match self {
            Metric::F64(v) => Some(v),
            Metric::I64(_) => None,
        }
    }
}

/// The run-level metric columns: (name, unit, value).
pub fn run_metric_columns(r: &RunMetrics) -> [(&'static str, &'static str, Metric); 7] {
    let RunMetrics {
        meshes: _,
        steps,
        rejected_steps,
        rhs_evals,
        record_start_s,
        record_end_s,
        rigid_mode_drift_rad,
        wall_time_s,
    } = r;
    let int = |v: u64| Metric::I64(i64::try_from(v).unwrap_or(i64::MAX));
    [
        ("steps", "", int(*steps)),
        ("rejected_steps", "", int(*rejected_steps)),
        ("rhs_evals", "", int(*rhs_evals)),
        ("record_start_s", "s", Metric::F64(*record_start_s)),
        ("record_end_s", "s", Metric::F64(*record_end_s)),
        (
            "rigid_mode_drift_rad",
            "rad",
            Metric::F64(*rigid_mode_drift_rad),
        ),
        ("wall_time_s", "s", Metric::F64(*wall_time_s)),
    ]
}

/// Every column name of a summary table with these meshes, other than the axes' own; plus the
/// names query derives (`stage<N>_peak_kv`, `source`, `runs`): no axis may take one.
pub fn reserved_names(mesh_ids: &[&str], stages: u32) -> Vec<String> {
    let mut names: Vec<String> = [RUN_ID, STATUS, ERROR, DIRECTION, "source", "runs"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for m in mesh_ids {
        for (suffix, _, _) in MeshMetrics::default().fields() {
            names.push(format!("{m}_{suffix}"));
            names.push(format!("best_{m}_{suffix}"));
        }
    }
    for (name, _, _) in run_metric_columns(&RunMetrics::default()) {
        names.push(name.to_string());
    }
    for s in 1..=stages.max(1) {
        names.push(format!("stage{s}_peak_kv"));
        names.push(format!("best_stage{s}_peak_kv"));
    }
    names
}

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
    push(
        &mut t,
        RUN_ID.into(),
        Column::Str(points.iter().map(|(p, _)| Some(p.id.clone())).collect()),
        "",
    );
    for (k, a) in c.axes.iter().enumerate() {
        let values: Vec<&AxisValue> = points.iter().map(|(p, _)| &p.values[k]).collect();
        push(&mut t, a.name.clone(), axis_column(&values), "");
    }
    if c.has_directions() {
        let dirs = points
            .iter()
            .map(|(p, _)| p.direction.map(|d| d.name().to_string()))
            .collect();
        push(&mut t, DIRECTION.into(), Column::Str(dirs), "");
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
    push(&mut t, STATUS.into(), Column::Str(status), "");
    let errors = points
        .iter()
        .map(|(_, s)| summary(s).and_then(|s| s.error.clone()))
        .collect();
    push(&mut t, ERROR.into(), Column::Str(errors), "");
    let metrics: Vec<Option<&RunMetrics>> = points
        .iter()
        .map(|(_, s)| summary(s).and_then(|s| s.metrics.as_ref()))
        .collect();
    for (k, m) in c.mesh_ids.iter().enumerate() {
        for (j, (suffix, unit, _)) in MeshMetrics::default().fields().into_iter().enumerate() {
            let col = metrics
                .iter()
                .map(|r| r.and_then(|r| r.meshes.get(k)).map(|mm| mm.fields()[j].2))
                .collect();
            push(&mut t, format!("{m}_{suffix}"), Column::F64(col), unit);
        }
    }
    for (j, (name, unit, kind)) in run_metric_columns(&RunMetrics::default())
        .into_iter()
        .enumerate()
    {
        let values = metrics
            .iter()
            .map(|r| r.map(|r| run_metric_columns(r)[j].2));
        let col = match kind {
            Metric::I64(_) => Column::I64(values.map(|v| v.and_then(Metric::as_i64)).collect()),
            Metric::F64(_) => Column::F64(values.map(|v| v.and_then(Metric::as_f64)).collect()),
        };
        push(&mut t, name.to_string(), col, unit);
    }
    (t, units)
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
