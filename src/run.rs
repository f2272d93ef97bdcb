//! One run end to end: compiled model -> simulation -> decimation -> sinks, then the run's
//! `summary.json`. The summary is written last, so its presence marks a complete run.

use crate::metrics::RunMetrics;
use crate::model::Model;
use crate::sample::{self, MeshSample, Sample};
use crate::sinks::mcap::McapSink;
use crate::sinks::parquet::{DEFAULT_ROW_GROUP_ROWS, ParquetSink};
use crate::sinks::rerun::RerunSink;
use crate::sinks::{Sink, atomic};
use crate::solver::Simulation;
use anyhow::Context;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub const TRAJECTORY_FILE: &str = "trajectory.parquet";
pub const MCAP_FILE: &str = "run.mcap";
pub const RRD_FILE: &str = "run.rrd";
pub const SUMMARY_FILE: &str = "summary.json";

/// A trajectory file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// trajectory.parquet (pandas, polars, DuckDB)
    Parquet,
    /// run.mcap (Foxglove)
    Mcap,
    /// run.rrd (the Rerun viewer)
    Rrd,
}

impl Format {
    pub const ALL: [Format; 3] = [Format::Parquet, Format::Mcap, Format::Rrd];

    pub fn file_name(self) -> &'static str {
        match self {
            Format::Parquet => TRAJECTORY_FILE,
            Format::Mcap => MCAP_FILE,
            Format::Rrd => RRD_FILE,
        }
    }
}

/// Output settings of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Keep every K-th recorded step in the files (metrics always use every step).
    pub every: u32,
    /// Trajectory formats to write (empty: summary only).
    pub formats: Vec<Format>,
    pub row_group_rows: usize,
    /// Recording id of the .rrd (default: the scenario name).
    pub recording_id: Option<String>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            every: 1,
            formats: Format::ALL.to_vec(),
            row_group_rows: DEFAULT_ROW_GROUP_ROWS,
            recording_id: None,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct RunSummary<'a> {
    pub geardyn_version: &'static str,
    pub status: &'static str,
    /// Campaign identity of the run (id, axis values), when it belongs to one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub run: Option<&'a serde_json::Value>,
    pub scenario_name: &'a str,
    /// Files written beside the summary.
    pub files: Vec<String>,
    pub rows_written: u64,
    pub every: u32,
    pub grid_step_s: f64,
    pub reference_mesh: &'a str,
    pub reference_period_s: f64,
    #[serde(rename = "output_torque_Nm")]
    pub output_torque_nm: f64,
    pub metrics: &'a RunMetrics,
    /// The full resolved scenario (overrides applied) as TOML text and as a structure.
    pub scenario_toml: &'a str,
    pub scenario: &'a crate::scenario::Scenario,
}

/// Key-value metadata stored in every trajectory file.
pub fn file_metadata(model: &Model) -> Vec<(String, String)> {
    vec![
        ("geardyn.version".into(), crate::VERSION.into()),
        (
            "geardyn.scenario_name".into(),
            model.scenario.meta.name.clone(),
        ),
        ("geardyn.scenario_toml".into(), model.resolved_toml.clone()),
    ]
}

/// Simulate `model` and write its outputs into `dir` (created if needed).
pub fn run_to_dir(model: &Model, dir: &Path, opts: &RunOptions) -> anyhow::Result<RunMetrics> {
    run_to_dir_as(model, dir, opts, None)
}

/// As [`run_to_dir`], with the run's campaign identity stored in its summary.
pub fn run_to_dir_as(
    model: &Model,
    dir: &Path,
    opts: &RunOptions,
    run: Option<&serde_json::Value>,
) -> anyhow::Result<RunMetrics> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output folder {}", dir.display()))?;
    let channels = sample::channels(model);
    let mut sinks: Vec<Box<dyn Sink>> = Vec::new();
    let mut files = Vec::new();
    let metadata = file_metadata(model);
    for &format in &opts.formats {
        let path = dir.join(format.file_name());
        sinks.push(match format {
            Format::Parquet => Box::new(ParquetSink::create(
                &path,
                &channels,
                &metadata,
                opts.row_group_rows,
            )?),
            Format::Mcap => Box::new(McapSink::create(&path, model, &metadata)?),
            Format::Rrd => {
                let id = opts.recording_id.clone();
                let id = id.unwrap_or_else(|| model.scenario.meta.name.clone());
                Box::new(RerunSink::create(&path, model, &id, opts.every)?)
            }
        });
        files.push(format.file_name().to_string());
    }
    let sim = Simulation::new(model);
    let grid_step_s = sim.grid_step_s();
    let (metrics, rows) = simulate_into(sim, sinks, model, opts.every.max(1) as u64)?;
    let summary = RunSummary {
        geardyn_version: crate::VERSION,
        status: "ok",
        run,
        scenario_name: &model.scenario.meta.name,
        files,
        rows_written: rows,
        every: opts.every.max(1),
        grid_step_s,
        reference_mesh: &model.meshes[model.reference_mesh].id,
        reference_period_s: model.reference_period_s,
        output_torque_nm: model.output_torque_nm,
        metrics: &metrics,
        scenario_toml: &model.resolved_toml,
        scenario: &model.scenario,
    };
    let json = serde_json::to_vec_pretty(&summary)?;
    atomic::write(&dir.join(SUMMARY_FILE), &json).context("cannot write summary.json")?;
    Ok(metrics)
}

