//! The readings of Algorithm 1 where the paper leaves a choice open: where the best score
//! starts, which mappings count as recognized, and how ties are broken.
//!
//! Algorithm 1 (Fachantidis et al., SETN 2014) starts `bestMeanQValue` at 0 and keeps a
//! mapping only when its mean is strictly greater; the text under it says the best
//! mapping is found "from instances that are recognized in the target task" without
//! defining recognition; and nothing says what happens when two mappings score the same.
//! Each choice can decide a verdict (`docs/mc-sensitivity.md` measures all of them on
//! Mountain Car), so a [`Reading`] names all three and every experiment reports the one it
//! used.
//!
//! # The decision under a reading
//! For a target state, in pool order: a mapping is a *candidate* when its mapped source
//! state is recognized ([`Recognition`]); its score is the criterion's value
//! ([`crate::transfer::Criterion`]). The best score starts at [`BestStart`] and a
//! candidate replaces it only when strictly greater. Then:
//! - if some candidate beat the start, the best is chosen; when `k > 1` candidates share
//!   the best score, [`Ties::First`] keeps the earliest and [`Ties::Random`] draws one
//!   with a single [`crate::rng::uniform_below`]`(k)` (the `j`-th of them in pool order
//!   for a draw of `j`) from the agent's stream;
//! - if candidates exist but none beat the start (only possible from
//!   [`BestStart::Zero`]: every score ≤ 0), the first candidate is used, as Algorithm 1's
//!   `bestMapping ← 0` keeps the first mapping of a 0-based pool;
//! - if no mapping is recognized, no value is added (all offsets 0, no mapping recorded
//!   as chosen: [`crate::transfer::MappingUsage::unrecognized`] counts these decisions).
//!
//! # The default, [`Reading::PAPER`]
//! Start at −∞, recognize every mapping, first of ties. The paper's own results rule out
//! the printed start for Mountain Car: every Mountain Car value is negative, so a start at
//! 0 would keep the first mapping in nearly every decision, while the paper's Table 2
//! spreads the choices over the pool (mapping 4: 40.2 %). No recognition is what the
//! pseudo-code does (lines 4–12 consider every mapping); the sentence about recognized
//! instances is the only hint of a guard, and the two guards here are readings of it.
//! First of ties is what the strict `>` of line 10 does in pool order. With this default
//! the experiments give the same numbers as before the readings existed.
//!
//! Algorithm 1 indexes mappings from 1 and starts `bestMapping` at 0, which a 1-based
//! reading would take for "no mapping": then a start at 0 adds nothing whenever every
//! score is ≤ 0, and Mountain Car becomes plain Sarsa(λ) exactly. That reading is not
//! offered, since it is no transfer.

use crate::error::Error;

/// Where Value-Addition's best score starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BestStart {
    /// At 0, as Algorithm 1 line 2 prints it ("zero").
    Zero,
    /// At −∞: the best-scoring candidate always wins ("negative-infinity").
    NegativeInfinity,
}

/// Which mappings Value-Addition considers at a target state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recognition {
    /// Every mapping ("none": no recognition test).
    None,
    /// Mappings whose mapped source state lies inside the source task's declared
    /// observation box ("in-source-bounds"; needs a source with a
    /// [`crate::recognition::ObservationBox`]).
    InSourceBounds,
    /// Mappings every active source tile of whose mapped state, for every source action,
    /// was visited during source training ("visited"; needs a source with a
    /// [`crate::recognition::VisitMap`]). A tile the source never trained holds its initial
    /// value, and its "knowledge" is that value.
    Visited,
}

/// How Value-Addition breaks a tie between candidates with the same best score.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ties {
    /// The earliest in pool order ("first").
    First,
    /// One drawn uniformly from the agent's stream ("random"; see the
    /// [module docs](self#the-decision-under-a-reading)).
    Random,
}

/// The three choices together; see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reading {
    /// Where the best score starts.
    pub start: BestStart,
    /// Which mappings are candidates.
    pub recognition: Recognition,
    /// How ties are broken.
    pub ties: Ties,
}

