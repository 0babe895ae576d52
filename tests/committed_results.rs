//! The committed Keepaway results are what their committed records give: every table's
//! `records.jsonl` in `docs/keepaway-results/`, analysed and rendered by today's code,
//! reproduces its `report.txt`, `results.json`, `trials.csv` and `learning_curves.svg`
//! byte for byte. A change to the analysis or the rendering that moves a published number
//! (or a digit of it) fails here.

use std::path::Path;
use td_transfer_lab::keepaway::analysis::analyse;
use td_transfer_lab::keepaway::records::records_from_str;
use td_transfer_lab::keepaway::render::write_outputs;

#[test]
fn committed_records_reproduce_the_committed_tables() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/keepaway-results");
    let out = std::env::temp_dir().join(format!("td-committed-results-{}", std::process::id()));
    for table in 3..=6 {
        let dir = root.join(format!("table-{table}"));
        let text = std::fs::read_to_string(dir.join("records.jsonl")).expect("committed records");
        let records = records_from_str(&text).expect("records parse");
        assert_eq!(records.table, table);
        let analysis = analyse(&records);
        let got = out.join(format!("table-{table}"));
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
                "table {table}: {file} differs from the committed one"
            );
        }
    }
    std::fs::remove_dir_all(&out).ok();
}
