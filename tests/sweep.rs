//! Speed sweeps with continuation (`geardyn sweep`, continuation axes): a linear system has one
//! branch, a backlash oscillator two; a killed chain resumes to the same archive, and shards
//! take whole chains.

use crate::common;

use common::{TempDir, geardyn, ok, summary_rows, summary_text, trains};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The single pair of the catalogue, as a scenario file in `dir`.
fn single_pair(dir: &Path, extra: &str) -> PathBuf {
    let p = dir.join("pair.toml");
    std::fs::write(&p, format!("{}{extra}", trains::SINGLE_PAIR)).unwrap();
    p
}

/// Run `geardyn sweep` into `dir/name` and return the directory.
fn sweep(dir: &Path, name: &str, scenario: &Path, speed: &str, sets: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut args = vec![
        "sweep".to_string(),
        scenario.display().to_string(),
        "--speed".into(),
        speed.into(),
        "--both".into(),
        "--continued-discard-cycles".into(),
        "100".into(),
        "--quiet".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    for s in sets {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    ok(&geardyn(&args));
    out
}

/// (speed, m1 peak Kv) of the up and of the down chain, by ascending speed.
type Branches = (Vec<(f64, f64)>, Vec<(f64, f64)>);

fn branches(dir: &Path) -> Branches {
    let t = summary_rows(dir);
    let col = |n: &str| t.column(n).unwrap_or_else(|| panic!("no column {n}"));
    let (speed, kv, dir_col) = (col("input_speed_rpm"), col("m1_peak_kv"), col("direction"));
    let pick = |d: &str| {
        let mut v: Vec<(f64, f64)> = (0..t.rows())
            .filter(|&i| dir_col.text(i) == d)
            .map(|i| (speed.f64(i).unwrap(), kv.f64(i).unwrap()))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    (pick("up"), pick("down"))
}

/// Speeds where up and down differ by more than `by`, and the largest difference elsewhere.
fn band(b: &Branches, by: f64) -> (Vec<f64>, f64) {
    let (up, down) = b;
    assert_eq!(up.len(), down.len());
    let mut inside = Vec::new();
    let mut outside: f64 = 0.0;
    for (u, d) in up.iter().zip(down) {
        assert_eq!(u.0, d.0);
        let diff = (u.1 - d.1).abs();
        if diff > by {
            inside.push(u.0);
        } else {
            outside = outside.max(diff);
        }
    }
    (inside, outside)
}

/// The linear torsional natural frequency of the pair, as input speed: mesh frequency
/// 27/60 Hz per rpm, so n = 60 f / 27.
fn resonance_rpm(scenario: &Path, sets: &[&str]) -> f64 {
    let mut args = vec![
        "modes".to_string(),
        scenario.display().to_string(),
        "--json".into(),
    ];
    for s in sets {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    let modes: serde_json::Value = serde_json::from_str(&ok(&geardyn(&args))).unwrap();
    let f = modes
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["mesh_strain_fraction"].as_f64().unwrap() > 0.5)
        .expect("a mesh mode")["frequency_hz"]
        .as_f64()
        .unwrap();
    60.0 * f / 27.0
}

/// Every point's stored final state (state.json) is byte for byte the same in both archives.
fn assert_same_states(a: &std::path::Path, b: &std::path::Path, runs: usize) {
    for i in 0..runs {
        let state = format!("runs/run_id=r{i:05}/state.json");
        assert_eq!(
            std::fs::read(a.join(&state)).unwrap(),
            std::fs::read(b.join(&state)).unwrap(),
            "{state}"
        );
    }
}

#[test]
fn linear_system_has_one_branch_with_its_peak_at_the_natural_frequency() {
    // Constant stiffness, no backlash (so the back side is the same spring) and harmonic TE:
    // a linear system with one steady state. After 100 continued cycles the transient has
    // decayed below 1e-9 (zeta = 0.05: exp(-2 pi 0.05 100)); the contract's bound is 1e-6.
    const BRANCHES_AGREE: f64 = 1e-6;
    const GRID_RPM: f64 = 100.0;
    let t = TempDir::new("sweep-linear");
    let sets = ["meshes.m1.half_backlash_m=0.0"];
    let file = single_pair(t.path(), "");
    let dir = sweep(t.path(), "lin", &file, "11000:12800:100", &sets);
    let b = branches(&dir);
    let (inside, outside) = band(&b, BRANCHES_AGREE);
    assert!(inside.is_empty(), "up and down differ at {inside:?}");
    assert!(outside < BRANCHES_AGREE);
    // The mesh force of a TE-excited mass peaks at omega_n (1 + O(zeta^2)): 0.25 % (30 rpm)
    // high at zeta = 0.05, and the grid point nearest that peak is within half a step more.
    let peak =
        b.0.iter()
            .copied()
            .fold((0.0, 0.0), |a, p| if p.1 > a.1 { p } else { a });
    let n = resonance_rpm(&file, &sets);
    assert!(
        (peak.0 - n).abs() <= GRID_RPM,
        "peak Kv {} at {} rpm, natural frequency at {n:.1} rpm",
        peak.1,
        peak.0
    );
    // The sweep figure marks the resonance where the mesh frequency meets that mode.
    let png = t.join("sweep.png");
    let out = geardyn(&[
        "plot",
        "sweep",
        dir.to_str().unwrap(),
        "--min",
        "--out",
        png.to_str().unwrap(),
    ]);
    ok(&out);
    let marks = String::from_utf8_lossy(&out.stderr).into_owned();
    let mark = marks
        .lines()
        .find(|l| l.contains("1x stage 1 mesh"))
        .unwrap_or_else(|| panic!("no 1x mark: {marks}"));
    let at: f64 = mark.split_whitespace().next().unwrap().parse().unwrap();
    assert!((at - n).abs() < 0.1, "mark at {at}, resonance {n}");
    assert!(png.is_file());
    // Every point of a chain after the first started from its predecessor's state.
    let state = dir.join("runs/run_id=r00001/state.json");
    assert!(state.is_file(), "continued points store their final state");
}

/// TE six times the single pair's: at resonance the dynamic deflection exceeds the static one
/// and the teeth separate, a softening nonlinearity.
const LOOSE_TE: &str = "meshes.m1.te_amplitude_m=6e-6";
/// Up and down count as two branches where their peak Kv differ by more than this (the
/// measured gap inside the band is 0.1 to 0.45, outside 1e-9).
const HYSTERESIS: f64 = 0.05;

#[test]
fn backlash_oscillator_has_a_hysteresis_band_below_its_resonance() {
    let t = TempDir::new("sweep-backlash");
    let file = single_pair(t.path(), "");
    let speeds = "8000:12500:100";
    let base = sweep(t.path(), "base", &file, speeds, &[LOOSE_TE]);
    let b = branches(&base);
    let (inside, outside) = band(&b, HYSTERESIS);
    // Two branches inside a band, one (to 1e-6) outside it.
    assert!(inside.len() >= 5, "band {inside:?}");
    assert!(
        outside < 1e-6,
        "outside the band up and down differ by {outside}"
    );
    // Softening: the band lies below the linear resonance, and the down sweep, riding the
    // upper branch, peaks higher and at a lower speed than the up sweep.
    let n = resonance_rpm(&file, &[LOOSE_TE]);
    assert!(
        *inside.last().unwrap() < n,
        "band {inside:?}, resonance {n}"
    );
    let max = |v: &[(f64, f64)]| {
        v.iter()
            .copied()
            .fold((0.0, 0.0), |a, p| if p.1 > a.1 { p } else { a })
    };
    let (up, down) = (max(&b.0), max(&b.1));
    assert!(
        down.1 > up.1 + 0.2 && down.0 < up.0,
        "up {up:?}, down {down:?}"
    );

    // The expectations for the band edges, each exact for this piecewise-linear oscillator:
    // - Backlash: the back flank is never reached (checked), and the drive-side force depends
    //   on lambda - b only, so a larger backlash shifts the solution and leaves Kv unchanged.
    // - Load, TE and backlash scaled together scale lambda: Kv, hence the band, is unchanged.
    // - More load at the same TE lowers the relative excitation e / delta_static: the band
    //   narrows, and its lower edge moves up towards the resonance.
    let rows = summary_rows(&base);
    let back = rows.column("m1_back_contact_fraction").unwrap();
    assert!((0..rows.rows()).all(|i| back.f64(i) == Some(0.0)));
    let wide_b = sweep(
        t.path(),
        "backlash",
        &file,
        speeds,
        &[LOOSE_TE, "meshes.m1.half_backlash_m=14.05e-5"],
    );
    let scaled = sweep(
        t.path(),
        "scaled",
        &file,
        speeds,
        &[
            "meshes.m1.te_amplitude_m=12e-6",
            "operating.input_torque_Nm=1200",
            "meshes.m1.half_backlash_m=14.05e-5",
        ],
    );
    for other in [&wide_b, &scaled] {
        let o = branches(other);
        for (x, y) in b.0.iter().chain(&b.1).zip(o.0.iter().chain(&o.1)) {
            // Round-off of b + lambda is amplified near the jumps: 1e-6.
            assert!(
                (x.1 - y.1).abs() < 1e-6,
                "{}: {x:?} vs {y:?}",
                other.display()
            );
        }
    }
    let loaded = sweep(
        t.path(),
        "loaded",
        &file,
        speeds,
        &[LOOSE_TE, "operating.input_torque_Nm=800"],
    );
    let (inside_loaded, _) = band(&branches(&loaded), HYSTERESIS);
    assert!(!inside_loaded.is_empty() && inside_loaded.len() < inside.len());
    assert!(
        inside_loaded[0] > inside[0],
        "{inside_loaded:?} vs {inside:?}"
    );
}

#[test]
fn killed_chain_resumes_to_the_uninterrupted_archive() {
    let t = TempDir::new("sweep-resume");
    let file = single_pair(t.path(), "");
    let args = |out: &Path| -> Vec<String> {
        [
            "sweep",
            file.to_str().unwrap(),
            "--speed",
            "8000:12500:100",
            "--both",
            "--continued-discard-cycles",
            "100",
            "--set",
            LOOSE_TE,
            "--set",
            "solver.record_cycles=60",
            "--jobs",
            "1",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let clean = t.join("clean");
    ok(&geardyn(&args(&clean)));
    let killed = t.join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(args(&killed))
        .spawn()
        .unwrap();
    let runs = 92;
    let done = |d: &Path| {
        (0..runs)
            .filter(|i| d.join(format!("runs/run_id=r{i:05}/summary.json")).exists())
            .count()
    };
    common::wait_until(
        "10 complete runs",
        std::time::Duration::from_secs(120),
        || done(&killed) >= 10,
    );
    child.kill().unwrap(); // SIGKILL, mid-chain
    child.wait().unwrap();
    let at_kill = done(&killed);
    assert!(at_kill < runs, "the sweep finished before the kill");
    ok(&geardyn(&args(&killed)));
    assert_eq!(summary_text(&clean), summary_text(&killed));
    assert_same_states(&clean, &killed, runs);
}

#[test]
fn shards_take_whole_chains_and_give_the_single_process_archive() {
    let t = TempDir::new("sweep-shards");
    let file = single_pair(t.path(), "");
    let single = sweep(t.path(), "single", &file, "9000:11000:250", &[LOOSE_TE]);
    // The campaign the sweep wrote, run again as three shards into one directory.
    let campaign = single.join("campaign.toml");
    let sharded = t.join("sharded");
    for k in 0..3 {
        let shard = format!("{k}/3");
        ok(&common::campaign_run(
            &campaign,
            &sharded,
            &["--shard", &shard],
        ));
    }
    ok(&geardyn(&["campaign", "merge", sharded.to_str().unwrap()]));
    assert_eq!(summary_text(&single), summary_text(&sharded));
    // The archive, not only the table: every point's stored final state, byte for byte (a
    // chain split across shards would start a point cold and differ here).
    let runs = summary_rows(&single).rows();
    assert_eq!(runs, 18, "9 speeds, up and down");
    assert_same_states(&single, &sharded, runs);
}

#[test]
fn sweep_input_is_checked_before_anything_runs() {
    let t = TempDir::new("sweep-bad");
    let file = single_pair(t.path(), "");
    let f = file.to_str().unwrap();
    let o = t.join("o");
    let o = o.to_str().unwrap();
    for (speed, what) in [
        ("9000:8000:100", "0 < FROM < TO"),
        ("9000:10000", "FROM:TO:STEP"),
        ("a:10000:10", "not a finite number"),
    ] {
        let out = geardyn(&["sweep", f, "--speed", speed, "--out", o]);
        common::refused(&out, what);
    }
    assert!(!Path::new(o).exists());
    // A continuation axis cannot change the run length between points.
    let camp = t.join("c.toml");
    std::fs::write(
        &camp,
        format!(
            "[campaign]\nname = \"c\"\nbase = \"{f}\"\n[[axis]]\nname = \"rec\"\nkeys = [\"solver.record_cycles\"]\nvalues = [10, 20]\ncontinuation = \"up\"\n"
        ),
    )
    .unwrap();
    let out = geardyn(&["campaign", "run", camp.to_str().unwrap(), "--out", o]);
    common::refused(&out, "axis.0.keys");
}

/// Through the parametric resonance of the single pair (period 2 at 27000 rpm, see
/// tests/response.rs): every run stores its section, the campaign's sections.parquet holds
/// them all with run id and speed, the period-2 run's points alternate between two states, and
/// the bifurcation diagram draws them.
#[test]
fn sections_of_a_sweep_make_its_bifurcation_diagram() {
    let t = TempDir::new("sweep_sections");
    let sets = [
        "meshes.m1.k_single_N_m=4e8",
        "meshes.m1.k_double_N_m=8e8",
        "meshes.m1.damping_Ns_m=700",
        // The period-2 orbit settles slowly (a drift of 1e-2 of its gap per period after 100).
        "solver.discard_cycles=600",
    ];
    let scenario = single_pair(t.path(), "");
    let out = t.join("sw");
    let mut args = common::s(&[
        "sweep",
        &scenario.display().to_string(),
        "--speed",
        "25000:27000:1000",
        "--record-periods",
        "12",
        "--quiet",
        "--out",
        &out.display().to_string(),
    ]);
    for s in sets {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    ok(&geardyn(&args));
    let summary = summary_rows(&out);
    let sections = geardyn::archive::read_table(&out.join("sections.parquet")).unwrap();
    // 3 runs x (12 periods + 1) points.
    assert_eq!(sections.rows(), 3 * 13);
    for name in [
        "run_id",
        "input_speed_rpm",
        "direction",
        "period",
        "t",
        "m1_deflection",
        "m1_deflection_rate",
    ] {
        assert!(
            sections.column(name).is_some(),
            "{name}: {:?}",
            sections.names
        );
    }
    let speed = sections.column("input_speed_rpm").unwrap();
    let d = sections.column("m1_deflection").unwrap();
    let at_27000: Vec<f64> = (0..sections.rows())
        .filter(|&i| speed.f64(i) == Some(27000.0))
        .map(|i| d.f64(i).unwrap())
        .collect();
    assert_eq!(at_27000.len(), 13);
    let n = at_27000.len();
    let gap = (at_27000[n - 1] - at_27000[n - 2]).abs();
    assert!(gap > 1e-7, "{at_27000:?}");
    assert!(
        (at_27000[n - 1] - at_27000[n - 3]).abs() < 1e-3 * gap,
        "{at_27000:?}"
    );
    let response = summary.column("response").unwrap();
    let speeds = summary.column("input_speed_rpm").unwrap();
    let i = (0..summary.rows())
        .find(|&i| speeds.f64(i) == Some(27000.0))
        .unwrap();
    assert_eq!(response.text(i), "subharmonic");
    // The run's own file holds the same points.
    let run = geardyn::archive::read_table(
        &out.join("runs")
            .join(format!(
                "run_id={}",
                summary.column("run_id").unwrap().text(i)
            ))
            .join("section.parquet"),
    )
    .unwrap();
    assert_eq!(run.rows(), 13);
    let png = t.join("bif.png");
    ok(&geardyn(&common::s(&[
        "plot",
        "bifurcation",
        &out.display().to_string(),
        "--out",
        &png.display().to_string(),
        "--size",
        "800x500",
    ])));
    assert_eq!(common::png_size(&png), (800, 500));
    common::refused(
        &geardyn(&common::s(&[
            "plot",
            "bifurcation",
            &out.display().to_string(),
            "--signal",
            "m1_kv",
            "--out",
            &png.display().to_string(),
        ])),
        "m1_deflection_rate",
    );
    common::refused(
        &geardyn(&common::s(&[
            "sweep",
            &scenario.display().to_string(),
            "--speed",
            "1000:2000:500",
            "--record-periods",
            "4",
            "--set",
            "solver.record_cycles=10",
            "--out",
            &t.join("x").display().to_string(),
        ])),
        "--record-periods",
    );
}

/// A short up-and-down sweep of the single pair into `out` (five speeds, ten chain points);
/// returns what it printed.
fn short_sweep(file: &Path, out: &Path) -> String {
    let o = geardyn(&[
        "sweep",
        file.to_str().unwrap(),
        "--speed",
        "9000:11000:500",
        "--both",
        "--continued-discard-cycles",
        "20",
        "--set",
        LOOSE_TE,
        "--set",
        "solver.discard_cycles=40",
        "--set",
        "solver.record_cycles=20",
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    ok(&o) + &String::from_utf8_lossy(&o.stderr)
}

fn run_file(dir: &Path, run: &str, file: &str) -> PathBuf {
    dir.join(format!("runs/run_id={run}/{file}"))
}

/// A change made to an archive.
type Damage = dyn Fn(&Path);

/// Issue 19, class 4: another point's state, a missing, truncated, forged (q = 1e300) or
/// garbage state.json each make the point that wrote it redo (the redone state is bit for bit
/// the old one, so its successors stand), and the sweep ends as the clean archive.
#[test]
fn damaged_chain_states_are_redone_and_the_archive_ends_clean() {
    let t = TempDir::new("sweep-states");
    let file = single_pair(t.path(), "");
    let clean = t.join("clean");
    short_sweep(&file, &clean);
    let damage: [(&str, &Damage); 5] = [
        ("another point's", &|d: &Path| {
            std::fs::copy(
                run_file(d, "r00003", "state.json"),
                run_file(d, "r00001", "state.json"),
            )
            .map(|_| ())
            .unwrap()
        }),
        ("missing", &|d: &Path| {
            std::fs::remove_file(run_file(d, "r00001", "state.json")).unwrap()
        }),
        ("truncated", &|d: &Path| {
            let p = run_file(d, "r00001", "state.json");
            let mut s: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
            s["q"].as_array_mut().unwrap().truncate(1);
            std::fs::write(&p, s.to_string()).unwrap();
        }),
        ("forged", &|d: &Path| {
            let p = run_file(d, "r00001", "state.json");
            let mut s: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
            s["q"][0] = serde_json::json!(1e300);
            std::fs::write(&p, s.to_string()).unwrap();
        }),
        ("garbage", &|d: &Path| {
            std::fs::write(run_file(d, "r00001", "state.json"), "{{{").unwrap()
        }),
    ];
    let out = t.join("damaged");
    short_sweep(&file, &out);
    for (what, f) in damage {
        f(&out);
        let err = short_sweep(&file, &out);
        assert!(
            err.contains("redone: ") && err.contains("run_id=r00001"),
            "{what} state: {err}"
        );
        assert!(
            err.contains("this call ran 1 in"),
            "{what} state: only r00001 redoes: {err}"
        );
        assert_eq!(summary_text(&clean), summary_text(&out), "{what} state");
        assert_same_states(&clean, &out, 10);
    }
}

/// A changed (repaired, different) state makes its successors redo, and a continued point's
/// `campaign scenario` says how it started and, run with `--start-state`, gives the sweep's
/// numbers.
#[test]
fn a_continued_point_records_its_start_and_reproduces_alone() {
    let t = TempDir::new("sweep-origin");
    let file = single_pair(t.path(), "");
    let out = t.join("s");
    short_sweep(&file, &out);
    // query peak-kv keeps the direction: the two runs at each speed are told apart.
    let table = ok(&geardyn(&["query", "peak-kv", out.to_str().unwrap()]));
    let header = table.lines().next().unwrap();
    assert!(header.contains("direction"), "{header}");
    assert_eq!(
        table.lines().filter(|l| l.contains(" down ")).count(),
        5,
        "{table}"
    );
    let text = ok(&geardyn(&[
        "campaign",
        "scenario",
        out.to_str().unwrap(),
        "r00002",
    ]));
    assert!(
        text.contains("# It started from the final state of r00001"),
        "{text}"
    );
    let state = run_file(&out, "r00001", "state.json");
    assert!(
        text.contains(&format!("--start-state {}", state.display())),
        "{text}"
    );
    let alone = t.join("p2.toml");
    std::fs::write(&alone, &text).unwrap();
    let rerun = t.join("p2");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "run",
            alone.to_str().unwrap(),
            "--formats",
            "none",
            "--out",
            rerun.to_str().unwrap(),
        ];
        a.extend(extra);
        ok(&geardyn(&a));
        let s = geardyn::archive::read_run_summary(&rerun).unwrap().unwrap();
        s.metrics.unwrap().meshes[0].peak_kv
    };
    let swept = geardyn::archive::read_run_summary(&out.join("runs/run_id=r00002"))
        .unwrap()
        .unwrap()
        .metrics
        .unwrap()
        .meshes[0]
        .peak_kv;
    assert_eq!(args(&["--start-state", state.to_str().unwrap()]), swept);
    assert_ne!(
        args(&[]),
        swept,
        "at rest, the point lands elsewhere: the test needs a continued state that matters"
    );
    // A state that differs but is consistent with its run's summary (as a repair would leave
    // it): the successors that started from the old one redo.
    let mut s: serde_json::Value = serde_json::from_slice(&std::fs::read(&state).unwrap()).unwrap();
    s["v"][0] = serde_json::json!(s["v"][0].as_f64().unwrap() + 1e-3);
    let bytes = s.to_string();
    std::fs::write(&state, &bytes).unwrap();
    let summary_path = run_file(&out, "r00001", "summary.json");
    let mut sum: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&summary_path).unwrap()).unwrap();
    sum["chain"]["end_state_sha256"] =
        serde_json::json!(geardyn::scenario::sha256_hex(bytes.as_bytes()));
    std::fs::write(&summary_path, sum.to_string()).unwrap();
    let printed = short_sweep(&file, &out);
    assert!(
        printed.contains("run_id=r00002: it started from the final state of r00001"),
        "{printed}"
    );
    assert!(
        printed.contains("(10 ok, 0 failed, 0 missing)"),
        "{printed}"
    );
    let s2 = geardyn::archive::read_run_summary(&out.join("runs/run_id=r00002"))
        .unwrap()
        .unwrap();
    assert_eq!(
        s2.chain.unwrap().origin,
        geardyn::archive::chain_state::ChainOrigin::State {
            run_id: "r00001".into(),
            sha256: geardyn::scenario::sha256_hex(bytes.as_bytes())
        }
    );
}
