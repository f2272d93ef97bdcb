//! Campaigns: scenario matrices run in parallel into one archive directory, resumable after a
//! crash, with one summary row per run.
//!
//! Layout of a campaign directory (names in [`crate::archive::names`]):
//!
//! ```text
//! DIR/campaign.toml                      the campaign file as run
//! DIR/base.toml                          its base scenario
//! DIR/manifest.json                      version, fingerprint, axes, output settings, counts, times
//! DIR/summary.parquet                    one row per completed run
//! DIR/runs/run_id=r00000/summary.json    per run; its presence marks the run complete
//! DIR/runs/run_id=r00000/trajectory.parquet  run.mcap  run.rrd
//! DIR/journal/HOST-PID-NANOS-w0.jsonl    summary-only runs instead: a line each, per worker
//! DIR/recordings/r00000.rrd              hard links: the campaign as one Rerun dataset
//! ```

mod definition;
pub mod overview;
pub mod random;
mod runner;
pub mod shard;
pub mod slurm;
pub mod store;
pub mod summary;

pub use definition::{
    Axis, Campaign, Combine, Continuation, Direction, MAX_RUNS, Output, RunPoint, Spacing, expand,
    spaced,
};
pub use runner::{
    CampaignOptions, CampaignReport, Merged, failed_runs, merge, read_archive, run_campaign,
    status, worker_count, write_definition,
};
pub use shard::Shard;
