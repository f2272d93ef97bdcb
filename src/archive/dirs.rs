//! Ownership of directories: advisory locks, generations swapped in whole, and the removal of
//! what dead writers left behind. Nothing here follows a symbolic link to delete.
//!
//! - A lock is an advisory `flock` on a small file that names its holder (pid, host), so a
//!   refusal can say who holds it. A campaign directory is locked inside (`DIR/.geardyn.lock`);
//!   a campaign's run folder in `DIR/.locks/run_id=r00003.lock` and a single run's folder beside
//!   itself (`.NAME.lock`), never inside, because the folder itself is replaced when a new
//!   generation is swapped in.
//! - A run is written into a hidden sibling `.NAME.gen-HOST-PID-NANOS` and renamed into place
//!   when complete, so a folder never mixes the files of two runs.
//! - Temporary names carry host and pid: a temporary of a dead process on this host is stale,
//!   and so is any temporary of a run whose lock we hold.

use crate::error::{ArchiveError, ArchiveErrorKind, OutputError};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// This machine's name, as it appears in lock files and temporary names.
pub fn host() -> &'static str {
    static HOST: OnceLock<String> = OnceLock::new();
    HOST.get_or_init(|| {
        let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .unwrap_or_else(|| "localhost".into());
        // Only name characters, so temporary names stay parseable and paths stay plain.
        let clean: String = raw
            .trim()
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .take(64)
            .collect();
        if clean.is_empty() {
            "localhost".into()
        } else {
            clean
        }
    })
}

/// The tag of temporaries made by this process: `HOST-PID`.
pub fn owner_tag() -> String {
    format!("{}-{}", host(), std::process::id())
}

/// Whether process `pid` is alive on this machine (Linux: /proc/PID exists).
fn pid_alive(pid: u32) -> bool {
    pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists()
}

fn nanos() -> u32 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos())
}

/// How a lock is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LockMode {
    /// One holder: a campaign run without shards, a standalone run, one run of a campaign.
    Exclusive,
    /// Many holders of one kind: the shards of one campaign.
    Shared,
}

/// A held advisory lock; released when dropped. An exclusive lock also removes its file then
/// (still holding it), so a finished run or campaign leaves no lock file behind; whoever
/// opened that file meanwhile finds, once it holds the lock, that the path no longer names it,
/// and takes a new one.
#[derive(Debug)]
pub struct DirLock {
    file: Option<File>,
    pub path: PathBuf,
    remove: bool,
}

impl Drop for DirLock {
    fn drop(&mut self) {
        if self.remove {
            let _ = std::fs::remove_file(&self.path);
        }
        drop(self.file.take());
    }
}

/// Attempts to take a lock whose file is removed between our open and our lock by its holder
/// (each attempt follows a release, so more than a few means something else is wrong).
const MAX_LOCK_ATTEMPTS: usize = 16;

/// Does `path` still name the open `file` (not removed or replaced since it was opened)?
fn names_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::symlink_metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

impl DirLock {
    /// Take the lock at `path` without waiting. `what` names the thing locked in the refusal.
    pub fn acquire(path: &Path, mode: LockMode, what: &str) -> Result<Self, ArchiveError> {
        for _ in 0..MAX_LOCK_ATTEMPTS {
            let lock = Self::try_once(path, mode, what)?;
            if lock.file.as_ref().is_some_and(|f| names_file(path, f)) {
                return Ok(lock);
            }
            // Removed by its last holder after we opened it: not a lock anyone sees.
            let mut stale = lock;
            stale.remove = false;
        }
        Err(ArchiveError::new(
            path,
            ArchiveErrorKind::Locked,
            format!(
                "{what}: its lock file was replaced {MAX_LOCK_ATTEMPTS} times in a row while being taken"
            ),
        ))
    }

