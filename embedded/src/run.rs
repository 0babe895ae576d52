//! The configuration and the run, shared by the board and the host build: nothing here
//! depends on the target, so both print the same lines for the same seed.

use core::fmt::Write;
use rand_core::SeedableRng;
use td_transfer::episode::{Episodes, NoTransfer, Stepper};
use td_transfer::mountain_car::{MountainCar2D, MountainCar3D, mapping_pool};
use td_transfer::rng::derive_seed;
use td_transfer::tiles::HashedTiles;
use td_transfer::transfer::{Criterion, FrozenQ, MountainCarTransfer, TransferMethod};
use td_transfer::{Error, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};

/// Bits of the weight tables the storage holds: `2^STORAGE_BITS` weights per task.
pub const STORAGE_BITS: u32 = 12;
/// Bits of the hashed tile tables: `2^TABLE_BITS` weights per task.
#[cfg(not(feature = "bad-config"))]
pub const TABLE_BITS: u32 = STORAGE_BITS;
/// One bit too many for the storage (the `bad-config` feature).
#[cfg(feature = "bad-config")]
pub const TABLE_BITS: u32 = STORAGE_BITS + 1;
/// Weights the storage holds per task.
pub const TABLE: usize = 1 << STORAGE_BITS;
/// Tilings of both tasks (`TDT_TILINGS` at build time, default the paper's 14).
pub const TILINGS: u32 = parse_or(option_env!("TDT_TILINGS"), 14) as u32;
/// Episodes of source (MC2D) training (`TDT_SOURCE_EPISODES` at build time, default 30).
pub const SOURCE_EPISODES: usize = parse_or(option_env!("TDT_SOURCE_EPISODES"), 30);
/// Episodes of target (MC3D) learning with Value-Addition (`TDT_TARGET_EPISODES` at build
/// time, default 20).
pub const TARGET_EPISODES: usize = parse_or(option_env!("TDT_TARGET_EPISODES"), 20);

/// The decimal number in `s`, or `default` when it is absent or not a number.
const fn parse_or(s: Option<&str>, default: usize) -> usize {
    let Some(s) = s else { return default };
    let b = s.as_bytes();
    if b.is_empty() {
        return default;
    }
    let mut i = 0;
    let mut n = 0usize;
    while i < b.len() {
        if !b[i].is_ascii_digit() {
            return default;
        }
        n = n * 10 + (b[i] - b'0') as usize;
        i += 1;
    }
    n
}
/// The longest episode, in steps (`TDT_MAX_STEPS` at build time, default the paper's cap
/// of 5000; `embedded/softfloat.sh` shortens it to profile a few hundred steps).
pub const MAX_STEPS: u32 = parse_or(
    option_env!("TDT_MAX_STEPS"),
    td_transfer::mountain_car::PAPER_MAX_STEPS as usize,
) as u32;
/// The seed of the run; the source learns from `derive_seed(SEED, 0)`, the target from
/// `derive_seed(SEED, 1)`.
pub const SEED: u64 = 2014;
/// Capacity of the lazy eligibility traces, in (tile, decision) entries: exactly what
/// `SarsaLambda::new` requires, the trace lifetime (90 updates for λ = 0.95, γ = 1 and a
/// minimum trace of 0.01) times the tiles set per step (one per tiling). Less is the
/// core's typed error; more is stack for nothing (each entry is 8 bytes).
pub const TRACE_CAP: usize = 90 * TILINGS as usize;

/// The learner of both tasks, over the caller's weight and position tables.
type Agent<'a> = SarsaLambda<&'a mut [f64], &'a mut [u32], TRACE_CAP>;

const SRC_TILES: usize = MountainCar2D::ACTIONS * TILINGS as usize;
const TGT_TILES: usize = MountainCar3D::ACTIONS * TILINGS as usize;

/// The caller's storage: two weight tables and one trace-position table, shared by the
/// source's training and the target's learning (the source agent is gone once frozen).
#[derive(Debug)]
pub struct Storage {
    /// The source's weights: trained, then frozen.
    pub source: [f64; TABLE],
    /// The target's weights.
    pub target: [f64; TABLE],
    /// The lazy traces' per-weight positions.
    pub positions: [u32; TABLE],
}

impl Storage {
    /// Zeroed storage (fit for a `static`).
    pub const fn new() -> Self {
        Self {
            source: [0.0; TABLE],
            target: [0.0; TABLE],
            positions: [0; TABLE],
        }
    }
}

/// FNV-1a over the bytes of every weight: equal digests, equal weights bit for bit.
fn digest(weights: &[f64]) -> u64 {
    weights.iter().fold(0xCBF2_9CE4_8422_2325, |h, w| {
        w.to_bits()
            .to_le_bytes()
            .iter()
            .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3))
    })
}

/// The storage's `2^bits` prefix, or the typed error when it does not fit.
fn table<T>(storage: &mut [T], bits: u32) -> Result<&mut [T], Error> {
    let n = 1usize.checked_shl(bits).unwrap_or(usize::MAX);
    storage.get_mut(..n).ok_or(Error::InvalidParameter {
        name: "table bits",
        expected: "a weight table that fits the board's storage (at most 2^12 weights)",
    })
}

