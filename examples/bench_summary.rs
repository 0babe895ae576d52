//! One-run summary of the core's hot paths (issue 7): every workload of `benches/core.rs`
//! timed with `std::time::Instant` as the median of repeated batches, with the ratio
//! against a baseline measured in the same run.
//!
//! ```text
//! cargo run --release --example bench_summary            # the table, then the experiment
//! cargo run --release --example bench_summary -- NAME N  # N calls of one workload only
//! ```
//! (`--help` describes the arguments.)
//! After the table it times the README's main job, the default Mountain Car experiment
//! (`mc_transfer`'s 8 trials × 600 target episodes, trials on every core), without its
//! report, and then each kind of row of the keepaway tables per simulated hour.
//! The second form is for instruction counts (`valgrind --tool=callgrind`), which are
//! stable on a loaded machine where wall times are not.

use clap::Parser;
use clap::builder::RangedU64ValueParser;
use clap::error::ErrorKind;
use rand_core::SeedableRng;
use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::episode::NoTransfer;
use td_transfer::keepaway::Perception;
use td_transfer::mountain_car::MountainCar3D;
use td_transfer::reading::Reading;
use td_transfer::rng::uniform_f64;
use td_transfer::tiles::{HashedTiles, JointTiling, PerVariableTiling, TileIndexer, TileMemo};
use td_transfer::transfer::{Criterion, MountainCarTransfer, TransferMethod};
use td_transfer_lab::keepaway::experiment::{Method, RunOptions, target_run, train_source};
use td_transfer_lab::mountain_car::experiment::{Settings, run_trial, source_table};
use td_transfer_lab::trials::{default_threads, run_parallel};

#[path = "../benches/support/mc3d.rs"]
#[allow(dead_code, unreachable_pub, missing_docs)]
mod mc3d;
use mc3d::Mc3dLoop;
use td_transfer::traces::{Eager, Lazy};

#[path = "../benches/support/keepaway.rs"]
#[allow(dead_code, unreachable_pub, missing_docs)]
mod keepaway;

/// [`HashedTiles`] through the trait's provided per-tiling path: the reference
/// computation (coordinate vector, then hash), as the core did before the fast path.
struct Reference(HashedTiles);

impl TileIndexer for Reference {
    fn table_size(&self) -> usize {
        self.0.table_size()
    }
    fn index(&mut self, coords: &[i64]) -> Result<u32, td_transfer::Error> {
        self.0.index(coords)
    }
}

fn mc3d_states(n: usize, seed: u64) -> Vec<[f64; 4]> {
    mc3d::mc3d_states(n, seed)
        .into_iter()
        .map(MountainCar3D::tile_inputs)
        .collect()
}

/// One call of a workload.
type Call = Box<dyn FnMut()>;
/// A workload: a name, a baseline name (or none) and the setup that returns one call.
type Work = (
    &'static str,
    Option<&'static str>,
    Box<dyn FnOnce() -> Call>,
);

/// Boxes a setup closure.
fn setup(f: impl FnOnce() -> Call + 'static) -> Box<dyn FnOnce() -> Call> {
    Box::new(f)
}

