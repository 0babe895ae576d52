//! What a frozen source knows about a state: its task's declared observation box and the
//! tiles its training visited.
//!
//! Algorithm 1 of the paper picks the best mapping "from instances that are recognized in
//! the target task" without saying what recognition is. A mapped source state can lie far
//! outside the source task's state space (Mountain Car's mappings that feed positions in
//! as velocities reach 17 times the source's velocity range) or fall on tiles the source
//! never trained, whose value is the initial 0: in Mountain Car, where every learned value
//! is negative, the best score there is. The two readings of recognition offered by
//! [`crate::reading::Recognition`] rest on the two facts this module holds:
//!
//! - [`ObservationBox`]: the per-variable `[low, high]` ranges the source task declares
//!   (for Mountain Car 2D, [`crate::mountain_car::MountainCar2D::observation_box`]);
//! - [`VisitMap`]: one bit per source weight, set when the weight's tile was active in a
//!   state–action pair the learner visited during training (every such tile received a
//!   TD update there: replacing traces give it trace 1 at that step). The
//!   [`crate::episode::Stepper`] records it with [`crate::episode::Stepper::with_visits`].
//!
//! Both can travel with a source in a version-2 [`crate::snapshot`].

use crate::error::{Error, check_finite, check_len};
use crate::qfunction::MAX_INPUTS;

/// The per-variable ranges `[low, high]` of a task's state variables, in the variables'
/// own units: the box a source state must lie in to be recognized under
/// [`crate::reading::Recognition::InSourceBounds`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservationBox {
    low: [f64; MAX_INPUTS],
    high: [f64; MAX_INPUTS],
    len: usize,
}

impl ObservationBox {
    /// The box with variable `i` in `[low[i], high[i]]`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `low` and `high` have the same length;
    /// [`Error::InvalidParameter`] for no variable or more than [`MAX_INPUTS`], or a
    /// `low[i] > high[i]`; [`Error::NonFinite`] for a NaN or infinite bound.
    pub fn new(low: &[f64], high: &[f64]) -> Result<Self, Error> {
        check_len("observation box high", low.len(), high.len())?;
        if low.is_empty() || low.len() > MAX_INPUTS {
            return Err(Error::InvalidParameter {
                name: "observation box",
                expected: "1..=MAX_INPUTS variables",
            });
        }
        check_finite("observation box low", low)?;
        check_finite("observation box high", high)?;
        if low.iter().zip(high).any(|(l, h)| l > h) {
            return Err(Error::InvalidParameter {
                name: "observation box",
                expected: "low <= high for every variable",
            });
        }
        let mut b = Self {
            low: [0.0; MAX_INPUTS],
            high: [0.0; MAX_INPUTS],
            len: low.len(),
        };
        b.low[..low.len()].copy_from_slice(low);
        b.high[..high.len()].copy_from_slice(high);
        Ok(b)
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always `false`: a box has at least one variable.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The lower bounds.
    pub fn low(&self) -> &[f64] {
        &self.low[..self.len]
    }

    /// The upper bounds.
    pub fn high(&self) -> &[f64] {
        &self.high[..self.len]
    }

    /// Whether every variable of `state` lies in its closed range.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] for a state of another length; [`Error::NonFinite`] for a
    /// NaN state.
    pub fn contains(&self, state: &[f64]) -> Result<bool, Error> {
        check_len("state", self.len, state.len())?;
        check_finite("state", state)?;
        Ok(state
            .iter()
            .zip(self.low())
            .zip(self.high())
            .all(|((x, l), h)| l <= x && x <= h))
    }
}

/// One bit per weight of a `weights`-entry table: bit `i % 8` of byte `i / 8` is set when
/// weight `i`'s tile was visited. The bytes `B` are the caller's: an array, a slice, a
/// `Vec` ([`VisitMap::bytes_for`] long).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VisitMap<B> {
    bits: B,
    weights: usize,
}

impl<B: AsRef<[u8]>> VisitMap<B> {
    /// Bytes a map of `weights` weights needs: `ceil(weights / 8)`.
    pub const fn bytes_for(weights: usize) -> usize {
        weights.div_ceil(8)
    }

    /// The map of a `weights`-entry table stored in `bits`: all clear for a new map, or
    /// the bits of an earlier one.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `bits` is [`VisitMap::bytes_for`]`(weights)` long;
    /// [`Error::InvalidParameter`] for no weights or set bits past the last weight.
    pub fn new(bits: B, weights: usize) -> Result<Self, Error> {
        if weights == 0 {
            return Err(Error::InvalidParameter {
                name: "visit map",
                expected: "at least one weight",
            });
        }
        check_len("visit map", Self::bytes_for(weights), bits.as_ref().len())?;
        let spare = weights % 8;
        if spare != 0 && bits.as_ref()[weights / 8] >> spare != 0 {
            return Err(Error::InvalidParameter {
                name: "visit map",
                expected: "no bits set past the last weight",
            });
        }
        Ok(Self { bits, weights })
    }

    /// Number of weights covered.
    pub fn weights(&self) -> usize {
        self.weights
    }

    /// The bytes, in the order of the type's docs.
    pub fn as_bytes(&self) -> &[u8] {
        self.bits.as_ref()
    }

    /// Whether weight `i` was visited (`false` past the table).
    pub fn contains(&self, i: u32) -> bool {
        let i = i as usize;
        i < self.weights && self.bits.as_ref()[i / 8] & (1 << (i % 8)) != 0
    }

    /// Whether every tile of `tiles` was visited.
    pub fn contains_all(&self, tiles: &[u32]) -> bool {
        tiles.iter().all(|&t| self.contains(t))
    }

