//! Snapshot files: a trained agent's weights survive save and load bit for bit, damaged
//! or missing files give typed errors, and atomic writes leave nothing behind.

use std::error::Error as _;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use rand_core::SeedableRng;
use td_transfer::episode::NoTransfer;
use td_transfer::mountain_car::{MountainCar2D, POSITION_TILE_WIDTH, VELOCITY_TILE_WIDTH};
use td_transfer::qfunction::{QMeta, TileLayout};
use td_transfer::reading::Recognition;
use td_transfer::recognition::{NoVisits, VisitMap, VisitRecorder};
use td_transfer::snapshot::{Extras, SnapshotError};
use td_transfer::tiles::{HashedTiles, JointTiling};
use td_transfer::transfer::{FrozenQ, SourceQ};
use td_transfer::{Observation, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};
use td_transfer_lab::mountain_car::run::{HeapSarsa, TRACE_CAP, heap_agent, run_episode};
use td_transfer_lab::snapshot_file::{
    SnapshotFileError, load_q, load_q_with, save_q, save_q_with, write_atomic,
};

const TILINGS: u32 = 14;
const BITS: u32 = 12;

/// A fresh, empty directory for one test under Cargo's per-target scratch space.
fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("snapshot_file")
        .join(test);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

/// A Mountain Car 2D agent after a few episodes of learning.
fn trained_agent() -> HeapSarsa {
    trained_recording(&mut NoVisits)
}

/// [`trained_agent`], recording its visits into `visits`.
fn trained_recording(visits: &mut impl VisitRecorder) -> HeapSarsa {
    let config = SarsaConfig::new(MountainCar2D::ACTIONS, TILINGS as usize);
    let mut features = MountainCar2D::features(TILINGS, HashedTiles::new(BITS).unwrap()).unwrap();
    let mut agent = heap_agent(config, 1 << BITS).unwrap();
    let mut env = MountainCar2D::new(1000).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for _ in 0..5 {
        run_episode(
            &mut env,
            &mut agent,
            &mut features,
            &mut NoTransfer,
            &mut *visits,
            &mut rng,
        )
        .unwrap();
    }
    agent
}

/// The shape of a Mountain Car 2D Q-function over `2^hash_bits` weights.
fn mc2d_meta(hash_bits: u32) -> QMeta {
    MountainCar2D::features(TILINGS, HashedTiles::new(hash_bits).unwrap())
        .unwrap()
        .meta()
}

fn meta_2d() -> QMeta {
    mc2d_meta(BITS)
}

/// The fields of a shape a snapshot records (a decoded `QMeta` has zeros beyond the used
/// tile widths, the tile coder's has ones).
fn shape(m: &QMeta) -> (u32, u32, TileLayout, u32, &[f64]) {
    (
        m.num_actions,
        m.num_tilings,
        m.layout,
        m.hash_bits,
        m.used_tile_widths(),
    )
}

fn saved_snapshot(dir: &Path) -> (PathBuf, Vec<f64>) {
    let weights = trained_agent().q_function().weights().to_vec();
    let path = dir.join("mc2d.tdtq");
    save_q(&path, &meta_2d(), &weights).unwrap();
    (path, weights)
}

#[test]
fn the_saved_shape_is_the_joint_mountain_car_coder() {
    let meta = meta_2d();
    assert_eq!(meta.num_actions, 3);
    assert_eq!(meta.num_tilings, TILINGS);
    assert_eq!(meta.layout, TileLayout::Joint);
    assert_eq!(meta.hash_bits, BITS);
    assert_eq!(meta.num_inputs, 2);
    assert_eq!(
        meta.used_tile_widths(),
        &[POSITION_TILE_WIDTH, VELOCITY_TILE_WIDTH]
    );
    assert_eq!(meta.tiles_per_action(), TILINGS as usize);
    assert_eq!(meta.validate(), Ok(()));
}

#[test]
fn trained_weights_round_trip_bit_identically() {
    let dir = scratch("round_trip");
    let (path, weights) = saved_snapshot(&dir);
    assert!(
        weights.iter().any(|&w| w != 0.0),
        "the agent learned nothing"
    );
    let (meta, loaded) = load_q(&path).unwrap();
    assert_eq!(shape(&meta), shape(&meta_2d()));
    assert_eq!(loaded.len(), weights.len());
    assert!(
        loaded
            .iter()
            .zip(&weights)
            .all(|(a, b)| a.to_bits() == b.to_bits())
    );
    assert_eq!(
        fs::metadata(&path).unwrap().len(),
        36 + 16 + 8 * (1u64 << BITS)
    );

    // The reloaded agent values a state exactly as the trained one does.
    let trained = trained_agent();
    let config = *trained.config();
    let table = loaded.len();
    let reloaded: HeapSarsa =
        SarsaLambda::<_, _, TRACE_CAP>::with_weights(config, loaded, vec![0; table]).unwrap();
    let mut indexer = HashedTiles::new(meta.hash_bits).unwrap();
    let tiling = JointTiling::new(meta.num_tilings).unwrap();
    let mut features = vec![0u32; 3 * TILINGS as usize];
    let state = MountainCar2D::tile_inputs([-0.7, 0.01]);
    tiling
        .action_tiles(&mut indexer, &state, 3, &mut features)
        .unwrap();
    let (mut q_a, mut q_b) = ([0.0; 3], [0.0; 3]);
    trained
        .q_values(Observation::new(&features), &mut q_a)
        .unwrap();
    reloaded
        .q_values(Observation::new(&features), &mut q_b)
        .unwrap();
    assert_eq!(q_a.map(f64::to_bits), q_b.map(f64::to_bits));
    assert!(q_a.iter().any(|&q| q != 0.0));
    assert_eq!(names_in(&dir), ["mc2d.tdtq"]);
}

