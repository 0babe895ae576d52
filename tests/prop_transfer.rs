//! Property test: Value-Addition ([`Transfer::offsets`], its cached default, and
//! [`Transfer::offsets_naive`]) equals a brute-force reference written from the paper's
//! definition (Fachantidis et al., SETN 2014, Algorithm 1, with this crate's documented
//! readings) on random source Q tables and mapping pools; Q-value reuse and the random
//! mapping are checked the same way.
//!
//! The reference, per target state `s`:
//! 1. for every mapping `i` of the pool, in order, the source state `X^S_i(s)` (source
//!    variable `j` is target variable `from_i[j]`) and its source values
//!    `Q_S(X^S_i(s), a)` for every source action `a`;
//! 2. the mapping whose score (the mean over source actions, `Σ_a Q / |A_S|`, or for the
//!    max criterion the maximum) is the highest, ties to the earliest mapping (the best
//!    score starts at −∞, not at Algorithm 1's 0: the crate's documented choice);
//! 3. the offset of target action `b` is `Q_S(X^S_best(s), X^A_best(b))`, and 0 when
//!    `X^A_best(b)` is unmapped.

use proptest::prelude::*;
use rand_core::SeedableRng;
use td_transfer::mapping::{ActionMapping, IndexStateMapping, InterTaskMapping};
use td_transfer::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use td_transfer::rng::uniform_below;
use td_transfer::transfer::{Criterion, FrozenQ, SourceQ, Transfer, TransferMethod};
use td_transfer::{Error, Xoshiro256PlusPlus};

/// Values a target variable takes: few, so that mappings often give the same source
/// state (the case the cached decision shares work in) and scores often tie.
const LEVELS: usize = 3;

/// A source Q table over source states whose variables take the values `0..LEVELS`.
#[derive(Debug, Clone)]
struct Table {
    inputs: usize,
    actions: usize,
    /// `values[state_index · actions + a]`.
    values: Vec<f64>,
}

impl Table {
    fn state_index(&self, state: &[f64]) -> usize {
        state.iter().fold(0, |acc, &x| acc * LEVELS + x as usize)
    }
}

impl SourceQ for Table {
    fn num_actions(&self) -> usize {
        self.actions
    }
    fn num_inputs(&self) -> usize {
        self.inputs
    }
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        let i = self.state_index(state);
        out.copy_from_slice(&self.values[i * self.actions..(i + 1) * self.actions]);
        Ok(())
    }
}

#[derive(Debug, Clone)]
struct Mapping {
    from: Vec<usize>,
    to: Vec<Option<usize>>,
}

#[derive(Debug, Clone)]
struct Case {
    target_len: usize,
    target_actions: usize,
    table: Table,
    pool: Vec<Mapping>,
    states: Vec<Vec<f64>>,
    seed: u64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        1usize..=3,
        1usize..=5,
        1usize..=4,
        1usize..=5,
        1usize..=12,
        any::<bool>(),
    )
        .prop_flat_map(
            |(inputs, source_actions, target_len, target_actions, pool_len, integer)| {
                let cells = LEVELS.pow(inputs as u32) * source_actions;
                // Small integers make exact ties common; reals exercise the arithmetic.
                let value = if integer {
                    (-3i32..=0).prop_map(f64::from).boxed()
                } else {
                    (-100.0f64..100.0).boxed()
                };
                let mapping = (
                    proptest::collection::vec(0..target_len, inputs),
                    proptest::collection::vec(
                        proptest::option::weighted(0.8, 0..source_actions),
                        target_actions,
                    ),
                )
                    .prop_map(|(from, to)| Mapping { from, to });
                (
                    proptest::collection::vec(value, cells),
                    proptest::collection::vec(mapping, pool_len),
                    proptest::collection::vec(
                        proptest::collection::vec((0..LEVELS).prop_map(|v| v as f64), target_len),
                        1..20,
                    ),
                    any::<u64>(),
                )
                    .prop_map(move |(values, pool, states, seed)| Case {
                        target_len,
                        target_actions,
                        table: Table {
                            inputs,
                            actions: source_actions,
                            values,
                        },
                        pool,
                        states,
                        seed,
                    })
            },
        )
}

fn build_pool(c: &Case) -> Vec<InterTaskMapping<IndexStateMapping>> {
    c.pool
        .iter()
        .map(|m| {
            InterTaskMapping::new(
                IndexStateMapping::new(c.target_len, &m.from).unwrap(),
                ActionMapping::new(c.target_actions, c.table.actions, &m.to).unwrap(),
            )
        })
        .collect()
}

/// Source values of mapping `m` in target state `s`.
fn mapped_values<Q: SourceQ>(source: &Q, m: &Mapping, s: &[f64]) -> Vec<f64> {
    let src: Vec<f64> = m.from.iter().map(|&i| s[i]).collect();
    let mut v = vec![0.0; source.num_actions()];
    source.values(&src, &mut v).unwrap();
    v
}