    /// Weights visited.
    pub fn count(&self) -> usize {
        self.bits
            .as_ref()
            .iter()
            .map(|b| b.count_ones() as usize)
            .sum()
    }
}

impl<B: AsRef<[u8]> + AsMut<[u8]>> VisitMap<B> {
    /// Marks every tile of `tiles` as visited.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (and nothing marked) if a tile is past the table.
    pub fn mark(&mut self, tiles: &[u32]) -> Result<(), Error> {
        self.fits(tiles)?;
        self.record(tiles);
        Ok(())
    }
}

/// Where a [`crate::episode::Stepper`] records the tiles of the actions its learner takes.
pub trait VisitRecorder {
    /// Checks that every tile of `tiles` can be recorded.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a tile the recorder has no room for.
    fn fits(&self, tiles: &[u32]) -> Result<(), Error>;

    /// Records `tiles`, all of which passed [`VisitRecorder::fits`].
    fn record(&mut self, tiles: &[u32]);

    /// Makes the following records those of learner `learner`, for a stepper shared by
    /// several learners (the keepers of a team). Does nothing unless overridden
    /// ([`PerLearner`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a learner the recorder has no record for.
    fn select_learner(&mut self, learner: usize) -> Result<(), Error> {
        let _ = learner;
        Ok(())
    }
}

/// One recorder per learner, recording into the one [`VisitRecorder::select_learner`]
/// chose last (the first until then).
#[derive(Debug)]
pub struct PerLearner<'a, V> {
    recorders: &'a mut [V],
    current: usize,
}

impl<'a, V: VisitRecorder> PerLearner<'a, V> {
    /// Learner `i` records into `recorders[i]`.
    pub fn new(recorders: &'a mut [V]) -> Self {
        Self {
            recorders,
            current: 0,
        }
    }
}

impl<V: VisitRecorder> VisitRecorder for PerLearner<'_, V> {
    fn fits(&self, tiles: &[u32]) -> Result<(), Error> {
        match self.recorders.get(self.current) {
            Some(r) => r.fits(tiles),
            None => Err(Error::InvalidParameter {
                name: "visit recorders",
                expected: "one recorder per learner",
            }),
        }
    }
    fn record(&mut self, tiles: &[u32]) {
        if let Some(r) = self.recorders.get_mut(self.current) {
            r.record(tiles);
        }
    }
    fn select_learner(&mut self, learner: usize) -> Result<(), Error> {
        if learner < self.recorders.len() {
            self.current = learner;
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                name: "visit recorders",
                expected: "one recorder per learner",
            })
        }
    }
}

/// Records nothing: the [`crate::episode::Stepper`] default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoVisits;

impl VisitRecorder for NoVisits {
    fn fits(&self, _: &[u32]) -> Result<(), Error> {
        Ok(())
    }
    fn record(&mut self, _: &[u32]) {}
}

impl<B: AsRef<[u8]> + AsMut<[u8]>> VisitRecorder for VisitMap<B> {
    fn fits(&self, tiles: &[u32]) -> Result<(), Error> {
        if tiles.iter().all(|&t| (t as usize) < self.weights) {
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                name: "visit map",
                expected: "a map as large as the tile coder's table",
            })
        }
    }
    fn record(&mut self, tiles: &[u32]) {
        let bits = self.bits.as_mut();
        for &t in tiles {
            let t = t as usize;
            bits[t / 8] |= 1 << (t % 8);
        }
    }
}

impl<T: VisitRecorder + ?Sized> VisitRecorder for &mut T {
    fn fits(&self, tiles: &[u32]) -> Result<(), Error> {
        (**self).fits(tiles)
    }
    fn record(&mut self, tiles: &[u32]) {
        (**self).record(tiles)
    }
    fn select_learner(&mut self, learner: usize) -> Result<(), Error> {
        (**self).select_learner(learner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_contains_closed_ranges() {
        let b = ObservationBox::new(&[-1.0, 0.0], &[1.0, 2.0]).unwrap();
        assert!(b.contains(&[-1.0, 2.0]).unwrap());
        assert!(!b.contains(&[-1.0, 2.0 + 1e-12]).unwrap());
        assert!(!b.contains(&[-1.5, 1.0]).unwrap());
        assert!(b.contains(&[0.0]).is_err());
        assert!(b.contains(&[f64::NAN, 0.0]).is_err());
        assert!(ObservationBox::new(&[1.0], &[0.0]).is_err());
        assert!(ObservationBox::new(&[0.0], &[f64::INFINITY]).is_err());
        assert!(ObservationBox::new(&[], &[]).is_err());
        assert!(ObservationBox::new(&[0.0], &[1.0, 2.0]).is_err());
    }

    #[test]
    fn visit_bits_in_documented_order() {
        let mut m = VisitMap::new([0u8; 2], 10).unwrap();
        m.mark(&[0, 9, 3]).unwrap();
        assert_eq!(m.as_bytes(), &[0b0000_1001, 0b0000_0010]);
        assert!(m.contains(9) && m.contains(3) && !m.contains(1) && !m.contains(10));
        assert!(m.contains_all(&[0, 3, 9]) && !m.contains_all(&[0, 4]));
        assert_eq!(m.count(), 3);
        assert!(m.mark(&[1, 10]).is_err());
        assert!(!m.contains(1), "a failed mark marks nothing");
        assert!(VisitMap::new([0u8; 2], 10).unwrap().fits(&[10]).is_err());
        assert!(
            VisitMap::new([0u8, 0b100], 10).is_err(),
            "bit 10 is past the table"
        );
        assert!(VisitMap::new([0u8; 1], 10).is_err());
        assert!(VisitMap::new([0u8; 0], 0).is_err());
    }
}
