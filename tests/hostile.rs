//! Hostile input, faults and concurrency: nothing hangs, panics, leaks, escapes or is lost.
//! Each test replays one class of the defects found by probing the binary, with a time bound
//! (a hang fails the test instead of stalling it).

use crate::common;

use common::{TempDir, dong_dir, ok, refused, scenario_path, summary_text, wait_until};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

/// A command that must finish within `limit`; killed and failed if it does not.
fn bounded<S: AsRef<std::ffi::OsStr>>(args: &[S], limit: Duration) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_geardyn"));
    c.args(args).current_dir(common::repo());
    common::output_within(c, limit)
}

/// The generation folders (`.NAME.gen`) of run folders in `dir`: one exists only while a run
/// holds its folder's lock and writes.
fn generations(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .map(|r| {
            r.filter(|e| {
                e.as_ref()
                    .is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".gen"))
            })
            .count()
        })
        .unwrap_or(0)
}

/// Every bad input here is refused before anything runs: 30 s is far more than any needs.
const QUICK: Duration = Duration::from_secs(30);

fn args(items: &[&str]) -> Vec<OsString> {
    items.iter().map(OsString::from).collect()
}

fn cal() -> String {
    scenario_path("calibrated").display().to_string()
}

/// `SHORT` of the probes: 20 discarded and 10 recorded cycles.
const SHORT: [&str; 4] = [
    "--set",
    "solver.discard_cycles=20",
    "--set",
    "solver.record_cycles=10",
];

fn run_args(out: &Path, extra: &[&str]) -> Vec<OsString> {
    let mut a = args(&["run", &cal()]);
    a.extend(args(&SHORT));
    a.extend(args(extra));
    a.push("--out".into());
    a.push(out.into());
    a
}

#[test]
fn values_that_cannot_describe_a_train_are_refused() {
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "solver.integrator=\"dopri5\"",
                "solver.rtol=1e-30",
                "solver.atol=1e-300",
            ],
            "solver.rtol",
        ),
        (
            &["solver.start=\"rest\"", "meshes.m1.k_single_N_m=1e20"],
            "meshes.m1.k_single_N_m",
        ),
        (&["gears.g1.mass_kg=1e-300"], "gears.g1.mass_kg"),
        (&["meshes.*.k_double_N_m=1e300"], "meshes.m1.k_double_N_m"),
        (
            &["solver.steps_per_mesh_period=1000000000"],
            "solver.steps_per_mesh_period",
        ),
        (
            &["solver.discard_cycles=4000000000"],
            "solver.discard_cycles",
        ),
        (
            &[
                "solver.discard_cycles=4294967200",
                "solver.record_cycles=96",
            ],
            "solver.discard_cycles",
        ),
        (
            &["operating.input_speed_rpm=1e300"],
            "operating.input_speed_rpm",
        ),
        (
            &["gears.g1.support.kx_N_m=1e300"],
            "gears.g1.support.kx_N_m",
        ),
        (&["operating.input_torque_Nm=0"], "undefined at no load"),
    ];
    let t = TempDir::new("values");
    for (sets, what) in cases {
        let mut a = vec!["run".to_string(), cal()];
        for s in *sets {
            a.push("--set".into());
            a.push(s.to_string());
        }
        a.push("--out".into());
        a.push(t.join("o").display().to_string());
        refused(&bounded(&a, QUICK), what);
        assert!(!t.join("o").exists(), "nothing written for {sets:?}");
    }
    // modes takes the same checks.
    refused(
        &bounded(
            &args(&["modes", &cal(), "--set", "gears.g1.mass_kg=1e-300"]),
            QUICK,
        ),
        "gears.g1.mass_kg",
    );
}

#[test]
fn kv_must_be_defined() {
    // A driving gear left without input, and a branch left without load.
    let cases = [
        ("shafts.s23.gears=[\"g2\",\"g4\"]", ""),
        ("meshes.m3.driver=\"g5\"", ""),
    ];
    for (set, _) in cases {
        let out = bounded(
            &args(&[
                "run",
                &cal(),
                "--set",
                set,
                "--formats",
                "none",
                "--out",
                "/tmp/geardyn-never",
            ]),
            QUICK,
        );
        let err = refused(&out, "invalid scenario");
        assert!(
            err.contains("receive no power")
                || err.contains("carries no load")
                || err.contains("turn in different senses")
                || err.contains("two speeds"),
            "{set}: {err}"
        );
    }
}

#[test]
fn ids_and_names_are_data() {
    let text = std::fs::read_to_string(scenario_path("reference")).unwrap();
    for bad in ["", "a/b", "a.b", "*", "a b", "x\\ny"] {
        let t = text
            .replace("[gears.g1]", &format!("[gears.\"{bad}\"]"))
            .replace("[gears.g1.support]", &format!("[gears.\"{bad}\".support]"))
            .replace("\"g1\"", &format!("\"{bad}\""));
        let e = geardyn::scenario::from_str(&t, "ref.toml", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("invalid id"), "{bad:?}: {e}");
    }
    // Campaign names become folders and Slurm job names: refused before anything is made.
    for name in ["../../x", "/abs", "a\\nb", "a;b"] {
        let text = format!("[campaign]\nname = \"{name}\"\nbase = \"calibrated.toml\"\n");
        let e = geardyn::campaign::Campaign::from_str(&text, "c.toml", &dong_dir())
            .unwrap_err()
            .to_string();
        assert!(e.contains("invalid campaign name"), "{name}: {e}");
    }
}

#[test]
fn axis_names_cannot_take_summary_columns() {
    for name in [
        "m1_peak_kv",
        "steps",
        "rhs_evals",
        "wall_time_s",
        "error",
        "status",
        "run_id",
        "stage1_peak_kv",
    ] {
        let text = format!(
            "[campaign]\nname = \"c\"\nbase = \"calibrated.toml\"\n[[axis]]\nname = \"{name}\"\nkeys = [\"meshes.m1.phase\"]\nvalues = [0.0, 0.1]\n"
        );
        let e = geardyn::campaign::Campaign::from_str(&text, "c.toml", &dong_dir())
            .unwrap_err()
            .to_string();
        assert!(e.contains("is a column of summary.parquet"), "{name}: {e}");
    }
}

/// `geardyn run` on the scenario `text` is refused with `what`, and writes nothing.
fn refused_file(t: &TempDir, name: &str, text: &str, what: &str) {
    let file = t.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let out = t.join(name);
    refused(
        &bounded(
            &args(&[
                "run",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ]),
            QUICK,
        ),
        what,
    );
    assert!(!out.exists());
}

