//! The test harness shared by the integration tests: paths, temporary folders that clean up
//! after themselves, the geardyn binary, model helpers and a small catalogue of test trains.
#![allow(dead_code)]

pub mod trains;

use geardyn::metrics::RunMetrics;
use geardyn::model::{Compiled, Model};
use geardyn::scenario::{self, Override};
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Reference data the tests carry with them (a copy of `shared/reference/`).
pub fn data() -> PathBuf {
    repo().join("tests/data")
}

/// `shared/` beside the checkout, when there is one (CI has it; a plain clone does not).
pub fn shared() -> Option<PathBuf> {
    let p = repo().join("..").join("shared");
    p.is_dir().then_some(p)
}

pub fn dong_dir() -> PathBuf {
    repo().join("runs/dong2016")
}

pub fn scenario_path(name: &str) -> PathBuf {
    dong_dir().join(format!("{name}.toml"))
}

/// A temporary folder, unique per test and process, removed when dropped.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(name: &str) -> Self {
        static SEQ: AtomicU32 = AtomicU32::new(0);
        let d = std::env::temp_dir().join(format!(
            "geardyn-test-{name}-{}-{}",
            std::process::id(),
            SEQ.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Self(d)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    pub fn join(&self, p: impl AsRef<Path>) -> PathBuf {
        self.0.join(p)
    }

    /// Keep the folder (for a folder shared by a whole test file).
    pub fn keep(self) -> PathBuf {
        let p = self.0.clone();
        std::mem::forget(self);
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Run the geardyn binary (in the repository root).
pub fn geardyn<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap()
}

/// Succeeded: its standard output.
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "failed ({:?}): {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Failed cleanly: non-zero exit (not a panic's 101), the message contains `what`.
pub fn refused(out: &Output, what: &str) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "accepted: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_ne!(out.status.code(), Some(101), "panicked: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains(what), "`{what}` not in: {err}");
    err
}

pub fn overrides(sets: &[String]) -> Vec<Override> {
    sets.iter()
        .map(|s| s.parse().expect("valid --set"))
        .collect()
}

pub fn s(items: &[&str]) -> Vec<String> {
    items.iter().map(|x| x.to_string()).collect()
}

/// Compile a shipped scenario with `--set` overrides.
pub fn compiled(name: &str, sets: &[String]) -> Compiled {
    let valid =
        scenario::load(&scenario_path(name), &overrides(sets)).unwrap_or_else(|e| panic!("{e}"));
    geardyn::model::compile(valid)
}

pub fn model(name: &str, sets: &[String]) -> Model {
    compiled(name, sets).model
}

/// Compile scenario text.
pub fn compiled_from_str(text: &str, sets: &[String]) -> Compiled {
    let valid =
        scenario::from_str(text, "test.toml", &overrides(sets)).unwrap_or_else(|e| panic!("{e}"));
    geardyn::model::compile(valid)
}

pub fn model_from_str(text: &str, sets: &[String]) -> Model {
    compiled_from_str(text, sets).model
}

pub fn simulate(model: &Model) -> RunMetrics {
    geardyn::run::simulate(model).expect("run succeeds")
}

/// Simulate and keep one channel (by name) of every recorded step.
pub fn series(model: &Model, channel: &str) -> Vec<f64> {
    let source = model
        .layout
        .by_name(channel)
        .unwrap_or_else(|| panic!("no channel {channel}"))
        .source;
    let mut out = Vec::new();
    geardyn::solver::Simulation::new(model)
        .unwrap()
        .run(&mut |s: &geardyn::sample::Sample| {
            out.push(s.value(source));
            Ok::<(), std::convert::Infallible>(())
        })
        .expect("run succeeds");
    out
}

/// Overrides that make every mesh stiffness constant at `k(mesh)`.
pub fn constant_stiffness(
    model: &Model,
    k: impl Fn(&geardyn::model::MeshModel) -> f64,
) -> Vec<String> {
    let mut sets = Vec::new();
    for m in &model.meshes {
        let k = k(m);
        sets.push(format!("meshes.{}.k_single_N_m={k:e}", m.id));
        sets.push(format!("meshes.{}.k_double_N_m={k:e}", m.id));
    }
    sets
}

/// Write `text` as a campaign file in `dir`, with `"calibrated.toml"` as an absolute base path.
pub fn write_campaign(dir: &Path, name: &str, text: &str) -> PathBuf {
    let file = dir.join(format!("{name}.toml"));
    let base = dong_dir().join("calibrated.toml");
    std::fs::write(
        &file,
        text.replace("\"calibrated.toml\"", &format!("\"{}\"", base.display())),
    )
    .unwrap();
    file
}

/// summary.parquet of a campaign directory.
pub fn summary_rows(dir: &Path) -> geardyn::archive::Table {
    geardyn::archive::read_table(&dir.join("summary.parquet")).unwrap()
}

/// summary.parquet's rows as text, without the wall time (which differs between runs).
pub fn summary_text(dir: &Path) -> Vec<String> {
    let t = summary_rows(dir);
    (0..t.rows())
        .map(|i| {
            t.names
                .iter()
                .zip(&t.columns)
                .filter(|(n, _)| *n != "wall_time_s")
                .map(|(_, c)| c.text(i))
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}
