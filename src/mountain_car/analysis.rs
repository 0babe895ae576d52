//! The numbers of the Mountain Car transfer experiment: time to threshold per run, the
//! per-trial score and asymptote, Welch t-tests against Value-Addition (mean), Table 2's
//! mapping usage and the outcome of each claim of §5.1. Nothing here writes text; the
//! report and the files are [`crate::mountain_car::render`]'s.

use crate::mountain_car::experiment::{
    AGENTS, AgentRun, THRESHOLD_WINDOW, THRESHOLDS, TrialResult, Usage, time_to_threshold,
};
use crate::mountain_car::records::RecordSettings;
use crate::stats::Summary;
use crate::stats::{paired_t_test, welch_t_test};
use td_transfer::mountain_car::MAPPING_KINDS;

/// The agent every other one is tested against: Value-Addition with the mean criterion.
pub const VA_MEAN: &str = "value-addition-mean";
const VA_MAX: &str = "value-addition-max";
const NO_TRANSFER: &str = "no-transfer";
const RANDOM: &str = "random-mapping";
const REUSE: &str = "q-value-reuse";

/// One agent's time to one threshold in one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Target episodes until the threshold (all episodes when censored).
    pub episodes: usize,
    /// Environment steps until the threshold (all steps when censored).
    pub steps: u64,
    /// The run ended before its 10-episode mean reached the threshold.
    pub censored: bool,
}

/// Time to `threshold` for one run, with a censored run counted at its whole length.
pub fn reach(steps: &[u32], threshold: f64) -> Reach {
    match time_to_threshold(steps, threshold, THRESHOLD_WINDOW) {
        Some((episodes, steps)) => Reach {
            episodes,
            steps,
            censored: false,
        },
        None => Reach {
            episodes: steps.len(),
            steps: steps.iter().map(|&s| u64::from(s)).sum(),
            censored: true,
        },
    }
}

/// The per-trial summary score of a run: its time to threshold in environment steps,
/// averaged over [`THRESHOLDS`] (the area under Fig. 2's curve divided by the number of
/// thresholds); censored thresholds count at the run's whole length, a lower bound.
pub fn score(steps: &[u32]) -> f64 {
    THRESHOLDS
        .iter()
        .map(|&t| reach(steps, t).steps as f64)
        .sum::<f64>()
        / THRESHOLDS.len() as f64
}

/// Mean steps over the last 100 target episodes (or all, when fewer) of a run.
pub fn asymptote(steps: &[u32]) -> f64 {
    let tail = &steps[steps.len().saturating_sub(100)..];
    tail.iter().map(|&s| f64::from(s)).sum::<f64>() / tail.len().max(1) as f64
}

fn runs_of<'a>(trials: &'a [TrialResult], agent: &str) -> Vec<&'a AgentRun> {
    trials
        .iter()
        .flat_map(|t| t.agents.iter())
        .filter(|a| a.agent == agent)
        .collect()
}

/// One agent's time to one threshold over trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reached {
    /// Time to threshold over the trials that reached it, thousands of environment steps;
    /// `None` when no trial did.
    pub thousands_of_steps: Option<Summary>,
    /// Trials that reached the threshold.
    pub reached: usize,
    /// Trials run.
    pub runs: usize,
}

/// One agent's numbers over trials.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentAnalysis {
    /// The agent's name ([`td_transfer::transfer::TransferMethod::name`]).
    pub name: &'static str,
    /// Time to each of [`THRESHOLDS`], in that order.
    pub time_to_threshold: Vec<Reached>,
    /// [`score`] over trials, thousands of environment steps.
    pub score: Summary,
    /// [`asymptote`] over trials, steps per episode.
    pub asymptote: Summary,
    /// Welch two-sided p of the asymptote against [`VA_MEAN`]'s; `None` for that agent
    /// itself and when the test is undefined.
    pub asymptote_p: Option<f64>,
}

/// Welch t-tests of one agent against [`VA_MEAN`], time to threshold in steps with
/// censored runs at their full length.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The other agent.
    pub name: &'static str,
    /// Two-sided p at each of [`THRESHOLDS`] (`None` when undefined).
    pub p_at_threshold: Vec<Option<f64>>,
    /// Two-sided p of the [`score`]s.
    pub p_score: Option<f64>,
}

