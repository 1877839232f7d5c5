//! Failures the command reports: one line on stderr naming the file and the problem, exit code 1.

use std::fmt;
use std::path::{Path, PathBuf};

/// A failed run: the file it concerns (if any) and what went wrong.
#[derive(Debug, Clone)]
pub struct Failure {
    file: Option<PathBuf>,
    message: String,
    usage: bool,
}

impl Failure {
    /// A problem with `file`.
    pub fn file(file: &Path, error: impl fmt::Display) -> Self {
        Failure {
            file: Some(file.to_path_buf()),
            message: error.to_string(),
            usage: false,
        }
    }

    /// A failure that concerns no one file (the count of a batch's failed inputs).
    pub fn message(message: impl fmt::Display) -> Self {
        Failure {
            file: None,
            message: message.to_string(),
            usage: false,
        }
    }

    /// Bad usage that clap cannot see (an option value out of range, a missing option for this
    /// input): reported like clap's own errors, exit code 2.
    pub fn usage(error: impl fmt::Display) -> Self {
        Failure {
            file: None,
            message: error.to_string(),
            usage: true,
        }
    }

    /// True for [`Failure::usage`].
    pub fn is_usage(&self) -> bool {
        self.usage
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let line = curvkit::error::one_line(self.file.as_deref(), &self.message);
        write!(f, "{line}")
    }
}

/// Attaches a file to library errors: `result.for_file(path)?`.
pub trait ForFile<T> {
    fn for_file(self, file: &Path) -> Result<T, Failure>;
}

impl<T, E: fmt::Display> ForFile<T> for Result<T, E> {
    fn for_file(self, file: &Path) -> Result<T, Failure> {
        self.map_err(|e| Failure::file(file, e))
    }
}
