//! Sharding: the partition, the Slurm array mapping, concurrent shards into one directory and
//! the merge.

use crate::common;

use common::{TempDir, geardyn};
use geardyn::campaign::Shard;
use geardyn::campaign::shard::from_slurm;
use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

#[test]
fn partition_covers_every_run_once_and_is_balanced() {
    for runs in [1usize, 7, 9, 100, 441] {
        for n in [1usize, 2, 3, 4, 7, 16] {
            let shards: Vec<Shard> = (0..n).map(|k| Shard { index: k, count: n }).collect();
            for i in 0..runs {
                assert_eq!(
                    shards.iter().filter(|s| s.holds(i)).count(),
                    1,
                    "run {i} of {runs} in {n} shards"
                );
            }
            let sizes: Vec<usize> = shards
                .iter()
                .map(|s| (0..runs).filter(|&i| s.holds(i)).count())
                .collect();
            assert!(
                sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
                "{sizes:?}"
            );
            // Stable: the same shard holds the same runs whatever else runs.
            assert!(
                (0..runs)
                    .filter(|&i| shards[0].holds(i))
                    .eq((0..runs).filter(|i| i % n == 0))
            );
        }
    }
    assert_eq!(
        "2/4".parse::<Shard>().unwrap(),
        Shard { index: 2, count: 4 }
    );
    for bad in ["4/4", "1/0", "x/2", "3"] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
}

fn slurm(vars: &[(&str, &str)]) -> Result<Shard, String> {
    let env: HashMap<String, String> = vars
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    from_slurm(|k| env.get(k).cloned()).map_err(|e| e.to_string())
}

fn array(id: i64, min: i64, step: Option<i64>, count: i64) -> Result<Shard, String> {
    let (id, min, count) = (id.to_string(), min.to_string(), count.to_string());
    let step = step.map(|s| s.to_string());
    let mut v = vec![
        ("SLURM_ARRAY_TASK_ID", id.as_str()),
        ("SLURM_ARRAY_TASK_MIN", min.as_str()),
        ("SLURM_ARRAY_TASK_COUNT", count.as_str()),
    ];
    if let Some(s) = &step {
        v.push(("SLURM_ARRAY_TASK_STEP", s.as_str()));
    }
    slurm(&v)
}

#[test]
fn slurm_array_variables_map_to_shards() {
    // --array=0-3
    for id in 0..4 {
        assert_eq!(
            array(id, 0, Some(1), 4).unwrap(),
            Shard {
                index: id as usize,
                count: 4
            }
        );
    }
    // --array=1-3 (not starting at 0)
    assert_eq!(
        array(1, 1, Some(1), 3).unwrap(),
        Shard { index: 0, count: 3 }
    );
    assert_eq!(
        array(3, 1, Some(1), 3).unwrap(),
        Shard { index: 2, count: 3 }
    );
    // --array=0-30:10 (stepped)
    assert_eq!(
        array(20, 0, Some(10), 4).unwrap(),
        Shard { index: 2, count: 4 }
    );
    // --array=5-9:2 (indexes 5, 7, 9)
    assert_eq!(
        array(7, 5, Some(2), 3).unwrap(),
        Shard { index: 1, count: 3 }
    );
    // --array=1,5,7 (an uneven list: min 1, step 1, count 3): 1 maps to 0, 5 and 7 fall outside.
    assert_eq!(
        array(1, 1, Some(1), 3).unwrap(),
        Shard { index: 0, count: 3 }
    );
    for id in [5, 7] {
        let e = array(id, 1, Some(1), 3).unwrap_err().to_string();
        assert!(e.contains("maps outside shards 0..2"), "{e}");
    }
    // An index off the step grid, or below the minimum.
    assert!(array(15, 0, Some(10), 4).is_err());
    assert!(array(0, 1, Some(1), 3).is_err());
    // Outside an array job.
    let e = slurm(&[]).unwrap_err().to_string();
    assert!(e.contains("SLURM_ARRAY_TASK_ID is not set"), "{e}");
    let e = slurm(&[
        ("SLURM_ARRAY_TASK_ID", "x"),
        ("SLURM_ARRAY_TASK_MIN", "0"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
    ])
    .unwrap_err()
    .to_string();
    assert!(e.contains("not an integer"), "{e}");
}

/// Everything that must agree between two archives of the same campaign: summary rows without
/// wall time, section rows, every trajectory byte, and the manifest's counts.
/// Summary and section rows, (file, bytes) of every trajectory, manifest essentials.
type Digest = (
    Vec<String>,
    Vec<String>,
    Vec<(String, Vec<u8>)>,
    serde_json::Value,
);

fn archive_digest(dir: &Path) -> Digest {
    let rows = common::summary_text(dir);
    let sections = common::sections_text(dir);
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir.join("runs")).unwrap() {
        let run = e.unwrap().path();
        for f in ["trajectory.parquet", "run.mcap"] {
            if let Ok(b) = std::fs::read(run.join(f)) {
                files.push((
                    format!("{}/{f}", run.file_name().unwrap().to_string_lossy()),
                    b,
                ));
            }
        }
    }
    files.sort_by(|a, b| a.0.cmp(&b.0));
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).unwrap()).unwrap();
    (
        rows,
        sections,
        files,
        serde_json::json!({"status": m["status"], "fingerprint": m["fingerprint"], "run_count": m["run_count"]}),
    )
}

