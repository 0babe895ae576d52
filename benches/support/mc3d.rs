//! The MC3D learning loop shared by `benches/core.rs` and `examples/bench_summary.rs`:
//! environment, the tiles of all 5 actions, optional transfer offsets, and one learner
//! step, with the default (lazy) or the eager reference Sarsa(λ).

use rand_core::SeedableRng;
use td_transfer::episode::{Episodes, OffsetSource, Stepper};
use td_transfer::mountain_car::{MountainCar3D, PAPER_MAX_STEPS};
use td_transfer::qfunction::{JointFeatures, QMeta};
use td_transfer::rng::{uniform_below, uniform_f64};
use td_transfer::tiles::HashedTiles;
use td_transfer::traces::TraceStrategy;
use td_transfer::transfer::FrozenQ;
use td_transfer::{SarsaLambda, Xoshiro256PlusPlus};
use td_transfer_lab::mountain_car::run::{LearningRun, TRACE_CAP};

/// One MC3D learner with trace strategy `S` in the middle of a run, stepped by the core's
/// episode stepper.
pub struct Mc3dLoop<S: TraceStrategy, O> {
    offsets: O,
    env: MountainCar3D,
    pub agent: SarsaLambda<Vec<f64>, Vec<u32>, TRACE_CAP, S>,
    features: JointFeatures<HashedTiles>,
    stepper: Stepper<[u32; 70], [f64; 5]>,
    episodes: Episodes,
    rng: Xoshiro256PlusPlus,
}

impl<S: TraceStrategy, O: OffsetSource<[f64]>> Mc3dLoop<S, O> {
    /// The paper's MC3D settings over `2^bits` weights, warmed up by 20 500 steps so that
    /// the trace list is in its steady state.
    pub fn new(offsets: O, bits: u32) -> Self {
        let settings = LearningRun::paper_mc3d(1);
        let mut s = Self {
            offsets,
            env: MountainCar3D::new(settings.max_steps).unwrap(),
            agent: SarsaLambda::new(settings.config, vec![0.0; 1 << bits], vec![0; 1 << bits])
                .unwrap(),
            features: MountainCar3D::features(14, HashedTiles::new(bits).unwrap()).unwrap(),
            stepper: Stepper::new([0; 70], [0.0; 5]),
            episodes: Episodes::new(),
            rng: Xoshiro256PlusPlus::seed_from_u64(5),
        };
        for _ in 0..20_500 {
            s.step();
        }
        s
    }

    /// One environment step and one learner step (and the next episode's start when the
    /// episode ended).
    pub fn step(&mut self) {
        self.episodes
            .step(
                &mut self.env,
                &mut self.agent,
                &mut self.stepper,
                &mut self.features,
                &mut self.offsets,
                &mut self.rng,
            )
            .unwrap();
    }
}

/// A frozen 14-tiling MC2D source with weights drawn uniformly from [-100, 0), standing in
/// for a trained one (the cost of a lookup does not depend on the values).
pub fn source() -> FrozenQ<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let meta: QMeta =
        td_transfer_lab::mountain_car::experiment::source_meta(&LearningRun::paper_mc2d(1))
            .unwrap();
    let weights = (0..meta.num_weights())
        .map(|_| -100.0 * uniform_f64(&mut rng))
        .collect();
    FrozenQ::new(meta, weights).unwrap()
}

/// Random MC3D states (unscaled).
pub fn mc3d_states(n: usize, seed: u64) -> Vec<[f64; 4]> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let p = |r: &mut Xoshiro256PlusPlus| -1.2 + 1.8 * uniform_f64(r);
            let v = |r: &mut Xoshiro256PlusPlus| -0.07 + 0.14 * uniform_f64(r);
            [p(&mut rng), p(&mut rng), v(&mut rng), v(&mut rng)]
        })
        .collect()
}

/// `n` consecutive MC3D states (unscaled) under uniformly random actions from the start
/// state, starting again when an episode ends: the locality a learner's tile coder sees
/// from one step to the next.
pub fn mc3d_trajectory(n: usize, seed: u64) -> Vec<[f64; 4]> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut env = MountainCar3D::new(PAPER_MAX_STEPS).unwrap();
    env.reset();
    (0..n)
        .map(|_| {
            let t = env.step(uniform_below(&mut rng, 5) as usize).unwrap();
            if t.terminated || t.truncated {
                env.reset()
            } else {
                t.observation
            }
        })
        .collect()
}
