//! Reading Parquet back: small tables (summary.parquet) and selected signals of a trajectory.
//! Every error names the file, and for bad values the column and row.

use super::names::{META_RUN_FACTS, META_SCENARIO_TOML, TRAJECTORY_FILE};
use super::run_summary::RunFacts;
use crate::error::ArchiveError;
use arrow::array::{Array, ArrayRef, AsArray};
use arrow::datatypes::{DataType, Float64Type, Int64Type};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::{Path, PathBuf};

/// A column of a table read back, nullable.
#[derive(Debug, Clone, PartialEq)]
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

    /// The same column with its rows in `order`.
    pub fn reordered(&self, order: &[usize]) -> Column {
        match self {
            Column::F64(v) => Column::F64(order.iter().map(|&i| v[i]).collect()),
            Column::I64(v) => Column::I64(order.iter().map(|&i| v[i]).collect()),
            Column::Bool(v) => Column::Bool(order.iter().map(|&i| v[i]).collect()),
            Column::Str(v) => Column::Str(order.iter().map(|&i| v[i].clone()).collect()),
        }
    }
}

/// A small table held in memory: names and columns of equal length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub columns: Vec<Column>,
    /// File key-value metadata, when read from a file.
    pub metadata: Vec<(String, String)>,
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

    pub fn push(&mut self, name: impl Into<String>, column: Column) {
        self.names.push(name.into());
        self.columns.push(column);
    }

    pub fn meta(&self, key: &str) -> Option<&str> {
        self.metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

fn open_reader(
    path: &Path,
) -> Result<ParquetRecordBatchReaderBuilder<std::fs::File>, ArchiveError> {
    let file = std::fs::File::open(path).map_err(|e| ArchiveError::io(path, &e))?;
    ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| {
        ArchiveError::invalid(
            path,
            format!("not a readable Parquet file (truncated or corrupt?): {e}"),
        )
    })
}

fn unreadable(path: &Path) -> impl Fn(arrow::error::ArrowError) -> ArchiveError + '_ {
    move |e| {
        ArchiveError::invalid(
            path,
            format!("unreadable data (truncated or corrupt?): {e}"),
        )
    }
}

fn file_metadata(
    builder: &ParquetRecordBatchReaderBuilder<std::fs::File>,
) -> Vec<(String, String)> {
    builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .into_iter()
        .flatten()
        .filter_map(|kv| Some((kv.key.clone(), kv.value.clone()?)))
        .collect()
}

fn empty_column(ty: &DataType) -> Column {
    match ty {
        DataType::Float64 | DataType::Float32 => Column::F64(Vec::new()),
        DataType::Int64 | DataType::Int32 | DataType::Int16 | DataType::Int8 => {
            Column::I64(Vec::new())
        }
        DataType::Boolean => Column::Bool(Vec::new()),
        _ => Column::Str(Vec::new()),
    }
}

