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

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AxisInfo {
    pub name: String,
    pub keys: Vec<String>,
    pub values: Vec<AxisValue>,
    /// `up`, `down` or `both` for a continuation axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuation: Option<String>,
}

/// Mesh ids and stages of the base scenario (query reads them; it compiles no model).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeshInfo {
    pub id: String,
    pub stage: u32,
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
    pub combine: String,
    pub axes: Vec<AxisInfo>,
    pub meshes: Vec<MeshInfo>,
    /// Linearised natural frequencies of the base scenario [Hz] (sweep plots mark them).
    #[serde(default)]
    pub natural_frequencies_hz: Vec<f64>,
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
        .map_err(|e| ArchiveError::invalid(&path, format!("not a geardyn manifest: {e}")))?;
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