/// The offsets of mapping `m` given its source values.
fn offsets_of(m: &Mapping, v: &[f64]) -> Vec<f64> {
    m.to.iter().map(|a| a.map_or(0.0, |a| v[a])).collect()
}

/// The brute-force Value-Addition decision of the module docs.
fn reference<Q: SourceQ>(
    source: &Q,
    pool: &[Mapping],
    criterion: Criterion,
    s: &[f64],
) -> (usize, Vec<f64>) {
    let mut best: Option<(usize, f64)> = None;
    for (i, m) in pool.iter().enumerate() {
        let v = mapped_values(source, m, s);
        let score = match criterion {
            Criterion::MeanQ => v.iter().sum::<f64>() / v.len() as f64,
            Criterion::MaxQ => v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        };
        if best.is_none_or(|(_, b)| score > b) {
            best = Some((i, score));
        }
    }
    let (i, _) = best.expect("a non-empty pool");
    (i, offsets_of(&pool[i], &mapped_values(source, &pool[i], s)))
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Checks every method of `Transfer` over `source` against the reference on every state.
fn check_all<Q: SourceQ + Copy>(c: &Case, source: Q) -> Result<(), TestCaseError> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(c.seed);
    let mut out = vec![f64::NAN; c.target_actions];
    for criterion in [Criterion::MeanQ, Criterion::MaxQ] {
        let method = TransferMethod::ValueAddition(criterion);
        let mut t = Transfer::new(method, source, build_pool(c)).unwrap();
        let mut counts = vec![0u64; c.pool.len()];
        for s in &c.states {
            let (want_i, want) = reference(&source, &c.pool, criterion, s);
            counts[want_i] += 1;
            let got_i = t.offsets(s, &mut rng, &mut out).unwrap();
            prop_assert_eq!(
                got_i,
                Some(want_i),
                "{:?} mapping, state {:?}",
                criterion,
                s
            );
            prop_assert_eq!(
                bits(&out),
                bits(&want),
                "{:?} offsets, state {:?}",
                criterion,
                s
            );
            out.fill(f64::NAN);
            let naive_i = t.offsets_naive(s, &mut rng, &mut out).unwrap();
            prop_assert_eq!(naive_i, Some(want_i));
            prop_assert_eq!(bits(&out), bits(&want));
            counts[want_i] += 1;
        }
        for (i, &n) in counts.iter().enumerate() {
            prop_assert_eq!(t.usage().chosen(i), n);
        }
    }
    for reuse in [0, c.pool.len() - 1] {
        let mut t = Transfer::new(
            TransferMethod::QValueReuse { mapping: reuse },
            source,
            build_pool(c),
        )
        .unwrap();
        for s in &c.states {
            let want = offsets_of(&c.pool[reuse], &mapped_values(&source, &c.pool[reuse], s));
            prop_assert_eq!(t.offsets(s, &mut rng, &mut out).unwrap(), Some(reuse));
            prop_assert_eq!(bits(&out), bits(&want));
        }
    }
    let mut t = Transfer::new(TransferMethod::RandomMapping, source, build_pool(c)).unwrap();
    for s in &c.states {
        // One uniform_below(pool size) per decision, the documented draw.
        let mut probe = rng.clone();
        let i = uniform_below(&mut probe, c.pool.len() as u64) as usize;
        let want = offsets_of(&c.pool[i], &mapped_values(&source, &c.pool[i], s));
        prop_assert_eq!(t.offsets(s, &mut rng, &mut out).unwrap(), Some(i));
        prop_assert_eq!(bits(&out), bits(&want));
        prop_assert_eq!(&rng, &probe);
    }
    let mut t = Transfer::new(TransferMethod::NoTransfer, source, build_pool(c)).unwrap();
    prop_assert_eq!(t.offsets(&c.states[0], &mut rng, &mut out).unwrap(), None);
    prop_assert!(out.iter().all(|&x| x == 0.0));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Over a random Q table (values in `0..LEVELS` states per variable).
    #[test]
    fn value_addition_equals_the_brute_force_on_tables(c in case()) {
        check_all(&c, &c.table)?;
    }

    /// Over a frozen, tile-coded source Q with random weights (the form sources take in
    /// the experiments), with the same pools and states.
    #[test]
    fn value_addition_equals_the_brute_force_on_frozen_q(
        c in case(),
        weights in proptest::collection::vec(-50.0f64..50.0, 1 << 6),
        layout in prop_oneof![Just(TileLayout::Joint), Just(TileLayout::PerVariable)],
        tilings in 1u32..=4,
    ) {
        let mut widths = [0.0; MAX_INPUTS];
        widths[..c.table.inputs].fill(0.75);
        let meta = QMeta {
            num_actions: c.table.actions as u32,
            num_tilings: tilings,
            layout,
            hash_bits: 6,
            num_inputs: c.table.inputs as u32,
            tile_widths: widths,
        };
        let frozen = FrozenQ::new(meta, weights).unwrap();
        check_all(&c, &frozen)?;
    }
}
