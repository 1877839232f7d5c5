//! Visit stamps over the vertices of a mesh, for searches that must not see a vertex twice.

/// The vertices seen by one neighbourhood's search: a stamp per vertex of the mesh, equal to the
/// current generation when seen, so that starting a new neighbourhood is one increment instead
/// of a clear, and a test is one load (a hash set of the neighbourhood measured slower: two
/// loads and a hash per test). Allocated zeroed at the first search of a worker: the operating
/// system maps the pages lazily, and a worker touches only those of the vertices it searches.
#[derive(Debug, Default)]
pub(crate) struct StampSet {
    stamps: Vec<u32>,
    generation: u32,
}

impl StampSet {
    pub(crate) fn next_generation(&mut self, vertices: usize) {
        if self.stamps.len() != vertices {
            self.stamps = vec![0; vertices];
            self.generation = 0;
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            // After 2³² neighbourhoods the stamps would repeat: start clean.
            self.stamps.fill(0);
            self.generation = 1;
        }
    }

    /// Marks vertex `v` seen; true when it was not.
    #[inline]
    pub(crate) fn insert(&mut self, v: u32) -> bool {
        let stamp = &mut self.stamps[v as usize];
        let new = *stamp != self.generation;
        *stamp = self.generation;
        new
    }
}
