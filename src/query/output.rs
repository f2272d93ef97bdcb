//! Writing a result table as an aligned text table, CSV, JSON or Parquet.

use crate::archive::{Column, Table};
use crate::error::OutputError;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    Table,
    Csv,
    Json,
    Parquet,
}

/// `table` (plus `notes`, after a text table) as bytes in a text format.
pub fn render_text(
    table: &Table,
    format: OutputFormat,
    notes: &[String],
) -> Result<Vec<u8>, OutputError> {
    Ok(match format {
        OutputFormat::Table => {
            let mut s = text_table(table);
            for n in notes {
                s.push_str(n);
                s.push('\n');
            }
            s.into_bytes()
        }
        OutputFormat::Csv => csv(table).into_bytes(),
        // A table of strings and finite-or-null numbers always encodes.
        OutputFormat::Json => serde_json::to_vec_pretty(&json(table))
            .map_err(|e| OutputError::Stdout(format!("JSON: {e}")))?,
        OutputFormat::Parquet => {
            return Err(OutputError::Stdout(
                "Parquet is binary: --format parquet needs --out FILE".into(),
            ));
        }
    })
}

/// Write `table` into the file `path` in `format` (Parquet or a text format).
pub fn write_file(
    table: &Table,
    format: OutputFormat,
    path: &Path,
    notes: &[String],
) -> Result<(), OutputError> {
    match format {
        OutputFormat::Parquet => crate::archive::table::write_table(
            path,
            table,
            &[],
            |_| true,
            &[(
                crate::archive::names::META_VERSION.into(),
                crate::VERSION.into(),
            )],
        ),
        _ => crate::archive::atomic::write(path, &render_text(table, format, notes)?),
    }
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
