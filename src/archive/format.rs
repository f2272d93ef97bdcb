//! What a run writes its trajectory as: the file formats, their floating-point precision, and
//! the writer settings every Parquet file of geardyn shares.

use crate::archive::names::{MCAP_FILE, RRD_FILE, TRAJECTORY_FILE};
use arrow::datatypes::{DataType, Schema};
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties, WriterVersion};
use parquet::schema::types::ColumnPath;
use serde::{Deserialize, Serialize};

/// A trajectory file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// trajectory.parquet (pandas, polars, DuckDB)
    Parquet,
    /// run.mcap (Foxglove)
    Mcap,
    /// run.rrd (the Rerun viewer)
    Rrd,
}

impl Format {
    pub const ALL: [Format; 3] = [Format::Parquet, Format::Mcap, Format::Rrd];

    pub fn file_name(self) -> &'static str {
        match self {
            Format::Parquet => TRAJECTORY_FILE,
            Format::Mcap => MCAP_FILE,
            Format::Rrd => RRD_FILE,
        }
    }

    /// The name in a campaign file and on the command line (its serde name).
    pub fn name(self) -> String {
        crate::vocab::serde_name(&self)
    }

    /// The format of this name, if there is one.
    pub fn from_name(name: &str) -> Option<Format> {
        Self::ALL.into_iter().find(|f| f.name() == name)
    }

    /// A list of formats without repeats (a repeat would write a file twice).
    pub fn check_unique(formats: &[Format]) -> Result<(), RepeatedFormat> {
        for (i, f) in formats.iter().enumerate() {
            if formats[..i].contains(f) {
                return Err(RepeatedFormat(*f));
            }
        }
        Ok(())
    }
}

/// Precision of the floating-point values in the trajectory files.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Full double precision: the files equal the simulation to the bit.
    #[default]
    F64,
    /// Single precision in Parquet and MCAP (half the size): relative error at most 2^-24
    /// (6e-8) per value, so Kv to 7 significant digits. Time stays f64 (its spacing, not its
    /// size, matters). Rerun stores doubles either way.
    F32,
}

/// A format given twice in one list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("`{}` is given twice", .0.name())]
pub struct RepeatedFormat(pub Format);

/// Writer settings shared by every Parquet file geardyn writes (FORMATS.md): Parquet 2.0, zstd,
/// no dictionaries, byte-stream split on floats, chunk statistics, bounded row groups.
pub fn parquet_writer_properties(
    schema: &Schema,
    metadata: &[(String, String)],
    row_group_rows: usize,
) -> WriterProperties {
    let level = ZstdLevel::try_new(ZSTD_LEVEL).unwrap_or_default();
    let mut props = WriterProperties::builder()
        .set_writer_version(WriterVersion::PARQUET_2_0)
        .set_compression(Compression::ZSTD(level))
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
        .filter(|f| matches!(f.data_type(), DataType::Float64 | DataType::Float32))
    {
        // Byte-stream split is the lever that makes full-precision doubles compress.
        props = props.set_column_encoding(
            ColumnPath::from(f.name().as_str()),
            Encoding::BYTE_STREAM_SPLIT,
        );
    }
    props.build()
}

/// Zstd level of every Parquet file: 1, below the library default of 3 that FORMATS.md names
/// (lowered to cut the write cost when the Rerun overview landed, commit 663c9c6).
const ZSTD_LEVEL: i32 = 1;
