//! The library's error types, one per layer (thiserror), and [`Error`] that holds any of them.
//! Only `src/cli` turns them into `anyhow` for printing.
//!
//! The split matters for campaigns: an [`Error::Input`] or [`Error::Simulation`] is a *result*
//! (the run is recorded as failed and the campaign goes on), while [`Error::Output`] and
//! [`Error::Archive`] are *faults* (disk full, permissions, a corrupt archive): the campaign
//! stops and the run stays "not done", so a resume redoes it.

use crate::scenario::InputErrors;
use crate::solver::SimError;
use std::path::{Path, PathBuf};

/// Producing an output failed: a file, a figure, the run's writer, standard output or a live
/// view.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Writing a file or a folder failed (what the operating system said, or why the content
    /// could not be written).
    #[error("{}: {message}", path.display())]
    File { path: PathBuf, message: String },
    /// The run's writer thread stopped, stalled or panicked (the sinks' own errors are `File`).
    #[error("the trajectory writer {0}")]
    Writer(String),
    /// What a figure was asked to draw cannot be drawn (too few points, no finite values), or
    /// the drawing library failed; `render` reports it under the figure's file.
    #[error("{0}")]
    Plot(String),
    /// The result cannot go to standard output as asked.
    #[error("standard output: {0}")]
    Stdout(String),
    /// The geardyn binary's own path could not be found (for the Slurm scripts that call it).
    #[error("cannot locate the geardyn binary: {0}")]
    Binary(String),
}

impl OutputError {
    pub fn new(path: &Path, message: impl std::fmt::Display) -> Self {
        Self::File {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }

    /// `context: error`, e.g. "cannot create: No space left on device (os error 28)".
    pub fn io(path: &Path, context: &str, e: impl std::fmt::Display) -> Self {
        Self::new(path, format!("{context}: {e}"))
    }

    /// `context: error: its source: ...`, so a library error that wraps an I/O error still
    /// says what the operating system said (a full disk, a permission).
    pub fn chain(path: &Path, context: &str, e: &dyn std::error::Error) -> Self {
        let mut message = format!("{context}: {e}");
        let mut source = e.source();
        while let Some(s) = source {
            let text = s.to_string();
            if !message.contains(&text) {
                message.push_str(&format!(": {text}"));
            }
            source = s.source();
        }
        Self::new(path, message)
    }

    /// The same error about `to` instead of `from` (a file written under a temporary folder
    /// is reported under its final name).
    pub fn relocated(self, from: &Path, to: &Path) -> Self {
        match self {
            Self::File { path, message } => match path.strip_prefix(from) {
                Ok(rest) => Self::File {
                    path: to.join(rest),
                    message,
                },
                Err(_) => Self::File { path, message },
            },
            other => other,
        }
    }

    /// A figure's error as one about its file `out` (a plot error names no file of its own).
    pub fn of_figure(self, out: &Path) -> Self {
        match self {
            Self::Plot(message) => Self::new(out, message),
            other => other,
        }
    }
}

/// What is wrong with an archive being read (a run or campaign directory).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArchiveErrorKind {
    /// A file or directory that should be there is not.
    NotFound,
    /// A file is there but is not what geardyn wrote (truncated, corrupt, foreign).
    Invalid,
    /// Another process holds the directory.
    Locked,
    /// The directory belongs to something else (another campaign definition, other settings).
    Mismatch,
    /// The operating system refused (permissions, I/O error).
    Io,
}

/// Reading or claiming an archive failed.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct ArchiveError {
    pub path: PathBuf,
    pub kind: ArchiveErrorKind,
    pub message: String,
}

impl ArchiveError {
    pub fn new(path: &Path, kind: ArchiveErrorKind, message: impl std::fmt::Display) -> Self {
        Self {
            path: path.to_path_buf(),
            kind,
            message: message.to_string(),
        }
    }

    pub fn not_found(path: &Path, message: impl std::fmt::Display) -> Self {
        Self::new(path, ArchiveErrorKind::NotFound, message)
    }

    pub fn invalid(path: &Path, message: impl std::fmt::Display) -> Self {
        Self::new(path, ArchiveErrorKind::Invalid, message)
    }

    pub fn io(path: &Path, e: &std::io::Error) -> Self {
        let kind = if e.kind() == std::io::ErrorKind::NotFound {
            ArchiveErrorKind::NotFound
        } else {
            ArchiveErrorKind::Io
        };
        Self::new(path, kind, e)
    }
}

/// Any error of the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("invalid input\n{0}")]
    Input(#[from] InputErrors),
    /// A bad choice on the command line of a query or a figure (`--sort bad`), said once
    /// with the flag to blame.
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Simulation(#[from] SimError),
    #[error(transparent)]
    Archive(#[from] ArchiveError),
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl Error {
    /// A fault of the machine or the archive, not a result of the run's physics or input.
    pub fn is_fault(&self) -> bool {
        matches!(self, Error::Archive(_) | Error::Output(_))
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
