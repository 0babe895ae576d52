//! tiles3-compatible tile coordinates.
//!
//! The caller scales each float so that one unit is one tile width (as in tiles3). For
//! `n` tilings, each float `x_i` is quantised to `q_i = ⌊x_i · n⌋`; tiling `t` is offset
//! by `t · (1 + 2i)` in dimension `i`, and its coordinate vector is
//! `[t, ⌊(q_0 + t)/n⌋, ⌊(q_1 + 3t)/n⌋, …, ints…]`. Division is floor division, so
//! negative inputs fall into the correct tile (truncating division would merge the tiles
//! either side of zero).
//!
//! # References
//! R. S. Sutton, "Tile Coding Software, version 3.0beta" (`tiles3.py`), function `tiles`.

use crate::error::Error;

/// The most coordinates one tiling's vector can hold: the tiling number, the floats and
/// the ints together.
pub const MAX_COORDINATES: usize = 24;

/// The exactly representable integer range for quantised floats: |x · tilings| < 2^53.
const QUANT_LIMIT: f64 = 9_007_199_254_740_992.0;

/// Quantises scaled floats for `num_tilings` tilings: `out[i] = ⌊floats[i] · num_tilings⌋`.
///
/// # Errors
/// [`Error::NonFinite`] for NaN or infinite input, [`Error::CoordinateOutOfRange`] when
/// `|floats[i] · num_tilings| ≥ 2^53`, [`Error::LengthMismatch`] when `out` is not as long
/// as `floats`, [`Error::InvalidParameter`] when `num_tilings` is 0.
#[inline]
pub fn quantize(num_tilings: u32, floats: &[f64], out: &mut [i64]) -> Result<(), Error> {
    check_tilings(num_tilings)?;
    crate::error::check_len("quantized output", floats.len(), out.len())?;
    let n = f64::from(num_tilings);
    for (q, &x) in out.iter_mut().zip(floats) {
        *q = quantize_one(n, x)?;
    }
    Ok(())
}

/// `⌊x · n⌋` for a number of tilings `n ≥ 1` (as `f64`): one input of [`quantize`].
///
/// # Errors
/// As [`quantize`] for that input.
#[inline]
pub(crate) fn quantize_one(n: f64, x: f64) -> Result<i64, Error> {
    if !x.is_finite() {
        return Err(Error::NonFinite {
            what: "tile-coding input",
        });
    }
    // ⌊s⌋ is in [−2^53, 2^53) exactly when s is, and there the truncating cast is exact,
    // so one compare corrects it to the floor (the same value as `libm::floor`, without
    // the call).
    let scaled = x * n;
    if !(-QUANT_LIMIT..QUANT_LIMIT).contains(&scaled) {
        return Err(Error::CoordinateOutOfRange);
    }
    let t = scaled as i64;
    Ok(if (t as f64) > scaled { t - 1 } else { t })
}

/// Writes the coordinate vector of tiling `tiling` into `out` and returns its length
/// (`1 + quantized.len() + ints.len()`).
///
/// `quantized` is the output of [`quantize`] for the same `num_tilings`.
///
/// # Errors
/// [`Error::InvalidParameter`] when `tiling ≥ num_tilings` or the vector would exceed
/// [`MAX_COORDINATES`]; [`Error::LengthMismatch`] when `out` is too short.
pub fn tiling_coordinates(
    num_tilings: u32,
    tiling: u32,
    quantized: &[i64],
    ints: &[i64],
    out: &mut [i64],
) -> Result<usize, Error> {
    check_tilings(num_tilings)?;
    if tiling >= num_tilings {
        return Err(Error::InvalidParameter {
            name: "tiling",
            expected: "tiling < num_tilings",
        });
    }
    let len = 1 + quantized.len() + ints.len();
    if len > MAX_COORDINATES {
        return Err(Error::InvalidParameter {
            name: "floats and ints",
            expected: "at most MAX_COORDINATES - 1 values in all",
        });
    }
    if out.len() < len {
        return Err(Error::LengthMismatch {
            what: "coordinate output",
            expected: len,
            actual: out.len(),
        });
    }
    fill_coordinates(num_tilings, tiling, quantized, ints, out);
    Ok(len)
}

