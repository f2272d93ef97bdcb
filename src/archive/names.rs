//! Every file name and metadata key of the archive, once. Nothing else spells them.

/// Per run: the trajectory, Foxglove's file, Rerun's file, and the summary written last.
pub const TRAJECTORY_FILE: &str = "trajectory.parquet";
pub const MCAP_FILE: &str = "run.mcap";
pub const RRD_FILE: &str = "run.rrd";
pub const SUMMARY_FILE: &str = "summary.json";
/// Per run: the Poincaré section (the state at every period T_e of the record).
pub const SECTION_FILE: &str = "section.parquet";
/// Per run, when continued along a sweep chain: the final state of the point.
pub const STATE_FILE: &str = "state.json";

/// Per campaign.
pub const CAMPAIGN_FILE: &str = "campaign.toml";
pub const BASE_FILE: &str = "base.toml";
pub const MANIFEST_FILE: &str = "manifest.json";
pub const SUMMARY_PARQUET: &str = "summary.parquet";
/// Every ok run's section points, with run id and axis values.
pub const SECTIONS_PARQUET: &str = "sections.parquet";
pub const CAMPAIGN_RRD: &str = "campaign.rrd";
pub const RUNS_DIR: &str = "runs";
/// Hard links to every complete run's .rrd, one folder that `rerun server -d` serves.
pub const RECORDINGS_DIR: &str = "recordings";
/// Hard links to every complete run's trajectory, a Hive tree of Parquet files alone
/// (`trajectories/run_id=r00042/trajectory.parquet`), which pandas, pyarrow, Polars and DuckDB
/// each read whole with `run_id` as a column. The run folders hold other formats beside theirs.
pub const TRAJECTORIES_DIR: &str = "trajectories";
pub const SLURM_DIR: &str = "slurm";
/// Summary-only runs' records, a journal per worker of each process ([`super::journal`]).
pub const JOURNAL_DIR: &str = "journal";
pub const JOURNAL_EXT: &str = "jsonl";

/// A journal of worker `worker` of the process tagged `owner` (`HOST-PID`), started at
/// `started_nanos` since the epoch (a pid is reused; a start time with it is not):
/// `HOST-PID-NANOS-w0.jsonl`.
pub fn journal_name(owner: &str, started_nanos: u128, worker: usize) -> String {
    format!("{owner}-{started_nanos}-w{worker}.{JOURNAL_EXT}")
}
/// Advisory lock of a campaign directory (inside it) or of a run folder (beside it).
pub const LOCK_FILE: &str = ".geardyn.lock";
/// Hidden folder of a campaign's run locks, so `runs/` holds run folders only and a script
/// that lists it sees nothing else.
pub const RUN_LOCKS_DIR: &str = ".locks";

/// Folder of a run below the campaign directory: `run_id=r00042` (hive style, so DuckDB and
/// pyarrow read `run_id` as a column).
pub fn run_dir_name(run_id: &str) -> String {
    format!("run_id={run_id}")
}

/// A run's link in [`RECORDINGS_DIR`]: `r00042.rrd` (the catalog's segment file).
pub fn recording_link(run_id: &str) -> std::path::PathBuf {
    format!("{run_id}.rrd").into()
}

/// A run's link in [`TRAJECTORIES_DIR`]: `run_id=r00042/trajectory.parquet`.
pub fn trajectory_link(run_id: &str) -> std::path::PathBuf {
    std::path::Path::new(&run_dir_name(run_id)).join(TRAJECTORY_FILE)
}

/// Key-value metadata of trajectory files (Parquet file metadata, MCAP metadata record).
pub const META_VERSION: &str = "geardyn.version";
pub const META_SCENARIO_NAME: &str = "geardyn.scenario_name";
pub const META_SCENARIO_TOML: &str = "geardyn.scenario_toml";
pub const META_RUN_FACTS: &str = "geardyn.run_facts";
pub const META_PRECISION: &str = "geardyn.precision";
/// MCAP: the metadata record's name, and the attachment with the resolved scenario.
pub const MCAP_METADATA_RECORD: &str = "geardyn.scenario";
pub const MCAP_SCENARIO_ATTACHMENT: &str = "scenario.toml";
/// section.parquet: when its points were taken (`excitation`, `mesh:<id>`).
pub const META_SECTION_CLOCK: &str = "geardyn.section_clock";
/// summary.parquet file metadata.
pub const META_CAMPAIGN: &str = "geardyn.campaign";
pub const META_FINGERPRINT: &str = "geardyn.fingerprint";
pub const META_MESHES: &str = "geardyn.meshes";
