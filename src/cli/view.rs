//! `geardyn view DIR`: browse a campaign in the Rerun viewer. Serves every complete run of the
//! campaign (the hard links in DIR/recordings) as one segment each of one dataset, with
//! `rerun server -d`, and opens the viewer on that catalog and on DIR/campaign.rrd. A run
//! folder opens its run.rrd. Needs the `rerun` command of rerun-sdk 0.36.3 (pip).
//!
//! geardyn owns what it starts: the server and the viewer each run in a process group of their
//! own (the `rerun` wrapper forks the real binary, which a kill of the wrapper alone would leave
//! behind), and every group is stopped when geardyn ends, on SIGINT, SIGTERM and SIGHUP too.
//! Everything listens on 127.0.0.1 unless `--bind` says otherwise.

use crate::outln;
use geardyn::archive::names::{CAMPAIGN_RRD, RECORDINGS_DIR, RRD_FILE};
use geardyn::archive::{self, Target};
use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener, TcpStream};
use std::os::unix::process::CommandExt as _;
use std::path::PathBuf;
use std::process::{Child, Command, ExitCode, ExitStatus};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How long the catalog server may take to listen on its port.
const SERVER_READY_TIMEOUT: Duration = Duration::from_secs(30);
/// How long a stopped process group has after SIGTERM before it gets SIGKILL.
const STOP_GRACE: Duration = Duration::from_secs(5);
/// Children and signals are looked at this often.
const POLL: Duration = Duration::from_millis(20);
/// The exit code after a signal stopped `view` (the shell's 128 + signal convention).
const SIGNAL_EXIT_BASE: u8 = 128;

#[derive(clap::Args)]
pub struct Args {
    /// Campaign directory (or a run folder).
    dir: PathBuf,
    /// Port of the catalog server (an error if it is in use).
    #[arg(long, default_value_t = 51234)]
    port: u16,
    /// Address the catalog server and the web viewer listen on. The default keeps the
    /// campaign on this machine; 0.0.0.0 shows it to the network.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    bind: IpAddr,
    /// Open the web viewer (printing its address) instead of the native one: the choice
    /// without a display.
    #[arg(long)]
    web: bool,
    /// Port of the web viewer's page (with --web; an error if it is in use).
    #[arg(long, default_value_t = 9090)]
    web_port: u16,
    /// Only serve the catalog (until interrupted); connect a viewer yourself.
    #[arg(long, conflicts_with = "web")]
    no_viewer: bool,
    /// The `rerun` command [default: `rerun` on PATH].
    #[arg(long, value_name = "PATH")]
    rerun: Option<PathBuf>,
}

/// A started `rerun` in a process group of its own, stopped (the whole group) when dropped.
struct Group {
    child: Child,
    what: &'static str,
    /// The leader's exit, once seen.
    status: Option<ExitStatus>,
}

impl Group {
    fn start(c: &mut Command, what: &'static str) -> anyhow::Result<Self> {
        let child = c.process_group(0).spawn().map_err(|e| {
            anyhow::anyhow!("cannot start {what} ({e}): install the viewer with `pip install rerun-sdk=={}`, or give --rerun PATH", geardyn::archive::manifest::RERUN_SDK_VERSION)
        })?;
        Ok(Self {
            child,
            what,
            status: None,
        })
    }

    /// The leader's exit status, if it has exited (its group may live on).
    fn exited(&mut self) -> Option<ExitStatus> {
        if self.status.is_none() {
            self.status = self.child.try_wait().ok().flatten();
        }
        self.status
    }

    fn signal_group(&self, sig: libc::c_int) -> bool {
        // The group id is the leader's pid (process_group(0)); a group with no process left
        // answers ESRCH.
        let pgid = self.child.id() as libc::pid_t;
        // SAFETY: killpg only sends a signal; the group is ours (made at spawn).
        unsafe { libc::killpg(pgid, sig) == 0 }
    }

    /// SIGTERM to the group, SIGKILL after [`STOP_GRACE`], the leader reaped. Returns once no
    /// process of the group is left, or SIGKILL was sent (the kernel then ends them).
    fn stop(&mut self) {
        let t0 = Instant::now();
        self.signal_group(libc::SIGTERM);
        // Signal 0 asks whether any process of the group is left; the leader is reaped on
        // the way (a zombie still counts).
        while self.signal_group(0) {
            self.exited();
            if t0.elapsed() >= STOP_GRACE {
                self.signal_group(libc::SIGKILL);
                break;
            }
            std::thread::sleep(POLL);
        }
        let _ = self.child.wait();
    }
}

impl Drop for Group {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The signal that asked `view` to stop, if one did (0: none yet).
fn stop_signals() -> anyhow::Result<Arc<AtomicUsize>> {
    let flag = Arc::new(AtomicUsize::new(0));
    for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        signal_hook::flag::register_usize(sig, flag.clone(), sig as usize)?;
    }
    Ok(flag)
}

fn rerun_command(a: &Args) -> Command {
    let mut c = Command::new(a.rerun.clone().unwrap_or_else(|| PathBuf::from("rerun")));
    // Scripts and CI: no analytics prompt or upload.
    c.env("RERUN_ANALYTICS", "0");
    c
}

/// An error unless `addr` can be listened on now (another server there: name the flag).
fn check_free(addr: SocketAddr, flag: &str) -> anyhow::Result<()> {
    TcpListener::bind(addr).map(drop).map_err(|e| {
        anyhow::anyhow!(
            "cannot listen on {addr} ({e}): port {} is taken (another server?); choose another with {flag}",
            addr.port()
        )
    })
}

