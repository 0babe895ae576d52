//! # td-transfer-wasm
//!
//! [wasm-bindgen] handles over the `td-transfer` core for the browser demo of
//! **Value-Addition** transfer (Fachantidis, Partalas, Taylor & Vlahavas, SETN 2014,
//! §5.1): a Mountain Car 2D source trained in the page, then Mountain Car 3D learners with
//! and without transfer, stepped a few thousand environment steps per animation frame;
//! and Keepaway (§5.2): keepers learning from scratch or with Value-Addition from a 3v2
//! team trained in the page, stepped cycle by cycle on the core's simulator.
//!
//! Long-lived state (weights, traces, the frozen source) stays in wasm memory; each call
//! returns a small value or a short typed array; errors come back as `JsError` carrying
//! the core's [`td_transfer::Error`] message.
//!
//! | handle | what |
//! |---|---|
//! | [`SourceTrainer`] | an MC2D Sarsa(λ) learner with the paper's settings, trained N episodes per call, recording the tiles it visits |
//! | [`FrozenSource`] | its Q-function frozen with MC2D's observation box and its visit map, shared by learners without copying |
//! | [`Mc3dLearner`] | an MC3D learner with a transfer method (Value-Addition under a reading of Algorithm 1, [`Mc3dLearner::with_reading`]), stepped K steps per call |
//! | [`KeepawayTeam`] | learning keepers on the Keepaway simulator under a perception model (`full` or `server`), from scratch or with Value-Addition from a [`KeepawaySource`], stepped cycle by cycle |
//!
//! A seed means the same run as on the std side: [`Mc3dLearner`] and [`SourceTrainer`]
//! consume `Xoshiro256PlusPlus::seed_from_u64(seed)` exactly like
//! `td_transfer_lab::mountain_car::run::learn_with` (see [`engine`]), which the crate's native
//! and wasm tests check.
//!
//! [wasm-bindgen]: https://rustwasm.github.io/docs/wasm-bindgen/
#![forbid(unsafe_code)]

extern crate alloc;

pub mod engine;
pub mod keepaway;

use alloc::string::{String, ToString};
use alloc::vec::Vec;

use engine::{Mc2dSource, Offsets, POOL_SIZE, Runner, Settings};
use td_transfer::keepaway::Perception;
use td_transfer::mountain_car::{MAPPING_KINDS, MountainCar2D, MountainCar3D, mapping_pool};
use td_transfer::reading::{BestStart, Reading, Recognition, Ties};
use td_transfer::transfer::TransferMethod;
use wasm_bindgen::prelude::*;

fn js(e: td_transfer::Error) -> JsError {
    JsError::new(&e.to_string())
}

/// A Mountain Car 2D learner with the paper's source settings (14 tilings, α = 0.5,
/// λ = 0.95, ε = 0.1 decayed ×0.99 per episode, 2^20 hashed weights, 5000-step cap),
/// recording the tiles of the actions it takes (for the `visited` recognition).
#[wasm_bindgen]
#[derive(Debug)]
pub struct SourceTrainer {
    runner: Runner<MountainCar2D>,
}

#[wasm_bindgen]
impl SourceTrainer {
    /// A zero-weight learner whose generator is seeded from `seed`.
    ///
    /// # Errors
    /// None for the paper's settings (the core's parameter errors otherwise).
    #[wasm_bindgen(constructor)]
    pub fn new(seed: u64) -> Result<SourceTrainer, JsError> {
        Ok(Self {
            runner: Runner::recording(&Settings::paper_mc2d(), seed).map_err(js)?,
        })
    }

    /// Trains `episodes` more episodes and returns their lengths in steps.
    ///
    /// # Errors
    /// Any error of the core (none is expected).
    pub fn train(&mut self, episodes: u32) -> Result<Vec<u32>, JsError> {
        (0..episodes)
            .map(|_| self.runner.episode(&mut Offsets::None).map_err(js))
            .collect()
    }

    /// Episodes trained so far.
    pub fn episodes(&self) -> u32 {
        self.runner.finished().len() as u32
    }

