//! The committed Keepaway results are what their committed records give: every table's
//! `records.jsonl` in `docs/keepaway-results/`, analysed and rendered by today's code,
//! reproduces its `report.txt`, `results.json`, `trials.csv` and `learning_curves.svg`
//! byte for byte. A change to the analysis or the rendering that moves a published number
//! (or a digit of it) fails here.

use std::path::Path;
use td_transfer_lab::keepaway::analysis::analyse;
use td_transfer_lab::keepaway::records::records_from_str;
use td_transfer_lab::keepaway::render::write_outputs;

/// Every committed table: the results before the skill fixes of issue 16 (full
/// perception), and after them with full and with server perception.
const TABLES: &[(&str, u8)] = &[("", 3), ("", 4), ("", 5), ("", 6), ("server", 6)];

#[test]
fn committed_records_reproduce_the_committed_tables() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/keepaway-results");
    let out = std::env::temp_dir().join(format!("td-committed-results-{}", std::process::id()));
    for &(set, table) in TABLES {
        let dir = root.join(set).join(format!("table-{table}"));
        let text = std::fs::read_to_string(dir.join("records.jsonl")).expect("committed records");
        let records = records_from_str(&text).expect("records parse");
        assert_eq!(records.table, table);
        let analysis = analyse(&records);
        let got = out.join(set).join(format!("table-{table}"));
        write_outputs(&got, &analysis, &records).expect("outputs written");
        for file in [
            "report.txt",
            "results.json",
            "trials.csv",
            "learning_curves.svg",
        ] {
            let want = std::fs::read(dir.join(file)).expect("committed output");
            let have = std::fs::read(got.join(file)).expect("new output");
            assert!(
                want == have,
                "{set} table {table}: {file} differs from the committed one"
            );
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
