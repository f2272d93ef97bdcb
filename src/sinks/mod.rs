//! Output formats. Each is one [`Sink`]: it receives the recorded samples in time order and
//! completes its file on [`Sink::finish`]. Files appear only when complete (see [`atomic`]).
//! Sinks write what they are handed: what the 3D view and the spectra show is decided by
//! [`crate::rerun::view`], the metrics by the solver.

pub mod mcap;
pub mod parquet;

use crate::archive::format::Precision;
use crate::error::OutputError;
use crate::metrics::RunMetrics;
use crate::model::Model;
use crate::sample::{ChannelLayout, Sample};
use crate::scenario::Provenance;

/// What every sink may read when it creates its file.
pub struct SinkContext<'a> {
    pub model: &'a Model,
    /// The model's recorded channels.
    pub layout: &'a ChannelLayout,
    pub provenance: &'a Provenance,
    /// Key-value metadata for the file (version, scenario, facts, precision).
    pub metadata: Vec<(String, String)>,
    pub precision: Precision,
}

/// What is known when the run has ended.
pub struct RunEnd<'a> {
    pub metrics: &'a RunMetrics,
    /// The run's Poincaré section (None: no common excitation period).
    pub section: Option<&'a crate::response::Section>,
}

pub trait Sink: Send {
    /// One recorded (possibly decimated) sample.
    fn write(&mut self, sample: &Sample) -> Result<(), OutputError>;
    /// Flush and move the finished file into place. Dropping a sink without finishing it
    /// leaves nothing behind.
    fn finish(self: Box<Self>, end: &RunEnd) -> Result<(), OutputError>;
}
