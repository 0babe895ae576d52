//! Value-based transfer from a frozen source task: no transfer, Q-value reuse with one
//! mapping, Value-Addition with the mean-Q or max-Q criterion, and a random mapping per
//! decision, behind one interface.
//!
//! Every method produces per-action *offsets* that are added to the target learner's own
//! values ([`crate::sarsa::Observation::with_offset`]): the combined Q drives both action
//! selection and the TD error, and only the target weights learn.
//!
//! # References
//! - Fachantidis, Partalas, Taylor & Vlahavas, SETN 2014, §3 and Algorithm 1.
//! - Taylor, Stone & Liu, JMLR 8, 2007 (Q-value reuse).

use crate::episode::OffsetSource;
use crate::error::{Error, check_finite, check_len};
use crate::mapping::{InterTaskMapping, StateMapping};
use crate::qfunction::{LinearQ, MAX_INPUTS, QMeta, TileLayout};
use crate::reading::{BestStart, Chosen, Reading, Recognition, Scan};
use crate::recognition::{ObservationBox, VisitMap};
use crate::rng::uniform_below;
use crate::sarsa::MAX_ACTIONS;
pub use crate::term_cache::TERM_CACHE_ENTRIES;
use crate::term_cache::{TermCache, valid_entries};
use crate::term_plan::TermPlan;
use crate::tiles::{HashedTiles, JointTiling, fast};
use core::marker::PhantomData;
use rand_core::Rng;

/// The most active tiles per action a [`FrozenQ`] can evaluate (Keepaway 6v5 has
/// 32 × 23 = 736).
pub const MAX_SOURCE_TILES: usize = 1024;

/// The most mappings a pool may hold (Keepaway 6v5 from 3v2 has 100), and the desktop
/// capacity `M` of [`Transfer`] and [`MappingUsage`].
pub const MAX_MAPPINGS: usize = 128;

/// The most tiles of all actions together that [`FrozenQ`] evaluates in one pass for a
/// joint tiling (Mountain Car 2D: 3 actions × 14 tilings), and so the largest joint source
/// a [`crate::value_table::ValueTable`] tabulates.
pub const JOINT_SOURCE_TILES: usize = 256;

/// The largest pool whose Value-Addition decision shares the source values of coinciding
/// mapped states (Mountain Car's pool has 7 mappings); larger pools take the naive loop.
pub const VALUE_ADDITION_CACHE: usize = 8;

/// A source-task action-value function that can be queried but does not learn.
pub trait SourceQ {
    /// Number of source actions.
    fn num_actions(&self) -> usize;
    /// Number of source state variables.
    fn num_inputs(&self) -> usize;
    /// Writes `Q_source(state, a)` for every source action `a` into `out`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] for wrong lengths, [`Error::NonFinite`] for a NaN state.
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error>;

    /// Whether the values are *separable*: [`SourceQ::values`] is, for every action,
    /// `0 + term(0, s_0) + term(1, s_1) + …` summed in variable order, with the terms of
    /// [`SourceQ::variable_term`] (one-dimensional tilings per variable). Value-Addition
    /// then computes each distinct (variable, value) term once per decision and gets the
    /// same values bit for bit. `false` unless overridden.
    fn is_separable(&self) -> bool {
        false
    }

    /// Writes the term of state variable `variable` at value `x` for every source action
    /// into `out` (see [`SourceQ::is_separable`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when the values are not separable (the default) or
    /// `variable` is not below [`SourceQ::num_inputs`]; [`Error::LengthMismatch`] for a
    /// wrong `out`; [`Error::NonFinite`] for a NaN `x`.
    fn variable_term(&self, variable: usize, x: f64, out: &mut [f64]) -> Result<(), Error> {
        let _ = (variable, x, out);
        Err(Error::InvalidParameter {
            name: "source Q",
            expected: "separable values (a per-variable tile layout)",
        })
    }

    /// Whether [`SourceQ::variable_term`] is a table read ([`crate::term_table`]),
    /// cheaper than looking a computed term up by its value: Value-Addition's static term
    /// plan ([`Transfer::planned_quantities`]) then reads every quantity's term instead of
    /// sharing the terms of equal values through its per-decision cache. Only speed
    /// depends on it, never a value. `false` unless overridden.
    fn tabulated_terms(&self) -> bool {
        false
    }

    /// Whether the values are a table of cells ([`crate::value_table::ValueTable`]):
    /// [`SourceQ::cell`] names the cell of a state and [`SourceQ::cell_values`] reads
    /// its values, which are [`SourceQ::values`] of every state in it bit for bit.
    /// Value-Addition then compares mappings by cell and reads each distinct cell once.
    /// Only speed depends on it, never a value. `false` unless overridden.
    fn tabulated_cells(&self) -> bool {
        false
    }

    /// The table cell of `state` (see [`SourceQ::tabulated_cells`]), or `None` when the
    /// state is outside the table or the source has none (the default): its values are
    /// then [`SourceQ::values`]'s to compute.
    ///
    /// # Errors
    /// As [`SourceQ::values`].
    fn cell(&self, state: &[f64]) -> Result<Option<usize>, Error> {
        check_len("source state", self.num_inputs(), state.len())?;
        check_finite("source state", state)?;
        Ok(None)
    }

    /// The values, one per source action, of a cell that [`SourceQ::cell`] gave, or
    /// `None` for any other `cell` (always, unless overridden).
    fn cell_values(&self, cell: usize) -> Option<&[f64]> {
        let _ = cell;
        None
    }

    /// Whether the source can answer [`SourceQ::recognizes`] for `recognition`:
    /// [`Recognition::None`] always, the others when it holds what they need. `false`
    /// for all but `None` unless overridden.
    fn can_recognize(&self, recognition: Recognition) -> bool {
        recognition == Recognition::None
    }

    /// Whether the source recognizes `state` under `recognition`
    /// ([`crate::reading::Recognition`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when [`SourceQ::can_recognize`] is `false`;
    /// [`Error::LengthMismatch`] for a wrong length, [`Error::NonFinite`] for a NaN state.
    fn recognizes(&self, state: &[f64], recognition: Recognition) -> Result<bool, Error> {
        check_len("source state", self.num_inputs(), state.len())?;
        check_finite("source state", state)?;
        match recognition {
            Recognition::None => Ok(true),
            _ => Err(unable(recognition)),
        }
    }
}

