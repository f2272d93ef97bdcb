//! One run end to end: compiled model -> simulation -> decimation -> sinks, then the run's
//! `summary.json`. The summary is written last, so its presence marks a complete run; the
//! whole folder is built as a new generation beside the old one and swapped in when complete,
//! so a folder never mixes the files of two runs.

use crate::archive::chain_state::{ChainLinks, ChainStart, ChainState};
use crate::archive::dirs::{self, DirLock, Generation, LockMode};
use crate::archive::format::{Format, Precision};
use crate::archive::names::{
    BASE_FILE, MANIFEST_FILE, MCAP_FILE, META_PRECISION, META_RUN_FACTS, META_SCENARIO_NAME,
    META_SCENARIO_TOML, META_VERSION, RRD_FILE, SECTION_FILE, STATE_FILE, SUMMARY_FILE,
    TRAJECTORY_FILE,
};
use crate::archive::run_summary::{
    MeshFacts, OutputInfo, RunFacts, RunIdentity, RunStatus, RunSummary, ScenarioRef,
};
use crate::error::{ArchiveError, ArchiveErrorKind, Error, OutputError};
use crate::metrics::RunMetrics;
use crate::model::{Compiled, Model};
use crate::sample::{ChannelLayout, MeshSample, Sample};
use crate::scenario::Provenance;
use crate::sinks::mcap::McapSink;
use crate::sinks::parquet::{DEFAULT_ROW_GROUP_ROWS, ParquetSink};

use crate::rerun::{RecordingInfo, RerunSink};
use crate::response::Section;
use crate::sinks::{RunEnd, Sink, SinkContext};
use crate::solver::{RunError, SimError, Simulation};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender};
use std::time::Duration;

/// Output settings of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Keep every K-th recorded step in the files (metrics always use every step).
    pub every: u32,
    /// Trajectory formats to write (empty: summary only).
    pub formats: Vec<Format>,
    pub precision: Precision,
    pub row_group_rows: usize,
    /// How the .rrd names itself (default: the scenario name).
    pub recording: Option<RecordingInfo>,
    /// Stream the recording to a viewer too (`--connect` / `--spawn`).
    pub live: Option<crate::rerun::Live>,
    /// How the .rrd groups channels into entities (the default; the other for comparisons).
    pub rrd_layout: crate::rerun::view::SeriesLayout,
    /// Store the scenario (name, fingerprint, resolved text) in the summary: standalone runs; a
    /// campaign run stores its overrides and the base's fingerprint instead.
    pub embed_scenario: bool,
    /// Along a continuation chain (or from `--start-state`): how the run starts. Such a run
    /// stores its final state (`state.json`) for the next point, and records both in its
    /// summary.
    pub chain: Option<ChainStart>,
    /// Integration steps allowed (`--limit-steps` of a single run): the integrator stops
    /// beyond, whatever the estimate said.
    pub step_limit: Option<u64>,
    /// Show the run's progress on stderr when it is a terminal and the run lasts
    /// ([`crate::progress::RunBar`]); a campaign shows its own bar instead.
    pub progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            every: 1,
            formats: Format::ALL.to_vec(),
            precision: Precision::F64,
            row_group_rows: DEFAULT_ROW_GROUP_ROWS,
            recording: None,
            live: None,
            rrd_layout: crate::rerun::view::SeriesLayout::PerQuantity,
            embed_scenario: true,
            chain: None,
            step_limit: None,
            progress: false,
        }
    }
}

/// Derived facts of a model (stored in the summary and the file metadata).
pub fn facts(model: &Model) -> RunFacts {
    RunFacts {
        reference_mesh: model.meshes[model.reference_mesh].common.id.clone(),
        reference_period_s: model.reference_period_s,
        grid_step_s: model.grid_step_s(),
        stable_grid: crate::archive::run_summary::StableGrid::of(&model.grid),
        input_shaft_hz: model.gears[model.input_gear].speed_rad_s / std::f64::consts::TAU,
        output_torque_nm: model.output_torque_nm,
        excitation_period_cycles: model.excitation_period_cycles,
        meshes: model
            .meshes
            .iter()
            .map(|m| MeshFacts {
                id: m.common.id.clone(),
                stage: m.common.stage,
                mesh_hz: 1.0 / m.common.period_s,
                static_force_n: m.common.static_force_n,
            })
            .collect(),
        warnings: model.warnings.clone(),
    }
}

