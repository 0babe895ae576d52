//! Frozen source Q-functions, pools of index mappings and the transfer methods.

use crate::agent::tdt_agent;
use crate::boundary::{
    Out, free_handle, guard, handle, handle_mut, index, input, into_handle, optional_handle_mut,
    output, path, text, try_vec,
};
use crate::io;
use crate::status::{Fail, tdt_status};
use core::ffi::c_char;
use rand_core::SeedableRng;
use tdt_core::Xoshiro256PlusPlus;
use tdt_core::mapping::{ActionMapping, IndexStateMapping, InterTaskMapping, StateMapping};
use tdt_core::reading::{BestStart, Reading, Recognition, Ties};
use tdt_core::recognition::VisitMap;
use tdt_core::snapshot;
use tdt_core::transfer::{Criterion, FrozenQ, SourceQ, Transfer, TransferMethod};

/// Transfer method: no transfer (all offsets 0).
pub const TDT_METHOD_NO_TRANSFER: u32 = 0;
/// Transfer method: Q-value reuse with one mapping of the pool in every state.
pub const TDT_METHOD_Q_VALUE_REUSE: u32 = 1;
/// Transfer method: Value-Addition, mappings scored by the mean source value (the paper's).
pub const TDT_METHOD_VALUE_ADDITION_MEAN: u32 = 2;
/// Transfer method: Value-Addition, mappings scored by the maximum source value.
pub const TDT_METHOD_VALUE_ADDITION_MAX: u32 = 3;
/// Transfer method: a mapping drawn uniformly from the pool at each decision.
pub const TDT_METHOD_RANDOM_MAPPING: u32 = 4;
/// The most mappings a pool may hold.
pub const TDT_MAX_MAPPINGS: usize = 128;
/// `tdt_index_mapping::action_to` value of a target action that maps to no source action.
pub const TDT_UNMAPPED: i32 = -1;

/// A trained Q-function, frozen: it can be evaluated but does not learn. Create with
/// `tdt_source_from_bytes` or `tdt_source_from_file`, free with `tdt_source_free`. It
/// keeps what a version-2 snapshot stores for recognition: the observation box and the
/// visit map of its training (`tdt_source_can_recognize`).
#[derive(Debug)]
pub struct tdt_source {
    /// The Q-function, with its observation box when the snapshot has one.
    q: FrozenQ<Vec<f64>>,
    /// The visit map, when the snapshot has one.
    visits: Option<VisitMap<Vec<u8>>>,
}

/// A source as a transfer holds it: with or without the visit map of its training (the
/// two are different types in the core).
#[derive(Debug, Clone)]
pub(crate) enum Frozen {
    /// No visit map.
    Plain(FrozenQ<Vec<f64>>),
    /// With the visit map.
    Visited(FrozenQ<Vec<f64>, Vec<u8>>),
}

impl Frozen {
    fn q(&self) -> &dyn SourceQ {
        match self {
            Frozen::Plain(q) => q,
            Frozen::Visited(q) => q,
        }
    }
}

impl SourceQ for Frozen {
    fn num_actions(&self) -> usize {
        self.q().num_actions()
    }
    fn num_inputs(&self) -> usize {
        self.q().num_inputs()
    }
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), tdt_core::Error> {
        self.q().values(state, out)
    }
    fn is_separable(&self) -> bool {
        self.q().is_separable()
    }
    fn variable_term(
        &self,
        variable: usize,
        x: f64,
        out: &mut [f64],
    ) -> Result<(), tdt_core::Error> {
        self.q().variable_term(variable, x, out)
    }
    fn can_recognize(&self, recognition: Recognition) -> bool {
        self.q().can_recognize(recognition)
    }
    fn recognizes(&self, state: &[f64], recognition: Recognition) -> Result<bool, tdt_core::Error> {
        self.q().recognizes(state, recognition)
    }
}

/// One inter-task mapping from the target task to the source task, by variable index.
///
/// Source state variable `j` takes the value of target variable `state_from[j]`
/// (`state_from_len` must be the source's number of inputs), and target action `b` maps
/// to source action `action_to[b]`, or to none for `TDT_UNMAPPED` (`action_to_len` is
/// the target's number of actions).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct tdt_index_mapping {
    /// Target variable of each source variable.
    pub state_from: *const u32,
    /// Length of `state_from`.
    pub state_from_len: usize,
    /// Source action of each target action, or `TDT_UNMAPPED`.
    pub action_to: *const i32,
    /// Length of `action_to`.
    pub action_to_len: usize,
}

