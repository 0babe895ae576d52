//! Mountain Car in two and three dimensions.
//!
//! # Mountain Car 2D
//!
//! **Description.** An under-powered car in a valley must rock back and forth to drive up
//! the right hill (Moore 1990; Sutton 1996; the dynamics of Sutton's 2000 C++ code and of
//! Gymnasium's `MountainCar-v0`, without its 200-step limit).
//!
//! **Observation** `[f64; 2]`:
//!
//! | index | meaning  | min   | max  | unit                 |
//! |-------|----------|-------|------|----------------------|
//! | 0     | position | −1.2  | 0.6  | position units       |
//! | 1     | velocity | −0.07 | 0.07 | position units/step  |
//!
//! **Actions** ([`Mc2dAction`]): 0 Left (push −1), 1 Neutral, 2 Right (push +1).
//!
//! **Transition** with push `p ∈ {−1, 0, 1}`, using the position *before* the step:
//! ```text
//! v' = clip(v + 0.001 p − 0.0025 cos(3x), −0.07, 0.07)
//! x' = clip(x + v', −1.2, 0.6);   if x' = −1.2 and v' < 0 then v' = 0
//! ```
//! **Reward** −1 on every step, the goal step included.
//!
//! **Start** at rest at x = −0.5 ([`MountainCar2D::reset_to`] sets any valid state).
//!
//! **Episode end.** *Terminated* when x' ≥ 0.5. *Truncated* when `max_steps` steps have
//! passed without reaching the goal (the paper: 5000).
//!
//! # Mountain Car 3D
//!
//! **Description.** The same car on a two-dimensional landscape; it must reach the
//! corner where both coordinates are at least 0.5 (Taylor, Kuhlmann & Stone, AAMAS 2008,
//! the environment of Partalas' RL-Library code).
//!
//! **Observation** `[f64; 4]`:
//!
//! | index | meaning    | min   | max  | unit                |
//! |-------|------------|-------|------|---------------------|
//! | 0     | x          | −1.2  | 0.6  | position units      |
//! | 1     | y          | −1.2  | 0.6  | position units      |
//! | 2     | velocity ẋ | −0.07 | 0.07 | position units/step |
//! | 3     | velocity ẏ | −0.07 | 0.07 | position units/step |
//!
//! **Actions** ([`Mc3dAction`]): 0 Neutral, 1 West (ẋ −), 2 East (ẋ +), 3 South (ẏ −),
//! 4 North (ẏ +).
//!
//! **Transition**, per axis with push `p_x, p_y ∈ {−1, 0, 1}`:
//! ```text
//! ẋ' = clip(ẋ + 0.001 p_x − 0.0025 cos(3x), ±0.07);   ẏ' likewise with y
//! x' = clip(x + ẋ', −1.2, 0.6);   y' likewise
//! if x' = −1.2 and ẋ' < 0, or x' = 0.6 and ẋ' > 0, then ẋ' = 0;   ẏ' likewise
//! ```
//! Unlike the 2-D task, the velocity is zeroed at both walls. Published text has typos
//! that the code avoids: gravity −0.025 (the MASTER paper), velocity range ±0.007 and
//! action effect ±0.0007 (elsewhere); every implementation uses the values above.
//!
//! **Reward** −1 on every step.
//!
//! **Start** at rest at x = y = −π/6, the bottom of the valley (Partalas' code adds a
//! per-process offset of at most 0.005, which [`MountainCar3D::reset_to`] can reproduce).
//!
//! **Episode end.** *Terminated* when x' ≥ 0.5 and y' ≥ 0.5. *Truncated* after `max_steps`
//! steps without the goal.
//!
//! # Mappings
//! [`mapping_pool`] is the paper's pool of seven MC3D → MC2D mappings, with a table of
//! what each maps.
//!
//! # Tile coding
//! [`POSITION_TILE_WIDTH`] and [`VELOCITY_TILE_WIDTH`] are the widths of Sutton's code (a
//! 9 × 9 grid per tiling); [`MountainCar2D::tile_inputs`] and
//! [`MountainCar3D::tile_inputs`] scale a state to tile units for [`crate::tiles`].

use crate::episode::{Environment, Transition};
use crate::error::{Error, check_finite};
use crate::mapping::{ActionMapping, ClampedStateMapping, IndexStateMapping, InterTaskMapping};
use crate::qfunction::JointFeatures;
use crate::recognition::ObservationBox;
use crate::tiles::TileIndexer;
use rand_core::Rng;