/// The agent that `SarsaLambda::new` wrote into `built`, borrowed where it lies, or its
/// error.
///
/// The learner is about 18 KiB on the board (the 1260-entry trace ring and the two
/// per-step tables of the lazy traces); `SarsaLambda::new(..)?` would move it out of the
/// `Result` into a second stack slot of the same size, and that copy is what kept tables
/// of 2^12 weights (80 KiB of statics) from fitting beside the stack in 128 KiB.
fn in_place<T>(built: &mut Result<T, Error>) -> Result<&mut T, Error> {
    built.as_mut().map_err(|e| *e)
}

/// Trains the source agent on MC2D in `storage.source`, reporting its episode lengths.
#[inline(never)]
fn train_source<O: Write>(
    storage: &mut Storage,
    out: &mut O,
) -> Result<td_transfer::qfunction::QMeta, Error> {
    let io = |_| Error::InvalidParameter {
        name: "output",
        expected: "a writable console",
    };
    let mut features = MountainCar2D::features(TILINGS, HashedTiles::new(TABLE_BITS)?)?;
    let meta = features.meta();
    let config = SarsaConfig::new(MountainCar2D::ACTIONS, TILINGS as usize);
    let mut built: Result<Agent<'_>, Error> = SarsaLambda::new(
        config,
        table(&mut storage.source, TABLE_BITS)?,
        table(&mut storage.positions, TABLE_BITS)?,
    );
    let agent = in_place(&mut built)?;
    let mut env = MountainCar2D::new(MAX_STEPS)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(derive_seed(SEED, 0));
    let mut stepper = Stepper::new([0u32; SRC_TILES], [0.0; MountainCar2D::ACTIONS]);
    let mut episodes = Episodes::new();
    write!(out, "source:").map_err(io)?;
    for _ in 0..SOURCE_EPISODES {
        let n = episodes.run(
            &mut env,
            agent,
            &mut stepper,
            &mut features,
            &mut NoTransfer,
            &mut rng,
        )?;
        write!(out, " {n}").map_err(io)?;
    }
    writeln!(out).map_err(io)?;
    Ok(meta)
}

/// Runs the whole configuration, writing its report line by line to `out`.
///
/// # Errors
/// Any error of the core (a table too large for `storage`, a trace capacity exceeded, …);
/// a write error of `out` as [`Error::InvalidParameter`].
pub fn run<O: Write>(storage: &mut Storage, out: &mut O) -> Result<(), Error> {
    let io = |_| Error::InvalidParameter {
        name: "output",
        expected: "a writable console",
    };
    writeln!(
        out,
        "config: tables 2^{TABLE_BITS}, {TILINGS} tilings, source MC2D {SOURCE_EPISODES} episodes, \
         target MC3D {TARGET_EPISODES} episodes, value-addition-mean over 7 mappings, seed {SEED}"
    )
    .map_err(io)?;

    // The source: Sarsa(λ) on MC2D, then frozen. Each phase has its own frame, so the
    // two agents are never on the stack together.
    let meta = train_source(storage, out)?;

    learn_target(storage, meta, out)
}

/// Learns MC3D with Value-Addition (mean-Q) over the 7 mappings from the frozen source in
/// `storage.source`, reporting episode lengths, mapping usage and a weight digest.
#[inline(never)]
fn learn_target<O: Write>(
    storage: &mut Storage,
    meta: td_transfer::qfunction::QMeta,
    out: &mut O,
) -> Result<(), Error> {
    let io = |_| Error::InvalidParameter {
        name: "output",
        expected: "a writable console",
    };
    let source = FrozenQ::new(meta, table(&mut storage.source, TABLE_BITS)?)?;
    writeln!(out, "source digest: {:016x}", digest(source.weights())).map_err(io)?;
    let pool = mapping_pool();
    let mut transfer: MountainCarTransfer<_, _> = MountainCarTransfer::with_capacity(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        &source,
        &pool,
    )?;
    let mut config = SarsaConfig::new(MountainCar3D::ACTIONS, TILINGS as usize);
    config.alpha = 0.2;
    let mut built: Result<Agent<'_>, Error> = SarsaLambda::new(
        config,
        table(&mut storage.target, TABLE_BITS)?,
        table(&mut storage.positions, TABLE_BITS)?,
    );
    let agent = in_place(&mut built)?;
    let mut features = MountainCar3D::features(TILINGS, HashedTiles::new(TABLE_BITS)?)?;
    let mut env = MountainCar3D::new(MAX_STEPS)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(derive_seed(SEED, 1));
    let mut stepper = Stepper::new([0u32; TGT_TILES], [0.0; MountainCar3D::ACTIONS]);
    let mut episodes = Episodes::new();
    write!(out, "target:").map_err(io)?;
    for _ in 0..TARGET_EPISODES {
        let n = episodes.run(
            &mut env,
            agent,
            &mut stepper,
            &mut features,
            &mut transfer,
            &mut rng,
        )?;
        write!(out, " {n}").map_err(io)?;
    }
    writeln!(out).map_err(io)?;
    let usage = transfer.usage();
    write!(out, "usage: {} decisions, chosen", usage.decisions()).map_err(io)?;
    for i in 0..usage.mappings() {
        write!(out, " {}", usage.chosen(i)).map_err(io)?;
    }
    writeln!(out).map_err(io)?;
    writeln!(
        out,
        "target digest: {:016x}",
        digest(agent.q_function().weights())
    )
    .map_err(io)?;
    Ok(())
}