fn workloads() -> Vec<Work> {
    let mut w: Vec<Work> = Vec::new();
    let states = mc3d_states(4096, 1);
    let tiling = JointTiling::new(14).unwrap();
    for fast in [false, true] {
        let states = states.clone();
        let mut out = [0u32; 14];
        let mut i = 0usize;
        let mut fast_ix = HashedTiles::new(20).unwrap();
        let mut ref_ix = Reference(HashedTiles::new(20).unwrap());
        let name = if fast {
            "tiles/joint_4d_14_tilings_2^20"
        } else {
            "tiles/joint_4d_14_tilings_2^20 (reference)"
        };
        w.push((
            name,
            fast.then_some("tiles/joint_4d_14_tilings_2^20 (reference)"),
            setup(move || {
                Box::new(move || {
                    let s = &states[i & 4095];
                    i += 1;
                    let a = [(i % 5) as i64];
                    if fast {
                        tiling.tiles(&mut fast_ix, black_box(s), &a, &mut out)
                    } else {
                        tiling.tiles(&mut ref_ix, black_box(s), &a, &mut out)
                    }
                    .unwrap();
                    black_box(&out);
                })
            }),
        ));
    }
    for fast in [false, true] {
        let states = states.clone();
        let mut out = [0u32; 70];
        let mut i = 0usize;
        let mut fast_ix = HashedTiles::new(20).unwrap();
        let mut ref_ix = Reference(HashedTiles::new(20).unwrap());
        let name = if fast {
            "tiles/joint_4d_14_tilings_5_actions_2^20"
        } else {
            "tiles/joint_4d_14_tilings_5_actions_2^20 (reference)"
        };
        w.push((
            name,
            fast.then_some("tiles/joint_4d_14_tilings_5_actions_2^20 (reference)"),
            setup(move || {
                Box::new(move || {
                    let s = &states[i & 4095];
                    i += 1;
                    if fast {
                        tiling.action_tiles(&mut fast_ix, black_box(s), 5, &mut out)
                    } else {
                        tiling.action_tiles(&mut ref_ix, black_box(s), 5, &mut out)
                    }
                    .unwrap();
                    black_box(&out);
                })
            }),
        ));
    }
    let walk: Vec<[f64; 4]> = mc3d::mc3d_trajectory(4096, 2)
        .into_iter()
        .map(MountainCar3D::tile_inputs)
        .collect();
    for memo in [false, true] {
        let walk = walk.clone();
        let mut out = [0u32; 70];
        let mut i = 0usize;
        let mut ix = HashedTiles::new(20).unwrap();
        let mut tile_memo = TileMemo::new();
        let name = if memo {
            "tiles/mc3d_trajectory_5_actions_2^20_memo"
        } else {
            "tiles/mc3d_trajectory_5_actions_2^20"
        };
        w.push((
            name,
            memo.then_some("tiles/mc3d_trajectory_5_actions_2^20"),
            setup(move || {
                Box::new(move || {
                    let s = black_box(&walk[i & 4095]);
                    i += 1;
                    if memo {
                        ix.joint_action_tiles_memo(14, s, 5, &mut tile_memo, &mut out)
                    } else {
                        ix.joint_action_tiles(14, s, 5, &mut out)
                    }
                    .unwrap();
                    black_box(&out);
                })
            }),
        ));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let kv: Vec<[f64; 19]> = (0..1024)
        .map(|_| core::array::from_fn(|_| 40.0 * uniform_f64(&mut rng)))
        .collect();
    let per = PerVariableTiling::new(32).unwrap();
    for fast in [false, true] {
        let kv = kv.clone();
        let mut out = vec![0u32; 32 * 19];
        let mut i = 0usize;
        let mut fast_ix = HashedTiles::new(20).unwrap();
        let mut ref_ix = Reference(HashedTiles::new(20).unwrap());
        let name = if fast {
            "tiles/per_variable_1d_32_tilings_19_vars_2^20"
        } else {
            "tiles/per_variable_1d_32_tilings_19_vars_2^20 (reference)"
        };
        w.push((
            name,
            fast.then_some("tiles/per_variable_1d_32_tilings_19_vars_2^20 (reference)"),
            setup(move || {
                Box::new(move || {
                    let s = &kv[i & 1023];
                    i += 1;
                    let a = [(i % 3) as i64];
                    if fast {
                        per.tiles(&mut fast_ix, black_box(s), &a, &mut out)
                    } else {
                        per.tiles(&mut ref_ix, black_box(s), &a, &mut out)
                    }
                    .unwrap();
                    black_box(&out);
                })
            }),
        ));
    }
    for bits in [16u32, 20] {
        let eager_name: &'static str = if bits == 16 {
            "sarsa/mc3d_step_eager_2^16"
        } else {
            "sarsa/mc3d_step_eager_2^20"
        };
        let default_name: &'static str = if bits == 16 {
            "sarsa/mc3d_step_2^16"
        } else {
            "sarsa/mc3d_step_2^20"
        };
        w.push((
            eager_name,
            None,
            setup(move || {
                let mut e = Mc3dLoop::<Eager, _>::new(NoTransfer, bits);
                Box::new(move || e.step())
            }),
        ));
        w.push((
            default_name,
            Some(eager_name),
            setup(move || {
                let mut l = Mc3dLoop::<Lazy, _>::new(NoTransfer, bits);
                Box::new(move || l.step())
            }),
        ));
    }
    let src: &'static _ = Box::leak(Box::new(mc3d::source()));
    let pool: &'static _ = Box::leak(Box::new(td_transfer::mountain_car::mapping_pool()));
    let va = move || {
        MountainCarTransfer::with_capacity(
            TransferMethod::ValueAddition(Criterion::MeanQ),
            src,
            &pool[..],
        )
        .unwrap()
    };
    for cached in [false, true] {
        let states = mc3d::mc3d_states(4096, 2);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let mut out = [0.0; 5];
        let mut i = 0usize;
        let name = if cached {
            "transfer/value_addition_decision_7_mappings_cached"
        } else {
            "transfer/value_addition_decision_7_mappings_naive"
        };
        w.push((
            name,
            cached.then_some("transfer/value_addition_decision_7_mappings_naive"),
            setup(move || {
                let mut t = va();
                Box::new(move || {
                    i += 1;
                    let s = black_box(&states[i & 4095]);
                    if cached {
                        t.offsets(s, &mut rng, &mut out)
                    } else {
                        t.offsets_naive(s, &mut rng, &mut out)
                    }
                    .unwrap();
                    black_box(&out);
                })
            }),
        ));
    }
    // The source tabulated over the pool's reach, as `mc_transfer` runs it.
    let table: &'static _ = Box::leak(Box::new(source_table(src).unwrap()));
    let va_table = move || {
        MountainCarTransfer::with_capacity(
            TransferMethod::ValueAddition(Criterion::MeanQ),
            table,
            &pool[..],
        )
        .unwrap()
    };
    {
        let states = mc3d::mc3d_states(4096, 2);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let mut out = [0.0; 5];
        let mut i = 0usize;
        w.push((
            "transfer/value_addition_decision_7_mappings_value_table",
            Some("transfer/value_addition_decision_7_mappings_cached"),
            setup(move || {
                let mut t = va_table();
                Box::new(move || {
                    i += 1;
                    t.offsets(black_box(&states[i & 4095]), &mut rng, &mut out)
                        .unwrap();
                    black_box(&out);
                })
            }),
        ));
    }
    w.push((
        "sarsa/mc3d_step_value_addition_2^20",
        Some("sarsa/mc3d_step_2^20"),
        setup(move || {
            let mut l = Mc3dLoop::<Lazy, _>::new(va(), 20);
            Box::new(move || l.step())
        }),
    ));
    w.push((
        "sarsa/mc3d_step_value_addition_value_table_2^20",
        Some("sarsa/mc3d_step_value_addition_2^20"),
        setup(move || {
            let mut l = Mc3dLoop::<Lazy, _>::new(va_table(), 20);
            Box::new(move || l.step())
        }),
    ));
    w.extend(keepaway_workloads());
    w
}