    fn try_once(path: &Path, mode: LockMode, what: &str) -> Result<Self, ArchiveError> {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| ArchiveError::io(path, &e))?;
        let taken = match mode {
            LockMode::Exclusive => file.try_lock(),
            LockMode::Shared => file.try_lock_shared(),
        };
        match taken {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                return Err(ArchiveError::new(
                    path,
                    ArchiveErrorKind::Locked,
                    format!(
                        "{what} is in use by another geardyn process ({})",
                        if holder.is_empty() {
                            "holder unknown"
                        } else {
                            holder
                        }
                    ),
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(ArchiveError::io(path, &e)),
        }
        if mode == LockMode::Exclusive {
            // Name the holder for whoever is refused next.
            let _ = file.set_len(0);
            let _ = file.rewind();
            let _ = write!(
                file,
                "pid {} on host {}, since {}",
                std::process::id(),
                host(),
                humantime::format_rfc3339_seconds(std::time::SystemTime::now())
            );
            let _ = file.flush();
        }
        Ok(Self {
            file: Some(file),
            path: path.to_path_buf(),
            remove: mode == LockMode::Exclusive,
        })
    }
}

/// The lock file of a run folder: a hidden sibling, `.NAME.lock`.
pub fn sibling_lock_path(dir: &Path) -> PathBuf {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dir.with_file_name(format!(".{name}.lock"))
}

/// Is `path` a symbolic link (not followed)?
pub fn is_symlink(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink())
}

/// Remove `path` without following links: a link is unlinked, never its target's content; a
/// directory is removed with its content (std's remove_dir_all does not follow links inside).
pub fn remove_no_follow(path: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
        Ok(m) if m.is_dir() => std::fs::remove_dir_all(path),
        Ok(_) => std::fs::remove_file(path),
    }
}

/// The name a generation of folder NAME is built under: `.NAME.gen`.
pub const GENERATION_SUFFIX: &str = ".gen";

/// A new generation of a folder, built beside it and swapped in when complete. Dropped
/// without [`Generation::commit`], it removes itself.
#[derive(Debug)]
pub struct Generation {
    tmp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

impl Generation {
    /// Create the hidden sibling `.NAME.gen` of `dest`. The caller holds `dest`'s exclusive
    /// lock, so a folder already there is a crashed holder's leftover: it is removed, at its
    /// one possible name (no listing of the parent, whose size grows with a campaign).
    pub fn create(dest: &Path) -> Result<Self, OutputError> {
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| OutputError::new(dest, "not a folder name"))?;
        if let Some(parent) = dest.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(|e| OutputError::io(parent, "cannot create folder", e))?;
        }
        let tmp = dest.with_file_name(format!(".{name}{GENERATION_SUFFIX}"));
        if std::fs::symlink_metadata(&tmp).is_ok() {
            remove_no_follow(&tmp)
                .map_err(|e| OutputError::io(&tmp, "cannot remove a leftover generation", e))?;
        }
        std::fs::create_dir(&tmp).map_err(|e| OutputError::io(&tmp, "cannot create folder", e))?;
        Ok(Self {
            tmp,
            dest: dest.to_path_buf(),
            committed: false,
        })
    }

    /// Where to write the files of the new generation.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// An error about a file of the generation, reported under the file's final name.
    pub fn relocate(&self, e: crate::error::Error) -> crate::error::Error {
        match e {
            crate::error::Error::Output(o) => o.relocated(&self.tmp, &self.dest).into(),
            other => other,
        }
    }

    /// Replace `dest` by the new generation. An old folder is renamed aside first and removed
    /// after (a link in its place is unlinked, its target untouched).
    pub fn commit(mut self) -> Result<(), OutputError> {
        let dest = self.dest.clone();
        if std::fs::symlink_metadata(&dest).is_ok() {
            let name = dest
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            let old = dest.with_file_name(format!(".{name}.old-{}-{}", owner_tag(), nanos()));
            std::fs::rename(&dest, &old)
                .map_err(|e| OutputError::io(&dest, "cannot move the old folder aside", e))?;
            std::fs::rename(&self.tmp, &dest)
                .map_err(|e| OutputError::io(&dest, "cannot move the new folder in", e))?;
            self.committed = true;
            remove_no_follow(&old)
                .map_err(|e| OutputError::io(&old, "cannot remove the old folder", e))?;
        } else {
            std::fs::rename(&self.tmp, &dest)
                .map_err(|e| OutputError::io(&dest, "cannot move the new folder in", e))?;
            self.committed = true;
        }
        sync_dir(dest.parent());
        Ok(())
    }
}

impl Drop for Generation {
    fn drop(&mut self) {
        if !self.committed {
            let _ = remove_no_follow(&self.tmp);
        }
    }
}

/// Open scopes of deferred syncing in this process ([`DeferredSync`]).
static DEFERRING: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Whether commits skip their fsyncs because a [`DeferredSync`] will sync them together.
pub fn fsync_deferred() -> bool {
    DEFERRING.load(std::sync::atomic::Ordering::Relaxed) > 0
}