    /// Lengths, in steps, of the finished episodes from index `from` on.
    #[wasm_bindgen(js_name = episodeSteps)]
    pub fn episode_steps(&self, from: u32) -> Vec<u32> {
        let f = self.runner.finished();
        f[(from as usize).min(f.len())..].to_vec()
    }

    /// The current exploration rate ε.
    pub fn epsilon(&self) -> f64 {
        self.runner.agent().epsilon()
    }

    /// Freezes a copy of the current Q-function, with MC2D's observation box and the visit
    /// map so far, as a transfer source.
    ///
    /// # Errors
    /// None for the paper's settings.
    pub fn freeze(&self) -> Result<FrozenSource, JsError> {
        Ok(FrozenSource {
            source: engine::freeze(&self.runner).map_err(js)?,
        })
    }
}

/// A trained MC2D Q-function that no longer learns: the source of transfer.
#[wasm_bindgen]
#[derive(Debug, Clone)]
pub struct FrozenSource {
    source: Mc2dSource,
}

#[wasm_bindgen]
impl FrozenSource {
    /// `Q_source(x, ẋ, a)` for the three MC2D actions (Left, Neutral, Right).
    ///
    /// # Errors
    /// A NaN or infinite state.
    pub fn values(&self, x: f64, v: f64) -> Result<Vec<f64>, JsError> {
        use td_transfer::transfer::SourceQ;
        let mut out = alloc::vec![0.0; MountainCar2D::ACTIONS];
        self.source.values(&[x, v], &mut out).map_err(js)?;
        Ok(out)
    }
}

/// A Mountain Car 3D learner with the paper's target settings (as the source but
/// α = 0.2), learning without transfer or with a transfer method over the seven mappings
/// of [`mapping_pool`].
#[wasm_bindgen]
#[derive(Debug)]
pub struct Mc3dLearner {
    runner: Runner<MountainCar3D>,
    offsets: Offsets,
    method: TransferMethod,
}

#[wasm_bindgen]
impl Mc3dLearner {
    /// Plain Sarsa(λ) seeded from `seed`.
    ///
    /// # Errors
    /// None for the paper's settings.
    #[wasm_bindgen(js_name = noTransfer)]
    pub fn no_transfer(seed: u64) -> Result<Mc3dLearner, JsError> {
        Ok(Self {
            runner: Runner::new(&Settings::paper_mc3d(), seed).map_err(js)?,
            offsets: Offsets::None,
            method: TransferMethod::NoTransfer,
        })
    }

    /// A learner that transfers from `source` with `method`, one of `no-transfer`,
    /// `random-mapping`, `q-value-reuse` (Table 1's mapping, pool entry 0),
    /// `value-addition-max` and `value-addition-mean` (the paper's method).
    ///
    /// # Errors
    /// An unknown method name.
    #[wasm_bindgen(js_name = withTransfer)]
    pub fn with_transfer(
        method: &str,
        source: &FrozenSource,
        seed: u64,
    ) -> Result<Mc3dLearner, JsError> {
        Self::build(method, source, seed, Reading::PAPER)
    }

    /// [`Mc3dLearner::with_transfer`] with Value-Addition deciding under the reading of
    /// Algorithm 1 named by `start` (`zero`, `negative-infinity`), `recognition` (`none`,
    /// `in-source-bounds`, `visited`) and `ties` (`first`, `random`); see
    /// [`td_transfer::reading`]. `with_transfer` is `negative-infinity`, `none`, `first`.
    /// The other methods ignore the reading.
    ///
    /// # Errors
    /// An unknown method or reading name (the message lists the valid ones).
    #[wasm_bindgen(js_name = withReading)]
    pub fn with_reading(
        method: &str,
        source: &FrozenSource,
        seed: u64,
        start: &str,
        recognition: &str,
        ties: &str,
    ) -> Result<Mc3dLearner, JsError> {
        Self::build(method, source, seed, reading(start, recognition, ties)?)
    }