/// One mapping's row of Table 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MappingUse {
    /// The mapping's kind ([`MAPPING_KINDS`]).
    pub kind: &'static str,
    /// Share of decisions that chose it, 0..=1.
    pub share: f64,
    /// Mean MC3D state `[x, y, vx, vy]` where it was chosen; `None` if never chosen.
    pub mean_state: Option<[f64; 4]>,
}

/// Table 2 for one Value-Addition agent: its mapping choices pooled over trials.
#[derive(Debug, Clone, PartialEq)]
pub struct UsageTable {
    /// The agent.
    pub agent: &'static str,
    /// The pooled usage counts.
    pub usage: Usage,
    /// One row per mapping of the pool, in pool order.
    pub mappings: Vec<MappingUse>,
}

/// A claim of §5.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Claim {
    /// Value-Addition (mean) beats no transfer (p < 0.05).
    ValueAdditionBeatsNoTransfer,
    /// A random mapping is worse than no transfer.
    RandomMappingWorse,
    /// The mean criterion beats the max criterion (p < 0.05).
    MeanBeatsMax,
    /// Value-Addition is at least as good as Q-value reuse with Table 1's mapping.
    AtLeastAsGoodAsReuse,
    /// Value-Addition never selects mappings with non-intuitive actions (5 and 6).
    NoNonIntuitiveActions,
    /// Value-Addition selects intuitive mappings (0–3) most of the time.
    MostlyIntuitive,
}

/// What the measurement says about a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Reproduced (significantly, where the claim asks for significance).
    Reproduced,
    /// The measured direction is the claim's, the difference is not significant.
    DirectionNotSignificant,
    /// Not reproduced.
    NotReproduced,
    /// The mean goes against the claim, the difference is not significant.
    NotReproducedNotSignificant,
}

/// The numbers behind a verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Evidence {
    /// Mean [`score`]s (environment steps) of the two agents compared and the two-sided
    /// p of Welch's test and of the paired test (a trial's agents share its source, so
    /// trials pair them).
    Scores {
        /// The claim's first agent.
        a: f64,
        /// The agent it is compared with.
        b: f64,
        /// Welch two-sided p (`None` when undefined).
        p: Option<f64>,
        /// Paired two-sided p over trials (`None` when undefined).
        p_paired: Option<f64>,
    },
    /// The share (0..=1) of [`VA_MEAN`]'s decisions that chose the claim's mappings.
    Share(f64),
}

/// A claim of the paper and what we measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// The claim.
    pub claim: Claim,
    /// The outcome, by Welch's test where a test decides it.
    pub outcome: Outcome,
    /// The outcome by the paired test (the same as `outcome` for the usage claims).
    pub outcome_paired: Outcome,
    /// The numbers behind it.
    pub evidence: Evidence,
}

/// The full analysis of a set of trials.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The settings.
    pub settings: RecordSettings,
    /// Number of trials.
    pub trials: usize,
    /// Per agent, in [`AGENTS`] order.
    pub agents: Vec<AgentAnalysis>,
    /// Every agent but [`VA_MEAN`] tested against it, in [`AGENTS`] order.
    pub comparisons: Vec<Comparison>,
    /// Table 2 for Value-Addition (mean), then (max).
    pub table2: Vec<UsageTable>,
    /// The claims of §5.1.
    pub verdicts: Vec<Verdict>,
    /// Per agent run (trials in order, agents within a trial in record order): the
    /// [`reach`] of each of [`THRESHOLDS`].
    pub run_reaches: Vec<Vec<Reach>>,
    /// Per agent, in [`AGENTS`] order: `(last episode of the window, mean steps to goal)`
    /// over trials in consecutive windows of 10 target episodes.
    pub learning_curves: Vec<Vec<(f64, f64)>>,
}

