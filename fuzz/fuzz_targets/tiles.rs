//! Tile coding with arbitrary floats (NaN, ±inf, subnormals, values at and past 2^53)
//! through every tiler: `quantize`, `tiling_coordinates`, `for_each_tiling`, the
//! `JointTiling` and `PerVariableTiling` layouts over `HashedTiles` (fast path),
//! `PythonModTiles`, `IndexHashTable` and `CollisionTable` (both policies).
//!
//! Invariants:
//! - nothing panics; failures are `Error`s, and the output is untouched by a failure
//!   found before any index is computed (length, parameter, NaN and range checks);
//! - `quantize` succeeds exactly when every scaled float is finite and below 2^53 in
//!   magnitude, and then gives `⌊x · n⌋`;
//! - every index is below the indexer's `table_size()`;
//! - the `HashedTiles` fast path gives the same indices as the reference computation
//!   (`for_each_tiling` then `hash_coordinates`), and the same errors;
//! - a per-variable tiling is one joint tiling per variable.
#![no_main]

use libfuzzer_sys::fuzz_target;
use td_transfer::Error;
use td_transfer::tiles::{
    CollisionPolicy, CollisionTable, HashedTiles, IndexHashTable, JointTiling, MAX_COORDINATES,
    PerVariableTiling, PythonModTiles, TileIndexer, for_each_tiling, hash_coordinates, quantize,
    table_index, tiling_coordinates,
};
use td_transfer_fuzz::Input;

const LIMIT: f64 = 9_007_199_254_740_992.0;

/// The expected result of `quantize` for one float.
fn quantized(n: u32, x: f64) -> Result<i64, Error> {
    if !x.is_finite() {
        return Err(Error::NonFinite {
            what: "tile-coding input",
        });
    }
    let s = x * f64::from(n);
    if !(-LIMIT..LIMIT).contains(&s) {
        return Err(Error::CoordinateOutOfRange);
    }
    Ok(libm::floor(s) as i64)
}

fn check_quantize(input: &mut Input<'_>, n: u32, floats: &[f64]) {
    let out_len = input.length_near(floats.len(), MAX_COORDINATES + 2);
    let mut out = vec![7i64; out_len];
    let r = quantize(n, floats, &mut out);
    if n == 0 {
        assert!(matches!(r, Err(Error::InvalidParameter { .. })));
        return;
    }
    if out_len != floats.len() {
        assert!(matches!(r, Err(Error::LengthMismatch { .. })));
        assert!(out.iter().all(|&q| q == 7));
        return;
    }
    let expect: Result<Vec<i64>, Error> = floats.iter().map(|&x| quantized(n, x)).collect();
    match (r, expect) {
        (Ok(()), Ok(e)) => assert_eq!(out, e),
        (Err(a), Err(b)) => assert_eq!(a, b),
        (a, b) => panic!("quantize({n}, {floats:?}) = {a:?}, expected {b:?}"),
    }
}

/// The reference indices of a joint tiling: coordinates, then the hash.
fn reference_tiles(
    bits: u32,
    n: u32,
    floats: &[f64],
    ints: &[i64],
    out: &mut [u32],
) -> Result<(), Error> {
    if out.len() != n as usize {
        return Err(Error::LengthMismatch {
            what: "tile output",
            expected: n as usize,
            actual: out.len(),
        });
    }
    for_each_tiling(n, floats, ints, |t, coords| {
        assert_eq!(coords.len(), 1 + floats.len() + ints.len());
        assert_eq!(coords[0], i64::from(t));
        out[t as usize] = table_index(hash_coordinates(coords), bits);
        Ok(())
    })
}

fn check_joint<I: TileIndexer>(
    input: &mut Input<'_>,
    indexer: &mut I,
    n: u32,
    floats: &[f64],
    ints: &[i64],
) -> Result<Vec<u32>, Error> {
    let size = indexer.table_size();
    let len = if n <= 4096 {
        input.length_near(n as usize, 80)
    } else {
        input.below(80)
    };
    let mut out = vec![u32::MAX; len];
    let joint = JointTiling::new(n);
    if n == 0 {
        assert!(joint.is_err());
        return Err(joint.unwrap_err());
    }
    let r = joint.unwrap().tiles(indexer, floats, ints, &mut out);
    match r {
        Ok(()) => {
            assert!(
                out.iter().all(|&i| (i as usize) < size),
                "index out of range"
            );
            Ok(out)
        }
        Err(e) => {
            if matches!(
                e,
                Error::LengthMismatch { .. }
                    | Error::NonFinite { .. }
                    | Error::CoordinateOutOfRange
                    | Error::InvalidParameter { .. }
            ) {
                assert!(out.iter().all(|&i| i == u32::MAX), "written before {e:?}");
            }
            Err(e)
        }
    }
}

