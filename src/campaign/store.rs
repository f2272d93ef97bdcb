//! Where a campaign's runs are, and how far each got. A run with trajectory files, a point of
//! a continuation chain (it stores its end state) and every run of an archive written before
//! journals has a folder, `runs/run_id=r00042/`; a summary-only run is a line of a journal
//! ([`crate::archive::journal`]). Every reader of run state (run, resume, status, merge, the
//! overview) asks here, so the two layouts read alike.

use super::definition::{Campaign, RunPoint};
use crate::archive::chain_state::{ChainOrigin, read_chain_state};
use crate::archive::journal::{Entry, Journal};
use crate::archive::run_summary::{RunIdentity, RunStatus, RunSummary};
use crate::archive::section::{read_section, section_table};
use crate::archive::{ForeignRun, RunState, Table};
use crate::error::ArchiveError;
use std::path::Path;

/// A campaign directory's runs, as one reader.
pub struct RunStore<'a> {
    pub campaign: &'a Campaign,
    pub dir: &'a Path,
    pub journal: Journal,
}

impl<'a> RunStore<'a> {
    /// The runs of `c` in `dir`, the journals read whole; `workers` slots to append to.
    pub fn open(c: &'a Campaign, dir: &'a Path, workers: usize) -> Result<Self, ArchiveError> {
        Ok(Self {
            campaign: c,
            dir,
            journal: Journal::open(dir, workers, c.meshes.len())?,
        })
    }

    /// Is point `p` written to a journal (when it runs now)? Summary-only runs that are not
    /// chain points are; the others need a folder for their files.
    pub fn journaled(&self, p: &RunPoint) -> bool {
        self.campaign.output.formats.is_empty() && p.chain.is_none()
    }

    /// How far point `p` got: a record counts only if it is readable and is this point's (a
    /// forged, foreign or corrupt one makes the run "not done"). A journal record that is the
    /// point's wins over a folder (the folder is of an older geardyn).
    pub fn state(&self, p: &RunPoint) -> RunState {
        let expected = self.identity(p);
        if let Some(e) = self.journal_entry(p, &expected) {
            return RunState::Done(e.summary);
        }
        let run_dir = self.campaign.run_dir(self.dir, p);
        let state = RunState::of(&run_dir, |s| belongs(&expected, s));
        let state = match (state, p.chain) {
            (RunState::Done(s), Some((_, pos))) => match self.check_links(p, pos, &s) {
                Ok(()) => RunState::Done(s),
                Err(why) => RunState::NotDone {
                    reason: Some(format!("{}: {why}", run_dir.display())),
                },
            },
            (state, _) => state,
        };
        match state {
            RunState::NotDone { reason: None } => RunState::NotDone {
                reason: self.foreign_record(p, &expected),
            },
            state => state,
        }
    }

    /// The run identity a point's summary must carry.
    pub fn identity(&self, p: &RunPoint) -> RunIdentity {
        let c = self.campaign;
        RunIdentity {
            campaign: c.name.clone(),
            run_id: p.id.clone(),
            params: c.params(p),
            overrides: c.overrides(p).iter().map(|o| o.to_string()).collect(),
            base_fingerprint: c.base_fingerprint().to_string(),
            direction: p.direction,
        }
    }

    /// The newest journal record that is point `p`'s (whose identity is `expected`).
    fn journal_entry(&self, p: &RunPoint, expected: &RunIdentity) -> Option<Entry> {
        self.journal
            .entries(&p.id)
            .into_iter()
            .rev()
            .find(|e| belongs(expected, &e.summary).is_ok())
    }

    /// Why a journal holds records of `p`'s id that are not `p`'s, if it does.
    fn foreign_record(&self, p: &RunPoint, expected: &RunIdentity) -> Option<String> {
        let entries = self.journal.entries(&p.id);
        let e = entries.last()?;
        let why = belongs(expected, &e.summary).err()?;
        Some(format!("a journal record of run {}: {why}", p.id))
    }

    /// The section table of complete point `p` (none: a failed run, a run of a version that
    /// kept none, or excitations without a common period).
    pub fn section(&self, p: &RunPoint) -> Result<Option<Table>, ArchiveError> {
        if let Some(e) = self.journal_entry(p, &self.identity(p)) {
            let meshes: Vec<&str> = self.campaign.meshes.iter().map(|m| m.id.as_str()).collect();
            return Ok(e.section.map(|s| section_table(&s, &meshes).0));
        }
        read_section(&self.campaign.run_dir(self.dir, p))
    }

    /// A chain point is complete only if the state it wrote is still there, unchanged, and it
    /// started from what its predecessor now holds (a repaired or redone predecessor that ends
    /// elsewhere makes it redo). Points of an older geardyn, which recorded no links, are taken
    /// as they are.
    fn check_links(&self, p: &RunPoint, pos: usize, s: &RunSummary) -> Result<(), String> {
        let c = self.campaign;
        let Some(links) = &s.chain else {
            return Ok(());
        };
        if s.status == RunStatus::Ok {
            let label = crate::archive::names::STATE_FILE;
            match read_chain_state(&c.run_dir(self.dir, p)) {
                Ok(Some(st)) => st
                    .check_is(&p.id, links.end_state_sha256.as_deref())
                    .map_err(|e| format!("{label}: {e}"))?,
                Ok(None) => return Err(format!("its {label} is missing")),
                Err(e) => return Err(e.to_string()),
            }
        }
        let prev = p.index.checked_sub(1).and_then(|i| c.points.get(i));
        let Some(prev) = prev.filter(|_| pos > 0) else {
            return Ok(());
        };
        let expected = match crate::archive::read_run_summary(&c.run_dir(self.dir, prev)) {
            Ok(Some(ps)) => expected_origin(prev, &ps),
            _ => None,
        };
        match expected {
            Some(e) if e == links.origin => Ok(()),
            Some(e) => Err(format!(
                "it started {}, its predecessor now gives a start {e}",
                links.origin
            )),
            None => Err(format!("its predecessor {} is not complete", prev.id)),
        }
    }
}

/// Is `s` the record of the run with identity `expected`?
fn belongs(expected: &RunIdentity, s: &RunSummary) -> Result<(), ForeignRun> {
    match &s.run {
        Some(id) if id == expected => Ok(()),
        Some(id) if id.run_id != expected.run_id => Err(ForeignRun::OtherRun(id.run_id.clone())),
        Some(_) => Err(ForeignRun::OtherInputs),
        None => Err(ForeignRun::NoCampaignRun),
    }
}

/// The start a predecessor with summary `ps` gives its successor (None: it is not the
/// predecessor's summary, or one of an older geardyn).
pub(super) fn expected_origin(prev: &RunPoint, ps: &RunSummary) -> Option<ChainOrigin> {
    if ps.run.as_ref().map(|r| r.run_id.as_str()) != Some(prev.id.as_str()) {
        return None;
    }
    match ps.status {
        RunStatus::Ok => Some(ChainOrigin::State {
            run_id: prev.id.clone(),
            sha256: ps.chain.as_ref()?.end_state_sha256.clone()?,
        }),
        _ => Some(ChainOrigin::AfterFailure {
            run_id: prev.id.clone(),
        }),
    }
}
