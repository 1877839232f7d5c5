//! Cutting one output array into the disjoint parts that parallel workers fill, each its own
//! `&mut` slice, so that no worker needs a lock, an atomic or a serial concatenation afterwards.

/// `[0, a₀, a₀ + a₁, …]`: where each part starts, and the total last.
pub(crate) fn prefix_sums(lengths: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut starts = vec![0];
    let mut total = 0;
    for len in lengths {
        total += len;
        starts.push(total);
    }
    starts
}

/// `all` cut into the consecutive parts that start at `starts` (as from [`prefix_sums`]; the
/// last entry is where the last part ends).
pub(crate) fn split_by<'a, T>(mut all: &'a mut [T], starts: &[usize]) -> Vec<&'a mut [T]> {
    let mut parts = Vec::with_capacity(starts.len().saturating_sub(1));
    for pair in starts.windows(2) {
        let (part, rest) = std::mem::take(&mut all).split_at_mut(pair[1] - pair[0]);
        parts.push(part);
        all = rest;
    }
    parts
}