#[test]
fn a_source_with_box_and_visits_round_trips_and_recognizes_as_before() {
    let dir = scratch("version_two");
    let mut visits = VisitMap::new(vec![0u8; (1 << BITS) / 8], 1 << BITS).unwrap();
    let agent = trained_recording(&mut visits);
    let weights = agent.q_function().weights().to_vec();
    let observation_box = MountainCar2D::observation_box();
    let path = dir.join("mc2d-v2.tdtq");
    let extras = Extras {
        observation_box: Some(&observation_box),
        visits: Some(visits.as_bytes()),
    };
    save_q_with(&path, &meta_2d(), &weights, extras).unwrap();
    assert_eq!(
        fs::metadata(&path).unwrap().len(),
        36 + 16 + 32 + 8 * (1u64 << BITS) + (1u64 << BITS) / 8
    );
    let loaded = load_q_with(&path).unwrap();
    assert_eq!(loaded.observation_box, Some(observation_box));
    assert_eq!(loaded.visits.as_deref(), Some(visits.as_bytes()));
    assert_eq!(
        loaded
            .weights
            .iter()
            .map(|w| w.to_bits())
            .collect::<Vec<_>>(),
        weights.iter().map(|w| w.to_bits()).collect::<Vec<_>>()
    );
    // The version-1 loader reads the same weights.
    assert_eq!(load_q(&path).unwrap().1, loaded.weights);

    let source = |meta, w: Vec<f64>, b, v: Vec<u8>| {
        FrozenQ::new(meta, w)
            .unwrap()
            .with_observation_box(b)
            .unwrap()
            .with_visits(VisitMap::new(v, 1 << BITS).unwrap())
            .unwrap()
    };
    let saved = source(
        meta_2d(),
        weights,
        observation_box,
        visits.as_bytes().to_vec(),
    );
    let back = source(
        loaded.meta,
        loaded.weights,
        loaded.observation_box.unwrap(),
        loaded.visits.unwrap(),
    );
    let mut seen = [0usize; 2];
    for state in [
        [-0.5, 0.0],
        [-0.52, 0.001],
        [0.5, 0.06],
        [-1.1, -0.06],
        [3.0, 0.5],
    ] {
        for r in Recognition::ALL {
            let got = back.recognizes(&state, *r).unwrap();
            assert_eq!(
                got,
                saved.recognizes(&state, *r).unwrap(),
                "{state:?} {r:?}"
            );
            if *r == Recognition::Visited {
                seen[usize::from(got)] += 1;
            }
        }
    }
    assert!(
        seen[0] > 0 && seen[1] > 0,
        "visited and unvisited states: {seen:?}"
    );

    // A version-1 file has no extras.
    let (v1, _) = saved_snapshot(&dir);
    let plain = load_q_with(&v1).unwrap();
    assert_eq!((plain.observation_box, plain.visits), (None, None));
}

#[test]
fn a_truncated_file_is_a_truncation_error() {
    let dir = scratch("truncated");
    let (path, _) = saved_snapshot(&dir);
    let bytes = fs::read(&path).unwrap();
    for len in [0, 3, 23, 40, 100, bytes.len() - 1] {
        fs::write(&path, &bytes[..len]).unwrap();
        match load_q(&path) {
            Err(SnapshotFileError::Snapshot(SnapshotError::Truncated { actual, .. })) => {
                assert_eq!(actual, len)
            }
            other => panic!("{len} bytes: {other:?}"),
        }
    }
}

#[test]
fn a_flipped_byte_is_a_checksum_error() {
    let dir = scratch("flipped");
    let (path, _) = saved_snapshot(&dir);
    let clean = fs::read(&path).unwrap();
    // num_actions, a tile width, a weight in the middle, the checksum itself.
    for at in [8, 30, clean.len() / 2, clean.len() - 1] {
        let mut bytes = clean.clone();
        bytes[at] ^= 0x5A;
        fs::write(&path, &bytes).unwrap();
        match load_q(&path) {
            Err(SnapshotFileError::Snapshot(SnapshotError::BadChecksum { stored, computed })) => {
                assert_ne!(stored, computed)
            }
            other => panic!("byte {at}: {other:?}"),
        }
    }
}

#[test]
fn trailing_garbage_is_rejected() {
    let dir = scratch("trailing");
    let (path, _) = saved_snapshot(&dir);
    let mut bytes = fs::read(&path).unwrap();
    bytes.push(0);
    fs::write(&path, &bytes).unwrap();
    assert!(matches!(
        load_q(&path),
        Err(SnapshotFileError::Snapshot(SnapshotError::TrailingBytes))
    ));
}

