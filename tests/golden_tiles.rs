//! Golden vectors for tile coding (tests/data/README.md describes the files): tiles3's
//! coordinates, its integer-size hashing and its IHT, and our own version-1 hash.

use td_transfer::tiles::{
    IndexHashTable, JointTiling, PythonModTiles, for_each_tiling, hash_coordinates, table_index,
};

fn data(name: &str) -> String {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The rows of a data file, comments and blank lines skipped, split at the `:`.
fn rows(text: &str) -> impl Iterator<Item = (Vec<&str>, Vec<&str>)> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let (input, output) = l.split_once(':').unwrap_or((l, ""));
            (
                input.split_whitespace().collect(),
                output.split_whitespace().collect(),
            )
        })
}

/// Parses `<nfloats> <f...> <nints> <i...>` starting at `tokens[0]`.
fn floats_and_ints(tokens: &[&str]) -> (Vec<f64>, Vec<i64>) {
    let nf: usize = tokens[0].parse().unwrap();
    let floats = tokens[1..=nf].iter().map(|t| t.parse().unwrap()).collect();
    let ni: usize = tokens[1 + nf].parse().unwrap();
    let ints = tokens[2 + nf..2 + nf + ni]
        .iter()
        .map(|t| t.parse().unwrap())
        .collect();
    assert_eq!(tokens.len(), 2 + nf + ni, "trailing tokens in {tokens:?}");
    (floats, ints)
}

#[test]
fn coordinates_match_tiles3() {
    let mut cases = 0;
    for (input, output) in rows(&data("tiles3_coords.txt")) {
        let tilings: u32 = input[0].parse().unwrap();
        let (floats, ints) = floats_and_ints(&input[1..]);
        let mut got = Vec::new();
        for_each_tiling(tilings, &floats, &ints, |_, c| {
            got.push(c.iter().map(i64::to_string).collect::<Vec<_>>().join(","));
            Ok(())
        })
        .unwrap();
        assert_eq!(got, output, "tiles(None, {tilings}, {floats:?}, {ints:?})");
        cases += 1;
    }
    assert!(cases >= 50, "only {cases} cases read");
}

#[test]
fn integer_size_hashing_matches_tiles3() {
    let mut cases = 0;
    for (input, output) in rows(&data("tiles3_hashed.txt")) {
        let m: u32 = input[0].parse().unwrap();
        let tilings: u32 = input[1].parse().unwrap();
        let (floats, ints) = floats_and_ints(&input[2..]);
        let tiling = JointTiling::new(tilings).unwrap();
        let mut got = vec![0u32; tilings as usize];
        tiling
            .tiles(&mut PythonModTiles { m }, &floats, &ints, &mut got)
            .unwrap();
        let want: Vec<u32> = output.iter().map(|t| t.parse().unwrap()).collect();
        assert_eq!(got, want, "tiles({m}, {tilings}, {floats:?}, {ints:?})");
        cases += 1;
    }
    assert!(cases >= 40, "only {cases} cases read");
}

#[test]
fn index_hash_table_matches_tiles3() {
    let mut table: Option<IndexHashTable<Vec<i64>, Vec<u32>>> = None;
    let mut sequences = 0;
    for (input, output) in rows(&data("tiles3_iht.txt")) {
        match input[0] {
            "iht" => {
                let size: u32 = input[1].parse().unwrap();
                let max_len = 8;
                let (k, s) = IndexHashTable::<Vec<i64>, Vec<u32>>::storage_lengths(size, max_len);
                table = Some(IndexHashTable::new(size, max_len, vec![0; k], vec![0; s]).unwrap());
            }
            "call" => {
                let t = table.as_mut().expect("call before iht");
                let readonly = input[1] == "1";
                let tilings: u32 = input[2].parse().unwrap();
                let (floats, ints) = floats_and_ints(&input[3..]);
                let mut got = Vec::new();
                for_each_tiling(tilings, &floats, &ints, |_, c| {
                    got.push(if readonly {
                        t.index_read_only(c)?
                            .map_or("-".to_string(), |i| i.to_string())
                    } else {
                        t.index(c)?.to_string()
                    });
                    Ok(())
                })
                .unwrap();
                assert_eq!(got, output, "call {input:?}");
            }
            "end" => {
                let t = table.take().expect("end before iht");
                assert_eq!(t.count().to_string(), input[1]);
                assert_eq!(t.overfull_count().to_string(), input[2]);
                sequences += 1;
            }
            other => panic!("unknown record {other}"),
        }
    }
    assert_eq!(sequences, 2);
}

#[test]
fn version_one_hash_matches_reference() {
    let (mut hashes, mut tile_rows) = (0, 0);
    for (input, output) in rows(&data("tile_hash.txt")) {
        match input[0] {
            "hash" => {
                let bits: u32 = input[1].parse().unwrap();
                let n: usize = input[2].parse().unwrap();
                let coords: Vec<i64> = input[3..3 + n].iter().map(|t| t.parse().unwrap()).collect();
                let want: u32 = output[0].parse().unwrap();
                assert_eq!(
                    table_index(hash_coordinates(&coords), bits),
                    want,
                    "{input:?}"
                );
                hashes += 1;
            }
            "tiles" => {
                let bits: u32 = input[1].parse().unwrap();
                let tilings: u32 = input[2].parse().unwrap();
                let (floats, ints) = floats_and_ints(&input[3..]);
                let mut got = vec![0u32; tilings as usize];
                let mut indexer = td_transfer::tiles::HashedTiles::new(bits).unwrap();
                JointTiling::new(tilings)
                    .unwrap()
                    .tiles(&mut indexer, &floats, &ints, &mut got)
                    .unwrap();
                let want: Vec<u32> = output.iter().map(|t| t.parse().unwrap()).collect();
                assert_eq!(got, want, "{input:?}");
                tile_rows += 1;
            }
            other => panic!("unknown record {other}"),
        }
    }
    assert!(
        hashes >= 40 && tile_rows >= 25,
        "{hashes} hashes, {tile_rows} tile rows"
    );
}
