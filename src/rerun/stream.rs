//! Rerun recording streams as geardyn opens and closes them: to a file (written under a
//! temporary name and renamed when complete), to a live viewer too, or to a viewer only; how a
//! recording names itself; typed properties.

use super::live::{Live, LiveHandle};
use crate::archive::atomic::AtomicPath;
use crate::archive::run_summary::AxisValue;
use crate::error::OutputError;
use arrow::array::{ArrayRef, BooleanArray, Float64Array, Int64Array, StringArray};
use indexmap::IndexMap;
use rerun::RecordingStream;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

pub const TIMELINE: &str = "sim_time";
/// How long the recording may take to reach the disk at the end before the run fails (a full
/// or stuck disk must not hang the run).
const FLUSH_TIMEOUT: Duration = Duration::from_secs(120);
/// The flush is waited for in slices this long, the disk probed between them.
const FLUSH_POLL: Duration = Duration::from_secs(2);
/// A flush whose file has not grown for this long has stopped: the SDK writes continuously
/// while it flushes, so three slices without a byte are a writer that gave up.
const FLUSH_STALL: Duration = Duration::from_secs(6);
/// Application id of every geardyn recording (the viewer groups recordings by it).
pub const APPLICATION_ID: &str = "geardyn";

/// How a recording names itself.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingInfo {
    /// Stable id (the catalog's segment id): deterministic, so a rerun replaces it.
    pub recording_id: String,
    /// What the viewer lists, e.g. `fig5 r00178 rho_stage1_um=8 rho_stage2_um=10`.
    pub name: String,
    pub campaign: Option<String>,
    pub run_id: Option<String>,
    pub params: IndexMap<String, AxisValue>,
}

impl RecordingInfo {
    pub fn standalone(scenario: &str) -> Self {
        Self {
            recording_id: scenario.to_string(),
            name: scenario.to_string(),
            campaign: None,
            run_id: None,
            params: IndexMap::new(),
        }
    }

    pub fn campaign_run(campaign: &str, run_id: &str, params: IndexMap<String, AxisValue>) -> Self {
        let mut name = format!("{campaign} {run_id}");
        for (k, v) in &params {
            name.push_str(&format!(" {k}={}", v.text()));
        }
        Self {
            recording_id: format!("{campaign}_{run_id}"),
            name,
            campaign: Some(campaign.to_string()),
            run_id: Some(run_id.to_string()),
            params,
        }
    }
}

pub(super) fn rerun_err(path: &Path) -> impl Fn(rerun::RecordingStreamError) -> OutputError + '_ {
    move |e| OutputError::chain(path, "cannot write the recording", &e)
}

fn builder(recording_id: &str) -> rerun::RecordingStreamBuilder {
    rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_id(recording_id)
        .send_properties(false)
}

/// A recording stream that is never dropped on the caller's thread unless finished. The SDK
/// stream's drop waits for its own threads, and after its file writer stopped on a write error
/// (a full disk) that wait was seen to last for ever (a campaign on a full disk hung in a run's
/// error path); dropped unfinished, the stream goes to a detached thread of its own, so only
/// that thread waits and the process ends without it.
pub struct Stream {
    rec: Option<RecordingStream>,
    /// The live view's end, when the recording streams to a viewer too.
    live: Option<LiveHandle>,
}

impl std::ops::Deref for Stream {
    type Target = RecordingStream;

    fn deref(&self) -> &RecordingStream {
        // Present until `finish` or `drop`, which both take the stream with self.
        self.rec
            .as_ref()
            .expect("a Stream holds its recording until finished or dropped")
    }
}

/// Drop `rec` on a detached thread of its own; the receiver hears when it is done.
fn drop_detached(rec: RecordingStream) -> std::sync::mpsc::Receiver<()> {
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    // Without a thread to spare (the process is out of them) the closure is dropped unrun:
    // the stream inside is then leaked, not waited for here, and the receiver disconnects.
    let rec = std::mem::ManuallyDrop::new(rec);
    let _ = std::thread::Builder::new()
        .name("rrd-drop".into())
        .spawn(move || {
            drop(std::mem::ManuallyDrop::into_inner(rec));
            let _ = done_tx.send(());
        });
    done_rx
}

impl Drop for Stream {
    fn drop(&mut self) {
        if let Some(rec) = self.rec.take() {
            let _ = drop_detached(rec);
        }
    }
}

impl Stream {
    fn new(rec: RecordingStream, live: Option<LiveHandle>) -> Self {
        Self {
            rec: Some(rec),
            live,
        }
    }

    /// Flush and close on the normal path, then move the file into place ([`finish_stream`]);
    /// then give the live view, if any, its bounded time to take the rest (a warning at
    /// worst: the file is in place first).
    pub fn finish(mut self, path: AtomicPath) -> Result<(), OutputError> {
        let done = match self.rec.take() {
            Some(rec) => finish_stream(rec, path),
            None => path.commit(),
        };
        if let Some(live) = self.live.take() {
            live.finish();
        }
        done
    }

    /// The end of a stream to a viewer only: its last messages are sent within the live
    /// view's bound.
    pub fn finish_live(mut self) {
        if let Some(rec) = self.rec.take() {
            // The live sink's own flush never waits; this hands the batched rows to it.
            let _ = rec.flush_with_timeout(super::live::LIVE_FLUSH_TIMEOUT);
            let _ = drop_detached(rec);
        }
        if let Some(live) = self.live.take() {
            live.finish();
        }
    }
}

