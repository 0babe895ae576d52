//! Which reading of Algorithm 1 gives which verdict (issue 15): the Mountain Car
//! experiment of [`crate::mountain_car::experiment`] over a grid of readings
//! ([`td_transfer::reading`]) and source table sizes.
//!
//! # The grid
//! Per source size (default 2^12, 2^16, 2^20): best start × recognition with first of
//! ties, and the zero start × recognition with random ties ([`readings`]: 9 readings).
//! A *unit* is one (source size, trial): its source is trained once, the three agents
//! that have no Value-Addition decision (no transfer, random mapping, Q-value reuse) run
//! once, and the two Value-Addition agents run once per reading. Seeds are
//! [`crate::mountain_car::experiment`]'s, whatever the source size or reading, so the
//! cell (negative-infinity, none, first, 2^20) is exactly `mc_transfer` with the same
//! trials and episodes.
//!
//! # Record file (format version 1)
//! JSON Lines as [`crate::formats`] writes them. Header: `format`
//! ([`FORMAT`]), `version`, `lines`, `trials`, `source_episodes`, `target_episodes`,
//! `base_seed` and `source_bits` (the sizes, log2), and for a shard `shard` (`"I/N"`,
//! units `k` with `k % N == I`, unit `k` being size `k / trials`, trial `k % trials`).
//! Lines: `{"kind":"source","bits":…,"trial":…,"steps":[…]}` per unit, then one
//! `{"kind":"agent","bits":…,"trial":…,"agent":…,"seed":…,"steps":[…],"decisions":…,"chosen":[…],"state_sum":[[…]]}`
//! per agent run, the Value-Addition runs with their reading's `start`, `recognition`
//! and `ties` (the fields of `mc_transfer`'s records otherwise).

use crate::formats::{Real, RecordsError, read_json_lines, write_json_lines};
use crate::mountain_car::analysis::{Analysis, Outcome, analyse};
use crate::mountain_car::experiment::{
    AGENTS, AgentRun, POOL_SIZE, Settings, TrialResult, Usage, run_agent, source_table,
    train_source,
};
use crate::mountain_car::records::RecordSettings;
use crate::trials::{Shard, ShardPart, check_shard_set, trial_seed};
use serde::{Deserialize, Serialize};
use td_transfer::Error;
use td_transfer::reading::{BestStart, Reading, Recognition, Ties};
use td_transfer::rng::derive_seed;
use td_transfer::transfer::TransferMethod;

/// The `"format"` of the header line.
pub const FORMAT: &str = "td-transfer/mc_sensitivity-records";

/// The format version this build writes and reads.
pub const VERSION: u32 = 1;

/// The source sizes of the grid, log2.
pub const SOURCE_BITS: [u32; 3] = [12, 16, 20];

/// The readings of the grid, in report order: every start × recognition with first of
/// ties, then the zero start × recognition with random ties.
pub fn readings() -> Vec<Reading> {
    let mut out = Vec::new();
    for ties in [Ties::First, Ties::Random] {
        for start in [BestStart::Zero, BestStart::NegativeInfinity] {
            if ties == Ties::Random && start == BestStart::NegativeInfinity {
                continue;
            }
            for &recognition in Recognition::ALL {
                out.push(Reading {
                    start,
                    recognition,
                    ties,
                });
            }
        }
    }
    out
}

/// The settings of a grid run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct GridSettings {
    /// Trials per source size.
    pub trials: usize,
    /// MC2D source training episodes.
    pub source_episodes: usize,
    /// MC3D target episodes per agent.
    pub target_episodes: usize,
    /// Base seed (trial seeds as `mc_transfer`'s).
    pub base_seed: u64,
    /// The source sizes, log2.
    pub source_bits: Vec<u32>,
}

impl GridSettings {
    /// Units in the grid: sizes × trials.
    pub fn units(&self) -> usize {
        self.source_bits.len() * self.trials
    }

    /// The (source bits, trial) of unit `k`.
    pub fn unit(&self, k: usize) -> (u32, usize) {
        (self.source_bits[k / self.trials], k % self.trials)
    }

    /// The `mc_transfer` record settings of one cell.
    pub fn cell(&self, source_bits: u32, reading: Reading) -> RecordSettings {
        RecordSettings {
            source_bits,
            reading,
            ..RecordSettings::paper(
                self.source_episodes,
                self.target_episodes,
                self.base_seed,
                false,
            )
        }
    }
}

