//! The live view: a recording streamed to a viewer while the run writes its files. It is an
//! extra that never costs the run. The viewer gets its messages through a bounded queue that
//! the run never waits on (a viewer that does not keep up loses messages, counted); every wait
//! on the viewer is bounded by a named limit; a viewer that cannot be started, reached or kept
//! up with is a warning, said once per process, and the files are written either way.
//!
//! A viewer found dead (unreachable, or not answering within [`LIVE_FLUSH_TIMEOUT`]) is not
//! tried again by the same process: a campaign of many runs pays the wait once.

use rerun::external::crossbeam::channel;
use rerun::external::re_log_types::LogMsg;
use rerun::external::re_uri::ProxyUri;
use rerun::sink::{GrpcSink, LogSink, SinkFlushError};
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How long the end of a run waits for its viewer to take the rest of the recording.
pub const LIVE_FLUSH_TIMEOUT: Duration = Duration::from_secs(5);
/// Messages queued for the viewer before new ones are dropped. The SDK batches rows into
/// chunks, so a run sends a few hundred messages: a viewer that keeps up never fills this.
pub const LIVE_QUEUE_MESSAGES: usize = 4096;
/// How long the reachability probe of a `--connect` URL may take (name lookup and TCP connect).
pub const CONNECT_PROBE_TIMEOUT: Duration = Duration::from_secs(2);
/// How long a viewer started by `--spawn` may take to listen on its port.
pub const SPAWN_READY_TIMEOUT: Duration = Duration::from_secs(20);
/// The spawned viewer's port is probed this often while it starts.
const SPAWN_POLL: Duration = Duration::from_millis(100);

/// Stream to a viewer while the files are written.
#[derive(Debug, Clone, PartialEq)]
pub enum Live {
    /// A running viewer or server at this gRPC proxy URL.
    Connect(ProxyUri),
    /// Start a native viewer (Rerun's default port) and stream to it.
    Spawn,
}

/// The URL of `--connect` is not a Rerun gRPC proxy URL.
#[derive(Debug, thiserror::Error)]
#[error(
    "--connect {url}: {reason} (expected a Rerun gRPC URL such as rerun+http://127.0.0.1:9876/proxy)"
)]
pub struct BadUrl {
    url: String,
    reason: String,
}

impl Live {
    /// `--connect [URL]`, checked before anything runs; no URL means Rerun's local viewer.
    pub fn connect(url: Option<&str>) -> Result<Self, BadUrl> {
        let text = url.unwrap_or(rerun::DEFAULT_CONNECT_URL);
        text.parse::<ProxyUri>()
            .map(Live::Connect)
            .map_err(|e| BadUrl {
                url: text.to_string(),
                reason: e.to_string(),
            })
    }
}

/// What this process knows of each viewer it streamed to.
#[derive(Clone, Copy, PartialEq)]
enum Known {
    Alive,
    /// Not tried again: a warning said why.
    Dead,
}

/// Viewers by URL, and the warnings already said (each once per process).
static KNOWN: Mutex<Vec<(String, Known)>> = Mutex::new(Vec::new());
static SAID: Mutex<Vec<String>> = Mutex::new(Vec::new());

fn known(url: &str) -> Option<Known> {
    let list = KNOWN.lock().unwrap_or_else(|e| e.into_inner());
    list.iter().find(|(u, _)| u == url).map(|(_, k)| *k)
}

fn set_known(url: &str, k: Known) {
    let mut list = KNOWN.lock().unwrap_or_else(|e| e.into_inner());
    match list.iter_mut().find(|(u, _)| u == url) {
        Some(entry) => entry.1 = k,
        None => list.push((url.to_string(), k)),
    }
}

/// A warning on stderr, once per process for each text.
fn warn_once(text: String) {
    let mut said = SAID.lock().unwrap_or_else(|e| e.into_inner());
    if !said.contains(&text) {
        crate::errln!("warning: live view: {text}; the files are written either way");
        said.push(text);
    }
}

/// Mark `url` dead and say why (once).
fn give_up(url: &str, why: String) {
    set_known(url, Known::Dead);
    warn_once(why);
}

