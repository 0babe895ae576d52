//! Seeds of the random streams within one trial, shared by both experiment wings so that
//! a trial's source and target runs never draw from the same stream.

use td_transfer::rng::splitmix64;

/// A seed for stream `stream` of a trial seeded with `trial_seed`:
/// `splitmix64(trial_seed XOR splitmix64(stream))`, with splitmix64 applied to a copy of
/// its argument as state.
pub fn derive_seed(trial_seed: u64, stream: u64) -> u64 {
    let mut s = stream;
    let mut t = trial_seed ^ splitmix64(&mut s);
    splitmix64(&mut t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_by_stream_and_trial() {
        let s: Vec<u64> = (0..6).map(|k| derive_seed(1, k)).collect();
        let mut d = s.clone();
        d.sort_unstable();
        d.dedup();
        assert_eq!(d.len(), s.len());
        assert_ne!(derive_seed(1, 0), derive_seed(2, 0));
    }
}
