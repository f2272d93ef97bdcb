//! The trajectory as Parquet: one row per recorded step, one column per channel, units in the
//! Arrow field metadata, the resolved scenario in the file metadata. Streams in row groups, so
//! memory stays flat in run length. Settings per shared/design/FORMATS.md.

use super::{RunEnd, Sink, SinkContext};
use crate::archive::atomic::AtomicFile;
use crate::archive::format::{Precision, parquet_writer_properties};
use crate::error::OutputError;
use crate::sample::{Channel, ChannelType, Sample, Source};
use arrow::array::{ArrayRef, Float32Array, Float64Array, Int8Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::ArrowWriter;
use std::collections::HashMap;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

/// Rows per row group: bounds the memory of the writer (about 73 columns x 8 B x rows).
pub const DEFAULT_ROW_GROUP_ROWS: usize = 16_384;

enum Column {
    F64(Vec<f64>),
    F32(Vec<f32>),
    I8(Vec<i8>),
}

impl Column {
    fn is_empty(&self) -> bool {
        match self {
            Column::F64(v) => v.is_empty(),
            Column::F32(v) => v.is_empty(),
            Column::I8(v) => v.is_empty(),
        }
    }
}

pub struct ParquetSink {
    guard: AtomicFile,
    writer: ArrowWriter<File>,
    schema: Arc<Schema>,
    sources: Vec<Source>,
    columns: Vec<Column>,
    row_group_rows: usize,
    rows: usize,
}

/// Arrow type of a channel: time stays f64 whatever the precision (its spacing matters).
fn arrow_type(c: &Channel, precision: Precision) -> DataType {
    match (c.ty, precision, c.source) {
        (ChannelType::Int8, _, _) => DataType::Int8,
        (ChannelType::Float64, Precision::F32, s) if s != Source::Time => DataType::Float32,
        (ChannelType::Float64, _, _) => DataType::Float64,
    }
}

/// The Arrow schema of a trajectory: every field carries `unit` and `meaning` metadata.
pub fn schema(channels: &[Channel], precision: Precision) -> Schema {
    Schema::new(
        channels
            .iter()
            .map(|c| {
                let ty = arrow_type(c, precision);
                Field::new(&c.name, ty, false).with_metadata(HashMap::from([
                    ("unit".to_string(), c.unit.to_string()),
                    ("meaning".to_string(), c.meaning.clone()),
                ]))
            })
            .collect::<Vec<_>>(),
    )
}

fn parquet_err(
    path: &std::path::Path,
) -> impl Fn(parquet::errors::ParquetError) -> OutputError + '_ {
    move |e| OutputError::chain(path, "cannot write Parquet", &e)
}

impl ParquetSink {
    pub fn create(
        path: &Path,
        ctx: &SinkContext,
        row_group_rows: usize,
    ) -> Result<Self, OutputError> {
        let channels = ctx.layout.channels();
        let schema = Arc::new(schema(channels, ctx.precision));
        let props = parquet_writer_properties(&schema, &ctx.metadata, row_group_rows);
        let (guard, file) = AtomicFile::create(path)?;
        let writer =
            ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(parquet_err(path))?;
        let columns = schema
            .fields()
            .iter()
            .map(|f| match f.data_type() {
                DataType::Int8 => Column::I8(Vec::with_capacity(row_group_rows)),
                DataType::Float32 => Column::F32(Vec::with_capacity(row_group_rows)),
                _ => Column::F64(Vec::with_capacity(row_group_rows)),
            })
            .collect();
        Ok(Self {
            guard,
            writer,
            schema,
            sources: channels.iter().map(|c| c.source).collect(),
            columns,
            row_group_rows,
            rows: 0,
        })
    }

    fn flush_rows(&mut self) -> Result<(), OutputError> {
        if self.columns.first().is_none_or(Column::is_empty) {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = self
            .columns
            .iter_mut()
            .map(|c| -> ArrayRef {
                match c {
                    Column::F64(v) => Arc::new(Float64Array::from(std::mem::take(v))),
                    Column::F32(v) => Arc::new(Float32Array::from(std::mem::take(v))),
                    Column::I8(v) => Arc::new(Int8Array::from(std::mem::take(v))),
                }
            })
            .collect();
        let path = self.guard.dest().to_path_buf();
        let batch = RecordBatch::try_new(self.schema.clone(), arrays)
            .map_err(|e| OutputError::new(&path, e))?;
        self.writer.write(&batch).map_err(parquet_err(&path))?;
        for c in &mut self.columns {
            match c {
                Column::F64(v) => v.reserve(self.row_group_rows),
                Column::F32(v) => v.reserve(self.row_group_rows),
                Column::I8(v) => v.reserve(self.row_group_rows),
            }
        }
        Ok(())
    }
}

impl Sink for ParquetSink {
    fn write(&mut self, sample: &Sample) -> Result<(), OutputError> {
        for (c, src) in self.columns.iter_mut().zip(&self.sources) {
            let v = sample.value(*src);
            match c {
                Column::F64(col) => col.push(v),
                Column::F32(col) => col.push(v as f32),
                Column::I8(col) => col.push(v as i8),
            }
        }
        self.rows += 1;
        if self.rows.is_multiple_of(self.row_group_rows) {
            self.flush_rows()?;
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>, _: &RunEnd) -> Result<(), OutputError> {
        self.flush_rows()?;
        let this = *self;
        let path = this.guard.dest().to_path_buf();
        let file = this.writer.into_inner().map_err(parquet_err(&path))?;
        this.guard.commit(file)
    }
}