/// Whether a TCP connection to the URL's host and port opens within `timeout` (name lookup
/// included: it runs on a thread of its own, left behind if the resolver hangs).
fn reachable(uri: &ProxyUri, timeout: Duration) -> Result<(), String> {
    use std::net::ToSocketAddrs;
    let (host, port) = (uri.origin.host.to_string(), uri.origin.port);
    let (tx, rx) = channel::bounded(1);
    let probe = move || {
        let addrs = (host.as_str(), port)
            .to_socket_addrs()
            .map_err(|e| e.to_string())?;
        let mut last = String::from("no address");
        for a in addrs {
            match std::net::TcpStream::connect_timeout(&a, timeout) {
                Ok(_) => return Ok(()),
                Err(e) => last = e.to_string(),
            }
        }
        Err(last)
    };
    let spawned = std::thread::Builder::new()
        .name("live-probe".into())
        .spawn(move || {
            let _ = tx.send(probe());
        });
    if spawned.is_err() {
        return Err("no thread to probe the viewer on".into());
    }
    rx.recv_timeout(timeout + CONNECT_PROBE_TIMEOUT)
        .unwrap_or_else(|_| Err(format!("no answer within {} s", timeout.as_secs())))
}

/// Whether a native viewer has no display to open its window on (Linux: neither X11 nor
/// Wayland is set).
pub fn display_missing() -> bool {
    let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
    cfg!(target_os = "linux") && !set("DISPLAY") && !set("WAYLAND_DISPLAY")
}

/// Why a native viewer cannot open here, if it cannot.
fn no_display() -> Option<&'static str> {
    display_missing().then_some("--spawn needs a display (DISPLAY and WAYLAND_DISPLAY are unset): browse the files later with `geardyn view DIR --web`")
}

/// Why `--spawn` could not start the viewer, in one line (the SDK's own text spans ten).
fn spawn_failure(e: &rerun::SpawnError) -> String {
    match e {
        rerun::SpawnError::ExecutableNotFoundInPath {
            executable_name, ..
        } => format!(
            "--spawn: no `{executable_name}` on PATH (install the viewer with `pip install rerun-sdk=={}`)",
            crate::archive::manifest::RERUN_SDK_VERSION
        ),
        other => format!(
            "--spawn: {}",
            other.to_string().lines().next().unwrap_or("")
        ),
    }
}

/// Start the viewer of `--spawn` once per process, and wait until it listens.
fn spawned_viewer() -> Option<ProxyUri> {
    static STARTED: std::sync::OnceLock<Option<ProxyUri>> = std::sync::OnceLock::new();
    STARTED
        .get_or_init(|| {
            let uri: ProxyUri = rerun::DEFAULT_CONNECT_URL.parse().ok()?;
            if let Some(why) = no_display() {
                give_up(&uri.to_string(), why.to_string());
                return None;
            }
            if let Err(e) = rerun::spawn(&rerun::SpawnOptions::default()) {
                give_up(&uri.to_string(), spawn_failure(&e));
                return None;
            }
            let started = Instant::now();
            while reachable(&uri, SPAWN_POLL).is_err() {
                if started.elapsed() >= SPAWN_READY_TIMEOUT {
                    let why = format!(
                        "--spawn: the viewer did not listen on {uri} within {} s",
                        SPAWN_READY_TIMEOUT.as_secs()
                    );
                    give_up(&uri.to_string(), why);
                    return None;
                }
                std::thread::sleep(SPAWN_POLL);
            }
            set_known(&uri.to_string(), Known::Alive);
            Some(uri)
        })
        .clone()
}

/// The viewer to stream to, if there is one to try: unreachable or dead ones are warned about
/// (once) and skipped.
fn target(live: &Live) -> Option<ProxyUri> {
    let uri = match live {
        Live::Spawn => return spawned_viewer(),
        Live::Connect(uri) => uri.clone(),
    };
    let url = uri.to_string();
    match known(&url) {
        Some(Known::Dead) => None,
        Some(Known::Alive) => Some(uri),
        None => match reachable(&uri, CONNECT_PROBE_TIMEOUT) {
            Ok(()) => {
                set_known(&url, Known::Alive);
                Some(uri)
            }
            Err(e) => {
                give_up(&url, format!("no viewer at {url} ({e})"));
                None
            }
        },
    }
}

enum Cmd {
    Msg(LogMsg),
    Flush(channel::Sender<Result<(), String>>),
}

