//! Running a campaign: parallel runs (rayon), crash-safe outputs, resume, progress.
//!
//! Ownership: an unsharded run holds the campaign directory's lock exclusively, shards of one
//! campaign share it, and every run is claimed with a lock of its own while it is written, so
//! two processes never write one run and a second campaign on the same directory is refused
//! with the holder named. Each run is written as a new generation and swapped in whole.
//!
//! Faults are not results: an I/O error stops the campaign and leaves the run "not done" (a
//! resume redoes it); only an invalid point or a divergence is recorded as a failed run.

use super::definition::{Campaign, RunPoint};
use super::shard::Shard;
use super::store::RunStore;
use super::summary::{counts, write_sections_table, write_summary_table};
use crate::archive::RunState;
use crate::archive::chain_state::{ChainLinks, ChainStart, read_chain_state};
use crate::archive::dirs::{self, DirLock, Generation, LockMode};
use crate::archive::format::Format;
use crate::archive::journal::JournalRecord;
use crate::archive::links::LINK_TREES;
use crate::archive::manifest::{
    AxisInfo, Manifest, RERUN_SDK_VERSION, StatusCounts, now_rfc3339, read_manifest,
};
use crate::archive::names::{
    BASE_FILE, CAMPAIGN_FILE, JOURNAL_DIR, LOCK_FILE, MANIFEST_FILE, RUN_LOCKS_DIR, RUNS_DIR,
};
use crate::archive::run_summary::{RunStatus, RunSummary};
use crate::error::{ArchiveError, ArchiveErrorKind, Error, OutputError};
use crate::progress::Progress;
use crate::rerun::RecordingInfo;
use crate::run::{RunOptions, summarize_run, write_run};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

#[derive(Debug, Clone)]
pub struct CampaignOptions {
    pub out: PathBuf,
    /// Parallel runs; 0 = all cores.
    pub jobs: usize,
    /// Demand an existing directory to resume (re-running into one resumes anyway).
    pub resume: bool,
    pub quiet: bool,
    /// Run only this shard; a sharded run leaves summary.parquet to `campaign merge`.
    pub shard: Shard,
    /// Stream the campaign overview to a viewer as runs complete.
    pub live: Option<crate::rerun::Live>,
}

#[derive(Debug, Clone)]
pub struct CampaignReport {
    pub counts: StatusCounts,
    /// Runs done by this invocation (the rest were complete already).
    pub ran: usize,
    /// Runs another process was writing (left to it).
    pub busy: usize,
    /// Runs whose summary was unreadable or foreign, redone (with the reason).
    pub redone: Vec<String>,
    pub wall_time_s: f64,
}

/// What became of one run.
enum Outcome {
    Ok,
    Failed,
    /// Another process holds the run.
    Busy,
    /// Complete already (another process finished it meanwhile).
    Done,
}

/// The chains of `points` held by `shard`: a continuation chain is a unit (its points run in
/// order); any other point is a chain of its own. Shards take whole chains.
fn chains(c: &Campaign, shard: Shard) -> Vec<Vec<&RunPoint>> {
    let mut out: Vec<Vec<&RunPoint>> = Vec::new();
    for p in &c.points {
        match (p.chain, out.last_mut()) {
            (Some((_, pos)), Some(last)) if pos > 0 => last.push(p),
            _ => out.push(vec![p]),
        }
    }
    out.into_iter()
        .enumerate()
        .filter(|(k, _)| shard.holds(*k))
        .map(|(_, chain)| chain)
        .collect()
}