/// Key-value metadata stored in every trajectory file.
pub fn file_metadata(
    model: &Model,
    provenance: &Provenance,
    precision: Precision,
) -> Vec<(String, String)> {
    vec![
        (META_VERSION.into(), crate::VERSION.into()),
        (META_SCENARIO_NAME.into(), provenance.name.clone()),
        (META_SCENARIO_TOML.into(), provenance.resolved_toml.clone()),
        (
            META_RUN_FACTS.into(),
            serde_json::to_string(&facts(model)).unwrap_or_default(),
        ),
        (
            META_PRECISION.into(),
            serde_json::to_value(precision)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default(),
        ),
    ]
}

/// Simulate and write every output into `dir` (an empty folder: a new generation). Returns the
/// summary written last. A physics failure returns `Error::Simulation` and leaves the files
/// half made: the caller discards the generation.
pub fn write_run(
    compiled: &Compiled,
    dir: &Path,
    opts: &RunOptions,
    identity: Option<RunIdentity>,
) -> Result<RunSummary, Error> {
    let Compiled { model, provenance } = compiled;
    let layout = ChannelLayout::of(model);
    let ctx = SinkContext {
        model,
        layout: &layout,
        provenance,
        metadata: file_metadata(model, provenance, opts.precision),
        precision: opts.precision,
    };
    let sinks = create_sinks(dir, &ctx, opts)?;
    let sim = start_simulation(model, opts, &provenance.name)?;
    let Simulated {
        metrics,
        rows,
        end_state,
        section,
    } = simulate_into(sim, sinks, model, opts.every.max(1) as u64)?;
    let chain = match &opts.chain {
        Some(start) => Some(ChainLinks {
            origin: start.origin(),
            end_state_sha256: Some(
                chain_state(model, identity.as_ref(), &metrics, end_state).write(dir)?,
            ),
        }),
        None => None,
    };
    if let Some(section) = &section {
        let meshes: Vec<&str> = model.meshes.iter().map(|m| m.common.id.as_str()).collect();
        crate::archive::section::write_section(
            dir,
            section,
            &meshes,
            &crate::archive::section::section_metadata(&model_section_clock(compiled)),
        )?;
    }
    let crc32 = checksums(dir, &opts.formats)?;
    let summary = ok_summary(compiled, opts, identity, metrics, rows, crc32, chain);
    summary.write(dir)?;
    Ok(summary)
}

/// A summary-only run with no file at all: its summary and its Poincaré section, which a
/// campaign appends to its journal ([`crate::archive::journal`]). Not for a chain point,
/// which stores its final state for the next (`opts.chain` must be None, `opts.formats`
/// empty).
pub fn summarize_run(
    compiled: &Compiled,
    opts: &RunOptions,
    identity: Option<RunIdentity>,
) -> Result<(RunSummary, Option<Section>), Error> {
    debug_assert!(opts.formats.is_empty() && opts.chain.is_none());
    let model = &compiled.model;
    let sim = start_simulation(model, opts, &compiled.provenance.name)?;
    let Simulated {
        metrics, section, ..
    } = simulate_into(sim, Vec::new(), model, 1)?;
    let summary = ok_summary(
        compiled,
        opts,
        identity,
        metrics,
        0,
        Default::default(),
        None,
    );
    Ok((summary, section))
}

