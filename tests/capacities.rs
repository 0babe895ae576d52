//! Transfers sized to their use (issue 18) compute what the desktop capacities compute,
//! bit for bit: Mountain Car's `MountainCarTransfer` (no term cache) in whole learning
//! runs, and keepaway transfers whose term cache holds every pair, only some, or none.

use rand_core::SeedableRng;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::keepaway::KeepawayConfig;
use td_transfer::keepaway::mapping::{KeepawayMapping, mapping_pool};
use td_transfer::mapping::InterTaskMapping;
use td_transfer::mountain_car::{MountainCar3D, mapping_pool as mc_pool};
use td_transfer::rng::uniform_f64;
use td_transfer::transfer::{
    Criterion, KeepawayTransfer, MappingUsage, MountainCarTransfer, SourceQ, Transfer,
    TransferMethod,
};
use td_transfer_lab::keepaway::run::{freeze, train};
use td_transfer_lab::mountain_car::experiment::train_source;
use td_transfer_lab::mountain_car::run::{LearningRun, learn_with};

fn same_usage<const M: usize, const D: usize, const M2: usize, const D2: usize>(
    a: &MappingUsage<M, D>,
    b: &MappingUsage<M2, D2>,
    target_len: usize,
) {
    assert_eq!(a.decisions(), b.decisions());
    assert_eq!(a.mappings(), b.mappings());
    let (mut x, mut y) = (vec![0.0; target_len], vec![0.0; target_len]);
    for i in 0..a.mappings() {
        assert_eq!(a.chosen(i), b.chosen(i));
        assert_eq!(a.mean_state(i, &mut x), b.mean_state(i, &mut y));
        let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x), bits(&y), "mapping {i}");
    }
}

#[test]
fn mountain_car_transfer_learns_as_the_desktop_one() {
    let (source, _) = train_source(&LearningRun::paper_mc2d(20), 3).unwrap();
    let pool = mc_pool();
    let target = LearningRun::paper_mc3d(4);
    for method in [
        TransferMethod::ValueAddition(Criterion::MeanQ),
        TransferMethod::ValueAddition(Criterion::MaxQ),
        TransferMethod::RandomMapping,
        TransferMethod::QValueReuse { mapping: 2 },
    ] {
        let mut desktop = Transfer::new(method, &source, &pool).unwrap();
        let mut small: MountainCarTransfer<_, _> =
            MountainCarTransfer::with_capacity(method, &source, &pool).unwrap();
        let (_, a) = learn_with::<MountainCar3D, _>(&target, 9, &mut desktop).unwrap();
        let (_, b) = learn_with::<MountainCar3D, _>(&target, 9, &mut small).unwrap();
        assert_eq!(a, b, "{}", method.name());
        same_usage(desktop.usage(), small.usage(), 4);
    }
}

#[test]
fn capacities_are_checked() {
    let (source, _) = train_source(&LearningRun::paper_mc2d(1), 3).unwrap();
    let pool = mc_pool();
    let va = TransferMethod::ValueAddition(Criterion::MeanQ);
    type Idx = td_transfer::mapping::IndexStateMapping;
    // Six mappings of room for a pool of seven.
    assert!(Transfer::<_, _, Idx, 6, 4, 0>::with_capacity(va, &source, &pool).is_err());
    // Three target variables of room for four.
    assert!(Transfer::<_, _, Idx, 7, 3, 0>::with_capacity(va, &source, &pool).is_err());
    // A term cache that is not a power of two.
    assert!(Transfer::<_, _, Idx, 7, 4, 3>::with_capacity(va, &source, &pool).is_err());
    assert!(Transfer::<_, _, Idx, 7, 4, 32768>::with_capacity(va, &source, &pool).is_err());
    assert!(Transfer::<_, _, Idx, 7, 4, 16>::with_capacity(va, &source, &pool).is_ok());
}

fn keepaway_case<const M: usize, const D: usize, const E: usize>(
    target: (usize, usize),
    frozen: &td_transfer_lab::keepaway::run::KeeperSource,
) {
    assert!(frozen.is_separable());
    let pool: Vec<InterTaskMapping<KeepawayMapping>> = mapping_pool(target, (3, 2))
        .unwrap()
        .iter()
        .copied()
        .collect();
    let va = TransferMethod::ValueAddition(Criterion::MeanQ);
    let mut desktop = Transfer::new(va, frozen, &pool[..]).unwrap();
    let mut small: KeepawayTransfer<_, _, M, D, E> =
        KeepawayTransfer::with_capacity(va, frozen, &pool[..]).unwrap();
    assert!(desktop.planned_quantities().is_some());
    // Each case here has a plan exactly when its pairs fit (its quantities then do too).
    let pairs = pool.len() * frozen.num_inputs();
    assert_eq!(
        small.planned_quantities().is_some(),
        pairs <= 2 * E,
        "E = {E}"
    );
    let len = 2 * (target.0 + target.1);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
    let (mut a, mut b) = (vec![0.0; target.0], vec![0.0; target.0]);
    for _ in 0..200 {
        let s: Vec<f64> = (0..len)
            .map(|_| 30.0 * uniform_f64(&mut rng) - 15.0)
            .collect();
        let ma = desktop.offsets(&s, &mut rng, &mut a).unwrap();
        let mb = small.offsets(&s, &mut rng, &mut b).unwrap();
        assert_eq!(ma, mb);
        let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
    }
    same_usage(desktop.usage(), small.usage(), len);
}

#[test]
fn keepaway_transfers_of_any_cache_size_agree_with_the_desktop_one() {
    let (_, agents) = train(KeepawayConfig::new(3, 2), 60, 11).unwrap();
    let frozen = freeze(&agents, 3, 2, None).unwrap();
    // The memory table's sizes: every pair cached.
    keepaway_case::<9, 14, 128>((4, 3), &frozen[0]);
    keepaway_case::<100, 22, 2048>((6, 5), &frozen[0]);
    // A cache too small for a decision's pairs, and none at all.
    keepaway_case::<36, 18, 8>((5, 4), &frozen[0]);
    keepaway_case::<36, 18, 0>((5, 4), &frozen[0]);
}
