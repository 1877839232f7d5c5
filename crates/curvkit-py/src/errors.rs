//! Library errors as Python exceptions, worded as the command line words them.

use std::path::Path;

use pyo3::PyErr;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyValueError};

/// The exception of a library error that concerns no one file.
pub fn to_py(error: curvkit::Error) -> PyErr {
    exception(None, error)
}

/// The exception of a library error about `file`: `OSError` (with the errno, so Python picks
/// `FileNotFoundError`, `PermissionError`, …) for a file the system could not read or write,
/// `KeyboardInterrupt` for a cancelled run, `ValueError` for everything the input or the
/// arguments got wrong. The message is the line `curvkit` prints after `curvkit: `.
pub fn exception(file: Option<&Path>, error: curvkit::Error) -> PyErr {
    let line = curvkit::error::one_line(file, &error.to_string());
    match error {
        curvkit::Error::Io { path, source } => match source.raw_os_error() {
            Some(errno) => PyOSError::new_err((errno, line, path.display().to_string())),
            None => PyOSError::new_err(line),
        },
        curvkit::Error::Cancelled => PyKeyboardInterrupt::new_err(line),
        _ => PyValueError::new_err(line),
    }
}