/// Every mapping's values from its row of quantity indices (quantity `k`'s term is row
/// `row(k)` of `terms`, rows of `n` values), each summed from 0 in variable order as
/// [`SourceQ::values`] sums them, then scored and offered to a scan started at `start`.
fn sum_planned<'a, const M: usize>(
    start: BestStart,
    criterion: Criterion,
    terms: &[f64],
    n: usize,
    rows: impl Iterator<Item = &'a [u16]>,
    row: impl Fn(u16) -> usize,
) -> (Scan<M>, [f64; MAX_ACTIONS]) {
    // With the action count known to the compiler: the same additions.
    match n {
        2 => sum_planned_n::<M, 2>(start, criterion, terms, rows, row),
        3 => sum_planned_n::<M, 3>(start, criterion, terms, rows, row),
        4 => sum_planned_n::<M, 4>(start, criterion, terms, rows, row),
        5 => sum_planned_n::<M, 5>(start, criterion, terms, rows, row),
        6 => sum_planned_n::<M, 6>(start, criterion, terms, rows, row),
        _ => sum_planned_any::<M>(start, criterion, terms, n, rows, row),
    }
}

/// [`sum_planned`] for `N` source actions.
fn sum_planned_n<'a, const M: usize, const N: usize>(
    start: BestStart,
    criterion: Criterion,
    terms: &[f64],
    rows: impl Iterator<Item = &'a [u16]>,
    row: impl Fn(u16) -> usize,
) -> (Scan<M>, [f64; MAX_ACTIONS]) {
    let (terms, _) = terms.as_chunks::<N>();
    let mut scan = Scan::new(start);
    let mut best_values = [0.0; MAX_ACTIONS];
    for (i, quantities) in rows.enumerate() {
        let mut values = [0.0; N];
        for &k in quantities {
            let term = &terms[row(k)];
            for a in 0..N {
                values[a] += term[a];
            }
        }
        if scan.offer(i, Some(score(criterion, &values))) {
            best_values[..N].copy_from_slice(&values);
        }
    }
    (scan, best_values)
}

/// [`sum_planned`] for any number `n` of source actions.
fn sum_planned_any<'a, const M: usize>(
    start: BestStart,
    criterion: Criterion,
    terms: &[f64],
    n: usize,
    rows: impl Iterator<Item = &'a [u16]>,
    row: impl Fn(u16) -> usize,
) -> (Scan<M>, [f64; MAX_ACTIONS]) {
    let mut scan = Scan::new(start);
    let mut best_values = [0.0; MAX_ACTIONS];
    for (i, quantities) in rows.enumerate() {
        let mut values = [0.0; MAX_ACTIONS];
        for &k in quantities {
            let term = &terms[row(k) * n..][..n];
            for (a, t) in values.iter_mut().zip(term) {
                *a += t;
            }
        }
        if scan.offer(i, Some(score(criterion, &values[..n]))) {
            best_values = values;
        }
    }
    (scan, best_values)
}

/// Source variable `v` of `mapping` at `target`, which must be finite, as
/// [`Transfer::scan_by_terms`] checks the whole mapped state.
fn planned_variable<S: StateMapping>(mapping: &S, target: &[f64], v: usize) -> Result<f64, Error> {
    let x = mapping.map_variable(target, v)?;
    check_finite("mapped source state", core::slice::from_ref(&x))?;
    Ok(x)
}

/// The error of a recognition the source holds nothing for.
fn unable(recognition: Recognition) -> Error {
    Error::InvalidParameter {
        name: "recognition",
        expected: match recognition {
            Recognition::InSourceBounds => "a source with an observation box for in-source-bounds",
            _ => "a source with a visit map for visited",
        },
    }
}

impl<T: SourceQ + ?Sized> SourceQ for &T {
    fn num_actions(&self) -> usize {
        (**self).num_actions()
    }
    fn num_inputs(&self) -> usize {
        (**self).num_inputs()
    }
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        (**self).values(state, out)
    }
    fn is_separable(&self) -> bool {
        (**self).is_separable()
    }
    fn variable_term(&self, variable: usize, x: f64, out: &mut [f64]) -> Result<(), Error> {
        (**self).variable_term(variable, x, out)
    }
    fn tabulated_terms(&self) -> bool {
        (**self).tabulated_terms()
    }
    fn tabulated_cells(&self) -> bool {
        (**self).tabulated_cells()
    }
    fn cell(&self, state: &[f64]) -> Result<Option<usize>, Error> {
        (**self).cell(state)
    }
    fn cell_values(&self, cell: usize) -> Option<&[f64]> {
        (**self).cell_values(cell)
    }
    fn can_recognize(&self, recognition: Recognition) -> bool {
        (**self).can_recognize(recognition)
    }
    fn recognizes(&self, state: &[f64], recognition: Recognition) -> Result<bool, Error> {
        (**self).recognizes(state, recognition)
    }
}

/// A trained linear Q-function over hashed tiles, frozen: the form in which a source task
/// is transferred (usually loaded from a [`crate::snapshot`]).
///
/// It may also carry what recognition needs ([`crate::recognition`]): its task's
/// [`ObservationBox`] and a [`VisitMap`] of its training, stored in `V` (bytes: an array,
/// a slice, a `Vec`).
#[derive(Debug, Clone)]
pub struct FrozenQ<W, V = &'static [u8]> {
    meta: QMeta,
    q: LinearQ<W>,
    observation_box: Option<ObservationBox>,
    visits: Option<VisitMap<V>>,
}

impl<W: AsRef<[f64]> + AsMut<[f64]>> FrozenQ<W> {
    /// Freezes `weights` described by `meta`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `weights.len() == meta.num_weights()`;
    /// [`Error::InvalidParameter`] for a shape outside the documented ranges
    /// ([`QMeta::validate`]) or more than [`MAX_SOURCE_TILES`] tiles per action; [`Error::NonFinite`] for a NaN weight.
    pub fn new(meta: QMeta, weights: W) -> Result<Self, Error> {
        meta.validate()?;
        if meta.tiles_per_action() > MAX_SOURCE_TILES {
            return Err(Error::InvalidParameter {
                name: "source Q shape",
                expected: "at most MAX_SOURCE_TILES tiles per action",
            });
        }
        check_len("source weights", meta.num_weights(), weights.as_ref().len())?;
        Ok(Self {
            meta,
            q: LinearQ::from_weights(weights)?,
            observation_box: None,
            visits: None,
        })
    }
}