impl Reading {
    /// The default: −∞ start, every mapping, first of ties (justified in the
    /// [module docs](self#the-default-readingpaper)).
    pub const PAPER: Reading = Reading {
        start: BestStart::NegativeInfinity,
        recognition: Recognition::None,
        ties: Ties::First,
    };

    /// Algorithm 1 as printed: start at 0, every mapping, first of ties.
    pub const LITERAL: Reading = Reading {
        start: BestStart::Zero,
        recognition: Recognition::None,
        ties: Ties::First,
    };
}

impl Default for Reading {
    fn default() -> Self {
        Reading::PAPER
    }
}

/// Names and parsing for the option enums: `name` is what command lines, the C ABI, the
/// wasm build and output files use.
macro_rules! named {
    ($ty:ident, $what:literal, $valid:literal, $($variant:ident => $name:literal),+) => {
        impl $ty {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$ty] = &[$($ty::$variant),+];

            /// The variant's name.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }

            /// The variant named `name`.
            ///
            /// # Errors
            #[doc = concat!("[`Error::InvalidParameter`] listing the valid names (", $valid, ").")]
            pub fn from_name(name: &str) -> Result<Self, Error> {
                match name {
                    $($name => Ok($ty::$variant),)+
                    _ => Err(Error::InvalidParameter {
                        name: $what,
                        expected: concat!("one of ", $valid),
                    }),
                }
            }
        }
    };
}

named!(BestStart, "start", "zero, negative-infinity",
    Zero => "zero", NegativeInfinity => "negative-infinity");
named!(Recognition, "recognition", "none, in-source-bounds, visited",
    None => "none", InSourceBounds => "in-source-bounds", Visited => "visited");
named!(Ties, "ties", "first, random", First => "first", Random => "random");

/// One Value-Addition decision under a reading: fed every mapping in pool order, it keeps
/// the best candidate's source values as the scan goes (so the default reading computes
/// nothing twice) and every score for a random tie-break.
pub(crate) struct Scan<const M: usize> {
    best: f64,
    best_i: Option<usize>,
    first: Option<usize>,
    ties: usize,
    /// Score of each mapping, NaN for one not recognized (NaN equals nothing).
    scores: [f64; M],
}

/// What a [`Scan`] decided.
pub(crate) enum Chosen {
    /// The candidate whose values the scan kept.
    Best(usize),
    /// Another mapping (a random tie-break or the zero start's fallback): its values must
    /// be computed again.
    Other(usize),
    /// No mapping recognized: nothing is added.
    Nothing,
}

impl<const M: usize> Scan<M> {
    pub(crate) fn new(start: BestStart) -> Self {
        Self {
            best: match start {
                BestStart::Zero => 0.0,
                BestStart::NegativeInfinity => f64::NEG_INFINITY,
            },
            best_i: None,
            first: None,
            ties: 0,
            scores: [f64::NAN; M],
        }
    }

    /// Offers mapping `i` (< `M`, in increasing order) with its score, `None` when not
    /// recognized. Returns whether it is the new best, whose values the caller keeps.
    pub(crate) fn offer(&mut self, i: usize, score: Option<f64>) -> bool {
        let Some(score) = score else {
            return false;
        };
        self.scores[i] = score;
        self.first.get_or_insert(i);
        if score > self.best {
            self.best = score;
            self.best_i = Some(i);
            self.ties = 1;
            true
        } else {
            if self.best_i.is_some() && score == self.best {
                self.ties += 1;
            }
            false
        }
    }