/// A campaign's runs made durable together instead of file by file. A killed process loses
/// nothing either way (its writes are in the kernel's cache); against a power loss, a commit
/// alone makes each file and rename durable with an fsync, three per summary-only run (a
/// third of such a run's wall time, measured by `geardyn bench --campaign`). While this scope
/// is open, commits skip them and the whole filesystem is synced (`syncfs`) at most every
/// [`SYNC_EVERY`] and when the scope closes, before the campaign's summary is written. A power
/// loss then costs at most the runs of the last interval: resume finds them torn (an
/// unreadable summary, a file whose CRC-32 differs) or missing, and redoes them.
pub struct DeferredSync {
    dir: PathBuf,
    last: std::sync::Mutex<std::time::Instant>,
}

/// The longest a campaign's runs stay unsynced.
pub const SYNC_EVERY: std::time::Duration = std::time::Duration::from_secs(2);

impl DeferredSync {
    pub fn new(dir: &Path) -> Self {
        DEFERRING.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Self {
            dir: dir.to_path_buf(),
            last: std::sync::Mutex::new(std::time::Instant::now()),
        }
    }

    /// After a run: sync if the last sync is [`SYNC_EVERY`] old.
    pub fn after_run(&self) {
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        if last.elapsed() >= SYNC_EVERY {
            sync_filesystem(&self.dir);
            *last = std::time::Instant::now();
        }
    }
}

impl Drop for DeferredSync {
    fn drop(&mut self) {
        sync_filesystem(&self.dir);
        DEFERRING.fetch_sub(1, std::sync::atomic::Ordering::Relaxed);
    }
}

/// Flush the filesystem holding `dir` to its disk (best effort).
fn sync_filesystem(dir: &Path) {
    use std::os::fd::AsRawFd;
    if let Ok(f) = File::open(dir) {
        // SAFETY: syncfs only reads the descriptor, which `f` keeps open for the call.
        unsafe {
            libc::syncfs(f.as_raw_fd());
        }
    }
}

/// Make renames in `dir` durable (best effort: not every filesystem supports it); skipped
/// while a [`DeferredSync`] will sync them.
pub fn sync_dir(dir: Option<&Path>) {
    if fsync_deferred() {
        return;
    }
    if let Some(d) = dir.filter(|d| !d.as_os_str().is_empty())
        && let Ok(f) = File::open(d)
    {
        let _ = f.sync_all();
    }
}

/// The owner (`HOST`, pid) of a temporary name `.NAME.(tmp|gen|old)-HOST-PID-...`, if it is one.
fn temporary_owner(name: &str) -> Option<(&str, u32)> {
    if !name.starts_with('.') {
        return None;
    }
    let rest = [".tmp-", ".gen-", ".old-"]
        .iter()
        .find_map(|m| name.find(m).map(|i| &name[i + m.len()..]))?;
    // HOST may contain '-': the pid is the first all-digit field after it.
    let fields: Vec<&str> = rest.split('-').collect();
    let at = (1..fields.len())
        .find(|&i| !fields[i].is_empty() && fields[i].bytes().all(|b| b.is_ascii_digit()))?;
    let host_len = fields[..at].iter().map(|f| f.len() + 1).sum::<usize>() - 1;
    Some((&rest[..host_len], fields[at].parse().ok()?))
}