    fn build(
        method: &str,
        source: &FrozenSource,
        seed: u64,
        reading: Reading,
    ) -> Result<Mc3dLearner, JsError> {
        let Some(m) = TransferMethod::from_name(method, td_transfer::mountain_car::TABLE_1_MAPPING)
        else {
            return Err(JsError::new(&alloc::format!(
                "unknown transfer method {method:?} (expected no-transfer, random-mapping, \
                 q-value-reuse, value-addition-max or value-addition-mean)"
            )));
        };
        Ok(Self {
            runner: Runner::new(&Settings::paper_mc3d(), seed).map_err(js)?,
            offsets: Offsets::transfer(m, source.source.clone(), reading).map_err(js)?,
            method: m,
        })
    }

    /// Advances `k` environment steps (episodes restart on their own) and returns how many
    /// episodes ended during the call.
    ///
    /// # Errors
    /// Any error of the core (none is expected).
    pub fn step(&mut self, k: u32) -> Result<u32, JsError> {
        let mut ended = 0;
        for _ in 0..k {
            if self.runner.step(&mut self.offsets).map_err(js)?.is_some() {
                ended += 1;
            }
        }
        Ok(ended)
    }

    /// Runs until the running (or next) episode ends; returns its length in steps.
    ///
    /// # Errors
    /// As [`Mc3dLearner::step`].
    pub fn episode(&mut self) -> Result<u32, JsError> {
        self.runner.episode(&mut self.offsets).map_err(js)
    }

    /// The car's state `[x, y, ẋ, ẏ]` (positions in [−1.2, 0.6], velocities in
    /// [−0.07, 0.07] per step).
    pub fn state(&self) -> Vec<f64> {
        self.runner.state().to_vec()
    }

    /// The action being executed: 0 Neutral, 1 West, 2 East, 3 South, 4 North.
    pub fn action(&self) -> u32 {
        self.runner.action() as u32
    }

    /// The pool index (0–6) of the mapping chosen at the last decision, −1 without
    /// transfer.
    #[wasm_bindgen(js_name = lastMapping)]
    pub fn last_mapping(&self) -> i32 {
        self.runner.last_mapping().map_or(-1, |m| m as i32)
    }

    /// The share, in [0, 1], of decisions that chose each of the seven mappings (all 0
    /// without transfer).
    #[wasm_bindgen(js_name = usageShares)]
    pub fn usage_shares(&self) -> Vec<f64> {
        self.offsets.shares().to_vec()
    }

    /// Decisions recorded by the transfer method.
    pub fn decisions(&self) -> f64 {
        self.offsets.decisions() as f64
    }

    /// Decisions at which no mapping was recognized, so that nothing was added (0 under
    /// the recognition `none`).
    pub fn unrecognized(&self) -> f64 {
        self.offsets.unrecognized() as f64
    }

    /// The reading's names `[start, recognition, ties]`.
    pub fn reading(&self) -> Vec<String> {
        let r = self.offsets.reading();
        alloc::vec![
            r.start.name().to_string(),
            r.recognition.name().to_string(),
            r.ties.name().to_string(),
        ]
    }

    /// Finished episodes.
    pub fn episodes(&self) -> u32 {
        self.runner.finished().len() as u32
    }

    /// Lengths, in steps, of the finished episodes from index `from` on (a truncated
    /// episode counts the 5000-step cap).
    #[wasm_bindgen(js_name = episodeSteps)]
    pub fn episode_steps(&self, from: u32) -> Vec<u32> {
        let f = self.runner.finished();
        f[(from as usize).min(f.len())..].to_vec()
    }

    /// Steps taken in the running episode.
    #[wasm_bindgen(js_name = stepsInEpisode)]
    pub fn steps_in_episode(&self) -> u32 {
        self.runner.steps_in_episode()
    }

    /// Environment steps over all episodes.
    #[wasm_bindgen(js_name = totalSteps)]
    pub fn total_steps(&self) -> f64 {
        self.runner.total_steps() as f64
    }

    /// The current exploration rate ε.
    pub fn epsilon(&self) -> f64 {
        self.runner.agent().epsilon()
    }

    /// The transfer method's name.
    pub fn method(&self) -> String {
        self.method.name().to_string()
    }