/// What one unit measured.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitResult {
    /// log2 of the source table.
    pub bits: u32,
    /// The trial.
    pub trial: usize,
    /// Steps of every source episode.
    pub source_steps: Vec<u32>,
    /// The agents without a Value-Addition decision, and the Value-Addition agents of
    /// every reading (`Some`).
    pub runs: Vec<(Option<Reading>, AgentRun)>,
}

/// Runs unit `k` of `grid` under `readings`.
///
/// # Errors
/// Any error of learning or transfer.
pub fn run_unit(grid: &GridSettings, readings: &[Reading], k: usize) -> Result<UnitResult, Error> {
    let (bits, trial) = grid.unit(k);
    let mut settings = Settings::of(&grid.cell(bits, Reading::PAPER));
    let t = trial_seed(grid.base_seed, trial);
    let (source, source_steps) = train_source(&settings.source, derive_seed(t, 0))?;
    let source = source_table(&source)?;
    let mut runs = Vec::new();
    for (a, &method) in AGENTS.iter().enumerate() {
        let seed = derive_seed(t, a as u64 + 1);
        let decides = matches!(method, TransferMethod::ValueAddition(_));
        let these: Vec<Option<Reading>> = if decides {
            readings.iter().copied().map(Some).collect()
        } else {
            vec![None]
        };
        for reading in these {
            settings.reading = reading.unwrap_or(Reading::PAPER);
            let (steps, usage) = run_agent(method, &source, &settings, seed)?;
            runs.push((
                reading,
                AgentRun {
                    agent: method.name().to_string(),
                    trial,
                    seed,
                    steps,
                    usage,
                },
            ));
        }
    }
    Ok(UnitResult {
        bits,
        trial,
        source_steps,
        runs,
    })
}

/// The trials of one cell in trial order, each with its five agents in [`AGENTS`] order.
pub fn cell_trials(units: &[UnitResult], bits: u32, reading: Reading) -> Vec<TrialResult> {
    let mut mine: Vec<&UnitResult> = units.iter().filter(|u| u.bits == bits).collect();
    mine.sort_by_key(|u| u.trial);
    mine.iter()
        .map(|u| TrialResult {
            trial: u.trial,
            source_steps: u.source_steps.clone(),
            agents: AGENTS
                .iter()
                .filter_map(|m| {
                    u.runs
                        .iter()
                        .find(|(r, a)| a.agent == m.name() && r.is_none_or(|r| r == reading))
                        .map(|(_, a)| a.clone())
                })
                .collect(),
        })
        .collect()
}

/// One cell analysed.
#[derive(Debug, Clone)]
pub struct CellAnalysis {
    /// The reading.
    pub reading: Reading,
    /// log2 of the source table.
    pub bits: u32,
    /// `mc_transfer`'s analysis of the cell's trials.
    pub analysis: Analysis,
}

/// Analyses every cell of the grid, sizes in `grid` order, readings in [`readings`] order.
pub fn analyse_grid(grid: &GridSettings, units: &[UnitResult]) -> Vec<CellAnalysis> {
    let mut out = Vec::new();
    for &bits in &grid.source_bits {
        for reading in readings() {
            let trials = cell_trials(units, bits, reading);
            if trials.len() >= 2 {
                out.push(CellAnalysis {
                    reading,
                    bits,
                    analysis: analyse(grid.cell(bits, reading), &trials),
                });
            }
        }
    }
    out
}

/// An outcome as the sensitivity JSON names it.
pub fn verdict_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Reproduced => "reproduced",
        Outcome::DirectionNotSignificant => "direction",
        Outcome::NotReproduced | Outcome::NotReproducedNotSignificant => "not reproduced",
    }
}

