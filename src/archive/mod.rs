//! The archive on disk: one owner per format. File names and metadata keys ([`names`]), the
//! typed records of a run ([`run_summary`]) and a campaign ([`manifest`]) with their one reader
//! each, directory ownership ([`dirs`]), and the Parquet readers ([`table`]).

pub mod atomic;
pub mod chain_state;
pub mod checksum;
pub mod dirs;
pub mod format;
pub mod journal;
pub mod links;
pub mod manifest;
pub mod names;
pub mod run_summary;
pub mod section;
pub mod table;

pub use manifest::{Distribution, Manifest, RandomAxis, StatusCounts, read_manifest};
pub use run_summary::{AxisValue, RunStatus, RunSummary, read_run_summary};
pub use table::{
    Column, Signals, Table, Window, read_signals, read_table, trajectory_columns, trajectory_path,
};

use crate::error::ArchiveError;
use std::path::{Path, PathBuf};

/// A JSON record of `len` bytes (from its metadata) at `path`, refused above `max` bytes (a
/// file that size is not one of ours, and reading it whole would be the attack).
fn read_bounded_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    len: u64,
    max: u64,
    what: &str,
) -> Result<T, ArchiveError> {
    Ok(read_bounded_json_bytes(path, len, max, what)?.0)
}

/// [`read_bounded_json`], with the bytes it parsed (to fingerprint them).
fn read_bounded_json_bytes<T: serde::de::DeserializeOwned>(
    path: &Path,
    len: u64,
    max: u64,
    what: &str,
) -> Result<(T, Vec<u8>), ArchiveError> {
    if len > max {
        return Err(ArchiveError::invalid(
            path,
            format!("{len} bytes: not a geardyn {what}"),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| ArchiveError::io(path, &e))?;
    let value = serde_json::from_slice(&bytes)
        .map_err(|e| ArchiveError::invalid(path, format!("not a geardyn {what}: {e}")))?;
    Ok((value, bytes))
}

/// What a path on the command line points at.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A campaign directory (manifest.json, summary.parquet).
    Campaign(PathBuf),
    /// A run directory (summary.json, maybe trajectory.parquet).
    Run(PathBuf),
}

pub fn classify(path: &Path) -> Result<Target, ArchiveError> {
    if !path.exists() {
        return Err(ArchiveError::not_found(path, "no such file or directory"));
    }
    if path.is_dir() && path.join(names::MANIFEST_FILE).exists() {
        return Ok(Target::Campaign(path.to_path_buf()));
    }
    if path.is_dir()
        && (path.join(names::SUMMARY_FILE).exists() || path.join(names::TRAJECTORY_FILE).exists())
    {
        return Ok(Target::Run(path.to_path_buf()));
    }
    if path.is_file()
        && path
            .file_name()
            .is_some_and(|n| n == names::TRAJECTORY_FILE)
    {
        return Ok(Target::Run(
            path.parent().unwrap_or(Path::new(".")).to_path_buf(),
        ));
    }
    Err(ArchiveError::invalid(
        path,
        "neither a campaign directory (with manifest.json) nor a run directory (with summary.json or trajectory.parquet)",
    ))
}

/// How far one run of a campaign got.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Complete: its summary is readable and belongs to this point.
    Done(std::sync::Arc<RunSummary>),
    /// To be (re)done; `reason` says why if there is something there (a corrupt or foreign
    /// summary).
    NotDone { reason: Option<String> },
}

/// Why a readable run summary is not the one a campaign point expects.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ForeignRun {
    #[error("belongs to run {0}")]
    OtherRun(String),
    #[error("was made with other overrides or another base scenario")]
    OtherInputs,
    #[error("names no campaign run")]
    NoCampaignRun,
}

impl RunState {
    pub fn is_done(&self) -> bool {
        matches!(self, RunState::Done(_))
    }

    /// Read the run in `dir`; `belongs` checks that a readable summary is this point's.
    pub fn of(dir: &Path, belongs: impl Fn(&RunSummary) -> Result<(), ForeignRun>) -> Self {
        match read_run_summary(dir) {
            Ok(None) => RunState::NotDone { reason: None },
            Ok(Some(s)) => match belongs(&s) {
                Ok(()) => RunState::Done(std::sync::Arc::new(s)),
                Err(why) => RunState::NotDone {
                    reason: Some(format!(
                        "{}: {why}",
                        dir.join(names::SUMMARY_FILE).display()
                    )),
                },
            },
            Err(e) => RunState::NotDone {
                reason: Some(e.to_string()),
            },
        }
    }
}
