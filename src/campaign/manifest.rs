//! `manifest.json`: what made a campaign directory, and how far it got.

use super::definition::{Axis, Campaign};
use serde::{Deserialize, Serialize};

pub const MANIFEST_FILE: &str = "manifest.json";

/// The rerun crate geardyn writes .rrd files with (pinned in Cargo.toml).
pub const RERUN_SDK_VERSION: &str = "0.36.3";

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct StatusCounts {
    pub ok: usize,
    pub failed: usize,
    pub missing: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Manifest {
    pub geardyn_version: String,
    pub campaign: String,
    pub description: String,
    /// SHA-256 of base scenario, constant overrides and axes: a directory is resumed only by
    /// the campaign that made it.
    pub fingerprint: String,
    pub combine: String,
    pub axes: Vec<AxisInfo>,
    pub run_count: usize,
    /// First and last run id.
    pub run_ids: [String; 2],
    pub started: String,
    pub ended: Option<String>,
    pub status: StatusCounts,
    pub formats: Vec<crate::run::Format>,
    pub every: u32,
    /// Viewer compatibility: .rrd files open in the Rerun viewer of this version (and the next minor).
    pub rerun_sdk_version: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AxisInfo {
    pub name: String,
    pub keys: Vec<String>,
    pub values: Vec<serde_json::Value>,
}

impl Manifest {
    pub fn new(c: &Campaign, started: String) -> Self {
        Self {
            geardyn_version: crate::VERSION.into(),
            campaign: c.name.clone(),
            description: c.description.clone(),
            fingerprint: c.fingerprint.clone(),
            combine: format!("{:?}", c.combine).to_lowercase(),
            axes: c.axes.iter().map(axis_info).collect(),
            run_count: c.points.len(),
            run_ids: [
                c.points.first().map(|p| p.id.clone()).unwrap_or_default(),
                c.points.last().map(|p| p.id.clone()).unwrap_or_default(),
            ],
            started,
            ended: None,
            status: StatusCounts {
                missing: c.points.len(),
                ..Default::default()
            },
            formats: c.output.formats.clone(),
            every: c.output.every,
            rerun_sdk_version: RERUN_SDK_VERSION.into(),
        }
    }
}

fn axis_info(a: &Axis) -> AxisInfo {
    AxisInfo {
        name: a.name.clone(),
        keys: a.keys.clone(),
        values: a
            .values
            .iter()
            .map(|v| serde_json::to_value(v).expect("axis values serialise"))
            .collect(),
    }
}

pub fn now_rfc3339() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}