/// The summary of a run that completed.
fn ok_summary(
    compiled: &Compiled,
    opts: &RunOptions,
    identity: Option<RunIdentity>,
    metrics: RunMetrics,
    rows: u64,
    crc32: indexmap::IndexMap<String, String>,
    chain: Option<ChainLinks>,
) -> RunSummary {
    let Compiled { model, provenance } = compiled;
    RunSummary {
        geardyn_version: crate::VERSION.into(),
        status: RunStatus::Ok,
        error: None,
        run: identity,
        // A campaign run is identified by its overrides and base fingerprint instead (its
        // scenario is base.toml with those overrides), which keeps its summary small.
        scenario: opts.embed_scenario.then(|| ScenarioRef {
            name: provenance.name.clone(),
            fingerprint: provenance.fingerprint.clone(),
            toml: Some(provenance.resolved_toml.clone()),
        }),
        facts: Some(facts(model)),
        output: Some(OutputInfo {
            files: opts
                .formats
                .iter()
                .map(|f| f.file_name().to_string())
                .collect(),
            rows_written: rows,
            every: opts.every.max(1),
            precision: opts.precision,
            crc32,
        }),
        metrics: Some(metrics),
        chain,
    }
}

/// The simulation as `opts` starts it: at rest or from a chain state, within its step limit,
/// with a progress bar labelled `name` if asked.
fn start_simulation<'m>(
    model: &'m Model,
    opts: &RunOptions,
    name: &str,
) -> Result<Simulation<'m>, Error> {
    let start = match &opts.chain {
        Some(ChainStart::State(s)) => {
            Some(s.state.start_vector(&dof_labels(model)).map_err(|e| {
                SimError::StartState(format!("state of run {}: {e}", s.state.run_id))
            })?)
        }
        _ => None,
    };
    let mut sim = Simulation::start_at(model, start.as_deref())?;
    if let Some(limit) = opts.step_limit {
        sim.set_step_limit(limit);
    }
    if let Some(mut bar) = opts
        .progress
        .then(|| crate::progress::RunBar::on_terminal(name))
        .flatten()
    {
        sim.set_progress(Box::new(move |share| bar.update(share)));
    }
    Ok(sim)
}

/// The CRC-32 of every trajectory file and the section file written (the sinks have closed
/// them).
fn checksums(
    dir: &Path,
    formats: &[Format],
) -> Result<indexmap::IndexMap<String, String>, OutputError> {
    let section = Some(SECTION_FILE).filter(|s| dir.join(s).is_file());
    formats
        .iter()
        .map(|f| f.file_name())
        .chain(section)
        .map(|name| {
            let path = dir.join(name);
            let crc = crate::archive::checksum::crc32_of(&path)
                .map_err(|e| OutputError::io(&path, "cannot read back", e))?;
            Ok((name.to_string(), crc))
        })
        .collect()
}

/// One sink per format asked for, each creating its file in `dir`.
fn create_sinks(
    dir: &Path,
    ctx: &SinkContext,
    opts: &RunOptions,
) -> Result<Vec<Box<dyn Sink>>, OutputError> {
    let mut sinks: Vec<Box<dyn Sink>> = Vec::new();
    for &format in &opts.formats {
        let path = dir.join(format.file_name());
        sinks.push(match format {
            Format::Parquet => Box::new(ParquetSink::create(&path, ctx, opts.row_group_rows)?),
            Format::Mcap => Box::new(McapSink::create(&path, ctx)?),
            Format::Rrd => {
                let info = opts
                    .recording
                    .clone()
                    .unwrap_or_else(|| RecordingInfo::standalone(&ctx.provenance.name));
                let how = crate::rerun::sink::Options {
                    info: &info,
                    live: opts.live.as_ref(),
                    layout: opts.rrd_layout,
                    every: opts.every,
                };
                Box::new(RerunSink::create(&path, ctx, &how)?)
            }
        });
    }
    Ok(sinks)
}

/// The stored section's clock, spelled as the scenario's `output.section` (its serde form).
fn model_section_clock(compiled: &Compiled) -> String {
    use crate::scenario::SectionClock;
    let m = &compiled.model;
    String::from(match m.section_mesh {
        Some(s) => SectionClock::Mesh(m.meshes[s.mesh].common.id.clone()),
        None => SectionClock::Excitation,
    })
}

/// The labels of the model's degrees of freedom, in model order (as a chain state stores them).
pub fn dof_labels(model: &Model) -> Vec<String> {
    (0..model.n_dof).map(|i| model.dof_label(i)).collect()
}