#[test]
fn a_missing_file_is_an_io_not_found_error() {
    let dir = scratch("missing");
    match load_q(&dir.join("nothing-here.tdtq")) {
        Err(SnapshotFileError::Io(e)) => assert_eq!(e.kind(), io::ErrorKind::NotFound),
        other => panic!("{other:?}"),
    }
}

#[test]
fn errors_display_and_expose_their_source() {
    let e = SnapshotFileError::from(SnapshotError::BadMagic);
    assert!(!e.to_string().is_empty());
    let source = e.source().expect("a source");
    assert_eq!(
        source.downcast_ref::<SnapshotError>(),
        Some(&SnapshotError::BadMagic)
    );
    assert!(source.to_string().contains("magic"));

    let e = SnapshotFileError::from(io::Error::from(io::ErrorKind::NotFound));
    let source = e.source().expect("a source");
    assert_eq!(
        source.downcast_ref::<io::Error>().map(io::Error::kind),
        Some(io::ErrorKind::NotFound)
    );
}

#[test]
fn save_rejects_bad_input_without_touching_the_file() {
    let dir = scratch("bad_input");
    let path = dir.join("q.tdtq");
    let meta = mc2d_meta(4);
    let mut weights = vec![0.5; 16];

    let mut bad = meta;
    bad.hash_bits = 64;
    assert!(matches!(
        save_q(&path, &bad, &weights),
        Err(SnapshotFileError::Snapshot(SnapshotError::InvalidShape {
            field: "hash_bits"
        }))
    ));
    assert!(matches!(
        save_q(&path, &meta, &weights[..15]),
        Err(SnapshotFileError::Snapshot(SnapshotError::ShapeMismatch {
            expected: 16,
            actual: 15
        }))
    ));
    weights[3] = f64::NAN;
    assert!(matches!(
        save_q(&path, &meta, &weights),
        Err(SnapshotFileError::Snapshot(
            SnapshotError::NonFiniteWeight { index: 3 }
        ))
    ));
    assert!(names_in(&dir).is_empty());
}

#[test]
fn write_atomic_replaces_a_file_and_leaves_no_temporary() {
    let dir = scratch("atomic_replace");
    let path = dir.join("data.bin");
    fs::write(&path, b"old contents that are longer than the new ones").unwrap();
    write_atomic(&path, b"new").unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"new");
    assert_eq!(names_in(&dir), ["data.bin"]);

    for i in 0..20u8 {
        write_atomic(&path, &[i; 100]).unwrap();
    }
    assert_eq!(fs::read(&path).unwrap(), [19u8; 100]);
    assert_eq!(names_in(&dir), ["data.bin"]);
}

/// The saved file has the permissions of any file the process creates (`0o666` less the
/// umask), not tempfile's owner-only `0o600`.
#[cfg(unix)]
#[test]
fn write_atomic_gives_the_file_the_usual_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("atomic_mode");
    let plain = dir.join("plain.bin");
    fs::write(&plain, b"x").unwrap();
    let saved = dir.join("saved.bin");
    write_atomic(&saved, b"x").unwrap();
    let mode = |p: &Path| fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&saved), mode(&plain));
}

#[test]
fn write_atomic_creates_a_new_file() {
    let dir = scratch("atomic_create");
    let path = dir.join("fresh.bin");
    write_atomic(&path, b"").unwrap();
    assert_eq!(fs::read(&path).unwrap(), b"");
    assert_eq!(names_in(&dir), ["fresh.bin"]);
}

#[test]
fn write_atomic_failure_removes_its_temporary() {
    let dir = scratch("atomic_fail");
    // Renaming a file over a non-empty directory fails after the temporary exists.
    let target = dir.join("occupied");
    fs::create_dir(&target).unwrap();
    fs::write(target.join("inner"), b"x").unwrap();
    assert!(write_atomic(&target, b"data").is_err());
    assert_eq!(names_in(&dir), ["occupied"]);
    assert_eq!(names_in(&target), ["inner"]);

    // A missing directory fails before anything is created.
    let missing = dir.join("no-such-dir").join("f.bin");
    assert!(write_atomic(&missing, b"data").is_err());
    assert_eq!(names_in(&dir), ["occupied"]);

    // A path without a file name is invalid input.
    let err = write_atomic(Path::new("/"), b"data").unwrap_err();
    assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
}

#[test]
fn concurrent_writers_never_leave_a_partial_file() {
    let dir = scratch("atomic_concurrent");
    let path = dir.join("shared.bin");
    std::thread::scope(|s| {
        for t in 0..4u8 {
            let path = &path;
            s.spawn(move || {
                for _ in 0..25 {
                    write_atomic(path, &[t; 4096]).unwrap();
                }
            });
        }
    });
    let bytes = fs::read(&path).unwrap();
    assert_eq!(bytes.len(), 4096);
    assert!(bytes.iter().all(|&b| b == bytes[0]));
    assert_eq!(names_in(&dir), ["shared.bin"]);
}
