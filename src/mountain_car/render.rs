//! The output of the Mountain Car transfer experiment, built from an [`Analysis`]: the
//! text report (tables and verdicts), `results.json`, two CSV files, and Fig. 2 and the
//! learning curves as SVG.
//! Every number shown was computed by the analysis; this module only formats it.

use crate::formats::{Ordered, to_json_pretty, write_csv};
use crate::mountain_car::analysis::{AgentAnalysis, Analysis, Claim, Evidence, Outcome, Verdict};
use crate::mountain_car::experiment::{THRESHOLD_WINDOW, THRESHOLDS, TrialResult};
use crate::mountain_car::records::PAPER_SOURCE_BITS;
use crate::plot::{Plot, Series};
use crate::reading::describe;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use td_transfer::reading::Reading;

fn fmt_p(p: Option<f64>) -> String {
    match p {
        None => "n/a".into(),
        Some(p) if p < 0.001 => format!("{p:.0e}"),
        Some(p) => format!("{p:.3}"),
    }
}

/// The claim in a few words.
pub fn claim_text(claim: Claim) -> &'static str {
    match claim {
        Claim::ValueAdditionBeatsNoTransfer => "Value-Addition (mean) beats no transfer (p < 0.05)",
        Claim::RandomMappingWorse => "a random mapping is worse than no transfer",
        Claim::MeanBeatsMax => "the mean criterion beats the max criterion (p < 0.05)",
        Claim::AtLeastAsGoodAsReuse => {
            "Value-Addition is at least as good as Q-value reuse with Table 1's mapping"
        }
        Claim::NoNonIntuitiveActions => {
            "Value-Addition never selects mappings with non-intuitive actions"
        }
        Claim::MostlyIntuitive => {
            "Value-Addition selects intuitive mappings most of the time (paper: 59.8%)"
        }
    }
}

/// "reproduced", "not reproduced", or a qualified reading.
pub fn outcome_text(outcome: Outcome) -> &'static str {
    match outcome {
        Outcome::Reproduced => "reproduced",
        Outcome::DirectionNotSignificant => "direction reproduced, not significant",
        Outcome::NotReproduced => "not reproduced",
        Outcome::NotReproducedNotSignificant => {
            "not reproduced in the mean, difference not significant"
        }
    }
}

/// The numbers behind a verdict, as one phrase.
pub fn evidence_text(v: &Verdict) -> String {
    match (v.claim, v.evidence) {
        (_, Evidence::Scores { a, b, p, p_paired }) => {
            let paired = if v.outcome_paired == v.outcome {
                String::new()
            } else {
                format!(" ({} by the paired test)", outcome_text(v.outcome_paired))
            };
            format!(
                "score {a:.0} vs {b:.0} steps, Welch p = {}, paired p = {}{paired}",
                fmt_p(p),
                fmt_p(p_paired)
            )
        }
        (Claim::NoNonIntuitiveActions, Evidence::Share(s)) => {
            format!("mappings 5 and 6 chosen in {:.2}% of decisions", 100.0 * s)
        }
        (_, Evidence::Share(s)) => format!("mappings 0-3 chosen in {:.1}% of decisions", 100.0 * s),
    }
}

fn write_header(text: &mut String, a: &Analysis) {
    let settings = &a.settings;
    let _ = writeln!(
        text,
        "Mountain Car 2D -> 3D transfer: {} trials, source {} episodes, target {} episodes, base seed {}{}{}{}\n",
        a.trials,
        settings.source_episodes,
        settings.target_episodes,
        settings.base_seed,
        if settings.clamp_source_states {
            ", mapped source states clamped to MC2D's bounds (not the paper's method)"
        } else {
            ""
        },
        if settings.source_bits == PAPER_SOURCE_BITS {
            String::new()
        } else {
            format!(", source table 2^{}", settings.source_bits)
        },
        // The default reading is left unsaid, so that reports of it read as before.
        if settings.reading == Reading::PAPER {
            String::new()
        } else {
            format!("\nValue-Addition reading: {}", describe(settings.reading))
        }
    );
}