/// The final state of a chain point, as the next point reads it.
fn chain_state(
    model: &Model,
    identity: Option<&RunIdentity>,
    metrics: &RunMetrics,
    y: Vec<f64>,
) -> ChainState {
    let n = model.n_dof;
    let s = &model.settings;
    ChainState {
        geardyn_version: crate::VERSION.into(),
        run_id: identity.map(|i| i.run_id.clone()).unwrap_or_default(),
        t_end_s: metrics.record_end_s,
        // An extended record (`record = "auto"`) ran longer, by whole excitation periods.
        cycles: s.discard_cycles
            + metrics
                .auto_record
                .map_or(s.record_cycles, |a| a.record_cycles),
        dofs: dof_labels(model),
        q: y[..n].to_vec(),
        v: y[n..].to_vec(),
    }
}

/// Is `dir` something a run may replace: absent, an empty folder, or a geardyn run folder?
fn check_replaceable(dir: &Path) -> Result<(), ArchiveError> {
    let Ok(meta) = std::fs::symlink_metadata(dir) else {
        return Ok(());
    };
    if meta.file_type().is_symlink() {
        return Err(ArchiveError::new(
            dir,
            ArchiveErrorKind::Mismatch,
            "is a symbolic link: geardyn does not write through links; give the real folder",
        ));
    }
    if !meta.is_dir() {
        return Err(ArchiveError::new(
            dir,
            ArchiveErrorKind::Mismatch,
            "exists and is not a folder",
        ));
    }
    let entries: Vec<String> = crate::archive::dirs::read_dir(dir)
        .map_err(|e| ArchiveError::io(dir, &e))?
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    let ours = [
        TRAJECTORY_FILE,
        MCAP_FILE,
        RRD_FILE,
        SUMMARY_FILE,
        STATE_FILE,
        SECTION_FILE,
    ];
    if entries.is_empty()
        || entries.iter().any(|e| e == SUMMARY_FILE)
        || entries.iter().all(|e| ours.contains(&e.as_str()))
    {
        return Ok(());
    }
    Err(ArchiveError::new(
        dir,
        ArchiveErrorKind::Mismatch,
        "exists and is not a geardyn run folder (no summary.json); refusing to replace it, choose another --out",
    ))
}

/// A standalone run is never written into a campaign directory: it would replace one of its
/// runs, or add a folder its readers (DuckDB's hive scan) take for a broken partition.
fn check_outside_campaigns(dir: &Path) -> Result<(), ArchiveError> {
    // The nearest folder that exists, resolved (so `..` and links name where it really is).
    let Some(real) = dir.ancestors().find_map(|a| {
        let a = if a.as_os_str().is_empty() {
            Path::new(".")
        } else {
            a
        };
        std::fs::canonicalize(a).ok()
    }) else {
        return Ok(());
    };
    match real
        .ancestors()
        .find(|a| a.join(MANIFEST_FILE).is_file() && a.join(BASE_FILE).is_file())
    {
        Some(campaign) => Err(ArchiveError::new(
            dir,
            ArchiveErrorKind::Mismatch,
            format!(
                "is inside the campaign directory {}: its runs are written by `geardyn campaign run`; choose an --out outside it",
                campaign.display()
            ),
        )),
        None => Ok(()),
    }
}

/// `geardyn run`: lock `dir`, build the run as a new generation beside it and swap it in.
pub fn run_in_folder(
    compiled: &Compiled,
    dir: &Path,
    opts: &RunOptions,
) -> Result<RunSummary, Error> {
    check_outside_campaigns(dir)?;
    check_replaceable(dir)?;
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| OutputError::io(parent, "cannot create folder", e))?;
    }
    let _lock = DirLock::acquire(
        &dirs::sibling_lock_path(dir),
        LockMode::Exclusive,
        &format!("run folder {}", dir.display()),
    )?;
    remove_stale_generations(dir);
    let generation = Generation::create(dir)?;
    let summary =
        write_run(compiled, generation.path(), opts, None).map_err(|e| generation.relocate(e))?;
    generation.commit()?;
    Ok(summary)
}

