//! Journals: where a campaign's summary-only runs are recorded instead of a folder each.
//!
//! A summary-only run has no trajectory: its whole record is its summary and its Poincaré
//! section, a few kilobytes. Written as a folder, it cost a folder, two files, two renames and
//! their metadata operations, and 10^5 runs left 3 x 10^5 inodes. Instead, each worker of a
//! campaign process appends its runs' records to a journal of its own,
//! `DIR/journal/HOST-PID-NANOS-wK.jsonl`, one line per run:
//!
//! ```text
//! 1a2b3c4d {"summary":{...},"section":{...}}\n
//! ```
//!
//! The first field is the CRC-32 of the JSON after it. A line is written with one call, so a
//! `kill -9` leaves at most a torn last line (no newline, or a CRC that does not match): the
//! reader skips it and the run it held, which was in flight, is done again on resume. Every
//! complete line is a complete run. No two writers share a file (its name carries host, pid,
//! start time and worker), so there is nothing to lock: a process reads other journals and
//! trusts only what it appended to its own.
//!
//! Durability is the campaign's ([`super::dirs::DeferredSync`]): the journals are synced with
//! the filesystem every [`super::dirs::SYNC_EVERY`], and at once after each record when no
//! deferred sync is open.

use super::names::{JOURNAL_DIR, JOURNAL_EXT, journal_name};
use super::run_summary::RunSummary;
use crate::error::{ArchiveError, OutputError};
use crate::response::Section;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};
use std::ffi::OsString;
use std::fs::File;
use std::io::{BufRead, Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// A journal line longer than this is not one geardyn wrote (a summary is at most
/// [`super::run_summary::MAX_SUMMARY_BYTES`]; a section of the most points of four meshes is
/// about 13 MB of JSON): the rest of that journal is not read.
pub const MAX_RECORD_BYTES: u64 = 64 << 20;

/// The read position of a journal that holds something not ours: it is not read again.
const GIVEN_UP: u64 = u64::MAX;

/// One run as a journal line holds it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct JournalRecord {
    pub summary: RunSummary,
    /// The run's Poincaré section (none: a failed run, or no common excitation period).
    pub section: Option<Section>,
}

/// A run found in a journal.
#[derive(Debug, Clone)]
pub struct Entry {
    pub summary: Arc<RunSummary>,
    pub section: Option<Arc<Section>>,
}

/// What is known of the journals of one campaign directory.
#[derive(Debug, Default)]
struct Index {
    /// Bytes read of every other process's journal (up to its last complete line).
    read: HashMap<OsString, u64>,
    /// This process's own journals: never read back, their records are added as written.
    own: HashSet<OsString>,
    runs: HashMap<String, Vec<Entry>>,
    /// Lines that were not records, as `file:line: why`.
    notes: Vec<String>,
}

/// The journal files of one worker of this process.
struct Writer {
    file: File,
    name: OsString,
    line: Vec<u8>,
}

/// The journals of a campaign directory: read when opened, appended to by the workers.
pub struct Journal {
    dir: PathBuf,
    /// Meshes a section must have (the campaign's).
    meshes: usize,
    index: Mutex<Index>,
    /// One per worker slot, made at the first record.
    writers: Vec<Mutex<Option<Writer>>>,
    started_nanos: u128,
}