/// Append an Arrow array to a column read back (numbers widened, anything else as text).
fn append(col: &mut Column, array: &ArrayRef) -> Result<(), arrow::error::ArrowError> {
    let valid = |i: usize| !array.is_null(i);
    match col {
        Column::F64(v) => {
            let a = arrow::compute::cast(array, &DataType::Float64)?;
            let a = a.as_primitive::<Float64Type>();
            v.extend((0..a.len()).map(|i| valid(i).then(|| a.value(i))));
        }
        Column::I64(v) => {
            let a = arrow::compute::cast(array, &DataType::Int64)?;
            let a = a.as_primitive::<Int64Type>();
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
    Ok(())
}

/// Read a whole (small) Parquet table, e.g. a campaign's summary.parquet.
pub fn read_table(path: &Path) -> Result<Table, ArchiveError> {
    let builder = open_reader(path)?;
    let mut table = Table {
        metadata: file_metadata(&builder),
        ..Default::default()
    };
    for f in builder.schema().fields() {
        table.push(f.name().clone(), empty_column(f.data_type()));
    }
    let reader = builder
        .build()
        .map_err(|e| ArchiveError::invalid(path, e))?;
    for batch in reader {
        let batch = batch.map_err(unreadable(path))?;
        for (col, array) in table.columns.iter_mut().zip(batch.columns()) {
            append(col, array).map_err(|e| ArchiveError::invalid(path, e))?;
        }
    }
    Ok(table)
}

/// The trajectory file of a run given as a run folder or as the file itself.
pub fn trajectory_path(run: &Path) -> Result<PathBuf, ArchiveError> {
    if run.join(super::names::MANIFEST_FILE).is_file() {
        return Err(ArchiveError::not_found(
            run,
            format!(
                "is a campaign directory, not a run: give one of its runs, e.g. {}",
                run.join(super::names::RUNS_DIR)
                    .join(super::names::run_dir_name("r00000"))
                    .display()
            ),
        ));
    }
    let p = if run.is_dir() {
        run.join(TRAJECTORY_FILE)
    } else {
        run.to_path_buf()
    };
    if !p.exists() {
        return Err(ArchiveError::not_found(
            &p,
            "no trajectory here (run with --formats parquet to write one)",
        ));
    }
    super::checksum::verify(&p)?;
    Ok(p)
}

/// Selected signals of a trajectory, as f64, within [from, to) seconds.
#[derive(Debug, Clone)]
pub struct Signals {
    pub t: Vec<f64>,
    pub names: Vec<String>,
    pub values: Vec<Vec<f64>>,
    pub units: Vec<String>,
    /// The gear or mesh each column belongs to (its fixed colour), from the stored meanings.
    pub owners: Vec<Option<crate::sample::Owner>>,
    /// The resolved scenario stored in the file.
    pub scenario_toml: Option<String>,
    /// The run's derived facts stored in the file.
    pub facts: Option<RunFacts>,
}

/// Tables of less data than this are written uncompressed.
const SMALL_TABLE_BYTES: usize = 64 << 10;

/// A time window [from, to) seconds; None = open.
#[derive(Debug, Clone, Copy, Default)]
pub struct Window {
    pub from_s: Option<f64>,
    pub to_s: Option<f64>,
}

impl Window {
    fn holds(&self, t: f64) -> bool {
        self.from_s.is_none_or(|f| t >= f) && self.to_s.is_none_or(|e| t < e)
    }

    fn describe(&self) -> String {
        format!(
            "[{}, {})",
            self.from_s.map_or("start".into(), |f| format!("{f} s")),
            self.to_s.map_or("end".into(), |e| format!("{e} s"))
        )
    }
}

/// Read `t` and the columns `names` of a trajectory within `window`. Nulls and non-finite
/// values are refused with their column and row: no analysis is done on them silently.
pub fn read_signals(
    path: &Path,
    names: &[String],
    window: Window,
) -> Result<Signals, ArchiveError> {
    let builder = open_reader(path)?;
    let meta = file_metadata(&builder);
    let get = |k: &str| {
        meta.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
    };
    let facts = get(META_RUN_FACTS).and_then(|j| serde_json::from_str(&j).ok());
    let mut wanted = vec![crate::vocab::TIME.to_string()];
    wanted.extend(names.iter().cloned());
    let (indices, mut units) = project(path, &builder, &wanted)?;
    let owners = column_owners(&builder, names);
    let mask = ProjectionMask::roots(builder.parquet_schema(), indices);
    let reader = builder
        .with_projection(mask)
        .build()
        .map_err(|e| ArchiveError::invalid(path, e))?;
    let mut columns = vec![Vec::new(); wanted.len()];
    let mut span = (f64::INFINITY, f64::NEG_INFINITY);
    let mut row0 = 0usize;
    for batch in reader {
        let batch = batch.map_err(unreadable(path))?;
        let mut block = Vec::with_capacity(wanted.len());
        for name in &wanted {
            let array = batch
                .column_by_name(name)
                .ok_or_else(|| ArchiveError::invalid(path, format!("column `{name}` vanished")))?;
            block.push(numbers(path, name, array, row0)?);
        }
        if let (Some(&a), Some(&b)) = (block[0].first(), block[0].last()) {
            span = (span.0.min(a), span.1.max(b));
        }
        let keep: Vec<bool> = block[0].iter().map(|&t| window.holds(t)).collect();
        for (out, values) in columns.iter_mut().zip(block) {
            out.extend(
                values
                    .into_iter()
                    .zip(&keep)
                    .filter(|(_, k)| **k)
                    .map(|(x, _)| x),
            );
        }
        row0 += batch.num_rows();
    }
    let t = columns.remove(0);
    if t.len() < 2 {
        return Err(ArchiveError::invalid(
            path,
            format!(
                "the window {} holds {} samples; the file covers {}",
                window.describe(),
                t.len(),
                if span.0 <= span.1 {
                    format!("{:.6} s to {:.6} s", span.0, span.1)
                } else {
                    "no samples".to_string()
                }
            ),
        ));
    }
    units.remove(0);
    Ok(Signals {
        t,
        names: names.to_vec(),
        values: columns,
        units,
        owners,
        scenario_toml: get(META_SCENARIO_TOML),
        facts,
    })
}

/// Column indices and units of `wanted`, or an error listing what there is.
/// The owner of each of `names`, numbered over every column of the file.
fn column_owners(
    builder: &ParquetRecordBatchReaderBuilder<std::fs::File>,
    names: &[String],
) -> Vec<Option<crate::sample::Owner>> {
    let schema = builder.schema();
    let meanings: Vec<&str> = schema
        .fields()
        .iter()
        .map(|f| f.metadata().get("meaning").map_or("", String::as_str))
        .collect();
    let owners = crate::sample::owners_of_meanings(meanings);
    names
        .iter()
        .map(|n| schema.index_of(n).ok().and_then(|i| owners[i]))
        .collect()
}

fn project(
    path: &Path,
    builder: &ParquetRecordBatchReaderBuilder<std::fs::File>,
    wanted: &[String],
) -> Result<(Vec<usize>, Vec<String>), ArchiveError> {
    let schema = builder.schema();
    let mut indices = Vec::new();
    let mut units = Vec::new();
    for n in wanted {
        let Some((i, f)) = schema.column_with_name(n) else {
            let available: Vec<&str> = schema
                .fields()
                .iter()
                .map(|f| f.name().as_str())
                .filter(|c| *c != crate::vocab::TIME)
                .collect();
            return Err(ArchiveError::invalid(
                path,
                format!("no column `{n}` (columns: {})", available.join(", ")),
            ));
        };
        indices.push(i);
        units.push(f.metadata().get("unit").cloned().unwrap_or_default());
    }
    Ok((indices, units))
}

/// A numeric column as f64, refusing nulls and NaN or infinite values.
fn numbers(path: &Path, name: &str, a: &ArrayRef, row0: usize) -> Result<Vec<f64>, ArchiveError> {
    if let Some(i) = (0..a.len()).find(|&i| a.is_null(i)) {
        return Err(ArchiveError::invalid(
            path,
            format!("column `{name}` has a null at row {}", row0 + i),
        ));
    }
    let v: Vec<f64> = match a.data_type() {
        DataType::Float64 | DataType::Float32 | DataType::Int8 | DataType::Int64 => {
            let cast = arrow::compute::cast(a, &DataType::Float64)
                .map_err(|e| ArchiveError::invalid(path, e))?;
            cast.as_primitive::<Float64Type>().values().to_vec()
        }
        other => {
            return Err(ArchiveError::invalid(
                path,
                format!("column `{name}` has type {other}, not a number"),
            ));
        }
    };
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(ArchiveError::invalid(
            path,
            format!("column `{name}` holds {} at row {}", v[i], row0 + i),
        ));
    }
    Ok(v)
}

/// All column names of a trajectory.
pub fn trajectory_columns(path: &Path) -> Result<Vec<String>, ArchiveError> {
    Ok(open_reader(path)?
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect())
}

/// Write a small table as one Parquet file (the writer settings of every geardyn file), with a
/// `unit` on each field that has one.
pub fn write_table(
    path: &Path,
    t: &Table,
    units: &[&str],
    nullable: impl Fn(&str) -> bool,
    metadata: &[(String, String)],
) -> Result<(), crate::error::OutputError> {
    use crate::error::OutputError;
    use arrow::array::{BooleanArray, Float64Array, Int64Array, StringArray};
    use arrow::datatypes::{Field, Schema};
    let mut fields = Vec::new();
    let mut arrays: Vec<ArrayRef> = Vec::new();
    for (k, (n, c)) in t.names.iter().zip(&t.columns).enumerate() {
        let (ty, a): (DataType, ArrayRef) = match c {
            Column::F64(v) => (
                DataType::Float64,
                std::sync::Arc::new(Float64Array::from(v.clone())),
            ),
            Column::I64(v) => (
                DataType::Int64,
                std::sync::Arc::new(Int64Array::from(v.clone())),
            ),
            Column::Bool(v) => (
                DataType::Boolean,
                std::sync::Arc::new(BooleanArray::from(v.clone())),
            ),
            Column::Str(v) => (
                DataType::Utf8,
                std::sync::Arc::new(StringArray::from(v.clone())),
            ),
        };
        let mut f = Field::new(n, ty, nullable(n) || a.null_count() > 0);
        if let Some(u) = units.get(k).filter(|u| !u.is_empty()) {
            f = f.with_metadata([("unit".to_string(), u.to_string())].into());
        }
        fields.push(f);
        arrays.push(a);
    }
    let schema = std::sync::Arc::new(Schema::new(fields));
    let batch = arrow::record_batch::RecordBatch::try_new(schema.clone(), arrays)
        .map_err(|e| OutputError::new(path, e))?;
    let props = crate::archive::format::parquet_writer_properties(&schema, metadata, 1 << 20);
    let props = if batch.get_array_memory_size() < SMALL_TABLE_BYTES {
        // A zstd context costs more to make than such a table gains from it (creating one for
        // each summary-only run's section and again to read it back was an eighth of a
        // campaign's time under perf).
        props
            .into_builder()
            .set_compression(parquet::basic::Compression::UNCOMPRESSED)
            .build()
    } else {
        props
    };
    let (guard, file) = crate::archive::atomic::AtomicFile::create(path)?;
    let err = |e: parquet::errors::ParquetError| {
        OutputError::new(path, format!("cannot write Parquet: {e}"))
    };
    let mut w = parquet::arrow::ArrowWriter::try_new(file, schema, Some(props)).map_err(err)?;
    w.write(&batch).map_err(err)?;
    guard.commit(w.into_inner().map_err(err)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The codec of the first column chunk of a Parquet file.
    fn codec(path: &Path) -> parquet::basic::Compression {
        let f = std::fs::File::open(path).unwrap();
        let r = parquet::file::reader::SerializedFileReader::new(f).unwrap();
        use parquet::file::reader::FileReader;
        r.metadata().row_group(0).column(0).compression()
    }

    #[test]
    fn small_tables_go_uncompressed_and_large_ones_zstd() {
        let dir = std::env::temp_dir().join(format!("geardyn-codec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let table = |rows: usize| Table {
            names: vec!["x".into()],
            columns: vec![Column::F64((0..rows).map(|i| Some(i as f64)).collect())],
            metadata: Vec::new(),
        };
        for (rows, zstd) in [(100, false), (100_000, true)] {
            let p = dir.join(format!("{rows}.parquet"));
            write_table(&p, &table(rows), &[], |_| false, &[]).unwrap();
            let c = codec(&p);
            assert_eq!(
                matches!(c, parquet::basic::Compression::ZSTD(_)),
                zstd,
                "{rows}: {c:?}"
            );
            assert_eq!(read_table(&p).unwrap().rows(), rows);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
