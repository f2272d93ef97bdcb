//! `geardyn view DIR`: browse a campaign in the Rerun viewer. Serves every complete run of the
//! campaign (the hard links in DIR/recordings) as one segment each of one dataset, with
//! `rerun server -d`, and opens the viewer on that catalog and on DIR/campaign.rrd. A run
//! folder opens its run.rrd. Needs the `rerun` command of rerun-sdk 0.36.3 (pip).

use crate::outln;
use geardyn::archive::names::{CAMPAIGN_RRD, RECORDINGS_DIR, RRD_FILE};
use geardyn::archive::{self, Target};
use std::path::PathBuf;
use std::process::{Child, Command, ExitCode};

#[derive(clap::Args)]
pub struct Args {
    /// Campaign directory (or a run folder).
    dir: PathBuf,
    /// Port of the catalog server.
    #[arg(long, default_value_t = 51234)]
    port: u16,
    /// Open the web viewer (printing its address) instead of the native one.
    #[arg(long)]
    web: bool,
    /// Only serve the catalog (until interrupted); connect a viewer yourself.
    #[arg(long, conflicts_with = "web")]
    no_viewer: bool,
    /// The `rerun` command [default: `rerun` on PATH].
    #[arg(long, value_name = "PATH")]
    rerun: Option<PathBuf>,
}

/// Stops the server when dropped (the viewer ended, or an error).
struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn rerun_command(a: &Args) -> Command {
    let mut c = Command::new(a.rerun.clone().unwrap_or_else(|| PathBuf::from("rerun")));
    // Scripts and CI: no analytics prompt or upload.
    c.env("RERUN_ANALYTICS", "0");
    c
}

fn spawn(c: &mut Command, what: &str) -> anyhow::Result<Child> {
    c.spawn().map_err(|e| {
        anyhow::anyhow!("cannot start {what} ({e}): install the viewer with `pip install rerun-sdk==0.36.3`, or give --rerun PATH")
    })
}

pub fn main(a: Args) -> anyhow::Result<ExitCode> {
    let (dataset, recordings, overview) = match archive::classify(&a.dir)? {
        Target::Campaign(dir) => {
            let m = archive::read_manifest(&dir)?;
            (
                m.campaign,
                dir.join(RECORDINGS_DIR),
                Some(dir.join(CAMPAIGN_RRD)),
            )
        }
        Target::Run(dir) => return open_files(&a, &[dir.join(RRD_FILE)]),
    };
    if !recordings.is_dir() {
        anyhow::bail!(
            "{}: no recordings yet (run the campaign with the rrd format)",
            recordings.display()
        );
    }
    let url = format!("rerun+http://127.0.0.1:{}", a.port);
    let server = Server(spawn(
        rerun_command(&a)
            .args([
                "server",
                "--host",
                "127.0.0.1",
                "--port",
                &a.port.to_string(),
                "--dataset",
            ])
            .arg(format!("{dataset}={}", recordings.display())),
        "the catalog server",
    )?);
    outln!(
        "serving {} as dataset `{dataset}` at {url}",
        recordings.display()
    )?;
    if a.no_viewer {
        outln!("connect a viewer with: rerun {url}   (Ctrl-C to stop)")?;
        let mut server = server;
        server.0.wait()?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut args: Vec<String> = vec![url];
    args.extend(
        overview
            .filter(|p| p.exists())
            .map(|p| p.display().to_string()),
    );
    let status = viewer(&a, &args)?;
    drop(server);
    Ok(if status {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Open .rrd files (a run) in the viewer.
fn open_files(a: &Args, files: &[PathBuf]) -> anyhow::Result<ExitCode> {
    if let Some(missing) = files.iter().find(|f| !f.exists()) {
        anyhow::bail!(
            "{}: no recording (run with --formats rrd)",
            missing.display()
        );
    }
    let args: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    Ok(if viewer(a, &args)? {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn viewer(a: &Args, sources: &[String]) -> anyhow::Result<bool> {
    let mut c = rerun_command(a);
    if a.web {
        c.arg("--serve-web");
        outln!("web viewer: open the address the viewer prints (Ctrl-C to stop)")?;
    }
    let status = spawn(c.args(sources), "the viewer")?.wait()?;
    Ok(status.success())
}