impl Journal {
    /// The journals of `campaign_dir`, read whole; `workers` slots for appending, `meshes` the
    /// campaign's mesh count. Creates nothing.
    pub fn open(campaign_dir: &Path, workers: usize, meshes: usize) -> Result<Self, ArchiveError> {
        let journal = Self {
            dir: campaign_dir.join(JOURNAL_DIR),
            meshes,
            index: Mutex::new(Index::default()),
            writers: (0..workers.max(1)).map(|_| Mutex::new(None)).collect(),
            started_nanos: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos()),
        };
        journal.refresh()?;
        Ok(journal)
    }

    /// Read what other processes appended since the last look (shards of one campaign share
    /// a directory). Lists the journal folder: its entries are the journals, a few per
    /// process, not the runs.
    pub fn refresh(&self) -> Result<(), ArchiveError> {
        let mut index = self.lock_index();
        let entries = match super::dirs::read_dir(&self.dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(ArchiveError::io(&self.dir, &e)),
        };
        let mut names: Vec<OsString> = entries
            .map(|e| e.file_name())
            .filter(|n| Path::new(n).extension().is_some_and(|x| x == JOURNAL_EXT))
            .filter(|n| !index.own.contains(n))
            .collect();
        // In name order, so the same journals always give the same index.
        names.sort();
        for name in names {
            let from = index.read.get(&name).copied().unwrap_or(0);
            if from == GIVEN_UP {
                continue;
            }
            let to = self.read_journal(&name, from, &mut index)?;
            index.read.insert(name, to);
        }
        Ok(())
    }

    /// Read the complete lines of journal `name` from byte `from`; returns where the last
    /// complete line ends (a torn last line is left: its writer may still be writing it).
    fn read_journal(
        &self,
        name: &OsString,
        from: u64,
        index: &mut Index,
    ) -> Result<u64, ArchiveError> {
        let path = self.dir.join(name);
        let mut file = File::open(&path).map_err(|e| ArchiveError::io(&path, &e))?;
        file.seek(std::io::SeekFrom::Start(from))
            .map_err(|e| ArchiveError::io(&path, &e))?;
        let mut reader = std::io::BufReader::new(file);
        let (mut at, mut line) = (from, Vec::new());
        let label = format!("{}/{}", JOURNAL_DIR, name.to_string_lossy());
        loop {
            line.clear();
            let n = (&mut reader)
                .take(MAX_RECORD_BYTES + 1)
                .read_until(b'\n', &mut line)
                .map_err(|e| ArchiveError::io(&path, &e))?;
            if n == 0 || line.last() != Some(&b'\n') {
                if n as u64 > MAX_RECORD_BYTES {
                    index.notes.push(format!(
                        "{label}: a line of more than {MAX_RECORD_BYTES} bytes at byte {at}: not a geardyn journal from there on"
                    ));
                    return Ok(GIVEN_UP);
                }
                return Ok(at);
            }
            match self.parse(&line[..n - 1]) {
                Ok(entry) => {
                    let id = entry.summary.run.as_ref().map(|r| r.run_id.clone());
                    index
                        .runs
                        .entry(id.unwrap_or_default())
                        .or_default()
                        .push(entry);
                }
                Err(why) => index.notes.push(format!("{label}: byte {at}: {why}")),
            }
            at += n as u64;
        }
    }

    /// One line without its newline: `CRC JSON`, checked.
    fn parse(&self, line: &[u8]) -> Result<Entry, String> {
        let (crc, json) = line
            .split_first_chunk::<9>()
            .filter(|(c, _)| c[8] == b' ')
            .ok_or("not a journal record (no CRC-32 field)")?;
        let recorded = std::str::from_utf8(&crc[..8])
            .ok()
            .and_then(|h| u32::from_str_radix(h, 16).ok())
            .ok_or("not a journal record (its CRC-32 field is not hexadecimal)")?;
        let found = crc32fast::hash(json);
        if found != recorded {
            return Err(format!(
                "damaged record: its CRC-32 is {found:08x}, it recorded {recorded:08x}; its run is done again"
            ));
        }
        let record: JournalRecord =
            serde_json::from_slice(json).map_err(|e| format!("not a run record: {e}"))?;
        record
            .summary
            .check()
            .map_err(|e| format!("not a geardyn run summary: {e}"))?;
        if let Some(s) = &record.section {
            s.check(self.meshes)
                .map_err(|e| format!("its section is not a run's: {e}"))?;
        }
        Ok(Entry {
            summary: Arc::new(record.summary),
            section: record.section.map(Arc::new),
        })
    }

    /// The records of run `run_id`, oldest first.
    pub fn entries(&self, run_id: &str) -> Vec<Entry> {
        self.lock_index()
            .runs
            .get(run_id)
            .cloned()
            .unwrap_or_default()
    }

    /// Lines of the journals that were not records, each `file: byte N: why`.
    pub fn notes(&self) -> Vec<String> {
        self.lock_index().notes.clone()
    }

    /// Whether the campaign has any journal record.
    pub fn is_empty(&self) -> bool {
        self.lock_index().runs.is_empty()
    }

    /// Append a finished run to the journal of this worker (rayon's thread index picks it).
    /// On an error the worker's file is given up (a later record starts another), so a torn
    /// line is always a file's last.
    pub fn append(&self, record: JournalRecord) -> Result<(), OutputError> {
        let slot = rayon::current_thread_index().unwrap_or(0) % self.writers.len();
        let mut writer = self.writers[slot]
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if writer.is_none() {
            *writer = Some(self.create_writer(slot)?);
        }
        let w = writer.as_mut().expect("made above");
        let written = write_line(w, &record);
        let name = w.name.clone();
        if let Err(e) = written {
            *writer = None;
            return Err(OutputError::io(
                &self.dir.join(name),
                "cannot append to journal",
                e,
            ));
        }
        drop(writer);
        let id = record.summary.run.as_ref().map(|r| r.run_id.clone());
        let entry = Entry {
            summary: Arc::new(record.summary),
            section: record.section.map(Arc::new),
        };
        self.lock_index()
            .runs
            .entry(id.unwrap_or_default())
            .or_default()
            .push(entry);
        Ok(())
    }

    fn create_writer(&self, slot: usize) -> Result<Writer, OutputError> {
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| OutputError::io(&self.dir, "cannot create folder", e))?;
        let name: OsString =
            journal_name(&super::dirs::owner_tag(), self.started_nanos, slot).into();
        let path = self.dir.join(&name);
        let file = std::fs::OpenOptions::new()
            .append(true)
            .create_new(true)
            .open(&path)
            .map_err(|e| OutputError::io(&path, "cannot create journal", e))?;
        // Registered before its first line, so a refresh never reads it back.
        self.lock_index().own.insert(name.clone());
        super::dirs::sync_dir(Some(&self.dir));
        Ok(Writer {
            file,
            name,
            line: Vec::new(),
        })
    }

    fn lock_index(&self) -> std::sync::MutexGuard<'_, Index> {
        self.index
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// `CRC JSON\n` in one write; synced unless a deferred sync covers it.
fn write_line(w: &mut Writer, record: &JournalRecord) -> std::io::Result<()> {
    w.line.clear();
    w.line.extend_from_slice(b"00000000 ");
    serde_json::to_writer(&mut w.line, record)?;
    let crc = crc32fast::hash(&w.line[9..]);
    w.line[..8].copy_from_slice(format!("{crc:08x}").as_bytes());
    w.line.push(b'\n');
    w.file.write_all(&w.line)?;
    if !super::dirs::fsync_deferred() {
        w.file.sync_data()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::archive::run_summary::{RunIdentity, RunSummary};

    fn record(id: &str) -> JournalRecord {
        JournalRecord {
            summary: RunSummary::failed(
                Some(RunIdentity {
                    campaign: "c".into(),
                    run_id: id.into(),
                    params: Default::default(),
                    overrides: vec![],
                    base_fingerprint: "f".into(),
                    direction: None,
                }),
                "diverged".into(),
            ),
            section: Some(Section {
                first_period: 1,
                period_steps: 4,
                record_start_step: 8,
                grid_step_s: 0.25,
                meshes: 1,
                values: vec![1.5, -2.0, 0.1, 1e-300],
            }),
        }
    }

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("geardyn-journal-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn records_read_back_to_the_bit_in_another_process_view() {
        let dir = scratch("rt");
        let j = Journal::open(&dir, 2, 1).unwrap();
        assert!(j.is_empty(), "nothing is created before a record");
        assert!(!dir.join(JOURNAL_DIR).exists());
        j.append(record("r1")).unwrap();
        j.append(record("r2")).unwrap();
        assert_eq!(
            j.entries("r1").len(),
            1,
            "its own records are known at once"
        );
        // A reader that is not the writer (another process, or a resume) reads them.
        let other = Journal::open(&dir, 1, 1).unwrap();
        for id in ["r1", "r2"] {
            let e = other.entries(id);
            assert_eq!(e.len(), 1);
            assert_eq!(*e[0].summary, record(id).summary);
            assert_eq!(e[0].section.as_deref(), record(id).section.as_ref());
        }
        assert!(other.notes().is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_torn_or_damaged_line_is_skipped_and_named() {
        let dir = scratch("torn");
        let j = Journal::open(&dir, 1, 1).unwrap();
        for id in ["r1", "r2", "r3"] {
            j.append(record(id)).unwrap();
        }
        let path = crate::archive::dirs::read_dir(&dir.join(JOURNAL_DIR))
            .unwrap()
            .next()
            .unwrap()
            .path();
        let text = std::fs::read(&path).unwrap();
        let lines: Vec<&[u8]> = text.split_inclusive(|b| *b == b'\n').collect();
        // r2's line gets a flipped byte; r3's is cut short, as by a kill during its write.
        let mut damaged = lines[1].to_vec();
        let k = damaged.len() / 2;
        damaged[k] ^= 0x01;
        let torn = &lines[2][..lines[2].len() / 2];
        std::fs::write(&path, [lines[0], &damaged, torn].concat()).unwrap();
        let other = Journal::open(&dir, 1, 1).unwrap();
        assert_eq!(other.entries("r1").len(), 1);
        assert!(other.entries("r2").is_empty() && other.entries("r3").is_empty());
        let notes = other.notes();
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(notes[0].contains("damaged record"), "{notes:?}");
        // The torn line is its writer's to finish: a later look reads it once it is whole.
        let rest = &lines[2][lines[2].len() / 2..];
        std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap()
            .write_all(rest)
            .unwrap();
        other.refresh().unwrap();
        assert_eq!(other.entries("r3").len(), 1);
        assert_eq!(other.notes().len(), 1, "the damaged line is not read twice");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_section_of_other_meshes_is_not_a_record() {
        let dir = scratch("mesh");
        Journal::open(&dir, 1, 1)
            .unwrap()
            .append(record("r1"))
            .unwrap();
        let two = Journal::open(&dir, 1, 2).unwrap();
        assert!(two.entries("r1").is_empty());
        assert!(two.notes()[0].contains("section"), "{:?}", two.notes());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
