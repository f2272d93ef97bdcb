//! The live view never costs the run: `--spawn` without a display or without `rerun`,
//! `--connect` to a closed port, to a listener that accepts and never reads, and to a viewer
//! that goes away mid-run each write every file and exit 0, for `run` and `campaign run`. The
//! waits are bounded by `geardyn::rerun::live`'s named limits, so these tests end even when a
//! wait would not: a hang is a test that never ends, caught by the harness's own limits.

use crate::common;

use common::{TempDir, example_path, geardyn};
use std::io::Read;
use std::net::TcpListener;
use std::path::Path;
use std::process::{Command, Output};

/// The files of a run with every format.
const RUN_FILES: [&str; 5] = [
    "trajectory.parquet",
    "run.mcap",
    "run.rrd",
    "section.parquet",
    "summary.json",
];

/// A port nothing listens on (bound, then closed).
fn closed_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn url(port: u16) -> String {
    format!("rerun+http://127.0.0.1:{port}/proxy")
}

/// A listener that accepts every connection and never reads from it (a hung viewer). The
/// connections stay open until the test ends.
fn silent_listener() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for c in l.incoming().flatten() {
            held.push(c);
        }
    });
    port
}

/// A viewer that goes away mid-stream: it accepts, reads the first bytes the run sends (the
/// run is streaming) and closes the connection.
fn vanishing_listener() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    std::thread::spawn(move || {
        for mut c in l.incoming().flatten() {
            let mut first = [0u8; 64];
            let _ = c.read(&mut first);
            drop(c);
        }
    });
    port
}

/// `geardyn run` of the spur pair example into `out`, with `extra` arguments and `env`.
fn run_live(out: &Path, extra: &[&str], env: &[(&str, &str)], unset: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_geardyn"));
    c.arg("run")
        .arg(example_path("spur_pair"))
        .arg("--out")
        .arg(out)
        .args(extra)
        .current_dir(common::repo());
    for (k, v) in env {
        c.env(k, v);
    }
    for k in unset {
        c.env_remove(k);
    }
    common::output_within(c, HANG)
}

/// A live view that does not end its run within this has hung it (the bounds are seconds).
const HANG: std::time::Duration = std::time::Duration::from_secs(120);

/// Exit 0, every file in `out`, and a live-view warning saying `why` (once).
fn wrote_all_and_warned(o: &Output, out: &Path, why: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "failed: {err}");
    for f in RUN_FILES {
        assert!(out.join(f).is_file(), "{f} missing; stderr: {err}");
    }
    let warnings: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("warning: live view:"))
        .collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(warnings[0].contains(why), "`{why}` not in {err}");
    assert!(
        warnings[0].ends_with("the files are written either way"),
        "{err}"
    );
}

#[test]
fn spawn_without_a_display_writes_every_file_and_suggests_the_web_viewer() {
    let t = TempDir::new("live-nodisplay");
    let o = run_live(
        &t.join("o"),
        &["--spawn"],
        &[],
        &["DISPLAY", "WAYLAND_DISPLAY"],
    );
    wrote_all_and_warned(&o, &t.join("o"), "geardyn view DIR --web");
}

#[test]
fn spawn_without_rerun_on_path_writes_every_file() {
    let t = TempDir::new("live-norerun");
    let empty = t.join("empty-bin");
    std::fs::create_dir(&empty).unwrap();
    let path = empty.display().to_string();
    let o = run_live(
        &t.join("o"),
        &["--spawn"],
        &[("DISPLAY", ":99"), ("PATH", &path)],
        &[],
    );
    wrote_all_and_warned(
        &o,
        &t.join("o"),
        "--spawn: no `rerun` on PATH (install the viewer",
    );
}

#[test]
fn connect_to_a_closed_port_writes_every_file() {
    let t = TempDir::new("live-closed");
    let o = run_live(&t.join("o"), &["--connect", &url(closed_port())], &[], &[]);
    wrote_all_and_warned(&o, &t.join("o"), "no viewer at");
}