/// The two agents' score summaries with the Welch and the paired two-sided p.
fn compare(
    a: &str,
    b: &str,
    trials: &[TrialResult],
) -> (Summary, Summary, Option<f64>, Option<f64>) {
    // Runs come in trial order, one per agent and trial, so index i pairs trial i's.
    let sa: Vec<f64> = runs_of(trials, a).iter().map(|r| score(&r.steps)).collect();
    let sb: Vec<f64> = runs_of(trials, b).iter().map(|r| score(&r.steps)).collect();
    let p = welch_t_test(&sa, &sb).map(|w| w.p_two_sided);
    let p_paired = paired_t_test(&sa, &sb).map(|t| t.p_two_sided);
    (Summary::of(&sa), Summary::of(&sb), p, p_paired)
}

fn reached(runs: &[&AgentRun], threshold: f64) -> Reached {
    let times: Vec<f64> = runs
        .iter()
        .map(|r| reach(&r.steps, threshold))
        .filter(|r| !r.censored)
        .map(|r| r.steps as f64 / 1000.0)
        .collect();
    Reached {
        thousands_of_steps: (!times.is_empty()).then(|| Summary::of(&times)),
        reached: times.len(),
        runs: runs.len(),
    }
}

fn agent_analysis(name: &'static str, trials: &[TrialResult], va_tail: &[f64]) -> AgentAnalysis {
    let runs = runs_of(trials, name);
    let scores: Vec<f64> = runs.iter().map(|r| score(&r.steps) / 1000.0).collect();
    let tail: Vec<f64> = runs.iter().map(|r| asymptote(&r.steps)).collect();
    AgentAnalysis {
        name,
        time_to_threshold: THRESHOLDS.iter().map(|&t| reached(&runs, t)).collect(),
        score: Summary::of(&scores),
        asymptote: Summary::of(&tail),
        asymptote_p: if name == VA_MEAN {
            None
        } else {
            welch_t_test(va_tail, &tail).map(|w| w.p_two_sided)
        },
    }
}

fn comparison(name: &'static str, trials: &[TrialResult]) -> Comparison {
    let va_runs = runs_of(trials, VA_MEAN);
    let other = runs_of(trials, name);
    let p_at_threshold = THRESHOLDS
        .iter()
        .map(|&t| {
            let a: Vec<f64> = va_runs
                .iter()
                .map(|r| reach(&r.steps, t).steps as f64)
                .collect();
            let b: Vec<f64> = other
                .iter()
                .map(|r| reach(&r.steps, t).steps as f64)
                .collect();
            welch_t_test(&a, &b).map(|w| w.p_two_sided)
        })
        .collect();
    let (_, _, p_score, _) = compare(VA_MEAN, name, trials);
    Comparison {
        name,
        p_at_threshold,
        p_score,
    }
}

fn usage_table(agent: &'static str, trials: &[TrialResult]) -> UsageTable {
    let mut usage = Usage::empty();
    for r in runs_of(trials, agent) {
        usage.add(&r.usage);
    }
    let mappings = MAPPING_KINDS
        .iter()
        .enumerate()
        .map(|(i, &kind)| MappingUse {
            kind,
            share: usage.share(i),
            mean_state: usage.mean_state(i),
        })
        .collect();
    UsageTable {
        agent,
        usage,
        mappings,
    }
}

