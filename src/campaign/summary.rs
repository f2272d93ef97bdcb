//! `summary.parquet`: one row per completed run, built from the per-run summaries (so a merge
//! of shards and a single-process run produce the same table).

use super::definition::{AxisValue, Campaign};
use super::manifest::StatusCounts;
use crate::run::SUMMARY_FILE;
use crate::sinks::atomic::AtomicFile;
use crate::sinks::parquet::writer_properties;
use anyhow::Context;
use arrow::array::{ArrayRef, BooleanBuilder, Float64Builder, Int64Builder, StringBuilder};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::ArrowWriter;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

pub const SUMMARY_PARQUET: &str = "summary.parquet";

/// Per-mesh metric columns `<mesh>_<metric>`, with units.
const MESH_METRICS: [(&str, &str); 7] = [
    ("peak_kv", "1"),
    ("min_kv", "1"),
    ("mean_kv", "1"),
    ("rms_kv", "1"),
    ("mean_force_n", "N"),
    ("separation_fraction", "1"),
    ("back_contact_fraction", "1"),
];

enum Col {
    Str(StringBuilder),
    F64(Float64Builder),
    I64(Int64Builder),
    Bool(BooleanBuilder),
}

impl Col {
    fn finish(&mut self) -> ArrayRef {
        match self {
            Col::Str(b) => Arc::new(b.finish()),
            Col::F64(b) => Arc::new(b.finish()),
            Col::I64(b) => Arc::new(b.finish()),
            Col::Bool(b) => Arc::new(b.finish()),
        }
    }
}

fn field(name: &str, ty: DataType, nullable: bool, unit: &str) -> Field {
    Field::new(name, ty, nullable)
        .with_metadata(HashMap::from([("unit".to_string(), unit.to_string())]))
}

/// Column type of an axis: booleans, integers, numbers (mixed int/float) or strings.
fn axis_type(values: &[AxisValue]) -> DataType {
    if values.iter().all(|v| matches!(v, AxisValue::Bool(_))) {
        DataType::Boolean
    } else if values.iter().all(|v| matches!(v, AxisValue::Int(_))) {
        DataType::Int64
    } else if values
        .iter()
        .all(|v| matches!(v, AxisValue::Int(_) | AxisValue::Float(_)))
    {
        DataType::Float64
    } else {
        DataType::Utf8
    }
}

/// Read every run's summary and write DIR/summary.parquet. Returns the status counts.
pub fn write_summary_table(c: &Campaign, dir: &Path) -> anyhow::Result<StatusCounts> {
    let base = crate::scenario::from_str(&c.base_text, &c.base_origin, &[])?;
    let mesh_ids: Vec<&String> = base.scenario.meshes.keys().collect();

    let mut fields = vec![field("run_id", DataType::Utf8, false, "")];
    let mut cols = vec![Col::Str(StringBuilder::new())];
    let axis_types: Vec<DataType> = c.axes.iter().map(|a| axis_type(&a.values)).collect();
    for (a, ty) in c.axes.iter().zip(&axis_types) {
        fields.push(field(&a.name, ty.clone(), false, ""));
        cols.push(match ty {
            DataType::Boolean => Col::Bool(BooleanBuilder::new()),
            DataType::Int64 => Col::I64(Int64Builder::new()),
            DataType::Float64 => Col::F64(Float64Builder::new()),
            _ => Col::Str(StringBuilder::new()),
        });
    }
    fields.push(field("status", DataType::Utf8, false, ""));
    cols.push(Col::Str(StringBuilder::new()));
    fields.push(field("error", DataType::Utf8, true, ""));
    cols.push(Col::Str(StringBuilder::new()));
    for m in &mesh_ids {
        for (metric, unit) in MESH_METRICS {
            fields.push(field(
                &format!("{m}_{metric}"),
                DataType::Float64,
                true,
                unit,
            ));
            cols.push(Col::F64(Float64Builder::new()));
        }
    }
    for (name, unit) in [("steps", ""), ("rhs_evals", "")] {
        fields.push(field(name, DataType::Int64, true, unit));
        cols.push(Col::I64(Int64Builder::new()));
    }
    fields.push(field("wall_time_s", DataType::Float64, true, "s"));
    cols.push(Col::F64(Float64Builder::new()));

    let mut counts = StatusCounts::default();
    for p in &c.points {
        let path = c.run_dir(dir, p).join(SUMMARY_FILE);
        let Ok(bytes) = std::fs::read(&path) else {
            counts.missing += 1;
            continue;
        };
        let s: serde_json::Value = serde_json::from_slice(&bytes)
            .with_context(|| format!("{} is not valid JSON", path.display()))?;
        let ok = s["status"] == "ok";
        if ok {
            counts.ok += 1;
        } else {
            counts.failed += 1;
        }
        let mut it = cols.iter_mut();
        let Some(Col::Str(id)) = it.next() else {
            unreachable!()
        };
        id.append_value(&p.id);
        for (v, col) in p.values.iter().zip(it.by_ref()) {
            match (col, v) {
                (Col::Bool(b), AxisValue::Bool(x)) => b.append_value(*x),
                (Col::I64(b), AxisValue::Int(x)) => b.append_value(*x),
                (Col::F64(b), AxisValue::Int(x)) => b.append_value(*x as f64),
                (Col::F64(b), AxisValue::Float(x)) => b.append_value(*x),
                (Col::Str(b), v) => b.append_value(match v {
                    AxisValue::Str(s) => s.clone(),
                    other => serde_json::to_string(other).expect("serialises"),
                }),
                _ => unreachable!("column type follows the axis values"),
            }
        }
        let mut next_str = |v: Option<&str>| match it.next() {
            Some(Col::Str(b)) => b.append_option(v),
            _ => unreachable!(),
        };
        next_str(s["status"].as_str());
        next_str(s["error"].as_str());
        let metrics = &s["metrics"];
        for (mi, _) in mesh_ids.iter().enumerate() {
            for (metric, _) in MESH_METRICS {
                let Some(Col::F64(b)) = it.next() else {
                    unreachable!()
                };
                b.append_option(metrics["meshes"][mi][metric].as_f64());
            }
        }
        for name in ["steps", "rhs_evals"] {
            let Some(Col::I64(b)) = it.next() else {
                unreachable!()
            };
            b.append_option(metrics[name].as_i64());
        }
        let Some(Col::F64(b)) = it.next() else {
            unreachable!()
        };
        b.append_option(metrics["wall_time_s"].as_f64());
    }

    let schema = Arc::new(Schema::new(fields));
    let arrays: Vec<ArrayRef> = cols.iter_mut().map(Col::finish).collect();
    let batch = RecordBatch::try_new(schema.clone(), arrays)?;
    let metadata = vec![
        ("geardyn.version".to_string(), crate::VERSION.to_string()),
        ("geardyn.campaign".to_string(), c.name.clone()),
        ("geardyn.fingerprint".to_string(), c.fingerprint.clone()),
    ];
    let props = writer_properties(&schema, &metadata, 1 << 20)?;
    let dest = dir.join(SUMMARY_PARQUET);
    let (guard, file) = AtomicFile::create(&dest)?;
    let mut w = ArrowWriter::try_new(file, schema, Some(props))?;
    w.write(&batch)?;
    let file = w.into_inner()?;
    guard.commit(file)?;
    Ok(counts)
}
