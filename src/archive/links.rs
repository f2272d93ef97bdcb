//! The link trees of a campaign directory: folders of hard links to one file of every complete
//! run, each a whole that one reader takes (the Rerun catalog, a Parquet dataset). The run
//! folders stay the archive's record; a link tree is rebuilt from them at every campaign end.

use super::dirs;
use super::format::Format;
use super::names::{self, RECORDINGS_DIR, TRAJECTORIES_DIR};
use crate::error::OutputError;
use std::path::{Path, PathBuf};

/// A folder of hard links to one file of every complete run, which a reader takes whole.
pub struct LinkTree {
    /// The format whose file is linked.
    pub format: Format,
    /// The folder, below the campaign directory.
    pub dir: &'static str,
    /// A run's link, below `dir`.
    pub link: fn(&str) -> PathBuf,
}

/// `recordings/<run_id>.rrd`, so `rerun server -d DIR/recordings` serves every complete run as
/// one segment of one dataset; `trajectories/run_id=<run_id>/trajectory.parquet`, a Hive tree of
/// Parquet files alone that every Parquet reader takes with its `run_id`.
pub const LINK_TREES: [LinkTree; 2] = [
    LinkTree {
        format: Format::Rrd,
        dir: RECORDINGS_DIR,
        link: names::recording_link,
    },
    LinkTree {
        format: Format::Parquet,
        dir: TRAJECTORIES_DIR,
        link: names::trajectory_link,
    },
];

impl LinkTree {
    /// Link the run's file (removing a stale link first; none when the run has no file). A
    /// link that already is the run's file is left as it is: the campaign's end links every
    /// complete run again, and each run was linked when it finished.
    pub fn link_run(&self, dir: &Path, run_dir: &Path, run_id: &str) -> Result<(), OutputError> {
        use std::os::unix::fs::MetadataExt;
        let src = run_dir.join(self.format.file_name());
        let tree = dir.join(self.dir);
        let dest = tree.join((self.link)(run_id));
        let same_file = match (std::fs::metadata(&src), std::fs::symlink_metadata(&dest)) {
            (Ok(a), Ok(b)) => b.is_file() && (a.dev(), a.ino()) == (b.dev(), b.ino()),
            _ => false,
        };
        if same_file {
            return Ok(());
        }
        let _ = std::fs::remove_file(&dest);
        if !src.exists() {
            return Ok(());
        }
        if dirs::is_symlink(&tree) {
            return Err(OutputError::new(
                &tree,
                "is a symbolic link: geardyn writes its own folders only, not through links",
            ));
        }
        let parent = dest.parent().unwrap_or(&tree);
        std::fs::create_dir_all(parent).map_err(|e| OutputError::io(parent, "cannot create", e))?;
        std::fs::hard_link(&src, &dest)
            .or_else(|_| std::fs::copy(&src, &dest).map(|_| ()))
            .map_err(|e| OutputError::io(&dest, "cannot link the run's file", e))
    }

    /// Remove the link of a run that is not complete (and its partition folder, if empty).
    pub fn unlink_run(&self, dir: &Path, run_id: &str) {
        let dest = dir.join(self.dir).join((self.link)(run_id));
        let _ = std::fs::remove_file(&dest);
        if let Some(parent) = dest.parent().filter(|p| *p != dir.join(self.dir)) {
            let _ = std::fs::remove_dir(parent);
        }
    }
}
