//! Reading the archive back: run folders, campaign folders, trajectories and summary tables.
//! Every error names the file or column at fault.

use anyhow::{Context, bail};
use arrow::array::{Array, AsArray};
use arrow::datatypes::{DataType, Float64Type, Int8Type, Int64Type};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};

/// What a path on the command line points at.
pub enum Target {
    /// A campaign directory (manifest.json, summary.parquet).
    Campaign(PathBuf),
    /// A run directory (summary.json, maybe trajectory.parquet).
    Run(PathBuf),
}

pub fn classify(path: &Path) -> anyhow::Result<Target> {
    if !path.exists() {
        bail!("{}: no such file or directory", path.display());
    }
    if path.is_dir() && path.join("manifest.json").exists() {
        return Ok(Target::Campaign(path.to_path_buf()));
    }
    if path.is_dir()
        && (path.join(crate::run::SUMMARY_FILE).exists()
            || path.join(crate::run::TRAJECTORY_FILE).exists())
    {
        return Ok(Target::Run(path.to_path_buf()));
    }
    if path.is_file()
        && path
            .file_name()
            .is_some_and(|n| n == crate::run::TRAJECTORY_FILE)
    {
        return Ok(Target::Run(
            path.parent().unwrap_or(Path::new(".")).to_path_buf(),
        ));
    }
    bail!(
        "{} is neither a campaign directory (with manifest.json) nor a run directory (with summary.json or trajectory.parquet)",
        path.display()
    )
}

/// The trajectory file of a run given as a run folder or as the file itself.
pub fn trajectory_path(run: &Path) -> anyhow::Result<PathBuf> {
    let p = if run.is_dir() {
        run.join(crate::run::TRAJECTORY_FILE)
    } else {
        run.to_path_buf()
    };
    if !p.exists() {
        bail!(
            "{}: no trajectory here (run with --formats parquet to write one)",
            p.display()
        );
    }
    Ok(p)
}

/// A column of a table read back, nullable.
#[derive(Debug, Clone)]
pub enum Column {
    F64(Vec<Option<f64>>),
    I64(Vec<Option<i64>>),
    Str(Vec<Option<String>>),
    Bool(Vec<Option<bool>>),
}