/// Where to knock to see that a server listening on `bind:port` is up.
fn knock_addr(bind: IpAddr, port: u16) -> SocketAddr {
    let host = if bind.is_unspecified() {
        IpAddr::V4(Ipv4Addr::LOCALHOST)
    } else {
        bind
    };
    SocketAddr::new(host, port)
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let target = archive::classify(&a.dir)?;
    if !a.web && !a.no_viewer && geardyn::rerun::live::display_missing() {
        anyhow::bail!(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset) for the native viewer: use --web for the web viewer, or --no-viewer to serve only"
        );
    }
    let stop = stop_signals()?;
    let (dataset, recordings, overview) = match target {
        Target::Campaign(dir) => {
            let m = archive::read_manifest(&dir)?;
            (
                m.campaign,
                dir.join(RECORDINGS_DIR),
                Some(dir.join(CAMPAIGN_RRD)),
            )
        }
        Target::Run(dir) => return open_files(&a, &[dir.join(RRD_FILE)], &stop),
    };
    if !recordings.is_dir() {
        anyhow::bail!(
            "{}: no recordings yet (run the campaign with the rrd format)",
            recordings.display()
        );
    }
    let server = serve(&a, &dataset, &recordings, &stop)?;
    let Some(mut server) = server else {
        return Ok(stopped(&stop));
    };
    let url = format!("rerun+http://{}", knock_addr(a.bind, a.port));
    outln!(
        "serving {} as dataset `{dataset}` at {url} (listening on {})",
        recordings.display(),
        SocketAddr::new(a.bind, a.port)
    )?;
    if a.no_viewer {
        outln!("connect a viewer with: rerun {url}   (Ctrl-C to stop)")?;
        return supervise(&mut server, None, &stop);
    }
    let mut sources: Vec<String> = vec![url];
    sources.extend(
        overview
            .filter(|p| p.exists())
            .map(|p| p.display().to_string()),
    );
    let mut viewer = start_viewer(&a, &sources)?;
    supervise(&mut viewer, Some(&mut server), &stop)
}

/// Start the catalog server and wait until it listens (None: a signal came first).
fn serve(
    a: &Args,
    dataset: &str,
    recordings: &std::path::Path,
    stop: &AtomicUsize,
) -> anyhow::Result<Option<Group>> {
    check_free(SocketAddr::new(a.bind, a.port), "--port")?;
    let mut server = Group::start(
        rerun_command(a)
            .args(["server", "--host", &a.bind.to_string()])
            .args(["--port", &a.port.to_string(), "--dataset"])
            .arg(format!("{dataset}={}", recordings.display())),
        "the catalog server",
    )?;
    let knock = knock_addr(a.bind, a.port);
    let t0 = Instant::now();
    while TcpStream::connect_timeout(&knock, POLL).is_err() {
        if stop.load(Ordering::SeqCst) != 0 {
            return Ok(None);
        }
        if let Some(status) = server.exited() {
            anyhow::bail!("the catalog server exited ({status}) before listening on {knock}");
        }
        if t0.elapsed() >= SERVER_READY_TIMEOUT {
            anyhow::bail!(
                "the catalog server did not listen on {knock} within {} s",
                SERVER_READY_TIMEOUT.as_secs()
            );
        }
        std::thread::sleep(POLL);
    }
    Ok(Some(server))
}

/// The exit code of a `view` a signal stopped.
fn stopped(stop: &AtomicUsize) -> ExitCode {
    let sig = stop.load(Ordering::SeqCst).min(127) as u8;
    ExitCode::from(SIGNAL_EXIT_BASE + sig)
}

/// Wait for `main` (the viewer, or the server with --no-viewer) to end, or a signal; `also`
/// (the server behind a viewer) must not end first. Every group is stopped on the way out.
fn supervise(
    main: &mut Group,
    mut also: Option<&mut Group>,
    stop: &AtomicUsize,
) -> anyhow::Result<ExitCode> {
    loop {
        if stop.load(Ordering::SeqCst) != 0 {
            return Ok(stopped(stop));
        }
        if let Some(status) = main.exited() {
            if status.success() {
                return Ok(ExitCode::SUCCESS);
            }
            anyhow::bail!("{} exited ({status})", main.what);
        }
        if let Some(g) = also.as_deref_mut()
            && let Some(status) = g.exited()
        {
            anyhow::bail!("{} exited ({status}) while the viewer ran", g.what);
        }
        std::thread::sleep(POLL);
    }
}

/// Open .rrd files (a run) in the viewer.
fn open_files(a: &Args, files: &[PathBuf], stop: &AtomicUsize) -> anyhow::Result<ExitCode> {
    if let Some(missing) = files.iter().find(|f| !f.exists()) {
        anyhow::bail!(
            "{}: no recording (run with --formats rrd)",
            missing.display()
        );
    }
    if a.no_viewer {
        anyhow::bail!("--no-viewer serves a campaign's catalog: a run folder has none");
    }
    let args: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    let mut viewer = start_viewer(a, &args)?;
    supervise(&mut viewer, None, stop)
}

fn start_viewer(a: &Args, sources: &[String]) -> anyhow::Result<Group> {
    let mut c = rerun_command(a);
    if a.web {
        check_free(SocketAddr::new(a.bind, a.web_port), "--web-port")?;
        c.args(["--serve-web", "--bind", &a.bind.to_string()])
            .args(["--web-viewer-port", &a.web_port.to_string()]);
        outln!(
            "web viewer: http://{}   (Ctrl-C to stop)",
            knock_addr(a.bind, a.web_port)
        )?;
    }
    Group::start(c.args(sources), "the viewer")
}