#[test]
fn sizes_are_bounded_before_anything_runs() {
    let t = TempDir::new("sizes");
    // A 1000^3 grid is refused on expansion; a 10^6-run grid and a 10^10-step run on the
    // work estimate, which names itself and the way past it.
    let grid = "[campaign]\nname = \"g\"\nbase = \"calibrated.toml\"\n\
        [[axis]]\nname = \"a\"\nkeys = [\"meshes.m1.phase\"]\nfrom = 0.0\nto = 0.5\nsteps = 1000\n\
        [[axis]]\nname = \"b\"\nkeys = [\"meshes.m2.phase\"]\nfrom = 0.0\nto = 0.5\nsteps = 1000\n\
        [[axis]]\nname = \"c\"\nkeys = [\"meshes.m3.phase\"]\nfrom = 0.0\nto = 0.5\nsteps = 1000\n";
    let f = common::write_campaign(t.path(), "g", grid);
    refused(
        &campaign_run(&f, &t.join("g"), &[]),
        "expand to 1000000000 runs",
    );
    let million = grid.replace("steps = 1000\n\n", "").replace(
        "[[axis]]\nname = \"c\"\nkeys = [\"meshes.m3.phase\"]\nfrom = 0.0\nto = 0.5\nsteps = 1000\n",
        "",
    );
    let f = common::write_campaign(t.path(), "m", &million);
    refused(
        &campaign_run(&f, &t.join("m"), &[]),
        "estimated work: 1000000 run(s)",
    );
    assert!(!t.join("m").exists());
    let out = bounded(
        &run_args(
            &t.join("long"),
            &["--set", "solver.discard_cycles=100000000"],
        ),
        QUICK,
    );
    let err = refused(&out, "estimated work: 1 run(s)");
    assert!(err.contains("--yes"), "{err}");
    // A 1000-gear train (the 3000 gears of the probe do not even fit the input size bound).
    let mut text = String::from(
        "[operating]\ninput_gear = \"g0\"\noutput_gear = \"g999\"\ninput_torque_Nm = 10.0\ninput_speed_rpm = 1000.0\n",
    );
    for k in 0..1000 {
        let sense = if k % 2 == 0 { "cw" } else { "ccw" };
        text.push_str(&format!(
            "[gears.g{k}]\nteeth = 20\nmodule_m = 0.003\nface_width_m = 0.02\nbase_radius_m = 0.028\nmass_kg = 1.0\npolar_inertia_kgm2 = 1e-3\ncenter_m = [{}, 0.0]\nrotation = \"{sense}\"\nsupport = {{ kx_N_m = 1e8, ky_N_m = 1e8, kz_N_m = 1e8, cx_Ns_m = 0.0, cy_Ns_m = 0.0, cz_Ns_m = 0.0 }}\n",
            0.06 * k as f64
        ));
    }
    for k in 0..999 {
        text.push_str(&format!(
            "[meshes.m{k}]\ndriver = \"g{k}\"\ndriven = \"g{}\"\nline_of_action_rad = 0.35\ncontact_ratio = 1.6\nk_single_N_m = 3e8\nk_double_N_m = 5e8\ndamping_Ns_m = 500.0\nhalf_backlash_m = 5e-5\n",
            k + 1
        ));
    }
    refused_file(
        &t,
        "train",
        &text,
        "1000 gears: geardyn assembles at most 256",
    );
    // A scenario too large to store in every output's metadata.
    let big = format!("[meta]\ndescription = \"{}\"\n", "x".repeat(2 << 20))
        + &std::fs::read_to_string(scenario_path("calibrated"))
            .unwrap()
            .replace("[meta]", "[meta_]");
    refused_file(&t, "big", &big, "a scenario may be at most");
}

#[test]
fn dormand_prince_ends_within_bounds() {
    // The tightest tolerances allowed, on the stiffest plausible mesh: the run ends (done, or
    // refused as diverged with time and place), it never loops.
    let t = TempDir::new("dopri");
    let out = bounded(
        &run_args(
            &t.join("o"),
            &[
                "--set",
                "solver.integrator=\"dopri5\"",
                "--set",
                "solver.rtol=1e-13",
                "--set",
                "solver.atol=1e-20",
                "--set",
                "meshes.m1.k_single_N_m=1e13",
                "--set",
                "solver.discard_cycles=1",
                "--set",
                "solver.record_cycles=1",
                "--formats",
                "none",
            ],
        ),
        Duration::from_secs(120),
    );
    if !out.status.success() {
        refused(&out, "diverged at t =");
    }
}

#[test]
fn broken_pipes_end_cleanly() {
    let t = TempDir::new("pipe");
    let dir = t.join("run");
    ok(&bounded(
        &run_args(&dir, &["--formats", "parquet"]),
        Duration::from_secs(60),
    ));
    let cases: Vec<Vec<OsString>> = vec![
        args(&["modes", &cal()]),
        run_args(&t.join("run2"), &["--formats", "none"]),
        args(&["query", "spectrum", dir.to_str().unwrap()]),
        args(&["query", "peak-kv", dir.to_str().unwrap()]),
    ];
    for a in cases {
        let mut child = Command::new(env!("CARGO_BIN_EXE_geardyn"))
            .args(&a)
            .current_dir(common::repo())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the reading end at once, as `| head -0` would.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{a:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{a:?}: {err}");
    }
}

#[test]
fn two_writers_on_one_run_folder() {
    let t = TempDir::new("two-runs");
    let out = t.join("o");
    let long = run_args(
        &out,
        &[
            "--set",
            // 10^7 steps, several seconds: the second run starts long before it can end.
            "solver.discard_cycles=100000",
            "--formats",
            "parquet",
        ],
    );
    let mut first = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(&long)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Its generation folder exists only once it holds the lock (a lock file alone may not be
    // locked yet).
    wait_until(
        "the first run's generation",
        Duration::from_secs(60),
        || generations(t.path()) > 0,
    );
    let second = bounded(&run_args(&out, &["--formats", "parquet"]), QUICK);
    let err = refused(&second, "in use by another geardyn process");
    assert!(err.contains(&format!("pid {}", first.id())), "{err}");
    assert!(first.wait().unwrap().success());
    assert!(
        !t.join(".o.lock").exists(),
        "a finished run leaves no lock file"
    );
    let s = geardyn::archive::read_run_summary(&out).unwrap().unwrap();
    assert!(
        s.metrics.unwrap().record_start_s > 0.0,
        "the first run completed"
    );
}

#[test]
fn a_rerun_replaces_the_whole_folder() {
    let t = TempDir::new("rerun");
    let out = t.join("o");
    ok(&bounded(&run_args(&out, &[]), Duration::from_secs(60)));
    assert!(out.join("run.mcap").exists());
    let before = std::fs::read(out.join("trajectory.parquet")).unwrap();
    // Killed mid-rerun: the folder still holds the old generation, whole.
    let mut child = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(run_args(
            &out,
            &[
                "--set",
                "solver.discard_cycles=20000",
                "--set",
                "meshes.*.modification.rho_um=5",
            ],
        ))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let gens = || generations(t.path());
    wait_until("the rerun's generation", Duration::from_secs(60), || {
        gens() > 0
    });
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        std::fs::read(out.join("trajectory.parquet")).unwrap(),
        before,
        "the old trajectory, untouched"
    );
    assert!(
        geardyn::archive::read_run_summary(&out).unwrap().is_some(),
        "and its own summary"
    );
    assert_eq!(
        gens(),
        1,
        "the killed generation is left until the next run"
    );
    // A rerun with fewer formats: no file of the old generation stays, and the dead
    // generation is cleaned.
    ok(&bounded(
        &run_args(&out, &["--formats", "parquet"]),
        Duration::from_secs(60),
    ));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["section.parquet", "summary.json", "trajectory.parquet"]
    );
    assert_eq!(gens(), 0, "stale generation removed");
    // Nothing else is replaced: a folder that is not a geardyn run is refused.
    let foreign = t.join("mine");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "keep").unwrap();
    refused(
        &bounded(&run_args(&foreign, &[]), QUICK),
        "not a geardyn run folder",
    );
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "keep"
    );
}

