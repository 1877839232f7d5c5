//! Progress reporting without printing: the library calls a [`Progress`] the caller supplies
//! (the CLI turns it into a progress bar; tests and benches pass [`NoProgress`]).

/// Receives progress from long-running work. Must be cheap and thread-safe: estimators call
/// [`Progress::advance`] from rayon workers, in chunks, never per sample.
pub trait Progress: Sync {
    /// A new stage starts with `total` units of work (samples, faces, lines…).
    fn start(&self, stage: &str, total: u64);
    /// `done` more units of the current stage are finished.
    fn advance(&self, done: u64);
    /// The current stage is finished.
    fn finish(&self);
}

/// Ignores all progress.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _stage: &str, _total: u64) {}
    fn advance(&self, _done: u64) {}
    fn finish(&self) {}
}
