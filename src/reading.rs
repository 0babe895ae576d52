//! Value-Addition's readings ([`td_transfer::reading`]) on the std side: the command-line
//! options every experiment takes and their form in record files.
//!
//! Record headers carry `start`, `recognition` and `ties` by name only when they differ
//! from [`Reading::PAPER`], so files of the default reading read (and fingerprint) as they
//! did before the readings existed.

use clap::Args;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use td_transfer::reading::{BestStart, Reading, Recognition, Ties};

/// A reading option known by its name.
pub trait Named: Sized + Copy + PartialEq + 'static {
    /// The name.
    fn name(self) -> &'static str;
    /// Parses a name.
    ///
    /// # Errors
    /// The core's [`td_transfer::Error::InvalidParameter`] listing the valid names.
    fn parse(name: &str) -> Result<Self, td_transfer::Error>;
}

macro_rules! named {
    ($($ty:ty),+) => {$(
        impl Named for $ty {
            fn name(self) -> &'static str {
                <$ty>::name(self)
            }
            fn parse(name: &str) -> Result<Self, td_transfer::Error> {
                <$ty>::from_name(name)
            }
        }
    )+};
}
named!(
    BestStart,
    Recognition,
    Ties,
    td_transfer::keepaway::Perception
);

/// A clap value parser for a [`Named`] option: the error lists the valid names.
///
/// # Errors
/// The message of [`Named::parse`].
pub fn parse_named<T: Named>(name: &str) -> Result<T, String> {
    T::parse(name).map_err(|e| e.to_string())
}

/// The reading options of an experiment's command line.
#[derive(Debug, Clone, Copy, Args)]
pub struct ReadingArgs {
    /// Where Value-Addition's best score starts: zero (Algorithm 1 as printed) or
    /// negative-infinity
    #[arg(long, value_name = "NAME", default_value = "negative-infinity",
          value_parser = parse_named::<BestStart>)]
    pub start: BestStart,
    /// Which mappings Value-Addition considers: none (every mapping), in-source-bounds
    /// (the mapped state inside the source task's box) or visited (every source tile of
    /// the mapped state visited in source training)
    #[arg(long, value_name = "NAME", default_value = "none",
          value_parser = parse_named::<Recognition>)]
    pub recognition: Recognition,
    /// How Value-Addition breaks ties: first (earliest in the pool) or random (drawn from
    /// the agent's stream)
    #[arg(long, value_name = "NAME", default_value = "first", value_parser = parse_named::<Ties>)]
    pub ties: Ties,
}

impl ReadingArgs {
    /// The reading.
    pub fn reading(&self) -> Reading {
        Reading {
            start: self.start,
            recognition: self.recognition,
            ties: self.ties,
        }
    }
}

/// A reading as three named header fields.
#[derive(Serialize, Deserialize)]
struct Fields {
    #[serde(
        default = "paper_start",
        skip_serializing_if = "is_paper_start",
        with = "by_name"
    )]
    start: BestStart,
    #[serde(
        default = "paper_recognition",
        skip_serializing_if = "is_paper_recognition",
        with = "by_name"
    )]
    recognition: Recognition,
    #[serde(
        default = "paper_ties",
        skip_serializing_if = "is_paper_ties",
        with = "by_name"
    )]
    ties: Ties,
}

fn paper_start() -> BestStart {
    Reading::PAPER.start
}
fn paper_recognition() -> Recognition {
    Reading::PAPER.recognition
}
fn paper_ties() -> Ties {
    Reading::PAPER.ties
}
fn is_paper_start(s: &BestStart) -> bool {
    *s == Reading::PAPER.start
}
fn is_paper_recognition(r: &Recognition) -> bool {
    *r == Reading::PAPER.recognition
}
fn is_paper_ties(t: &Ties) -> bool {
    *t == Reading::PAPER.ties
}

/// Serde of a [`Named`] option as its name: `#[serde(with = "crate::reading::by_name")]`.
pub(crate) mod by_name {
    use super::*;

    pub(crate) fn serialize<T: Named, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(v.name())
    }

    pub(crate) fn deserialize<'de, T: Named, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        let name = String::deserialize(d)?;
        T::parse(&name).map_err(serde::de::Error::custom)
    }
}

/// Serde of a [`Reading`] as the flattened header fields `start`, `recognition`, `ties`,
/// each left out when it is [`Reading::PAPER`]'s: use with
/// `#[serde(flatten, with = "crate::reading::header")]`.
pub mod header {
    use super::*;

    /// Writes the fields that differ from the default.
    ///
    /// # Errors
    /// The serializer's.
    pub fn serialize<S: Serializer>(r: &Reading, s: S) -> Result<S::Ok, S::Error> {
        Fields {
            start: r.start,
            recognition: r.recognition,
            ties: r.ties,
        }
        .serialize(s)
    }

    /// Reads the fields, missing ones as the default's.
    ///
    /// # Errors
    /// An unknown name, with the valid ones.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Reading, D::Error> {
        let f = Fields::deserialize(d)?;
        Ok(Reading {
            start: f.start,
            recognition: f.recognition,
            ties: f.ties,
        })
    }
}

/// The reading in one line, e.g. `start negative-infinity, recognition none, ties first`.
pub fn describe(r: Reading) -> String {
    format!(
        "start {}, recognition {}, ties {}",
        r.start.name(),
        r.recognition.name(),
        r.ties.name()
    )
}