    /// The decision; `draw(k)` is asked for a uniform index below `k` only for a random
    /// tie-break between `k > 1` candidates.
    pub(crate) fn finish(&self, ties: Ties, draw: impl FnOnce(u64) -> u64) -> Chosen {
        match (self.best_i, self.first) {
            (Some(best), _) if ties == Ties::First || self.ties < 2 => Chosen::Best(best),
            (Some(best), _) => {
                let j = draw(self.ties as u64) as usize;
                let i = self
                    .scores
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| **s == self.best)
                    .nth(j)
                    .map_or(best, |(i, _)| i);
                if i == best {
                    Chosen::Best(best)
                } else {
                    Chosen::Other(i)
                }
            }
            (None, Some(first)) => Chosen::Other(first),
            (None, None) => Chosen::Nothing,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_list_the_valid_ones() {
        for s in BestStart::ALL {
            assert_eq!(BestStart::from_name(s.name()), Ok(*s));
        }
        for r in Recognition::ALL {
            assert_eq!(Recognition::from_name(r.name()), Ok(*r));
        }
        for t in Ties::ALL {
            assert_eq!(Ties::from_name(t.name()), Ok(*t));
        }
        assert_eq!(
            Recognition::from_name("seen"),
            Err(Error::InvalidParameter {
                name: "recognition",
                expected: "one of none, in-source-bounds, visited"
            })
        );
        assert!(BestStart::from_name("0").is_err() && Ties::from_name("").is_err());
    }

    fn scan(start: BestStart, scores: &[Option<f64>]) -> Scan<8> {
        let mut s = Scan::new(start);
        for (i, &x) in scores.iter().enumerate() {
            s.offer(i, x);
        }
        s
    }

    fn chosen(c: Chosen) -> (char, Option<usize>) {
        match c {
            Chosen::Best(i) => ('b', Some(i)),
            Chosen::Other(i) => ('o', Some(i)),
            Chosen::Nothing => ('n', None),
        }
    }

    #[test]
    fn the_start_decides_with_negative_scores() {
        let s = [Some(-3.0), Some(-1.0), Some(-2.0)];
        let no_draw = |_| unreachable!("no tie");
        let neg = scan(BestStart::NegativeInfinity, &s).finish(Ties::First, no_draw);
        assert_eq!(chosen(neg), ('b', Some(1)));
        let zero = scan(BestStart::Zero, &s).finish(Ties::First, no_draw);
        assert_eq!(
            chosen(zero),
            ('o', Some(0)),
            "nothing beats 0: the first mapping"
        );
        let unrecognized_first = [None, Some(-1.0), Some(0.5)];
        let z = scan(BestStart::Zero, &unrecognized_first).finish(Ties::First, no_draw);
        assert_eq!(chosen(z), ('b', Some(2)));
        let z = scan(BestStart::Zero, &unrecognized_first[..2]).finish(Ties::First, no_draw);
        assert_eq!(
            chosen(z),
            ('o', Some(1)),
            "the first candidate, not mapping 0"
        );
        let none = scan(BestStart::NegativeInfinity, &[None, None]).finish(Ties::Random, no_draw);
        assert_eq!(chosen(none), ('n', None));
    }

    #[test]
    fn random_ties_draw_among_the_tied_in_pool_order() {
        let s = [Some(1.0), Some(2.0), None, Some(2.0), Some(0.5), Some(2.0)];
        let sc = scan(BestStart::NegativeInfinity, &s);
        assert_eq!(
            chosen(sc.finish(Ties::First, |_| unreachable!())),
            ('b', Some(1))
        );
        for (j, want) in [
            (0, ('b', Some(1))),
            (1, ('o', Some(3))),
            (2, ('o', Some(5))),
        ] {
            let got = sc.finish(Ties::Random, |k| {
                assert_eq!(k, 3);
                j
            });
            assert_eq!(chosen(got), want);
        }
        // A tie that a later, higher score breaks draws nothing.
        let s = [Some(1.0), Some(1.0), Some(3.0)];
        let got = scan(BestStart::Zero, &s).finish(Ties::Random, |_| unreachable!());
        assert_eq!(chosen(got), ('b', Some(2)));
        // Scores equal to the zero start do not beat it, so they are not ties either.
        let s = [Some(0.0), Some(0.0)];
        let got = scan(BestStart::Zero, &s).finish(Ties::Random, |_| unreachable!());
        assert_eq!(chosen(got), ('o', Some(0)));
    }
}
