//! Running library work with the GIL released, interruptible by Ctrl-C, reporting progress to an
//! optional Python callback.
//!
//! The work runs on a thread of its own while the calling thread, GIL released, wakes every
//! [`TICK`]: it takes the GIL briefly to let Python's signal handlers run (a Ctrl-C raises
//! `KeyboardInterrupt` there, and only there, since Python runs handlers on the main thread) and
//! to call the callback. A pending exception sets the cancel flag the library's
//! [`Progress::cancelled`] reads; the work skips its remaining chunks and returns
//! [`curvkit::Error::Cancelled`], and the exception is raised. The callback is therefore always
//! called on the caller's thread, never from the library's worker threads.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use curvkit::Progress;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use crate::errors::exception;

/// How often the waiting thread checks for Ctrl-C and reports progress: a twentieth of the half
/// second within which an interrupt must stop the work, leaving the rest to the chunk the
/// library is in; taking the GIL forty times a second costs nothing measurable.
const TICK: Duration = Duration::from_millis(25);

/// One report for the callback: `(stage, done, total)`.
type Event = (String, u64, u64);

/// What the waiting thread has yet to hand to Python.
#[derive(Default)]
struct Reports {
    /// Stage starts and ends not yet reported, so that a callback sees every stage begin and
    /// end however short it was.
    queued: Vec<Event>,
    /// The current stage and its total.
    current: Option<(String, u64)>,
}

/// What the library reports, kept for the waiting thread to hand to Python.
#[derive(Default)]
struct Watch {
    cancel: AtomicBool,
    done: AtomicU64,
    reports: Mutex<Reports>,
}

impl Watch {
    fn lock(&self) -> std::sync::MutexGuard<'_, Reports> {
        // A poisoned lock only means a worker panicked mid-report; the panic is reported by
        // the join, and the reports stay usable.
        self.reports.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The reports since the last call: the queued starts and ends, then the current stage's
    /// position when it moved.
    fn drain(&self, last: &mut Option<(String, u64)>) -> Vec<Event> {
        let mut guard = self.lock();
        let mut out = std::mem::take(&mut guard.queued);
        if let Some((stage, total)) = &guard.current {
            let done = self.done.load(Ordering::Relaxed).min(*total);
            let now = Some((stage.clone(), done));
            if *last != now && out.last().is_none_or(|e| (&e.0, e.1) != (stage, done)) {
                out.push((stage.clone(), done, *total));
            }
            *last = now;
        }
        out
    }
}

impl Progress for Watch {
    fn start(&self, stage: &str, total: u64) {
        self.done.store(0, Ordering::Relaxed);
        let mut guard = self.lock();
        guard.queued.push((stage.to_string(), 0, total));
        guard.current = Some((stage.to_string(), total));
    }

    fn advance(&self, done: u64) {
        self.done.fetch_add(done, Ordering::Relaxed);
    }

    fn finish(&self) {
        let mut guard = self.lock();
        if let Some((stage, total)) = guard.current.take() {
            guard.queued.push((stage, total, total));
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Runs `work` with the GIL released, as the module description says. Library errors become
/// exceptions ([`exception`]); a panic in the library becomes a `RuntimeError`, never an abort
/// of the interpreter.
pub fn run<T: Send>(
    py: Python<'_>,
    callback: Option<Bound<'_, PyAny>>,
    work: impl FnOnce(&dyn Progress) -> curvkit::Result<T> + Send,
) -> PyResult<T> {
    let callback = callback.map(Bound::unbind);
    let watch = Watch::default();
    py.detach(|| {
        let watch = &watch;
        std::thread::scope(|scope| {
            let (finished, wait) = mpsc::channel::<()>();
            let worker = std::thread::Builder::new()
                .name("curvkit".into())
                .spawn_scoped(scope, move || {
                    let result = work(watch);
                    // The receiver lives until the join below.
                    let _ = finished.send(());
                    result
                })
                .map_err(|e| PyRuntimeError::new_err(format!("cannot start a thread: {e}")))?;
            let mut pending: Option<PyErr> = None;
            let mut last = None;
            let mut report = |watch: &Watch, pending: &mut Option<PyErr>| {
                Python::attach(|py| {
                    if pending.is_some() {
                        return;
                    }
                    // signals again after the callback: one raised while it ran (or by it)
                    // would otherwise wait for the next tick, and the last report has none
                    let result = py
                        .check_signals()
                        .and_then(|()| match &callback {
                            Some(f) => watch
                                .drain(&mut last)
                                .into_iter()
                                .try_for_each(|event| f.call1(py, event).map(drop)),
                            None => Ok(()),
                        })
                        .and_then(|()| py.check_signals());
                    if let Err(e) = result {
                        watch.cancel.store(true, Ordering::Relaxed);
                        *pending = Some(e);
                    }
                });
            };
            while let Err(mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(TICK) {
                report(watch, &mut pending);
            }
            let joined = worker.join();
            report(watch, &mut pending);
            match (joined, pending) {
                (_, Some(e)) => Err(e),
                (Ok(result), None) => result.map_err(|e| exception(None, e)),
                (Err(panic), None) => {
                    let what = panic
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| panic.downcast_ref::<String>().cloned())
                        .unwrap_or_default();
                    Err(PyRuntimeError::new_err(format!(
                        "curvkit failed internally (a bug, please report it): {what}"
                    )))
                }
            }
        })
    })
}