type Pool = Vec<InterTaskMapping<IndexStateMapping>>;

/// A transfer method bound to its own copy of a source Q-function and a pool of
/// mappings, with its mapping-usage statistics. Create with `tdt_transfer_new`, free with
/// `tdt_transfer_free`.
#[derive(Debug)]
pub struct tdt_transfer {
    transfer: Transfer<Frozen, Pool, IndexStateMapping>,
    rng: Xoshiro256PlusPlus,
}

impl tdt_transfer {
    /// The transfer method, for the episode runner.
    pub(crate) fn method_mut(&mut self) -> &mut Transfer<Frozen, Pool, IndexStateMapping> {
        &mut self.transfer
    }

    /// The reading Value-Addition decides under, for the tests.
    #[cfg(test)]
    pub(crate) fn transfer_reading(&self) -> Reading {
        self.transfer.reading()
    }
}

impl tdt_source {
    /// A copy of the whole source, visits included.
    pub(crate) fn frozen(&self) -> Result<Frozen, Fail> {
        Ok(match &self.visits {
            Some(v) => Frozen::Visited(self.q.clone().with_visits(v.clone())?),
            None => Frozen::Plain(self.q.clone()),
        })
    }
}

fn source_from(bytes: &[u8]) -> Result<tdt_source, Fail> {
    let info = snapshot::decode_info(bytes)?;
    let mut weights = try_vec("source weights", 0.0, info.meta.num_weights())?;
    let meta = snapshot::decode_weights(bytes, &mut weights)?;
    let mut q = FrozenQ::new(meta, weights)?;
    if let Some(b) = snapshot::decode_observation_box(bytes)? {
        q = q.with_observation_box(b)?;
    }
    let visits = if info.has_visits {
        let mut bits = try_vec("source visits", 0u8, snapshot::visits_len(&meta))?;
        snapshot::decode_visits(bytes, &mut bits)?;
        Some(VisitMap::new(bits, meta.num_weights())?)
    } else {
        None
    };
    Ok(tdt_source { q, visits })
}

/// Loads a frozen source Q-function from the snapshot in `buf` (as written by
/// `tdt_agent_save`; format version 1 or 2, whose observation box and visit map the
/// source keeps) into a new handle stored in `*out_source`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_SNAPSHOT_TRUNCATED`, `_CORRUPT`,
/// `_UNSUPPORTED_VERSION`, `_INVALID`, `TDT_STATUS_INVALID_PARAMETER` (a shape the
/// evaluator does not support), `TDT_STATUS_OUT_OF_MEMORY`. On error `*out_source` is not
/// written.
///
/// # Safety
/// `buf` must be valid for `buf_len` reads; `out_source` must be valid for one write
/// (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_source_from_bytes(
    buf: *const u8,
    buf_len: usize,
    out_source: *mut *mut tdt_source,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a valid array.
        let bytes = unsafe { input("buf", buf, buf_len) }?;
        let out = Out::new("out_source", out_source)?;
        let source = source_from(bytes)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(into_handle(source)) };
        Ok(())
    })
}

/// `tdt_source_from_bytes` from the file `path`.
///
/// Only a regular file is read, never more than its header declares: the fixed header is
/// checked first, and a file whose size is not the length the header declares is refused
/// before the rest is read.
///
/// Errors: those of `tdt_source_from_bytes`; `TDT_STATUS_IO_ERROR` (also for a path that
/// is not a regular file: a FIFO, a device, a directory; never blocks on one).
///
/// # Safety
/// `path` must be NULL or a NUL-terminated string; `out_source` must be valid for one
/// write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_source_from_file(
    path: *const c_char,
    out_source: *mut *mut tdt_source,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a NUL-terminated string.
        let path = unsafe { self::path("path", path) }?;
        let out = Out::new("out_source", out_source)?;
        let source = source_from(&io::read_snapshot(&path)?)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(into_handle(source)) };
        Ok(())
    })
}

/// Frees a source. NULL does nothing.
///
/// # Safety
/// `source` must be NULL or a handle from `tdt_source_from_bytes` / `_from_file` that was
/// not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_source_free(source: *mut tdt_source) {
    // Safety: the caller's promise is passed on.
    unsafe { free_handle(source) }
}