/// Leftover generations of `dir` (a crashed run) are removed by whoever holds its lock.
pub fn remove_stale_generations(dir: &Path) -> usize {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dir.parent().map_or(0, |p| {
        dirs::remove_stale(
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            },
            &format!("{name}."),
            true,
        )
    })
}

/// Recorded rows travel to the sinks in blocks of this many.
const BLOCK_ROWS: usize = 1024;
/// The simulation gives up on a writer that takes no block for this long (a stuck disk or
/// network filesystem), rather than waiting for ever.
const WRITER_STALL: Duration = Duration::from_secs(300);

/// A block of recorded rows, recycled between the simulation and the writer thread so the
/// hand-over allocates nothing once running.
struct Block {
    t: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    meshes: Vec<MeshSample>,
    bearing_axial: Vec<f64>,
}

impl Block {
    fn new(model: &Model) -> Self {
        Self {
            t: Vec::with_capacity(BLOCK_ROWS),
            q: Vec::with_capacity(BLOCK_ROWS * model.n_dof),
            v: Vec::with_capacity(BLOCK_ROWS * model.n_dof),
            meshes: Vec::with_capacity(BLOCK_ROWS * model.meshes.len()),
            // A value per gear in each sample of a train with a helical mesh; none otherwise.
            bearing_axial: Vec::with_capacity(if model.helical_meshes > 0 {
                BLOCK_ROWS * model.gears.len()
            } else {
                0
            }),
        }
    }

    fn push(&mut self, s: &Sample) {
        self.t.push(s.t_s);
        self.q.extend_from_slice(s.q);
        self.v.extend_from_slice(s.v);
        self.meshes.extend_from_slice(s.meshes);
        self.bearing_axial.extend_from_slice(s.bearing_axial_n);
    }

    fn clear(&mut self) {
        self.t.clear();
        self.q.clear();
        self.v.clear();
        self.meshes.clear();
        self.bearing_axial.clear();
    }

    fn samples(&self, n_dof: usize, n_mesh: usize) -> impl Iterator<Item = Sample<'_>> {
        // Values per sample: one per gear, or none without a helical mesh.
        let n_axial = self.bearing_axial.len() / self.t.len().max(1);
        self.t.iter().enumerate().map(move |(i, &t_s)| Sample {
            t_s,
            q: &self.q[i * n_dof..(i + 1) * n_dof],
            v: &self.v[i * n_dof..(i + 1) * n_dof],
            meshes: &self.meshes[i * n_mesh..(i + 1) * n_mesh],
            bearing_axial_n: &self.bearing_axial[i * n_axial..(i + 1) * n_axial],
        })
    }
}

/// The writer thread: feeds every block to every sink, then hands them back to be finished.
/// Its error ends the run; the simulation learns of it when the next hand-over fails.
fn writer_loop(
    mut sinks: Vec<Box<dyn Sink>>,
    full_rx: Receiver<Block>,
    empty_tx: SyncSender<Block>,
    (n_dof, n_mesh): (usize, usize),
) -> Result<Vec<Box<dyn Sink>>, OutputError> {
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
    Ok(sinks)
}

fn writer_stopped() -> OutputError {
    OutputError::Writer("stopped".into())
}

/// Hand-over of blocks from the simulation to the writer.
struct Feeder {
    block: Block,
    full_tx: SyncSender<Block>,
    empty_rx: Receiver<Block>,
    every: u64,
    seen: u64,
    rows: u64,
}

impl Feeder {
    fn push(&mut self, s: &Sample) -> Result<(), OutputError> {
        if self.seen.is_multiple_of(self.every) {
            self.block.push(s);
            self.rows += 1;
            if self.block.t.len() == BLOCK_ROWS {
                let next = match self.empty_rx.recv_timeout(WRITER_STALL) {
                    Ok(b) => b,
                    Err(RecvTimeoutError::Timeout) => {
                        return Err(OutputError::Writer(format!(
                            "made no progress for {} s",
                            WRITER_STALL.as_secs()
                        )));
                    }
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(writer_stopped());
                    }
                };
                let full = std::mem::replace(&mut self.block, next);
                self.full_tx.send(full).map_err(|_| writer_stopped())?;
            }
        }
        self.seen += 1;
        Ok(())
    }
}