fn write_time_to_threshold(text: &mut String, agents: &[AgentAnalysis]) {
    let _ = writeln!(
        text,
        "Time to threshold: target-task environment steps (thousands) until the mean of the last {THRESHOLD_WINDOW} episodes is at or below the threshold;\nmean ± sd over trials that reached it, [reached/trials]; '-' when none did."
    );
    let _ = write!(text, "{:<22}", "threshold (steps)");
    for t in THRESHOLDS {
        let _ = write!(text, "{:>17}", t);
    }
    let _ = writeln!(text);
    for agent in agents {
        let _ = write!(text, "{:<22}", agent.name);
        for r in &agent.time_to_threshold {
            let cell = match r.thousands_of_steps {
                None => format!("- [0/{}]", r.runs),
                Some(s) => format!("{:.0}±{:.0} [{}/{}]", s.mean, s.std_dev, r.reached, r.runs),
            };
            let _ = write!(text, "{cell:>17}");
        }
        let _ = writeln!(text);
    }
}

fn write_tests(text: &mut String, a: &Analysis) {
    let _ = writeln!(
        text,
        "\nWelch t-tests, Value-Addition (mean) against each agent, time to threshold in steps (censored runs at their full length):"
    );
    let _ = write!(text, "{:<22}", "p-value at threshold");
    for t in THRESHOLDS {
        let _ = write!(text, "{:>9}", t);
    }
    let _ = writeln!(text, "{:>12}", "score");
    for c in &a.comparisons {
        let _ = write!(text, "{:<22}", c.name);
        for &p in &c.p_at_threshold {
            let _ = write!(text, "{:>9}", fmt_p(p));
        }
        let _ = writeln!(text, "{:>12}", fmt_p(c.p_score));
    }
}

fn write_scores(text: &mut String, agents: &[AgentAnalysis]) {
    let _ = writeln!(
        text,
        "\nScore = time to threshold averaged over the {} thresholds (thousands of steps; lower is better), mean ± standard error:",
        THRESHOLDS.len()
    );
    for agent in agents {
        let s = &agent.score;
        let _ = writeln!(
            text,
            "  {:<22} {:>9.1} ± {:.1}",
            agent.name,
            s.mean,
            s.std_error()
        );
    }
    let _ = writeln!(
        text,
        "\nAsymptote = mean steps over the last 100 target episodes, mean ± standard error; Welch p against Value-Addition (mean):"
    );
    for agent in agents {
        let s = &agent.asymptote;
        let _ = writeln!(
            text,
            "  {:<22} {:>8.1} ± {:.1}   p = {}",
            agent.name,
            s.mean,
            s.std_error(),
            fmt_p(agent.asymptote_p)
        );
    }
}

fn write_table2(text: &mut String, a: &Analysis) {
    for table in &a.table2 {
        let _ = writeln!(
            text,
            "\nTable 2 for {}: share of decisions and mean MC3D state where each mapping was chosen ({} decisions)",
            table.agent, table.usage.decisions
        );
        let _ = writeln!(
            text,
            "{:>3} {:<18} {:>7} {:>8} {:>8} {:>10} {:>10}",
            "#", "kind", "share%", "mean x", "mean y", "mean vx", "mean vy"
        );
        for (i, m) in table.mappings.iter().enumerate() {
            let share = 100.0 * m.share;
            let cells = m.mean_state.map_or("-".to_string(), |m| {
                format!("{:>8.3} {:>8.3} {:>10.5} {:>10.5}", m[0], m[1], m[2], m[3])
            });
            let _ = writeln!(text, "{i:>3} {:<18} {share:>7.1} {cells}", m.kind);
        }
    }
}

