//! `summary.json`: the typed record of one run, written last (its presence marks a complete
//! run) and read back by one reader, [`read_run_summary`], everywhere (runner, merge, status,
//! query).
//!
//! In a campaign the record stays small (under 3 KB for the Dong train): it holds the run's
//! overrides and axis values and the fingerprint of `base.toml`, not the resolved scenario,
//! which is `base.toml` with those overrides applied (`geardyn campaign scenario DIR RUN`).

use super::names::SUMMARY_FILE;
use crate::error::{ArchiveError, OutputError};
use crate::metrics::RunMetrics;
use indexmap::IndexMap;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A summary.json larger than this is not one geardyn wrote.
pub const MAX_SUMMARY_BYTES: u64 = 16 << 20;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    Ok,
    /// An invalid point or a divergence: a result, not retried on resume.
    Failed,
}

impl RunStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::Failed => "failed",
        }
    }
}

/// One axis value, typed so the summary table gets a typed column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AxisValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
}

impl AxisValue {
    pub fn from_toml(v: &toml::Value) -> Option<Self> {
        Some(match v {
            toml::Value::Boolean(b) => Self::Bool(*b),
            toml::Value::Integer(i) => Self::Int(*i),
            toml::Value::Float(f) => Self::Float(*f),
            toml::Value::String(s) => Self::Str(s.clone()),
            _ => return None,
        })
    }

    pub fn to_toml_edit(&self) -> toml_edit::Value {
        match self {
            Self::Bool(b) => (*b).into(),
            Self::Int(i) => (*i).into(),
            Self::Float(f) => (*f).into(),
            Self::Str(s) => s.as_str().into(),
        }
    }

    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Self::Int(i) => Some(*i as f64),
            Self::Float(f) => Some(*f),
            _ => None,
        }
    }

    /// As a user would write it: 8, 0.5, true, text.
    pub fn text(&self) -> String {
        match self {
            Self::Bool(b) => b.to_string(),
            Self::Int(i) => i.to_string(),
            Self::Float(f) => format!("{f}"),
            Self::Str(s) => s.clone(),
        }
    }
}

/// Which campaign point a run is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunIdentity {
    pub campaign: String,
    pub run_id: String,
    /// Axis name -> value at this point, in axis order.
    pub params: IndexMap<String, AxisValue>,
    /// Every override applied to base.toml, `key=value`, constants first.
    pub overrides: Vec<String>,
    /// SHA-256 of the campaign's base.toml.
    pub base_fingerprint: String,
    /// Continuation sweeps: the direction of the point's chain.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<super::manifest::Direction>,
}

/// The scenario a run used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioRef {
    pub name: String,
    /// SHA-256 of the resolved scenario text.
    pub fingerprint: String,
    /// The resolved scenario, for a run outside a campaign.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub toml: Option<String>,
}

/// Facts of the compiled model that readers need, so no reader compiles a model again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFacts {
    pub reference_mesh: String,
    pub reference_period_s: f64,
    pub grid_step_s: f64,
    /// Present when the grid took more steps than the scenario asks: RK4's stability limit
    /// on the highest mode (absent: the scenario's `solver.steps_per_mesh_period`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stable_grid: Option<StableGrid>,
    pub input_shaft_hz: f64,
    #[serde(rename = "output_torque_Nm")]
    pub output_torque_nm: f64,
    /// Common period of all excitations in reference-mesh cycles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excitation_period_cycles: Option<u64>,
    /// Stored as a table: column names once, a row per mesh.
    #[serde(with = "crate::rows")]
    pub meshes: Vec<MeshFacts>,
    /// Where the inputs leave a stiffness method's validity (ISO 6336, fillet polynomials).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// A grid finer than asked, and why.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StableGrid {
    pub steps_per_mesh_period: u64,
    pub requested: u64,
    pub highest_mode_hz: f64,
}

impl StableGrid {
    pub fn of(grid: &crate::model::Grid) -> Option<Self> {
        match grid.choice {
            crate::model::StepChoice::Requested => None,
            crate::model::StepChoice::Stability {
                requested,
                highest_mode_hz,
            } => Some(Self {
                steps_per_mesh_period: grid.steps_per_mesh_period,
                requested,
                highest_mode_hz,
            }),
        }
    }
}

impl crate::rows::Row for MeshFacts {
    type Values = (String, u32, f64, f64);