/// Recorded rows travel to the sinks in blocks of this many.
const BLOCK_ROWS: usize = 1024;

/// A block of recorded rows, recycled between the simulation and the writer thread so the
/// hand-over allocates nothing once running.
struct Block {
    t: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    meshes: Vec<MeshSample>,
}

impl Block {
    fn new(model: &Model) -> Self {
        Self {
            t: Vec::with_capacity(BLOCK_ROWS),
            q: Vec::with_capacity(BLOCK_ROWS * model.n_dof),
            v: Vec::with_capacity(BLOCK_ROWS * model.n_dof),
            meshes: Vec::with_capacity(BLOCK_ROWS * model.meshes.len()),
        }
    }

    fn push(&mut self, s: &Sample) {
        self.t.push(s.t_s);
        self.q.extend_from_slice(s.q);
        self.v.extend_from_slice(s.v);
        self.meshes.extend_from_slice(s.meshes);
    }

    fn clear(&mut self) {
        self.t.clear();
        self.q.clear();
        self.v.clear();
        self.meshes.clear();
    }

    fn samples(&self, n_dof: usize, n_mesh: usize) -> impl Iterator<Item = Sample<'_>> {
        self.t.iter().enumerate().map(move |(i, &t_s)| Sample {
            t_s,
            q: &self.q[i * n_dof..(i + 1) * n_dof],
            v: &self.v[i * n_dof..(i + 1) * n_dof],
            meshes: &self.meshes[i * n_mesh..(i + 1) * n_mesh],
        })
    }
}

/// Run the simulation while a writer thread feeds the sinks, so encoding and compression
/// overlap with integration. Returns the metrics and the number of rows written.
fn simulate_into(
    sim: Simulation,
    sinks: Vec<Box<dyn Sink>>,
    model: &Model,
    every: u64,
) -> anyhow::Result<(RunMetrics, u64)> {
    if sinks.is_empty() {
        // Summaries only: no rows to hand over, no writer thread.
        return Ok((sim.run(&mut |_| Ok(()))?, 0));
    }
    let (n_dof, n_mesh) = (model.n_dof, model.meshes.len());
    let abort = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        let abort = &abort;
        let (full_tx, full_rx) = std::sync::mpsc::sync_channel::<Block>(2);
        let (empty_tx, empty_rx) = std::sync::mpsc::sync_channel::<Block>(3);
        for _ in 0..3 {
            empty_tx.send(Block::new(model)).expect("receiver alive");
        }
        let writer = scope.spawn(move || -> anyhow::Result<()> {
            let mut sinks = sinks;
            for mut block in full_rx {
                for s in block.samples(n_dof, n_mesh) {
                    for sink in sinks.iter_mut() {
                        sink.write(&s)?;
                    }
                }
                block.clear();
                // The simulation may have finished and stopped taking blocks.
                let _ = empty_tx.send(block);
            }
            if abort.load(std::sync::atomic::Ordering::Acquire) {
                // Dropping unfinished sinks removes their temporary files.
                return Ok(());
            }
            for sink in sinks {
                sink.finish()?;
            }
            Ok(())
        });
        let mut block = empty_rx.recv().expect("blocks were queued");
        let (mut seen, mut rows) = (0u64, 0u64);
        let mut observer = |s: &Sample| -> Result<(), String> {
            if seen.is_multiple_of(every) {
                block.push(s);
                rows += 1;
                if block.t.len() == BLOCK_ROWS {
                    let next = empty_rx
                        .recv()
                        .map_err(|_| "the writer stopped".to_string())?;
                    let full = std::mem::replace(&mut block, next);
                    full_tx
                        .send(full)
                        .map_err(|_| "the writer stopped".to_string())?;
                }
            }
            seen += 1;
            Ok(())
        };
        let result = sim.run(&mut observer);
        match &result {
            Ok(_) if !block.t.is_empty() => {
                let _ = full_tx.send(block);
            }
            Ok(_) => {}
            Err(_) => abort.store(true, std::sync::atomic::Ordering::Release),
        }
        drop(full_tx);
        // A writer error explains an "output failed" of the simulation: report it first.
        writer.join().expect("writer thread does not panic")?;
        Ok((result?, rows))
    })
}

/// The summary of a run that failed (invalid point, divergence): complete, so the run counts
/// as done and a resumed campaign does not retry a deterministic failure.
pub fn write_failed_summary(
    dir: &Path,
    run: &serde_json::Value,
    error: &str,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    let json = serde_json::json!({
        "geardyn_version": crate::VERSION,
        "status": "failed",
        "run": run,
        "error": error,
    });
    atomic::write(&dir.join(SUMMARY_FILE), &serde_json::to_vec_pretty(&json)?)?;
    Ok(())
}

/// Simulate without writing anything (benchmarks, tests).
pub fn simulate(model: &Model) -> anyhow::Result<RunMetrics> {
    Ok(Simulation::new(model).run(&mut |_| Ok(()))?)
}

/// The default output folder of `geardyn run`: `geardyn-out/<scenario file stem>`.
pub fn default_out_dir(scenario_path: &Path) -> PathBuf {
    let stem = scenario_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("geardyn-out").join(stem)
}