impl Column {
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::Str(v) => v.len(),
            Column::Bool(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` as f64, when numeric.
    pub fn f64(&self, i: usize) -> Option<f64> {
        match self {
            Column::F64(v) => v[i],
            Column::I64(v) => v[i].map(|x| x as f64),
            _ => None,
        }
    }

    /// Value `i` as text.
    pub fn text(&self, i: usize) -> String {
        match self {
            Column::F64(v) => v[i].map_or(String::new(), |x| format!("{x}")),
            Column::I64(v) => v[i].map_or(String::new(), |x| x.to_string()),
            Column::Str(v) => v[i].clone().unwrap_or_default(),
            Column::Bool(v) => v[i].map_or(String::new(), |x| x.to_string()),
        }
    }
}

/// A small table held in memory: names and columns of equal length.
#[derive(Debug, Clone, Default)]
pub struct Table {
    pub names: Vec<String>,
    pub columns: Vec<Column>,
}

impl Table {
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Column::len)
    }

    pub fn column(&self, name: &str) -> Option<&Column> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i])
    }
}

fn open_reader(path: &Path) -> anyhow::Result<ParquetRecordBatchReaderBuilder<std::fs::File>> {
    let file =
        std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    ParquetRecordBatchReaderBuilder::try_new(file).with_context(|| {
        format!(
            "{}: not a readable Parquet file (truncated or corrupt?)",
            path.display()
        )
    })
}

/// Read a whole (small) Parquet table, e.g. a campaign's summary.parquet.
pub fn read_table(path: &Path) -> anyhow::Result<Table> {
    let reader = open_reader(path)?.build()?;
    let mut table = Table::default();
    for batch in reader {
        let batch = batch.with_context(|| {
            format!(
                "{}: unreadable data (truncated or corrupt?)",
                path.display()
            )
        })?;
        if table.names.is_empty() {
            for f in batch.schema().fields() {
                table.names.push(f.name().clone());
                table.columns.push(match f.data_type() {
                    DataType::Float64 => Column::F64(Vec::new()),
                    DataType::Int64 => Column::I64(Vec::new()),
                    DataType::Boolean => Column::Bool(Vec::new()),
                    _ => Column::Str(Vec::new()),
                });
            }
        }
        for (col, array) in table.columns.iter_mut().zip(batch.columns()) {
            let valid = |i: usize| !array.is_null(i);
            match col {
                Column::F64(v) => {
                    let a = array.as_primitive::<Float64Type>();
                    v.extend((0..a.len()).map(|i| valid(i).then(|| a.value(i))));
                }
                Column::I64(v) => {
                    let a = array.as_primitive::<Int64Type>();
                    v.extend((0..a.len()).map(|i| valid(i).then(|| a.value(i))));
                }
                Column::Bool(v) => {
                    let a = array.as_boolean();
                    v.extend((0..a.len()).map(|i| valid(i).then(|| a.value(i))));
                }
                Column::Str(v) => {
                    let a = arrow::compute::cast(array, &DataType::Utf8)?;
                    let a = a.as_string::<i32>();
                    v.extend((0..a.len()).map(|i| valid(i).then(|| a.value(i).to_string())));
                }
            }
        }
    }
    Ok(table)
}

/// Selected signals of a trajectory, as f64, within [from, to) seconds.
pub struct Signals {
    pub t: Vec<f64>,
    pub names: Vec<String>,
    pub values: Vec<Vec<f64>>,
    pub units: Vec<String>,
    /// The resolved scenario stored in the file.
    pub scenario_toml: Option<String>,
}

pub fn read_signals(
    path: &Path,
    names: &[String],
    from_s: Option<f64>,
    to_s: Option<f64>,
) -> anyhow::Result<Signals> {
    let builder = open_reader(path)?;
    let schema = builder.schema().clone();
    let scenario_toml = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|k| k.key == "geardyn.scenario_toml"))
        .and_then(|k| k.value.clone());
    let mut wanted = vec!["t".to_string()];
    wanted.extend(names.iter().cloned());
    let mut indices = Vec::new();
    let mut units = Vec::new();
    for n in &wanted {
        let Some((i, f)) = schema.column_with_name(n) else {
            let available: Vec<&str> = schema
                .fields()
                .iter()
                .map(|f| f.name().as_str())
                .filter(|c| *c != "t")
                .collect();
            bail!(
                "{}: no column `{n}` (columns: {})",
                path.display(),
                available.join(", ")
            );
        };
        indices.push(i);
        units.push(f.metadata().get("unit").cloned().unwrap_or_default());
    }
    let mask = ProjectionMask::roots(builder.parquet_schema(), indices.clone());
    let reader = builder.with_projection(mask).build()?;
    let mut t = Vec::new();
    let mut values = vec![Vec::new(); names.len()];
    let mut span = (f64::INFINITY, f64::NEG_INFINITY);
    for batch in reader {
        let batch = batch.with_context(|| {
            format!(
                "{}: unreadable data (truncated or corrupt?)",
                path.display()
            )
        })?;
        let col = |name: &str| -> anyhow::Result<Vec<f64>> {
            let a = batch.column_by_name(name).expect("projected");
            Ok(match a.data_type() {
                DataType::Float64 => a.as_primitive::<Float64Type>().values().to_vec(),
                DataType::Int8 => a
                    .as_primitive::<Int8Type>()
                    .values()
                    .iter()
                    .map(|&x| x as f64)
                    .collect(),
                other => bail!(
                    "{}: column `{name}` has type {other}, not a number",
                    path.display()
                ),
            })
        };
        let tb = col("t")?;
        // The file's whole span, for the message if the window turns out empty.
        if let (Some(&a), Some(&b)) = (tb.first(), tb.last()) {
            span = (span.0.min(a), span.1.max(b));
        }
        let keep: Vec<bool> = tb
            .iter()
            .map(|&x| from_s.is_none_or(|f| x >= f) && to_s.is_none_or(|e| x < e))
            .collect();
        t.extend(tb.iter().zip(&keep).filter(|(_, k)| **k).map(|(x, _)| *x));
        for (v, n) in values.iter_mut().zip(names) {
            v.extend(
                col(n)?
                    .into_iter()
                    .zip(&keep)
                    .filter(|(_, k)| **k)
                    .map(|(x, _)| x),
            );
        }
    }
    if t.len() < 2 {
        bail!(
            "{}: the window [{}, {}) holds {} samples; the file covers {}",
            path.display(),
            from_s.map_or("start".into(), |f| format!("{f} s")),
            to_s.map_or("end".into(), |e| format!("{e} s")),
            t.len(),
            if span.0 <= span.1 {
                format!("{:.6} s to {:.6} s", span.0, span.1)
            } else {
                "no samples".to_string()
            }
        );
    }
    units.remove(0);
    Ok(Signals {
        t,
        names: names.to_vec(),
        values,
        units,
        scenario_toml,
    })
}

/// All column names of a trajectory.
pub fn trajectory_columns(path: &Path) -> anyhow::Result<Vec<String>> {
    Ok(open_reader(path)?
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect())
}