/// Calls `visit(tiling, coordinates)` for every tiling `0..num_tilings` in order.
///
/// This is the tiles3 coordinate computation with the hashing left to the caller, for users
/// who bring their own hash or table.
///
/// # Errors
/// The errors of [`quantize`] and [`tiling_coordinates`], and whatever `visit` returns.
pub fn for_each_tiling<F>(
    num_tilings: u32,
    floats: &[f64],
    ints: &[i64],
    mut visit: F,
) -> Result<(), Error>
where
    F: FnMut(u32, &[i64]) -> Result<(), Error>,
{
    check_tilings(num_tilings)?;
    if 1 + floats.len() + ints.len() > MAX_COORDINATES {
        return Err(Error::InvalidParameter {
            name: "floats and ints",
            expected: "at most MAX_COORDINATES - 1 values in all",
        });
    }
    let mut q = [0i64; MAX_COORDINATES];
    let q = &mut q[..floats.len()];
    quantize(num_tilings, floats, q)?;
    let mut coords = [0i64; MAX_COORDINATES];
    let len = 1 + floats.len() + ints.len();
    for t in 0..num_tilings {
        fill_coordinates(num_tilings, t, q, ints, &mut coords);
        visit(t, &coords[..len])?;
    }
    Ok(())
}

/// The unchecked core of the coordinate computation; callers guarantee the lengths.
#[inline]
fn fill_coordinates(
    num_tilings: u32,
    tiling: u32,
    quantized: &[i64],
    ints: &[i64],
    out: &mut [i64],
) {
    let n = i64::from(num_tilings);
    let t = i64::from(tiling);
    out[0] = t;
    let mut offset = t;
    for (o, &q) in out[1..].iter_mut().zip(quantized) {
        *o = (q + offset).div_euclid(n);
        offset += 2 * t;
    }
    out[1 + quantized.len()..1 + quantized.len() + ints.len()].copy_from_slice(ints);
}

fn check_tilings(num_tilings: u32) -> Result<(), Error> {
    if num_tilings == 0 {
        Err(Error::InvalidParameter {
            name: "num_tilings",
            expected: "at least 1",
        })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::SeedableRng;

    fn coords_of(num_tilings: u32, floats: &[f64], ints: &[i64]) -> [[i64; 3]; 4] {
        let mut all = [[0i64; 3]; 4];
        for_each_tiling(num_tilings, floats, ints, |t, c| {
            all[t as usize][..c.len()].copy_from_slice(c);
            Ok(())
        })
        .unwrap();
        all
    }

    #[test]
    fn negative_inputs_floor_like_tiles3() {
        // tiles3: tiles(None, 4, [-0.6]) == [[0,-1],[1,-1],[2,-1],[3,0]]
        let c = coords_of(4, &[-0.6], &[]);
        assert_eq!([c[0][1], c[1][1], c[2][1], c[3][1]], [-1, -1, -1, 0]);
        // x = 0.1 and x = -0.1 share 3 of 4 tiles (truncating division would merge all 4).
        let p = coords_of(4, &[0.1], &[]);
        assert_eq!([p[0][1], p[1][1], p[2][1], p[3][1]], [0, 0, 0, 0]);
        let m = coords_of(4, &[-0.1], &[]);
        assert_eq!([m[0][1], m[1][1], m[2][1], m[3][1]], [-1, 0, 0, 0]);
    }

    #[test]
    fn quantize_is_libm_floor() {
        let mut rng = crate::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut q = [0i64; 1];
        let specials = [0.0, -0.0, 0.5, -0.5, -1.0, 1.0, -1e-300, 4503599627370495.5];
        for i in 0..200_000 {
            let x = match i {
                i if i < specials.len() => specials[i],
                _ => {
                    let e = crate::rng::uniform_below(&mut rng, 60) as i32 - 20;
                    (crate::rng::uniform_f64(&mut rng) - 0.5) * libm::pow(2.0, f64::from(e))
                }
            };
            for n in [1u32, 3, 14, 32] {
                // The previous definition: floor first, then the range check.
                let f = libm::floor(x * f64::from(n));
                let want = if (-QUANT_LIMIT..QUANT_LIMIT).contains(&f) {
                    Ok(f as i64)
                } else {
                    Err(Error::CoordinateOutOfRange)
                };
                let got = quantize(n, &[x], &mut q).map(|()| q[0]);
                assert_eq!(got, want, "x = {x}, n = {n}");
            }
        }
        assert!(quantize(1, &[-QUANT_LIMIT], &mut q).is_ok());
        assert!(quantize(1, &[QUANT_LIMIT], &mut q).is_err());
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mut q = [0i64; 1];
        assert_eq!(
            quantize(4, &[f64::NAN], &mut q),
            Err(Error::NonFinite {
                what: "tile-coding input"
            })
        );
        assert_eq!(
            quantize(4, &[1e300], &mut q),
            Err(Error::CoordinateOutOfRange)
        );
        assert!(quantize(0, &[1.0], &mut q).is_err());
        let mut out = [0i64; 2];
        assert!(tiling_coordinates(4, 4, &[1], &[], &mut out).is_err());
        assert!(tiling_coordinates(4, 0, &[1], &[7], &mut out).is_err());
        assert_eq!(tiling_coordinates(4, 1, &[1], &[], &mut out), Ok(2));
        assert_eq!(out, [1, 0]);
    }
}
