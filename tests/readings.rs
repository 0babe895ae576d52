//! Value-Addition under every reading of Algorithm 1 (issue 15): the decision against a
//! plain reference loop written from the reading's definition, the visit map against the
//! weights training moved, the random tie-break's draws, and the errors.

use rand_core::{Rng, SeedableRng};
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::mapping::StateMapping;
use td_transfer::mountain_car::{MAX_POSITION, MAX_SPEED, MIN_POSITION, mapping_pool};
use td_transfer::reading::{BestStart, Reading, Recognition, Ties};
use td_transfer::transfer::{Criterion, FrozenQ, SourceQ, Transfer, TransferMethod};
use td_transfer_lab::mountain_car::experiment::{Source, train_source};
use td_transfer_lab::mountain_car::run::{LearningRun, Memory};

fn source(episodes: usize, bits: u32) -> Source {
    let mut run = LearningRun::paper_mc2d(episodes);
    run.memory = Memory::Hashed { bits };
    train_source(&run, 5).unwrap().0
}

/// MC3D states spread over the state space, plus states whose velocities reach the
/// edges (where mappings 4 and 6 feed positions in as velocities).
fn states(n: usize, seed: u64) -> Vec<[f64; 4]> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut u =
        |lo: f64, hi: f64| lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (0..n)
        .map(|_| {
            [
                u(MIN_POSITION, MAX_POSITION),
                u(MIN_POSITION, MAX_POSITION),
                u(-MAX_SPEED, MAX_SPEED),
                u(-MAX_SPEED, MAX_SPEED),
            ]
        })
        .collect()
}

const READINGS: [Reading; 12] = {
    let mut all = [Reading::PAPER; 12];
    let starts = [BestStart::Zero, BestStart::NegativeInfinity];
    let recs = [
        Recognition::None,
        Recognition::InSourceBounds,
        Recognition::Visited,
    ];
    let ties = [Ties::First, Ties::Random];
    let mut k = 0;
    while k < 12 {
        all[k] = Reading {
            start: starts[k / 6],
            recognition: recs[(k / 2) % 3],
            ties: ties[k % 2],
        };
        k += 1;
    }
    all
};

/// The decision as the reading's definition states it, written independently of the
/// core's scan: `Some(candidates tied at the best)` or the fallback, or `None`.
fn reference(src: &Source, r: Reading, target: &[f64; 4]) -> (Vec<usize>, Option<usize>) {
    let mut scores = Vec::new();
    for (i, m) in mapping_pool().iter().enumerate() {
        let mut s = [0.0; 2];
        m.state.map_state(target, &mut s).unwrap();
        let ok = match r.recognition {
            Recognition::None => true,
            Recognition::InSourceBounds => {
                (MIN_POSITION..=MAX_POSITION).contains(&s[0])
                    && (-MAX_SPEED..=MAX_SPEED).contains(&s[1])
            }
            Recognition::Visited => src.recognizes(&s, Recognition::Visited).unwrap(),
        };
        if ok {
            let mut v = [0.0; 3];
            src.values(&s, &mut v).unwrap();
            scores.push((i, (v[0] + v[1] + v[2]) / 3.0));
        }
    }
    let start = if r.start == BestStart::Zero {
        0.0
    } else {
        f64::NEG_INFINITY
    };
    let best = scores.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
    if scores.is_empty() {
        return (vec![], None);
    }
    if best > start {
        let tied = scores.iter().filter(|s| s.1 == best).map(|s| s.0).collect();
        (tied, None)
    } else {
        (vec![], Some(scores[0].0))
    }
}

