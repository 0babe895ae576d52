//! The cached Value-Addition decision (the default of `Transfer::offsets`) against the
//! naive loop of Algorithm 1 (`Transfer::offsets_naive`) on random inputs: the same
//! mapping, the same offsets bit for bit, the same usage record, and fewer source
//! evaluations when mapped states coincide.

use rand_core::SeedableRng;
use std::cell::Cell;
use td_transfer::mountain_car::{MountainCar2D, mapping_pool};
use td_transfer::qfunction::{QMeta, TileLayout};
use td_transfer::rng::{uniform_below, uniform_f64};
use td_transfer::transfer::{Criterion, FrozenQ, SourceQ, Transfer, TransferMethod};
use td_transfer::{Error, Xoshiro256PlusPlus};
use td_transfer_lab::mountain_car::experiment::source_meta;
use td_transfer_lab::mountain_car::run::LearningRun;

/// Counts the source evaluations of the wrapped Q-function.
struct Counting<'a> {
    q: &'a FrozenQ<Vec<f64>>,
    calls: Cell<u64>,
}

impl SourceQ for Counting<'_> {
    fn num_actions(&self) -> usize {
        self.q.num_actions()
    }
    fn num_inputs(&self) -> usize {
        self.q.num_inputs()
    }
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        self.calls.set(self.calls.get() + 1);
        self.q.values(state, out)
    }
}

fn random_source(meta: QMeta, seed: u64) -> FrozenQ<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    // Coarse values (multiples of 1/4) so that exact score ties between mappings happen.
    let weights = (0..meta.num_weights())
        .map(|_| -(uniform_below(&mut rng, 40) as f64) / 4.0)
        .collect();
    FrozenQ::new(meta, weights).unwrap()
}

#[test]
fn cached_value_addition_equals_the_naive_loop() {
    let mut meta = source_meta(&LearningRun::paper_mc2d(1)).unwrap();
    assert_eq!(meta.layout, TileLayout::Joint);
    meta.hash_bits = 12;
    let src = random_source(meta, 5);
    let pool = mapping_pool();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
    for criterion in [Criterion::MeanQ, Criterion::MaxQ] {
        let (cached_src, naive_src) = (
            Counting {
                q: &src,
                calls: Cell::new(0),
            },
            Counting {
                q: &src,
                calls: Cell::new(0),
            },
        );
        let method = TransferMethod::ValueAddition(criterion);
        let mut cached = Transfer::new(method, &cached_src, &pool[..]).unwrap();
        let mut naive = Transfer::new(method, &naive_src, &pool[..]).unwrap();
        let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
        let mut r = Xoshiro256PlusPlus::seed_from_u64(0);
        for case in 0..20_000 {
            let p = |rng: &mut Xoshiro256PlusPlus| -1.2 + 1.8 * uniform_f64(rng);
            let v = |rng: &mut Xoshiro256PlusPlus| -0.07 + 0.14 * uniform_f64(rng);
            let mut s = [p(&mut rng), p(&mut rng), v(&mut rng), v(&mut rng)];
            // Make mapped states coincide: equal positions, equal velocities, or both.
            match case % 4 {
                1 => s[1] = s[0],
                2 => s[3] = s[2],
                3 => (s[1], s[3]) = (s[0], s[2]),
                _ => {}
            }
            let mc = cached.offsets(&s, &mut r, &mut a).unwrap();
            let mn = naive.offsets_naive(&s, &mut r, &mut b).unwrap();
            assert_eq!(mc, mn, "case {case}: {s:?}");
            assert_eq!(
                a.map(f64::to_bits),
                b.map(f64::to_bits),
                "case {case}: {s:?}"
            );
        }
        assert_eq!(cached.usage(), naive.usage());
        let (c, n) = (cached_src.calls.get(), naive_src.calls.get());
        assert_eq!(n, 20_000 * pool.len() as u64);
        assert!(c < n, "{c} cached source evaluations, {n} naive");
        eprintln!("{criterion:?}: {c} source evaluations cached, {n} naive");
    }
    // The other methods take the same path either way.
    let mut reuse =
        Transfer::new(TransferMethod::QValueReuse { mapping: 2 }, &src, &pool[..]).unwrap();
    let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
    let s = [-0.5, 0.1, 0.01, -0.02];
    let mut r = Xoshiro256PlusPlus::seed_from_u64(0);
    assert_eq!(
        reuse.offsets(&s, &mut r, &mut a).unwrap(),
        reuse.offsets_naive(&s, &mut r, &mut b).unwrap()
    );
    assert_eq!(a, b);
    assert_eq!(MountainCar2D::ACTIONS, src.num_actions());
}