impl<W: AsRef<[f64]> + AsMut<[f64]>, V: AsRef<[u8]>> FrozenQ<W, V> {
    /// The description of the tile coder.
    pub fn meta(&self) -> &QMeta {
        &self.meta
    }

    /// The weights.
    pub fn weights(&self) -> &[f64] {
        self.q.weights()
    }

    /// The source task's declared state space, if given.
    pub fn observation_box(&self) -> Option<&ObservationBox> {
        self.observation_box.as_ref()
    }

    /// The tiles visited in training, if recorded.
    pub fn visits(&self) -> Option<&VisitMap<V>> {
        self.visits.as_ref()
    }

    /// The source with its task's declared state space, for
    /// [`Recognition::InSourceBounds`].
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless the box has one range per source input.
    pub fn with_observation_box(mut self, observation_box: ObservationBox) -> Result<Self, Error> {
        check_len(
            "observation box",
            self.meta.num_inputs as usize,
            observation_box.len(),
        )?;
        self.observation_box = Some(observation_box);
        Ok(self)
    }

    /// The source with the visit map of its training, for [`Recognition::Visited`].
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless the map covers the source's `2^hash_bits` weights.
    pub fn with_visits<V2: AsRef<[u8]>>(
        self,
        visits: VisitMap<V2>,
    ) -> Result<FrozenQ<W, V2>, Error> {
        self.with_optional_visits(Some(visits))
    }

    /// [`FrozenQ::with_visits`] when a map is given; otherwise the same source without one,
    /// in a type that could hold one (for collections of sources of which some have maps).
    ///
    /// # Errors
    /// As [`FrozenQ::with_visits`].
    pub fn with_optional_visits<V2: AsRef<[u8]>>(
        self,
        visits: Option<VisitMap<V2>>,
    ) -> Result<FrozenQ<W, V2>, Error> {
        if let Some(v) = &visits {
            check_len("visit map weights", self.meta.num_weights(), v.weights())?;
        }
        Ok(FrozenQ {
            meta: self.meta,
            q: self.q,
            observation_box: self.observation_box,
            visits,
        })
    }