#[test]
fn every_reading_decides_as_its_definition_says() {
    let src = source(60, 16);
    let pool = mapping_pool();
    let mut seen_unrecognized = 0;
    let mut seen_fallback = 0;
    for r in READINGS {
        let method = TransferMethod::ValueAddition(Criterion::MeanQ);
        let mut t = Transfer::new(method, &src, &pool[..])
            .unwrap()
            .with_reading(r)
            .unwrap();
        let mut naive = Transfer::new(method, &src, &pool[..])
            .unwrap()
            .with_reading(r)
            .unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut rng_naive = rng.clone();
        let mut out = [0.0; 5];
        let mut out_naive = [0.0; 5];
        for x in states(400, 9) {
            let (tied, fallback) = reference(&src, r, &x);
            let before = rng.clone();
            let got = t.offsets(&x, &mut rng, &mut out).unwrap();
            let draws = before.clone() != rng;
            assert_eq!(
                naive
                    .offsets_naive(&x, &mut rng_naive, &mut out_naive)
                    .unwrap(),
                got,
                "{r:?}"
            );
            assert_eq!(out, out_naive, "{r:?}: the naive loop's offsets");
            match (got, fallback) {
                (None, _) => {
                    assert!(tied.is_empty() && fallback.is_none(), "{r:?} at {x:?}");
                    assert_eq!(out, [0.0; 5], "nothing added when nothing is recognized");
                    seen_unrecognized += 1;
                }
                (Some(i), Some(f)) => {
                    assert_eq!(i, f, "{r:?} at {x:?}: the first candidate");
                    seen_fallback += 1;
                }
                (Some(i), None) => {
                    assert!(tied.contains(&i), "{r:?} at {x:?}: {i} not among {tied:?}");
                    if r.ties == Ties::First {
                        assert_eq!(i, tied[0]);
                    }
                }
            }
            assert_eq!(
                draws,
                r.ties == Ties::Random && tied.len() > 1,
                "{r:?}: the stream is drawn from exactly when candidates tie"
            );
        }
        let u = t.usage();
        let chosen: u64 = (0..7).map(|i| u.chosen(i)).sum();
        assert_eq!(chosen + u.unrecognized(), u.decisions());
    }
    assert!(
        seen_unrecognized > 0 && seen_fallback > 0,
        "the states reach both cases"
    );
}

#[test]
fn random_ties_split_the_twin_mappings() {
    // Mappings 0 and 5 map the state alike, so they always tie; first-of-ties never
    // chooses 5.
    let src = source(60, 16);
    let pool = mapping_pool();
    let method = TransferMethod::ValueAddition(Criterion::MeanQ);
    let mut counts = [[0u32; 7]; 2];
    for (k, ties) in [Ties::First, Ties::Random].into_iter().enumerate() {
        let r = Reading {
            ties,
            ..Reading::PAPER
        };
        let mut t = Transfer::new(method, &src, &pool[..])
            .unwrap()
            .with_reading(r)
            .unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut out = [0.0; 5];
        for x in states(2000, 4) {
            if let Some(i) = t.offsets(&x, &mut rng, &mut out).unwrap() {
                counts[k][i] += 1;
            }
        }
    }
    assert_eq!(counts[0][5], 0);
    let (zero, five) = (counts[1][0], counts[1][5]);
    assert!(zero + five > 100, "{counts:?}");
    assert!(five * 3 > zero && zero * 3 > five, "about even: {counts:?}");
}

#[test]
fn the_visit_map_holds_every_weight_training_moved() {
    let src = source(40, 16);
    let visits = src.visits().expect("train_source records visits");
    let moved: Vec<usize> = (0..src.weights().len())
        .filter(|&i| src.weights()[i] != 0.0)
        .collect();
    assert!(moved.len() > 1000);
    for &i in &moved {
        assert!(
            visits.contains(i as u32),
            "weight {i} moved but is not marked visited"
        );
    }
    // Every visited tile got a TD update with trace 1, so it moved unless its TD errors
    // summed to exactly 0.
    let visited = visits.count();
    assert!(
        visited >= moved.len() && visited - moved.len() <= moved.len() / 1000,
        "{visited} visited, {} moved",
        moved.len()
    );
}