#[test]
fn connect_to_a_viewer_that_never_reads_ends_within_the_flush_bound() {
    let t = TempDir::new("live-silent");
    let o = run_live(
        &t.join("o"),
        &["--connect", &url(silent_listener())],
        &[],
        &[],
    );
    let bound = geardyn::rerun::live::LIVE_FLUSH_TIMEOUT.as_secs();
    wrote_all_and_warned(&o, &t.join("o"), &format!("within {bound} s"));
}

#[test]
fn connect_to_a_viewer_that_goes_away_mid_run_writes_every_file() {
    let t = TempDir::new("live-vanish");
    let o = run_live(
        &t.join("o"),
        &["--connect", &url(vanishing_listener())],
        &[],
        &[],
    );
    wrote_all_and_warned(&o, &t.join("o"), "rerun+http://127.0.0.1:");
}

#[test]
fn a_bad_connect_url_is_refused_up_front_whatever_the_formats() {
    let t = TempDir::new("live-badurl");
    for formats in ["parquet,mcap,rrd", "parquet"] {
        let out = t.join(formats);
        let o = run_live(&out, &["--connect", "foo", "--formats", formats], &[], &[]);
        common::refused(&o, "--connect foo:");
        assert!(!out.exists(), "a refused run wrote {}", out.display());
    }
    let o = run_live(
        &t.join("p"),
        &["--connect", "--formats", "parquet"],
        &[],
        &[],
    );
    common::refused(&o, "add rrd to --formats");
    let c = campaign_file(t.path());
    let o = geardyn(&[
        "campaign".as_ref(),
        "run".as_ref(),
        c.as_os_str(),
        "--connect".as_ref(),
        "http:/x".as_ref(),
    ]);
    common::refused(&o, "--connect http:/x:");
}

/// Three short spur-pair runs with every format.
fn campaign_file(dir: &Path) -> std::path::PathBuf {
    let text = format!(
        "[campaign]\nname = \"live\"\nbase = \"{}\"\n[output]\nformats = [\"parquet\", \"mcap\", \"rrd\"]\n\
         [[axis]]\nname = \"torque\"\nkeys = [\"operating.input_torque_Nm\"]\nvalues = [150.0, 200.0, 250.0]\n\
         [[axis]]\nname = \"short\"\nkeys = [\"solver.discard_cycles\"]\nvalues = [20]\n",
        example_path("spur_pair").display()
    );
    let file = dir.join("live.toml");
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn campaign_run_connect_completes_every_run_and_exits_for_each_failure() {
    let t = TempDir::new("live-campaign");
    let c = campaign_file(t.path());
    // The campaign streams its overview (the runs write their recordings to disk): a viewer
    // that cannot be reached is said once; one that accepts and then stalls or goes away costs
    // at most the live view's bounded wait, warned about or not.
    let cases = [
        ("closed", closed_port(), Some("no viewer at")),
        ("silent", silent_listener(), None),
        ("vanish", vanishing_listener(), None),
    ];
    for (name, port, why) in cases {
        let out = t.join(name);
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_geardyn"));
        cmd.args(["campaign", "run"])
            .arg(&c)
            .arg("--out")
            .arg(&out)
            .args(["--connect", &url(port), "--quiet"]);
        let o = common::output_within(cmd, HANG);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{name}: {err}");
        assert_eq!(common::summary_rows(&out).rows(), 3, "{name}");
        for r in ["r00000", "r00001", "r00002"] {
            for f in RUN_FILES {
                let p = out.join("runs").join(format!("run_id={r}")).join(f);
                assert!(p.is_file(), "{name}: {} missing; {err}", p.display());
            }
        }
        // Said at most once for the whole campaign: a dead viewer is not retried.
        let warnings = err.matches("warning: live view:").count();
        assert!(warnings <= 1, "{name}: {err}");
        if let Some(why) = why {
            assert!(err.contains(why), "{name}: `{why}` not in {err}");
        }
    }
}