    /// Time to `threshold` steps per episode over the finished episodes, as the experiment
    /// measures it (mean of 10 consecutive episodes at or below the threshold):
    /// `[episode, environment steps]` (episode 1-based, steps of episodes 1 to it), or an
    /// empty array while not reached.
    ///
    /// # Errors
    /// A threshold that is not a positive finite number of steps.
    #[wasm_bindgen(js_name = timeToThreshold)]
    pub fn time_to_threshold(&self, threshold: f64) -> Result<Vec<f64>, JsError> {
        if !(threshold.is_finite() && threshold > 0.0) {
            // No number in the message: formatting an f64 would add ~20 kB to the module.
            return Err(JsError::new(
                "the threshold is not a positive finite number of steps",
            ));
        }
        Ok(
            engine::time_to_threshold(self.runner.finished(), threshold, engine::THRESHOLD_WINDOW)
                .map_or_else(Vec::new, |(e, t)| alloc::vec![e as f64, t as f64]),
        )
    }
}

/// The error for `given`, a name of the option `what` that the core's `from_name`
/// refused with `e`: it names `given` and lists the valid names.
fn named(what: &str, given: &str, e: td_transfer::Error) -> JsError {
    match e {
        td_transfer::Error::InvalidParameter { expected, .. } => JsError::new(&alloc::format!(
            "unknown {what} {given:?}: expected {expected}"
        )),
        e => js(e),
    }
}

/// The reading named by `start`, `recognition` and `ties`.
fn reading(start: &str, recognition: &str, ties: &str) -> Result<Reading, JsError> {
    Ok(Reading {
        start: BestStart::from_name(start).map_err(|e| named("start", start, e))?,
        recognition: Recognition::from_name(recognition)
            .map_err(|e| named("recognition", recognition, e))?,
        ties: Ties::from_name(ties).map_err(|e| named("ties", ties, e))?,
    })
}

/// The valid names of a reading's `kind` (`start`, `recognition` or `ties`), in the core's
/// order, the default ([`Reading::PAPER`]'s) first for `start` (`negative-infinity`),
/// `recognition` (`none`) and `ties` (`first`).
///
/// # Errors
/// An unknown kind.
#[wasm_bindgen(js_name = readingNames)]
pub fn reading_names(kind: &str) -> Result<Vec<String>, JsError> {
    fn names<T: Copy + PartialEq>(
        all: &[T],
        default: T,
        name: fn(T) -> &'static str,
    ) -> Vec<String> {
        let mut v: Vec<String> = alloc::vec![name(default).to_string()];
        v.extend(
            all.iter()
                .filter(|x| **x != default)
                .map(|x| name(*x).to_string()),
        );
        v
    }
    let p = Reading::PAPER;
    match kind {
        "start" => Ok(names(BestStart::ALL, p.start, BestStart::name)),
        "recognition" => Ok(names(Recognition::ALL, p.recognition, Recognition::name)),
        "ties" => Ok(names(Ties::ALL, p.ties, Ties::name)),
        _ => Err(JsError::new(&alloc::format!(
            "unknown reading option {kind:?} (expected start, recognition or ties)"
        ))),
    }
}

/// The random stream (`derive_seed(trial, stream)`) from which the experiment's agent
/// `method` learns: 1 for `no-transfer` up to 5 for `value-addition-mean`, in
/// `mc_transfer`'s agent order, so that a panel running `method` with trial seed `t` is
/// that agent of trial 0 of `mc_transfer --seed t`.
///
/// # Errors
/// An unknown method name.
#[wasm_bindgen(js_name = agentStream)]
pub fn agent_stream(method: &str) -> Result<u64, JsError> {
    engine::AGENT_ORDER
        .iter()
        .position(|m| *m == method)
        .map(|k| k as u64 + 1)
        .ok_or_else(|| {
            JsError::new(&alloc::format!(
                "unknown transfer method {method:?} (expected one of {})",
                engine::AGENT_ORDER.join(", ")
            ))
        })
}

/// The number of mappings in the pool (7).
#[wasm_bindgen(js_name = poolSize)]
pub fn pool_size() -> u32 {
    POOL_SIZE as u32
}