/// Stores the source's number of actions in `*out_actions` and of state variables in
/// `*out_inputs`.
///
/// # Safety
/// `source` must be NULL or a live handle; each output must be valid for one write (NULL
/// is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_source_shape(
    source: *const tdt_source,
    out_actions: *mut u32,
    out_inputs: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let source = unsafe { handle("source", source) }?;
        let actions = Out::new("out_actions", out_actions)?;
        let inputs = Out::new("out_inputs", out_inputs)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { actions.set(source.q.num_actions() as u32) };
        // Safety: as above.
        unsafe { inputs.set(source.q.num_inputs() as u32) };
        Ok(())
    })
}

/// Writes `Q_source(state, a)` for every source action into `out`. `state` is in the
/// variables' own units (the snapshot's tile widths scale it).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`,
/// `TDT_STATUS_NON_FINITE`.
///
/// # Safety
/// `source` must be NULL or a live handle; the arrays valid for their lengths.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_source_values(
    source: *const tdt_source,
    state: *const f64,
    state_len: usize,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let source = unsafe { handle("source", source) }?;
        // Safety: the caller promises valid arrays.
        let state = unsafe { input("state", state, state_len) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        let mut tmp = [0.0; tdt_core::sarsa::MAX_ACTIONS];
        let tmp = tmp.get_mut(..out.len()).ok_or_else(|| {
            Fail::from(tdt_core::Error::LengthMismatch {
                what: "source values",
                expected: source.q.num_actions(),
                actual: out.len(),
            })
        })?;
        source.q.values(state, tmp)?;
        out.copy_from_slice(tmp);
        Ok(())
    })
}

/// The option named by the C string `name`, of the kind `what` (`from_name` of the
/// core's enum); an unknown name fails listing the valid ones.
///
/// # Safety
/// `name` must be NULL or a NUL-terminated string.
pub(crate) unsafe fn named<T>(
    what: &str,
    name: *const c_char,
    from_name: fn(&str) -> Result<T, tdt_core::Error>,
) -> Result<T, Fail> {
    // Safety: the caller's promise is passed on.
    let given = unsafe { text(what, name) }?;
    from_name(given).map_err(|e| match e {
        tdt_core::Error::InvalidParameter { expected, .. } => Fail::new(
            tdt_status::InvalidParameter,
            format_args!("unknown {what} `{given}`: expected {expected}"),
        ),
        e => Fail::from(e),
    })
}

/// The failure of a recognition `source` holds nothing for.
fn unavailable(recognition: Recognition) -> Fail {
    let needs = match recognition {
        Recognition::InSourceBounds => {
            "an observation box (a version-2 snapshot of an agent given tdt_agent_set_observation_box)"
        }
        _ => "a visit map (a version-2 snapshot of an agent that ran tdt_agent_record_visits)",
    };
    Fail::new(
        tdt_status::RecognitionUnavailable,
        format_args!(
            "recognition `{}` needs a source with {needs}",
            recognition.name()
        ),
    )
}

/// Stores in `*out` whether `source` can decide the recognition named `recognition`
/// (`"none"`, `"in-source-bounds"`, `"visited"`): always for `"none"`; for the others
/// when its snapshot stored the observation box or the visit map.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` (an unknown name: the
/// last error lists the valid ones). On error `*out` is not written.
///
/// # Safety
/// `source` must be NULL or a live handle; `recognition` NULL or a NUL-terminated
/// string; `out` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_source_can_recognize(
    source: *const tdt_source,
    recognition: *const c_char,
    out: *mut bool,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let source = unsafe { handle("source", source) }?;
        // Safety: the caller promises a NUL-terminated string.
        let recognition = unsafe { named("recognition", recognition, Recognition::from_name) }?;
        let out = Out::new("out", out)?;
        let can = match recognition {
            Recognition::Visited => source.visits.is_some(),
            r => source.q.can_recognize(r),
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(can) };
        Ok(())
    })
}

pub(crate) fn method(method: u32, reuse_mapping: u32) -> Result<TransferMethod, Fail> {
    Ok(match method {
        TDT_METHOD_NO_TRANSFER => TransferMethod::NoTransfer,
        TDT_METHOD_Q_VALUE_REUSE => TransferMethod::QValueReuse {
            mapping: index(reuse_mapping),
        },
        TDT_METHOD_VALUE_ADDITION_MEAN => TransferMethod::ValueAddition(Criterion::MeanQ),
        TDT_METHOD_VALUE_ADDITION_MAX => TransferMethod::ValueAddition(Criterion::MaxQ),
        TDT_METHOD_RANDOM_MAPPING => TransferMethod::RandomMapping,
        _ => {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!("transfer method {method} is not a TDT_METHOD_* value"),
            ));
        }
    })
}

