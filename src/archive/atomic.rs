//! Write-then-rename: a file is created under a temporary name in its destination folder and
//! renamed over the final name only when complete, so a crash never leaves a half-written file
//! under a name readers trust. A destination that exists and is no regular file (a device such
//! as `/dev/null` or `/dev/stdout`, a FIFO, a symbolic link) is never replaced: the file is
//! made under a temporary name in the system's temporary folder and then written into it in
//! place (through a link to its target); a folder is refused.

use crate::archive::dirs::owner_tag;
use crate::error::OutputError;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A temporary name beside `dest`, unique across processes and hosts on a shared filesystem
/// (shards of one campaign write the same campaign files): `.NAME.tmp-HOST-PID-NANOS-SEQ`. The
/// host and pid let a later run tell a dead writer's leftovers from a live one's.
fn temporary_name(dest: &Path) -> PathBuf {
    static SEQ: AtomicU64 = AtomicU64::new(0);
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let seq = SEQ.fetch_add(1, Ordering::Relaxed);
    dest.with_file_name(format!(".{name}.tmp-{}-{nanos}-{seq}", owner_tag()))
}

/// A temporary name for `dest`, renamed on commit and removed if dropped uncommitted. Used
/// directly where a library creates the file itself (by path).
#[derive(Debug)]
pub struct AtomicPath {
    tmp: PathBuf,
    dest: PathBuf,
    /// The destination is no regular file: write into it instead of renaming over it.
    in_place: bool,
    committed: bool,
}

/// Is `dest` an existing non-regular file (device, FIFO, socket, link), which must be written
/// into, not replaced?
fn writes_in_place(dest: &Path) -> bool {
    std::fs::symlink_metadata(dest).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

impl AtomicPath {
    /// Reserve a temporary name beside `dest` (in the temporary folder for a destination that
    /// is written in place) without creating the file.
    pub fn reserve(dest: &Path) -> Self {
        let in_place = writes_in_place(dest);
        let tmp = if in_place {
            let name = dest.file_name().unwrap_or_default();
            temporary_name(
                &std::env::temp_dir().join(format!("geardyn-{}", name.to_string_lossy())),
            )
        } else {
            temporary_name(dest)
        };
        Self {
            tmp,
            dest: dest.to_path_buf(),
            in_place,
            committed: false,
        }
    }

    pub fn tmp(&self) -> &Path {
        &self.tmp
    }

    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Make the file durable and give it its final name.
    pub fn commit(self) -> Result<(), OutputError> {
        let file =
            File::open(&self.tmp).map_err(|e| OutputError::io(&self.dest, "cannot reopen", e))?;
        self.commit_file(file)
    }

    fn commit_file(mut self, file: File) -> Result<(), OutputError> {
        if std::fs::metadata(&self.dest).is_ok_and(|m| m.is_dir()) {
            return Err(OutputError::new(
                &self.dest,
                "is a folder; give a file name",
            ));
        }
        if self.in_place {
            drop(file);
            return self.copy_into_place();
        }
        if !crate::archive::dirs::fsync_deferred() {
            file.sync_all()
                .map_err(|e| OutputError::io(&self.dest, "cannot write", e))?;
        }
        drop(file);
        std::fs::rename(&self.tmp, &self.dest)
            .map_err(|e| OutputError::io(&self.dest, "cannot rename into place", e))?;
        self.committed = true;
        Ok(())
    }

    /// Write the finished file into a destination that is no regular file (the temporary file
    /// is then removed by the drop).
    fn copy_into_place(self) -> Result<(), OutputError> {
        let mut from =
            File::open(&self.tmp).map_err(|e| OutputError::io(&self.dest, "cannot reopen", e))?;
        let mut to = std::fs::OpenOptions::new()
            .write(true)
            .truncate(true)
            .open(&self.dest)
            .map_err(|e| OutputError::io(&self.dest, "cannot open", e))?;
        std::io::copy(&mut from, &mut to)
            .and_then(|_| to.flush())
            .map_err(|e| OutputError::io(&self.dest, "cannot write", e))?;
        Ok(())
    }
}

impl Drop for AtomicPath {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// A file we write ourselves under a temporary name.
#[derive(Debug)]
pub struct AtomicFile(AtomicPath);

impl AtomicFile {
    /// Create a temporary file beside `dest`.
    pub fn create(dest: &Path) -> Result<(Self, File), OutputError> {
        let path = AtomicPath::reserve(dest);
        let file =
            File::create(path.tmp()).map_err(|e| OutputError::io(dest, "cannot create", e))?;
        Ok((Self(path), file))
    }

    pub fn dest(&self) -> &Path {
        self.0.dest()
    }

    /// Make the file durable and give it its final name.
    pub fn commit(self, file: File) -> Result<(), OutputError> {
        self.0.commit_file(file)
    }
}

/// Write a whole small file atomically.
pub fn write(dest: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let (guard, mut file) = AtomicFile::create(dest)?;
    file.write_all(bytes)
        .map_err(|e| OutputError::io(dest, "cannot write", e))?;
    guard.commit(file)
}