/// Lower bound of every position, in position units.
pub const MIN_POSITION: f64 = -1.2;
/// Upper bound of every position.
pub const MAX_POSITION: f64 = 0.6;
/// Bound on the magnitude of every velocity, in position units per step.
pub const MAX_SPEED: f64 = 0.07;
/// Positions at or beyond this are the goal.
pub const GOAL_POSITION: f64 = 0.5;
/// Velocity change of one push.
pub const FORCE: f64 = 0.001;
/// Gravity coefficient of the `cos(3x)` slope term.
pub const GRAVITY: f64 = 0.0025;
/// Tile width in position, 1.7/8.
pub const POSITION_TILE_WIDTH: f64 = 1.7 / 8.0;
/// Tile width in velocity, 0.14/8.
pub const VELOCITY_TILE_WIDTH: f64 = 0.14 / 8.0;
/// The paper's step cap (§5.1).
pub const PAPER_MAX_STEPS: u32 = 5000;
/// The 3-D start coordinate, −π/6.
pub const START_3D: f64 = -core::f64::consts::FRAC_PI_6;
/// The 2-D start position.
pub const START_2D: f64 = -0.5;

/// The actions of Mountain Car 2D, in index order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Mc2dAction {
    /// Push left (−1).
    Left = 0,
    /// No push.
    Neutral = 1,
    /// Push right (+1).
    Right = 2,
}

/// The actions of Mountain Car 3D, in index order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Mc3dAction {
    /// No push.
    Neutral = 0,
    /// Push toward −x.
    West = 1,
    /// Push toward +x.
    East = 2,
    /// Push toward −y.
    South = 3,
    /// Push toward +y.
    North = 4,
}

/// One axis of the dynamics: returns (position, velocity) after a push of `push`.
#[inline]
fn axis_step(x: f64, v: f64, push: f64, zero_at_right_wall: bool) -> (f64, f64) {
    let mut v = (v + FORCE * push - GRAVITY * libm::cos(3.0 * x)).clamp(-MAX_SPEED, MAX_SPEED);
    let x = (x + v).clamp(MIN_POSITION, MAX_POSITION);
    if (x == MIN_POSITION && v < 0.0) || (zero_at_right_wall && x == MAX_POSITION && v > 0.0) {
        v = 0.0;
    }
    (x, v)
}

fn check_state(state: &[f64], positions: usize) -> Result<(), Error> {
    check_finite("state", state)?;
    let (p, v) = state.split_at(positions);
    let in_range = p.iter().all(|x| (MIN_POSITION..=MAX_POSITION).contains(x))
        && v.iter().all(|v| (-MAX_SPEED..=MAX_SPEED).contains(v));
    if in_range {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "state",
            expected: "positions in [-1.2, 0.6] and velocities in [-0.07, 0.07]",
        })
    }
}

fn check_cap(max_steps: u32) -> Result<(), Error> {
    if max_steps == 0 {
        Err(Error::InvalidParameter {
            name: "max_steps",
            expected: "at least 1",
        })
    } else {
        Ok(())
    }
}

/// Episode bookkeeping shared by both tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Clock {
    steps: u32,
    max_steps: u32,
    over: bool,
}

impl Clock {
    /// Counts a step and returns whether it truncates the episode.
    fn tick(&mut self, terminated: bool) -> bool {
        self.steps += 1;
        let truncated = !terminated && self.steps >= self.max_steps;
        self.over = terminated || truncated;
        truncated
    }

    fn check_running(&self, action: usize, actions: usize) -> Result<(), Error> {
        if self.over {
            return Err(Error::EpisodeState {
                expected: "reset after the episode ended",
            });
        }
        if action >= actions {
            return Err(Error::UnknownAction { action, actions });
        }
        Ok(())
    }
}

/// Mountain Car 2D (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct MountainCar2D {
    state: [f64; 2],
    clock: Clock,
}

impl MountainCar2D {
    /// Number of actions.
    pub const ACTIONS: usize = 3;

    /// A task capped at `max_steps` steps per episode, in its start state.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `max_steps` is 0.
    pub fn new(max_steps: u32) -> Result<Self, Error> {
        check_cap(max_steps)?;
        let mut env = Self {
            state: [START_2D, 0.0],
            clock: Clock {
                steps: 0,
                max_steps,
                over: false,
            },
        };
        env.reset();
        Ok(env)
    }

    /// Starts an episode at rest at x = −0.5 and returns the state.
    pub fn reset(&mut self) -> [f64; 2] {
        self.state = [START_2D, 0.0];
        self.clock.steps = 0;
        self.clock.over = false;
        self.state
    }

