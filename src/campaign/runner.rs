//! Running a campaign: parallel runs (rayon), crash-safe outputs, resume, progress.

use super::definition::{Campaign, RunPoint, point_params};
use super::manifest::{MANIFEST_FILE, Manifest, StatusCounts, now_rfc3339};
use super::progress::Progress;
use super::shard::Shard;
use super::summary::write_summary_table;
use crate::run::{RunOptions, SUMMARY_FILE, run_to_dir_as, write_failed_summary};
use crate::scenario;
use crate::sinks::atomic;
use anyhow::{Context, bail};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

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
}

#[derive(Debug, Clone)]
pub struct CampaignReport {
    pub counts: StatusCounts,
    /// Runs done by this invocation (the rest were complete already).
    pub ran: usize,
    pub wall_time_s: f64,
}

/// Run every incomplete run of `c` into `opts.out`, then write summary.parquet and the manifest.
pub fn run_campaign(c: &Campaign, opts: &CampaignOptions) -> anyhow::Result<CampaignReport> {
    let started = std::time::Instant::now();
    let dir = &opts.out;
    let sharded = opts.shard != Shard::ALL;
    let manifest = prepare_dir(c, dir, opts.resume, sharded)?;
    let mine: Vec<&RunPoint> = c
        .points
        .iter()
        .filter(|p| opts.shard.holds(p.index))
        .collect();
    let todo: Vec<&RunPoint> = mine
        .iter()
        .copied()
        .filter(|p| !is_complete(c, dir, p))
        .collect();
    let already = mine.len() - todo.len();

    let name = if sharded {
        format!("{} shard {}", c.name, opts.shard)
    } else {
        c.name.clone()
    };
    let progress = Progress::new(&name, mine.len() as u64, already as u64, opts.quiet);
    let failed = AtomicU64::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs)
        .build()?;
    let results: Vec<anyhow::Result<()>> = pool.install(|| {
        todo.par_iter()
            .map(|p| {
                let ok = run_point(c, dir, p)?;
                let f = if ok {
                    failed.load(Ordering::Relaxed)
                } else {
                    failed.fetch_add(1, Ordering::Relaxed) + 1
                };
                progress.run_done(f, !ok);
                Ok(())
            })
            .collect()
    });
    progress.finish();
    // An I/O error (disk full, permissions) is not a run failure: stop and say so.
    for r in results {
        r?;
    }
    let counts = if sharded {
        tally(c, dir, mine.iter().copied()).0
    } else {
        finalize(c, dir, manifest)?
    };
    Ok(CampaignReport {
        counts,
        ran: todo.len(),
        wall_time_s: started.elapsed().as_secs_f64(),
    })
}

/// Counts of `points` by status, and the ids of the incomplete ones.
fn tally<'a>(
    c: &Campaign,
    dir: &Path,
    points: impl IntoIterator<Item = &'a RunPoint>,
) -> (StatusCounts, Vec<String>) {
    let mut counts = StatusCounts::default();
    let mut missing = Vec::new();
    for p in points {
        match run_status(c, dir, p) {
            None => {
                counts.missing += 1;
                missing.push(p.id.clone());
            }
            Some(true) => counts.ok += 1,
            Some(false) => counts.failed += 1,
        }
    }
    (counts, missing)
}

/// None: incomplete; Some(ok).
fn run_status(c: &Campaign, dir: &Path, p: &RunPoint) -> Option<bool> {
    let bytes = std::fs::read(c.run_dir(dir, p).join(SUMMARY_FILE)).ok()?;
    let s: serde_json::Value = serde_json::from_slice(&bytes).unwrap_or_default();
    Some(s["status"] == "ok")
}

/// Build summary.parquet and manifest.json from the per-run results of every shard.
/// Returns the counts and the ids of the runs still missing.
pub fn merge(dir: &Path) -> anyhow::Result<(StatusCounts, Vec<String>)> {
    let (m, c) = read_archive(dir)?;
    if c.fingerprint != m.fingerprint {
        bail!(
            "{}: campaign.toml and base.toml do not match the manifest's fingerprint",
            dir.display()
        );
    }
    let missing = tally(&c, dir, &c.points).1;
    let counts = finalize(&c, dir, m)?;
    Ok((counts, missing))
}