/// A short 2 x 2 campaign (summaries and Parquet only).
const SMALL: &str = "[campaign]\nname = \"small\"\nbase = \"calibrated.toml\"\n\
    [set]\n\"solver.discard_cycles\" = 20\n\"solver.record_cycles\" = 5\n\
    [[axis]]\nname = \"rho1\"\nkeys = [\"meshes.m1.modification.rho_um\"]\nvalues = [0.0, 6.0]\n\
    [[axis]]\nname = \"rho2\"\nkeys = [\"meshes.m3.modification.rho_um\"]\nvalues = [0.0, 6.0]\n\
    [output]\nformats = [\"parquet\"]\n";

fn campaign_run(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut a = args(&[
        "campaign",
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    a.extend(args(extra));
    bounded(&a, Duration::from_secs(120))
}

#[test]
fn a_second_campaign_on_one_directory_is_refused() {
    let t = TempDir::new("two-campaigns");
    let slow = SMALL.replace(
        "\"solver.discard_cycles\" = 20",
        "\"solver.discard_cycles\" = 3000",
    );
    let file = common::write_campaign(t.path(), "c", &slow);
    let out = t.join("out");
    let mut first = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args([
            "campaign",
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--jobs",
            "1",
        ])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // The manifest is written under the campaign lock, which is held until the end.
    wait_until(
        "the first campaign's manifest",
        Duration::from_secs(60),
        || out.join("manifest.json").exists(),
    );
    let second = campaign_run(&file, &out, &[]);
    refused(&second, "in use by another geardyn process");
    assert!(first.wait().unwrap().success());
    let st = ok(&bounded(
        &args(&["campaign", "status", out.to_str().unwrap()]),
        QUICK,
    ));
    assert!(
        st.contains("done      4") && st.contains("failed    0"),
        "no run lost: {st}"
    );
}

#[test]
fn corrupt_forged_and_linked_runs_are_redone_and_nothing_is_deleted_through_a_link() {
    let t = TempDir::new("corrupt");
    let file = common::write_campaign(t.path(), "c", SMALL);
    let (clean, dir) = (t.join("clean"), t.join("dir"));
    ok(&campaign_run(&file, &clean, &[]));
    ok(&campaign_run(&file, &dir, &[]));
    let run = |id: &str| dir.join("runs").join(format!("run_id={id}"));
    std::fs::write(run("r00000").join("summary.json"), "{").unwrap();
    std::fs::write(run("r00001").join("summary.json"), r#"{"status":"ok"}"#).unwrap();
    // r00003: a link to a folder of someone else's.
    let elsewhere = t.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::write(elsewhere.join("precious.txt"), "mine").unwrap();
    std::fs::remove_dir_all(run("r00003")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, run("r00003")).unwrap();
    // Stale temporaries of a dead writer (pid beyond any pid_max) on this host.
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .replace(|c: char| !(c.is_ascii_alphanumeric() || c == '-'), "_");
    std::fs::write(
        dir.join(format!(".manifest.json.tmp-{host}-99999999-1-1")),
        "x",
    )
    .unwrap();
    std::fs::create_dir_all(
        dir.join("runs")
            .join(format!(".run_id=r00002.gen-{host}-99999999-1")),
    )
    .unwrap();
    // And a crashed writer's generation of a complete run, in today's naming.
    std::fs::create_dir_all(dir.join("runs/.run_id=r00000.gen")).unwrap();
    let st = bounded(&args(&["campaign", "status", dir.to_str().unwrap()]), QUICK);
    assert!(
        String::from_utf8_lossy(&st.stdout).contains("missing   3"),
        "{}",
        String::from_utf8_lossy(&st.stdout)
    );
    ok(&campaign_run(&file, &dir, &["--resume"]));
    assert_eq!(
        summary_text(&clean),
        summary_text(&dir),
        "redone runs equal a clean run"
    );
    assert_eq!(
        std::fs::read_to_string(elsewhere.join("precious.txt")).unwrap(),
        "mine"
    );
    assert!(!geardyn::archive::dirs::is_symlink(&run("r00003")));
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .chain(std::fs::read_dir(dir.join("runs")).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| {
            n.contains(".tmp-") || n.contains(".gen-") || n.ends_with(".gen") || n.contains(".old-")
        })
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // merge works on it too.
    ok(&bounded(
        &args(&["campaign", "merge", dir.to_str().unwrap()]),
        QUICK,
    ));
}

/// The small campaign written into `t` and run to completion: (its file, its directory).
fn small_campaign_done(t: &TempDir) -> (PathBuf, PathBuf) {
    let file = common::write_campaign(t.path(), "c", SMALL);
    let dir = t.join("dir");
    ok(&campaign_run(&file, &dir, &[]));
    // A finished campaign holds no lock file (it held one per run, and one for itself).
    assert_eq!(std::fs::read_dir(dir.join(".locks")).unwrap().count(), 0);
    assert!(!dir.join(".geardyn.lock").exists());
    (file, dir)
}

#[test]
fn a_changed_output_or_a_forged_manifest_is_refused_on_resume() {
    let t = TempDir::new("output");
    let (file, dir) = small_campaign_done(&t);
    refused(
        &campaign_run(&file, &dir, &["--formats", "parquet,mcap"]),
        "was run with output",
    );
    let renamed = common::write_campaign(
        t.path(),
        "c2",
        &SMALL.replace("name = \"small\"", "name = \"other\""),
    );
    refused(
        &campaign_run(&renamed, &dir, &[]),
        "this one is named `other`",
    );
    // Duplicate formats.
    refused(
        &campaign_run(&file, &dir, &["--formats", "parquet,parquet"]),
        "given twice",
    );
    let dup = common::write_campaign(
        t.path(),
        "c3",
        &SMALL.replace(
            "formats = [\"parquet\"]",
            "formats = [\"parquet\", \"parquet\"]",
        ),
    );
    refused(&campaign_run(&dup, &t.join("d3"), &[]), "given twice");
    refused(
        &bounded(
            &run_args(&t.join("r"), &["--formats", "parquet,parquet"]),
            QUICK,
        ),
        "given twice",
    );
    // A manifest whose fingerprint is cut short.
    let m = dir.join("manifest.json");
    let text = std::fs::read_to_string(&m).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let fp = v["fingerprint"].as_str().unwrap();
    std::fs::write(&m, text.replace(fp, "00")).unwrap();
    refused(&campaign_run(&file, &dir, &[]), "not 64 hex digits");
    // merge makes it again from the definition (which every run is checked against).
    let merged = bounded(&args(&["campaign", "merge", dir.to_str().unwrap()]), QUICK);
    ok(&merged);
    assert!(String::from_utf8_lossy(&merged.stderr).contains("not 64 hex digits"));
    ok(&campaign_run(&file, &dir, &[]));
}

#[test]
fn slurm_scripts_take_no_commands_from_their_values() {
    let t = TempDir::new("slurm");
    let file = common::write_campaign(t.path(), "c", SMALL);
    let out = t.join("dir");
    let base = [
        "campaign",
        "slurm",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    for (flag, value) in [
        ("--time", "01:00:00\nrm -rf /"),
        ("--partition", "a;touch /tmp/x"),
        ("--time", "1 2"),
        ("--time", "99:99:99"),
        ("--tasks", "4294967296"),
        ("--tasks", "5"),
        ("--cpus", "0"),
    ] {
        let mut a = args(&base);
        if flag != "--tasks" {
            a.extend(args(&["--tasks", "2"]));
        }
        a.push(flag.into());
        a.push(value.into());
        let err = refused(&bounded(&a, QUICK), flag);
        assert!(!err.contains("cannot be used multiple times"), "{err}");
        assert!(err.matches(flag).count() <= 2, "said once: {err}");
        // A refusal prepares nothing.
        assert!(!out.exists(), "{flag} {value:?} left {}", out.display());
    }
    let base: Vec<&str> = base.iter().copied().chain(["--tasks", "2"]).collect();
    let injected = t.join("a b;x");
    let mut a = args(&base);
    a[4] = injected.clone().into();
    refused(&bounded(&a, QUICK), "--out");
    assert!(!injected.exists());
    // A good one prepares the directory, so `campaign run` recognises it.
    ok(&bounded(&args(&base), QUICK));
    let script = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    assert!(
        script.contains(&format!("--out '{}'", out.display())),
        "{script}"
    );
    ok(&campaign_run(&file, &out, &[]));
}

#[test]
fn archive_paths_do_not_escape() {
    let t = TempDir::new("escape");
    let file = common::write_campaign(t.path(), "c", SMALL);
    let dir = t.join("dir");
    ok(&campaign_run(&file, &dir, &[]));
    // A forged run id in summary.parquet.
    let mut table = common::summary_rows(&dir);
    if let geardyn::archive::Column::Str(ids) = &mut table.columns[0] {
        ids[0] = Some("r/../../../../x".into());
    }
    geardyn::archive::table::write_table(&dir.join("summary.parquet"), &table, &[], |_| true, &[])
        .unwrap();
    refused(
        &bounded(
            &args(&[
                "query",
                "peak-kv",
                dir.to_str().unwrap(),
                "--from-trajectories",
            ]),
            QUICK,
        ),
        "is not a run id",
    );
    // An output path that does not exist is named.
    let bad_out = t.join("no/such/dir/x.csv");
    refused(
        &bounded(
            &args(&[
                "query",
                "peak-kv",
                dir.join("runs/run_id=r00001").to_str().unwrap(),
                "--format",
                "csv",
                "--out",
                bad_out.to_str().unwrap(),
            ]),
            QUICK,
        ),
        bad_out.to_str().unwrap(),
    );
}

/// A copy of a run's trajectory with the `t` column rewritten by `f` (and `m1_kv` by `g`).
fn doctored(
    src: &Path,
    dest: &Path,
    f: impl Fn(usize, f64) -> f64,
    g: impl Fn(usize, f64) -> Option<f64>,
    compression: parquet::basic::Compression,
) {
    use arrow::array::{Array, AsArray, Float64Array};
    use std::sync::Arc;
    let file = std::fs::File::open(src).unwrap();
    let builder =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let file_kv = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned();
    let reader = builder.build().unwrap();
    std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
    let mut writer = None;
    let mut row = 0;
    for batch in reader {
        let b = batch.unwrap();
        let schema = b.schema();
        let mut cols: Vec<Arc<dyn Array>> = b.columns().to_vec();
        let n = b.num_rows();
        let t = cols[0].as_primitive::<arrow::datatypes::Float64Type>();
        cols[0] = Arc::new(Float64Array::from_iter_values(
            (0..n).map(|i| f(row + i, t.value(i))),
        ));
        let k = schema.index_of("m1_kv").unwrap();
        let kv = cols[k].as_primitive::<arrow::datatypes::Float64Type>();
        cols[k] = Arc::new(Float64Array::from(
            (0..n).map(|i| g(row + i, kv.value(i))).collect::<Vec<_>>(),
        ));
        let fields: Vec<arrow::datatypes::Field> = schema
            .fields()
            .iter()
            .map(|f| f.as_ref().clone().with_nullable(true))
            .collect();
        let schema = Arc::new(arrow::datatypes::Schema::new_with_metadata(
            fields,
            schema.metadata().clone(),
        ));
        let w = writer.get_or_insert_with(|| {
            let props = parquet::file::properties::WriterProperties::builder()
                .set_compression(compression)
                .set_key_value_metadata(file_kv.clone())
                .build();
            parquet::arrow::ArrowWriter::try_new(
                std::fs::File::create(dest).unwrap(),
                schema.clone(),
                Some(props),
            )
            .unwrap()
        });
        w.write(&arrow::record_batch::RecordBatch::try_new(schema, cols).unwrap())
            .unwrap();
        row += n;
    }
    writer.unwrap().close().unwrap();
}

#[test]
fn spectra_of_bad_files_end_with_clear_errors() {
    use parquet::basic::Compression;
    let t = TempDir::new("spectra");
    let run = t.join("run");
    ok(&bounded(
        &run_args(&run, &["--formats", "parquet"]),
        Duration::from_secs(60),
    ));
    let src = run.join("trajectory.parquet");
    let same = |_: usize, v: f64| Some(v);
    type Case<'a> = (
        &'a str,
        Box<dyn Fn(usize, f64) -> f64>,
        Box<dyn Fn(usize, f64) -> Option<f64>>,
        &'a str,
    );
    let cases: Vec<Case> = vec![
        (
            "constant",
            Box::new(|_, _| 0.25),
            Box::new(same),
            "does not increase",
        ),
        (
            "nan-t",
            Box::new(|i, t| if i == 7 { f64::NAN } else { t }),
            Box::new(same),
            "holds NaN at row 7",
        ),
        (
            // A time column that is not the run's: every harmonic was read at 0 Hz.
            "tiny",
            Box::new(|_, t| t * 1e-3),
            Box::new(same),
            "is not a whole number of the run's grid steps",
        ),
        (
            "nan-kv",
            Box::new(|_, t| t),
            Box::new(|i, v| Some(if i == 3 { f64::NAN } else { v })),
            "`m1_kv` holds NaN at row 3",
        ),
        (
            "null-kv",
            Box::new(|_, t| t),
            Box::new(|i, v| (i != 5).then_some(v)),
            "`m1_kv` has a null at row 5",
        ),
    ];
    for (name, f, g, what) in cases {
        let dest = t.join(name).join("trajectory.parquet");
        doctored(&src, &dest, f, g, Compression::UNCOMPRESSED);
        let out = bounded(
            &args(&[
                "query",
                "spectrum",
                dest.to_str().unwrap(),
                "--signal",
                "m1_kv",
            ]),
            QUICK,
        );
        if what == "strongest other peaks" {
            assert!(ok(&out).contains(what));
        } else {
            refused(&out, what);
        }
        let plot = bounded(
            &args(&[
                "plot",
                "spectrum",
                dest.to_str().unwrap(),
                "--signal",
                "m1_kv",
                "--out",
                t.join(format!("{name}.png")).to_str().unwrap(),
            ]),
            QUICK,
        );
        assert_ne!(plot.status.code(), Some(101), "{name}: panicked");
    }
    // Every compression pyarrow and DuckDB write reads back.
    for c in [
        Compression::SNAPPY,
        Compression::LZ4_RAW,
        Compression::GZIP(Default::default()),
    ] {
        let dest = t
            .join(format!("{c:?}").replace(['(', ')', ' '], ""))
            .join("trajectory.parquet");
        doctored(&src, &dest, |_, t| t, same, c);
        ok(&bounded(
            &args(&["query", "spectrum", dest.to_str().unwrap()]),
            QUICK,
        ));
    }
    refused(
        &bounded(
            &args(&[
                "query",
                "spectrum",
                src.to_str().unwrap(),
                "--harmonics",
                "1000000000",
            ]),
            QUICK,
        ),
        "at most",
    );
}

#[test]
fn contour_levels_are_bounded() {
    let t = TempDir::new("levels");
    let file = common::write_campaign(t.path(), "c", SMALL);
    let dir = t.join("dir");
    ok(&campaign_run(&file, &dir, &[]));
    let out = bounded(
        &args(&[
            "plot",
            "contour",
            dir.to_str().unwrap(),
            "--x",
            "rho1",
            "--y",
            "rho2",
            "--z",
            "m1_peak_kv",
            "--levels",
            "1000000000",
            "--out",
            t.join("c.png").to_str().unwrap(),
        ]),
        QUICK,
    );
    refused(&out, "--levels must be in 1..=100");
}

/// Whether this process may mount a tmpfs (root in a sandbox that allows it).
fn small_disk(dir: &Path, size: &str) -> bool {
    std::fs::create_dir_all(dir).unwrap();
    Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(dir)
        .output()
        .is_ok_and(|o| o.status.success())
}

struct Unmount(PathBuf);

impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).output();
    }
}

