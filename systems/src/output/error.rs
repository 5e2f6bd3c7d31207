//! The error type shared by every output writer.

use std::io;
use std::path::{Path, PathBuf};

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The file system refused the write; `hint` says what to do about it.
    #[error("cannot write '{}': {source}; {hint}", path.display())]
    Io {
        /// The file (or folder) that could not be written.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
        /// What the user can do to fix it.
        hint: &'static str,
    },
    /// The data handed to a writer is inconsistent or not representable in the format.
    #[error("cannot write {what}: {reason}")]
    InvalidData {
        /// Which file or array was being written.
        what: String,
        /// What is wrong with the data.
        reason: String,
    },
}

impl OutputError {
    /// Wraps an I/O error on `path` with a hint derived from its kind.
    pub fn io(path: &Path, source: io::Error) -> Self {
        let hint = hint_for(source.kind());
        OutputError::Io {
            path: path.to_path_buf(),
            source,
            hint,
        }
    }

    /// An `InvalidData` error about `what`.
    pub fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Self {
        OutputError::InvalidData {
            what: what.into(),
            reason: reason.into(),
        }
    }
}

/// The fix to suggest for an I/O error of this kind.
fn hint_for(kind: io::ErrorKind) -> &'static str {
    use io::ErrorKind as K;
    match kind {
        K::NotFound => {
            "the output folder does not exist: create it or choose another output folder"
        }
        K::PermissionDenied => {
            "the output folder is not writable: fix its permissions or choose another output folder"
        }
        K::ReadOnlyFilesystem => {
            "the output folder is on a read-only file system: choose another output folder"
        }
        K::StorageFull | K::QuotaExceeded => {
            "the disk is full (or over quota): free some space or choose another output folder"
        }
        K::NotADirectory => "a component of the path is a file, not a folder: fix the output path",
        K::IsADirectory => "the target is a folder: choose a file name",
        K::InvalidFilename | K::InvalidInput => "the file name is not valid here: choose another",
        _ => "check that the output folder exists, is writable and has free space",
    }
}
