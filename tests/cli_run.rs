//! `geardyn run` end to end: files, columns, units, row count, summary.

use crate::common;

use common::{TempDir, geardyn};
use parquet::file::reader::{FileReader, SerializedFileReader};

#[test]
fn run_writes_trajectory_and_summary() {
    let tmp = TempDir::new("run");
    let out = tmp.join("out");
    common::ok(&geardyn(&[
        "run".as_ref(),
        common::scenario_path("reference").as_os_str(),
        "--set".as_ref(),
        "meshes.*.modification.rho_um=9".as_ref(),
        "--every".as_ref(),
        "2".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]));

    let file = std::fs::File::open(out.join("trajectory.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let meta = reader.metadata().file_metadata();
    assert_eq!(
        meta.num_rows(),
        108 * 100 / 2,
        "108 cycles x 100 steps, every 2nd"
    );
    let kv = meta.key_value_metadata().unwrap();
    let toml = kv
        .iter()
        .find(|k| k.key == "geardyn.scenario_toml")
        .and_then(|k| k.value.clone())
        .unwrap();
    assert!(toml.contains("rho_um = 9"), "resolved scenario stored");

    let schema =
        parquet::arrow::parquet_to_arrow_schema(meta.schema_descr(), meta.key_value_metadata())
            .unwrap();
    // t, 8 channels per gear, 7 per mesh (lambda k g force kv contact pairs), and each of
    // the four branch meshes' load-sharing coefficient.
    assert_eq!(schema.fields().len(), 1 + 6 * 8 + 4 * 7 + 4);
    let unit = |name: &str| {
        schema
            .field_with_name(name)
            .unwrap()
            .metadata()
            .get("unit")
            .cloned()
            .unwrap()
    };
    assert_eq!(unit("t"), "s");
    assert_eq!(unit("g3_theta"), "rad");
    assert_eq!(unit("g6_vy"), "m/s");
    assert_eq!(unit("m4_force"), "N");
    assert_eq!(unit("m1_k"), "N/m");
    assert_eq!(
        schema.field_with_name("m2_contact").unwrap().data_type(),
        &arrow::datatypes::DataType::Int8
    );

    let summary = geardyn::archive::read_run_summary(&out).unwrap().unwrap();
    assert_eq!(summary.status, geardyn::archive::RunStatus::Ok);
    assert_eq!(summary.output.as_ref().unwrap().rows_written, 5400);
    let stored = summary.scenario.as_ref().unwrap().toml.as_ref().unwrap();
    assert!(
        stored.contains("rho_um = 9"),
        "a standalone run stores its scenario"
    );
    let facts = summary.facts.as_ref().unwrap();
    assert_eq!(facts.meshes[2].stage, 2);
    assert!((facts.meshes[0].mesh_hz - 2475.0).abs() < 1e-9, "{facts:?}");
    let model = common::model("reference", &common::s(&["meshes.*.modification.rho_um=9"]));
    let metrics = common::simulate(&model);
    for (got, m) in summary
        .metrics
        .as_ref()
        .unwrap()
        .meshes
        .iter()
        .zip(&metrics.meshes)
    {
        assert_eq!(
            got.peak_kv, m.peak_kv,
            "deterministic, and read back bit-exact"
        );
    }
    // No temporary files remain.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left {name}");
    }
}

#[test]
fn divergence_is_reported_with_time_and_place() {
    // A deflection bound below the static deflection (tens of um) stops the run at its first
    // steps: a divergence as the solver reports it (the grid itself is always stable).
    let tmp = TempDir::new("diverge");
    let out = tmp.join("out");
    let st = geardyn(&[
        "run".as_ref(),
        common::scenario_path("reference").as_os_str(),
        "--set".as_ref(),
        "solver.max_deflection_m=1e-9".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let err = common::refused(&st, "diverged at t =");
    assert!(err.contains("exceeds solver.max_deflection_m"), "{err}");
    assert!(!out.exists(), "a failed run leaves no folder behind");
    let left: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert!(
        left.iter().all(|e| e
            .as_ref()
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".lock")),
        "{left:?}"
    );
}

#[test]
fn modes_json_lists_every_dof() {
    let st = common::ok(&geardyn(&[
        "modes",
        common::scenario_path("reference").to_str().unwrap(),
        "--json",
    ]));
    let v: serde_json::Value = serde_json::from_str(&st).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 24);
    assert!((v[1]["frequency_hz"].as_f64().unwrap() - 491.32).abs() < 0.01);
}

#[test]
fn ids_with_underscores_keep_their_owners() {
    // `m1_ring` is a gear whose id starts like a mesh's; `sun_gear` holds a `_`: every sink
    // files a channel under its owner from the typed layout, never by splitting the name.
    let tmp = TempDir::new("underscore");
    let file = tmp.join("u.toml");
    std::fs::write(&file, common::trains::underscore_ids()).unwrap();
    let out = tmp.join("out");
    common::ok(&geardyn(&[
        "run".as_ref(),
        file.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]));
    let compiled = common::compiled_from_str(&common::trains::underscore_ids(), &[]);
    let layout = geardyn::sample::ChannelLayout::of(&compiled.model);
    let layout = layout.channels();
    let owner_of = |name: &str| {
        layout
            .iter()
            .find(|c| c.name == name)
            .unwrap()
            .owner
            .clone()
    };
    assert_eq!(owner_of("m1_ring_theta"), "m1_ring");
    assert_eq!(owner_of("sun_gear_omega"), "sun_gear");
    assert_eq!(owner_of("mesh_a_kv"), "mesh_a");
    let file = std::fs::File::open(out.join("trajectory.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert!(
        names.contains(&"m1_ring_vx".to_string()) && names.contains(&"mesh_a_contact".to_string()),
        "{names:?}"
    );
}

/// Every `--help` states each default once (a default in words and clap's own read twice).
#[test]
fn help_states_each_default_once() {
    let commands: [&[&str]; 19] = [
        &["run"],
        &["modes"],
        &["bench"],
        &["ste"],
        &["sweep"],
        &["view"],
        &["campaign", "run"],
        &["campaign", "status"],
        &["campaign", "merge"],
        &["campaign", "slurm"],
        &["campaign", "scenario"],
        &["query", "peak-kv"],
        &["query", "spectrum"],
        &["query", "responses"],
        &["plot", "series"],
        &["plot", "contour"],
        &["plot", "spectrum"],
        &["plot", "sweep"],
        &["plot", "bifurcation"],
    ];
    for c in commands {
        let mut a = c.to_vec();
        a.push("--help");
        let help = common::ok(&geardyn(&a));
        for line in help.lines() {
            assert!(
                line.matches("[default").count() <= 1,
                "geardyn {c:?}: {line}"
            );
        }
    }
}

/// `command` run on a pseudo-terminal (util-linux `script`), its terminal output with the
/// escape sequences removed, split into the lines a terminal shows (at `\r` and `\n`). None
/// where `script` is missing.
fn on_a_terminal(command: &str, env: &[(&str, &str)]) -> Option<Vec<String>> {
    let mut c = std::process::Command::new("script");
    c.args(["-qec", command, "/dev/null"])
        .stdin(std::process::Stdio::null())
        .current_dir(common::repo());
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().ok()?;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    // CSI sequences: ESC [ parameters, then a final letter.
    let mut plain = String::new();
    let mut chars = text.chars();
    while let Some(ch) = chars.next() {
        if ch == '\u{1b}' {
            for c in chars.by_ref() {
                if c.is_ascii_alphabetic() {
                    break;
                }
            }
        } else {
            plain.push(ch);
        }
    }
    Some(
        plain
            .split(['\r', '\n'])
            .map(|l| l.trim_end().to_string())
            .filter(|l| !l.is_empty())
            .collect(),
    )
}

/// On a terminal a single run shows its progress (here from its start, the 1 s wait
/// overridden), and a campaign its bar, every line within 80 columns and without an empty
/// field; off a terminal neither shows a bar.
#[test]
fn progress_shows_on_a_terminal_within_80_columns() {
    use geardyn::progress::{BAR_COLUMNS, RUN_BAR_AFTER_ENV};
    let t = common::TempDir::new("cli-progress");
    let bin = env!("CARGO_BIN_EXE_geardyn");
    let run = format!(
        "{bin} run runs/dong2016/reference.toml --formats none --out {}",
        t.join("run").display()
    );
    let Some(lines) = on_a_terminal(&run, &[(RUN_BAR_AFTER_ENV, "0")]) else {
        eprintln!("skipped: no `script` command for a pseudo-terminal");
        return;
    };
    let bars: Vec<&String> = lines.iter().filter(|l| l.contains("% ETA")).collect();
    assert!(bars.len() > 3, "no run progress on a terminal: {lines:?}");
    assert!(
        bars.iter().any(|l| l.starts_with("dong2016_reference [")),
        "{bars:?}"
    );
    let campaign = format!(
        "{bin} campaign run runs/dong2016/smoke.toml --formats none --out {}",
        t.join("c").display()
    );
    let lines = on_a_terminal(&campaign, &[]).unwrap();
    let bar: Vec<&String> = lines.iter().filter(|l| l.contains(" failed")).collect();
    assert!(!bar.is_empty(), "no campaign bar: {lines:?}");
    for l in lines.iter().filter(|l| l.contains('[')) {
        assert!(
            l.chars().count() <= BAR_COLUMNS,
            "{} columns: {l}",
            l.chars().count()
        );
        assert!(!l.contains(", ,") && !l.contains(" , "), "empty field: {l}");
    }
    // Off a terminal: no bar (the report and the plain campaign lines only).
    let o = common::geardyn(&[
        "run",
        "runs/dong2016/reference.toml",
        "--formats",
        "none",
        "--out",
        t.join("plain").to_str().unwrap(),
    ]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("% ETA"));
}