/// The kind of mapping `i` as the paper classifies it (`intuitive`, `intuitive actions`,
/// `intuitive states`, `not intuitive`); empty for `i` ≥ 7.
#[wasm_bindgen(js_name = mappingKind)]
pub fn mapping_kind(i: u32) -> String {
    MAPPING_KINDS
        .get(i as usize)
        .map_or_else(String::new, |k| (*k).to_string())
}

/// What mapping `i` maps, e.g. `x←x ẋ←ẋ | 0→0 W→L E→R S→– N→–` (source variable ← target
/// variable; target action → source action, `0` no push, `–` unmapped); empty for `i` ≥ 7.
#[wasm_bindgen(js_name = mappingDescription)]
pub fn mapping_description(i: u32) -> String {
    const VARS: [&str; 4] = ["x", "y", "ẋ", "ẏ"];
    const SRC_VARS: [&str; 2] = ["x", "ẋ"];
    const TARGET_ACTIONS: [&str; 5] = ["0", "W", "E", "S", "N"];
    const SOURCE_ACTIONS: [&str; 3] = ["L", "0", "R"];
    let pool = mapping_pool();
    let Some(m) = pool.get(i as usize) else {
        return String::new();
    };
    let mut s = String::new();
    for (src, t) in SRC_VARS.iter().zip(m.state.sources()) {
        s.push_str(src);
        s.push('←');
        s.push_str(VARS[t]);
        s.push(' ');
    }
    s.push('|');
    for (b, name) in TARGET_ACTIONS.iter().enumerate() {
        s.push(' ');
        s.push_str(name);
        s.push('→');
        s.push_str(m.action.source_action(b).map_or("–", |a| SOURCE_ACTIONS[a]));
    }
    s
}

/// The seed of stream `stream` of a trial seeded `trial_seed`, as the std experiment
/// (`mc_transfer`) derives it: stream 0 trains the source, stream 1 is no transfer and
/// stream 5 Value-Addition (mean).
#[wasm_bindgen(js_name = deriveSeed)]
pub fn derive_seed(trial_seed: u64, stream: u64) -> u64 {
    td_transfer::rng::derive_seed(trial_seed, stream)
}

/// The perception model named `name` (`full` or `server`).
fn perception(name: &str) -> Result<Perception, JsError> {
    Perception::from_name(name).map_err(|e| named("perception", name, e))
}

/// The names of the keepaway perception models ([`Perception`]), the default (`full`, the
/// exact state every cycle) first, then `server` (the soccer server's sees every 150 ms,
/// each player's world model, say and hear).
#[wasm_bindgen(js_name = perceptionNames)]
pub fn perception_names() -> Vec<String> {
    let default = Perception::default();
    let mut v = alloc::vec![default.name().to_string()];
    v.extend(
        Perception::ALL
            .iter()
            .filter(|p| **p != default)
            .map(|p| p.name().to_string()),
    );
    v
}

/// Learning keepers (the framework's Sarsa, 2^18 weights each) against hand-coded takers
/// on the core's Keepaway simulator, 25 × 25 m, episodes one after another, every player
/// perceiving the field by one model (`perceptionNames()`).
#[wasm_bindgen]
#[derive(Debug)]
pub struct KeepawayTeam {
    team: keepaway::Team,
}

#[wasm_bindgen]
impl KeepawayTeam {
    /// `keepers` v `takers` keepers (2–6 v 1–5) learning from scratch, seeded `seed`,
    /// whose players perceive the field by the model named `perception`: `full` (the
    /// exact state every cycle) or `server` (the soccer server's quantised sees every
    /// 150 ms, each player's own world model, say and hear; see
    /// [`td_transfer::keepaway::perception`]).
    ///
    /// # Errors
    /// Counts out of range; an unknown perception name (the message lists the valid
    /// ones).
    #[wasm_bindgen(js_name = fromScratch)]
    pub fn from_scratch(
        keepers: u32,
        takers: u32,
        seed: u64,
        perception: &str,
    ) -> Result<KeepawayTeam, JsError> {
        let p = self::perception(perception)?;
        Ok(Self {
            team: keepaway::Team::new(keepers as usize, takers as usize, p, seed, None)
                .map_err(js)?,
        })
    }

