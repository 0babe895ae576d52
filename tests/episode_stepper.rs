//! The core's episode stepper (`td_transfer::episode`): one step at a time is the same run
//! as whole episodes, `NoTransfer` is `TransferMethod::NoTransfer`, and errors leave the
//! learner in a state it can go on from.

use rand_core::{Rng, SeedableRng};
use td_transfer::episode::{Environment, Episodes, NoTransfer, OffsetSource, Stepper, Transition};
use td_transfer::mountain_car::{MountainCar3D, mapping_pool};
use td_transfer::tiles::HashedTiles;
use td_transfer::transfer::{Transfer, TransferMethod};
use td_transfer::{Error, Xoshiro256PlusPlus};
use td_transfer_lab::mountain_car::experiment::{Settings, train_source};
use td_transfer_lab::mountain_car::run::{HeapSarsa, LearningRun, heap_agent};

fn mc3d_agent() -> HeapSarsa {
    heap_agent(LearningRun::paper_mc3d(1).config, 1 << 16).unwrap()
}

/// Episode lengths of `episodes` MC3D episodes, whole (`Episodes::run`) or one step per
/// call (`Episodes::step`).
fn mc3d_run<O: OffsetSource<[f64]>>(offsets: &mut O, episodes: usize, by_step: bool) -> Vec<u32> {
    let mut env = MountainCar3D::new(5000).unwrap();
    let mut agent = mc3d_agent();
    let mut features = MountainCar3D::features(14, HashedTiles::new(16).unwrap()).unwrap();
    let mut stepper = Stepper::new([0u32; 70], [0.0; 5]);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut run = Episodes::new();
    let mut out = Vec::new();
    while out.len() < episodes {
        if by_step {
            if let Some(n) = run
                .step(
                    &mut env,
                    &mut agent,
                    &mut stepper,
                    &mut features,
                    offsets,
                    &mut rng,
                )
                .unwrap()
            {
                out.push(n);
            }
        } else {
            out.push(
                run.run(
                    &mut env,
                    &mut agent,
                    &mut stepper,
                    &mut features,
                    offsets,
                    &mut rng,
                )
                .unwrap(),
            );
        }
    }
    assert_eq!(
        run.total_steps(),
        out.iter().map(|&n| u64::from(n)).sum::<u64>()
    );
    out
}

#[test]
fn stepping_is_the_whole_episode_run() {
    assert_eq!(
        mc3d_run(&mut NoTransfer, 4, true),
        mc3d_run(&mut NoTransfer, 4, false)
    );
}

#[test]
fn no_transfer_unit_is_the_no_transfer_method() {
    let settings = Settings::paper(20, 4);
    let (source, _) = train_source(&settings.source, 5).unwrap();
    let mut method = Transfer::new(TransferMethod::NoTransfer, &source, mapping_pool()).unwrap();
    assert_eq!(
        mc3d_run(&mut method, 4, false),
        mc3d_run(&mut NoTransfer, 4, false)
    );
    let mut va = Transfer::new(
        TransferMethod::from_name("value-addition-mean", 0).unwrap(),
        &source,
        mapping_pool(),
    )
    .unwrap();
    let with = mc3d_run(&mut va, 4, true);
    assert!(va.usage().decisions() > 0);
    let mut va2 = Transfer::new(
        TransferMethod::from_name("value-addition-mean", 0).unwrap(),
        &source,
        mapping_pool(),
    )
    .unwrap();
    assert_eq!(with, mc3d_run(&mut va2, 4, false));
}

/// MC3D that fails its `fail_at`-th step.
struct Failing {
    inner: MountainCar3D,
    steps: u32,
    fail_at: u32,
}

impl Environment for Failing {
    type Observation = [f64; 4];
    fn num_actions(&self) -> usize {
        MountainCar3D::ACTIONS
    }
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<[f64; 4], Error> {
        Environment::reset(&mut self.inner, rng)
    }
    fn step<R: Rng + ?Sized>(
        &mut self,
        a: usize,
        rng: &mut R,
    ) -> Result<Transition<[f64; 4]>, Error> {
        self.steps += 1;
        if self.steps == self.fail_at {
            return Err(Error::InvalidParameter {
                name: "test",
                expected: "no failure",
            });
        }
        Environment::step(&mut self.inner, a, rng)
    }
}

#[test]
fn an_error_abandons_the_episode_and_the_next_call_starts_anew() {
    let mut env = Failing {
        inner: MountainCar3D::new(5000).unwrap(),
        steps: 0,
        fail_at: 10,
    };
    let mut agent = mc3d_agent();
    let mut features = MountainCar3D::features(14, HashedTiles::new(16).unwrap()).unwrap();
    let mut stepper = Stepper::new([0u32; 70], [0.0; 5]);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut run = Episodes::new();
    let err = run.run(
        &mut env,
        &mut agent,
        &mut stepper,
        &mut features,
        &mut NoTransfer,
        &mut rng,
    );
    assert!(err.is_err());
    assert!(!agent.in_episode() && !run.in_episode());
    let n = run
        .run(
            &mut env,
            &mut agent,
            &mut stepper,
            &mut features,
            &mut NoTransfer,
            &mut rng,
        )
        .unwrap();
    assert!(n > 0);
    // Wrong scratch lengths are refused before the learner is touched.
    let mut short = Stepper::new([0u32; 70], [0.0; 4]);
    assert!(matches!(
        run.step(
            &mut env,
            &mut agent,
            &mut short,
            &mut features,
            &mut NoTransfer,
            &mut rng
        ),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(!agent.in_episode());
}
