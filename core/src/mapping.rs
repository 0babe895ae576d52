//! Inter-task mappings ⟨X^S, X^A⟩ from a target task to a source task.
//!
//! # References
//! M. E. Taylor, P. Stone and Y. Liu, "Transfer learning via inter-task mappings for
//! temporal difference learning", JMLR 8, 2007; Fachantidis et al., SETN 2014, §2.2.

use crate::error::{Error, check_len};
use crate::qfunction::MAX_INPUTS;
use crate::sarsa::MAX_ACTIONS;

/// X^S: computes the source-task state that corresponds to a target-task state.
///
/// A domain whose source state is not a selection of target variables (Keepaway, where
/// the source state is recomputed from a subset of the players) implements this trait
/// itself; [`IndexStateMapping`] covers the common "source variable j is target variable
/// i" case.
pub trait StateMapping {
    /// Number of target state variables it reads.
    fn target_len(&self) -> usize;
    /// Number of source state variables it writes.
    fn source_len(&self) -> usize;
    /// Writes the source state for `target` into `source`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when a slice does not have the mapping's length.
    fn map_state(&self, target: &[f64], source: &mut [f64]) -> Result<(), Error>;

    /// Which quantity of the target state source variable `v` is, as an id: mappings of
    /// one type whose ids for the same `v` are equal write the same value of `v` for every
    /// target state, bit for bit. `None` (the default) promises nothing.
    ///
    /// Value-Addition over a separable source uses the ids to compute each distinct
    /// (variable, quantity) term once per decision from a plan made when the transfer is
    /// built ([`crate::transfer::Transfer`]), instead of comparing values.
    fn variable_id(&self, v: usize) -> Option<u32> {
        let _ = v;
        None
    }

    /// Source variable `v` of [`StateMapping::map_state`] alone: the value it writes, bit
    /// for bit. The default maps the whole state; a mapping with
    /// [`StateMapping::variable_id`]s should compute the one variable.
    ///
    /// # Errors
    /// As [`StateMapping::map_state`]; [`Error::InvalidParameter`] for `v` not below
    /// [`StateMapping::source_len`].
    fn map_variable(&self, target: &[f64], v: usize) -> Result<f64, Error> {
        let n = self.source_len();
        if v >= n || n > MAX_INPUTS {
            return Err(bad_variable());
        }
        let mut source = [0.0; MAX_INPUTS];
        self.map_state(target, &mut source[..n])?;
        Ok(source[v])
    }
}

/// The error of [`StateMapping::map_variable`] for a variable the mapping does not write.
pub(crate) fn bad_variable() -> Error {
    Error::InvalidParameter {
        name: "source variable",
        expected: "an index below the mapping's source length",
    }
}

/// A variable-index state mapping: source variable `j` takes the value of target variable
/// `from[j]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IndexStateMapping {
    from: [u8; MAX_INPUTS],
    source_len: u8,
    target_len: u8,
}

impl IndexStateMapping {
    /// Source variable `j` is target variable `from[j]`, for a target state of
    /// `target_len` variables.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `from` is empty or longer than [`MAX_INPUTS`], if
    /// `target_len` is 0 or above [`MAX_INPUTS`], or if an index is `≥ target_len`.
    pub fn new(target_len: usize, from: &[usize]) -> Result<Self, Error> {
        if from.is_empty() || from.len() > MAX_INPUTS || target_len == 0 || target_len > MAX_INPUTS
        {
            return Err(Error::InvalidParameter {
                name: "state mapping",
                expected: "1..=MAX_INPUTS variables on each side",
            });
        }
        let mut map = [0u8; MAX_INPUTS];
        for (m, &i) in map.iter_mut().zip(from) {
            if i >= target_len {
                return Err(Error::InvalidParameter {
                    name: "state mapping",
                    expected: "target variable indices below the target state's length",
                });
            }
            *m = i as u8;
        }
        Ok(Self {
            from: map,
            source_len: from.len() as u8,
            target_len: target_len as u8,
        })
    }

    /// The target variable of each source variable.
    pub fn sources(&self) -> impl Iterator<Item = usize> + '_ {
        self.from[..self.source_len as usize]
            .iter()
            .map(|&i| usize::from(i))
    }
}

impl StateMapping for IndexStateMapping {
    fn target_len(&self) -> usize {
        usize::from(self.target_len)
    }

    fn source_len(&self) -> usize {
        usize::from(self.source_len)
    }

    fn map_state(&self, target: &[f64], source: &mut [f64]) -> Result<(), Error> {
        check_len("target state", self.target_len(), target.len())?;
        check_len("source state", self.source_len(), source.len())?;
        for (s, i) in source.iter_mut().zip(self.sources()) {
            *s = target[i];
        }
        Ok(())
    }

    /// The target variable it copies.
    fn variable_id(&self, v: usize) -> Option<u32> {
        self.sources().nth(v).map(|i| i as u32)
    }

    fn map_variable(&self, target: &[f64], v: usize) -> Result<f64, Error> {
        check_len("target state", self.target_len(), target.len())?;
        let i = self.sources().nth(v).ok_or_else(bad_variable)?;
        Ok(target[i])
    }
}

/// A state mapping whose source state is clamped into per-variable bounds, for example
/// the source task's observation ranges.
///
/// A mapping that puts a target variable into a source variable of another kind (a
/// position into a velocity) produces source states the source learner never visited,
/// whose tiles kept their initial weight of 0, the highest value a Mountain Car agent can
/// have. Clamping keeps the mapped state inside the region the source task can reach.
/// It is an option of this crate, not part of the paper's algorithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClampedStateMapping<S> {
    inner: S,
    low: [f64; MAX_INPUTS],
    high: [f64; MAX_INPUTS],
}