/// Run every incomplete run of `c` into `opts.out`, then write summary.parquet and the manifest.
pub fn run_campaign(c: &Campaign, opts: &CampaignOptions) -> Result<CampaignReport, Error> {
    let started = std::time::Instant::now();
    let dir = &opts.out;
    let sharded = opts.shard != Shard::ALL;
    let (manifest, _lock) = prepare_dir(c, dir, opts.resume, sharded)?;
    let mode = if sharded {
        LockMode::Shared
    } else {
        LockMode::Exclusive
    };
    let store = RunStore::open(c, dir, worker_count(opts.jobs))?;
    let units = chains(c, opts.shard);
    let mine: Vec<&RunPoint> = units.iter().flatten().copied().collect();
    let (todo, redone) = pending(&store, &units);
    let todo_count: usize = todo.iter().map(Vec::len).sum();
    let name = if sharded {
        format!("{} shard {}", c.name, opts.shard)
    } else {
        c.name.clone()
    };
    let progress = Progress::new(
        &name,
        mine.len() as u64,
        (mine.len() - todo_count) as u64,
        opts.quiet,
    );
    let live = opts
        .live
        .as_ref()
        .and_then(|l| super::overview::LiveOverview::new(c, l));
    let sync = dirs::DeferredSync::new(dir);
    let workers = Workers {
        store: &store,
        mode,
        progress: &progress,
        live: live.as_ref(),
        sync: &sync,
        tally: Tally::default(),
    };
    let result = workers.run(&todo, opts.jobs);
    let (ran, busy) = (
        workers.tally.ran.load(Ordering::Relaxed) as usize,
        workers.tally.busy.load(Ordering::Relaxed) as usize,
    );
    // Every run durable before the summary that lists them (and before a fault is reported).
    drop(sync);
    progress.finish();
    // A fault (disk full, permissions) is not a run failure: stop and say so.
    result?;
    if sharded {
        // Another process of this shard may have done some of its runs meanwhile.
        store.journal.refresh()?;
    }
    let states: Vec<(&RunPoint, RunState)> = mine.iter().map(|p| (*p, store.state(p))).collect();
    let counts = if sharded {
        counts(states.iter().map(|(_, s)| s))
    } else {
        finalize(&store, manifest, &states)?
    };
    let report = CampaignReport {
        counts,
        ran,
        busy,
        redone,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    if let Some(lv) = live {
        lv.update(&store, true);
        lv.finish();
    }
    Ok(report)
}

/// Worker threads for `jobs` (0: one per core, as rayon makes them).
pub fn worker_count(jobs: usize) -> usize {
    match jobs {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        j => j,
    }
}

/// The runs of each chain that are not done (chains with none left dropped), and why each run
/// with a summary that is not its own is redone. Along a continuation chain, every point after
/// the first one not done is a candidate too: it is checked again, just before it would run,
/// against what its redone predecessor now holds. A journal line that is no record is said
/// too (its run, if it held one, is among those not done).
fn pending<'a>(
    store: &RunStore,
    units: &[Vec<&'a RunPoint>],
) -> (Vec<Vec<&'a RunPoint>>, Vec<String>) {
    let mut redone = store.journal.notes();
    let todo = units
        .iter()
        .map(|chain| {
            let mut broken = false;
            chain
                .iter()
                .copied()
                .filter(|p| match store.state(p) {
                    RunState::Done(_) => broken && p.chain.is_some(),
                    RunState::NotDone { reason } => {
                        redone.extend(reason);
                        broken = true;
                        true
                    }
                })
                .collect::<Vec<_>>()
        })
        .filter(|chain| !chain.is_empty())
        .collect();
    (todo, redone)
}

/// What the worker threads share: counts, and the stop flag a fault raises.
#[derive(Default)]
struct Tally {
    /// Runs simulated (ok or failed), as opposed to found complete.
    ran: AtomicU64,
    failed: AtomicU64,
    busy: AtomicU64,
    stop: AtomicBool,
}

/// The worker threads' view of the campaign.
struct Workers<'a> {
    store: &'a RunStore<'a>,
    /// How this process holds the campaign: alone (no run needs a lock of its own) or shared
    /// with the other shards.
    mode: LockMode,
    progress: &'a Progress,
    live: Option<&'a super::overview::LiveOverview>,
    /// The runs' files are synced together ([`dirs::DeferredSync`]).
    sync: &'a dirs::DeferredSync,
    tally: Tally,
}

