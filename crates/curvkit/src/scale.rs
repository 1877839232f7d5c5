//! Power-of-two working scales. Estimators square and cube lengths (areas, cotangents, moments),
//! which overflow for coordinates near 1e155 and underflow near 1e-155 although the lengths
//! themselves are fine. They run instead on coordinates multiplied by a power of two that brings
//! the data's extent near 1 and multiply their results back: a power of two changes only the
//! exponent of a number, so the scaled computation is the exact image of the unscaled one wherever
//! the latter neither overflows nor underflows, and scaling back is exact.

/// Extents within `2^±SAFE_ORDERS` are used as they are: their squares and cubes stay far inside
/// the f64 range, and ordinary data keeps bitwise the results it had without a working scale.
const SAFE_ORDERS: i64 = 100;

/// The binary exponent of `m`'s leading digit, as stored (`-1023` for zero and subnormals).
fn exponent(m: f64) -> i64 {
    ((m.to_bits() >> 52) & 0x7ff) as i64 - 1023
}

/// A power of two `p` such that `|m|·p` lies in `[1, 2)` for every normal `m` (and is a normal
/// number for subnormal `m` and within a factor 2 of `[1, 2)` for the largest finite ones,
/// where `p` itself would not be representable).
pub(crate) fn normalising_power_of_two(m: f64) -> f64 {
    let biased = (1023 - exponent(m)).clamp(1, 2046) as u64;
    f64::from_bits(biased << 52)
}

/// The factor, a power of two, by which coordinates spanning `extent` are multiplied before
/// estimating: 1 where the extent is within `2^±SAFE_ORDERS` (or zero or not finite, which the
/// estimators report on their own), otherwise the one that brings it into `[1, 2)`.
pub(crate) fn working_scale(extent: f64) -> f64 {
    if !(extent.is_finite() && extent > 0.0) || exponent(extent).abs() <= SAFE_ORDERS {
        1.0
    } else {
        normalising_power_of_two(extent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalised_values_land_in_one_to_two() {
        for m in [
            1.0,
            3.0,
            1e-300,
            1e300,
            7e155,
            2e-155,
            f64::MIN_POSITIVE,
            0.75,
        ] {
            let p = normalising_power_of_two(m);
            assert_eq!(p.log2().fract(), 0.0, "{m}: {p} is a power of two");
            assert!((1.0..2.0).contains(&(m * p)), "{m} · {p} = {}", m * p);
        }
        assert!((m_max_scaled() - 2.0).abs() <= 2.0);
        assert!((normalising_power_of_two(5e-324) * 5e-324).is_normal());
    }

    fn m_max_scaled() -> f64 {
        f64::MAX * normalising_power_of_two(f64::MAX)
    }

    #[test]
    fn ordinary_extents_keep_their_units() {
        for extent in [1e-30, 1.0, 4e3, 1e30, 0.0, f64::INFINITY, f64::NAN] {
            assert_eq!(working_scale(extent), 1.0, "{extent}");
        }
        assert_eq!(
            working_scale(1e155) * 1e155,
            1e155 * normalising_power_of_two(1e155)
        );
        assert!((1.0..2.0).contains(&(working_scale(1e-155) * 1e-155)));
    }
}