/// The core mapping a C description stands for.
///
/// # Safety
/// The arrays of `m` must be valid for their lengths.
pub(crate) unsafe fn mapping(
    m: &tdt_index_mapping,
    target_len: usize,
    source_actions: usize,
) -> Result<InterTaskMapping<IndexStateMapping>, Fail> {
    // Safety: the caller promises valid arrays.
    let from = unsafe { input("state_from", m.state_from, m.state_from_len) }?;
    // Safety: as above.
    let to = unsafe { input("action_to", m.action_to, m.action_to_len) }?;
    let mut from_idx = [0usize; tdt_core::qfunction::MAX_INPUTS];
    let from_idx = from_idx.get_mut(..from.len()).ok_or_else(|| {
        Fail::new(
            tdt_status::InvalidParameter,
            format_args!(
                "state_from has {} entries: at most TDT_MAX_INPUTS",
                from.len()
            ),
        )
    })?;
    for (d, &s) in from_idx.iter_mut().zip(from) {
        *d = index(s);
    }
    let mut to_opt = [None; tdt_core::sarsa::MAX_ACTIONS];
    let to_opt = to_opt.get_mut(..to.len()).ok_or_else(|| {
        Fail::new(
            tdt_status::InvalidParameter,
            format_args!(
                "action_to has {} entries: at most TDT_MAX_ACTIONS",
                to.len()
            ),
        )
    })?;
    for (d, &a) in to_opt.iter_mut().zip(to) {
        *d = match a {
            TDT_UNMAPPED => None,
            a if a >= 0 => Some(a as usize),
            a => {
                return Err(Fail::new(
                    tdt_status::UnknownAction,
                    format_args!("action_to holds {a}: a source action or TDT_UNMAPPED"),
                ));
            }
        };
    }
    let state = IndexStateMapping::new(target_len, from_idx)?;
    let action = ActionMapping::new(to.len(), source_actions, to_opt)?;
    Ok(InterTaskMapping::new(state, action))
}

/// Binds a transfer method to a copy of `source` and a pool of `n_mappings` mappings from
/// a target task with `target_state_len` state variables, and stores the new handle in
/// `*out_transfer`. `source` may be freed afterwards.
///
/// `method` is a `TDT_METHOD_*` value; `reuse_mapping` is the pool index Q-value reuse
/// uses (ignored by the other methods). `seed` seeds the handle's own generator, which
/// `TDT_METHOD_RANDOM_MAPPING` draws from when `tdt_transfer_offsets` gets no agent.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` (an unknown method, an
/// empty pool or one of more than `TDT_MAX_MAPPINGS`, mappings that disagree on the target
/// or do not fit the source, a state index `≥ target_state_len`, a reuse mapping outside
/// the pool); `TDT_STATUS_UNKNOWN_ACTION` (a source action out of range);
/// `TDT_STATUS_OUT_OF_MEMORY`. On error `*out_transfer` is not written.
///
/// # Safety
/// `source` must be NULL or a live handle; `mappings` valid for `n_mappings` reads, each
/// with arrays valid for their lengths; `out_transfer` must be valid for one write (NULL
/// is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_new(
    method: u32,
    reuse_mapping: u32,
    source: *const tdt_source,
    target_state_len: usize,
    mappings: *const tdt_index_mapping,
    n_mappings: usize,
    seed: u64,
    out_transfer: *mut *mut tdt_transfer,
) -> tdt_status {
    guard(|| {
        let method = self::method(method, reuse_mapping)?;
        // Safety: the caller promises a live handle.
        let source = unsafe { handle("source", source) }?;
        // Safety: the caller promises a valid array.
        let maps = unsafe { input("mappings", mappings, n_mappings) }?;
        let out = Out::new("out_transfer", out_transfer)?;
        if maps.len() > TDT_MAX_MAPPINGS {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!("{} mappings: at most TDT_MAX_MAPPINGS", maps.len()),
            ));
        }
        let mut pool = Vec::new();
        pool.try_reserve_exact(maps.len()).map_err(|_| {
            Fail::new(
                tdt_status::OutOfMemory,
                format_args!("cannot allocate the pool"),
            )
        })?;
        for m in maps {
            // Safety: the caller promises valid arrays in every mapping.
            pool.push(unsafe { mapping(m, target_state_len, source.q.num_actions()) }?);
        }
        let transfer = Transfer::new(method, source.frozen()?, pool)?;
        let handle = tdt_transfer {
            transfer,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(into_handle(handle)) };
        Ok(())
    })
}