impl Workers<'_> {
    /// Run the chains on `jobs` threads, each chain in order; the first fault stops the
    /// campaign (nothing new starts) and is returned.
    fn run(&self, todo: &[Vec<&RunPoint>], jobs: usize) -> Result<(), Error> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build()
            .map_err(|e| {
                OutputError::new(self.store.dir, format!("cannot start worker threads: {e}"))
            })?;
        let results: Vec<Result<(), Error>> =
            pool.install(|| todo.par_iter().map(|chain| self.chain(chain)).collect());
        results.into_iter().collect()
    }

    fn chain(&self, chain: &[&RunPoint]) -> Result<(), Error> {
        let t = &self.tally;
        for p in chain {
            // After a fault anywhere, start nothing new: the campaign stops.
            if t.stop.load(Ordering::Acquire) {
                return Ok(());
            }
            let outcome = run_point(self.store, p, self.mode)
                .inspect_err(|_| t.stop.store(true, Ordering::Release))?;
            let is_failed = matches!(outcome, Outcome::Failed);
            if matches!(outcome, Outcome::Ok | Outcome::Failed) {
                t.ran.fetch_add(1, Ordering::Relaxed);
            }
            let f = if is_failed {
                t.failed.fetch_add(1, Ordering::Relaxed) + 1
            } else {
                t.failed.load(Ordering::Relaxed)
            };
            if matches!(outcome, Outcome::Busy) {
                t.busy.fetch_add(1, Ordering::Relaxed);
                // The rest of a chain starts from this point: leave it to its owner.
                if p.chain.is_some() {
                    return Ok(());
                }
            }
            self.sync.after_run();
            self.progress.run_done(f, is_failed);
            if let Some(lv) = self.live {
                lv.update(self.store, false);
            }
        }
        Ok(())
    }
}

/// Create the directory or check that it belongs to this campaign with these output settings,
/// and take its lock. Shards of one campaign may race here: every step is idempotent and the
/// manifest is written last.
fn prepare_dir(
    c: &Campaign,
    dir: &Path,
    resume: bool,
    sharded: bool,
) -> Result<(Manifest, DirLock), Error> {
    let mode = if sharded {
        LockMode::Shared
    } else {
        LockMode::Exclusive
    };
    // geardyn writes below these itself: through a link it would write somewhere else.
    for sub in [RUNS_DIR, RUN_LOCKS_DIR]
        .into_iter()
        .chain(LINK_TREES.iter().map(|t| t.dir))
    {
        if dirs::is_symlink(&dir.join(sub)) {
            return Err(ArchiveError::new(
                &dir.join(sub),
                ArchiveErrorKind::Mismatch,
                "is a symbolic link: geardyn writes its own folders only, not through links",
            )
            .into());
        }
    }
    if dir.join(MANIFEST_FILE).exists() {
        let lock = DirLock::acquire(
            &dir.join(LOCK_FILE),
            mode,
            &format!("campaign directory {}", dir.display()),
        )?;
        let old = read_manifest(dir)?;
        check_same_campaign(c, dir, &old)?;
        clean_top_level(dir, mode);
        return Ok((old, lock));
    }
    if resume {
        return Err(ArchiveError::not_found(
            dir,
            format!("--resume: holds no campaign to resume (no {MANIFEST_FILE})"),
        )
        .into());
    }
    if dirs::is_symlink(dir) {
        return Err(ArchiveError::new(
            dir,
            ArchiveErrorKind::Mismatch,
            "is a symbolic link; give the real directory",
        )
        .into());
    }
    // Checked before anything is created in it, so a wrong --out gets no lock file.
    if !sharded && !only_a_campaign_in_the_making(dir) {
        let why = if dir.join(CAMPAIGN_FILE).is_file() {
            "holds a campaign's runs but no manifest.json: `geardyn campaign merge` rebuilds it"
        } else {
            "exists, is not empty and holds no campaign; choose another --out"
        };
        return Err(ArchiveError::new(dir, ArchiveErrorKind::Mismatch, why).into());
    }
    std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, "cannot create", e))?;
    // Two starts race here: the loser is told the directory is in use.
    let lock = DirLock::acquire(
        &dir.join(LOCK_FILE),
        mode,
        &format!("campaign directory {}", dir.display()),
    )?;
    if dir.join(MANIFEST_FILE).exists() {
        // Prepared by another process between the check above and the lock.
        let old = read_manifest(dir)?;
        check_same_campaign(c, dir, &old)?;
        return Ok((old, lock));
    }
    for sub in [RUNS_DIR, RUN_LOCKS_DIR] {
        std::fs::create_dir_all(dir.join(sub))
            .map_err(|e| OutputError::io(dir, "cannot create", e))?;
    }
    let m = write_definition(c, dir)?;
    Ok((m, lock))
}