#[derive(Serialize, Deserialize)]
struct Header {
    #[serde(flatten)]
    settings: GridSettings,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shard: Option<Shard>,
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum Line {
    Source {
        bits: u32,
        trial: usize,
        steps: Vec<u32>,
    },
    Agent {
        bits: u32,
        trial: usize,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        start: Option<String>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        recognition: Option<String>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ties: Option<String>,
        agent: String,
        seed: u64,
        steps: Vec<u32>,
        decisions: u64,
        chosen: [u64; POOL_SIZE],
        state_sum: Box<[[Real; 4]; POOL_SIZE]>,
    },
}

/// Writes the record file of `units` (a whole grid, or the shard `shard`).
pub fn records_to_string(
    grid: &GridSettings,
    shard: Option<Shard>,
    units: &[UnitResult],
) -> String {
    let mut lines = Vec::new();
    for u in units {
        lines.push(Line::Source {
            bits: u.bits,
            trial: u.trial,
            steps: u.source_steps.clone(),
        });
        for (r, a) in &u.runs {
            lines.push(Line::Agent {
                bits: u.bits,
                trial: u.trial,
                start: r.map(|r| r.start.name().to_string()),
                recognition: r.map(|r| r.recognition.name().to_string()),
                ties: r.map(|r| r.ties.name().to_string()),
                agent: a.agent.clone(),
                seed: a.seed,
                steps: a.steps.clone(),
                decisions: a.usage.decisions,
                chosen: a.usage.chosen,
                state_sum: Box::new(a.usage.state_sum.map(|s| s.map(Real))),
            });
        }
    }
    write_json_lines(
        FORMAT,
        VERSION,
        &Header {
            settings: grid.clone(),
            shard,
        },
        &lines,
    )
}

/// One record file read back.
#[derive(Debug, Clone)]
pub struct GridPart {
    /// The settings.
    pub settings: GridSettings,
    /// The shard, `None` for a whole grid.
    pub shard: Option<Shard>,
    /// The units, in file order.
    pub units: Vec<UnitResult>,
}

/// Parses a record file.
///
/// # Errors
/// A [`RecordsError`] for a file of another format or version, truncated or with a line
/// that does not parse; [`RecordsError::Invalid`] for an agent line before its unit's
/// source line or an unknown reading name.
pub fn part_from_str(text: &str) -> Result<GridPart, RecordsError> {
    let (header, lines): (Header, Vec<(usize, Line)>) = read_json_lines(text, FORMAT, VERSION)?;
    let mut units: Vec<UnitResult> = Vec::new();
    for (n, line) in lines {
        match line {
            Line::Source { bits, trial, steps } => units.push(UnitResult {
                bits,
                trial,
                source_steps: steps,
                runs: Vec::new(),
            }),
            Line::Agent {
                bits,
                trial,
                start,
                recognition,
                ties,
                agent,
                seed,
                steps,
                decisions,
                chosen,
                state_sum,
            } => {
                let invalid = |message: String| RecordsError::Invalid { line: n, message };
                let reading = match (start, recognition, ties) {
                    (None, None, None) => None,
                    (Some(s), Some(r), Some(t)) => Some(Reading {
                        start: BestStart::from_name(&s).map_err(|e| invalid(e.to_string()))?,
                        recognition: Recognition::from_name(&r)
                            .map_err(|e| invalid(e.to_string()))?,
                        ties: Ties::from_name(&t).map_err(|e| invalid(e.to_string()))?,
                    }),
                    _ => {
                        return Err(invalid(
                            "a reading needs start, recognition and ties".into(),
                        ));
                    }
                };
                let u = units
                    .iter_mut()
                    .rev()
                    .find(|u| u.bits == bits && u.trial == trial)
                    .ok_or_else(|| {
                        invalid(format!(
                            "agent line of unit 2^{bits}/{trial} before its source line"
                        ))
                    })?;
                u.runs.push((
                    reading,
                    AgentRun {
                        agent,
                        trial,
                        seed,
                        steps,
                        usage: Usage {
                            decisions,
                            chosen,
                            state_sum: state_sum.map(|s| s.map(|x| x.0)),
                        },
                    },
                ));
            }
        }
    }
    let runs = 3 + 2 * readings().len();
    if let Some(u) = units.iter().find(|u| u.runs.len() != runs) {
        return Err(RecordsError::Invalid {
            line: 0,
            message: format!(
                "unit 2^{}/{} has {} agent runs, a unit has {runs}",
                u.bits,
                u.trial,
                u.runs.len()
            ),
        });
    }
    Ok(GridPart {
        settings: header.settings,
        shard: header.shard,
        units,
    })
}

/// Combines a whole grid's file or every shard's once (same settings, each holding its
/// own units).
///
/// # Errors
/// [`RecordsError::Shards`] naming the first problem.
pub fn merge(parts: Vec<GridPart>) -> Result<(GridSettings, Vec<UnitResult>), RecordsError> {
    let summary: Vec<ShardPart> = parts
        .iter()
        .map(|p| {
            let s = &p.settings;
            let trials = s.trials;
            ShardPart {
                shard: p.shard.unwrap_or(Shard::WHOLE),
                total: s.units(),
                settings: vec![
                    ("trials", s.trials.to_string()),
                    ("source_episodes", s.source_episodes.to_string()),
                    ("target_episodes", s.target_episodes.to_string()),
                    ("base_seed", s.base_seed.to_string()),
                    ("source_bits", format!("{:?}", s.source_bits)),
                ],
                trials: p
                    .units
                    .iter()
                    .map(|u| {
                        let size = s.source_bits.iter().position(|&b| b == u.bits);
                        size.map_or(usize::MAX, |i| i * trials + u.trial)
                    })
                    .collect(),
            }
        })
        .collect();
    check_shard_set(&summary)?;
    let settings = parts[0].settings.clone();
    let mut units: Vec<UnitResult> = parts.into_iter().flat_map(|p| p.units).collect();
    units.sort_by_key(|u| {
        (
            settings.source_bits.iter().position(|&b| b == u.bits),
            u.trial,
        )
    });
    Ok((settings, units))
}

/// The thresholds (steps per episode) whose episodes-to-threshold the grid reports.
pub const REPORTED_THRESHOLDS: [f64; 5] = [4000.0, 3000.0, 2000.0, 1000.0, 400.0];

#[derive(Serialize)]
struct ClaimJson {
    id: String,
    claim: &'static str,
    verdict: &'static str,
    verdict_paired: &'static str,
    p_welch: Option<f64>,
    p_paired: Option<f64>,
}

#[derive(Serialize)]
struct ThresholdJson {
    threshold: f64,
    /// Mean episodes over the trials that reached it, `null` when none did.
    mean_episodes: Option<f64>,
    reached: usize,
}

#[derive(Serialize)]
struct UsageJson {
    mapping: usize,
    share: f64,
}

#[derive(Serialize)]
struct CellJson {
    start: &'static str,
    recognition: &'static str,
    source_bits: u32,
    ties: &'static str,
    claims: Vec<ClaimJson>,
    /// Value-Addition (mean)'s share of decisions per mapping.
    usage: Vec<UsageJson>,
    /// Value-Addition (mean)'s share of decisions with no mapping recognized.
    unrecognized: f64,
    /// Mean score (thousands of steps) per agent.
    score: crate::formats::Ordered<&'static str, f64>,
    /// Per agent, mean episodes to each of [`REPORTED_THRESHOLDS`] over the trials that
    /// reached it (`null` when none did) and how many did.
    episodes_to_threshold: crate::formats::Ordered<&'static str, Vec<ThresholdJson>>,
    /// Mean steps per episode over the last 100 episodes, per agent.
    asymptote: crate::formats::Ordered<&'static str, f64>,
}

fn cell_json(c: &CellAnalysis, units: &[UnitResult]) -> CellJson {
    use crate::mountain_car::analysis::{Evidence, reach};
    use crate::mountain_car::render::claim_text;
    let a = &c.analysis;
    let trials = cell_trials(units, c.bits, c.reading);
    let va = &a.table2[0];
    let chosen: u64 = va.usage.chosen.iter().sum();
    let decisions = va.usage.decisions.max(1) as f64;
    CellJson {
        start: c.reading.start.name(),
        recognition: c.reading.recognition.name(),
        source_bits: c.bits,
        ties: c.reading.ties.name(),
        claims: a
            .verdicts
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (p_welch, p_paired) = match v.evidence {
                    Evidence::Scores { p, p_paired, .. } => (p, p_paired),
                    Evidence::Share(_) => (None, None),
                };
                ClaimJson {
                    id: format!("C{}", i + 1),
                    claim: claim_text(v.claim),
                    verdict: verdict_name(v.outcome),
                    verdict_paired: verdict_name(v.outcome_paired),
                    p_welch,
                    p_paired,
                }
            })
            .collect(),
        usage: va
            .mappings
            .iter()
            .enumerate()
            .map(|(mapping, m)| UsageJson {
                mapping,
                share: m.share,
            })
            .collect(),
        unrecognized: (va.usage.decisions - chosen) as f64 / decisions,
        score: crate::formats::Ordered(a.agents.iter().map(|g| (g.name, g.score.mean)).collect()),
        episodes_to_threshold: crate::formats::Ordered(
            AGENTS
                .iter()
                .enumerate()
                .map(|(k, m)| {
                    let per = REPORTED_THRESHOLDS
                        .iter()
                        .map(|&t| {
                            let eps: Vec<f64> = trials
                                .iter()
                                .map(|tr| reach(&tr.agents[k].steps, t))
                                .filter(|r| !r.censored)
                                .map(|r| r.episodes as f64)
                                .collect();
                            let mean = (!eps.is_empty())
                                .then(|| eps.iter().sum::<f64>() / eps.len() as f64);
                            ThresholdJson {
                                threshold: t,
                                mean_episodes: mean,
                                reached: eps.len(),
                            }
                        })
                        .collect();
                    (m.name(), per)
                })
                .collect(),
        ),
        asymptote: crate::formats::Ordered(
            a.agents
                .iter()
                .map(|g| (g.name, g.asymptote.mean))
                .collect(),
        ),
    }
}

