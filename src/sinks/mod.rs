//! Output formats. Each is one [`Sink`]: it receives the recorded samples in time order and
//! completes its file on [`Sink::finish`]. Files appear only when complete (see [`atomic`]).
//! Sinks write what they are handed: what the 3D view and the spectra show is decided by
//! [`crate::view`], the metrics by the solver.

pub mod atomic;
pub mod mcap;
pub mod overview;
pub mod parquet;
pub mod rerun;

use crate::analysis::spectrum::Spectrum;
use crate::error::OutputError;
use crate::metrics::RunMetrics;
use crate::model::Model;
use crate::run::Precision;
use crate::sample::Sample;
use crate::scenario::Provenance;
use crate::view::View;

/// What every sink may read when it creates its file.
pub struct SinkContext<'a> {
    pub model: &'a Model,
    pub provenance: &'a Provenance,
    pub view: &'a View,
    /// Key-value metadata for the file (version, scenario, facts, precision).
    pub metadata: Vec<(String, String)>,
    pub precision: Precision,
}

/// What is known when the run has ended.
pub struct RunEnd<'a> {
    pub metrics: &'a RunMetrics,
    /// Kv spectra of every mesh, as the view chose them (when a sink needs them).
    pub spectra: Option<Vec<Spectrum>>,
}

pub trait Sink: Send {
    /// One recorded (possibly decimated) sample.
    fn write(&mut self, sample: &Sample) -> Result<(), OutputError>;
    /// Flush and move the finished file into place. Dropping a sink without finishing it
    /// leaves nothing behind.
    fn finish(self: Box<Self>, end: &RunEnd) -> Result<(), OutputError>;
}