/// Is `dir` absent, empty, or what a campaign start leaves before its manifest (its lock,
/// its definition, empty run folders)? Another start may be preparing it right now.
fn only_a_campaign_in_the_making(dir: &Path) -> bool {
    let Ok(mut entries) = dirs::read_dir(dir) else {
        return true;
    };
    entries.all(|e| {
        let name = e.file_name();
        let name = name.to_string_lossy();
        let empty = || dirs::read_dir(&e.path()).is_ok_and(|mut d| d.next().is_none());
        [LOCK_FILE, CAMPAIGN_FILE, BASE_FILE, RUN_LOCKS_DIR].contains(&name.as_ref())
            || (name == RUNS_DIR && empty())
    })
}

/// campaign.toml, base.toml and a fresh manifest (also what `campaign slurm` prepares).
pub fn write_definition(c: &Campaign, dir: &Path) -> Result<Manifest, OutputError> {
    for sub in [RUNS_DIR, RUN_LOCKS_DIR] {
        std::fs::create_dir_all(dir.join(sub))
            .map_err(|e| OutputError::io(dir, "cannot create", e))?;
    }
    crate::archive::atomic::write(&dir.join(CAMPAIGN_FILE), c.text.as_bytes())?;
    crate::archive::atomic::write(&dir.join(BASE_FILE), c.base_text().as_bytes())?;
    let m = new_manifest(c);
    m.write(dir)?;
    Ok(m)
}

fn new_manifest(c: &Campaign) -> Manifest {
    // The modes of what every run shares (the base with the constant settings); none if
    // the model is too large for the dense eigen-analysis.
    let modes = c
        .base
        .with_overrides(&c.constant)
        .ok()
        .and_then(|v| crate::model::modes::modes(&crate::model::compile(v).model).ok())
        .unwrap_or_default();
    Manifest {
        geardyn_version: crate::VERSION.into(),
        campaign: c.name.clone(),
        description: c.description.clone(),
        fingerprint: c.fingerprint.clone(),
        base_fingerprint: c.base_fingerprint().to_string(),
        combine: c.combine,
        axes: c
            .axes
            .iter()
            .map(|a| AxisInfo {
                name: a.name.clone(),
                keys: a.keys.clone(),
                values: a.values.clone(),
                continuation: a.continuation,
                random: a.random,
            })
            .collect(),
        meshes: c.meshes.clone(),
        modes,
        legacy_natural_frequencies_hz: Vec::new(),
        run_count: c.points.len(),
        run_ids: [
            c.points.first().map(|p| p.id.clone()).unwrap_or_default(),
            c.points.last().map(|p| p.id.clone()).unwrap_or_default(),
        ],
        started: now_rfc3339(),
        ended: None,
        status: StatusCounts {
            missing: c.points.len(),
            ..Default::default()
        },
        output: c.output.settings(),
        rerun_sdk_version: RERUN_SDK_VERSION.into(),
    }
}

/// A directory is resumed only by the campaign that made it, with the same name and outputs.
fn check_same_campaign(c: &Campaign, dir: &Path, old: &Manifest) -> Result<(), ArchiveError> {
    let mismatch = |m: String| ArchiveError::new(dir, ArchiveErrorKind::Mismatch, m);
    if old.fingerprint != c.fingerprint {
        return Err(mismatch(format!(
            "was made by a different campaign definition ({} with fingerprint {}, this is {} with {}): refusing to mix results; choose another --out",
            old.campaign,
            old.short_fingerprint(),
            c.name,
            c.fingerprint.get(..12).unwrap_or(&c.fingerprint)
        )));
    }
    if old.campaign != c.name {
        return Err(mismatch(format!(
            "was made by campaign `{}`, this one is named `{}`: run ids and recordings carry the name; keep it or choose another --out",
            old.campaign, c.name
        )));
    }
    let new = c.output.settings();
    if old.output != new {
        return Err(mismatch(format!(
            "was run with output {} and this run asks for {}: the runs would mix files of two settings; use the same [output] (and --formats) or choose another --out",
            describe_output(&old.output),
            describe_output(&new)
        )));
    }
    Ok(())
}

fn describe_output(o: &crate::archive::manifest::OutputSettings) -> String {
    let formats: Vec<String> = o.formats.iter().map(|f| f.name()).collect();
    format!(
        "formats [{}], every {}, precision {:?}",
        formats.join(", "),
        o.every,
        o.precision
    )
    .to_lowercase()
}

