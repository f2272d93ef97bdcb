//! Everything geardyn shows in Rerun, in one place: what a run's recording shows ([`view`]),
//! the run sink ([`sink`]), the default layouts ([`blueprint`]), the campaign overview's
//! drawing ([`overview`]), the streams to files and viewers ([`stream`]) and the live view that
//! never costs a run ([`live`]). Nothing outside
//! this module talks to the Rerun SDK.

pub mod blueprint;
pub mod live;
pub mod overview;
pub mod phase;
pub mod sink;
pub mod stream;
pub mod view;

pub use live::Live;
pub use sink::RerunSink;
pub use stream::{RecordingInfo, Stream, open_live};