    fn columns() -> Vec<&'static str> {
        vec!["id", "stage", "mesh_hz", "static_force_n"]
    }

    fn to_values(&self) -> Self::Values {
        let Self {
            id,
            stage,
            mesh_hz,
            static_force_n,
        } = self;
        (id.clone(), *stage, *mesh_hz, *static_force_n)
    }

    fn from_values((id, stage, mesh_hz, static_force_n): Self::Values) -> Self {
        Self {
            id,
            stage,
            mesh_hz,
            static_force_n,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct MeshFacts {
    pub id: String,
    pub stage: u32,
    pub mesh_hz: f64,
    pub static_force_n: f64,
}

impl RunFacts {
    /// (stage, mesh frequency) per stage, ascending.
    pub fn stage_mesh_hz(&self) -> Vec<(u32, f64)> {
        let mut out: Vec<(u32, f64)> = Vec::new();
        for m in &self.meshes {
            if !out.iter().any(|(s, _)| *s == m.stage) {
                out.push((m.stage, m.mesh_hz));
            }
        }
        out.sort_by_key(|(s, _)| *s);
        out
    }
}

/// What a run wrote beside its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputInfo {
    pub files: Vec<String>,
    pub rows_written: u64,
    pub every: u32,
    pub precision: crate::archive::format::Precision,
    /// CRC-32 (IEEE, hex) of each file as written: readers verify it, so a damaged file is an
    /// error, not garbage (parquet-rs 58 writes no page checksums of its own).
    #[serde(default, skip_serializing_if = "IndexMap::is_empty")]
    pub crc32: IndexMap<String, String>,
}

/// The record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSummary {
    pub geardyn_version: String,
    pub status: RunStatus,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<RunIdentity>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<ScenarioRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub facts: Option<RunFacts>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<OutputInfo>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<RunMetrics>,
    /// A point of a continuation chain (or a run given `--start-state`): how it started and the
    /// state it ended in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chain: Option<super::chain_state::ChainLinks>,
}

/// A summary geardyn would not have written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum IncompleteSummary {
    #[error("status ok without metrics, facts or output")]
    OkWithoutResults,
    #[error("status failed without an error")]
    FailedWithoutError,
}

impl RunSummary {
    /// The record of a failed run.
    pub fn failed(run: Option<RunIdentity>, error: String) -> Self {
        Self {
            geardyn_version: crate::VERSION.into(),
            status: RunStatus::Failed,
            error: Some(error),
            run,
            scenario: None,
            facts: None,
            output: None,
            metrics: None,
            chain: None,
        }
    }

    /// An ok run has facts, output and metrics; a failed one an error. Anything else is not a
    /// record geardyn wrote.
    pub(crate) fn check(&self) -> Result<(), IncompleteSummary> {
        match self.status {
            RunStatus::Ok
                if self.metrics.is_none() || self.facts.is_none() || self.output.is_none() =>
            {
                Err(IncompleteSummary::OkWithoutResults)
            }
            RunStatus::Failed if self.error.is_none() => Err(IncompleteSummary::FailedWithoutError),
            _ => Ok(()),
        }
    }

    /// Write `dir/summary.json` atomically (compact JSON: it is read by programs).
    pub fn write(&self, dir: &Path) -> Result<(), OutputError> {
        let path = dir.join(SUMMARY_FILE);
        let json = serde_json::to_vec(self).map_err(|e| OutputError::new(&path, e))?;
        crate::archive::atomic::write(&path, &json)
    }

    pub fn mesh_ids(&self) -> Vec<&str> {
        self.facts
            .iter()
            .flat_map(|f| f.meshes.iter().map(|m| m.id.as_str()))
            .collect()
    }
}

/// The summary of the run in `dir`: None if there is none yet, an error if it is unreadable or
/// not a record geardyn wrote.
pub fn read_run_summary(dir: &Path) -> Result<Option<RunSummary>, ArchiveError> {
    let path = dir.join(SUMMARY_FILE);
    let meta = match std::fs::metadata(&path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(ArchiveError::io(&path, &e)),
    };
    let summary: RunSummary =
        super::read_bounded_json(&path, meta.len(), MAX_SUMMARY_BYTES, "run summary")?;
    summary
        .check()
        .map_err(|m| ArchiveError::invalid(&path, format!("not a geardyn run summary: {m}")))?;
    Ok(Some(summary))
}
