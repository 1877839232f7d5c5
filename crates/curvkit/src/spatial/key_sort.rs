//! Sorting points by an integer key (grid cells, the Morton order of tree queries).

use rayon::prelude::*;

/// The keys (below `bound`) of `pts` in ascending order, with the point index of each, ties by
/// index: grid cells, and the Morton order of tree queries. Where key and index fit in 64 bits
/// together (grid cells of clouds below about 2²⁹ points) they are sorted as one packed integer,
/// half the bytes of a (key, index) pair to move.
pub(super) fn sort_by_key<const D: usize>(
    pts: &[[f64; D]],
    bound: u64,
    key: impl Fn(&[f64; D]) -> u64 + Sync,
) -> (Vec<u64>, Vec<u32>) {
    let bits = |max: u64| u64::BITS - max.leading_zeros();
    let index_bits = bits(pts.len().saturating_sub(1) as u64);
    if bits(bound.saturating_sub(1)) + index_bits <= u64::BITS {
        let mut packed: Vec<u64> = pts
            .par_iter()
            .enumerate()
            .map(|(i, p)| (key(p) << index_bits) | i as u64)
            .collect();
        packed.par_sort_unstable();
        let mask = (1u64 << index_bits) - 1;
        let ids = packed.par_iter().map(|&v| (v & mask) as u32).collect();
        let keys = packed.par_iter().map(|&v| v >> index_bits).collect();
        return (keys, ids);
    }
    let mut keyed: Vec<(u64, u32)> = pts
        .par_iter()
        .enumerate()
        .map(|(i, p)| (key(p), i as u32))
        .collect();
    keyed.par_sort_unstable();
    keyed.into_par_iter().unzip()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::sample::SplitMix64;

    #[test]
    fn key_sort_packs_keys_or_falls_back_to_pairs_alike() {
        let mut rng = SplitMix64(5);
        let pts: Vec<[f64; 3]> = (0..500)
            .map(|_| [rng.unit(), rng.unit(), rng.unit()])
            .collect();
        let key = |p: &[f64; 3]| (p[0] * 7.0) as u64 * 100 + (p[1] * 7.0) as u64;
        // 49 cells pack with the index; 2⁶⁴ cells leave no bits for it.
        let packed = sort_by_key(&pts, 700, key);
        let pairs = sort_by_key(&pts, u64::MAX, key);
        assert_eq!(packed, pairs);
        let mut want: Vec<(u64, u32)> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| (key(p), i as u32))
            .collect();
        want.sort();
        let (keys, ids): (Vec<u64>, Vec<u32>) = want.into_iter().unzip();
        assert_eq!(packed, (keys, ids));
    }
}