/// Frees a transfer. NULL does nothing.
///
/// # Safety
/// `transfer` must be NULL or a handle from `tdt_transfer_new` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_free(transfer: *mut tdt_transfer) {
    // Safety: the caller's promise is passed on.
    unsafe { free_handle(transfer) }
}

/// Makes Value-Addition decide under the reading of Algorithm 1 named by `start`
/// (`"zero"`: Algorithm 1 as printed, or `"negative-infinity"`), `recognition` (`"none"`,
/// `"in-source-bounds"`: the mapped state lies in the source's observation box, or
/// `"visited"`: every active source tile of the mapped state was visited in the source's
/// training) and `ties` (`"first"` or `"random"`, drawn from the generator
/// `tdt_transfer_offsets` is given). A new transfer decides under
/// `"negative-infinity"`, `"none"`, `"first"` (the core's `Reading::PAPER`, justified in
/// `td_transfer::reading`). When no mapping is recognized at a state, no value is added
/// (all offsets 0, `out_mapping` −1) and no mapping is counted as chosen. The other
/// methods ignore the reading. The usage statistics continue.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` (an unknown name or
/// one that is not UTF-8: the last error names it and lists the valid ones);
/// `TDT_STATUS_RECOGNITION_UNAVAILABLE` (`"in-source-bounds"` or `"visited"` with a source
/// whose snapshot has no observation box or visit map; `tdt_source_can_recognize` tells
/// beforehand); `TDT_STATUS_OUT_OF_MEMORY`. On error the transfer is unchanged.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `start`, `recognition` and `ties` NULL or
/// NUL-terminated strings.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_set_reading(
    transfer: *mut tdt_transfer,
    start: *const c_char,
    recognition: *const c_char,
    ties: *const c_char,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let t = unsafe { handle_mut("transfer", transfer) }?;
        // Safety: the caller promises NUL-terminated strings.
        let reading = unsafe { reading_from(start, recognition, ties) }?;
        apply_reading(&mut t.transfer, reading)
    })
}

/// The reading named by three C strings.
///
/// # Safety
/// Each pointer NULL or a NUL-terminated string.
pub(crate) unsafe fn reading_from(
    start: *const c_char,
    recognition: *const c_char,
    ties: *const c_char,
) -> Result<Reading, Fail> {
    // Safety: the caller's promise is passed on.
    unsafe {
        Ok(Reading {
            start: named("start", start, BestStart::from_name)?,
            recognition: named("recognition", recognition, Recognition::from_name)?,
            ties: named("ties", ties, Ties::from_name)?,
        })
    }
}

/// Sets `reading` on a transfer over a C source, or fails with the status of a
/// recognition the source holds nothing for; on error the transfer is unchanged.
pub(crate) fn apply_reading<P, S>(
    transfer: &mut Transfer<Frozen, P, S>,
    reading: Reading,
) -> Result<(), Fail>
where
    P: AsRef<[InterTaskMapping<S>]>,
    S: StateMapping,
{
    if !transfer.source().can_recognize(reading.recognition) {
        return Err(unavailable(reading.recognition));
    }
    transfer.set_reading(reading)?;
    Ok(())
}

/// Writes the offsets for the target state `state` (in its own units) into `out`, one per
/// target action, to be passed to `tdt_agent_start_episode` / `_step` /
/// `_truncate_episode`, and records the choice in the usage statistics. When
/// `out_mapping` is not NULL it receives the pool index used, or −1 for no transfer (and
/// for a state at which no mapping was recognized, `tdt_transfer_set_reading`).
///
/// `agent` is NULL or the agent that will use the offsets: `TDT_METHOD_RANDOM_MAPPING`
/// then draws from the agent's generator (as the Rust experiments do, so a run is
/// reproducible from the agent's seed alone), otherwise from the transfer's own.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`,
/// `TDT_STATUS_NON_FINITE`. On error nothing is written or recorded.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `agent` NULL or a live handle; the arrays
/// valid for their lengths; `out_mapping` NULL (not wanted) or valid for one write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_offsets(
    transfer: *mut tdt_transfer,
    agent: *mut tdt_agent,
    state: *const f64,
    state_len: usize,
    out: *mut f64,
    out_len: usize,
    out_mapping: *mut i32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let t = unsafe { handle_mut("transfer", transfer) }?;
        // Safety: the caller promises NULL or a live handle.
        let agent = unsafe { optional_handle_mut("agent", agent) }?;
        // Safety: the caller promises valid arrays.
        let state = unsafe { input("state", state, state_len) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        let out_mapping = if out_mapping.is_null() {
            None
        } else {
            Some(Out::new("out_mapping", out_mapping)?)
        };
        let rng = match agent {
            Some(a) => &mut a.rng,
            None => &mut t.rng,
        };
        let mut tmp = [0.0; tdt_core::sarsa::MAX_ACTIONS];
        let tmp = tmp.get_mut(..out.len()).ok_or_else(|| {
            Fail::from(tdt_core::Error::LengthMismatch {
                what: "offsets",
                expected: t.transfer.pool()[0].action.target_actions(),
                actual: out.len(),
            })
        })?;
        let used = t.transfer.offsets(state, rng, tmp)?;
        out.copy_from_slice(tmp);
        if let Some(o) = out_mapping {
            // Safety: checked by `Out::new`; valid by the caller's promise.
            unsafe { o.set(used.map_or(-1, |m| m as i32)) };
        }
        Ok(())
    })
}

