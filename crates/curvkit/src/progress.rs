//! Progress reporting without printing: the library calls a [`Progress`] the caller supplies
//! (the CLI turns it into a progress bar; tests and benches pass [`NoProgress`]), and asks it
//! whether to stop (the Python module's Ctrl-C).

use crate::{Error, Result};

/// Receives progress from long-running work. Must be cheap and thread-safe: estimators call
/// [`Progress::advance`] from rayon workers, in chunks, never per sample.
pub trait Progress: Sync {
    /// A new stage starts with `total` units of work (samples, faces, lines…).
    fn start(&self, stage: &str, total: u64);
    /// `done` more units of the current stage are finished.
    fn advance(&self, done: u64);
    /// The current stage is finished.
    fn finish(&self);
    /// True once the caller wants the work abandoned. Parallel stages poll it where they report
    /// progress, skip their remaining chunks, and the estimator returns [`Error::Cancelled`]
    /// once the stage ends, so a caller that cannot interrupt a thread (an interpreter waiting
    /// for Ctrl-C) gets control back within one chunk. The default never cancels.
    fn cancelled(&self) -> bool {
        false
    }
}

/// [`Error::Cancelled`] when `progress` asks to stop: the check estimators make after each
/// stage whose chunks [`Progress::cancelled`] may have skipped, so a skipped stage's partial
/// output is never returned.
pub fn checkpoint(progress: &dyn Progress) -> Result<()> {
    if progress.cancelled() {
        Err(Error::Cancelled)
    } else {
        Ok(())
    }
}

/// Passes on [`Progress::cancelled`] alone: for work that runs beside a stage that reports (the
/// orientation beside the jet fits), so that one stage shows at a time and both still stop.
pub(crate) struct CancelOnly<'a>(pub(crate) &'a dyn Progress);

impl Progress for CancelOnly<'_> {
    fn start(&self, _stage: &str, _total: u64) {}
    fn advance(&self, _done: u64) {}
    fn finish(&self) {}
    fn cancelled(&self) -> bool {
        self.0.cancelled()
    }
}

/// Ignores all progress.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _stage: &str, _total: u64) {}
    fn advance(&self, _done: u64) {}
    fn finish(&self) {}
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

    use super::*;
    use crate::curvature::{level_set, mesh, point_cloud};
    use crate::shapes::{self, Sphere, sample};
    use crate::surface::point_cloud::PointCloud;
    use crate::{Vec3, convert};

    /// Asks to stop once the first chunk of work has been reported.
    #[derive(Default)]
    struct StopAfterFirstChunk {
        stop: AtomicBool,
        chunks: AtomicU64,
    }

    impl Progress for StopAfterFirstChunk {
        fn start(&self, _: &str, _: u64) {}
        fn advance(&self, _: u64) {
            self.chunks.fetch_add(1, Ordering::Relaxed);
            self.stop.store(true, Ordering::Relaxed);
        }
        fn finish(&self) {}
        fn cancelled(&self) -> bool {
            self.stop.load(Ordering::Relaxed)
        }
    }

    #[test]
    fn every_estimator_stops_with_cancelled_when_asked() {
        let sphere = Sphere::new(Vec3::zeros(), 2.0).unwrap();
        let grid = convert::sparse_grid_from_shape(&sphere, 0.05, &Default::default()).unwrap();
        let stop = StopAfterFirstChunk::default();
        let e = level_set::estimate(&grid, &Default::default(), &stop).unwrap_err();
        assert!(matches!(e, Error::Cancelled), "{e}");

        let triangles = shapes::mesh::icosphere(Vec3::zeros(), 2.0, 64).unwrap();
        for method in [mesh::MeshMethod::Auto, mesh::MeshMethod::Tensor] {
            let stop = StopAfterFirstChunk::default();
            let params = mesh::MeshParams {
                method,
                ..Default::default()
            };
            let e = mesh::estimate(&triangles, &params, &stop).unwrap_err();
            assert!(matches!(e, Error::Cancelled), "{method:?}: {e}");
        }

        let cloud = PointCloud::from_points(&sample::uniform(&sphere, 50_000)).unwrap();
        let stop = StopAfterFirstChunk::default();
        let e = point_cloud::estimate(&cloud, &Default::default(), &stop).unwrap_err();
        assert!(matches!(e, Error::Cancelled), "{e}");
        let stop = StopAfterFirstChunk::default();
        let e = point_cloud::estimate_normals(&cloud, &Default::default(), &stop).unwrap_err();
        assert!(matches!(e, Error::Cancelled), "{e}");
        // the stage after the first report skipped its other chunks
        assert!(stop.chunks.load(Ordering::Relaxed) < 10);
    }
}
