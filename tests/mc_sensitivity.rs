//! The sensitivity grid (issue 15) against `mc_transfer`: the default cell is the same
//! experiment, the record file round-trips, and shards merge to the whole grid.

use td_transfer::reading::{BestStart, Reading, Recognition, Ties};
use td_transfer_lab::mountain_car::experiment::{Settings, run_trial};
use td_transfer_lab::mountain_car::sensitivity::{
    GridSettings, cell_trials, merge, part_from_str, readings, records_to_string, run_unit,
};
use td_transfer_lab::trials::Shard;

fn grid() -> GridSettings {
    GridSettings {
        trials: 2,
        source_episodes: 6,
        target_episodes: 3,
        base_seed: 4,
        source_bits: vec![12, 14],
    }
}

#[test]
fn every_cell_is_mc_transfer_under_its_reading() {
    let g = grid();
    let reads = readings();
    assert_eq!(reads.len(), 9);
    let units: Vec<_> = (0..g.units())
        .map(|k| run_unit(&g, &reads, k).unwrap())
        .collect();
    for &bits in &g.source_bits {
        for reading in [
            Reading::PAPER,
            Reading::LITERAL,
            Reading {
                start: BestStart::Zero,
                recognition: Recognition::Visited,
                ties: Ties::Random,
            },
        ] {
            let settings = Settings::of(&g.cell(bits, reading));
            let want: Vec<_> = (0..g.trials)
                .map(|t| run_trial(&settings, g.base_seed, t).unwrap())
                .collect();
            assert_eq!(
                cell_trials(&units, bits, reading),
                want,
                "2^{bits} {reading:?}"
            );
        }
    }
}

#[test]
fn records_round_trip_and_shards_merge_to_the_whole() {
    let g = grid();
    let reads = readings();
    let units: Vec<_> = (0..g.units())
        .map(|k| run_unit(&g, &reads, k).unwrap())
        .collect();
    let whole = part_from_str(&records_to_string(&g, None, &units)).unwrap();
    assert_eq!(whole.units, units);
    let shards: Vec<_> = (0..3)
        .map(|i| {
            let s = Shard::new(i, 3).unwrap();
            let mine: Vec<_> = units
                .iter()
                .enumerate()
                .filter(|(k, _)| s.contains(*k))
                .map(|(_, u)| u.clone())
                .collect();
            part_from_str(&records_to_string(&g, Some(s), &mine)).unwrap()
        })
        .collect();
    let (settings, merged) = merge(shards.clone()).unwrap();
    assert_eq!((settings, merged), (g.clone(), units.clone()));
    let e = merge(shards[..2].to_vec()).unwrap_err().to_string();
    assert!(e.contains("shard"), "{e}");
    // A unit cut short is refused.
    let text = records_to_string(&g, None, &units[..1]);
    let mut lines: Vec<&str> = text.lines().collect();
    lines.pop();
    let header = lines[0].replace("\"lines\":22", "\"lines\":21");
    lines[0] = &header;
    let cut = lines.join("\n") + "\n";
    let e = part_from_str(&cut).unwrap_err().to_string();
    assert!(e.contains("agent runs"), "{e}");
}
