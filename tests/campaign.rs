//! Campaigns: matrix expansion, stable ids, failures recorded, kill -9 and resume, refusal of a
//! changed definition.

use crate::common;

use common::{TempDir, dong_dir, geardyn};
use geardyn::archive::AxisValue;
use geardyn::campaign::Campaign;
use std::path::{Path, PathBuf};

fn campaign(text: &str) -> Campaign {
    Campaign::from_str(text, "test-campaign.toml", &dong_dir()).unwrap_or_else(|e| panic!("{e}"))
}

/// A temporary folder with the campaign file written in it; the campaign's output goes to
/// `out` inside (absent until run).
struct Setup {
    tmp: TempDir,
    file: PathBuf,
    out: PathBuf,
}

fn setup(name: &str, text: &str) -> Setup {
    let tmp = TempDir::new(name);
    let file = common::write_campaign(tmp.path(), "c", text);
    let out = tmp.join("out");
    Setup { tmp, file, out }
}

const HEAD: &str = "[campaign]\nname = \"t\"\nbase = \"calibrated.toml\"\n";

#[test]
fn grid_expansion_with_tied_keys_and_stable_ids() {
    let text = format!(
        "{HEAD}[[axis]]\nname = \"a\"\nkeys = [\"meshes.m1.modification.rho_um\", \"meshes.m2.modification.rho_um\"]\nvalues = [0, 5]\n\
         [[axis]]\nname = \"b\"\nkeys = [\"meshes.m3.phase\"]\nfrom = 0.0\nto = 0.5\nsteps = 3\n"
    );
    let c = campaign(&text);
    assert_eq!(c.points.len(), 6);
    let ids: Vec<&str> = c.points.iter().map(|p| p.id.as_str()).collect();
    assert_eq!(
        ids,
        ["r00000", "r00001", "r00002", "r00003", "r00004", "r00005"]
    );
    // First axis slowest.
    assert_eq!(
        c.points[4].values,
        vec![AxisValue::Int(5), AxisValue::Float(0.25)]
    );
    // Tied keys: one axis value sets both meshes.
    let o: Vec<String> = c
        .overrides(&c.points[4])
        .iter()
        .map(|o| o.to_string())
        .collect();
    assert_eq!(
        o,
        [
            "meshes.m1.modification.rho_um=5",
            "meshes.m2.modification.rho_um=5",
            "meshes.m3.phase=0.25"
        ]
    );
    // Same definition, same ids and fingerprint.
    let again = campaign(&text);
    assert_eq!(again.fingerprint, c.fingerprint);
    assert!(
        again
            .points
            .iter()
            .zip(&c.points)
            .all(|(a, b)| a.id == b.id && a.values == b.values)
    );
}