#[test]
fn a_full_disk_is_a_fault_not_a_result() {
    let t = TempDir::new("diskfull");
    let disk = t.join("disk");
    if !small_disk(&disk, "2m") {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    }
    let _unmount = Unmount(disk.clone());
    // A run: a clear error, within bounds, and nothing left behind on the full disk.
    let out = bounded(
        &run_args(&disk.join("o"), &["--set", "solver.record_cycles=100"]),
        Duration::from_secs(120),
    );
    let err = refused(&out, "No space left on device");
    assert!(!disk.join("o").exists(), "{err}");
    let left: Vec<_> = std::fs::read_dir(&disk)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| !n.to_string_lossy().ends_with(".lock"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // A campaign: stops with the fault; the hit runs stay "not done", and a resume with room
    // finishes them.
    let file = common::write_campaign(
        t.path(),
        "c",
        &SMALL.replace(
            "formats = [\"parquet\"]",
            "formats = [\"parquet\", \"mcap\", \"rrd\"]",
        ),
    );
    let dir = disk.join("camp");
    let out = campaign_run(&file, &dir, &[]);
    refused(&out, "No space left on device");
    let st = String::from_utf8_lossy(
        &bounded(&args(&["campaign", "status", dir.to_str().unwrap()]), QUICK).stdout,
    )
    .into_owned();
    assert!(st.contains("failed    0"), "a full disk fails no run: {st}");
    let _ = Command::new("mount")
        .args(["-o", "remount,size=64m"])
        .arg(&disk)
        .output();
    ok(&campaign_run(&file, &dir, &[]));
    let st = ok(&bounded(
        &args(&["campaign", "status", dir.to_str().unwrap()]),
        QUICK,
    ));
    assert!(st.contains("done      4"), "{st}");
}

mod properties {
    //! Random mutations of valid inputs: every outcome is a clear refusal or a complete run,
    //! never a panic or a hang.
    use super::*;
    use proptest::prelude::*;

    /// Paths of the calibrated scenario worth mutating.
    const PATHS: [&str; 16] = [
        "operating.input_torque_Nm",
        "operating.input_speed_rpm",
        "operating.input_gear",
        "gears.g2.mass_kg",
        "gears.g3.teeth",
        "gears.g4.base_radius_m",
        "gears.g1.rotation",
        "gears.g5.support.ky_N_m",
        "shafts.s23.kt_Nm_rad",
        "shafts.s45.gears",
        "meshes.m1.contact_ratio",
        "meshes.m2.k_double_N_m",
        "meshes.m3.driver",
        "meshes.m4.modification.xi",
        "meshes.*.half_backlash_m",
        "solver.steps_per_mesh_period",
    ];

    const VALUES: [&str; 16] = [
        "0",
        "-1",
        "1e300",
        "nan",
        "inf",
        "-inf",
        "1e-300",
        "3",
        "0.5",
        "1.5",
        "\"g9\"",
        "\"g1\"",
        "[\"g4\",\"g4\"]",
        "true",
        "\"\"",
        "9999999999999",
    ];

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"))), ..ProptestConfig::default() })]

        #[test]
        fn mutated_scenarios_are_refused_or_run(p in 0..PATHS.len(), v in 0..VALUES.len(), q in 0..PATHS.len(), w in 0..VALUES.len()) {
            let t = TempDir::new("prop");
            // At most 10^7 steps (about 7 s of one core): a mutation that asks for more work (0.5
            // rpm with a stiff mesh needs 1.3e8 steps, 95 s) is refused by the work limit, as a
            // user's would be without --yes, instead of running past the 60 s bound.
            let mut a = run_args(&t.join("o"), &["--formats", "parquet", "--set", "solver.discard_cycles=2", "--set", "solver.record_cycles=1", "--limit-steps", "10000000"]);
            for (path, value) in [(PATHS[p], VALUES[v]), (PATHS[q], VALUES[w])] {
                a.push("--set".into());
                a.push(format!("{path}={value}").into());
            }
            let out = bounded(&a, Duration::from_secs(60));
            let err = String::from_utf8_lossy(&out.stderr);
            prop_assert!(!err.contains("panicked"), "{err}");
            prop_assert_ne!(out.status.code(), Some(101));
            if out.status.success() {
                let summary = geardyn::archive::read_run_summary(&t.join("o")).unwrap();
                // Every run that ends gets a response class (here undetermined: 1 cycle).
                let response = summary.and_then(|s| s.metrics?.response);
                prop_assert!(response.is_some(), "no response class");
            } else {
                prop_assert!(err.starts_with("error: "), "{err}");
            }
        }

        /// Geometry of the spur pair (potential-energy stiffness, per-pair contact): every
        /// mutation is refused with a message or gives modes.
        #[test]
        fn mutated_geometry_is_refused_or_runs(
            field in proptest::sample::select(vec![
                "gears.g1.teeth", "gears.g2.teeth", "gears.g1.profile_shift", "gears.g2.profile_shift",
                "gears.g1.addendum_coeff", "gears.g2.dedendum_coeff", "gears.g1.rack_tip_radius_coeff",
                "gears.g1.pressure_angle_deg", "gears.g1.bore_radius_m", "meshes.m1.center_distance_m",
            ]),
            value in proptest::sample::select(vec![
                "0", "1", "5", "12", "17", "300", "-0.5", "0.3", "0.9", "1.6", "0.01", "0.12", "44.9",
                "1e-5", "0.04", "nan", "-inf",
            ]),
        ) {
            let sp = common::example_path("spur_pair").display().to_string();
            let set = format!("{field}={value}");
            let out = bounded(&args(&["modes", &sp, "--set", &set]), Duration::from_secs(60));
            let err = String::from_utf8_lossy(&out.stderr);
            prop_assert!(!err.contains("panicked"), "{err}");
            prop_assert!(out.status.success() || err.starts_with("error: "), "{set}: {err}");
        }

        #[test]
        fn mutated_campaigns_are_refused_or_run(name in "[a-z_./ *-]{0,12}", steps in 0u32..5, value in -2.0f64..30.0, key in 0..PATHS.len()) {
            let text = format!(
                "[campaign]\nname = {name:?}\nbase = \"calibrated.toml\"\n[set]\n\"solver.discard_cycles\" = 2\n\"solver.record_cycles\" = 1\n\
                 [[axis]]\nname = \"a\"\nkeys = [\"{}\"]\nfrom = {value}\nto = 2.0\nsteps = {steps}\n[output]\nformats = []\n",
                PATHS[key]
            );
            let t = TempDir::new("prop-c");
            let file = common::write_campaign(t.path(), "c", &text);
            let out = campaign_run(&file, &t.join("o"), &[]);
            let err = String::from_utf8_lossy(&out.stderr);
            prop_assert!(!err.contains("panicked"), "{err}");
            prop_assert!(matches!(out.status.code(), Some(0) | Some(1) | Some(2)), "{err}");
        }
    }
}