/// Open a recording stream that saves to `tmp` (and streams live, if asked and a viewer is
/// there: a missing viewer is a warning of [`super::live`], never an error).
pub fn open_stream(
    tmp: &Path,
    dest: &Path,
    recording_id: &str,
    live: Option<&Live>,
) -> Result<Stream, OutputError> {
    let file = rerun::sink::FileSink::new(tmp)
        .map_err(|e| OutputError::new(dest, format!("cannot create: {e}")))?;
    let mut sinks: Vec<Box<dyn rerun::sink::LogSink>> = vec![Box::new(file)];
    let handle = live.and_then(super::live::open).map(|(sink, handle)| {
        sinks.push(sink);
        handle
    });
    builder(recording_id)
        .set_sinks(sinks)
        .map(|r| Stream::new(r, handle))
        .map_err(|e| OutputError::new(dest, format!("rerun: {e}")))
}

/// A stream to a viewer only (no file): the live campaign overview. None when there is no
/// viewer to stream to (warned about by [`super::live`]).
pub fn open_live(recording_id: &str, live: &Live) -> Option<Stream> {
    let (sink, handle) = super::live::open(live)?;
    builder(recording_id)
        .set_sinks(vec![sink])
        .map(|r| Stream::new(r, Some(handle)))
        .ok()
}

/// Flush, then drop the stream (the file is complete only after the drop: it writes the rest)
/// and move it into place, within [`FLUSH_TIMEOUT`]. Both are waited for in slices of
/// [`FLUSH_POLL`]: after a slice that did not finish, the folder is probed and the file's
/// growth checked, and a full or failing disk, or a file that stopped growing for
/// [`FLUSH_STALL`], ends the wait at once. The SDK's file writer stops on a write error
/// without saying so: its flush may still report success, and the drop then waits for ever
/// (so it runs on a thread of its own, left behind if it never ends). The probe alone is not
/// enough either: in a campaign another run's cleanup may have freed the space again.
fn finish_stream(rec: RecordingStream, path: AtomicPath) -> Result<(), OutputError> {
    let mut watch = Watch::new(&path);
    while let Err(e) = rec.flush_with_timeout(FLUSH_POLL) {
        if let Err(failed) = watch.check(&e.to_string()) {
            let _ = drop_detached(rec);
            return Err(failed);
        }
    }
    let done = drop_detached(rec);
    loop {
        match done.recv_timeout(FLUSH_POLL) {
            Ok(()) => return path.commit(),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                watch.check("the recording did not close")?
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(OutputError::new(
                    path.dest(),
                    "cannot write: no thread to close the recording on",
                ));
            }
        }
    }
}

/// The size of a file being written (0 before it exists).
fn file_size(path: &Path) -> u64 {
    std::fs::metadata(path).map_or(0, |m| m.len())
}

/// How a recording's final write is going: its file's size over time.
struct Watch<'a> {
    path: &'a AtomicPath,
    started: std::time::Instant,
    last_size: u64,
    grew_at: std::time::Instant,
}

impl<'a> Watch<'a> {
    fn new(path: &'a AtomicPath) -> Self {
        let now = std::time::Instant::now();
        Self {
            path,
            started: now,
            last_size: file_size(path.tmp()),
            grew_at: now,
        }
    }

    /// After a slice that did not finish: Ok to wait on, or why not (`what` failed).
    fn check(&mut self, what: &str) -> Result<(), OutputError> {
        let dest = self.path.dest();
        let now = std::time::Instant::now();
        let size = file_size(self.path.tmp());
        if size != self.last_size {
            (self.last_size, self.grew_at) = (size, now);
        }
        // The SDK's writer thread only logs why it stopped: ask the folder and the file.
        let cause = dest.parent().and_then(writable_error).or_else(|| {
            (now - self.grew_at >= FLUSH_STALL).then(|| {
                format!(
                    "the recording stopped growing for {} s (a write error, or a stuck disk)",
                    FLUSH_STALL.as_secs()
                )
            })
        });
        match cause {
            None if now - self.started < FLUSH_TIMEOUT => Ok(()),
            Some(c) => Err(OutputError::new(
                dest,
                format!("cannot write: {what} ({c})"),
            )),
            None => Err(OutputError::new(
                dest,
                format!("cannot write: {what} within {} s", FLUSH_TIMEOUT.as_secs()),
            )),
        }
    }
}

/// Why `dir` takes no more data, if it does not: a 1 MiB probe file written and removed.
fn writable_error(dir: &Path) -> Option<String> {
    use std::io::Write;
    let probe = AtomicPath::reserve(&dir.join("write-probe"));
    let result = std::fs::File::create(probe.tmp()).and_then(|mut f| {
        f.write_all(&vec![0u8; 1 << 20])?;
        f.sync_all()
    });
    result.err().map(|e| e.to_string())
}

/// Typed properties: each value keeps its type (numbers as numbers), so the catalog can filter
/// and sort segments by them.
pub fn any_values<'a>(
    items: impl IntoIterator<Item = (&'a str, &'a AxisValue)>,
) -> rerun::AnyValues {
    items
        .into_iter()
        .fold(rerun::AnyValues::default(), |acc, (k, v)| {
            let array: ArrayRef = match v {
                AxisValue::Bool(b) => Arc::new(BooleanArray::from(vec![*b])),
                AxisValue::Int(i) => Arc::new(Int64Array::from(vec![*i])),
                AxisValue::Float(f) => Arc::new(Float64Array::from(vec![*f])),
                AxisValue::Str(s) => Arc::new(StringArray::from(vec![s.as_str()])),
            };
            // Names are validated (non-empty); an empty one is skipped rather than logged.
            match rerun::ComponentIdentifier::try_new(k) {
                Ok(id) => acc.with_component_from_data(id, array),
                Err(_) => acc,
            }
        })
}