    /// Keepers that add Value-Addition (mean) offsets from `source` over every subset
    /// mapping of this task to the source's, perceiving the field by `perception` (as
    /// [`KeepawayTeam::from_scratch`]; the source may have learned under another model).
    ///
    /// # Errors
    /// Counts out of range, a source task larger than this one or an unknown perception
    /// name (the message lists the valid ones).
    #[wasm_bindgen(js_name = withValueAddition)]
    pub fn with_value_addition(
        keepers: u32,
        takers: u32,
        source: &KeepawaySource,
        seed: u64,
        perception: &str,
    ) -> Result<KeepawayTeam, JsError> {
        let p = self::perception(perception)?;
        let method = TransferMethod::ValueAddition(td_transfer::transfer::Criterion::MeanQ);
        Ok(Self {
            team: keepaway::Team::new(
                keepers as usize,
                takers as usize,
                p,
                seed,
                Some((method, &source.source)),
            )
            .map_err(js)?,
        })
    }

    /// The name of the model the players perceive the field by: `full` or `server`.
    pub fn perception(&self) -> String {
        self.team.sim().config().perception.name().to_string()
    }

    /// Advances up to `cycles` cycles of 100 ms, stopping early after `max_episodes`
    /// episode ends (0: no limit); returns the episodes that ended.
    ///
    /// # Errors
    /// Any error of the core (none is expected).
    pub fn run(&mut self, cycles: u32, max_episodes: u32) -> Result<u32, JsError> {
        let mut ended = 0;
        for _ in 0..cycles {
            if self.team.cycle().map_err(js)?.is_some() {
                ended += 1;
                if ended == max_episodes {
                    break;
                }
            }
        }
        Ok(ended)
    }

    /// The field for drawing: `[ball x, ball y, keeper 0 x, y, …, taker 0 x, y, …]` (m,
    /// origin at the region's centre).
    pub fn frame(&self) -> Vec<f64> {
        let sim = self.team.sim();
        let b = sim.ball().pos;
        let mut out = alloc::vec![b.x, b.y];
        for p in sim.keepers().iter().chain(sim.takers()) {
            out.push(p.body.pos.x);
            out.push(p.body.pos.y);
        }
        out
    }

    /// Keeper indices kept by the mapping chosen at the last decision (the deciding keeper
    /// first); empty without transfer or before a decision.
    #[wasm_bindgen(js_name = keptKeepers)]
    pub fn kept_keepers(&self) -> Vec<u32> {
        self.team.kept_keepers().to_vec()
    }

    /// Taker indices kept by the mapping chosen at the last decision.
    #[wasm_bindgen(js_name = keptTakers)]
    pub fn kept_takers(&self) -> Vec<u32> {
        self.team.kept_takers().to_vec()
    }

    /// Finished episodes.
    pub fn episodes(&self) -> u32 {
        self.team.finished().len() as u32
    }

    /// Durations, in cycles of 100 ms, of the finished episodes from index `from` on.
    #[wasm_bindgen(js_name = episodeCycles)]
    pub fn episode_cycles(&self, from: u32) -> Vec<u32> {
        let f = self.team.finished();
        f[(from as usize).min(f.len())..].to_vec()
    }

    /// Cycles of the running episode (0 between episodes).
    #[wasm_bindgen(js_name = cycleInEpisode)]
    pub fn cycle_in_episode(&self) -> u32 {
        if self.team.in_episode() {
            self.team.sim().cycle()
        } else {
            0
        }
    }

    /// Freezes the keepers as a transfer source.
    ///
    /// # Errors
    /// None in practice.
    pub fn freeze(&self) -> Result<KeepawaySource, JsError> {
        Ok(KeepawaySource {
            source: self.team.freeze().map_err(js)?,
        })
    }
}

/// Frozen keepers of a source task (e.g. 3v2).
#[wasm_bindgen]
#[derive(Debug, Clone)]
pub struct KeepawaySource {
    source: keepaway::SourceTeam,
}
