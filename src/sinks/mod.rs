//! Output formats. Each is one [`Sink`]: it receives the recorded samples in time order and
//! completes its file on [`Sink::finish`]. Files appear only when complete (see [`atomic`]).

pub mod atomic;
pub mod mcap;
pub mod parquet;
pub mod rerun;

use crate::sample::Sample;

pub trait Sink: Send {
    /// One recorded (possibly decimated) sample.
    fn write(&mut self, sample: &Sample) -> anyhow::Result<()>;
    /// Flush and move the finished file into place. Dropping a sink without finishing it
    /// leaves nothing behind.
    fn finish(self: Box<Self>) -> anyhow::Result<()>;
}