    /// Starts an episode in `state`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::InvalidParameter`] for a state outside the
    /// observation table's bounds.
    pub fn reset_to(&mut self, state: [f64; 2]) -> Result<[f64; 2], Error> {
        check_state(&state, 1)?;
        self.reset();
        self.state = state;
        Ok(state)
    }

    /// Applies `action` for one step.
    ///
    /// # Errors
    /// [`Error::UnknownAction`] for an action ≥ 3; [`Error::EpisodeState`] after the
    /// episode ended (call [`MountainCar2D::reset`]).
    pub fn step(&mut self, action: usize) -> Result<Transition<[f64; 2]>, Error> {
        self.clock.check_running(action, Self::ACTIONS)?;
        let [x, v] = self.state;
        let (x, v) = axis_step(x, v, action as f64 - 1.0, false);
        self.state = [x, v];
        let terminated = x >= GOAL_POSITION;
        let truncated = self.clock.tick(terminated);
        Ok(Transition {
            observation: self.state,
            reward: -1.0,
            terminated,
            truncated,
        })
    }

    /// The current state.
    pub fn state(&self) -> [f64; 2] {
        self.state
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.clock.steps
    }

    /// The tile width of each state variable: [`POSITION_TILE_WIDTH`],
    /// [`VELOCITY_TILE_WIDTH`].
    pub const TILE_WIDTHS: [f64; 2] = [POSITION_TILE_WIDTH, VELOCITY_TILE_WIDTH];

    /// The task's declared state space: x ∈ [[`MIN_POSITION`], [`MAX_POSITION`]],
    /// ẋ ∈ [−[`MAX_SPEED`], [`MAX_SPEED`]] (the box of
    /// [`crate::reading::Recognition::InSourceBounds`]).
    pub fn observation_box() -> ObservationBox {
        match ObservationBox::new(&[MIN_POSITION, -MAX_SPEED], &[MAX_POSITION, MAX_SPEED]) {
            Ok(b) => b,
            Err(_) => unreachable!("two finite ordered bounds"),
        }
    }

    /// A state in tile units: each variable divided by its [`MountainCar2D::TILE_WIDTHS`]
    /// entry.
    pub fn tile_inputs(state: [f64; 2]) -> [f64; 2] {
        [
            state[0] / Self::TILE_WIDTHS[0],
            state[1] / Self::TILE_WIDTHS[1],
        ]
    }

    /// The paper's tile coder of this task: `num_tilings` joint tilings of
    /// [`MountainCar2D::tile_inputs`] over `indexer`, for the 3 actions.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for 0 tilings.
    pub fn features<I: TileIndexer>(
        num_tilings: u32,
        indexer: I,
    ) -> Result<JointFeatures<I>, Error> {
        JointFeatures::new(num_tilings, Self::ACTIONS, &Self::TILE_WIDTHS, indexer)
    }
}

/// Mountain Car 3D (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct MountainCar3D {
    state: [f64; 4],
    clock: Clock,
}

impl MountainCar3D {
    /// Number of actions.
    pub const ACTIONS: usize = 5;

    /// A task capped at `max_steps` steps per episode, in its start state.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `max_steps` is 0.
    pub fn new(max_steps: u32) -> Result<Self, Error> {
        check_cap(max_steps)?;
        let mut env = Self {
            state: [START_3D, START_3D, 0.0, 0.0],
            clock: Clock {
                steps: 0,
                max_steps,
                over: false,
            },
        };
        env.reset();
        Ok(env)
    }

    /// Starts an episode at rest at x = y = −π/6 and returns the state.
    pub fn reset(&mut self) -> [f64; 4] {
        self.state = [START_3D, START_3D, 0.0, 0.0];
        self.clock.steps = 0;
        self.clock.over = false;
        self.state
    }