/// Leftover temporaries at the top of the directory and of its runs folder: all of them under
/// the exclusive lock, those of dead processes under a shared one.
fn clean_top_level(dir: &Path, mode: LockMode) {
    let all = mode == LockMode::Exclusive;
    dirs::remove_stale(dir, "", all);
    dirs::remove_stale(&dir.join(RUNS_DIR), "", all);
    for tree in &LINK_TREES {
        dirs::remove_stale(&dir.join(tree.dir), "", all);
    }
}

/// The lock of a run folder: `DIR/.locks/run_id=r00003.lock`, outside `runs/`, because the
/// folder itself is replaced when a new generation is swapped in.
fn run_lock_path(dir: &Path, run_dir: &Path) -> PathBuf {
    let name = run_dir.file_name().unwrap_or_default().to_string_lossy();
    dir.join(RUN_LOCKS_DIR).join(format!("{name}.lock"))
}

/// The start of a continued point, None while its predecessor is not done (another process
/// is writing it). A predecessor's state is read with its fingerprint, and checked against
/// what the predecessor's summary recorded.
fn chain_start(store: &RunStore, p: &RunPoint) -> Result<Option<ChainStart>, Error> {
    let (c, dir) = (store.campaign, store.dir);
    // A chain's points are consecutive in expansion order.
    let prev = match p.chain {
        Some((_, pos)) if pos > 0 => p.index.checked_sub(1).and_then(|i| c.points.get(i)),
        _ => None,
    };
    let Some(prev) = prev else {
        return Ok(Some(ChainStart::First));
    };
    let s = match store.state(prev) {
        RunState::NotDone { .. } => return Ok(None),
        RunState::Done(s) => s,
    };
    if s.status != RunStatus::Ok {
        return Ok(Some(ChainStart::AfterFailure {
            run_id: prev.id.clone(),
        }));
    }
    let prev_dir = c.run_dir(dir, prev);
    let stored = read_chain_state(&prev_dir)?.ok_or_else(|| {
        ArchiveError::invalid(&prev_dir, "a complete chain point without its state.json")
    })?;
    let recorded = s.chain.as_ref().and_then(|l| l.end_state_sha256.as_deref());
    stored
        .check_is(&prev.id, recorded)
        .map_err(|e| ArchiveError::invalid(&prev_dir, e.to_string()))?;
    Ok(Some(ChainStart::State(stored)))
}

/// One run: claim it (when shards share the campaign), build its scenario, simulate, and
/// record it: in the journal, or as a folder written as a new generation and swapped in. A
/// physics or input failure is recorded as the run's summary; a fault is returned.
fn run_point(store: &RunStore, p: &RunPoint, mode: LockMode) -> Result<Outcome, Error> {
    let (c, dir) = (store.campaign, store.dir);
    let run_dir = c.run_dir(dir, p);
    // Alone in the campaign (its exclusive lock), no run needs a lock of its own.
    let lock = match mode {
        LockMode::Exclusive => None,
        LockMode::Shared => match DirLock::acquire(
            &run_lock_path(dir, &run_dir),
            LockMode::Exclusive,
            &format!("run {}", p.id),
        ) {
            Ok(l) => Some(l),
            Err(e) if e.kind == ArchiveErrorKind::Locked => return Ok(Outcome::Busy),
            Err(e) => return Err(e.into()),
        },
    };
    // Another process of this shard may have done it since we looked; and a chain point
    // after a redone one is complete if its predecessor, redone, ends where it did before.
    if lock.is_some() || p.chain.is_some() {
        if lock.is_some() && store.journaled(p) {
            store.journal.refresh()?;
        }
        if store.state(p).is_done() {
            return Ok(Outcome::Done);
        }
    }
    let chain = match p.chain {
        None => None,
        Some(_) => match chain_start(store, p)? {
            Some(start) => Some(start),
            // Its predecessor is still being written (by another process): wait for it.
            None => return Ok(Outcome::Busy),
        },
    };
    let opts = RunOptions {
        every: c.output.every,
        formats: c.output.formats.clone(),
        precision: c.output.precision,
        recording: Some(RecordingInfo::campaign_run(&c.name, &p.id, c.params(p))),
        embed_scenario: false,
        chain,
        ..Default::default()
    };
    let outcome = if store.journaled(p) {
        run_journaled(store, p, &opts)?
    } else {
        run_in_folder(store, p, &opts)?
    };
    drop(lock);
    Ok(outcome)
}