/// The grid as the JSON: `{"settings":…,"cells":[…]}`.
///
/// # Errors
/// Serialisation (none for finite numbers).
pub fn grid_json(
    grid: &GridSettings,
    cells: &[CellAnalysis],
    units: &[UnitResult],
) -> serde_json::Result<String> {
    #[derive(Serialize)]
    struct GridJson<'a> {
        settings: &'a GridSettings,
        cells: Vec<CellJson>,
    }
    crate::formats::to_json_pretty(&GridJson {
        settings: grid,
        cells: cells.iter().map(|c| cell_json(c, units)).collect(),
    })
}

fn mark(o: Outcome) -> &'static str {
    match o {
        Outcome::Reproduced => "yes",
        Outcome::DirectionNotSignificant => "dir",
        Outcome::NotReproduced | Outcome::NotReproducedNotSignificant => "no",
    }
}

/// The grid as a Markdown table: one row per cell, each claim's verdict by Welch /
/// paired test (`yes` reproduced, `dir` the claim's direction without significance, `no`
/// not reproduced), the five agents' mean scores and Value-Addition (mean)'s most chosen
/// mapping.
pub fn grid_table(cells: &[CellAnalysis]) -> String {
    let mut t = String::from(
        "| source | start | recognition | ties | C1 | C2 | C3 | C4 | C5 | C6 | none | random | reuse | VA max | VA mean | VA mean's top mapping |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cells {
        let a = &c.analysis;
        let verdicts: Vec<String> = a
            .verdicts
            .iter()
            .map(|v| {
                if v.outcome == v.outcome_paired {
                    mark(v.outcome).to_string()
                } else {
                    format!("{} / {}", mark(v.outcome), mark(v.outcome_paired))
                }
            })
            .collect();
        let scores: Vec<String> = a
            .agents
            .iter()
            .map(|g| format!("{:.1}", g.score.mean))
            .collect();
        let va = &a.table2[0];
        let top = va
            .mappings
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.share.total_cmp(&y.1.share))
            .map_or(String::from("-"), |(i, m)| {
                format!("#{i} ({:.1} %)", 100.0 * m.share)
            });
        t.push_str(&format!(
            "| 2^{} | {} | {} | {} | {} | {} | {} |\n",
            c.bits,
            c.reading.start.name(),
            c.reading.recognition.name(),
            c.reading.ties.name(),
            verdicts.join(" | "),
            scores.join(" | "),
            top
        ));
    }
    t
}

/// Score per cell and agent: x is the cell's row in [`grid_table`] (1-based), one line
/// per agent with ± standard-error bars.
pub fn score_plot(cells: &[CellAnalysis]) -> crate::plot::Plot {
    let mut plot = crate::plot::Plot::new(
        "Mountain Car 2D -> 3D: score per reading and source size",
        "cell (row of the table in docs/mc-sensitivity.md)",
        "score (thousands of steps, lower is better)",
    );
    plot.width = 960;
    for (k, m) in AGENTS.iter().enumerate() {
        let points = cells
            .iter()
            .enumerate()
            .map(|(i, c)| ((i + 1) as f64, c.analysis.agents[k].score.mean))
            .collect();
        let err = cells
            .iter()
            .map(|c| c.analysis.agents[k].score.std_error())
            .collect();
        plot.series
            .push(crate::plot::Series::new(m.name(), points).with_y_err(err));
    }
    plot
}
