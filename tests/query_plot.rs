//! Query and plot commands end to end: answers, figures, and clear errors for bad input.

mod common;

use common::{TempDir, geardyn, ok, refused};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A small campaign (the smoke grid) shared by the tests of this file.
fn campaign() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = TempDir::new("qp-smoke").keep().join("smoke");
        let smoke = common::repo().join("runs/dong2016/smoke.toml");
        let out = geardyn(&[
            "campaign",
            "run",
            smoke.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        dir
    })
}

fn run_dir() -> PathBuf {
    campaign().join("runs/run_id=r00004")
}

#[test]
fn peak_kv_lists_runs_and_the_optimum() {
    let text = ok(&geardyn(&[
        "query",
        "peak-kv",
        campaign().to_str().unwrap(),
    ]));
    assert!(
        text.lines().next().unwrap().contains("stage1_peak_kv"),
        "{text}"
    );
    assert_eq!(text.lines().filter(|l| l.contains(" ok ")).count(), 9);
    assert!(
        text.contains("optimum stage 1: run r0000") && text.contains("optimum stage 2:"),
        "{text}"
    );
    let grouped = ok(&geardyn(&[
        "query",
        "peak-kv",
        campaign().to_str().unwrap(),
        "--by",
        "rho_stage1_um",
    ]));
    assert_eq!(
        grouped
            .lines()
            .filter(|l| l.trim_start().starts_with(['0', '6', '9']))
            .count(),
        3,
        "{grouped}"
    );
    let json = ok(&geardyn(&[
        "query",
        "peak-kv",
        run_dir().to_str().unwrap(),
        "--format",
        "json",
    ]));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v[0]["run_id"], "r00004");
    assert!(v[0]["m1_peak_kv"].as_f64().unwrap() > 1.0);
    // From trajectories: output resolution, never above the full-resolution summary value.
    let traj = ok(&geardyn(&[
        "query",
        "peak-kv",
        run_dir().to_str().unwrap(),
        "--from-trajectories",
        "--format",
        "json",
    ]));
    let t: serde_json::Value = serde_json::from_str(&traj).unwrap();
    assert!(t[0]["m1_peak_kv"].as_f64().unwrap() <= v[0]["m1_peak_kv"].as_f64().unwrap() + 1e-12);
}

#[test]
fn spectrum_reports_mesh_lines() {
    let text = ok(&geardyn(&[
        "query",
        "spectrum",
        run_dir().to_str().unwrap(),
        "--signal",
        "m1_kv",
    ]));
    assert!(
        text.contains("stage 1 mesh 2475.000 Hz (order 27.000)"),
        "{text}"
    );
    assert!(
        text.contains("stage 2 mesh 1145.833 Hz (order 12.500)"),
        "{text}"
    );
    assert!(text.contains("strongest other peaks"), "{text}");
}

fn png_check(path: &Path, size: (u32, u32)) {
    let img = image::open(path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), size);
    let white = img.pixels().filter(|p| p.0 == [255, 255, 255]).count();
    let total = (size.0 * size.1) as usize;
    assert!(
        white < total * 95 / 100,
        "{}: {white} of {total} pixels white",
        path.display()
    );
    let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    colours.sort();
    colours.dedup();
    assert!(
        colours.len() > 20,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
}

#[test]
fn plots_are_drawn() {
    let tmp = TempDir::new("plots");
    let dir = tmp.path();
    let c = campaign().to_str().unwrap();
    let r = run_dir();
    let contour = dir.join("contour.png");
    ok(&geardyn(&[
        "plot",
        "contour",
        c,
        "--x",
        "rho_stage1_um",
        "--y",
        "rho_stage2_um",
        "--z",
        "stage1_peak_kv",
        "--out",
        contour.to_str().unwrap(),
        "--size",
        "900x600",
    ]));
    png_check(&contour, (900, 600));
    let series = dir.join("series.png");
    ok(&geardyn(&[
        "plot",
        "series",
        r.to_str().unwrap(),
        "--out",
        series.to_str().unwrap(),
        "--size",
        "1000x500",
    ]));
    png_check(&series, (1000, 500));
    let spectrum = dir.join("spectrum.png");
    ok(&geardyn(&[
        "plot",
        "spectrum",
        r.to_str().unwrap(),
        "--signal",
        "m1_kv",
        "m3_kv",
        "--out",
        spectrum.to_str().unwrap(),
    ]));
    png_check(&spectrum, (1200, 700));
    let svg = dir.join("series.svg");
    ok(&geardyn(&[
        "plot",
        "series",
        r.to_str().unwrap(),
        "--signal",
        "m3_force",
        "--out",
        svg.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg") && text.contains("<polyline"),
        "not a drawn SVG"
    );
}

#[test]
fn bad_input_gets_clear_errors() {
    let tmp = TempDir::new("bad");
    let dir = tmp.path();
    let d = dir.to_str().unwrap();
    // A directory that is no campaign and no run.
    refused(
        &geardyn(&["query", "peak-kv", d]),
        "neither a campaign directory",
    );
    refused(
        &geardyn(&[
            "plot",
            "contour",
            d,
            "--x",
            "a",
            "--y",
            "b",
            "--z",
            "c",
            "--out",
            "/tmp/x.png",
        ]),
        "neither a campaign directory",
    );
    // A missing path.
    refused(
        &geardyn(&["query", "spectrum", &format!("{d}/nothing")]),
        "no trajectory here",
    );
    // A truncated trajectory.
    let src = std::fs::read(run_dir().join("trajectory.parquet")).unwrap();
    let cut = dir.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::write(cut.join("trajectory.parquet"), &src[..src.len() / 2]).unwrap();
    refused(
        &geardyn(&["query", "spectrum", cut.to_str().unwrap()]),
        "truncated or corrupt",
    );
    refused(
        &geardyn(&[
            "plot",
            "series",
            cut.to_str().unwrap(),
            "--out",
            &format!("{d}/s.png"),
        ]),
        "trajectory.parquet",
    );
    // An unknown column.
    refused(
        &geardyn(&[
            "query",
            "spectrum",
            run_dir().to_str().unwrap(),
            "--signal",
            "m9_kv",
        ]),
        "no column `m9_kv`",
    );
    refused(
        &geardyn(&[
            "plot",
            "contour",
            campaign().to_str().unwrap(),
            "--x",
            "rho_stage1_um",
            "--y",
            "rho_stage2_um",
            "--z",
            "m1_peek_kv",
            "--out",
            &format!("{d}/c.png"),
        ]),
        "no column `m1_peek_kv`",
    );
    // An empty window.
    refused(
        &geardyn(&[
            "query",
            "spectrum",
            run_dir().to_str().unwrap(),
            "--from",
            "10",
            "--to",
            "11",
        ]),
        "holds 0 samples",
    );
    // An unknown --by axis, a bad image name.
    refused(
        &geardyn(&[
            "query",
            "peak-kv",
            campaign().to_str().unwrap(),
            "--by",
            "speed",
        ]),
        "no such axis",
    );
    refused(
        &geardyn(&[
            "plot",
            "series",
            run_dir().to_str().unwrap(),
            "--out",
            &format!("{d}/s.jpg"),
        ]),
        "must end in .png or .svg",
    );
    assert!(!dir.join("s.png").exists() && !dir.join("c.png").exists());
}
