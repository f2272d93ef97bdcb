//! Campaigns: scenario matrices run in parallel into one archive directory, resumable after a
//! crash, with one summary row per run.
//!
//! Layout of a campaign directory:
//!
//! ```text
//! DIR/campaign.toml                      the campaign file as run
//! DIR/base.toml                          its base scenario
//! DIR/manifest.json                      version, fingerprint, axes, counts, times
//! DIR/summary.parquet                    one row per completed run
//! DIR/runs/run_id=r00000/summary.json    per run; its presence marks the run complete
//! DIR/runs/run_id=r00000/trajectory.parquet
//! ```

mod definition;
mod manifest;
mod progress;
mod runner;
pub mod shard;
pub mod slurm;
mod summary;

pub use definition::{
    Axis, AxisValue, Campaign, Combine, Output, RunPoint, Spacing, expand, spaced,
};
pub use manifest::{Manifest, StatusCounts};
pub use runner::{CampaignOptions, CampaignReport, merge, run_campaign, status};
pub use shard::Shard;
pub use summary::{SUMMARY_PARQUET, write_summary_table};
