//! ε-greedy action selection with random tie-breaking.

use crate::rng::{uniform_below, uniform_f64};
use rand_core::Rng;

/// Picks an action from the action values `q` (at least one).
///
/// With probability `epsilon` a uniformly random action; otherwise a greedy one, with
/// ties (exactly equal values) broken uniformly at random.
///
/// Random draws, in order, so that a seed fixes the choice on every target:
/// 1. if `epsilon > 0`: one [`uniform_f64`]; explore when it is `< epsilon`, and then one
///    [`uniform_below`]`(q.len())` picks the action;
/// 2. if greedy and `k > 1` actions tie for the maximum: one [`uniform_below`]`(k)` picks
///    among them in index order.
///
/// No draw happens when `epsilon == 0` and the maximum is unique.
pub fn epsilon_greedy<R: Rng + ?Sized>(q: &[f64], epsilon: f64, rng: &mut R) -> usize {
    if epsilon > 0.0 && uniform_f64(rng) < epsilon {
        return uniform_below(rng, q.len() as u64) as usize;
    }
    greedy(q, rng)
}

/// The greedy action of `q`, ties broken uniformly at random (draw 2 of
/// [`epsilon_greedy`]).
pub fn greedy<R: Rng + ?Sized>(q: &[f64], rng: &mut R) -> usize {
    let mut best = f64::NEG_INFINITY;
    let mut ties = 0u64;
    for &v in q {
        if v > best {
            best = v;
            ties = 1;
        } else if v == best {
            ties += 1;
        }
    }
    let mut pick = uniform_below(rng, ties);
    for (a, &v) in q.iter().enumerate() {
        if v == best {
            if pick == 0 {
                return a;
            }
            pick -= 1;
        }
    }
    0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Xoshiro256PlusPlus;
    use rand_core::SeedableRng;

    #[test]
    fn greedy_breaks_ties_uniformly() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let q = [1.0, 5.0, 5.0, -2.0, 5.0];
        let mut counts = [0u32; 5];
        for _ in 0..3000 {
            counts[greedy(&q, &mut rng)] += 1;
        }
        assert_eq!(counts[0] + counts[3], 0);
        for c in [counts[1], counts[2], counts[4]] {
            assert!((850..1150).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn unique_maximum_draws_nothing() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let before = rng.clone();
        assert_eq!(epsilon_greedy(&[0.0, 2.0, 1.0], 0.0, &mut rng), 1);
        assert_eq!(rng, before);
    }

    #[test]
    fn full_exploration_is_uniform() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let mut counts = [0u32; 3];
        for _ in 0..3000 {
            counts[epsilon_greedy(&[0.0, 9.0, 1.0], 1.0, &mut rng)] += 1;
        }
        assert!(
            counts.iter().all(|&c| (850..1150).contains(&c)),
            "{counts:?}"
        );
    }
}