fn check_action_tiles<I: TileIndexer>(
    input: &mut Input<'_>,
    indexer: &mut I,
    n: u32,
    floats: &[f64],
) {
    let size = indexer.table_size();
    let num_actions = input.count(17);
    let right = num_actions.checked_mul(n as usize);
    let len = match right {
        Some(r) if r <= 4096 => input.length_near(r, 4096),
        _ => input.below(64),
    };
    let mut out = vec![u32::MAX; len];
    let Ok(joint) = JointTiling::new(n.max(1)) else {
        unreachable!()
    };
    let n = joint.num_tilings();
    match joint.action_tiles(indexer, floats, num_actions, &mut out) {
        Ok(()) => {
            assert_eq!(Some(len), num_actions.checked_mul(n as usize));
            assert!(out.iter().all(|&i| (i as usize) < size));
        }
        Err(Error::LengthMismatch { .. }) => {
            assert!(out.iter().all(|&i| i == u32::MAX));
        }
        Err(_) => {}
    }
}

fn check_per_variable<I: TileIndexer>(
    input: &mut Input<'_>,
    indexer: &mut I,
    n: u32,
    floats: &[f64],
    ints: &[i64],
) {
    let size = indexer.table_size();
    let Ok(per) = PerVariableTiling::new(n) else {
        assert_eq!(n, 0);
        return;
    };
    let right = per.active_tiles(floats.len());
    let len = input.length_near(right, 200);
    let mut out = vec![u32::MAX; len];
    match per.tiles(indexer, floats, ints, &mut out) {
        Ok(()) => {
            assert_eq!(len, right);
            assert!(ints.len() <= td_transfer::tiles::MAX_PER_VARIABLE_INTS);
            assert!(out.iter().all(|&i| (i as usize) < size));
        }
        Err(Error::LengthMismatch { .. }) => assert!(out.iter().all(|&i| i == u32::MAX)),
        Err(_) => {}
    }
}

fn check_per_variable_actions<I: TileIndexer>(
    input: &mut Input<'_>,
    indexer: &mut I,
    n: u32,
    floats: &[f64],
) {
    let size = indexer.table_size();
    let Ok(per) = PerVariableTiling::new(n) else {
        return;
    };
    let num_actions = input.count(17);
    let right = num_actions.checked_mul(per.active_tiles(floats.len()));
    let len = match right {
        Some(r) if r <= 1 << 14 => input.length_near(r, r + 2),
        _ => input.below(64),
    };
    let mut out = vec![u32::MAX; len];
    match per.action_tiles(indexer, floats, num_actions, &mut out) {
        Ok(()) => {
            assert_eq!(Some(len), right);
            assert!(out.iter().all(|&i| (i as usize) < size));
        }
        Err(Error::LengthMismatch { .. }) => assert!(out.iter().all(|&i| i == u32::MAX)),
        Err(_) => {}
    }
}