/// What a simulation left for the run folder.
struct Simulated {
    metrics: RunMetrics,
    /// Rows written to each trajectory file.
    rows: u64,
    /// `q` then `v`.
    end_state: Vec<f64>,
    section: Option<Section>,
}

/// Run the simulation while a writer thread feeds the sinks, so encoding and compression
/// overlap with integration.
fn simulate_into(
    mut sim: Simulation,
    sinks: Vec<Box<dyn Sink>>,
    model: &Model,
    every: u64,
) -> Result<Simulated, Error> {
    if sinks.is_empty() {
        // Summaries only: no rows to hand over, no writer thread.
        let metrics = sim.run(&mut crate::solver::Discard).map_err(|e| match e {
            RunError::Sim(e) => e,
            RunError::Observer { error, .. } => match error {},
        })?;
        return Ok(Simulated {
            metrics,
            rows: 0,
            end_state: sim.state().to_vec(),
            section: sim.section(),
        });
    }
    let shape = (model.n_dof, model.meshes.len());
    std::thread::scope(|scope| {
        let (full_tx, full_rx) = std::sync::mpsc::sync_channel::<Block>(2);
        let (empty_tx, empty_rx) = std::sync::mpsc::sync_channel::<Block>(3);
        for _ in 0..3 {
            let _ = empty_tx.send(Block::new(model));
        }
        let writer = scope.spawn(move || writer_loop(sinks, full_rx, empty_tx, shape));
        let block = empty_rx.recv().map_err(|_| writer_stopped())?;
        let mut feeder = Feeder {
            block,
            full_tx,
            empty_rx,
            every,
            seen: 0,
            rows: 0,
        };
        let result = sim.run(&mut |s: &Sample| feeder.push(s));
        let ok = result.is_ok();
        if ok && !feeder.block.t.is_empty() {
            let last = std::mem::replace(&mut feeder.block, Block::new(model));
            let _ = feeder.full_tx.send(last);
        }
        let rows = feeder.rows;
        drop(feeder);
        // A writer error explains an "output failed" of the simulation: report it first.
        let written = writer
            .join()
            .map_err(|_| OutputError::Writer("thread panicked".into()))?;
        let metrics = match result {
            Ok(m) => m,
            Err(RunError::Sim(e)) => return Err(e.into()),
            Err(RunError::Observer { error, .. }) => {
                return Err(written.err().unwrap_or(error).into());
            }
        };
        let sinks = written?;
        let section = sim.section();
        let end = RunEnd {
            metrics: &metrics,
            section: section.as_ref(),
        };
        finish_sinks(sinks, &end)?;
        Ok(Simulated {
            metrics,
            rows,
            end_state: sim.state().to_vec(),
            section,
        })
    })
}

fn finish_sinks(sinks: Vec<Box<dyn Sink>>, end: &RunEnd) -> Result<(), OutputError> {
    for sink in sinks {
        sink.finish(end)?;
    }
    Ok(())
}

/// Simulate without writing anything (benchmarks, tests).
pub fn simulate(model: &Model) -> Result<RunMetrics, crate::solver::SimError> {
    simulate_on(model, crate::solver::Isa::detect())
}

/// [`simulate`] on a given instruction set ([`Simulation::run_on`]).
pub fn simulate_on(
    model: &Model,
    isa: crate::solver::Isa,
) -> Result<RunMetrics, crate::solver::SimError> {
    Simulation::new(model)?
        .run_on(isa, &mut crate::solver::Discard)
        .map_err(|e| match e {
            RunError::Sim(e) => e,
            RunError::Observer { error, .. } => match error {},
        })
}

/// The default output folder of `geardyn run`: `geardyn-out/<scenario file stem>`.
pub fn default_out_dir(scenario_path: &Path) -> PathBuf {
    let stem = scenario_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| crate::names::check(s).is_ok())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("geardyn-out").join(stem)
}