/// Keepaway: one simulated second of hand-coded 4v3 under each perception (simulated
/// seconds per wall second = 10^9 / the median; server beside full), and a 6v5
/// Value-Addition decision from 3v2: naive, by the term cache and by the static term plan,
/// then the last two over the source's term table (the experiments' form).
fn keepaway_workloads() -> Vec<Work> {
    let full = "keepaway/4v3_hand_coded_one_simulated_second";
    let mut w: Vec<Work> = Vec::new();
    for (name, perception, base) in [
        (full, Perception::Full, None),
        (
            "keepaway/4v3_hand_coded_one_simulated_second_server_perception",
            Perception::Server,
            Some(full),
        ),
    ] {
        w.push((
            name,
            base,
            setup(move || {
                let mut sim = keepaway::HandCoded4v3::new(perception);
                Box::new(move || {
                    black_box(sim.one_second());
                })
            }),
        ));
    }
    let d: &'static _ = Box::leak(Box::new(keepaway::Decision6v5::new()));
    let table: &'static _ = Box::leak(Box::new(d.table()));
    let name = |form: &str| -> &'static str {
        Box::leak(
            format!("keepaway/6v5_from_3v2_value_addition_decision_100_mappings_{form}").into(),
        )
    };
    let (naive, cached, planned) = (name("naive"), name("cached"), name("planned"));
    let (table_cached, table_planned) = (name("term_table_cached"), name("term_table"));
    w.push(decision(naive, None, d, move || {
        let mut t = d.transfer();
        Box::new(move |s, rng, out| t.offsets_naive(s, rng, out).map(drop))
    }));
    w.push(decision(cached, Some(naive), d, move || {
        let mut t = d.transfer_unplanned();
        Box::new(move |s, rng, out| t.offsets(s, rng, out).map(drop))
    }));
    w.push(decision(planned, Some(cached), d, move || {
        let mut t = d.transfer();
        Box::new(move |s, rng, out| t.offsets(s, rng, out).map(drop))
    }));
    w.push(decision(table_cached, Some(cached), d, move || {
        let mut t = d.transfer_from_unplanned(table);
        Box::new(move |s, rng, out| t.offsets(s, rng, out).map(drop))
    }));
    w.push(decision(table_planned, Some(table_cached), d, move || {
        let mut t = d.transfer_from(table);
        Box::new(move |s, rng, out| t.offsets(s, rng, out).map(drop))
    }));
    w
}

