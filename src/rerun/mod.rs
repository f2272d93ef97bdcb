//! Everything geardyn shows in Rerun, in one place: what a run's recording shows ([`view`]),
//! the run sink ([`sink`]), the default layouts ([`blueprint`]), the campaign overview's
//! drawing ([`overview`]) and the streams to files and viewers ([`stream`]). Nothing outside
//! this module talks to the Rerun SDK.

pub mod blueprint;
pub mod overview;
pub mod phase;
pub mod sink;
pub mod stream;
pub mod view;

pub use sink::RerunSink;
pub use stream::{Live, RecordingInfo, Stream, open_live};
