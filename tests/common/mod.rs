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

/// A scenario of `runs/examples/`.
pub fn example_path(name: &str) -> PathBuf {
    repo().join("runs/examples").join(format!("{name}.toml"))
}

pub fn example_model(name: &str, sets: &[String]) -> Model {
    compiled_at(&example_path(name), sets).model
}

/// Load (the files it names beside it), override and compile a scenario file.
pub fn compiled_at(path: &Path, sets: &[String]) -> Compiled {
    let valid = scenario::load(path, &overrides(sets)).unwrap_or_else(|e| panic!("{e}"));
    geardyn::model::compile(valid)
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

/// Run `cmd` to its end, which must come within `limit` (a hang guard, not a timing: a
/// command still running then is killed and the test fails with its stderr).
pub fn output_within(mut cmd: Command, limit: std::time::Duration) -> Output {
    use std::process::Stdio;
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "hung: {cmd:?} ran over {limit:?}\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.wait_with_output().unwrap()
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
    compiled_at(&scenario_path(name), sets)
}

/// The rectangular wave of a mesh (a test of wave meshes asks for one).
pub fn wave(m: &geardyn::model::MeshModel) -> &geardyn::model::law::WaveLaw {
    match &m.law {
        geardyn::model::ForceLaw::Wave(w) => w,
        other => panic!("mesh {}: not a rectangular wave: {other:?}", m.common.id),
    }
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
    columns(model, &[channel]).swap_remove(0)
}

/// Simulate and keep these channels (by name) of every recorded step, one vector each.
pub fn columns(model: &Model, channels: &[&str]) -> Vec<Vec<f64>> {
    let layout = geardyn::sample::ChannelLayout::of(model);
    let sources: Vec<_> = channels
        .iter()
        .map(|c| {
            layout
                .by_name(c)
                .unwrap_or_else(|| panic!("no channel {c}"))
                .source
        })
        .collect();
    let mut out = vec![Vec::new(); channels.len()];
    geardyn::solver::Simulation::new(model)
        .unwrap()
        .run(&mut |s: &geardyn::sample::Sample| {
            for (o, src) in out.iter_mut().zip(&sources) {
                o.push(s.value(*src));
            }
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
        sets.push(format!("meshes.{}.k_single_N_m={k:e}", m.common.id));
        sets.push(format!("meshes.{}.k_double_N_m={k:e}", m.common.id));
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

/// `geardyn campaign run FILE --out OUT --quiet EXTRA...`.
pub fn campaign_run(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "campaign",
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend(extra);
    geardyn(&args)
}

/// summary.parquet of a campaign directory.
pub fn summary_rows(dir: &Path) -> geardyn::archive::Table {
    geardyn::archive::read_table(&dir.join("summary.parquet")).unwrap()
}

/// summary.parquet's rows as text, without the wall time (which differs between runs).
pub fn summary_text(dir: &Path) -> Vec<String> {
    table_text(&summary_rows(dir))
}

/// The rows of a campaign's sections.parquet as text.
pub fn sections_text(dir: &Path) -> Vec<String> {
    table_text(&geardyn::archive::read_table(&dir.join("sections.parquet")).unwrap())
}

/// The rows of a table as text, without the wall time (which differs between any two runs).
pub fn table_text(t: &geardyn::archive::Table) -> Vec<String> {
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

/// Largest |Kv_rk4 - Kv_dp5| over the recorded samples of `mesh` (of the model `make` builds
/// from `--set`s), leaving out samples next to
/// a contact change in either run: there the force jumps by the damping term (about 0.08 in Kv)
/// and a sample a few ns either side of the change differs by that much in any two solutions.
pub fn max_kv_difference(make: &dyn Fn(&[String]) -> Model, sets: &[&str], mesh: &str) -> f64 {
    let rk = s(sets);
    let mut dp = rk.clone();
    dp.extend(s(&[
        "solver.integrator=\"dopri5\"",
        "solver.rtol=1e-9",
        "solver.atol=1e-13",
    ]));
    let kv = |sets: &[String]| series(&make(sets), &format!("{mesh}_kv"));
    let contact = |sets: &[String]| series(&make(sets), &format!("{mesh}_contact"));
    let (a, b) = (kv(&rk), kv(&dp));
    let (ca, cb) = (contact(&rk), contact(&dp));
    assert_eq!(a.len(), b.len());
    let steady = |i: usize| {
        let lo = i.saturating_sub(1);
        let hi = (i + 1).min(a.len() - 1);
        (lo..=hi).all(|j| ca[j] == ca[i] && cb[j] == ca[i])
    };
    (0..a.len())
        .filter(|&i| steady(i))
        .map(|i| (a[i] - b[i]).abs())
        .fold(0.0, f64::max)
}

/// Width and height of a PNG file, from its signature and IHDR chunk (the first 24 bytes:
/// signature, chunk length, `IHDR`, width and height big-endian); panics if it is no PNG.
pub fn png_size(path: &Path) -> (u32, u32) {
    const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.len() >= 24 && bytes[..8] == SIGNATURE && &bytes[12..16] == b"IHDR",
        "{}: not a PNG file",
        path.display()
    );
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

/// Start `geardyn campaign run FILE --out OUT --quiet --jobs 2`, kill it with SIGKILL as soon
/// as `done()` (the runs it completed, as the archive shows them) reaches `at_least` (waiting
/// at most `limit`; see [`wait_until`]), and return `done()` after the kill.
pub fn campaign_killed_after(
    file: &Path,
    out: &Path,
    at_least: usize,
    limit: std::time::Duration,
    done: impl Fn() -> usize,
) -> usize {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_geardyn"))
        .args(["campaign", "run"])
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--jobs", "2"])
        .spawn()
        .unwrap();
    wait_until(&format!("{at_least} complete runs"), limit, || {
        done() >= at_least
    });
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    done()
}

/// Wait until `ready` holds (a state another process makes observable: a folder, a file), at
/// most `limit` (a hang fails the test), never for a fixed time.
pub fn wait_until(what: &str, limit: std::time::Duration, ready: impl Fn() -> bool) {
    let t0 = std::time::Instant::now();
    while !ready() {
        assert!(t0.elapsed() < limit, "waited {limit:?} for {what}");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}