#[test]
fn zip_and_log_spacing() {
    let text = format!(
        "{HEAD}combine = \"zip\"\n[[axis]]\nname = \"speed\"\nkeys = [\"operating.input_speed_rpm\"]\nfrom = 100.0\nto = 10000.0\nsteps = 3\nspacing = \"log\"\n\
         [[axis]]\nname = \"torque\"\nkeys = [\"operating.input_torque_Nm\"]\nvalues = [100.0, 200.0, 300.0]\n"
    );
    let c = campaign(&text);
    assert_eq!(c.points.len(), 3);
    let speeds: Vec<f64> = c
        .points
        .iter()
        .map(|p| {
            if let AxisValue::Float(f) = p.values[0] {
                f
            } else {
                panic!()
            }
        })
        .collect();
    assert!(
        (speeds[0] - 100.0).abs() < 1e-12
            && (speeds[1] - 1000.0).abs() < 1e-9
            && speeds[2] == 10000.0,
        "{speeds:?}"
    );
    assert_eq!(c.points[2].values[1], AxisValue::Float(300.0));
    let lin = geardyn::campaign::spaced(0.0, 1.0, 5, geardyn::campaign::Spacing::Linear).unwrap();
    assert_eq!(lin, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    // Zipped axes of different lengths are refused.
    let bad = text.replace("values = [100.0, 200.0, 300.0]", "values = [100.0, 200.0]");
    let e = Campaign::from_str(&bad, "t.toml", &dong_dir())
        .unwrap_err()
        .to_string();
    assert!(e.contains("equal lengths"), "{e}");
}

#[test]
fn unknown_axis_key_fails_before_anything_runs() {
    let text = format!(
        "{HEAD}[[axis]]\nname = \"a\"\nkeys = [\"meshes.m1.modification.rho\"]\nvalues = [1.0]\n"
    );
    let e = Campaign::from_str(&text, "t.toml", &dong_dir())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("t.toml:6:8: axis.0.keys") && e.contains("unknown field `rho`"),
        "{e}"
    );
    let text =
        format!("{HEAD}[[axis]]\nname = \"a\"\nkeys = [\"meshes.m7.phase\"]\nvalues = [0.1]\n");
    let e = Campaign::from_str(&text, "t.toml", &dong_dir())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no mesh `m7`"), "{e}");
    // Through the CLI: non-zero exit and no directory.
    let Setup {
        tmp: _tmp,
        file,
        out: dir,
    } = setup("unknown", &text);
    let out = geardyn(&[
        "campaign",
        "run",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(!dir.exists());
}

#[test]
fn failed_runs_are_recorded_and_the_campaign_goes_on() {
    // Run 1 diverges (a deflection bound below the static deflection), run 2 is an invalid
    // point (xi = 0).
    let text = format!(
        "{HEAD}combine = \"zip\"\n[set]\n\"solver.discard_cycles\" = 20\n\"solver.record_cycles\" = 5\n\
         [[axis]]\nname = \"bound\"\nkeys = [\"solver.max_deflection_m\"]\nvalues = [1e-3, 1e-9, 1e-3, 1e-3]\n\
         [[axis]]\nname = \"xi\"\nkeys = [\"meshes.m1.modification.xi\"]\nvalues = [0.5, 0.5, 0.0, 0.3]\n"
    );
    let Setup {
        tmp: _tmp,
        file,
        out: dir,
    } = setup("failed", &text);
    let out = common::campaign_run(&file, &dir, &[]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = read_summary(&dir);
    let status: Vec<&str> = rows.iter().map(|r| r.1.as_str()).collect();
    assert_eq!(status, ["ok", "failed", "failed", "ok"]);
    assert!(
        rows[1].2.as_deref().unwrap().contains("diverged at t ="),
        "{:?}",
        rows[1]
    );
    assert!(
        rows[2]
            .2
            .as_deref()
            .unwrap()
            .contains("meshes.m1.modification.xi"),
        "{:?}",
        rows[2]
    );
    assert!(!dir.join("runs/run_id=r00001/trajectory.parquet").exists());
    // The failure message points to `status --failed`, which lists each failed run's error.
    assert!(String::from_utf8_lossy(&out.stderr).contains("campaign status --failed"));
    let listed = geardyn(&["campaign", "status", "--failed", dir.to_str().unwrap()]);
    let listed = String::from_utf8_lossy(&listed.stdout).into_owned();
    assert!(
        listed.contains("failed r00001: diverged at t ="),
        "{listed}"
    );
    assert!(
        listed.contains("failed r00002: ") && listed.contains("meshes.m1.modification.xi"),
        "{listed}"
    );
    // runs/ holds run folders only (locks live in .locks/), so a script may list it.
    let mut names: Vec<String> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "run_id=r00000",
            "run_id=r00001",
            "run_id=r00002",
            "run_id=r00003"
        ]
    );
    let st = geardyn(&["campaign", "status", dir.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&st.stdout);
    assert!(
        text.contains("done      2")
            && text.contains("failed    2")
            && text.contains("missing   0"),
        "{text}"
    );
}

/// A campaign in which no run stores a section (every run diverges) still finishes: exit 1
/// for the failed runs, and a sections.parquet with its columns and no row (it failed the
/// whole finalise when the table had no column).
#[test]
fn a_campaign_of_failed_runs_has_an_empty_sections_table() {
    let text = format!(
        "{HEAD}[set]\n\"solver.discard_cycles\" = 5\n\"solver.record_cycles\" = 5\n\
         \"solver.max_deflection_m\" = 1e-9\n\
         [[axis]]\nname = \"xi\"\nkeys = [\"meshes.m1.modification.xi\"]\nvalues = [0.3, 0.5]\n"
    );
    let Setup {
        tmp: _tmp,
        file,
        out: dir,
    } = setup("nosections", &text);
    let out = common::campaign_run(&file, &dir, &[]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t = geardyn::archive::read_table(&dir.join("sections.parquet")).unwrap();
    assert_eq!(t.rows(), 0);
    for name in [
        "run_id",
        "xi",
        "period",
        "t",
        "m1_deflection",
        "m4_deflection_rate",
    ] {
        assert!(t.column(name).is_some(), "{name}: {:?}", t.names);
    }
    assert!(
        matches!(t.column("xi"), Some(geardyn::archive::Column::F64(_))),
        "typed as summary.parquet's"
    );
    assert!(dir.join("campaign.rrd").is_file() && dir.join("manifest.json").is_file());
}

/// (run_id, status, error, all numeric columns but wall time) of summary.parquet.
type Row = (String, String, Option<String>, Vec<Option<f64>>);

fn read_summary(dir: &Path) -> Vec<Row> {
    use arrow::array::{Array, Float64Array, StringArray};
    let f = std::fs::File::open(dir.join("summary.parquet")).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    let mut rows = Vec::new();
    for batch in reader {
        let b = batch.unwrap();
        let s = |name: &str| {
            b.column_by_name(name)
                .unwrap()
                .as_any()
                .downcast_ref::<StringArray>()
                .unwrap()
                .clone()
        };
        let (ids, status, error) = (s("run_id"), s("status"), s("error"));
        let floats: Vec<Float64Array> = b
            .schema()
            .fields()
            .iter()
            .filter(|f| {
                f.data_type() == &arrow::datatypes::DataType::Float64 && f.name() != "wall_time_s"
            })
            .map(|f| {
                b.column_by_name(f.name())
                    .unwrap()
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .unwrap()
                    .clone()
            })
            .collect();
        for i in 0..b.num_rows() {
            let nums = floats
                .iter()
                .map(|a| (!a.is_null(i)).then(|| a.value(i)))
                .collect();
            rows.push((
                ids.value(i).to_string(),
                status.value(i).to_string(),
                (!error.is_null(i)).then(|| error.value(i).to_string()),
                nums,
            ));
        }
    }
    rows
}

fn kill_test_campaign() -> String {
    format!(
        "{}[set]\n\"solver.discard_cycles\" = 300\n\"solver.record_cycles\" = 20\n\
         [[axis]]\nname = \"rho1\"\nkeys = [\"meshes.m1.modification.rho_um\", \"meshes.m2.modification.rho_um\"]\nfrom = 0.0\nto = 18.0\nsteps = 10\n\
         [[axis]]\nname = \"rho2\"\nkeys = [\"meshes.m3.modification.rho_um\", \"meshes.m4.modification.rho_um\"]\nvalues = [0.0, 5.0, 10.0, 15.0]\n",
        HEAD
    )
}

#[test]
fn kill_9_then_resume_gives_the_clean_archive() {
    let Setup {
        tmp,
        file,
        out: clean,
    } = setup("kill", &kill_test_campaign());
    let killed = tmp.join("killed");
    let f = file.to_str().unwrap();
    let out = geardyn(&[
        "campaign",
        "run",
        f,
        "--out",
        clean.to_str().unwrap(),
        "--quiet",
        "--jobs",
        "2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let done = |d: &Path| {
        (0..40)
            .filter(|i| d.join(format!("runs/run_id=r{i:05}/summary.json")).exists())
            .count()
    };
    let limit = std::time::Duration::from_secs(120);
    let at_kill = common::campaign_killed_after(&file, &killed, 6, limit, || done(&killed));
    assert!(
        at_kill < 40,
        "campaign finished before the kill; make it longer"
    );
    assert!(!killed.join("summary.parquet").exists());

    let st = geardyn(&["campaign", "status", killed.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&st.stdout).contains(&format!("missing   {}", 40 - at_kill)));
    let out = geardyn(&[
        "campaign",
        "run",
        f,
        "--out",
        killed.to_str().unwrap(),
        "--quiet",
        "--resume",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    assert_eq!(
        read_summary(&clean),
        read_summary(&killed),
        "summary tables differ"
    );
    for i in 0..40 {
        let run = format!("runs/run_id=r{i:05}");
        let a = std::fs::read(clean.join(&run).join("trajectory.parquet")).unwrap();
        let b = std::fs::read(killed.join(&run).join("trajectory.parquet")).unwrap();
        assert!(a == b, "{run}: trajectories differ");
        let names: Vec<String> = std::fs::read_dir(killed.join(&run))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(
            names.iter().all(|n| !n.contains(".tmp-")),
            "{run}: leftovers {names:?}"
        );
    }
}

#[test]
fn resume_refuses_a_changed_campaign() {
    let text = format!(
        "{HEAD}[set]\n\"solver.discard_cycles\" = 10\n\"solver.record_cycles\" = 2\n[[axis]]\nname = \"a\"\nkeys = [\"meshes.m1.phase\"]\nvalues = [0.0, 0.1]\n"
    );
    let Setup {
        tmp,
        file,
        out: dir,
    } = setup("changed", &text);
    let f = file.to_str().unwrap();
    assert!(
        geardyn(&[
            "campaign",
            "run",
            f,
            "--out",
            dir.to_str().unwrap(),
            "--quiet"
        ])
        .status
        .success()
    );
    common::write_campaign(tmp.path(), "c", &text.replace("[0.0, 0.1]", "[0.0, 0.2]"));
    let out = geardyn(&[
        "campaign",
        "run",
        f,
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "--resume",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("different campaign definition"));
    // --resume of a directory that holds nothing is refused as well.
    let empty = tmp.join("nothing");
    let out = geardyn(&[
        "campaign",
        "run",
        f,
        "--out",
        empty.to_str().unwrap(),
        "--resume",
    ]);
    assert!(!out.status.success());
}

#[test]
fn run_summaries_stay_small_and_the_scenario_is_recoverable() {
    let tmp = TempDir::new("small-summaries");
    let out = tmp.join("out");
    let smoke = dong_dir().join("smoke.toml");
    common::ok(&geardyn(&[
        "campaign".as_ref(),
        "run".as_ref(),
        smoke.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--quiet".as_ref(),
    ]));
    for i in 0..9 {
        let run = out.join(format!("runs/run_id=r{i:05}"));
        let size = std::fs::metadata(run.join("summary.json")).unwrap().len();
        // About 2.9 kB: the response class and residue brought it from 2030 to 2110 bytes, the
        // per-cycle peaks table (4 meshes) to 2430, the load-sharing table (4 meshes) to 2900.
        assert!(size <= 3072, "r{i:05}: summary.json is {size} bytes");
        // The run's scenario is base.toml with the run's overrides: the command that prints it
        // gives exactly the text stored in the trajectory's metadata.
        let text = common::ok(&geardyn(&[
            "campaign".as_ref(),
            "scenario".as_ref(),
            out.as_os_str(),
            format!("r{i:05}").as_ref(),
        ]));
        let file = std::fs::File::open(run.join("trajectory.parquet")).unwrap();
        let meta = parquet::file::reader::FileReader::metadata(
            &parquet::file::reader::SerializedFileReader::new(file).unwrap(),
        )
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .find(|k| k.key == "geardyn.scenario_toml")
        .and_then(|k| k.value.clone())
        .unwrap();
        assert_eq!(text.trim_end(), meta.trim_end(), "r{i:05}");
    }
    common::refused(
        &geardyn(&[
            "campaign".as_ref(),
            "scenario".as_ref(),
            out.as_os_str(),
            "r99".as_ref(),
        ]),
        "no run r99",
    );
}

#[test]
fn every_shipped_campaign_and_scenario_loads() {
    // What the READMEs tell users to run must parse and validate as shipped.
    let mut campaigns = 0;
    for dir in ["runs/dong2016", "runs/examples"] {
        for e in std::fs::read_dir(common::repo().join(dir)).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_none_or(|x| x != "toml") {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            if text.contains("[campaign]") {
                Campaign::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                campaigns += 1;
            } else {
                geardyn::scenario::load(&path, &[])
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
        }
    }
    assert!(campaigns >= 6, "{campaigns} campaigns");
    // The reference sweep: chains of whole excitation periods (54 cycles of the calibrated
    // set): 400 discarded cycles rounded up to 432 cold, 108 continued, 108 recorded.
    let c = Campaign::load(&dong_dir().join("speed.toml")).unwrap();
    let d = c.chain_discard.unwrap();
    assert_eq!(
        (d.period_cycles, d.cold, d.continued, d.record_cycles),
        (54, 432, 108, 108)
    );
    assert_eq!(c.points.len(), 2204);
    assert!(c.has_directions());
}

#[test]
fn a_base_with_a_table_file_is_archived_with_the_table_inline() {
    // The example pair whose stiffness is a CSV beside it: the campaign's base.toml holds the
    // numbers, so the archive needs no CSV to resume, report or recover a run's scenario, and
    // a changed CSV is a changed campaign (its fingerprint).
    let tmp = TempDir::new("table-campaign");
    let examples = common::repo().join("runs/examples");
    for f in ["spur_pair_table.toml", "spur_pair_stiffness.csv"] {
        std::fs::copy(examples.join(f), tmp.join(f)).unwrap();
    }
    let text = "[campaign]\nname = \"tbl\"\nbase = \"spur_pair_table.toml\"\n[output]\nformats = []\n\
                [set]\nsolver.discard_cycles = 50\nsolver.record_cycles = 10\n\
                [[axis]]\nname = \"torque\"\nkeys = [\"operating.input_torque_Nm\"]\nvalues = [100.0, 200.0]\n";
    let file = tmp.join("tbl.toml");
    std::fs::write(&file, text).unwrap();
    let out = tmp.join("out");
    let run = || {
        geardyn(&[
            "campaign".as_ref(),
            "run".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--quiet".as_ref(),
        ])
    };
    common::ok(&run());
    let base = std::fs::read_to_string(out.join("base.toml")).unwrap();
    assert!(
        base.contains("sigma = [") && !base.contains("file ="),
        "{base}"
    );
    std::fs::remove_file(tmp.join("spur_pair_stiffness.csv")).unwrap();
    let status = common::ok(&geardyn(&[
        "campaign".as_ref(),
        "status".as_ref(),
        out.as_os_str(),
    ]));
    let done = status.lines().find(|l| l.starts_with("done"));
    assert_eq!(
        done.map(|l| l.split_whitespace().last()),
        Some(Some("2")),
        "{status}"
    );
    let scenario = common::ok(&geardyn(&[
        "campaign".as_ref(),
        "scenario".as_ref(),
        out.as_os_str(),
        "r00001".as_ref(),
    ]));
    assert!(scenario.contains("k_N_m = [") && scenario.contains("input_torque_Nm = 200.0"));
    // A different table is a different campaign: refused against the existing archive.
    std::fs::write(
        tmp.join("spur_pair_stiffness.csv"),
        "sigma,k_N_m\n0,3e8\n1.7,3e8\n",
    )
    .unwrap();
    common::refused(&run(), "fingerprint");
}

/// The link trees: `trajectories/run_id=<id>/trajectory.parquet` and `recordings/<id>.rrd` are
/// the complete runs' own files (hard links: the same inode), a failed run has none, and
/// `campaign merge` builds them again for an archive that lacks them (one written before they
/// existed).
#[test]
fn the_link_trees_hold_every_complete_run_and_merge_rebuilds_them() {
    use std::os::unix::fs::MetadataExt;
    let text = format!(
        "[campaign]\nname = \"links\"\nbase = \"{}\"\ncombine = \"zip\"\n\
         [set]\n\"solver.discard_cycles\" = 20\n\"solver.record_cycles\" = 4\n\
         [output]\nformats = [\"parquet\", \"rrd\"]\n\
         [[axis]]\nname = \"torque\"\nkeys = [\"operating.input_torque_Nm\"]\nvalues = [150.0, 200.0, 250.0]\n\
         [[axis]]\nname = \"bound_m\"\nkeys = [\"solver.max_deflection_m\"]\nvalues = [1e-3, 1e-12, 1e-3]\n",
        common::example_path("spur_pair").display()
    );
    let s = setup("links", &text);
    let o = geardyn(&[
        "campaign".as_ref(),
        "run".as_ref(),
        s.file.as_os_str(),
        "--out".as_ref(),
        s.out.as_os_str(),
        "--quiet".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(1), "one run fails by design");
    let check = || {
        for (id, ok) in [("r00000", true), ("r00001", false), ("r00002", true)] {
            let run = s.out.join("runs").join(format!("run_id={id}"));
            let links = [
                (
                    s.out
                        .join("trajectories")
                        .join(format!("run_id={id}/trajectory.parquet")),
                    run.join("trajectory.parquet"),
                ),
                (
                    s.out.join("recordings").join(format!("{id}.rrd")),
                    run.join("run.rrd"),
                ),
            ];
            for (link, file) in links {
                assert_eq!(link.exists(), ok, "{}", link.display());
                if ok {
                    let ino = |p: &Path| std::fs::metadata(p).unwrap().ino();
                    assert_eq!(ino(&link), ino(&file), "{}", link.display());
                }
            }
        }
        // The tree holds Parquet files alone, one partition folder per complete run.
        let parts: Vec<_> = std::fs::read_dir(s.out.join("trajectories"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(parts.len(), 2, "{parts:?}");
    };
    check();
    std::fs::remove_dir_all(s.out.join("trajectories")).unwrap();
    std::fs::remove_dir_all(s.out.join("recordings")).unwrap();
    common::ok(&geardyn(&[
        "campaign".as_ref(),
        "merge".as_ref(),
        s.out.as_os_str(),
    ]));
    check();
}

/// `geardyn bench --campaign N`: directory entries read per run, and files and folders left
/// (in all), parsed from its report.
fn campaign_bench(n: u32) -> (f64, f64) {
    let out = common::ok(&geardyn(&[
        "bench",
        "--campaign",
        &n.to_string(),
        "--jobs",
        "2",
    ]));
    let per_run = |key: &str| -> f64 {
        let line = out
            .lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("no `{key}` line in {out}"));
        let value = line.rsplit(':').next().unwrap().trim();
        value.split_whitespace().next().unwrap().parse().unwrap()
    };
    let left = out
        .lines()
        .find_map(|l| l.strip_prefix("files"))
        .and_then(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            Some(w.first()?.parse::<f64>().ok()? + w.get(3)?.parse::<f64>().ok()?)
        })
        .unwrap_or_else(|| panic!("no `files` line in {out}"));
    (per_run("dir entries"), left)
}

/// The work per run does not grow with the campaign: directory entries read per run (counted
/// by `archive::dirs::read_dir`, the one way geardyn lists a folder) and entries left per run
/// are the same at 100 and at 1,000 runs. Before issue 24 every run listed `runs/`: 50 and 500
/// entries per run.
#[test]
fn work_per_run_does_not_grow_with_the_campaign() {
    let (entries_100, files_100) = campaign_bench(100);
    let (entries_1000, files_1000) = campaign_bench(1000);
    // A campaign start lists its few top-level folders once: at most a couple of entries per
    // run in all, and no more at 1,000 runs than at 100.
    assert!(
        entries_100 <= 2.0 && entries_1000 <= entries_100 + 0.01,
        "{entries_100} -> {entries_1000}"
    );
    // A summary-only run leaves nothing of its own: it is a line of its worker's journal. The
    // campaign's files (definition, manifest, tables, overview, journals) do not grow with it.
    // Before the journal: 3 entries per run (folder, summary, section).
    assert!(
        files_1000 <= files_100 && files_100 <= 20.0,
        "{files_100} -> {files_1000}"
    );
}

/// Every listing of a folder goes through `archive::dirs::read_dir`, so the counter above sees
/// it: no other `fs::read_dir` in the library or the command line (the benchmark's own count of
/// what a campaign left is not geardyn's work).
#[test]
fn every_folder_listing_is_counted() {
    let allowed = ["src/archive/dirs.rs", "src/cli/bench_campaign.rs"];
    let mut stack = vec![common::repo().join("src")];
    let mut offenders = Vec::new();
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p
                    .strip_prefix(common::repo())
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                let text = std::fs::read_to_string(&p).unwrap();
                if !allowed.contains(&rel.as_str()) && text.contains("fs::read_dir(") {
                    offenders.push(rel);
                }
            }
        }
    }
    assert!(offenders.is_empty(), "uncounted listings in {offenders:?}");
}

/// The bench campaign (the spur pair, 20 + 10 cycles, summary only) with `n` runs.
fn short_runs_campaign(n: u32) -> String {
    let base = common::example_path("spur_pair");
    format!(
        "[campaign]\nname = \"short\"\nbase = {:?}\n\
         [set]\n\"solver.discard_cycles\" = 20\n\"solver.record_cycles\" = 10\n\
         [output]\nformats = []\n\
         [[axis]]\nname = \"torque_Nm\"\nkeys = [\"operating.input_torque_Nm\"]\n\
         from = 100.0\nto = 300.0\nsteps = {n}\n",
        base.display().to_string()
    )
}

/// Complete journal lines of a campaign directory (a torn last line is not one).
fn journal_lines(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("journal"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| {
            std::fs::read(e.path())
                .map(|b| b.iter().filter(|c| **c == b'\n').count())
                .unwrap_or(0)
        })
        .sum()
}

/// The one journal of a campaign run with one worker.
fn only_journal(dir: &Path) -> PathBuf {
    let files: Vec<PathBuf> = std::fs::read_dir(dir.join("journal"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files.into_iter().next().unwrap()
}

/// Summary-only runs go to journals; a kill -9 in the middle of 10^4 of them loses only the
/// runs in flight, and the resumed archive is the uninterrupted one: every summary row but
/// the wall time, every section row.
#[test]
fn kill_9_of_journaled_runs_then_resume_gives_the_clean_archive() {
    const RUNS: usize = 10_000;
    let Setup {
        tmp,
        file,
        out: clean,
    } = setup("journal-kill", &short_runs_campaign(RUNS as u32));
    let f = file.to_str().unwrap();
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "campaign",
            "run",
            f,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        args.extend_from_slice(extra);
        common::ok(&geardyn(&args))
    };
    run(&clean, &["--jobs", "2"]);
    let killed = tmp.join("killed");
    let limit = std::time::Duration::from_secs(300);
    let at_kill =
        common::campaign_killed_after(&file, &killed, 2000, limit, || journal_lines(&killed));
    assert!(at_kill < RUNS, "finished before the kill; make it longer");
    assert!(!killed.join("summary.parquet").exists());
    run(&killed, &["--resume"]);
    let status = common::ok(&geardyn(&["campaign", "status", killed.to_str().unwrap()]));
    assert!(status.contains("missing   0"), "{status}");
    assert_eq!(common::summary_text(&clean), common::summary_text(&killed));
    assert_eq!(
        common::sections_text(&clean),
        common::sections_text(&killed)
    );
    assert_eq!(common::summary_text(&clean).len(), RUNS);
    // No folder per run: the journals of two processes of two workers each.
    let runs = std::fs::read_dir(killed.join("runs")).unwrap().count();
    let journals = std::fs::read_dir(killed.join("journal")).unwrap().count();
    assert_eq!(runs, 0);
    assert!((2..=4).contains(&journals), "{journals} journals");
}

/// A kill leaves the journal's runs counted: status names the missing ones before the resume.
#[test]
fn status_counts_journaled_runs_and_a_damaged_record_is_redone() {
    let Setup { tmp: _t, file, out } = setup("journal-damage", &short_runs_campaign(12));
    let f = file.to_str().unwrap();
    let d = out.to_str().unwrap();
    common::ok(&geardyn(&[
        "campaign", "run", f, "--out", d, "--quiet", "--jobs", "1",
    ]));
    let clean = common::summary_text(&out);
    let journal = only_journal(&out);
    // Flip a byte inside the 4th record, and tear the last one (as a kill mid-write does).
    let text = std::fs::read(&journal).unwrap();
    let mut lines: Vec<Vec<u8>> = text
        .split_inclusive(|b| *b == b'\n')
        .map(<[u8]>::to_vec)
        .collect();
    assert_eq!(lines.len(), 12);
    let k = lines[3].len() / 2;
    lines[3][k] ^= 0x04;
    let last = lines.pop().unwrap();
    lines.push(last[..last.len() / 3].to_vec());
    std::fs::write(&journal, lines.concat()).unwrap();
    // Exit 1: runs are missing.
    let status = geardyn(&["campaign", "status", d]);
    let status = String::from_utf8_lossy(&status.stdout);
    assert!(status.contains("missing   2"), "{status}");
    let out_text = geardyn(&["campaign", "run", f, "--out", d, "--jobs", "1"]);
    let err = String::from_utf8_lossy(&out_text.stderr);
    assert!(out_text.status.success(), "{err}");
    assert!(err.contains("damaged record"), "the damage is said: {err}");
    assert_eq!(common::summary_text(&out), clean);
}

/// An archive of summary-only runs in the layout of before the journal (a folder per run, with
/// summary.json and section.parquet) still reads, merges and resumes, alone or mixed with
/// journaled runs.
#[test]
fn summary_only_runs_in_folders_still_read() {
    use geardyn::archive::journal::JournalRecord;
    let Setup { tmp: _t, file, out } = setup("journal-old", &short_runs_campaign(8));
    let (f, d) = (file.to_str().unwrap(), out.to_str().unwrap());
    common::ok(&geardyn(&[
        "campaign", "run", f, "--out", d, "--quiet", "--jobs", "1",
    ]));
    let (rows, sections) = (common::summary_text(&out), common::sections_text(&out));
    // Turn runs r00000..r00004 into folders as geardyn wrote them before, and leave the others
    // out: r00005..r00007 are to be done again.
    let journal = only_journal(&out);
    let text = std::fs::read_to_string(&journal).unwrap();
    for line in text.lines() {
        let record: JournalRecord = serde_json::from_str(&line[9..]).unwrap();
        let id = record.summary.run.as_ref().unwrap().run_id.clone();
        if id.as_str() >= "r00005" {
            continue;
        }
        let run_dir = out.join("runs").join(format!("run_id={id}"));
        std::fs::create_dir_all(&run_dir).unwrap();
        if let Some(s) = &record.section {
            let meta = geardyn::archive::section::section_metadata("excitation");
            geardyn::archive::section::write_section(&run_dir, s, &["m1"], &meta).unwrap();
        }
        record.summary.write(&run_dir).unwrap();
    }
    std::fs::remove_dir_all(out.join("journal")).unwrap();
    std::fs::remove_file(out.join("summary.parquet")).unwrap();
    let status = geardyn(&["campaign", "status", d]);
    let status = String::from_utf8_lossy(&status.stdout);
    assert!(status.contains("missing   3"), "{status}");
    common::ok(&geardyn(&[
        "campaign", "run", f, "--out", d, "--quiet", "--resume",
    ]));
    assert_eq!(common::summary_text(&out), rows);
    assert_eq!(common::sections_text(&out), sections);
    common::ok(&geardyn(&["campaign", "merge", d]));
    assert_eq!(common::summary_text(&out), rows);
    assert_eq!(std::fs::read_dir(out.join("runs")).unwrap().count(), 5);
}
