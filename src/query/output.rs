//! Writing a result table as an aligned text table, CSV, JSON or Parquet.

use crate::archive::{Column, Table};
use crate::sinks::atomic::AtomicFile;
use anyhow::bail;
use arrow::array::{ArrayRef, BooleanArray, Float64Array, Int64Array, StringArray};
use arrow::datatypes::{DataType, Field, Schema};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputFormat {
    Table,
    Csv,
    Json,
    Parquet,
}

/// Write `table` (plus `notes`, printed after a text table) to `out` or stdout.
pub fn emit(
    table: &Table,
    format: OutputFormat,
    out: Option<&Path>,
    notes: &[String],
) -> anyhow::Result<()> {
    let bytes = match format {
        OutputFormat::Table => {
            let mut s = text_table(table);
            for n in notes {
                s.push_str(n);
                s.push('\n');
            }
            s.into_bytes()
        }
        OutputFormat::Csv => csv(table).into_bytes(),
        OutputFormat::Json => serde_json::to_vec_pretty(&json(table))?,
        OutputFormat::Parquet => {
            let Some(path) = out else {
                bail!("--format parquet needs --out FILE");
            };
            return write_parquet(table, path);
        }
    };
    match out {
        Some(path) => crate::sinks::atomic::write(path, &bytes)?,
        None => std::io::stdout().write_all(&bytes)?,
    }
    Ok(())
}

fn cell(c: &Column, i: usize) -> String {
    match c {
        Column::F64(v) => v[i].map_or(String::new(), |x| format!("{x:.6}")),
        _ => c.text(i),
    }
}

fn text_table(t: &Table) -> String {
    let widths: Vec<usize> = t
        .names
        .iter()
        .zip(&t.columns)
        .map(|(n, c)| {
            (0..t.rows())
                .map(|i| cell(c, i).len())
                .max()
                .unwrap_or(0)
                .max(n.len())
        })
        .collect();
    let mut s = String::new();
    let line = |cells: Vec<String>| {
        cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect::<Vec<_>>()
            .join("  ")
            + "\n"
    };
    s.push_str(&line(t.names.clone()));
    for i in 0..t.rows() {
        s.push_str(&line(t.columns.iter().map(|c| cell(c, i)).collect()));
    }
    s
}

fn csv(t: &Table) -> String {
    let quote = |x: String| {
        if x.contains([',', '"', '\n']) {
            format!("\"{}\"", x.replace('"', "\"\""))
        } else {
            x
        }
    };
    let mut s = t
        .names
        .iter()
        .cloned()
        .map(quote)
        .collect::<Vec<_>>()
        .join(",")
        + "\n";
    for i in 0..t.rows() {
        s += &(t
            .columns
            .iter()
            .map(|c| quote(c.text(i)))
            .collect::<Vec<_>>()
            .join(",")
            + "\n");
    }
    s
}

fn json(t: &Table) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = (0..t.rows())
        .map(|i| {
            let mut m = serde_json::Map::new();
            for (n, c) in t.names.iter().zip(&t.columns) {
                let v = match c {
                    Column::F64(v) => {
                        v[i].map_or(serde_json::Value::Null, |x| serde_json::json!(x))
                    }
                    Column::I64(v) => {
                        v[i].map_or(serde_json::Value::Null, |x| serde_json::json!(x))
                    }
                    Column::Bool(v) => {
                        v[i].map_or(serde_json::Value::Null, |x| serde_json::json!(x))
                    }
                    Column::Str(v) => v[i]
                        .clone()
                        .map_or(serde_json::Value::Null, serde_json::Value::String),
                };
                m.insert(n.clone(), v);
            }
            serde_json::Value::Object(m)
        })
        .collect();
    serde_json::Value::Array(rows)
}

fn write_parquet(t: &Table, path: &Path) -> anyhow::Result<()> {
    let mut fields = Vec::new();
    let mut arrays: Vec<ArrayRef> = Vec::new();
    for (n, c) in t.names.iter().zip(&t.columns) {
        let (ty, a): (DataType, ArrayRef) = match c {
            Column::F64(v) => (DataType::Float64, Arc::new(Float64Array::from(v.clone()))),
            Column::I64(v) => (DataType::Int64, Arc::new(Int64Array::from(v.clone()))),
            Column::Bool(v) => (DataType::Boolean, Arc::new(BooleanArray::from(v.clone()))),
            Column::Str(v) => (DataType::Utf8, Arc::new(StringArray::from(v.clone()))),
        };
        fields.push(Field::new(n, ty, true));
        arrays.push(a);
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = arrow::record_batch::RecordBatch::try_new(schema.clone(), arrays)?;
    let props = crate::sinks::parquet::writer_properties(
        &schema,
        &[("geardyn.version".into(), crate::VERSION.into())],
        1 << 20,
    )?;
    let (guard, file) = AtomicFile::create(path)?;
    let mut w = parquet::arrow::ArrowWriter::try_new(file, schema, Some(props))?;
    w.write(&batch)?;
    guard.commit(w.into_inner()?)?;
    Ok(())
}
