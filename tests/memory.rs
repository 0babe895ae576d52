//! The memory table of `docs/memory.md`: every listed `size_of` is measured here, and the
//! test fails when a type grows past its listed size (or a row goes missing).

use core::mem::size_of;
use td_transfer::episode::{Episodes, Stepper};
use td_transfer::keepaway::mapping::{KeepawayMapping, MappingPool};
use td_transfer::mapping::{ActionMapping, IndexStateMapping, InterTaskMapping};
use td_transfer::mountain_car::{MountainCar2D, MountainCar3D};
use td_transfer::qfunction::{JointFeatures, QMeta};
use td_transfer::tiles::HashedTiles;
use td_transfer::transfer::{
    FrozenQ, KeepawayTransfer, MappingUsage, MountainCarTransfer, Transfer,
};
use td_transfer::{SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};
use td_transfer_lab::mountain_car::experiment::SourceTable;

type Src<'a> = &'a FrozenQ<&'a [f64]>;
type McPool<'a> = &'a [InterTaskMapping<IndexStateMapping>; 7];
type KPool<'a> = &'a [InterTaskMapping<KeepawayMapping>];

/// (row name in `docs/memory.md`, measured size in bytes).
fn measured() -> Vec<(&'static str, usize)> {
    vec![
        (
            "Transfer<Src, McPool, IndexStateMapping> (desktop default)",
            size_of::<Transfer<Src<'_>, McPool<'_>, IndexStateMapping>>(),
        ),
        (
            "Transfer<&SourceTable, &[InterTaskMapping<IndexStateMapping>], IndexStateMapping, 7, 4, 0> (the lab's)",
            size_of::<
                Transfer<
                    &SourceTable<'_>,
                    &[InterTaskMapping<IndexStateMapping>],
                    IndexStateMapping,
                    7,
                    4,
                    0,
                >,
            >(),
        ),
        (
            "MountainCarTransfer<Src, McPool> (M=7, D=4, E=0)",
            size_of::<MountainCarTransfer<Src<'_>, McPool<'_>>>(),
        ),
        (
            "KeepawayTransfer 4v3 from 3v2 (M=9, D=14, E=128)",
            size_of::<KeepawayTransfer<Src<'_>, KPool<'_>, 9, 14, 128>>(),
        ),
        (
            "KeepawayTransfer 5v4 from 3v2 (M=36, D=18, E=512)",
            size_of::<KeepawayTransfer<Src<'_>, KPool<'_>, 36, 18, 512>>(),
        ),
        (
            "KeepawayTransfer 6v5 from 3v2 (M=100, D=22, E=2048)",
            size_of::<KeepawayTransfer<Src<'_>, KPool<'_>, 100, 22, 2048>>(),
        ),
        ("MappingUsage (desktop default)", size_of::<MappingUsage>()),
        ("MappingUsage<7, 4>", size_of::<MappingUsage<7, 4>>()),
        ("FrozenQ<&[f64]>", size_of::<FrozenQ<&[f64]>>()),
        ("QMeta", size_of::<QMeta>()),
        ("IndexStateMapping", size_of::<IndexStateMapping>()),
        ("ActionMapping", size_of::<ActionMapping>()),
        (
            "InterTaskMapping<IndexStateMapping>",
            size_of::<InterTaskMapping<IndexStateMapping>>(),
        ),
        (
            "[InterTaskMapping<IndexStateMapping>; 7] (Mountain Car pool)",
            size_of::<[InterTaskMapping<IndexStateMapping>; 7]>(),
        ),
        ("KeepawayMapping", size_of::<KeepawayMapping>()),
        ("keepaway::mapping::MappingPool", size_of::<MappingPool>()),
        ("SarsaConfig", size_of::<SarsaConfig>()),
        (
            "SarsaLambda<&mut [f64], &mut [u32], 2048>",
            size_of::<SarsaLambda<&mut [f64], &mut [u32], 2048>>(),
        ),
        (
            "SarsaLambda<&mut [f64], &mut [u32], 1024>",
            size_of::<SarsaLambda<&mut [f64], &mut [u32], 1024>>(),
        ),
        (
            "JointFeatures<HashedTiles>",
            size_of::<JointFeatures<HashedTiles>>(),
        ),
        ("MountainCar2D", size_of::<MountainCar2D>()),
        ("MountainCar3D", size_of::<MountainCar3D>()),
        ("Episodes", size_of::<Episodes>()),
        (
            "Stepper<[u32; 70], [f64; 5]> (MC3D, 14 tilings)",
            size_of::<Stepper<[u32; 70], [f64; 5]>>(),
        ),
        ("Xoshiro256PlusPlus", size_of::<Xoshiro256PlusPlus>()),
    ]
}

/// The `| `name` | bytes |` rows of the table in `docs/memory.md`.
fn listed() -> Vec<(String, usize)> {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/memory.md"))
        .expect("docs/memory.md");
    doc.lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            if cells.len() < 4 {
                return None;
            }
            let name = cells[1].strip_prefix('`')?.strip_suffix('`')?;
            let bytes = cells[2].replace(',', "").parse().ok()?;
            Some((name.to_string(), bytes))
        })
        .collect()
}

#[test]
fn no_listed_size_grows() {
    let listed = listed();
    let mut report = String::new();
    for (name, bytes) in measured() {
        match listed.iter().find(|(n, _)| n == name) {
            None => report.push_str(&format!("missing row: | `{name}` | {bytes} |\n")),
            Some(&(_, doc)) if bytes > doc => {
                report.push_str(&format!("grew: `{name}` is {bytes} B, listed {doc} B\n"))
            }
            Some(_) => {}
        }
    }
    assert!(
        report.is_empty(),
        "docs/memory.md is out of date:\n{report}"
    );
}

#[test]
fn mountain_car_transfer_is_small() {
    let desktop = size_of::<Transfer<Src<'_>, McPool<'_>, IndexStateMapping>>();
    let mc = size_of::<MountainCarTransfer<Src<'_>, McPool<'_>>>();
    assert!(mc * 100 < desktop, "{mc} B vs {desktop} B");
}

/// Prints the rows (`cargo test --test memory -- --nocapture print_rows`).
#[test]
fn print_rows() {
    for (name, bytes) in measured() {
        println!("| `{name}` | {bytes} |");
    }
}
