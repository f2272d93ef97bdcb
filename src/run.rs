//! One run end to end: compiled model -> simulation -> decimation -> sinks, then the run's
//! `summary.json`. The summary is written last, so its presence marks a complete run.

use crate::metrics::RunMetrics;
use crate::model::Model;
use crate::sample::{self, Sample};
use crate::sinks::parquet::{DEFAULT_ROW_GROUP_ROWS, ParquetSink};
use crate::sinks::{Sink, atomic};
use crate::solver::Simulation;
use anyhow::Context;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub const TRAJECTORY_FILE: &str = "trajectory.parquet";
pub const SUMMARY_FILE: &str = "summary.json";

/// Output settings of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Keep every K-th recorded step in the files (metrics always use every step).
    pub every: u32,
    /// Write the trajectory files (off: summary only).
    pub trajectory: bool,
    pub row_group_rows: usize,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            every: 1,
            trajectory: true,
            row_group_rows: DEFAULT_ROW_GROUP_ROWS,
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
    if opts.trajectory {
        let path = dir.join(TRAJECTORY_FILE);
        sinks.push(Box::new(ParquetSink::create(
            &path,
            &channels,
            &file_metadata(model),
            opts.row_group_rows,
        )?));
        files.push(TRAJECTORY_FILE.to_string());
    }
    let sim = Simulation::new(model);
    let grid_step_s = sim.grid_step_s();
    let every = opts.every.max(1) as u64;
    let mut seen = 0u64;
    let mut rows = 0u64;
    let mut observer = |s: &Sample| -> Result<(), String> {
        if seen.is_multiple_of(every) {
            for sink in sinks.iter_mut() {
                sink.write(s).map_err(|e| format!("{e:#}"))?;
            }
            rows += 1;
        }
        seen += 1;
        Ok(())
    };
    let metrics = sim.run(&mut observer)?;
    for sink in sinks {
        sink.finish()?;
    }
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