/// The text report: time to threshold, Welch tests, scores, asymptotes, Table 2 and the
/// verdicts on the claims of §5.1.
pub fn report(a: &Analysis) -> String {
    let mut text = String::new();
    write_header(&mut text, a);
    write_time_to_threshold(&mut text, &a.agents);
    write_tests(&mut text, a);
    write_scores(&mut text, &a.agents);
    write_table2(&mut text, a);
    let _ = writeln!(text, "\nClaims of §5.1:");
    for v in &a.verdicts {
        let _ = writeln!(
            text,
            "  [{}] {}: {}",
            outcome_text(v.outcome),
            claim_text(v.claim),
            evidence_text(v)
        );
    }
    text
}

/// `results.json`'s document; [`to_json_pretty`] prints it.
#[derive(Debug, Serialize)]
pub struct ResultsJson<'a> {
    settings: SettingsJson,
    verdicts: Vec<VerdictJson>,
    table2: Ordered<&'static str, Vec<MappingJson>>,
    runs: Vec<RunJson<'a>>,
}

#[derive(Debug, Serialize)]
struct SettingsJson {
    source_episodes: usize,
    target_episodes: usize,
    /// A string: JSON readers that hold numbers as `f64` would round a 64-bit seed.
    base_seed: String,
    trials: usize,
    clamp_source_states: bool,
    #[serde(skip_serializing_if = "is_paper_bits")]
    source_bits: u32,
    #[serde(flatten, with = "crate::reading::header")]
    reading: Reading,
    thresholds: &'static [f64],
}

fn is_paper_bits(bits: &u32) -> bool {
    *bits == PAPER_SOURCE_BITS
}

#[derive(Debug, Serialize)]
struct VerdictJson {
    claim: &'static str,
    verdict: &'static str,
    verdict_paired: &'static str,
    evidence: String,
}

#[derive(Debug, Serialize)]
struct MappingJson {
    mapping: usize,
    kind: &'static str,
    share: f64,
    mean_state: Option<[f64; 4]>,
}

#[derive(Debug, Serialize)]
struct RunJson<'a> {
    agent: &'a str,
    trial: usize,
    seed: String,
    time_to_threshold: Vec<ReachJson>,
    steps: &'a [u32],
}

#[derive(Debug, Serialize)]
struct ReachJson {
    threshold: f64,
    episodes: usize,
    steps: u64,
    censored: bool,
}

/// `results.json`: the settings, the verdicts, Table 2 and every run of `trials` (the
/// trials `a` was computed from) with its time to each threshold and its steps.
pub fn results_json<'a>(a: &Analysis, trials: &'a [TrialResult]) -> ResultsJson<'a> {
    let settings = &a.settings;
    let table2 = a
        .table2
        .iter()
        .map(|t| {
            let rows = t
                .mappings
                .iter()
                .enumerate()
                .map(|(i, m)| MappingJson {
                    mapping: i,
                    kind: m.kind,
                    share: m.share,
                    mean_state: m.mean_state,
                })
                .collect();
            (t.agent, rows)
        })
        .collect();
    let runs = trials
        .iter()
        .flat_map(|t| t.agents.iter())
        .zip(&a.run_reaches)
        .map(|(r, reaches)| RunJson {
            agent: &r.agent,
            trial: r.trial,
            seed: r.seed.to_string(),
            time_to_threshold: THRESHOLDS
                .iter()
                .zip(reaches)
                .map(|(&threshold, x)| ReachJson {
                    threshold,
                    episodes: x.episodes,
                    steps: x.steps,
                    censored: x.censored,
                })
                .collect(),
            steps: &r.steps,
        })
        .collect();
    ResultsJson {
        settings: SettingsJson {
            source_episodes: settings.source_episodes,
            target_episodes: settings.target_episodes,
            base_seed: settings.base_seed.to_string(),
            trials: a.trials,
            clamp_source_states: settings.clamp_source_states,
            source_bits: settings.source_bits,
            reading: settings.reading,
            thresholds: &THRESHOLDS,
        },
        verdicts: a
            .verdicts
            .iter()
            .map(|v| VerdictJson {
                claim: claim_text(v.claim),
                verdict: outcome_text(v.outcome),
                verdict_paired: outcome_text(v.outcome_paired),
                evidence: evidence_text(v),
            })
            .collect(),
        table2: Ordered(table2),
        runs,
    }
}