    /// Starts an episode in `state` (x, y, ẋ, ẏ).
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::InvalidParameter`] for a state outside the
    /// observation table's bounds.
    pub fn reset_to(&mut self, state: [f64; 4]) -> Result<[f64; 4], Error> {
        check_state(&state, 2)?;
        self.reset();
        self.state = state;
        Ok(state)
    }

    /// Applies `action` for one step.
    ///
    /// # Errors
    /// [`Error::UnknownAction`] for an action ≥ 5; [`Error::EpisodeState`] after the
    /// episode ended.
    pub fn step(&mut self, action: usize) -> Result<Transition<[f64; 4]>, Error> {
        self.clock.check_running(action, Self::ACTIONS)?;
        let (px, py) = match action {
            1 => (-1.0, 0.0),
            2 => (1.0, 0.0),
            3 => (0.0, -1.0),
            4 => (0.0, 1.0),
            _ => (0.0, 0.0),
        };
        let [x, y, vx, vy] = self.state;
        let (x, vx) = axis_step(x, vx, px, true);
        let (y, vy) = axis_step(y, vy, py, true);
        self.state = [x, y, vx, vy];
        let terminated = x >= GOAL_POSITION && y >= GOAL_POSITION;
        let truncated = self.clock.tick(terminated);
        Ok(Transition {
            observation: self.state,
            reward: -1.0,
            terminated,
            truncated,
        })
    }

    /// The current state.
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.clock.steps
    }

    /// The tile width of each state variable: [`POSITION_TILE_WIDTH`] for the positions,
    /// [`VELOCITY_TILE_WIDTH`] for the velocities.
    pub const TILE_WIDTHS: [f64; 4] = [
        POSITION_TILE_WIDTH,
        POSITION_TILE_WIDTH,
        VELOCITY_TILE_WIDTH,
        VELOCITY_TILE_WIDTH,
    ];

    /// A state in tile units: each variable divided by its [`MountainCar3D::TILE_WIDTHS`]
    /// entry.
    pub fn tile_inputs(state: [f64; 4]) -> [f64; 4] {
        let w = Self::TILE_WIDTHS;
        [
            state[0] / w[0],
            state[1] / w[1],
            state[2] / w[2],
            state[3] / w[3],
        ]
    }

    /// The paper's tile coder of this task: `num_tilings` joint tilings of
    /// [`MountainCar3D::tile_inputs`] over `indexer`, for the 5 actions.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for 0 tilings.
    pub fn features<I: TileIndexer>(
        num_tilings: u32,
        indexer: I,
    ) -> Result<JointFeatures<I>, Error> {
        JointFeatures::new(num_tilings, Self::ACTIONS, &Self::TILE_WIDTHS, indexer)
    }
}

/// Mountain Car's reset and step draw nothing: the start state is fixed.
macro_rules! environment {
    ($task:ty, $n:literal) => {
        impl Environment for $task {
            type Observation = [f64; $n];

            fn num_actions(&self) -> usize {
                Self::ACTIONS
            }

            fn reset<R: Rng + ?Sized>(&mut self, _: &mut R) -> Result<[f64; $n], Error> {
                Ok(<$task>::reset(self))
            }

            fn step<R: Rng + ?Sized>(
                &mut self,
                action: usize,
                _: &mut R,
            ) -> Result<Transition<[f64; $n]>, Error> {
                <$task>::step(self, action)
            }
        }
    };
}

environment!(MountainCar2D, 2);
environment!(MountainCar3D, 4);

/// The paper's pool of seven MC3D → MC2D mappings (§5.1), in Table 2's order.
///
/// Target state `[x, y, ẋ, ẏ]` (indices 0–3), target actions Neutral, West, East, South,
/// North; source state `[x, ẋ]`, source actions Left, Neutral, Right. "—" is an unmapped
/// target action (it receives no source value).
///
/// | # | kind | source x ← | source ẋ ← | Neutral | West | East | South | North |
/// |---|---|---|---|---|---|---|---|---|
/// | 0 | intuitive (Table 1) | x | ẋ | Neutral | Left | Right | — | — |
/// | 1 | intuitive | y | ẏ | Neutral | — | — | Left | Right |
/// | 2 | intuitive | x | ẏ | Neutral | Left | Right | — | — |
/// | 3 | intuitive | y | ẋ | Neutral | — | — | Left | Right |
/// | 4 | intuitive actions, not states | ẋ | x | Neutral | Left | Right | — | — |
/// | 5 | intuitive states, not actions | x | ẋ | Left | Right | Neutral | — | — |
/// | 6 | neither | ẏ | x | Right | Neutral | — | — | Left |
///
/// The paper describes the pool only by kind ("four intuitive ones that map positions to
/// positions and velocities to velocities", one of each other kind, with "Neutral of MC2D
/// to East in MC3D" as the example of non-intuitive actions); the exact variables of
/// mappings 2–6 are our reading of that description.
pub fn mapping_pool() -> [InterTaskMapping<IndexStateMapping>; 7] {
    use Mc2dAction::{Left, Neutral, Right};
    const X: usize = 0;
    const Y: usize = 1;
    const VX: usize = 2;
    const VY: usize = 3;
    let s = |from: [usize; 2]| match IndexStateMapping::new(4, &from) {
        Ok(m) => m,
        Err(_) => unreachable!("indices are below 4"),
    };
    let a = |to: [Option<Mc2dAction>; 5]| {
        let to = to.map(|t| t.map(|t| t as usize));
        match ActionMapping::new(MountainCar3D::ACTIONS, MountainCar2D::ACTIONS, &to) {
            Ok(m) => m,
            Err(_) => unreachable!("source actions are below 3"),
        }
    };
    let x_axis = a([Some(Neutral), Some(Left), Some(Right), None, None]);
    let y_axis = a([Some(Neutral), None, None, Some(Left), Some(Right)]);
    [
        InterTaskMapping::new(s([X, VX]), x_axis),
        InterTaskMapping::new(s([Y, VY]), y_axis),
        InterTaskMapping::new(s([X, VY]), x_axis),
        InterTaskMapping::new(s([Y, VX]), y_axis),
        InterTaskMapping::new(s([VX, X]), x_axis),
        InterTaskMapping::new(
            s([X, VX]),
            a([Some(Left), Some(Right), Some(Neutral), None, None]),
        ),
        InterTaskMapping::new(
            s([VY, X]),
            a([Some(Right), Some(Neutral), None, None, Some(Left)]),
        ),
    ]
}

/// [`mapping_pool`] with every mapped source state clamped into MC2D's observation
/// bounds (x ∈ [−1.2, 0.6], ẋ ∈ [−0.07, 0.07]); see [`ClampedStateMapping`].
pub fn clamped_mapping_pool() -> [InterTaskMapping<ClampedStateMapping<IndexStateMapping>>; 7] {
    mapping_pool().map(|m| {
        let state = match ClampedStateMapping::new(
            m.state,
            &[MIN_POSITION, -MAX_SPEED],
            &[MAX_POSITION, MAX_SPEED],
        ) {
            Ok(s) => s,
            Err(_) => unreachable!("two ordered bounds for a two-variable source"),
        };
        InterTaskMapping::new(state, m.action)
    })
}

/// The kind of each mapping of [`mapping_pool`], as the paper classifies them.
pub const MAPPING_KINDS: [&str; 7] = [
    "intuitive",
    "intuitive",
    "intuitive",
    "intuitive",
    "intuitive actions",
    "intuitive states",
    "not intuitive",
];

/// The mapping Q-value reuse is given: Table 1's (pool entry 0).
pub const TABLE_1_MAPPING: usize = 0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_d_hand_step() {
        let mut env = MountainCar2D::new(10).unwrap();
        let t = env.step(Mc2dAction::Right as usize).unwrap();
        let v = 0.001 - 0.0025 * libm::cos(-1.5);
        assert_eq!(t.observation, [-0.5 + v, v]);
        assert_eq!(t.reward, -1.0);
        assert!(!t.terminated && !t.truncated);
    }

    #[test]
    fn left_wall_is_inelastic_and_cap_truncates() {
        let mut env = MountainCar2D::new(3).unwrap();
        env.reset_to([-1.19, -0.07]).unwrap();
        let t = env.step(0).unwrap();
        assert_eq!(t.observation, [-1.2, 0.0]);
        env.step(1).unwrap();
        let t = env.step(1).unwrap();
        assert!(t.truncated && !t.terminated);
        assert!(matches!(env.step(1), Err(Error::EpisodeState { .. })));
        assert_eq!(
            env.step(7),
            Err(Error::EpisodeState {
                expected: "reset after the episode ended"
            })
        );
        env.reset();
        assert_eq!(
            env.step(3),
            Err(Error::UnknownAction {
                action: 3,
                actions: 3
            })
        );
    }

    #[test]
    fn three_d_goal_needs_both_axes_and_walls_zero_velocity() {
        let mut env = MountainCar3D::new(100).unwrap();
        env.reset_to([0.55, 0.45, 0.0, 0.0]).unwrap();
        let t = env.step(Mc3dAction::Neutral as usize).unwrap();
        assert!(!t.terminated);
        env.reset_to([0.59, 0.49, 0.07, 0.07]).unwrap();
        let t = env.step(Mc3dAction::North as usize).unwrap();
        assert!(t.terminated);
        assert_eq!(t.observation[0], MAX_POSITION);
        assert_eq!(t.observation[2], 0.0);
    }

    #[test]
    fn bad_states_are_rejected() {
        let mut env = MountainCar3D::new(100).unwrap();
        assert!(env.reset_to([f64::NAN, 0.0, 0.0, 0.0]).is_err());
        assert!(env.reset_to([0.0, 0.0, 0.08, 0.0]).is_err());
        assert!(MountainCar3D::new(0).is_err());
    }
}