/// Stores the number of mappings in the pool in `*out`.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_num_mappings(
    transfer: *const tdt_transfer,
    out: *mut usize,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { usage_getter(transfer, out, |t| Ok(t.transfer.usage().mappings())) }
}

/// Stores the number of decisions recorded (calls of `tdt_transfer_offsets` that used a
/// mapping, or under a recognition found none recognized) in `*out`.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_usage_decisions(
    transfer: *const tdt_transfer,
    out: *mut u64,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { usage_getter(transfer, out, |t| Ok(t.transfer.usage().decisions())) }
}

/// Stores in `*out` the number of decisions at which no mapping was recognized, so that
/// nothing was added (0 unless the reading's recognition is not `"none"`,
/// `tdt_transfer_set_reading`).
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_usage_unrecognized(
    transfer: *const tdt_transfer,
    out: *mut u64,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { usage_getter(transfer, out, |t| Ok(t.transfer.usage().unrecognized())) }
}

fn check_mapping(t: &tdt_transfer, mapping: usize) -> Result<(), Fail> {
    let n = t.transfer.usage().mappings();
    if mapping < n {
        Ok(())
    } else {
        Err(Fail::new(
            tdt_status::InvalidParameter,
            format_args!("mapping {mapping} is outside the pool of {n}"),
        ))
    }
}

/// Stores in `*out` how many decisions chose mapping `mapping`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (outside the pool).
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_usage_chosen(
    transfer: *const tdt_transfer,
    mapping: usize,
    out: *mut u64,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe {
        usage_getter(transfer, out, |t| {
            check_mapping(t, mapping)?;
            Ok(t.transfer.usage().chosen(mapping))
        })
    }
}

/// Stores in `*out` the share of decisions, in `[0, 1]`, that chose mapping `mapping` (0
/// before any decision).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (outside the pool).
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_usage_share(
    transfer: *const tdt_transfer,
    mapping: usize,
    out: *mut f64,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe {
        usage_getter(transfer, out, |t| {
            check_mapping(t, mapping)?;
            Ok(t.transfer.usage().share(mapping))
        })
    }
}

/// Writes into `out` (the target state's length) the mean target state over the decisions
/// that chose mapping `mapping`, and stores in `*out_chosen` whether it was ever chosen
/// (if not, `out` is left alone).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (outside the pool),
/// `TDT_STATUS_LENGTH_MISMATCH`.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` valid for `out_len` writes;
/// `out_chosen` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_transfer_usage_mean_state(
    transfer: *const tdt_transfer,
    mapping: usize,
    out: *mut f64,
    out_len: usize,
    out_chosen: *mut bool,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let t = unsafe { handle("transfer", transfer) }?;
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out", out, out_len) }?;
        let chosen = Out::new("out_chosen", out_chosen)?;
        check_mapping(t, mapping)?;
        let was = t.transfer.usage().mean_state(mapping, out)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { chosen.set(was) };
        Ok(())
    })
}

/// Reads one value of a live transfer into `out`.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
unsafe fn usage_getter<T>(
    transfer: *const tdt_transfer,
    out: *mut T,
    read: impl FnOnce(&tdt_transfer) -> Result<T, Fail>,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let t = unsafe { handle("transfer", transfer) }?;
        let out = Out::new("out", out)?;
        let value = read(t)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(value) };
        Ok(())
    })
}