/// The sink the recording stream sends to: a queue to the forwarding thread. It never blocks
/// and never fails the stream's flush (the live flush is [`LiveHandle::finish`]'s, bounded).
struct QueueSink {
    tx: channel::Sender<Cmd>,
    dropped: Arc<AtomicU64>,
}

impl LogSink for QueueSink {
    fn send(&self, msg: LogMsg) {
        if let Err(channel::TrySendError::Full(_)) = self.tx.try_send(Cmd::Msg(msg)) {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        Ok(())
    }
}

/// What a [`super::stream::Stream`] keeps of its live view: the way to flush it at the end.
pub struct LiveHandle {
    url: String,
    tx: channel::Sender<Cmd>,
    dropped: Arc<AtomicU64>,
}

/// The forwarding thread: the only one that may block on the viewer. Left behind when the
/// viewer stops reading; the process ends without it.
fn forward(grpc: GrpcSink, rx: channel::Receiver<Cmd>) {
    for cmd in rx {
        match cmd {
            Cmd::Msg(m) => grpc.send(m),
            Cmd::Flush(reply) => {
                let done = grpc.flush_blocking(LIVE_FLUSH_TIMEOUT);
                let _ = reply.send(done.map_err(|e| e.to_string()));
            }
        }
    }
}

/// The live sink of `live`, and its handle, if a viewer is there to stream to.
pub(super) fn open(live: &Live) -> Option<(Box<dyn LogSink>, LiveHandle)> {
    let uri = target(live)?;
    let url = uri.to_string();
    let (tx, rx) = channel::bounded(LIVE_QUEUE_MESSAGES);
    let grpc = GrpcSink::new(uri);
    let spawned = std::thread::Builder::new()
        .name("live-view".into())
        .spawn(move || forward(grpc, rx));
    if spawned.is_err() {
        warn_once("no thread to stream on".into());
        return None;
    }
    let dropped = Arc::new(AtomicU64::new(0));
    let sink = QueueSink {
        tx: tx.clone(),
        dropped: dropped.clone(),
    };
    Some((Box::new(sink), LiveHandle { url, tx, dropped }))
}

impl LiveHandle {
    /// After the stream's last message: let the viewer take the rest, for at most
    /// [`LIVE_FLUSH_TIMEOUT`] in all. A failure is a warning (once), and a viewer that did not
    /// answer in time is not tried again.
    pub fn finish(self) {
        let deadline = Instant::now() + LIVE_FLUSH_TIMEOUT;
        let (reply_tx, reply_rx) = channel::bounded(1);
        let within = format!("within {} s", LIVE_FLUSH_TIMEOUT.as_secs());
        let outcome = match self.tx.send_deadline(Cmd::Flush(reply_tx), deadline) {
            Err(_) => Err(format!("the viewer at {} took no data {within}", self.url)),
            Ok(()) => match reply_rx.recv_deadline(deadline) {
                Ok(Ok(())) => Ok(()),
                // The forwarding thread's own flush has the same bound: whichever ends first,
                // the recording did not get through within it (a timeout or a broken stream).
                Ok(Err(e)) => Err(format!(
                    "the stream to {} did not complete {within} ({e})",
                    self.url
                )),
                Err(_) => Err(format!(
                    "the viewer at {} did not take the recording {within}",
                    self.url
                )),
            },
        };
        match outcome {
            Err(why) => give_up(&self.url, why),
            Ok(()) => match self.dropped.load(Ordering::Relaxed) {
                0 => {}
                n => warn_once(format!(
                    "{n} messages to {} were dropped: the viewer did not keep up",
                    self.url
                )),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_connect_url_is_checked_up_front() {
        assert!(Live::connect(None).is_ok());
        assert!(Live::connect(Some("rerun+http://127.0.0.1:9999/proxy")).is_ok());
        for bad in ["foo", "http://", "rerun+http://127.0.0.1:9876/catalog", ""] {
            let e = Live::connect(Some(bad)).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--connect {bad}:")), "{e}");
        }
    }

    #[test]
    fn a_closed_port_is_unreachable_at_once() {
        // Bind, then drop: the port is closed (nothing listens) for the probe.
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let uri: ProxyUri = format!("rerun+http://127.0.0.1:{port}/proxy")
            .parse()
            .unwrap();
        assert!(reachable(&uri, CONNECT_PROBE_TIMEOUT).is_err());
    }
}