impl<S: StateMapping> ClampedStateMapping<S> {
    /// Clamps source variable `j` of `inner`'s output into `[low[j], high[j]]`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless both bound slices have `inner.source_len()`
    /// values; [`Error::InvalidParameter`] for a NaN bound or `low[j] > high[j]`.
    pub fn new(inner: S, low: &[f64], high: &[f64]) -> Result<Self, Error> {
        let n = inner.source_len();
        check_len("lower bounds", n, low.len())?;
        check_len("upper bounds", n, high.len())?;
        if low
            .iter()
            .zip(high)
            .any(|(l, h)| l.is_nan() || h.is_nan() || l > h)
        {
            return Err(Error::InvalidParameter {
                name: "bounds",
                expected: "low <= high, neither NaN",
            });
        }
        let (mut lo, mut hi) = ([0.0; MAX_INPUTS], [0.0; MAX_INPUTS]);
        lo[..n].copy_from_slice(low);
        hi[..n].copy_from_slice(high);
        Ok(Self {
            inner,
            low: lo,
            high: hi,
        })
    }
}

impl<S: StateMapping> StateMapping for ClampedStateMapping<S> {
    fn target_len(&self) -> usize {
        self.inner.target_len()
    }

    fn source_len(&self) -> usize {
        self.inner.source_len()
    }

    fn map_state(&self, target: &[f64], source: &mut [f64]) -> Result<(), Error> {
        self.inner.map_state(target, source)?;
        for ((s, l), h) in source.iter_mut().zip(&self.low).zip(&self.high) {
            *s = s.clamp(*l, *h);
        }
        Ok(())
    }
}

/// X^A: each target action maps to at most one source action.
///
/// Algorithm 1 adds `Q_source(s, a)` to the target action `χ_A⁻¹(a)`. We apply the map
/// forward instead: every target action `b` with `X^A(b) = a` receives `Q_source(s, a)`,
/// and an unmapped target action receives nothing. For a one-to-one map (every map in the
/// paper) this is exactly Algorithm 1; for a many-to-one map it reads the inverse as the
/// set of target actions that reach `a`, and [`ActionMapping::is_injective`] tells the two
/// apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActionMapping {
    to: [Option<u8>; MAX_ACTIONS],
    target_actions: u8,
    source_actions: u8,
}

impl ActionMapping {
    /// `to[b]` is the source action of target action `b`, or `None`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if either action count is 0 or above
    /// [`MAX_ACTIONS`], or a source action is `≥ source_actions`;
    /// [`Error::LengthMismatch`] if `to.len()` is not the number of target actions.
    pub fn new(
        target_actions: usize,
        source_actions: usize,
        to: &[Option<usize>],
    ) -> Result<Self, Error> {
        let counts_ok = |n: usize| (1..=MAX_ACTIONS).contains(&n);
        if !counts_ok(target_actions) || !counts_ok(source_actions) {
            return Err(Error::InvalidParameter {
                name: "action mapping",
                expected: "1..=MAX_ACTIONS actions on each side",
            });
        }
        check_len("action mapping", target_actions, to.len())?;
        let mut map = [None; MAX_ACTIONS];
        for (m, &a) in map.iter_mut().zip(to) {
            if let Some(a) = a {
                if a >= source_actions {
                    return Err(Error::UnknownAction {
                        action: a,
                        actions: source_actions,
                    });
                }
                *m = Some(a as u8);
            }
        }
        Ok(Self {
            to: map,
            target_actions: target_actions as u8,
            source_actions: source_actions as u8,
        })
    }

    /// The source action of target action `b` (`None` when unmapped or out of range).
    pub fn source_action(&self, b: usize) -> Option<usize> {
        self.to.get(b).copied().flatten().map(usize::from)
    }

    /// Number of target actions.
    pub fn target_actions(&self) -> usize {
        usize::from(self.target_actions)
    }

    /// Number of source actions.
    pub fn source_actions(&self) -> usize {
        usize::from(self.source_actions)
    }

    /// Whether no two target actions share a source action (so `χ_A⁻¹` is a function).
    pub fn is_injective(&self) -> bool {
        let mut seen = [false; MAX_ACTIONS];
        for a in self.to[..self.target_actions()].iter().flatten() {
            if core::mem::replace(&mut seen[usize::from(*a)], true) {
                return false;
            }
        }
        true
    }
}

/// An inter-task mapping ⟨X^S, X^A⟩.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InterTaskMapping<S> {
    /// X^S.
    pub state: S,
    /// X^A.
    pub action: ActionMapping,
}

impl<S: StateMapping> InterTaskMapping<S> {
    /// Pairs a state and an action mapping.
    pub fn new(state: S, action: ActionMapping) -> Self {
        Self { state, action }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation() {
        assert!(IndexStateMapping::new(4, &[0, 4]).is_err());
        assert!(IndexStateMapping::new(4, &[]).is_err());
        let m = IndexStateMapping::new(4, &[1, 3]).unwrap();
        let mut s = [0.0; 2];
        m.map_state(&[1.0, 2.0, 3.0, 4.0], &mut s).unwrap();
        assert_eq!(s, [2.0, 4.0]);
        assert!(m.map_state(&[1.0], &mut s).is_err());
        assert!(ActionMapping::new(2, 3, &[Some(3), None]).is_err());
        assert!(ActionMapping::new(2, 3, &[Some(0)]).is_err());
        let a = ActionMapping::new(3, 2, &[Some(0), Some(0), None]).unwrap();
        assert!(!a.is_injective());
        assert_eq!(a.source_action(2), None);
        assert_eq!(a.source_action(9), None);
        assert!(
            ActionMapping::new(3, 2, &[Some(1), Some(0), None])
                .unwrap()
                .is_injective()
        );
    }
}
