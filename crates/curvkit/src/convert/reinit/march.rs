//! Fast marching (Sethian 1996; Sethian, *Level Set Methods and Fast Marching Methods*, 1999,
//! ch. 8): points are accepted in increasing distance from a binary heap, each trial point's
//! distance solving the upwind discretisation of |∇T| = 1 from its accepted neighbours,
//!
//!   Σₐ αₐ² (T − βₐ)² = 1,
//!
//! with, per axis, the accepted neighbour T₁ nearer the front: first order α = 1/Δx, β = T₁;
//! second order, where the next point T₂ ≤ T₁ on that side is accepted too, the one-sided
//! difference (3T − 4T₁ + T₂)/(2Δx): α = 3/(2Δx), β = (4T₁ − T₂)/3 (Sethian 1999, eq. 8.6;
//! Chopp 2001, §2). Axes join in increasing β while the root stays above the next β, which keeps
//! the solution upwind. Marching stops past the band, so the work grows with the band, not the
//! volume. The two sides of the interface march separately: a point is only ever updated from
//! points on its own side.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use super::ReinitOrder;
use super::domain::{Domain, INSIDE, UNKNOWN};

/// A heap entry, ordered so that the smallest distance comes out first.
#[derive(Clone, Copy)]
struct Trial {
    distance: f64,
    point: usize,
}

impl PartialEq for Trial {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Trial {}

impl PartialOrd for Trial {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Trial {
    fn cmp(&self, other: &Self) -> Ordering {
        other.distance.total_cmp(&self.distance)
    }
}

/// Unsigned distances of the points and which are accepted.
pub(super) struct Arrivals {
    pub distance: Vec<f64>,
    pub accepted: Vec<bool>,
}

/// Marches out from the accepted `seeds` (point, unsigned distance) until every point within
/// `limit` of the interface is accepted: the inside and the outside side by side, each from the
/// seeds on its side. Every point's side must be known (not [`UNKNOWN`]); points of unknown
/// side are never reached.
pub(super) fn march<const D: usize>(
    domain: &Domain<D>,
    seeds: &[(usize, f64)],
    spacing: f64,
    order: ReinitOrder,
    limit: f64,
) -> Arrivals {
    let (inside, outside): (Vec<_>, Vec<_>) = seeds
        .iter()
        .filter(|(p, _)| domain.side[*p] != UNKNOWN)
        .partition(|(p, _)| domain.side[*p] == INSIDE);
    let (mut arrivals, outside) = rayon::join(
        || march_side(domain, &inside, spacing, order, limit),
        || march_side(domain, &outside, spacing, order, limit),
    );
    // the inside's arrays take the outside's values on its side
    arrivals
        .distance
        .par_iter_mut()
        .zip(arrivals.accepted.par_iter_mut())
        .zip(domain.side.par_iter())
        .enumerate()
        .filter(|(_, (_, side))| **side != INSIDE)
        .for_each(|(p, ((distance, accepted), _))| {
            *distance = outside.distance[p];
            *accepted = outside.accepted[p];
        });
    arrivals
}

/// The march of one side, from `seeds` all on that side.
fn march_side<const D: usize>(
    domain: &Domain<D>,
    seeds: &[(usize, f64)],
    spacing: f64,
    order: ReinitOrder,
    limit: f64,
) -> Arrivals {
    let mut state = Arrivals {
        distance: vec![f64::INFINITY; domain.len()],
        accepted: vec![false; domain.len()],
    };
    for &(p, d) in seeds {
        state.distance[p] = d;
        state.accepted[p] = true;
    }
    let mut heap = BinaryHeap::new();
    for &(p, _) in seeds {
        update_neighbours(domain, &mut state, &mut heap, p, spacing, order);
    }
    while let Some(Trial { distance, point }) = heap.pop() {
        if state.accepted[point] || distance > state.distance[point] {
            continue;
        }
        if distance > limit {
            break;
        }
        state.accepted[point] = true;
        update_neighbours(domain, &mut state, &mut heap, point, spacing, order);
    }
    state
}

/// Recomputes the distance of every star neighbour of the newly accepted point `p` on its side.
fn update_neighbours<const D: usize>(
    domain: &Domain<D>,
    state: &mut Arrivals,
    heap: &mut BinaryHeap<Trial>,
    p: usize,
    spacing: f64,
    order: ReinitOrder,
) {
    let side = domain.side[p];
    for a in 0..D {
        for forward in [false, true] {
            let Some(q) = domain.neighbour(p, a, forward) else {
                continue;
            };
            if state.accepted[q] || domain.side[q] != side {
                continue;
            }
            let t = arrival(domain, state, q, spacing, order);
            if t < state.distance[q] {
                state.distance[q] = t;
                heap.push(Trial {
                    distance: t,
                    point: q,
                });
            }
        }
    }
}

/// The upwind term (β, α²) of axis `a` at point `p`, from its accepted neighbours on its side;
/// `None` where neither is accepted.
fn axis_term<const D: usize>(
    domain: &Domain<D>,
    state: &Arrivals,
    p: usize,
    a: usize,
    spacing: f64,
    order: ReinitOrder,
) -> Option<(f64, f64)> {
    let side = domain.side[p];
    let usable = |q: usize| state.accepted[q] && domain.side[q] == side;
    let mut best: Option<(usize, bool)> = None;
    for forward in [false, true] {
        if let Some(q) = domain.neighbour(p, a, forward).filter(|&q| usable(q))
            && best.is_none_or(|(b, _)| state.distance[q] < state.distance[b])
        {
            best = Some((q, forward));
        }
    }
    let (q, forward) = best?;
    let t1 = state.distance[q];
    let inv = 1.0 / spacing;
    if order == ReinitOrder::Second
        && let Some(r) = domain.neighbour(q, a, forward).filter(|&r| usable(r))
        && state.distance[r] <= t1
    {
        let t2 = state.distance[r];
        return Some(((4.0 * t1 - t2) / 3.0, 2.25 * inv * inv));
    }
    Some((t1, inv * inv))
}

/// The solution of the upwind quadratic at point `p` (see the module docs).
fn arrival<const D: usize>(
    domain: &Domain<D>,
    state: &Arrivals,
    p: usize,
    spacing: f64,
    order: ReinitOrder,
) -> f64 {
    let mut terms = [(0.0, 0.0); 3];
    let mut n = 0;
    for a in 0..D {
        if let Some(term) = axis_term(domain, state, p, a, spacing, order) {
            terms[n] = term;
            n += 1;
        }
    }
    let terms = &mut terms[..n];
    terms.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    let (mut sa, mut sb, mut sc) = (0.0, 0.0, -1.0);
    let mut t = f64::INFINITY;
    for (k, &(beta, alpha2)) in terms.iter().enumerate() {
        // an axis whose neighbour arrives after the solution so far is not upwind
        if k > 0 && t <= beta {
            break;
        }
        let (a, b, c) = (sa + alpha2, sb + alpha2 * beta, sc + alpha2 * beta * beta);
        let disc = b * b - a * c;
        if disc < 0.0 {
            break;
        }
        (sa, sb, sc, t) = (a, b, c, (b + disc.sqrt()) / a);
    }
    t
}
