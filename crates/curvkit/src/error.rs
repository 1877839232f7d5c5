//! The one error type of the library. Every fallible public function returns [`Result`].

use std::path::PathBuf;

/// Everything that can go wrong in curvkit, phrased so that the message alone tells a user what
/// to fix.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed at the operating-system level.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file that could not be read or written.
        path: PathBuf,
        /// What the operating system reported.
        #[source]
        source: std::io::Error,
    },
    /// A file's contents do not follow its format. `location` is a line number, byte offset or
    /// element name when one is known.
    #[error("{format}: {message}{}", location.as_ref().map(|l| format!(" (at {l})")).unwrap_or_default())]
    Format {
        /// The format's short name (`"ply"`, `"vti"`, …).
        format: &'static str,
        /// What is wrong.
        message: String,
        /// Where, when known: a line number, byte offset or element name.
        location: Option<String>,
    },
    /// Input that is well-formed but cannot be used: too few samples, wrong dimensions,
    /// non-finite coordinates, a grid smaller than the stencil, and the like.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A parameter outside its documented range.
    #[error("invalid parameter `{name}`: {message}")]
    InvalidParameter {
        /// The parameter's name as the estimator's parameter struct spells it.
        name: &'static str,
        /// The accepted range and the value given.
        message: String,
    },
    /// The input holds nothing to work on (no points, no faces, no surface in the band).
    #[error("empty input: {0}")]
    Empty(String),
    /// A format feature that curvkit does not read or write.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The caller's [`Progress`](crate::Progress) asked to stop
    /// ([`Progress::cancelled`](crate::Progress::cancelled)); no result was made.
    #[error("cancelled")]
    Cancelled,
}

/// The one line a failure concerning `file` (when there is one) is reported as, by the command
/// line on stderr and by the Python module in its exceptions, so both faces word a failure
/// alike: the message's whitespace collapsed to single spaces (a message quoting a file never
/// spans lines), prefixed with the file unless it starts with it already (an [`Error::Io`]
/// does).
pub fn one_line(file: Option<&std::path::Path>, message: &str) -> String {
    let message = message.split_whitespace().collect::<Vec<_>>().join(" ");
    match file {
        Some(file) if !message.starts_with(&file.display().to_string()) => {
            format!("{}: {message}", file.display())
        }
        _ => message,
    }
}

/// Shorthand for results carrying [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A format error without a location.
    pub fn format(format: &'static str, message: impl Into<String>) -> Self {
        Error::Format {
            format,
            message: message.into(),
            location: None,
        }
    }

    /// A format error at a known location (line number, byte offset, element name).
    pub fn format_at(
        format: &'static str,
        message: impl Into<String>,
        location: impl ToString,
    ) -> Self {
        Error::Format {
            format,
            message: message.into(),
            location: Some(location.to_string()),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// A parameter outside its documented range.
    pub fn parameter(name: &'static str, message: impl Into<String>) -> Self {
        Error::InvalidParameter {
            name,
            message: message.into(),
        }
    }
}