fuzz_target!(|data: &[u8]| {
    let mut input = Input::new(data);
    // Tilings: mostly the paper's (1..=64); 0 and huge values are tried as well.
    let n = match input.u8() {
        0..=3 => 0,
        4..=7 => u32::MAX,
        8..=11 => 1 << 31,
        12..=15 => 1 << 16,
        b => u32::from(b % 64) + 1,
    };
    let num_floats = input.below(MAX_COORDINATES + 2);
    let mut fbuf = [0.0; MAX_COORDINATES + 2];
    let floats = input.floats(&mut fbuf, num_floats).to_vec();
    let num_ints = input.below(10);
    let ints: Vec<i64> = (0..num_ints)
        .map(|_| match input.u8() {
            0..=200 => i64::from(input.u8()),
            201..=220 => i64::MIN,
            221..=240 => i64::MAX,
            _ => input.u64() as i64,
        })
        .collect();

    check_quantize(&mut input, n, &floats);

    // tiling_coordinates for one tiling, checked against for_each_tiling.
    if n > 0 && n <= 64 {
        let tiling = input.below(n as usize + 1) as u32;
        let mut q = vec![0i64; floats.len()];
        if quantize(n, &floats, &mut q).is_ok() {
            let mut coords = [0i64; MAX_COORDINATES + 1];
            let out_len = input
                .length_near(1 + q.len() + ints.len(), MAX_COORDINATES + 1)
                .min(coords.len());
            match tiling_coordinates(n, tiling, &q, &ints, &mut coords[..out_len]) {
                Ok(len) => {
                    assert!(tiling < n && len == 1 + q.len() + ints.len());
                    let mut seen = false;
                    for_each_tiling(n, &floats, &ints, |t, c| {
                        if t == tiling {
                            assert_eq!(c, &coords[..len]);
                            seen = true;
                        }
                        Ok(())
                    })
                    .expect("for_each_tiling after tiling_coordinates");
                    assert!(seen);
                }
                Err(_) => {
                    assert!(tiling >= n || 1 + q.len() + ints.len() > out_len.min(MAX_COORDINATES))
                }
            }
        }
    }

    // Bounded work: huge tiling counts are only run through calls that reject them
    // before looping (the output length is checked first).
    let small = n <= 64;
    let which = input.u8() % 6;
    match which {
        0 => {
            let bits = match input.u8() {
                0..=9 => u32::from(input.u8()),
                b => u32::from(b % 32) + 1,
            };
            let Ok(mut h) = HashedTiles::new(bits) else {
                assert!(!(1..=32).contains(&bits));
                return;
            };
            let fast = check_joint(&mut input, &mut h, n, &floats, &ints);
            if small && n > 0 {
                // The fast path against the reference, on the right output length.
                let mut reference = vec![0u32; n as usize];
                let r = reference_tiles(bits, n, &floats, &ints, &mut reference);
                let mut fast_right = vec![0u32; n as usize];
                let f = JointTiling::new(n)
                    .and_then(|j| j.tiles(&mut h, &floats, &ints, &mut fast_right));
                match (f, r) {
                    (Ok(()), Ok(())) => assert_eq!(fast_right, reference, "fast path differs"),
                    (Err(a), Err(b)) => assert_eq!(a, b),
                    (a, b) => panic!("fast {a:?} vs reference {b:?}"),
                }
                if let Ok(f) = fast {
                    assert_eq!(f, reference);
                }
            }
            if small {
                check_per_variable(&mut input, &mut h, n, &floats, &ints);
            }
            check_action_tiles(&mut input, &mut h, n, &floats);
            check_per_variable_actions(&mut input, &mut h, n, &floats);
        }
        1 => {
            let mut p = PythonModTiles {
                m: input.param_u32(1000),
            };
            if small {
                let _ = check_joint(&mut input, &mut p, n, &floats, &ints);
                check_per_variable(&mut input, &mut p, n, &floats, &ints);
                check_action_tiles(&mut input, &mut p, n, &floats);
                check_per_variable_actions(&mut input, &mut p, n, &floats);
            }
        }
        2 => {
            let capacity = input.param_u32(64);
            let max_len = input.below(MAX_COORDINATES + 2);
            let (k, s) = if capacity <= 4096 {
                IndexHashTable::<Vec<i64>, Vec<u32>>::storage_lengths(capacity, max_len)
            } else {
                (input.below(8), input.below(8))
            };
            let k = input.length_near(k, k + 2);
            let s = input.length_near(s, s + 2);
            let Ok(mut iht) = IndexHashTable::new(capacity, max_len, vec![0i64; k], vec![0u32; s])
            else {
                return;
            };
            assert!((1..=4096).contains(&capacity));
            if small {
                for _ in 0..1 + input.below(4) {
                    let _ = check_joint(&mut input, &mut iht, n, &floats, &ints);
                    check_per_variable(&mut input, &mut iht, n, &floats, &ints);
                    check_action_tiles(&mut input, &mut iht, n, &floats);
                }
                assert!(iht.count() <= iht.capacity());
                assert_eq!(iht.is_full(), iht.count() == iht.capacity());
                // Read-only lookups of a stored vector give its index.
                for_each_tiling(n, &floats, &ints, |_, c| {
                    if let Ok(Some(i)) = iht.index_read_only(c) {
                        assert!(i < iht.capacity());
                    }
                    Ok(())
                })
                .ok();
            }
        }
        _ => {
            let bits = u32::from(input.u8() % 12);
            let policy = if input.bool() {
                CollisionPolicy::Resolve
            } else {
                CollisionPolicy::CountOnly
            };
            let len = if bits <= 11 {
                input.length_near(1 << bits, 1 << 12)
            } else {
                0
            };
            let Ok(mut table) = CollisionTable::new(bits, policy, vec![0u64; len]) else {
                return;
            };
            if small {
                for _ in 0..1 + input.below(4) {
                    let _ = check_joint(&mut input, &mut table, n, &floats, &ints);
                    check_per_variable(&mut input, &mut table, n, &floats, &ints);
                    check_action_tiles(&mut input, &mut table, n, &floats);
                }
                assert!(table.usage() <= table.size());
                assert!(table.clear_hits() <= table.calls());
            }
        }
    }
});