/// One Value-Addition decision of a 6v5 keeper.
type Decide =
    Box<dyn FnMut(&[f64], &mut Xoshiro256PlusPlus, &mut [f64]) -> Result<(), td_transfer::Error>>;

/// A 6v5 decision workload: `make` builds the transfer and returns its decision, called
/// on the recorded positions in turn.
fn decision(
    name: &'static str,
    base: Option<&'static str>,
    d: &'static keepaway::Decision6v5,
    make: impl FnOnce() -> Decide + 'static,
) -> Work {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let mut out = [0.0; 6];
    let mut i = 0usize;
    (
        name,
        base,
        setup(move || {
            let mut decide = make();
            Box::new(move || {
                i += 1;
                decide(black_box(&d.positions[i & 1023]), &mut rng, &mut out).unwrap();
                black_box(&out);
            })
        }),
    )
}

/// Median nanoseconds per call over `batches` batches of `per_batch` calls.
fn measure(f: &mut dyn FnMut(), per_batch: usize, batches: usize) -> f64 {
    for _ in 0..per_batch {
        f();
    }
    let mut t: Vec<f64> = (0..batches)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..per_batch {
                f();
            }
            start.elapsed().as_nanos() as f64 / per_batch as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Calls per batch so that one batch takes about 2 ms.
fn calibrate(f: &mut dyn FnMut()) -> usize {
    let mut n = 16;
    loop {
        let start = Instant::now();
        for _ in 0..n {
            f();
        }
        if start.elapsed().as_micros() >= 2000 || n >= 1 << 24 {
            return n;
        }
        n *= 2;
    }
}

/// One-run summary of the core's hot paths: every workload of benches/core.rs timed as
/// the median of repeated batches (ns per call) with the ratio against its baseline, then
/// the default Mountain Car experiment's wall time.
#[derive(Debug, Parser)]
#[command(
    long_about = None,
    after_help = "With NAME and N it only makes N calls of workload NAME (for instruction counts, e.g. under valgrind --tool=callgrind), and prints nothing."
)]
struct Args {
    /// A workload of the table, e.g. sarsa/mc3d_step_2^20
    #[arg(value_name = "NAME", requires = "calls")]
    workload: Option<String>,
    /// Calls of NAME to make
    #[arg(value_name = "N", value_parser = RangedU64ValueParser::<usize>::new())]
    calls: Option<usize>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let work = workloads();
    if let (Some(name), Some(n)) = (&args.workload, args.calls) {
        let Some((_, _, make)) = work.into_iter().find(|(w, _, _)| w == name) else {
            clap::Error::raw(
                ErrorKind::InvalidValue,
                format!("no workload {name}; run without arguments to list them\n"),
            )
            .exit()
        };
        let mut f = make();
        for _ in 0..n {
            f();
        }
        return ExitCode::SUCCESS;
    }
    let mut medians: Vec<(&str, f64)> = Vec::new();
    println!("| workload | median ns/call | baseline | ratio |");
    println!("|---|---:|---|---:|");
    for (name, base, make) in work {
        let mut f = make();
        let per_batch = calibrate(f.as_mut());
        let m = measure(f.as_mut(), per_batch, 31);
        medians.push((name, m));
        let (base_name, ratio) = match base {
            Some(b) => {
                let bm = medians.iter().find(|(n, _)| *n == b).map(|x| x.1);
                (
                    b,
                    bm.map_or(String::from("-"), |bm| format!("{:.2}×", m / bm)),
                )
            }
            None => ("-", String::from("-")),
        };
        println!("| {name} | {m:.1} | {base_name} | {ratio} |");
    }
    let settings = Settings::paper(1600, 600);
    let threads = default_threads();
    let start = Instant::now();
    let trials = run_parallel(8, threads, |k| run_trial(&settings, 1, k), || {});
    let wall = start.elapsed().as_secs_f64();
    if let Some(Err(e)) = trials.iter().find(|t| t.is_err()) {
        eprintln!("a Mountain Car trial failed: {e}");
        return ExitCode::FAILURE;
    }
    println!(
        "\nexperiment/mc_transfer_default (8 trials x 600 episodes, {threads} threads): {wall:.1} s wall"
    );
    if let Err(e) = keepaway_rows() {
        eprintln!("a keepaway row failed: {e}");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}

/// The kinds of row of the keepaway Tables 3–6, one after another on one thread: wall
/// seconds per simulated target hour over the first `HOURS` hours, against the same
/// task's no-transfer row, under each perception. Sources learn 100 episodes (a row's
/// cost hardly depends on the source's training); a table's CPU time is about the sum
/// over its rows of this figure × `--max-hours` × `--trials`, plus its sources.
fn keepaway_rows() -> Result<(), td_transfer::Error> {
    const HOURS: f64 = 0.25;
    let mm = Method::MultipleMappings;
    let rows = [
        ((4, 3), None, Method::NoTransfer),
        ((4, 3), Some((3, 2)), mm),
        ((4, 3), Some((3, 2)), Method::NearestAgents),
        ((5, 4), None, Method::NoTransfer),
        ((5, 4), Some((3, 2)), mm),
        ((5, 4), Some((4, 3)), mm),
        ((6, 5), None, Method::NoTransfer),
        ((6, 5), Some((3, 2)), mm),
        ((6, 5), Some((4, 3)), mm),
        ((6, 5), Some((5, 4)), mm),
    ];
    println!(
        "\n| keepaway row ({HOURS} simulated h) | perception | wall s per simulated hour | vs no transfer |"
    );
    println!("|---|---|---:|---:|");
    let mut none = [f64::NAN; 2];
    for (target, source, method) in rows {
        for (p, perception) in Perception::ALL.iter().copied().enumerate() {
            let trained = match source {
                Some(task) => train_source(task, &[100], perception, 7)?,
                None => Vec::new(),
            };
            let src = source.map(|task| (trained[0].3.as_slice(), task));
            let options = RunOptions {
                reading: Reading::PAPER,
                perception,
            };
            let start = Instant::now();
            target_run(target, src, method, options, HOURS, 1)?;
            let per_hour = start.elapsed().as_secs_f64() / HOURS;
            let label = match source {
                Some((k, t)) => {
                    format!("{}v{} from {k}v{t} {}", target.0, target.1, method.name())
                }
                None => {
                    none[p] = per_hour;
                    format!("{}v{} no transfer", target.0, target.1)
                }
            };
            println!(
                "| {label} | {} | {per_hour:.2} | {:.2}× |",
                perception.name(),
                per_hour / none[p]
            );
        }
    }
    Ok(())
}