/// A summary-only run: simulated, then one line of the worker's journal.
fn run_journaled(store: &RunStore, p: &RunPoint, opts: &RunOptions) -> Result<Outcome, Error> {
    let ident = store.identity(p);
    let result = store
        .campaign
        .point_scenario(p)
        .map_err(Error::from)
        .and_then(|valid| summarize_run(&crate::model::compile(valid), opts, Some(ident.clone())));
    let (record, outcome) = match result {
        Ok((summary, section)) => (JournalRecord { summary, section }, Outcome::Ok),
        Err(e) if e.is_fault() => return Err(e),
        Err(e) => (
            JournalRecord {
                summary: RunSummary::failed(Some(ident), e.to_string()),
                section: None,
            },
            Outcome::Failed,
        ),
    };
    store.journal.append(record)?;
    Ok(outcome)
}

/// A run with files: written as a new generation of its folder, swapped in whole, and linked
/// into the campaign's link trees.
fn run_in_folder(store: &RunStore, p: &RunPoint, opts: &RunOptions) -> Result<Outcome, Error> {
    let (c, dir) = (store.campaign, store.dir);
    let run_dir = c.run_dir(dir, p);
    let ident = store.identity(p);
    let origin = opts.chain.as_ref().map(ChainStart::origin);
    // A leftover generation of this run is removed by Generation::create, at its one name;
    // older versions' (`.NAME.gen-HOST-PID-N`) by the clean-up at campaign start.
    let generation = Generation::create(&run_dir)?;
    let result = c.point_scenario(p).map_err(Error::from).and_then(|valid| {
        write_run(
            &crate::model::compile(valid),
            generation.path(),
            opts,
            Some(ident.clone()),
        )
    });
    let outcome = match result {
        Ok(_) => {
            generation.commit()?;
            Outcome::Ok
        }
        Err(e) if e.is_fault() => return Err(generation.relocate(e)),
        Err(e) => {
            // Discard whatever the failed run wrote; its record is the summary alone.
            drop(generation);
            let generation = Generation::create(&run_dir)?;
            let summary = RunSummary {
                chain: origin.map(|origin| ChainLinks {
                    origin,
                    end_state_sha256: None,
                }),
                ..RunSummary::failed(Some(ident), e.to_string())
            };
            summary.write(generation.path())?;
            generation.commit()?;
            Outcome::Failed
        }
    };
    link_run(c, dir, &run_dir, &p.id)?;
    Ok(outcome)
}

/// Link a just-written run into every link tree of the campaign's formats.
fn link_run(c: &Campaign, dir: &Path, run_dir: &Path, run_id: &str) -> Result<(), OutputError> {
    for tree in LINK_TREES
        .iter()
        .filter(|t| c.output.formats.contains(&t.format))
    {
        tree.link_run(dir, run_dir, run_id)?;
    }
    Ok(())
}

/// Remove links of runs that are not complete ok runs, and add the missing ones (an archive
/// written before a link tree existed gets it here, on resume or merge).
fn sync_links(
    c: &Campaign,
    dir: &Path,
    states: &[(&RunPoint, RunState)],
) -> Result<(), OutputError> {
    for tree in LINK_TREES
        .iter()
        .filter(|t| c.output.formats.contains(&t.format))
    {
        for (p, s) in states {
            match s {
                RunState::Done(_) => tree.link_run(dir, &c.run_dir(dir, p), &p.id)?,
                RunState::NotDone { .. } => tree.unlink_run(dir, &p.id),
            }
        }
    }
    Ok(())
}

fn finalize(
    store: &RunStore,
    mut manifest: Manifest,
    states: &[(&RunPoint, RunState)],
) -> Result<StatusCounts, Error> {
    let (c, dir) = (store.campaign, store.dir);
    let table = write_summary_table(c, dir, states)?;
    let sections = write_sections_table(store, states)?;
    sync_links(c, dir, states)?;
    super::overview::write_overview(c, dir, &table, &sections)?;
    let counts = counts(states.iter().map(|(_, s)| s));
    manifest.status = counts.clone();
    manifest.ended = (counts.missing == 0).then(now_rfc3339);
    manifest.write(dir)?;
    Ok(counts)
}