/// Fig. 2: mean time to threshold (thousands of steps, over trials that reached it)
/// against the threshold, one line per agent, with ± standard-error bands.
pub fn time_to_threshold_plot(a: &Analysis) -> Plot {
    let mut plot = Plot::new(
        "Mountain Car 3D: time to threshold (Fig. 2)",
        "threshold (steps to goal, mean of 10 episodes)",
        "target training time (thousands of steps)",
    );
    for agent in &a.agents {
        let mut points = Vec::new();
        let mut err = Vec::new();
        for (t, r) in THRESHOLDS.iter().zip(&agent.time_to_threshold) {
            match r.thousands_of_steps {
                None => {
                    points.push((*t, f64::NAN));
                    err.push(f64::NAN);
                }
                Some(s) => {
                    points.push((*t, s.mean));
                    err.push(s.std_error());
                }
            }
        }
        plot.series
            .push(Series::new(agent.name, points).with_y_err(err));
    }
    plot
}

/// Learning curves: steps per episode, mean over trials in windows of 10 episodes.
pub fn learning_curve_plot(a: &Analysis) -> Plot {
    let mut plot = Plot::new(
        "Mountain Car 3D learning curves (10-episode means)",
        "target episode",
        "steps to goal",
    );
    plot.log_y = true;
    for (agent, curve) in a.agents.iter().zip(&a.learning_curves) {
        plot.series.push(Series::new(agent.name, curve.clone()));
    }
    plot
}

/// Writes `report.txt`, `results.json`, `time_to_threshold.csv`, `curves.csv`,
/// `time_to_threshold.svg` and `learning_curves.svg` into `dir`; `trials` are the trials
/// `analysis` was computed from.
///
/// # Errors
/// Any I/O error.
pub fn write_outputs(
    dir: &Path,
    analysis: &Analysis,
    trials: &[TrialResult],
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("report.txt"), report(analysis))?;
    std::fs::write(
        dir.join("results.json"),
        to_json_pretty(&results_json(analysis, trials))?,
    )?;
    let mut rows = Vec::new();
    let mut curve_rows = Vec::new();
    let runs = trials.iter().flat_map(|t| t.agents.iter());
    for (r, reaches) in runs.zip(&analysis.run_reaches) {
        for (t, x) in THRESHOLDS.iter().zip(reaches) {
            rows.push(vec![
                r.agent.clone(),
                r.trial.to_string(),
                r.seed.to_string(),
                t.to_string(),
                x.episodes.to_string(),
                x.steps.to_string(),
                x.censored.to_string(),
            ]);
        }
        for (e, s) in r.steps.iter().enumerate() {
            curve_rows.push(vec![
                r.agent.clone(),
                r.trial.to_string(),
                (e + 1).to_string(),
                s.to_string(),
            ]);
        }
    }
    write_csv(
        &dir.join("time_to_threshold.csv"),
        &[
            "agent",
            "trial",
            "seed",
            "threshold",
            "episodes",
            "steps",
            "censored",
        ],
        &rows,
    )?;
    write_csv(
        &dir.join("curves.csv"),
        &["agent", "trial", "episode", "steps"],
        &curve_rows,
    )?;
    std::fs::write(
        dir.join("time_to_threshold.svg"),
        time_to_threshold_plot(analysis).to_svg(),
    )?;
    std::fs::write(
        dir.join("learning_curves.svg"),
        learning_curve_plot(analysis).to_svg(),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_values_print_as_the_report_shows_them() {
        assert_eq!(fmt_p(None), "n/a");
        assert_eq!(fmt_p(Some(0.0004)), "4e-4");
        assert_eq!(fmt_p(Some(0.05)), "0.050");
    }
}