#[test]
fn readings_need_what_the_source_holds() {
    let src = source(2, 12);
    let bare = FrozenQ::new(*src.meta(), src.weights().to_vec()).unwrap();
    let pool = mapping_pool();
    let method = TransferMethod::ValueAddition(Criterion::MeanQ);
    for recognition in [Recognition::InSourceBounds, Recognition::Visited] {
        let r = Reading {
            recognition,
            ..Reading::PAPER
        };
        let e = Transfer::new(method, &bare, &pool[..])
            .unwrap()
            .with_reading(r)
            .unwrap_err();
        assert!(e.to_string().contains(recognition.name()), "{e}");
        assert!(
            Transfer::new(method, &src, &pool[..])
                .unwrap()
                .with_reading(r)
                .is_ok()
        );
    }
    let e = Recognition::from_name("seen").unwrap_err().to_string();
    assert!(e.contains("none, in-source-bounds, visited"), "{e}");
    let wrong = td_transfer::recognition::VisitMap::new(vec![0u8; 2], 16).unwrap();
    assert!(
        bare.clone().with_visits(wrong).is_err(),
        "a map of another table size"
    );
    let b = td_transfer::recognition::ObservationBox::new(&[0.0], &[1.0]).unwrap();
    assert!(
        bare.with_observation_box(b).is_err(),
        "a box of another dimension"
    );
}

#[test]
fn the_keepaway_box_is_the_declared_table() {
    use td_transfer::keepaway::KeepawayConfig;
    let b = KeepawayConfig::new(3, 2).observation_box().unwrap();
    let (d, h) = (
        25.0 * std::f64::consts::SQRT_2,
        12.5 * std::f64::consts::SQRT_2,
    );
    let want = [h, d, d, d, d, h, h, h, h, d, d, 180.0, 180.0];
    assert_eq!(b.high().len(), want.len());
    for (got, want) in b.high().iter().zip(want) {
        assert!((got - want).abs() < 1e-12, "{:?}", b.high());
    }
    assert!(b.low().iter().all(|&l| l == 0.0));
    assert!(KeepawayConfig::new(7, 2).observation_box().is_err());
}

#[test]
fn keepaway_sources_recognize_in_bounds_through_the_term_table() {
    use td_transfer_lab::keepaway::run::{freeze, keeper_agents, term_tables};
    let agents = keeper_agents(3, 2).unwrap();
    let frozen = freeze(&agents, 3, 2, None).unwrap();
    let tables = term_tables(&frozen).unwrap();
    let inside = [5.0; 13];
    let mut outside = inside;
    outside[0] = 30.0;
    assert!(
        tables[0]
            .recognizes(&inside, Recognition::InSourceBounds)
            .unwrap()
    );
    assert!(
        !tables[0]
            .recognizes(&outside, Recognition::InSourceBounds)
            .unwrap()
    );
    assert!(
        !tables[0].can_recognize(Recognition::Visited),
        "keepaway sources record no visits"
    );
}

#[test]
fn keepaway_sources_record_each_keepers_visits() {
    use td_transfer::keepaway::Perception;
    use td_transfer_lab::keepaway::experiment::train_source;
    let frozen = &train_source((3, 2), &[30], Perception::Full, 4).unwrap()[0].3;
    for (i, f) in frozen.iter().enumerate() {
        let v = f.visits().expect("keepaway sources record visits");
        let moved = f.weights().iter().filter(|&&w| w != 0.0).count();
        assert!(moved > 100, "keeper {i}");
        for (j, &w) in f.weights().iter().enumerate() {
            assert!(
                w == 0.0 || v.contains(j as u32),
                "keeper {i}: weight {j} moved unvisited"
            );
        }
        assert!(
            v.count() >= moved && v.count() - moved <= moved / 100,
            "keeper {i}: {} visited, {moved} moved",
            v.count()
        );
    }
    let tables = td_transfer_lab::keepaway::run::term_tables(frozen).unwrap();
    assert!(tables[0].can_recognize(Recognition::Visited));
}