/// Create the directory or check that it belongs to this campaign. Shards of one campaign may
/// race here: every step is idempotent and the manifest is written last.
fn prepare_dir(c: &Campaign, dir: &Path, resume: bool, sharded: bool) -> anyhow::Result<Manifest> {
    let manifest_path = dir.join(MANIFEST_FILE);
    if manifest_path.exists() {
        let old: Manifest = serde_json::from_slice(&std::fs::read(&manifest_path)?)
            .with_context(|| format!("{} is not a geardyn manifest", manifest_path.display()))?;
        if old.fingerprint != c.fingerprint {
            bail!(
                "{} was made by a different campaign definition ({} with fingerprint {}, this is {} with {}): \
                 refusing to mix results; choose another --out",
                dir.display(),
                old.campaign,
                &old.fingerprint[..12],
                c.name,
                &c.fingerprint[..12]
            );
        }
        return Ok(old);
    }
    if resume {
        bail!(
            "--resume: {} holds no campaign to resume (no {MANIFEST_FILE})",
            dir.display()
        );
    }
    if !sharded && dir.exists() && std::fs::read_dir(dir)?.next().is_some() {
        bail!(
            "{} exists, is not empty and holds no campaign; choose another --out",
            dir.display()
        );
    }
    std::fs::create_dir_all(dir.join("runs"))
        .with_context(|| format!("cannot create {}", dir.display()))?;
    atomic::write(&dir.join("campaign.toml"), c.text.as_bytes())?;
    atomic::write(&dir.join("base.toml"), c.base_text.as_bytes())?;
    let m = Manifest::new(c, now_rfc3339());
    atomic::write(&manifest_path, &serde_json::to_vec_pretty(&m)?)?;
    Ok(m)
}

pub(super) fn is_complete(c: &Campaign, dir: &Path, p: &RunPoint) -> bool {
    c.run_dir(dir, p).join(SUMMARY_FILE).exists()
}

/// One run: build its scenario, simulate, write. Returns whether it succeeded; a failure is
/// recorded in its summary. Only I/O errors of the summary itself are errors here.
fn run_point(c: &Campaign, dir: &Path, p: &RunPoint) -> anyhow::Result<bool> {
    let run_dir = c.run_dir(dir, p);
    remove_leftovers(&run_dir)?;
    let identity = serde_json::json!({
        "campaign": c.name,
        "run_id": p.id,
        "params": point_params(&c.axes, p),
    });
    let opts = RunOptions {
        every: c.output.every,
        formats: c.output.formats.clone(),
        recording_id: Some(format!("{}/{}", c.name, p.id)),
        ..Default::default()
    };
    let outcome = scenario::from_str(&c.base_text, &c.base_origin, &c.overrides(p))
        .map_err(|e| anyhow::anyhow!("invalid point: {e}"))
        .and_then(|loaded| crate::model::compile(&loaded))
        .and_then(|model| run_to_dir_as(&model, &run_dir, &opts, Some(&identity)));
    match outcome {
        Ok(_) => Ok(true),
        Err(e) => {
            remove_leftovers(&run_dir)?;
            write_failed_summary(&run_dir, &identity, &format!("{e:#}"))?;
            Ok(false)
        }
    }
}

/// Files of an incomplete run (a crash mid-run): temporaries and finished files of a run whose
/// summary never appeared. The run is redone from scratch.
fn remove_leftovers(run_dir: &Path) -> anyhow::Result<()> {
    if let Ok(entries) = std::fs::read_dir(run_dir) {
        for e in entries {
            let path = e?.path();
            if path.is_file() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("cannot remove {}", path.display()))?;
            }
        }
    }
    Ok(())
}

fn finalize(c: &Campaign, dir: &Path, mut manifest: Manifest) -> anyhow::Result<StatusCounts> {
    let counts = write_summary_table(c, dir)?;
    manifest.status = counts.clone();
    manifest.ended = (counts.missing == 0).then(now_rfc3339);
    atomic::write(
        &dir.join(MANIFEST_FILE),
        &serde_json::to_vec_pretty(&manifest)?,
    )?;
    Ok(counts)
}

/// Counts of done, failed and missing runs of a campaign directory.
pub fn status(dir: &Path) -> anyhow::Result<(Manifest, StatusCounts, Vec<String>)> {
    let (m, c) = read_archive(dir)?;
    let (counts, missing) = tally(&c, dir, &c.points);
    Ok((m, counts, missing))
}

/// The manifest and the campaign stored in a campaign directory.
fn read_archive(dir: &Path) -> anyhow::Result<(Manifest, Campaign)> {
    let path = dir.join(MANIFEST_FILE);
    let bytes = std::fs::read(&path).with_context(|| {
        format!(
            "{} is not a campaign directory (no {MANIFEST_FILE})",
            dir.display()
        )
    })?;
    let m: Manifest = serde_json::from_slice(&bytes)
        .with_context(|| format!("{} is not a geardyn manifest", path.display()))?;
    let c = Campaign::load_archived(dir).map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok((m, c))
}
