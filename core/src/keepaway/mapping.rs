//! Inter-task mappings from a larger keepaway task (target, Kt v Tt) to a smaller one
//! (source, Ks v Ts).
//!
//! A mapping keeps the ball holder, `Ks − 1` of its `Kt − 1` teammates and `Ts` of the
//! `Tt` takers, and recomputes the source task's state variables from the kept players'
//! positions, so it reads the *positions* ([`super::Keepaway::positions`]: holder first,
//! teammates and takers sorted by distance to it) rather than the target state vector.
//! Kept players stay in their distance order, so the recomputed state is the one the
//! source task would see if only those players were on the field. Actions: hold ↔ hold
//! and pass to the `j`-th kept teammate ↔ source pass `j`; passes to dropped teammates
//! are unmapped. There are `C(Kt − 1, Ks − 1) · C(Tt, Ts)` mappings; the nearest-agents
//! (NA) mapping keeps the closest teammates and takers.
//!
//! # References
//! Fachantidis et al., SETN 2014, §4.1 and §5.2; Taylor, Stone & Liu, JMLR 8, 2007.

use super::physics::Vec2;
use super::state::{angle_at, check_counts, state_from_sorted, state_len};
use super::{MAX_KEEPERS, MAX_TAKERS};
use crate::error::{Error, check_len};
use crate::mapping::{ActionMapping, InterTaskMapping, StateMapping, bad_variable};
use crate::transfer::MAX_MAPPINGS;

/// One keepaway state mapping: which target teammates (by distance rank, 1 = closest)
/// and takers (rank 0 = closest) are kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeepawayMapping {
    target: (u8, u8),
    source: (u8, u8),
    teammates: [u8; MAX_KEEPERS - 1],
    takers: [u8; MAX_TAKERS],
}

fn check_pair(target: (usize, usize), source: (usize, usize)) -> Result<(), Error> {
    check_counts(target.0, target.1)?;
    check_counts(source.0, source.1)?;
    if source.0 > target.0 || source.1 > target.1 {
        return Err(Error::InvalidParameter {
            name: "keepaway mapping",
            expected: "a source task no larger than the target task",
        });
    }
    Ok(())
}

impl KeepawayMapping {
    /// Keeps target teammates `teammates` (distance ranks in `1..Kt`, increasing) and
    /// takers `takers` (ranks in `0..Tt`, increasing) of a `target = (Kt, Tt)` task for a
    /// `source = (Ks, Ts)` task.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for counts out of range, a source larger than the
    /// target, or ranks that are out of range, not increasing or of the wrong number.
    pub fn new(
        target: (usize, usize),
        source: (usize, usize),
        teammates: &[usize],
        takers: &[usize],
    ) -> Result<Self, Error> {
        check_pair(target, source)?;
        let increasing = |v: &[usize], lo: usize, hi: usize| {
            v.iter().all(|&r| r >= lo && r < hi) && v.windows(2).all(|w| w[0] < w[1])
        };
        if teammates.len() != source.0 - 1
            || takers.len() != source.1
            || !increasing(teammates, 1, target.0)
            || !increasing(takers, 0, target.1)
        {
            return Err(Error::InvalidParameter {
                name: "keepaway mapping",
                expected: "Ks-1 increasing teammate ranks in 1..Kt and Ts taker ranks in 0..Tt",
            });
        }
        let mut m = Self {
            target: (target.0 as u8, target.1 as u8),
            source: (source.0 as u8, source.1 as u8),
            teammates: [0; MAX_KEEPERS - 1],
            takers: [0; MAX_TAKERS],
        };
        for (d, &s) in m.teammates.iter_mut().zip(teammates) {
            *d = s as u8;
        }
        for (d, &s) in m.takers.iter_mut().zip(takers) {
            *d = s as u8;
        }
        Ok(m)
    }

    /// The kept teammates' distance ranks (1 = closest to the holder).
    pub fn teammates(&self) -> impl Iterator<Item = usize> + '_ {
        self.teammates[..usize::from(self.source.0) - 1]
            .iter()
            .map(|&r| usize::from(r))
    }

    /// The kept takers' distance ranks (0 = closest to the holder).
    pub fn takers(&self) -> impl Iterator<Item = usize> + '_ {
        self.takers[..usize::from(self.source.1)]
            .iter()
            .map(|&r| usize::from(r))
    }

    /// The action mapping: hold → hold, pass to target teammate rank `r` → source pass `j`
    /// when `r` is the `j`-th kept teammate, other passes unmapped.
    ///
    /// # Errors
    /// None in practice (the ranks were validated by [`KeepawayMapping::new`]); the
    /// errors of [`ActionMapping::new`] are passed on.
    pub fn action_mapping(&self) -> Result<ActionMapping, Error> {
        let kt = usize::from(self.target.0);
        let mut to = [None; MAX_KEEPERS];
        to[0] = Some(0);
        for (j, r) in self.teammates().enumerate() {
            to[r] = Some(j + 1);
        }
        ActionMapping::new(kt, usize::from(self.source.0), &to[..kt])
    }
}