/// The verdicts on the claims of §5.1, given Table 2 of Value-Addition (mean).
fn verdicts(trials: &[TrialResult], usage: &Usage) -> Vec<Verdict> {
    let significance = |better: bool, p: Option<f64>| match (better, p) {
        (true, Some(p)) if p < 0.05 => Outcome::Reproduced,
        (true, _) => Outcome::DirectionNotSignificant,
        (false, _) => Outcome::NotReproduced,
    };
    let mut out = Vec::new();
    // A claim that `a` beats `b` (lower score) or, with `worse`, that it is worse.
    let mut better = |claim, a: &str, b: &str, worse: bool| {
        let (sa, sb, p, p_paired) = compare(a, b, trials);
        let holds = if worse {
            sa.mean > sb.mean
        } else {
            sa.mean < sb.mean
        };
        out.push(Verdict {
            claim,
            outcome: significance(holds, p),
            outcome_paired: significance(holds, p_paired),
            evidence: Evidence::Scores {
                a: sa.mean,
                b: sb.mean,
                p,
                p_paired,
            },
        });
    };
    better(
        Claim::ValueAdditionBeatsNoTransfer,
        VA_MEAN,
        NO_TRANSFER,
        false,
    );
    better(Claim::RandomMappingWorse, RANDOM, NO_TRANSFER, true);
    better(Claim::MeanBeatsMax, VA_MEAN, VA_MAX, false);
    let (va, qr, p, p_paired) = compare(VA_MEAN, REUSE, trials);
    let at_least = |p: Option<f64>| {
        if va.mean <= qr.mean {
            Outcome::Reproduced
        } else if p.is_some_and(|p| p < 0.05) {
            Outcome::NotReproduced
        } else {
            Outcome::NotReproducedNotSignificant
        }
    };
    out.push(Verdict {
        claim: Claim::AtLeastAsGoodAsReuse,
        outcome: at_least(p),
        outcome_paired: at_least(p_paired),
        evidence: Evidence::Scores {
            a: va.mean,
            b: qr.mean,
            p,
            p_paired,
        },
    });
    let non_intuitive_actions: f64 = [5, 6].iter().map(|&i| usage.share(i)).sum();
    let intuitive: f64 = (0..4).map(|i| usage.share(i)).sum();
    let reproduced_if = |yes: bool| {
        if yes {
            Outcome::Reproduced
        } else {
            Outcome::NotReproduced
        }
    };
    let none_non_intuitive = reproduced_if(usage.chosen[5] + usage.chosen[6] == 0);
    out.push(Verdict {
        claim: Claim::NoNonIntuitiveActions,
        outcome: none_non_intuitive,
        outcome_paired: none_non_intuitive,
        evidence: Evidence::Share(non_intuitive_actions),
    });
    let mostly = reproduced_if(intuitive > 0.5);
    out.push(Verdict {
        claim: Claim::MostlyIntuitive,
        outcome: mostly,
        outcome_paired: mostly,
        evidence: Evidence::Share(intuitive),
    });
    out
}

fn learning_curve(runs: &[&AgentRun]) -> Vec<(f64, f64)> {
    let len = runs.iter().map(|r| r.steps.len()).min().unwrap_or(0);
    (0..len / 10)
        .map(|w| {
            let sum: f64 = runs
                .iter()
                .map(|r| {
                    r.steps[w * 10..w * 10 + 10]
                        .iter()
                        .map(|&s| f64::from(s))
                        .sum::<f64>()
                })
                .sum();
            ((w * 10 + 10) as f64, sum / (10 * runs.len()) as f64)
        })
        .collect()
}

/// Analyses the trials: times to threshold, scores, tests, Table 2 and verdicts.
///
/// # Panics
/// If `trials` is empty.
pub fn analyse(settings: RecordSettings, trials: &[TrialResult]) -> Analysis {
    assert!(!trials.is_empty(), "no trials to analyse");
    let names: Vec<&'static str> = AGENTS.iter().map(|a| a.name()).collect();
    let va_tail: Vec<f64> = runs_of(trials, VA_MEAN)
        .iter()
        .map(|r| asymptote(&r.steps))
        .collect();
    let table2: Vec<UsageTable> = [VA_MEAN, VA_MAX]
        .into_iter()
        .map(|a| usage_table(a, trials))
        .collect();
    Analysis {
        settings,
        trials: trials.len(),
        agents: names
            .iter()
            .map(|&n| agent_analysis(n, trials, &va_tail))
            .collect(),
        comparisons: names
            .iter()
            .filter(|&&n| n != VA_MEAN)
            .map(|&n| comparison(n, trials))
            .collect(),
        verdicts: verdicts(trials, &table2[0].usage),
        table2,
        run_reaches: trials
            .iter()
            .flat_map(|t| t.agents.iter())
            .map(|r| THRESHOLDS.iter().map(|&t| reach(&r.steps, t)).collect())
            .collect(),
        learning_curves: names
            .iter()
            .map(|n| learning_curve(&runs_of(trials, n)))
            .collect(),
    }
}
