//! Fingerprints of the numbers two reduced experiments produce: a Mountain Car transfer
//! run and a Keepaway table, both read back through their record files.
//!
//! Each constant is a 64-bit FNV-1a hash of the episode data (every step count, cycle
//! count, seed and the bit pattern of every float, in record order), recorded with the
//! code as it was before the record files moved to JSON Lines. Any change that alters a
//! single number of these runs, or a record file that does not read back exactly, fails
//! here.

use td_transfer::keepaway::Perception;
use td_transfer::reading::Reading;
use td_transfer_lab::keepaway::experiment::{Condition, Method, RunOptions, TableSpec, run_trials};
use td_transfer_lab::keepaway::records::{self as kr, Records};
use td_transfer_lab::mountain_car::experiment::{Settings, TrialResult, run_trial};
use td_transfer_lab::mountain_car::records::{self as mr, RecordSettings};

/// FNV-1a, 64 bits.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn u64(&mut self, x: u64) {
        self.bytes(&x.to_le_bytes());
    }

    fn f64(&mut self, x: f64) {
        self.u64(x.to_bits());
    }
}

fn mc_fingerprint(trials: &[TrialResult]) -> u64 {
    let mut h = Fnv::new();
    for t in trials {
        h.u64(t.trial as u64);
        h.u64(t.source_steps.len() as u64);
        t.source_steps.iter().for_each(|&s| h.u64(u64::from(s)));
        for a in &t.agents {
            h.u64(a.agent.len() as u64);
            h.bytes(a.agent.as_bytes());
            h.u64(a.trial as u64);
            h.u64(a.seed);
            h.u64(a.steps.len() as u64);
            a.steps.iter().for_each(|&s| h.u64(u64::from(s)));
            h.u64(a.usage.decisions);
            a.usage.chosen.iter().for_each(|&c| h.u64(c));
            a.usage.state_sum.iter().flatten().for_each(|&x| h.f64(x));
        }
    }
    h.0
}

fn keepaway_fingerprint(r: &Records) -> u64 {
    let mut h = Fnv::new();
    for s in &r.sources {
        h.u64(s.trial as u64);
        h.u64(s.task.0 as u64);
        h.u64(s.task.1 as u64);
        h.u64(s.episodes as u64);
        h.f64(s.hours);
        h.f64(s.performance);
    }
    for x in &r.runs {
        h.u64(x.trial as u64);
        h.u64(x.condition as u64);
        h.u64(x.cycles.len() as u64);
        x.cycles.iter().for_each(|&c| h.u64(u64::from(c)));
    }
    h.0
}

/// Recorded from the reduced run below with the v1 record code (main at b36bd41).
const MC_FINGERPRINT: u64 = 0x1bfd_3999_1127_990b;
/// Recorded from the reduced table below with the v1 record code (main at b36bd41); changed
/// with the skill fixes of issue 16 (`docs/notes/keepaway-skill-fixes.md`), which alter the
/// simulator's episodes (it was `0x228d_d54f_7d60_f5e5`).
const KEEPAWAY_FINGERPRINT: u64 = 0x3f80_af9e_7e36_cda0;
/// Recorded from the same reduced table under server perception, with the skill fixes.
const KEEPAWAY_SERVER_FINGERPRINT: u64 = 0x8b11_7260_e133_4329;

#[test]
fn reduced_mountain_car_run_keeps_its_numbers() {
    let settings = Settings::paper(40, 30);
    let trials: Vec<TrialResult> = (0..2)
        .map(|i| run_trial(&settings, 11, i).unwrap())
        .collect();
    let record = RecordSettings::paper(40, 30, 11, false);
    let (_, back) = mr::records_from_str(&mr::records_to_string(&record, &trials)).unwrap();
    assert_eq!(back, trials);
    let fp = mc_fingerprint(&back);
    assert_eq!(fp, MC_FINGERPRINT, "fingerprint {fp:#018x}");
}

#[test]
fn reduced_keepaway_table_keeps_its_numbers() {
    let fp = reduced_keepaway_fingerprint(Perception::Full);
    assert_eq!(fp, KEEPAWAY_FINGERPRINT, "fingerprint {fp:#018x}");
}

#[test]
fn reduced_keepaway_table_with_server_perception_keeps_its_numbers() {
    let fp = reduced_keepaway_fingerprint(Perception::Server);
    assert_eq!(fp, KEEPAWAY_SERVER_FINGERPRINT, "fingerprint {fp:#018x}");
}

/// The fingerprint of a reduced Table 6 (2 trials, 0.05 h, 40-episode sources) under
/// `perception`, after a round trip through the record file.
fn reduced_keepaway_fingerprint(perception: Perception) -> u64 {
    let row = |source, source_episodes, method| Condition {
        source,
        source_episodes,
        method,
        paper_total_hours: f64::NAN,
    };
    let spec = TableSpec {
        table: 6,
        target: (4, 3),
        paper_threshold: 9.0,
        paper_no_transfer_hours: 13.38,
        conditions: vec![
            row(None, 0, Method::NoTransfer),
            row(Some((3, 2)), 40, Method::MultipleMappings),
            row(Some((3, 2)), 40, Method::NearestAgents),
        ],
    };
    let options = RunOptions {
        perception,
        ..RunOptions::default()
    };
    let (sources, runs) = run_trials(&spec, 5, &[0, 1], options, 0.05, 2, &|| {}).unwrap();
    let records = Records {
        table: 6,
        seed: 5,
        trials: 2,
        max_hours: 0.05,
        reading: Reading::PAPER,
        perception,
        sources,
        runs,
    };
    let back = kr::records_from_str(&kr::records_to_string(&records)).unwrap();
    assert_eq!(back, records);
    keepaway_fingerprint(&back)
}