impl StateMapping for KeepawayMapping {
    /// `2 (Kt + Tt)`: the positions of [`super::Keepaway::positions`].
    fn target_len(&self) -> usize {
        2 * usize::from(self.target.0 + self.target.1)
    }

    fn source_len(&self) -> usize {
        state_len(usize::from(self.source.0), usize::from(self.source.1))
    }

    fn map_state(&self, target: &[f64], source: &mut [f64]) -> Result<(), Error> {
        check_len("target positions", self.target_len(), target.len())?;
        check_len("source state", self.source_len(), source.len())?;
        let at = |i: usize| Vec2::new(target[2 * i], target[2 * i + 1]);
        let mut keepers = [Vec2::default(); MAX_KEEPERS];
        let mut takers = [Vec2::default(); MAX_TAKERS];
        keepers[0] = at(0);
        for (d, r) in keepers[1..].iter_mut().zip(self.teammates()) {
            *d = at(r);
        }
        let kt = usize::from(self.target.0);
        for (d, r) in takers.iter_mut().zip(self.takers()) {
            *d = at(kt + r);
        }
        state_from_sorted(
            &keepers[..usize::from(self.source.0)],
            &takers[..usize::from(self.source.1)],
            source,
        )
    }

    /// The target players the variable reads: a teammate's or a taker's distance rank,
    /// and for the two minima over the kept takers the teammate's rank times 32 plus the
    /// kept takers' ranks as a bit set.
    fn variable_id(&self, v: usize) -> Option<u32> {
        let mate = |i: usize| u32::from(self.teammates[i]);
        let taker = |j: usize| u32::from(self.takers[j]);
        Some(match self.variable(v)? {
            Variable::HolderToCentre => 0,
            Variable::HolderToMate(i) | Variable::MateToCentre(i) => mate(i),
            Variable::HolderToTaker(j) | Variable::TakerToCentre(j) => taker(j),
            Variable::MateToTakers(i) | Variable::AngleToTakers(i) => {
                mate(i) * 32 + self.takers().fold(0, |set, r| set | 1 << r)
            }
        })
    }

    /// The one variable, by the calls [`state_from_sorted`] makes for it. Fails for a NaN
    /// position only among those the variable reads.
    fn map_variable(&self, target: &[f64], v: usize) -> Result<f64, Error> {
        check_len("target positions", self.target_len(), target.len())?;
        let kind = self.variable(v).ok_or_else(bad_variable)?;
        let at = |i: usize| {
            let p = Vec2::new(target[2 * i], target[2 * i + 1]);
            if p.x.is_finite() && p.y.is_finite() {
                Ok(p)
            } else {
                Err(Error::NonFinite { what: "position" })
            }
        };
        let kt = usize::from(self.target.0);
        let takers = &self.takers[..usize::from(self.source.1)];
        let (k1, c) = (at(0)?, Vec2::default());
        let mate = |i: usize| at(usize::from(self.teammates[i]));
        let taker = |j: usize| at(kt + usize::from(self.takers[j]));
        Ok(match kind {
            Variable::HolderToCentre => k1.dist(c),
            Variable::HolderToMate(i) => k1.dist(mate(i)?),
            Variable::HolderToTaker(j) => k1.dist(taker(j)?),
            Variable::MateToCentre(i) => mate(i)?.dist(c),
            Variable::TakerToCentre(j) => taker(j)?.dist(c),
            Variable::MateToTakers(i) => {
                let p = mate(i)?;
                let mut m = f64::INFINITY;
                for &r in takers {
                    m = m.min(p.dist(at(kt + usize::from(r))?));
                }
                m
            }
            Variable::AngleToTakers(i) => {
                let p = mate(i)?;
                let mut m = f64::INFINITY;
                for &r in takers {
                    m = m.min(angle_at(k1, p, at(kt + usize::from(r))?));
                }
                m
            }
        })
    }
}