    /// Whether every tile of every action at `scaled` (the state divided by its tile
    /// widths) is in `visits`.
    fn all_visited(&self, visits: &VisitMap<V>, scaled: &[f64]) -> Result<bool, Error> {
        let actions = self.num_actions();
        if self.meta.layout == TileLayout::PerVariable {
            let mut q = [0i64; 1];
            let mut all = true;
            for (variable, &x) in scaled.iter().enumerate() {
                crate::tiles::quantize(self.meta.num_tilings, &[x], &mut q)?;
                fast::for_each_quantized_variable_action_tile(
                    self.meta.hash_bits,
                    self.meta.num_tilings,
                    q[0],
                    variable,
                    actions,
                    |_, _, i| all &= visits.contains(i),
                );
            }
            return Ok(all);
        }
        let mut hasher = HashedTiles::new(self.meta.hash_bits)?;
        let mut tiles = [0u32; MAX_SOURCE_TILES];
        let tiles = &mut tiles[..self.meta.tiles_per_action()];
        let joint = JointTiling::new(self.meta.num_tilings)?;
        for a in 0..actions {
            joint.tiles(&mut hasher, scaled, &[a as i64], tiles)?;
            if !visits.contains_all(tiles) {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

impl<W: AsRef<[f64]> + AsMut<[f64]>, V: AsRef<[u8]>> SourceQ for FrozenQ<W, V> {
    fn num_actions(&self) -> usize {
        self.meta.num_actions as usize
    }

    fn num_inputs(&self) -> usize {
        self.meta.num_inputs as usize
    }

    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        let n_in = self.num_inputs();
        check_len("source state", n_in, state.len())?;
        check_len("source values", self.num_actions(), out.len())?;
        check_finite("source state", state)?;
        let mut scaled = [0.0; MAX_INPUTS];
        for ((s, x), w) in scaled.iter_mut().zip(state).zip(&self.meta.tile_widths) {
            *s = x / w;
        }
        let scaled = &scaled[..n_in];
        let mut hasher = HashedTiles::new(self.meta.hash_bits)?;
        let n = self.meta.tiles_per_action();
        let actions = out.len();
        if self.meta.layout == TileLayout::Joint && actions * n <= JOINT_SOURCE_TILES {
            // Every action's tiles in one call: the per-tiling prefix hash is shared. A
            // small buffer, since zeroing a large one would cost more than the hashing.
            let mut tiles = [0u32; JOINT_SOURCE_TILES];
            let tiles = &mut tiles[..actions * n];
            JointTiling::new(self.meta.num_tilings)?.action_tiles(
                &mut hasher,
                scaled,
                actions,
                tiles,
            )?;
            self.q.check_tiles(tiles)?;
            for (v, t) in out.iter_mut().zip(tiles.chunks_exact(n)) {
                *v = self.q.value_of_checked(t);
            }
            return Ok(());
        }
        if self.meta.layout == TileLayout::PerVariable {
            out.fill(0.0);
            let mut term = [0.0; MAX_ACTIONS];
            let term = &mut term[..actions];
            for (i, &x) in scaled.iter().enumerate() {
                self.term_of_scaled(i, x, term)?;
                for (v, t) in out.iter_mut().zip(term.iter()) {
                    *v += t;
                }
            }
            return Ok(());
        }
        let mut tiles = [0u32; MAX_SOURCE_TILES];
        let tiles = &mut tiles[..n];
        let joint = JointTiling::new(self.meta.num_tilings)?;
        for (a, v) in out.iter_mut().enumerate() {
            joint.tiles(&mut hasher, scaled, &[a as i64], tiles)?;
            *v = self.q.value(tiles)?;
        }
        Ok(())
    }

    /// `true` for the per-variable layout, whose [`SourceQ::values`] add the terms of
    /// [`SourceQ::variable_term`] in variable order.
    fn is_separable(&self) -> bool {
        self.meta.layout == TileLayout::PerVariable
    }

    fn variable_term(&self, variable: usize, x: f64, out: &mut [f64]) -> Result<(), Error> {
        if !self.is_separable() || variable >= self.num_inputs() {
            return Err(Error::InvalidParameter {
                name: "source variable term",
                expected: "a per-variable layout and a variable below num_inputs",
            });
        }
        check_len("source term", self.num_actions(), out.len())?;
        check_finite("source state", &[x])?;
        self.term_of_scaled(variable, x / self.meta.tile_widths[variable], out)
    }

    /// `true` for [`Recognition::None`], and for the others when the source holds their
    /// observation box or visit map.
    fn can_recognize(&self, recognition: Recognition) -> bool {
        match recognition {
            Recognition::None => true,
            Recognition::InSourceBounds => self.observation_box.is_some(),
            Recognition::Visited => self.visits.is_some(),
        }
    }

    fn recognizes(&self, state: &[f64], recognition: Recognition) -> Result<bool, Error> {
        check_len("source state", self.num_inputs(), state.len())?;
        check_finite("source state", state)?;
        match recognition {
            Recognition::None => Ok(true),
            Recognition::InSourceBounds => match &self.observation_box {
                Some(b) => b.contains(state),
                None => Err(unable(recognition)),
            },
            Recognition::Visited => match &self.visits {
                Some(v) => {
                    let mut scaled = [0.0; MAX_INPUTS];
                    for ((s, x), w) in scaled.iter_mut().zip(state).zip(&self.meta.tile_widths) {
                        *s = x / w;
                    }
                    self.all_visited(v, &scaled[..state.len()])
                }
                None => Err(unable(recognition)),
            },
        }
    }
}

impl<W: AsRef<[f64]> + AsMut<[f64]>, V: AsRef<[u8]>> FrozenQ<W, V> {
    /// The per-variable term of `variable` at `x` (already divided by its tile width) for
    /// every action ([`FrozenQ::quantized_term`] of its quantisation).
    fn term_of_scaled(&self, variable: usize, x: f64, out: &mut [f64]) -> Result<(), Error> {
        let mut q = [0i64; 1];
        crate::tiles::quantize(self.meta.num_tilings, &[x], &mut q)?;
        self.quantized_term(variable, q[0], out);
        Ok(())
    }

    /// The per-variable term of `variable` at the quantised value `q` for every action:
    /// the sum, tilings in order from 0.0, of the weights of its `num_tilings` tiles.
    /// Indices come from a `2^hash_bits`-entry hash and the table has `2^hash_bits`
    /// weights (checked by `FrozenQ::new`), so every index is in range.
    pub(crate) fn quantized_term(&self, variable: usize, q: i64, out: &mut [f64]) {
        let w = self.q.weights();
        out.fill(0.0);
        fast::for_each_quantized_variable_action_tile(
            self.meta.hash_bits,
            self.meta.num_tilings,
            q,
            variable,
            out.len(),
            |a, _, i| out[a] += w[i as usize],
        );
    }
}

impl<W: AsRef<[f64]> + AsMut<[f64]>, V: AsRef<[u8]>> FrozenQ<W, V> {
    /// The action values of `tiles` (action-major, [`QMeta::tiles_per_action`] each, one
    /// group per value of `out`) as [`SourceQ::values`] sums them, for indices the
    /// caller took from this source's `2^hash_bits`-entry hash (so all in range).
    pub(crate) fn values_of_tiles(&self, tiles: &[u32], out: &mut [f64]) {
        let n = self.meta.tiles_per_action();
        for (v, t) in out.iter_mut().zip(tiles.chunks_exact(n)) {
            *v = self.q.value_of_checked(t);
        }
    }
}

/// The score of a mapping's source values under `criterion`.
fn score(criterion: Criterion, v: &[f64]) -> f64 {
    match criterion {
        Criterion::MeanQ => v.iter().sum::<f64>() / v.len() as f64,
        Criterion::MaxQ => v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

/// How Value-Addition scores a mapping from its mapped source state's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criterion {
    /// The mean over source actions, `V` under a random next step (the paper's choice, §3,
    /// Eq. 1).
    MeanQ,
    /// The maximum over source actions (the paper's ablation iv).
    MaxQ,
}

/// A transfer method, selectable by name for experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TransferMethod {
    /// Plain Sarsa(λ): all offsets 0.
    NoTransfer,
    /// Q-value reuse with pool entry `mapping` in every state:
    /// `Q(s, b) = Q_target(s, b) + Q_source(X^S(s), X^A(b))`.
    QValueReuse {
        /// Index of the mapping in the pool.
        mapping: usize,
    },
    /// Value-Addition (Algorithm 1): per state, the mapping whose mapped source state
    /// scores highest under the criterion.
    ValueAddition(Criterion),
    /// A mapping drawn uniformly from the pool at each decision (the paper's ablation ii).
    RandomMapping,
}

impl TransferMethod {
    /// The name used on command lines and in output files.
    pub fn name(&self) -> &'static str {
        match self {
            TransferMethod::NoTransfer => "no-transfer",
            TransferMethod::QValueReuse { .. } => "q-value-reuse",
            TransferMethod::ValueAddition(Criterion::MeanQ) => "value-addition-mean",
            TransferMethod::ValueAddition(Criterion::MaxQ) => "value-addition-max",
            TransferMethod::RandomMapping => "random-mapping",
        }
    }

    /// Parses a [`TransferMethod::name`]; Q-value reuse takes the mapping `reuse_mapping`.
    pub fn from_name(name: &str, reuse_mapping: usize) -> Option<Self> {
        Some(match name {
            "no-transfer" => TransferMethod::NoTransfer,
            "q-value-reuse" => TransferMethod::QValueReuse {
                mapping: reuse_mapping,
            },
            "value-addition-mean" => TransferMethod::ValueAddition(Criterion::MeanQ),
            "value-addition-max" => TransferMethod::ValueAddition(Criterion::MaxQ),
            "random-mapping" => TransferMethod::RandomMapping,
            _ => return None,
        })
    }
}

/// How often each mapping was chosen and the mean target state where it was (Table 2).
///
/// Room for `M` mappings (default [`MAX_MAPPINGS`]) of target states of up to `D`
/// variables (default [`MAX_INPUTS`]): `8·M·(D + 1) + 32` bytes, 33,824 for the defaults
/// and 312 for Mountain Car's 7 mappings of 4 variables.
#[derive(Debug, Clone, PartialEq)]
pub struct MappingUsage<const M: usize = MAX_MAPPINGS, const D: usize = MAX_INPUTS> {
    chosen: [u64; M],
    state_sum: [[f64; D]; M],
    decisions: u64,
    unrecognized: u64,
    mappings: usize,
    target_len: usize,
}

impl<const M: usize, const D: usize> MappingUsage<M, D> {
    fn new(mappings: usize, target_len: usize) -> Self {
        Self {
            chosen: [0; M],
            state_sum: [[0.0; D]; M],
            decisions: 0,
            unrecognized: 0,
            mappings,
            target_len,
        }
    }

    fn record(&mut self, mapping: usize, target_state: &[f64]) {
        self.decisions += 1;
        self.chosen[mapping] += 1;
        for (s, x) in self.state_sum[mapping].iter_mut().zip(target_state) {
            *s += x;
        }
    }

    fn record_unrecognized(&mut self) {
        self.decisions += 1;
        self.unrecognized += 1;
    }

    /// Decisions recorded.
    pub fn decisions(&self) -> u64 {
        self.decisions
    }

    /// Decisions in which no mapping was recognized, so none was chosen and nothing was
    /// added (only under a [`crate::reading::Recognition`] other than `None`).
    pub fn unrecognized(&self) -> u64 {
        self.unrecognized
    }

    /// Number of mappings in the pool.
    pub fn mappings(&self) -> usize {
        self.mappings
    }

    /// Decisions in which mapping `i` was chosen.
    pub fn chosen(&self, i: usize) -> u64 {
        self.chosen.get(i).copied().unwrap_or(0)
    }

    /// The share of decisions, in `[0, 1]`, in which mapping `i` was chosen (0 before any
    /// decision).
    pub fn share(&self, i: usize) -> f64 {
        if self.decisions == 0 {
            0.0
        } else {
            self.chosen(i) as f64 / self.decisions as f64
        }
    }

    /// Writes the mean target state over the decisions that chose mapping `i` into `out`;
    /// returns `false` (and leaves `out` alone) when it was never chosen or `i` is out of
    /// range.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `out` has the target state's length.
    pub fn mean_state(&self, i: usize, out: &mut [f64]) -> Result<bool, Error> {
        check_len("mean state", self.target_len, out.len())?;
        if i >= self.mappings || self.chosen[i] == 0 {
            return Ok(false);
        }
        let n = self.chosen[i] as f64;
        for (o, s) in out.iter_mut().zip(&self.state_sum[i]) {
            *o = s / n;
        }
        Ok(true)
    }
}

/// A transfer method bound to a source Q-function and a pool of mappings.
///
/// `Q` is the source ([`FrozenQ`], or a reference to one); `P` the pool, any
/// `AsRef<[InterTaskMapping<S>]>` (an array, a slice reference, a `Vec`).
/// `S` is the pool's state-mapping type.
///
/// The capacities are const generics, so that a value holds what its use needs:
/// - `M`, the most mappings in the pool (default [`MAX_MAPPINGS`]);
/// - `D`, the most target state variables (default [`MAX_INPUTS`]);
/// - `E`, the distinct (variable, value) source terms Value-Addition caches per
///   decision over a separable source (default [`TERM_CACHE_ENTRIES`]): 0 (no cache;
///   the only sensible value for a non-separable source such as Mountain Car's joint
///   tiling) or a power of two up to 16384. A smaller cache only costs time: the values
///   are the same bit for bit.
///
/// [`Transfer::new`] builds the desktop defaults (126,504 bytes plus `Q` and `P`);
/// [`Transfer::with_capacity`] any other, e.g. [`MountainCarTransfer`] (about 400 bytes).
/// `docs/memory.md` tabulates the sizes.
#[derive(Debug, Clone)]
pub struct Transfer<
    Q,
    P,
    S,
    const M: usize = MAX_MAPPINGS,
    const D: usize = MAX_INPUTS,
    const E: usize = TERM_CACHE_ENTRIES,
> {
    method: TransferMethod,
    reading: Reading,
    source: Q,
    pool: P,
    usage: MappingUsage<M, D>,
    target_actions: usize,
    terms: TermCache<E>,
    plan: TermPlan<E>,
    mapping: PhantomData<fn() -> S>,
}

/// Mountain Car 3D from 2D: the 7 mappings of the paper's pool
/// ([`crate::mountain_car::mapping_pool`]) over a 4-variable target state, no term cache
/// (the source's joint tiling is not separable). Build with [`Transfer::with_capacity`].
pub type MountainCarTransfer<Q, P> = Transfer<Q, P, crate::mapping::IndexStateMapping, 7, 4, 0>;

/// Keepaway transfer with room for `M` mappings, target states of `D` variables and a
/// term cache of `E` entries (see [`Transfer`] and `docs/memory.md` for the sizes of
/// the paper's pools). Build with [`Transfer::with_capacity`].
pub type KeepawayTransfer<Q, P, const M: usize, const D: usize, const E: usize> =
    Transfer<Q, P, crate::keepaway::mapping::KeepawayMapping, M, D, E>;

impl<Q, P, S> Transfer<Q, P, S>
where
    Q: SourceQ,
    P: AsRef<[InterTaskMapping<S>]>,
    S: StateMapping,
{
    /// Binds `method` to `source` and `pool`, with the desktop capacities
    /// ([`MAX_MAPPINGS`] mappings, [`MAX_INPUTS`] target variables,
    /// [`TERM_CACHE_ENTRIES`] cached terms).
    ///
    /// # Errors
    /// As [`Transfer::with_capacity`].
    pub fn new(method: TransferMethod, source: Q, pool: P) -> Result<Self, Error> {
        Self::with_capacity(method, source, pool)
    }
}

impl<Q, P, S, const M: usize, const D: usize, const E: usize> Transfer<Q, P, S, M, D, E>
where
    Q: SourceQ,
    P: AsRef<[InterTaskMapping<S>]>,
    S: StateMapping,
{
    /// Binds `method` to `source` and `pool`, with the capacities of the type (`M`, `D`,
    /// `E`, see [`Transfer`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if the pool is empty or holds more than
    /// `M` (at most [`MAX_MAPPINGS`]) mappings, if the mappings disagree on the target
    /// task's state length or action count, if the target state has more than `D`
    /// variables, if one does not fit the source's inputs or actions, if Q-value reuse
    /// names a mapping outside the pool, or if `E` is neither 0 nor a power of two up to
    /// 16384.
    pub fn with_capacity(method: TransferMethod, source: Q, pool: P) -> Result<Self, Error> {
        let maps = pool.as_ref();
        let bad = |expected| {
            Err(Error::InvalidParameter {
                name: "mapping pool",
                expected,
            })
        };
        let Some(first) = maps.first() else {
            return bad("at least one mapping");
        };
        if maps.len() > MAX_MAPPINGS {
            return bad("at most MAX_MAPPINGS mappings");
        }
        if maps.len() > M {
            return bad("at most the transfer's capacity M of mappings");
        }
        if !valid_entries(E) {
            return bad("a term cache capacity E of 0 or a power of two up to 16384");
        }
        let (target_len, target_actions) =
            (first.state.target_len(), first.action.target_actions());
        if target_len > D {
            return bad("a target state of at most the transfer's capacity D of variables");
        }
        for m in maps {
            if m.state.target_len() != target_len || m.action.target_actions() != target_actions {
                return bad("mappings that agree on the target state and actions");
            }
            if m.state.source_len() != source.num_inputs()
                || m.action.source_actions() != source.num_actions()
            {
                return bad("mappings that fit the source task's state and actions");
            }
        }
        if let TransferMethod::QValueReuse { mapping } = method
            && mapping >= maps.len()
        {
            return bad("a Q-value reuse mapping inside the pool");
        }
        // A source that is not separable has no terms to plan.
        let width = if source.is_separable() {
            source.num_inputs()
        } else {
            0
        };
        let plan = TermPlan::new(maps, width);
        Ok(Self {
            method,
            reading: Reading::PAPER,
            usage: MappingUsage::new(maps.len(), target_len),
            source,
            pool,
            target_actions,
            terms: TermCache::new(),
            plan,
            mapping: PhantomData,
        })
    }

    /// Writes the offsets for `target_state` into `out` (one per target action) and returns
    /// the mapping used (`None` for no transfer, and for a Value-Addition decision in which
    /// no mapping was recognized: then every offset is 0). The choice is recorded in
    /// [`Transfer::usage`].
    ///
    /// Value-Addition decides under the transfer's [`Reading`] ([`Transfer::reading`],
    /// [`crate::reading`]); the default starts the best score at −∞, considers every
    /// mapping and keeps the earliest of ties. Only [`TransferMethod::RandomMapping`] (one
    /// [`uniform_below`] per decision) and a [`crate::reading::Ties::Random`] reading (one
    /// when mappings tie) draw from `rng`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] for a state or `out` of the wrong length;
    /// [`Error::NonFinite`] for a NaN state.
    pub fn offsets<R: Rng + ?Sized>(
        &mut self,
        target_state: &[f64],
        rng: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        check_len("target state", self.usage.target_len, target_state.len())?;
        check_len("offsets", self.target_actions, out.len())?;
        check_finite("target state", target_state)?;
        let maps = self.pool.as_ref();
        let n_src = self.source.num_actions();
        let mut src_state = [0.0; MAX_INPUTS];
        let src_state = &mut src_state[..self.source.num_inputs()];
        let mut values = [0.0; MAX_ACTIONS];
        let chosen = match self.method {
            TransferMethod::NoTransfer => {
                out.fill(0.0);
                return Ok(None);
            }
            TransferMethod::QValueReuse { mapping } => mapping,
            TransferMethod::RandomMapping => uniform_below(rng, maps.len() as u64) as usize,
            TransferMethod::ValueAddition(criterion) => {
                let (scan, best_values) = if self.planned_quantities().is_some() {
                    self.scan_by_plan(criterion, target_state, src_state)?
                } else if self.source.tabulated_cells()
                    && self.reading.recognition == Recognition::None
                {
                    self.scan_by_cells(criterion, target_state, src_state)?
                } else if self.source.is_separable() {
                    self.scan_by_terms(criterion, target_state, src_state)?
                } else {
                    self.scan_cached(criterion, target_state, src_state)?
                };
                return self.finish(&scan, &best_values[..n_src], target_state, rng, out);
            }
        };
        maps[chosen].state.map_state(target_state, src_state)?;
        self.source.values(src_state, &mut values[..n_src])?;
        self.apply(chosen, &values[..n_src], target_state, out);
        Ok(Some(chosen))
    }

    /// [`Transfer::offsets`] computed by the naive loop of Algorithm 1: the source values
    /// of every mapping's source state, even when two mappings give the same state. The
    /// reference for the cached default; equal to it bit for bit.
    ///
    /// # Errors
    /// As [`Transfer::offsets`].
    pub fn offsets_naive<R: Rng + ?Sized>(
        &mut self,
        target_state: &[f64],
        rng: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        let TransferMethod::ValueAddition(criterion) = self.method else {
            return self.offsets(target_state, rng, out);
        };
        check_len("target state", self.usage.target_len, target_state.len())?;
        check_len("offsets", self.target_actions, out.len())?;
        check_finite("target state", target_state)?;
        let n_src = self.source.num_actions();
        let mut src_state = [0.0; MAX_INPUTS];
        let src_state = &mut src_state[..self.source.num_inputs()];
        let (scan, best_values) = self.scan_naive(criterion, target_state, src_state)?;
        self.finish(&scan, &best_values[..n_src], target_state, rng, out)
    }

    /// Whether the source recognizes `src_state` under the reading.
    fn recognized(&self, src_state: &[f64]) -> Result<bool, Error> {
        match self.reading.recognition {
            Recognition::None => Ok(true),
            r => self.source.recognizes(src_state, r),
        }
    }

    /// Every mapping's source values in pool order, as Algorithm 1 writes it.
    fn scan_naive(
        &self,
        criterion: Criterion,
        target_state: &[f64],
        src_state: &mut [f64],
    ) -> Result<(Scan<M>, [f64; MAX_ACTIONS]), Error> {
        let n_src = self.source.num_actions();
        let mut scan = Scan::new(self.reading.start);
        let mut values = [0.0; MAX_ACTIONS];
        let mut best_values = [0.0; MAX_ACTIONS];
        for (i, m) in self.pool.as_ref().iter().enumerate() {
            m.state.map_state(target_state, src_state)?;
            let score = if self.recognized(src_state)? {
                self.source.values(src_state, &mut values[..n_src])?;
                Some(score(criterion, &values[..n_src]))
            } else {
                None
            };
            if scan.offer(i, score) {
                best_values = values;
            }
        }
        Ok((scan, best_values))
    }

    /// The scan of [`Transfer::scan_naive`], computing the source values (and the
    /// recognition) once per distinct mapped source state (states compared bit for bit).
    /// Pools of more than [`VALUE_ADDITION_CACHE`] mappings take the naive loop.
    fn scan_cached(
        &self,
        criterion: Criterion,
        target_state: &[f64],
        src_state: &mut [f64],
    ) -> Result<(Scan<M>, [f64; MAX_ACTIONS]), Error> {
        let maps = self.pool.as_ref();
        if maps.len() > VALUE_ADDITION_CACHE {
            return self.scan_naive(criterion, target_state, src_state);
        }
        let n_src = self.source.num_actions();
        let d = src_state.len();
        let mut scan = Scan::new(self.reading.start);
        let mut states = [[0.0f64; MAX_INPUTS]; VALUE_ADDITION_CACHE];
        let mut scores = [None; VALUE_ADDITION_CACHE];
        let mut values = [[0.0f64; MAX_ACTIONS]; VALUE_ADDITION_CACHE];
        let mut distinct = 0usize;
        let mut best_k = 0usize;
        for (i, m) in maps.iter().enumerate() {
            m.state.map_state(target_state, src_state)?;
            let same = |s: &[f64; MAX_INPUTS]| {
                s[..d]
                    .iter()
                    .zip(src_state.iter())
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            };
            let k = match states[..distinct].iter().position(same) {
                Some(k) => k,
                None => {
                    // `distinct < maps.len() ≤ VALUE_ADDITION_CACHE`.
                    let k = distinct;
                    distinct += 1;
                    states[k][..d].copy_from_slice(src_state);
                    if self.recognized(src_state)? {
                        self.source.values(src_state, &mut values[k][..n_src])?;
                        scores[k] = Some(score(criterion, &values[k][..n_src]));
                    }
                    k
                }
            };
            if scan.offer(i, scores[k]) {
                best_k = k;
            }
        }
        Ok((scan, values[best_k]))
    }

    /// The scan of [`Transfer::scan_cached`] for a source whose values are a table of
    /// cells without recognition: mapped states are compared by cell, and each distinct
    /// cell's values are scored once, read in place. A state outside the table has its
    /// values computed ([`SourceQ::values`]). Pools of more than
    /// [`VALUE_ADDITION_CACHE`] mappings take the naive loop.
    fn scan_by_cells(
        &self,
        criterion: Criterion,
        target_state: &[f64],
        src_state: &mut [f64],
    ) -> Result<(Scan<M>, [f64; MAX_ACTIONS]), Error> {
        let maps = self.pool.as_ref();
        if maps.len() > VALUE_ADDITION_CACHE {
            return self.scan_naive(criterion, target_state, src_state);
        }
        let n_src = self.source.num_actions();
        let mut scan = Scan::new(self.reading.start);
        let mut cells = [0usize; VALUE_ADDITION_CACHE];
        let mut rows: [&[f64]; VALUE_ADDITION_CACHE] = [&[]; VALUE_ADDITION_CACHE];
        let mut scores = [0.0f64; VALUE_ADDITION_CACHE];
        let mut distinct = 0usize;
        // The kept values: a distinct cell's row, or computed for a state outside.
        let mut best_row = None;
        let mut best_values = [0.0; MAX_ACTIONS];
        for (i, m) in maps.iter().enumerate() {
            m.state.map_state(target_state, src_state)?;
            let Some(cell) = self.source.cell(src_state)? else {
                let mut values = [0.0; MAX_ACTIONS];
                self.source.values(src_state, &mut values[..n_src])?;
                if scan.offer(i, Some(score(criterion, &values[..n_src]))) {
                    (best_row, best_values) = (None, values);
                }
                continue;
            };
            let k = match cells[..distinct].iter().position(|&c| c == cell) {
                Some(k) => k,
                None => {
                    let values = self
                        .source
                        .cell_values(cell)
                        .ok_or(Error::InvalidParameter {
                            name: "source cell",
                            expected: "a cell that the source's cell() gave",
                        })?;
                    // `distinct < maps.len() ≤ VALUE_ADDITION_CACHE`.
                    (cells[distinct], rows[distinct]) = (cell, values);
                    scores[distinct] = score(criterion, values);
                    distinct += 1;
                    distinct - 1
                }
            };
            if scan.offer(i, Some(scores[k])) {
                best_row = Some(rows[k]);
            }
        }
        if let Some(row) = best_row {
            best_values[..n_src].copy_from_slice(row);
        }
        Ok((scan, best_values))
    }

    /// The scan of [`Transfer::scan_naive`] for a separable source: every mapping's
    /// values are summed from per-variable terms in variable order, as
    /// [`SourceQ::values`] sums them, with each distinct (variable, value) term computed
    /// once per decision.
    fn scan_by_terms(
        &mut self,
        criterion: Criterion,
        target_state: &[f64],
        src_state: &mut [f64],
    ) -> Result<(Scan<M>, [f64; MAX_ACTIONS]), Error> {
        let n_src = self.source.num_actions();
        let mut scan = Scan::new(self.reading.start);
        let mut best_values = [0.0; MAX_ACTIONS];
        let mut scratch = [0.0; MAX_ACTIONS];
        self.terms.clear(n_src);
        for (i, m) in self.pool.as_ref().iter().enumerate() {
            m.state.map_state(target_state, src_state)?;
            check_finite("mapped source state", src_state)?;
            if !self.recognized(src_state)? {
                scan.offer(i, None);
                continue;
            }
            let mut values = [0.0; MAX_ACTIONS];
            for (v, &x) in src_state.iter().enumerate() {
                let source = &self.source;
                self.terms
                    .add_term(v, x, &mut values[..n_src], &mut scratch, |t| {
                        source.variable_term(v, x, t)
                    })?;
            }
            if scan.offer(i, Some(score(criterion, &values[..n_src]))) {
                best_values = values;
            }
        }
        Ok((scan, best_values))
    }

    /// The scan of [`Transfer::scan_by_terms`] by the pool's [`TermPlan`]: each quantity's
    /// variable once and its term (read from a tabulated source, else from the cache,
    /// where quantities of one variable with equal values share one: the minima over two
    /// taker sets with the same nearest taker), then every mapping's terms summed in
    /// variable order. Takes [`Transfer::scan_by_terms`] when the terms do not fit.
    fn scan_by_plan(
        &mut self,
        criterion: Criterion,
        target_state: &[f64],
        src_state: &mut [f64],
    ) -> Result<(Scan<M>, [f64; MAX_ACTIONS]), Error> {
        let n = self.source.num_actions();
        let maps = self.pool.as_ref();
        let source = &self.source;
        let (start, rows) = (self.reading.start, || self.plan.rows());
        if source.tabulated_terms() {
            if let Some(terms) = self.terms.plan_rows(self.plan.len(), n) {
                for ((first, v), term) in self.plan.quantities().zip(terms.chunks_exact_mut(n)) {
                    let x = planned_variable(&maps[first].state, target_state, v)?;
                    source.variable_term(v, x, term)?;
                }
                // Quantity `k`'s term is row `k`.
                return Ok(sum_planned(start, criterion, terms, n, rows(), usize::from));
            }
        } else {
            // The cache entry of each quantity's term.
            let mut entry = [0u16; E];
            self.terms.clear(n);
            let mut fits = true;
            for ((first, v), e) in self.plan.quantities().zip(&mut entry) {
                let x = planned_variable(&maps[first].state, target_state, v)?;
                match self.terms.entry(v, x, |t| source.variable_term(v, x, t))? {
                    // `k < E ≤ MAX_TERM_CACHE_ENTRIES < u16::MAX`.
                    Some(k) => *e = k as u16,
                    None => {
                        fits = false;
                        break;
                    }
                }
            }
            if fits {
                let terms = self.terms.terms();
                let row = |k: u16| usize::from(entry[usize::from(k)]);
                return Ok(sum_planned(start, criterion, terms, n, rows(), row));
            }
        }
        self.scan_by_terms(criterion, target_state, src_state)
    }

    /// Applies a scan's decision: the kept values of the best mapping, the values of a
    /// mapping drawn from a tie or of the zero start's fallback, or nothing.
    fn finish<R: Rng + ?Sized>(
        &mut self,
        scan: &Scan<M>,
        best_values: &[f64],
        target_state: &[f64],
        rng: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        match scan.finish(self.reading.ties, |k| uniform_below(rng, k)) {
            Chosen::Best(i) => {
                self.apply(i, best_values, target_state, out);
                Ok(Some(i))
            }
            Chosen::Other(i) => {
                let mut src_state = [0.0; MAX_INPUTS];
                let src_state = &mut src_state[..self.source.num_inputs()];
                let mut values = [0.0; MAX_ACTIONS];
                let values = &mut values[..self.source.num_actions()];
                self.pool.as_ref()[i]
                    .state
                    .map_state(target_state, src_state)?;
                self.source.values(src_state, values)?;
                self.apply(i, values, target_state, out);
                Ok(Some(i))
            }
            Chosen::Nothing => {
                out.fill(0.0);
                self.usage.record_unrecognized();
                Ok(None)
            }
        }
    }

    /// Distinct (variable, value) source terms the last Value-Addition decision over a
    /// separable source computed (0 for other sources and methods): a measure of how much
    /// the mappings share.
    pub fn distinct_terms(&self) -> usize {
        self.terms.entries()
    }

    /// The quantities of the target state that the pool's static term plan maps once per
    /// decision ([`crate::mapping::StateMapping::variable_id`]; 193 for Keepaway 6v5 from
    /// 3v2), or `None` when Value-Addition takes the per-decision term cache alone (a
    /// source that is not separable, mappings without ids, a pool beyond the capacity `E`,
    /// or a recognition other than [`Recognition::None`]).
    pub fn planned_quantities(&self) -> Option<usize> {
        let planned = self.plan.is_ready() && self.reading.recognition == Recognition::None;
        planned.then(|| self.plan.len())
    }

    fn apply(
        &mut self,
        mapping: usize,
        source_values: &[f64],
        target_state: &[f64],
        out: &mut [f64],
    ) {
        let action_map = &self.pool.as_ref()[mapping].action;
        for (b, o) in out.iter_mut().enumerate() {
            *o = action_map
                .source_action(b)
                .map_or(0.0, |a| source_values[a]);
        }
        self.usage.record(mapping, target_state);
    }

    /// The method.
    pub fn method(&self) -> TransferMethod {
        self.method
    }

    /// The transfer deciding Value-Addition under `reading` instead of the default
    /// [`Reading::PAPER`] (other methods ignore the reading).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when the reading's recognition needs what the source
    /// does not hold ([`SourceQ::can_recognize`]): an observation box for
    /// [`Recognition::InSourceBounds`], a visit map for [`Recognition::Visited`].
    pub fn with_reading(mut self, reading: Reading) -> Result<Self, Error> {
        self.set_reading(reading)?;
        Ok(self)
    }

    /// [`Transfer::with_reading`] in place; on error the reading is unchanged.
    ///
    /// # Errors
    /// As [`Transfer::with_reading`].
    pub fn set_reading(&mut self, reading: Reading) -> Result<(), Error> {
        if !self.source.can_recognize(reading.recognition) {
            return Err(unable(reading.recognition));
        }
        self.reading = reading;
        Ok(())
    }

    /// The reading Value-Addition decides under.
    pub fn reading(&self) -> Reading {
        self.reading
    }

    /// The mapping usage so far.
    pub fn usage(&self) -> &MappingUsage<M, D> {
        &self.usage
    }

    /// The source Q-function.
    pub fn source(&self) -> &Q {
        &self.source
    }

    /// The pool.
    pub fn pool(&self) -> &[InterTaskMapping<S>] {
        self.pool.as_ref()
    }
}

impl<Q, P, S, const M: usize, const D: usize, const E: usize> OffsetSource<[f64]>
    for Transfer<Q, P, S, M, D, E>
where
    Q: SourceQ,
    P: AsRef<[InterTaskMapping<S>]>,
    S: StateMapping,
{
    /// [`Transfer::offsets`] of the target state `x`.
    fn offsets<R: Rng + ?Sized>(
        &mut self,
        x: &[f64],
        rng: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        Transfer::offsets(self, x, rng, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_round_trip() {
        for m in [
            TransferMethod::NoTransfer,
            TransferMethod::QValueReuse { mapping: 3 },
            TransferMethod::ValueAddition(Criterion::MeanQ),
            TransferMethod::ValueAddition(Criterion::MaxQ),
            TransferMethod::RandomMapping,
        ] {
            assert_eq!(TransferMethod::from_name(m.name(), 3), Some(m));
        }
        assert_eq!(TransferMethod::from_name("value-addition", 0), None);
    }
}