/// Messages never cost a run: with stderr full (`2>/dev/full`) a campaign and a sweep still
/// finish every run and exit 0, and `sweep -q` writes nothing to stderr.
#[test]
fn a_full_stderr_costs_no_run() {
    let t = TempDir::new("stderr-full");
    let file = common::write_campaign(t.path(), "c", SMALL);
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let dir = t.join("camp");
    let status = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args([
            "campaign",
            "run",
            file.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .current_dir(common::repo())
        .stdout(Stdio::null())
        .stderr(full())
        .status()
        .unwrap();
    assert!(status.success(), "{status:?}");
    let st = common::ok(&common::geardyn(&[
        "campaign",
        "status",
        dir.to_str().unwrap(),
    ]));
    assert!(
        st.contains("missing   0") && st.contains("failed    0"),
        "{st}"
    );
    let out = common::geardyn(&[
        "sweep",
        "runs/examples/spur_pair.toml",
        "--speed",
        "1000:2000:500",
        "-q",
        "--out",
        t.join("sw").to_str().unwrap(),
    ]);
    common::ok(&out);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `--out` onto something that is no regular file writes into it, never replaces it: a device
/// stays a device (`/dev/null` takes the output, `/dev/full` refuses it with a clear error), a
/// symbolic link stays a link and its target gets the file; a folder is refused.
#[test]
fn outputs_write_into_devices_and_links_instead_of_replacing_them() {
    use std::os::unix::fs::FileTypeExt;
    let t = TempDir::new("out-targets");
    let (_, dir) = small_campaign_done(&t);
    let d = dir.to_str().unwrap();
    let query =
        |out: &str| common::geardyn(&["query", "peak-kv", d, "--format", "csv", "--out", out]);
    ok(&query("/dev/null"));
    refused(&query("/dev/full"), "No space left on device");
    for dev in ["/dev/null", "/dev/full"] {
        let ty = std::fs::symlink_metadata(dev).unwrap().file_type();
        assert!(ty.is_char_device(), "{dev} is still a device");
    }
    let target = t.join("target.csv");
    std::fs::write(&target, "old").unwrap();
    let link = t.join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    ok(&query(link.to_str().unwrap()));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("run_id,")
    );
    refused(&query(t.path().to_str().unwrap()), "is a folder");
    let png = t.join("plot.png");
    std::fs::write(t.join("real.png"), "old").unwrap();
    std::os::unix::fs::symlink(t.join("real.png"), &png).unwrap();
    ok(&common::geardyn(&[
        "plot",
        "contour",
        d,
        "--x",
        "rho1",
        "--y",
        "rho2",
        "--z",
        "m1_peak_kv",
        "--out",
        png.to_str().unwrap(),
    ]));
    assert!(
        std::fs::symlink_metadata(&png)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(common::png_size(&t.join("real.png")).0, 1200);
}

/// Issue 19, class 10: a case variant of a reserved column name is refused as an axis name
/// (DuckDB compares column names ignoring case), and `campaign merge` of a folder that is no
/// campaign makes nothing in it.
#[test]
fn reserved_names_in_any_case_and_a_merge_of_no_campaign() {
    let t = TempDir::new("case-names");
    for name in ["Status", "RUN_ID", "M1_PEAK_KV"] {
        let text = SMALL.replace("name = \"rho1\"", &format!("name = \"{name}\""));
        let file = common::write_campaign(t.path(), "c", &text);
        refused(
            &campaign_run(&file, &t.join("x"), &[]),
            "compared ignoring case",
        );
    }
    let empty = t.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    refused(
        &bounded(
            &args(&["campaign", "merge", empty.to_str().unwrap()]),
            QUICK,
        ),
        "not a campaign directory",
    );
    assert_eq!(
        std::fs::read_dir(&empty).unwrap().count(),
        0,
        "no lock file left"
    );
}

/// Class 5: `run --out` anywhere inside a campaign directory is refused, and the campaign's
/// runs stay as they were.
#[test]
fn a_run_is_never_written_into_a_campaign() {
    let t = TempDir::new("run-into-campaign");
    let (_, dir) = small_campaign_done(&t);
    let before = std::fs::read(dir.join("runs/run_id=r00001/summary.json")).unwrap();
    for target in [
        dir.join("runs/run_id=r00001"),
        dir.join("runs/junk"),
        dir.join("runs/../runs/x"),
        dir.join("elsewhere"),
    ] {
        let out = bounded(&run_args(&target, &["--formats", "none"]), QUICK);
        let err = refused(&out, "is inside the campaign directory");
        assert!(err.contains("--out"), "{err}");
    }
    assert_eq!(
        std::fs::read(dir.join("runs/run_id=r00001/summary.json")).unwrap(),
        before
    );
    assert!(!dir.join("runs/junk").exists() && !dir.join("elsewhere").exists());
}

/// Class 6: impossible gears are refused at the field to blame, naming the limit: pointed
/// teeth, rack undercut, a tip in the mating root, a rack rounding beyond P9's, centres that
/// are not the working centre distance apart, and a line of action of another pressure angle.
#[test]
fn impossible_gears_are_refused_naming_the_field_and_the_limit() {
    let sp = common::example_path("spur_pair").display().to_string();
    // The spur pair's centres, placed for a pair with other teeth (x = 0 keeps alpha_w).
    let centre_for = |z1: u32| {
        format!(
            "gears.g2.center_m=[{}, 0.0]",
            0.004 * (z1 + 40) as f64 / 2.0
        )
    };
    let loa_44_9 = format!(
        "meshes.m1.line_of_action_rad={}",
        -(90.0f64 - 20.0).to_radians()
    );
    let cases: Vec<(Vec<String>, &str, &str)> = vec![
        (
            vec![
                "gears.g1.teeth=12".into(),
                "gears.g1.profile_shift=0.9".into(),
                "gears.g2.profile_shift=-0.9".into(),
                centre_for(12),
            ],
            "gears.g1.profile_shift",
            "the tooth is pointed",
        ),
        (
            vec!["gears.g1.teeth=15".into(), centre_for(15)],
            "gears.g1.profile_shift",
            "below x_min",
        ),
        (
            vec!["gears.g2.dedendum_coeff=0.01".into()],
            "gears.g2.dedendum_coeff",
            "tip clearance",
        ),
        (
            vec!["gears.g1.rack_tip_radius_coeff=0.99".into()],
            "gears.g1.rack_tip_radius_coeff",
            "exceeds (hf* - ha*) / (1 - sin alpha) = 0.379951",
        ),
        (
            vec!["gears.g2.center_m=[0.0, 0.0]".into()],
            "gears.g2.center_m",
            "working centre distance of 0.120000000000 m",
        ),
        (
            vec!["gears.g2.center_m=[0.5, 0.0]".into()],
            "gears.g2.center_m",
            "0.500000000 m apart",
        ),
        (
            vec![
                "gears.g1.pressure_angle_deg=25".into(),
                "gears.g2.pressure_angle_deg=25".into(),
                loa_44_9,
            ],
            "meshes.m1.line_of_action_rad",
            "working pressure angle 25.000000000 deg",
        ),
    ];
    for (sets, field, limit) in cases {
        let mut a = args(&["modes", &sp]);
        for s in &sets {
            a.extend(args(&["--set", s]));
        }
        let err = refused(&bounded(&a, QUICK), limit);
        assert!(err.contains(field), "{sets:?} should blame {field}: {err}");
    }
    ok(&bounded(&args(&["modes", &sp]), QUICK));
}

/// Class 8: Dormand-Prince has a step budget. A train whose stiffest mode alone needs more
/// steps than the budget is refused before it runs, even with `--yes`; one that runs into the
/// budget stops there with time and place, in well under a second of work (it took over 120 s
/// per mesh cycle before).
#[test]
fn dormand_prince_has_a_step_budget() {
    let t = TempDir::new("dopri-budget");
    let stiff = |j: &str, extra: &[&str]| {
        let mut a = vec![
            "--set",
            "solver.integrator=\"dopri5\"",
            "--set",
            j,
            "--formats",
            "none",
        ];
        a.extend(extra);
        bounded(&run_args(&t.join("o"), &a), QUICK)
    };
    let err = refused(
        &stiff("gears.g1.polar_inertia_kgm2=1e-12", &["--yes"]),
        "too stiff for dopri5",
    );
    assert!(
        err.contains("2.4863e8 Hz") && err.contains("100 per grid step"),
        "{err}"
    );
    refused(
        &stiff("gears.g1.polar_inertia_kgm2=1e-9", &[]),
        "too stiff: by t = ",
    );
    // --limit-steps holds inside the run too: the estimate (6 steps per grid step) passes it,
    // the run (about 22 per grid step here) stops at it.
    refused(
        &stiff(
            "gears.g1.polar_inertia_kgm2=1e-6",
            &["--limit-steps", "40000"],
        ),
        "reached its limit of 40000 integration steps",
    );
    assert!(
        !t.join("o").exists(),
        "nothing is written by a run that stops"
    );
}

/// Class 10: a contour map names two different axes, and says at which value of a third it is
/// drawn; `bench --repeat` and `GEARDYN_FONT` are bounded before anything is allocated or read.
#[test]
fn maps_name_their_third_axis_and_sizes_are_bounded() {
    let t = TempDir::new("map-axes");
    let three = SMALL.replace(
        "[output]\nformats = [\"parquet\"]",
        "[[axis]]\nname = \"rho3\"\nkeys = [\"meshes.m2.modification.rho_um\"]\nvalues = [0.0, 3.0]\n[output]\nformats = []",
    );
    let file = common::write_campaign(t.path(), "c", &three);
    let dir = t.join("dir");
    ok(&campaign_run(&file, &dir, &[]));
    let png = t.join("map.png");
    let map = |extra: &[&str]| {
        let mut a = args(&[
            "plot",
            "contour",
            dir.to_str().unwrap(),
            "--z",
            "m1_peak_kv",
        ]);
        a.extend(args(extra));
        a.extend(args(&["--out", png.to_str().unwrap()]));
        bounded(&a, QUICK)
    };
    refused(
        &map(&["--x", "rho1", "--y", "rho1"]),
        "a map needs two different axes",
    );
    refused(
        &map(&["--x", "rho1", "--y", "rho2"]),
        "axis `rho3` has 2 values (0, 3): choose the map's with --at rho3=VALUE",
    );
    refused(
        &map(&["--x", "rho1", "--y", "rho2", "--at", "rho3=1"]),
        "no run there",
    );
    ok(&map(&["--x", "rho1", "--y", "rho2", "--at", "rho3=3"]));
    assert!(png.is_file());
    refused(
        &bounded(&args(&["bench", "--repeat", "4294967295"]), QUICK),
        "is not in 1..=1000",
    );
    let mut plot = Command::new(env!("CARGO_BIN_EXE_geardyn"));
    plot.args([
        "plot",
        "contour",
        dir.to_str().unwrap(),
        "--x",
        "rho1",
        "--y",
        "rho2",
    ])
    .args([
        "--z",
        "m1_peak_kv",
        "--at",
        "rho3=3",
        "--out",
        png.to_str().unwrap(),
    ])
    .env("GEARDYN_FONT", "/dev/zero");
    let out = plot.output().unwrap();
    refused(&out, "GEARDYN_FONT=/dev/zero: not a regular file");
}

/// Class 10: a start that loses the race for a new campaign directory (the winner holds its
/// lock and has written its definition, not yet its manifest) is told the directory is in use.
#[test]
fn a_lost_start_race_is_in_use() {
    use geardyn::archive::dirs::{DirLock, LockMode};
    let t = TempDir::new("start-race");
    let file = common::write_campaign(t.path(), "c", SMALL);
    let dir = t.join("dir");
    std::fs::create_dir_all(dir.join("runs")).unwrap();
    std::fs::create_dir_all(dir.join(".locks")).unwrap();
    std::fs::copy(&file, dir.join("campaign.toml")).unwrap();
    let winner = DirLock::acquire(
        &dir.join(".geardyn.lock"),
        LockMode::Exclusive,
        "the winner",
    )
    .unwrap();
    refused(
        &campaign_run(&file, &dir, &[]),
        "in use by another geardyn process",
    );
    drop(winner);
    // A folder of someone else's files gets no lock file.
    let foreign = t.join("mine");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "keep").unwrap();
    refused(&campaign_run(&file, &foreign, &[]), "holds no campaign");
    assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 1);
}

/// Class 10: late or missing validation, wrong blame, links and a full stdout.
#[test]
fn late_checks_come_first_and_blame_the_right_field() {
    let t = TempDir::new("late-checks");
    let sp = common::example_path("spur_pair").display().to_string();
    let quick = |a: &[&str]| bounded(&args(a), QUICK);
    let err = refused(
        &quick(&["modes", &sp, "--set", "solver.record_cycles=4000000000"]),
        "exceeds",
    );
    assert!(
        err.contains("solver.record_cycles"),
        "blames record_cycles: {err}"
    );
    refused(
        &quick(&[
            "modes",
            &sp,
            "--set",
            "meshes.m1.stiffness.model=\"table\"",
            "--set",
            "meshes.m1.stiffness.sigma=[-inf, inf]",
            "--set",
            "meshes.m1.stiffness.k_N_m=[1e8, 1e8]",
        ]),
        "positions must be finite",
    );
    refused(
        &quick(&[
            "sweep",
            &sp,
            "--speed",
            "1000:2000:500",
            "--set",
            "operating.input_speed_rpm=5",
            "--out",
            t.join("s").to_str().unwrap(),
        ]),
        "--set operating.input_speed_rpm: the sweep sets the speed",
    );
    assert!(!t.join("s").exists());
    refused(
        &quick(&["ste", &sp, "--relief-sweep", "0:1e9:0.0001"]),
        "--relief-sweep: relief sweep has",
    );
    let chain = format!(
        "[campaign]\nname = \"c\"\nbase = {:?}\ncontinued_discard_cycles = 4000000000\n\
         [[axis]]\nname = \"rpm\"\nkeys = [\"operating.input_speed_rpm\"]\nvalues = [1000.0, 2000.0]\ncontinuation = \"up\"\n",
        sp
    );
    let file = t.join("chain.toml");
    std::fs::write(&file, chain).unwrap();
    refused(
        &campaign_run(&file, &t.join("c"), &[]),
        "campaign.continued_discard_cycles",
    );
    // A campaign's own folders are never written through a link.
    let small = common::write_campaign(t.path(), "small", SMALL);
    let dir = t.join("dir");
    ok(&campaign_run(&small, &dir, &[]));
    let elsewhere = t.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::rename(dir.join(".locks"), t.join("old-locks")).unwrap();
    std::os::unix::fs::symlink(&elsewhere, dir.join(".locks")).unwrap();
    refused(&campaign_run(&small, &dir, &[]), "is a symbolic link");
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    // A report that cannot be written costs a complete run nothing.
    let out = t.join("run");
    let status = Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(run_args(&out, &["--formats", "none"]))
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert!(String::from_utf8_lossy(&status.stderr).contains("the run is complete in"));
    assert!(geardyn::archive::read_run_summary(&out).unwrap().is_some());
}

/// Class 10: a run records the CRC-32 of every file it writes, and a reader refuses a damaged
/// one by name (one flipped byte read as garbage before).
#[test]
fn a_damaged_trajectory_is_refused_by_its_checksum() {
    let t = TempDir::new("crc");
    let run = t.join("run");
    ok(&bounded(
        &run_args(&run, &["--formats", "parquet"]),
        Duration::from_secs(60),
    ));
    ok(&bounded(
        &args(&["query", "spectrum", run.to_str().unwrap()]),
        QUICK,
    ));
    let path = run.join("trajectory.parquet");
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xff;
    std::fs::write(&path, bytes).unwrap();
    refused(
        &bounded(&args(&["query", "spectrum", run.to_str().unwrap()]), QUICK),
        "damaged: its CRC-32 is",
    );
}

/// Class 10: a damaged or missing manifest.json does not wedge an intact campaign: status and
/// run say how to rebuild it, and merge rebuilds it from campaign.toml, base.toml and the runs.
#[test]
fn merge_rebuilds_a_lost_manifest() {
    let t = TempDir::new("manifest");
    let (file, dir) = small_campaign_done(&t);
    let before = summary_text(&dir);
    let manifest = dir.join("manifest.json");
    for damage in ["{garbage", ""] {
        if damage.is_empty() {
            std::fs::remove_file(&manifest).unwrap();
        } else {
            std::fs::write(&manifest, damage).unwrap();
        }
        let hint = if damage.is_empty() {
            refused(
                &campaign_run(&file, &dir, &[]),
                "campaign merge` rebuilds it",
            )
        } else {
            refused(
                &bounded(&args(&["campaign", "status", dir.to_str().unwrap()]), QUICK),
                "campaign merge` rebuilds it",
            )
        };
        assert!(hint.contains("manifest"), "{hint}");
        let merged = bounded(&args(&["campaign", "merge", dir.to_str().unwrap()]), QUICK);
        ok(&merged);
        assert!(String::from_utf8_lossy(&merged.stderr).contains("manifest.json was rebuilt"));
        assert_eq!(summary_text(&dir), before);
        ok(&campaign_run(&file, &dir, &[]));
    }
}

/// `f` applied to summary.parquet's one batch, written back in place (metadata kept).
fn forge_summary(
    dir: &Path,
    f: impl Fn(arrow::record_batch::RecordBatch) -> arrow::record_batch::RecordBatch,
) {
    let path = dir.join("summary.parquet");
    let file = std::fs::File::open(&path).unwrap();
    let builder =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let batches: Vec<_> = builder.build().unwrap().map(|b| b.unwrap()).collect();
    let batch = arrow::compute::concat_batches(&batches[0].schema(), &batches).unwrap();
    let forged = f(batch);
    let mut w = parquet::arrow::ArrowWriter::try_new(
        std::fs::File::create(&path).unwrap(),
        forged.schema(),
        None,
    )
    .unwrap();
    w.write(&forged).unwrap();
    w.close().unwrap();
}

/// Class 10: a forged summary table is refused, not coerced (text read as empty, NaN skipped
/// by the optimum, a row listed twice), and a query over two campaigns says whose run the
/// optimum is.
#[test]
fn forged_summary_tables_are_refused_and_optima_name_their_campaign() {
    use arrow::record_batch::RecordBatch;
    use std::sync::Arc;
    let t = TempDir::new("forged-summary");
    let (_, dir) = small_campaign_done(&t);
    let query = |dirs: &[&Path]| {
        let mut a = args(&["query", "peak-kv"]);
        a.extend(dirs.iter().map(|d| d.as_os_str().to_owned()));
        bounded(&a, QUICK)
    };
    let other = t.join("other");
    let text = SMALL
        .replace("name = \"small\"", "name = \"other\"")
        .replace("[0.0, 6.0]\n[output]", "[0.0, 8.0]\n[output]");
    let file = common::write_campaign(t.path(), "o", &text);
    ok(&campaign_run(&file, &other, &[]));
    let both = ok(&query(&[&dir, &other]));
    assert!(
        both.contains("optimum stage 1: run r0000") && both.contains(" of "),
        "{both}"
    );
    let pristine = std::fs::read(dir.join("summary.parquet")).unwrap();
    type Forgery = Box<dyn Fn(RecordBatch) -> RecordBatch>;
    let forgeries: Vec<(&str, Forgery)> = vec![
        (
            "is listed twice",
            Box::new(|b: RecordBatch| {
                arrow::compute::concat_batches(&b.schema(), &[b.clone(), b]).unwrap()
            }),
        ),
        (
            "is missing or not a number",
            Box::new(|b: RecordBatch| {
                let k = b.schema().index_of("m1_peak_kv").unwrap();
                let mut cols = b.columns().to_vec();
                cols[k] =
                    arrow::compute::cast(&cols[k], &arrow::datatypes::DataType::Utf8).unwrap();
                let mut fields: Vec<arrow::datatypes::Field> = b
                    .schema()
                    .fields()
                    .iter()
                    .map(|f| f.as_ref().clone())
                    .collect();
                fields[k] = arrow::datatypes::Field::new(
                    "m1_peak_kv",
                    arrow::datatypes::DataType::Utf8,
                    true,
                );
                RecordBatch::try_new(Arc::new(arrow::datatypes::Schema::new(fields)), cols).unwrap()
            }),
        ),
        (
            "of an ok run is",
            Box::new(|b: RecordBatch| {
                let k = b.schema().index_of("m1_peak_kv").unwrap();
                let mut cols = b.columns().to_vec();
                cols[k] = Arc::new(arrow::array::Float64Array::from(vec![
                    f64::NAN;
                    b.num_rows()
                ]));
                RecordBatch::try_new(b.schema(), cols).unwrap()
            }),
        ),
    ];
    for (why, f) in forgeries {
        std::fs::write(dir.join("summary.parquet"), &pristine).unwrap();
        forge_summary(&dir, f);
        refused(&query(&[&dir]), why);
    }
}
