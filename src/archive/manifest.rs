//! `manifest.json`: what made a campaign directory, with which output settings, and how far it
//! got. The typed record and its one reader.

use super::names::MANIFEST_FILE;
use super::run_summary::AxisValue;
use crate::error::{ArchiveError, OutputError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The rerun crate geardyn writes .rrd files with (pinned in Cargo.toml).
pub const RERUN_SDK_VERSION: &str = "0.36.3";

/// A fingerprint is a SHA-256 in hex.
pub const FINGERPRINT_HEX_LEN: usize = 64;

#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct StatusCounts {
    pub ok: usize,
    pub failed: usize,
    pub missing: usize,
}

/// Output settings of a campaign: a resume must use the same, or the manifest would describe
/// files the runs do not have.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputSettings {
    pub formats: Vec<crate::archive::format::Format>,
    pub every: u32,
    pub precision: crate::archive::format::Precision,
}

/// How axes combine: every combination (grid, first axis slowest) or element by element (zip).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Combine {
    #[default]
    Grid,
    Zip,
}

/// A continuation axis: each point starts from the final state of the previous point of its
/// chain, in the direction(s) given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Continuation {
    Up,
    Down,
    Both,
}

/// The direction of one chain along a continuation axis (a run summary's and a summary
/// table's `direction`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Up,
    Down,
}

impl Direction {
    pub const ALL: [Direction; 2] = [Direction::Up, Direction::Down];

    /// The name in a summary's `direction` column and a run summary (its serde name).
    pub fn name(self) -> String {
        crate::vocab::serde_name(&self)
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.name() == name)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AxisInfo {
    pub name: String,
    pub keys: Vec<String>,
    pub values: Vec<AxisValue>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuation: Option<Continuation>,
    /// A random axis: how its values were drawn (they are `values`, stored as drawn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random: Option<RandomAxis>,
}

/// The distribution a random axis draws from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "name", rename_all = "lowercase", deny_unknown_fields)]
pub enum Distribution {
    /// Gaussian with this mean and standard deviation (`std` > 0).
    Normal { mean: f64, std: f64 },
    /// Uniform on [from, to) (`from` < `to`).
    Uniform { from: f64, to: f64 },
}

/// A random axis: `samples` draws from `distribution`, reproducible from `seed` (and the axis
/// name, which picks the generator's stream: two axes with one seed draw independently).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomAxis {
    pub distribution: Distribution,
    pub samples: u32,
    pub seed: u64,
}

/// Mesh ids and stages of the base scenario (query reads them; it compiles no model).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeshInfo {
    pub id: String,
    pub stage: u32,
    /// Mesh frequency in orders of the input shaft (absent in archives before geardyn stored
    /// it: their sweeps get no resonance marks).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_orders: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub geardyn_version: String,
    pub campaign: String,
    pub description: String,
    /// SHA-256 of base scenario, constant overrides and axes: a directory is resumed only by
    /// the campaign that made it.
    pub fingerprint: String,
    /// SHA-256 of base.toml (what every run summary names).
    pub base_fingerprint: String,
    pub combine: Combine,
    pub axes: Vec<AxisInfo>,
    pub meshes: Vec<MeshInfo>,
    /// Linearised modes of the base scenario with the campaign's constant settings: sweep
    /// plots mark where a mesh harmonic meets one (`geardyn modes` lists the same).
    #[serde(default)]
    pub modes: Vec<crate::model::modes::Mode>,
    /// Read from archives before `modes` replaced it, never written.
    #[serde(default, skip_serializing, rename = "natural_frequencies_hz")]
    pub legacy_natural_frequencies_hz: Vec<f64>,
    pub run_count: usize,
    /// First and last run id.
    pub run_ids: [String; 2],
    pub started: String,
    pub ended: Option<String>,
    pub status: StatusCounts,
    pub output: OutputSettings,
    /// Viewer compatibility: .rrd files open in the Rerun viewer of this version (and the next minor).
    pub rerun_sdk_version: String,
}

impl Manifest {
    pub fn write(&self, dir: &Path) -> Result<(), OutputError> {
        let path = dir.join(MANIFEST_FILE);
        let json = serde_json::to_vec_pretty(self).map_err(|e| OutputError::new(&path, e))?;
        crate::archive::atomic::write(&path, &json)
    }

    /// The first 12 digits of the fingerprint, for messages.
    pub fn short_fingerprint(&self) -> &str {
        self.fingerprint.get(..12).unwrap_or(&self.fingerprint)
    }
}

/// The manifest of the campaign directory `dir`.
pub fn read_manifest(dir: &Path) -> Result<Manifest, ArchiveError> {
    let path = dir.join(MANIFEST_FILE);
    let bytes = std::fs::read(&path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            ArchiveError::not_found(
                dir,
                format!("not a campaign directory (no {MANIFEST_FILE})"),
            )
        } else {
            ArchiveError::io(&path, &e)
        }
    })?;
    let m: Manifest = serde_json::from_slice(&bytes)
        .map_err(|e| {
            ArchiveError::invalid(
                &path,
                format!("not a geardyn manifest: {e} (`geardyn campaign merge` rebuilds it from campaign.toml, base.toml and the runs)"),
            )
        })?;
    let hex = |s: &str| s.len() == FINGERPRINT_HEX_LEN && s.bytes().all(|b| b.is_ascii_hexdigit());
    if !hex(&m.fingerprint) || !hex(&m.base_fingerprint) {
        return Err(ArchiveError::invalid(
            &path,
            "not a geardyn manifest: a fingerprint is not 64 hex digits",
        ));
    }
    Ok(m)
}

pub fn now_rfc3339() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}