/// What source state variable a [`KeepawayMapping`] writes, in the order of
/// [`state_from_sorted`]; `i` counts kept teammates and `j` kept takers from 0.
#[derive(Debug, Clone, Copy)]
enum Variable {
    HolderToCentre,
    HolderToMate(usize),
    HolderToTaker(usize),
    MateToCentre(usize),
    TakerToCentre(usize),
    MateToTakers(usize),
    AngleToTakers(usize),
}

/// The [`Variable`] of a group from the index within it.
type VariableOf = fn(usize) -> Variable;

impl KeepawayMapping {
    /// Source variable `v`, `None` beyond the source state.
    fn variable(&self, v: usize) -> Option<Variable> {
        let (mates, takers) = (usize::from(self.source.0) - 1, usize::from(self.source.1));
        let groups: [(usize, VariableOf); 7] = [
            (1, |_| Variable::HolderToCentre),
            (mates, Variable::HolderToMate),
            (takers, Variable::HolderToTaker),
            (mates, Variable::MateToCentre),
            (takers, Variable::TakerToCentre),
            (mates, Variable::MateToTakers),
            (mates, Variable::AngleToTakers),
        ];
        let mut rest = v;
        for (len, kind) in groups {
            if rest < len {
                return Some(kind(rest));
            }
            rest -= len;
        }
        None
    }
}

/// `C(n, r)`.
const fn choose(n: usize, r: usize) -> usize {
    if r > n {
        return 0;
    }
    let mut c = 1;
    let mut i = 0;
    while i < r {
        c = c * (n - i) / (i + 1);
        i += 1;
    }
    c
}

/// The number of mappings `|X| = C(Kt − 1, Ks − 1) · C(Tt, Ts)`.
///
/// # Errors
/// [`Error::InvalidParameter`] for counts out of range or a source larger than the target.
pub fn mapping_count(target: (usize, usize), source: (usize, usize)) -> Result<usize, Error> {
    check_pair(target, source)?;
    Ok(choose(target.0 - 1, source.0 - 1) * choose(target.1, source.1))
}

/// Advances an increasing combination of `c.len()` values below `hi` to the next one in
/// lexicographic order; `false` after the last.
fn next_combination(c: &mut [usize], hi: usize) -> bool {
    let r = c.len();
    for i in (0..r).rev() {
        if c[i] < hi - (r - i) {
            c[i] += 1;
            for j in i + 1..r {
                c[j] = c[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

/// A pool of mappings.
pub type MappingPool = heapless::Vec<InterTaskMapping<KeepawayMapping>, MAX_MAPPINGS>;

/// Every mapping, teammate subsets in lexicographic order outermost, then taker subsets;
/// the first is the nearest-agents mapping.
///
/// # Errors
/// As [`mapping_count`].
pub fn mapping_pool(target: (usize, usize), source: (usize, usize)) -> Result<MappingPool, Error> {
    let count = mapping_count(target, source)?;
    if count > MAX_MAPPINGS {
        return Err(Error::TableFull);
    }
    let mut pool = MappingPool::new();
    let mut mates = [0usize; MAX_KEEPERS - 1];
    let mates = &mut mates[..source.0 - 1];
    for (i, m) in mates.iter_mut().enumerate() {
        *m = i + 1;
    }
    loop {
        let mut takers = [0usize; MAX_TAKERS];
        let takers = &mut takers[..source.1];
        for (i, t) in takers.iter_mut().enumerate() {
            *t = i;
        }
        loop {
            let m = KeepawayMapping::new(target, source, mates, takers)?;
            pool.push(InterTaskMapping::new(m, m.action_mapping()?))
                .map_err(|_| Error::TableFull)?;
            if !next_combination(takers, target.1) {
                break;
            }
        }
        if !next_combination(mates, target.0) {
            break;
        }
    }
    Ok(pool)
}

/// The nearest-agents (NA) mapping: the `Ks − 1` teammates and `Ts` takers closest to the
/// ball holder.
///
/// # Errors
/// As [`mapping_count`].
pub fn nearest_agents(
    target: (usize, usize),
    source: (usize, usize),
) -> Result<InterTaskMapping<KeepawayMapping>, Error> {
    check_pair(target, source)?;
    let mut mates = [0usize; MAX_KEEPERS - 1];
    let mut takers = [0usize; MAX_TAKERS];
    for (i, m) in mates.iter_mut().enumerate() {
        *m = i + 1;
    }
    for (i, t) in takers.iter_mut().enumerate() {
        *t = i;
    }
    let m = KeepawayMapping::new(target, source, &mates[..source.0 - 1], &takers[..source.1])?;
    Ok(InterTaskMapping::new(m, m.action_mapping()?))
}