/// Directory entries this process has read through [`read_dir`]: the instrument that shows a
/// campaign's work per run does not grow with the campaign (`geardyn bench --campaign`).
static DIR_ENTRIES_READ: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Directory entries read so far by this process (every listing geardyn makes goes through
/// [`read_dir`]).
pub fn dir_entries_read() -> u64 {
    DIR_ENTRIES_READ.load(std::sync::atomic::Ordering::Relaxed)
}

/// `std::fs::read_dir`, each entry counted in [`dir_entries_read`].
pub fn read_dir(dir: &Path) -> std::io::Result<impl Iterator<Item = std::fs::DirEntry>> {
    Ok(std::fs::read_dir(dir)?.flatten().inspect(|_| {
        DIR_ENTRIES_READ.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }))
}

/// Remove temporaries in `dir` whose name starts with `.PREFIX` (every temporary if `prefix`
/// is empty): those of dead processes on this host, and all of them if `all` (the caller holds
/// the lock that covers them). Returns how many were removed.
pub fn remove_stale(dir: &Path, prefix: &str, all: bool) -> usize {
    let Ok(entries) = read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries {
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.starts_with('.') || !name[1..].starts_with(prefix) {
            continue;
        }
        // A generation names no owner: only the holder of the lock over all of them may
        // remove it.
        // (With a prefix `NAME.`, only NAME's own: `.NAME.b.gen` is another folder's.)
        let own = prefix.is_empty() || name[1..] == format!("{prefix}{}", &GENERATION_SUFFIX[1..]);
        if all
            && own
            && name.ends_with(GENERATION_SUFFIX)
            && name.len() > GENERATION_SUFFIX.len() + 1
        {
            removed += usize::from(remove_no_follow(&e.path()).is_ok());
            continue;
        }
        let Some((host_name, pid)) = temporary_owner(&name) else {
            continue;
        };
        let mine = host_name == host() && pid == std::process::id();
        let dead = host_name == host() && !pid_alive(pid);
        if !mine && (all || dead) && remove_no_follow(&e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deferred_sync_scopes_nest_and_commits_still_land() {
        let dir = std::env::temp_dir().join(format!("geardyn-defer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let outer = DeferredSync::new(&dir);
        assert!(fsync_deferred());
        let inner = DeferredSync::new(&dir);
        crate::archive::atomic::write(&dir.join("a"), b"x").unwrap();
        drop(inner);
        assert!(fsync_deferred(), "the outer scope still defers");
        outer.after_run();
        drop(outer);
        assert_eq!(std::fs::read(dir.join("a")).unwrap(), b"x");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn temporary_names_parse() {
        assert_eq!(temporary_owner(".x.tmp-box-12-34-5"), Some(("box", 12)));
        assert_eq!(
            temporary_owner(".run_id=r1.gen-my-host-99-7"),
            Some(("my-host", 99))
        );
        assert_eq!(temporary_owner("run_id=r1"), None);
        assert_eq!(temporary_owner(".x.lock"), None);
    }

    #[test]
    fn lock_refusal_names_the_holder() {
        let dir = std::env::temp_dir().join(format!("geardyn-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(LOCK_NAME_FOR_TEST);
        let held = DirLock::acquire(&p, LockMode::Exclusive, "x").unwrap();
        let e = DirLock::acquire(&p, LockMode::Exclusive, "x").unwrap_err();
        assert_eq!(e.kind, ArchiveErrorKind::Locked);
        assert!(
            e.message.contains(&format!("pid {}", std::process::id())),
            "{e}"
        );
        drop(held);
        let _again = DirLock::acquire(&p, LockMode::Shared, "x").unwrap();
        let _shared = DirLock::acquire(&p, LockMode::Shared, "x").unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    const LOCK_NAME_FOR_TEST: &str = ".t.lock";

    #[test]
    fn an_exclusive_lock_leaves_no_file_and_a_stale_open_file_is_no_lock() {
        let dir = std::env::temp_dir().join(format!("geardyn-lock-rm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(".run.lock");
        let held = DirLock::acquire(&path, LockMode::Exclusive, "run").unwrap();
        // A contender that opened the file while it was held, and locks it after the release:
        // the path no longer names its file.
        let stale = File::open(&path).unwrap();
        drop(held);
        assert!(!path.exists(), "released and removed");
        stale.try_lock().unwrap();
        assert!(!names_file(&path, &stale));
        drop(stale);
        let again = DirLock::acquire(&path, LockMode::Exclusive, "run").unwrap();
        assert!(names_file(&path, again.file.as_ref().unwrap()));
        drop(again);
        // Shared holders may be many: their file stays.
        let shared = DirLock::acquire(&path, LockMode::Shared, "campaign").unwrap();
        drop(shared);
        assert!(path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_generation_has_one_name_and_only_its_folder_removes_it() {
        let dir = std::env::temp_dir().join(format!("geardyn-gen-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let dest = dir.join("o");
        // A crashed writer's generation is replaced at its one name, with no listing.
        std::fs::create_dir_all(dir.join(".o.gen/leftover")).unwrap();
        let g = Generation::create(&dest).unwrap();
        assert!(!g.path().join("leftover").exists());
        g.commit().unwrap();
        // `.o.b.gen` belongs to folder `o.b`: clearing o's leftovers leaves it.
        std::fs::create_dir_all(dir.join(".o.b.gen")).unwrap();
        std::fs::create_dir_all(dir.join(".o.gen")).unwrap();
        assert_eq!(remove_stale(&dir, "o.", true), 1);
        assert!(dir.join(".o.b.gen").exists() && !dir.join(".o.gen").exists());
        // Without the lock over all (`all` false) a generation, which names no owner, stays.
        assert_eq!(remove_stale(&dir, "", false), 0);
        assert_eq!(remove_stale(&dir, "", true), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
