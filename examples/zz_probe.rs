//! scratch
use td_transfer_lab::mc_transfer::*;
use td_transfer_lab::trials::*;
fn score(steps: &[u32]) -> f64 {
    THRESHOLDS
        .iter()
        .map(|&t| {
            time_to_threshold(steps, t, 10)
                .map_or(steps.iter().map(|&s| s as u64).sum::<u64>(), |x| x.1) as f64
        })
        .sum::<f64>()
        / 8.0
}
fn main() {
    let eps: usize = std::env::args().nth(1).unwrap().parse().unwrap();
    let n: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let s = Settings::paper(1600, eps);
    let r = run_parallel(n, 2, |i| run_trial(&s, 1, i).unwrap(), |_, _| {});
    for t in &r {
        println!(
            "trial {} {}",
            t.trial,
            t.agents
                .iter()
                .map(|a| format!("{}={:.0}", &a.agent[..8], score(&a.steps) / 1000.0))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}