/// With trajectory files (a folder per run) and summary only (a journal per process).
#[test]
fn concurrent_shards_give_the_single_process_archive() {
    for formats in ["parquet,mcap", "none"] {
        shards_give_the_single_process_archive(formats);
    }
}

fn shards_give_the_single_process_archive(formats: &str) {
    let smoke = common::repo().join("runs/dong2016/smoke.toml");
    let f = smoke.to_str().unwrap();
    let tmp = TempDir::new("shards");
    let single = tmp.join("single");
    let out = geardyn(&[
        "campaign",
        "run",
        f,
        "--out",
        single.to_str().unwrap(),
        "--quiet",
        "--formats",
        formats,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let sharded = tmp.join("sharded");
    let d = sharded.to_str().unwrap().to_string();
    let children: Vec<_> = (0..4)
        .map(|k| {
            Command::new(env!("CARGO_BIN_EXE_geardyn"))
                .args([
                    "campaign",
                    "run",
                    f,
                    "--out",
                    &d,
                    "--quiet",
                    "--jobs",
                    "1",
                    "--formats",
                    formats,
                    "--shard",
                    &format!("{k}/4"),
                ])
                .stdout(std::process::Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    assert!(
        !sharded.join("summary.parquet").exists(),
        "shards leave the table to merge"
    );
    let out = geardyn(&["campaign", "merge", &d]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let digest = archive_digest(&single);
    assert_eq!(digest, archive_digest(&sharded), "formats {formats}");
    assert_eq!(digest.0.len(), 9);
    if formats == "none" {
        assert!(!digest.1.is_empty(), "the smoke runs have sections");
        // No folder per run: a journal per process and worker.
        let runs = std::fs::read_dir(sharded.join("runs")).unwrap().count();
        let journals = std::fs::read_dir(sharded.join("journal")).unwrap().count();
        assert_eq!((runs, journals), (0, 4));
    }
    // Both `campaign run` and `campaign merge` write the overview recording.
    for d in [&single, &sharded] {
        let rrd = d.join(geardyn::archive::names::CAMPAIGN_RRD);
        assert!(
            rrd.metadata().is_ok_and(|m| m.len() > 0),
            "{}",
            rrd.display()
        );
    }
}

#[test]
fn merge_names_missing_runs() {
    let smoke = common::repo().join("runs/dong2016/smoke.toml");
    let tmp = TempDir::new("partial");
    let dir = tmp.join("out");
    let d = dir.to_str().unwrap();
    let out = geardyn(&[
        "campaign",
        "run",
        smoke.to_str().unwrap(),
        "--out",
        d,
        "--quiet",
        "--formats",
        "none",
        "--shard",
        "1/3",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = geardyn(&["campaign", "merge", d]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    // Shard 1 of 3 holds r00001, r00004, r00007; the other six are missing.
    assert!(
        err.contains("r00000 r00002 r00003 r00005 r00006 r00008"),
        "{err}"
    );
    let t = geardyn::archive::read_table(&dir.join("summary.parquet")).unwrap();
    assert_eq!(t.rows(), 3);
    assert!(!dir.join("runs/run_id=r00000").exists());
}