/// Build summary.parquet and manifest.json from the per-run results of every shard.
/// Returns the counts and the ids of the runs still missing.
pub fn merge(dir: &Path) -> Result<Merged, Error> {
    // A directory that is no campaign is refused before anything is made in it (a lock file
    // in `/` or `/etc`): it needs its definition, and a manifest or run folders.
    if !dir.join(CAMPAIGN_FILE).is_file() {
        read_archive(dir)?;
    }
    let c = Campaign::load_archived(dir)?;
    let rebuild = match read_manifest(dir) {
        Ok(_) => None,
        Err(_) if !dir.join(RUNS_DIR).is_dir() && !dir.join(JOURNAL_DIR).is_dir() => {
            read_archive(dir)?;
            None
        }
        Err(e) => Some(e.to_string()),
    };
    let _lock = DirLock::acquire(
        &dir.join(LOCK_FILE),
        LockMode::Shared,
        &format!("campaign directory {}", dir.display()),
    )?;
    let store = RunStore::open(&c, dir, 1)?;
    let states: Vec<(&RunPoint, RunState)> = c.points.iter().map(|p| (p, store.state(p))).collect();
    let m = match &rebuild {
        None => read_archive(dir)?.0,
        Some(_) => rebuilt_manifest(&c, &states),
    };
    let missing = missing_ids(&states);
    let counts = finalize(&store, m, &states)?;
    Ok(Merged {
        counts,
        missing,
        rebuilt_manifest: rebuild,
    })
}

/// What `merge` did.
pub struct Merged {
    pub counts: StatusCounts,
    /// Run ids not complete.
    pub missing: Vec<String>,
    /// Why the manifest was rebuilt from campaign.toml, base.toml and the runs (it was missing
    /// or unreadable), if it was.
    pub rebuilt_manifest: Option<String>,
}

/// A manifest made again from the definition, with the output settings the complete runs
/// were written with (they may differ from campaign.toml's: `--formats` overrides them).
fn rebuilt_manifest(c: &Campaign, states: &[(&RunPoint, RunState)]) -> Manifest {
    let mut m = new_manifest(c);
    let written = states.iter().find_map(|(_, s)| match s {
        RunState::Done(s) => s.output.clone(),
        RunState::NotDone { .. } => None,
    });
    if let Some(o) = written {
        m.output.formats = Format::ALL
            .into_iter()
            .filter(|f| o.files.iter().any(|n| n == f.file_name()))
            .collect();
        m.output.every = o.every;
        m.output.precision = o.precision;
    }
    m
}

fn missing_ids(states: &[(&RunPoint, RunState)]) -> Vec<String> {
    states
        .iter()
        .filter(|(_, s)| !s.is_done())
        .map(|(p, _)| p.id.clone())
        .collect()
}

/// Counts of done, failed and missing runs of a campaign directory.
pub fn status(dir: &Path) -> Result<(Manifest, StatusCounts, Vec<String>), Error> {
    let (m, c) = read_archive(dir)?;
    let store = RunStore::open(&c, dir, 1)?;
    let states: Vec<(&RunPoint, RunState)> = c.points.iter().map(|p| (p, store.state(p))).collect();
    Ok((
        m,
        counts(states.iter().map(|(_, s)| s)),
        missing_ids(&states),
    ))
}

/// The failed runs of a campaign directory, with the error each recorded.
pub fn failed_runs(dir: &Path) -> Result<Vec<(String, String)>, Error> {
    let (_, c) = read_archive(dir)?;
    let store = RunStore::open(&c, dir, 1)?;
    Ok(c.points
        .iter()
        .filter_map(|p| match store.state(p) {
            RunState::Done(s) if s.status == RunStatus::Failed => {
                Some((p.id.clone(), s.error.clone().unwrap_or_default()))
            }
            _ => None,
        })
        .collect())
}

/// The manifest and the campaign stored in a campaign directory, checked against each other.
pub fn read_archive(dir: &Path) -> Result<(Manifest, Campaign), Error> {
    let m = read_manifest(dir)?;
    let c = Campaign::load_archived(dir)?;
    if c.fingerprint != m.fingerprint {
        return Err(ArchiveError::new(
            dir,
            ArchiveErrorKind::Mismatch,
            "campaign.toml and base.toml do not match the manifest's fingerprint",
        )
        .into());
    }
    Ok((m, c))
}
