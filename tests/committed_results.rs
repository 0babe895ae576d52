//! The committed Keepaway results are what their committed records give: every table's
//! `records.jsonl` in `docs/keepaway-results/` (or, for a table run in shards, its
//! `records-I-of-N.jsonl` files merged), analysed and rendered by today's code, reproduces
//! its `report.txt`, `results.json`, `trials.csv` and `learning_curves.svg` byte for byte.
//! A change to the analysis or the rendering that moves a published number (or a digit of
//! it) fails here.

use std::path::Path;
use td_transfer_lab::keepaway::analysis::analyse;
use td_transfer_lab::keepaway::records::{Records, merge, part_from_str, records_from_str};
use td_transfer_lab::keepaway::render::write_outputs;

/// The records of one committed table: its `records.jsonl`, or else every shard file in
/// `dir`, merged (the merge refuses an incomplete or duplicated set).
fn committed_records(dir: &Path) -> Records {
    let whole = dir.join("records.jsonl");
    if whole.exists() {
        let text = std::fs::read_to_string(&whole).expect("committed records");
        return records_from_str(&text).expect("records parse");
    }
    let mut shards: Vec<_> = std::fs::read_dir(dir)
        .expect("committed table directory")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("records-") && n.ends_with(".jsonl"))
        })
        .collect();
    shards.sort();
    assert!(!shards.is_empty(), "{}: no records", dir.display());
    let parts = shards
        .iter()
        .map(|p| part_from_str(&std::fs::read_to_string(p).expect("shard")).expect("parse"))
        .collect();
    merge(parts).expect("the committed shards merge")
}

/// Every committed table, by its directory under `docs/keepaway-results/`: the results
/// before the skill fixes of issue 16 (full perception, under two further readings of
/// Algorithm 1 for Table 6), and after them with full and with server perception.
const TABLES: &[&str] = &[
    "table-3",
    "table-4",
    "table-5",
    "table-6",
    "table-6-zero-in-source-bounds",
    "table-6-zero-visited",
    "full-after-fixes/table-3",
    "full-after-fixes/table-4",
    "full-after-fixes/table-5",
    "full-after-fixes/table-6",
    "server/table-3",
    "server/table-4",
    "server/table-5",
    "server/table-6",
];

#[test]
fn committed_records_reproduce_the_committed_tables() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/keepaway-results");
    let out = std::env::temp_dir().join(format!("td-committed-results-{}", std::process::id()));
    for &set in TABLES {
        let dir = root.join(set);
        let records = committed_records(&dir);
        let analysis = analyse(&records);
        let got = out.join(set);
        write_outputs(&got, &analysis, &records).expect("outputs written");
        for file in [
            "report.txt",
            "results.json",
            "trials.csv",
            "learning_curves.svg",
        ] {
            let want = std::fs::read(dir.join(file)).expect("committed output");
            let have = std::fs::read(got.join(file)).expect("new output");
            assert!(want == have, "{set}: {file} differs from the committed one");
        }
    }
    std::fs::remove_dir_all(&out).ok();
}

/// The committed Mountain Car sensitivity grid (`docs/mc-sensitivity/`): its three shard
/// record files, merged and analysed by today's code, give its `sensitivity.json`,
/// `grid.md` and `score.svg` byte for byte.
#[test]
fn committed_sensitivity_records_reproduce_the_committed_grid() {
    use td_transfer_lab::mountain_car::sensitivity::{
        analyse_grid, grid_json, grid_table, merge, part_from_str, score_plot,
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/mc-sensitivity");
    let parts = (0..3)
        .map(|i| {
            let text = std::fs::read_to_string(dir.join(format!("records-{i}-of-3.jsonl")))
                .expect("committed shard records");
            part_from_str(&text).expect("records parse")
        })
        .collect();
    let (grid, units) = merge(parts).expect("the shards merge");
    let cells = analyse_grid(&grid, &units);
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).expect("committed output");
    assert!(grid_json(&grid, &cells, &units).unwrap() == read("sensitivity.json"));
    assert!(grid_table(&cells) == read("grid.md"));
    assert!(score_plot(&cells).to_svg() == read("score.svg"));
}
