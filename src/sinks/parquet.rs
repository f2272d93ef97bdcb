//! The trajectory as Parquet: one row per recorded step, one column per channel, units in the
//! Arrow field metadata, the resolved scenario in the file metadata. Streams in row groups, so
//! memory stays flat in run length. Settings per shared/design/FORMATS.md.

use super::Sink;
use super::atomic::AtomicFile;
use crate::sample::{Channel, ChannelType, Sample};
use anyhow::Context;
use arrow::array::{ArrayRef, Float64Array, Int8Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterVersion};
use parquet::schema::types::ColumnPath;
use std::collections::HashMap;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

/// Rows per row group: bounds the memory of the writer (about 73 columns x 8 B x rows).
pub const DEFAULT_ROW_GROUP_ROWS: usize = 16_384;

enum Column {
    F64(Vec<f64>),
    I8(Vec<i8>),
}

pub struct ParquetSink {
    guard: AtomicFile,
    writer: ArrowWriter<File>,
    schema: Arc<Schema>,
    columns: Vec<Column>,
    row_group_rows: usize,
    rows: usize,
}

/// The Arrow schema of a trajectory: every field carries `unit` and `meaning` metadata.
pub fn schema(channels: &[Channel]) -> Schema {
    Schema::new(
        channels
            .iter()
            .map(|c| {
                let ty = match c.ty {
                    ChannelType::Float64 => DataType::Float64,
                    ChannelType::Int8 => DataType::Int8,
                };
                Field::new(&c.name, ty, false).with_metadata(HashMap::from([
                    ("unit".to_string(), c.unit.to_string()),
                    ("meaning".to_string(), c.meaning.clone()),
                ]))
            })
            .collect::<Vec<_>>(),
    )
}

/// Writer settings shared by every Parquet file geardyn writes (FORMATS.md): Parquet 2.0, zstd,
/// no dictionaries, byte-stream split on floats, chunk statistics, bounded row groups.
pub fn writer_properties(
    schema: &Schema,
    metadata: &[(String, String)],
    row_group_rows: usize,
) -> anyhow::Result<WriterProperties> {
    let mut props = WriterProperties::builder()
        .set_writer_version(WriterVersion::PARQUET_2_0)
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(3)?))
        .set_dictionary_enabled(false)
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_max_row_group_row_count(Some(row_group_rows))
        .set_key_value_metadata(Some(
            metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ));
    for f in schema
        .fields()
        .iter()
        .filter(|f| f.data_type() == &DataType::Float64)
    {
        // Byte-stream split is the lever that makes full-precision doubles compress.
        props = props.set_column_encoding(
            ColumnPath::from(f.name().as_str()),
            Encoding::BYTE_STREAM_SPLIT,
        );
    }
    Ok(props.build())
}

impl ParquetSink {
    /// `metadata` goes into the file's key-value metadata (scenario, version, ...).
    pub fn create(
        path: &Path,
        channels: &[Channel],
        metadata: &[(String, String)],
        row_group_rows: usize,
    ) -> anyhow::Result<Self> {
        let schema = Arc::new(schema(channels));
        let props = writer_properties(&schema, metadata, row_group_rows)?;
        let (guard, file) = AtomicFile::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let writer = ArrowWriter::try_new(file, schema.clone(), Some(props))?;
        let columns = channels
            .iter()
            .map(|c| match c.ty {
                ChannelType::Float64 => Column::F64(Vec::with_capacity(row_group_rows)),
                ChannelType::Int8 => Column::I8(Vec::with_capacity(row_group_rows)),
            })
            .collect();
        Ok(Self {
            guard,
            writer,
            schema,
            columns,
            row_group_rows,
            rows: 0,
        })
    }

    fn flush_rows(&mut self) -> anyhow::Result<()> {
        if self
            .columns
            .first()
            .is_none_or(|c| matches!(c, Column::F64(v) if v.is_empty()))
        {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter_mut()
            .map(|c| -> ArrayRef {
                match c {
                    Column::F64(v) => Arc::new(Float64Array::from(std::mem::take(v))),
                    Column::I8(v) => Arc::new(Int8Array::from(std::mem::take(v))),
                }
            })
            .collect();
        let batch = RecordBatch::try_new(self.schema.clone(), arrays)?;
        self.writer.write(&batch)?;
        for c in &mut self.columns {
            match c {
                Column::F64(v) => v.reserve(self.row_group_rows),
                Column::I8(v) => v.reserve(self.row_group_rows),
            }
        }
        Ok(())
    }
}

impl Sink for ParquetSink {
    fn write(&mut self, sample: &Sample) -> anyhow::Result<()> {
        for (i, c) in self.columns.iter_mut().enumerate() {
            match c {
                Column::F64(v) => v.push(sample.value(i)),
                Column::I8(v) => v.push(sample.value(i) as i8),
            }
        }
        self.rows += 1;
        if self.rows.is_multiple_of(self.row_group_rows) {
            self.flush_rows()?;
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> anyhow::Result<()> {
        self.flush_rows()?;
        let this = *self;
        let file = this.writer.into_inner()?;
        this.guard.commit(file)?;
        Ok(())
    }
}
