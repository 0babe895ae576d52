//! Algorithm 1 (Value-Addition) and the other transfer methods on small hand-computed Q
//! tables.

use rand_core::SeedableRng;
use td_transfer::mapping::{ActionMapping, IndexStateMapping, InterTaskMapping};
use td_transfer::transfer::{Criterion, SourceQ, Transfer, TransferMethod};
use td_transfer::{Error, Xoshiro256PlusPlus};

/// A one-variable source task with 2 actions whose values depend only on the state's
/// value: state 1.0 → [-1, -3], 2.0 → [-2.5, -0.5], 3.0 → [-2, -2], 4.0 → [0, -10],
/// anything else → [-9, -9].
struct Table;

impl SourceQ for Table {
    fn num_actions(&self) -> usize {
        2
    }
    fn num_inputs(&self) -> usize {
        1
    }
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        let v = match state[0] {
            1.0 => [-1.0, -3.0],
            2.0 => [-2.5, -0.5],
            3.0 => [-2.0, -2.0],
            4.0 => [0.0, -10.0],
            _ => [-9.0, -9.0],
        };
        out.copy_from_slice(&v);
        Ok(())
    }
}

/// Target: 3 variables, 3 actions. Mapping i reads target variable i; action maps:
/// m0: b0→a0, b1→a1, b2 unmapped; m1: b0→a1, b1 unmapped, b2→a0; m2: b2→a0, b1→a1.
fn pool() -> Vec<InterTaskMapping<IndexStateMapping>> {
    let am = |to: [Option<usize>; 3]| ActionMapping::new(3, 2, &to).unwrap();
    vec![
        InterTaskMapping::new(
            IndexStateMapping::new(3, &[0]).unwrap(),
            am([Some(0), Some(1), None]),
        ),
        InterTaskMapping::new(
            IndexStateMapping::new(3, &[1]).unwrap(),
            am([Some(1), None, Some(0)]),
        ),
        InterTaskMapping::new(
            IndexStateMapping::new(3, &[2]).unwrap(),
            am([None, Some(1), Some(0)]),
        ),
    ]
}

fn run(method: TransferMethod, target: [f64; 3]) -> (Option<usize>, [f64; 3]) {
    let mut t = Transfer::new(method, Table, pool()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut out = [f64::NAN; 3];
    let chosen = t.offsets(&target, &mut rng, &mut out).unwrap();
    (chosen, out)
}

#[test]
fn mean_criterion_picks_the_highest_mean_even_when_all_are_negative() {
    // Means: m0 (state 1) -2, m1 (state 2) -1.5, m2 (state 3) -2. Starting the best mean at
    // 0, as Algorithm 1's line 2 reads, would pick nothing better than the default.
    let (chosen, out) = run(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        [1.0, 2.0, 3.0],
    );
    assert_eq!(chosen, Some(1));
    // m1: b0 gets Q(s, a1) = -0.5, b1 is unmapped (0), b2 gets Q(s, a0) = -2.5.
    assert_eq!(out, [-0.5, 0.0, -2.5]);
}

#[test]
fn max_criterion_can_disagree_with_the_mean() {
    // Target [4, 3, 9]: m0 (state 4) has mean -5 and max 0, m1 (state 3) mean -2 and max
    // -2, m2 (state 9) mean and max -9. The mean picks m1, the max picks m0.
    let target = [4.0, 3.0, 9.0];
    let (chosen, out) = run(TransferMethod::ValueAddition(Criterion::MeanQ), target);
    assert_eq!(chosen, Some(1));
    assert_eq!(out, [-2.0, 0.0, -2.0]);
    let (chosen, out) = run(TransferMethod::ValueAddition(Criterion::MaxQ), target);
    assert_eq!(chosen, Some(0));
    assert_eq!(out, [0.0, -10.0, 0.0]);
}

#[test]
fn ties_go_to_the_earliest_mapping() {
    // Target [1, 9, 3]: means m0 -2, m1 -9, m2 -2 (a tie between m0 and m2).
    let (chosen, out) = run(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        [1.0, 9.0, 3.0],
    );
    assert_eq!(chosen, Some(0));
    assert_eq!(out, [-1.0, -3.0, 0.0]);
}

#[test]
fn q_value_reuse_no_transfer_and_random() {
    let (chosen, out) = run(TransferMethod::QValueReuse { mapping: 2 }, [1.0, 2.0, 3.0]);
    assert_eq!(chosen, Some(2));
    assert_eq!(out, [0.0, -2.0, -2.0]);
    let (chosen, out) = run(TransferMethod::NoTransfer, [1.0, 2.0, 3.0]);
    assert_eq!(chosen, None);
    assert_eq!(out, [0.0; 3]);
    let mut t = Transfer::new(TransferMethod::RandomMapping, Table, pool()).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let mut out = [0.0; 3];
    for _ in 0..3000 {
        t.offsets(&[1.0, 2.0, 3.0], &mut rng, &mut out).unwrap();
    }
    for i in 0..3 {
        assert!(
            (0.3..0.37).contains(&t.usage().share(i)),
            "{}",
            t.usage().share(i)
        );
    }
}

#[test]
fn usage_records_share_and_mean_state() {
    let mut t = Transfer::new(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        Table,
        pool(),
    )
    .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut out = [0.0; 3];
    t.offsets(&[1.0, 2.0, 3.0], &mut rng, &mut out).unwrap(); // m1
    t.offsets(&[1.0, 2.0, 5.0], &mut rng, &mut out).unwrap(); // m1 (m2 now -9)
    t.offsets(&[1.0, 7.0, 7.0], &mut rng, &mut out).unwrap(); // m0
    let u = t.usage();
    assert_eq!(u.decisions(), 3);
    assert!((u.share(1) - 2.0 / 3.0).abs() < 1e-15);
    let mut mean = [0.0; 3];
    assert!(u.mean_state(1, &mut mean).unwrap());
    assert_eq!(mean, [1.0, 2.0, 4.0]);
    assert!(!u.mean_state(2, &mut mean).unwrap());
}

#[test]
fn invalid_pools_and_inputs_are_rejected() {
    let empty: Vec<InterTaskMapping<IndexStateMapping>> = Vec::new();
    assert!(Transfer::new(TransferMethod::NoTransfer, Table, empty).is_err());
    assert!(Transfer::new(TransferMethod::QValueReuse { mapping: 3 }, Table, pool()).is_err());
    let wrong_source = vec![InterTaskMapping::new(
        IndexStateMapping::new(3, &[0, 1]).unwrap(),
        ActionMapping::new(3, 2, &[None, None, None]).unwrap(),
    )];
    assert!(Transfer::new(TransferMethod::NoTransfer, Table, wrong_source).is_err());
    let mut t = Transfer::new(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        Table,
        pool(),
    )
    .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut out = [0.0; 3];
    assert!(matches!(
        t.offsets(&[1.0, f64::NAN, 3.0], &mut rng, &mut out),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        t.offsets(&[1.0, 2.0], &mut rng, &mut out),
        Err(Error::LengthMismatch { .. })
    ));
    assert_eq!(t.usage().decisions(), 0);
}
