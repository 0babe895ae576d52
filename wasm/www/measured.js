// The measured Mountain Car 2D -> 3D results that the page quotes, copied from the
// top-level README.md ("Mountain Car 2D → 3D transfer (§5.1)"). e2e/e2e.mjs checks that
// every figure here still appears there, word for word, so the page cannot drift from
// the README.

/** Where the figures come from (build.sh copies the README into pkg/). */
export const SOURCE = {
  href: 'pkg/README.md',
  section: 'Mountain Car 2D → 3D transfer (§5.1)',
  command: 'cargo run --release --example mc_transfer -- --full',
  trials: 15,
};

/**
 * Per agent, the README's table row: score (mean time to threshold over 8 thresholds, in
 * thousands of steps, ± standard error), time to 1000 and to 300 steps per episode (k
 * steps, ± sd over trials), asymptote (mean steps of the last 100 episodes).
 */
export const AGENTS = {
  'no-transfer': {
    label: 'no transfer', short: 'No transfer',
    score: '673.0 ± 6.8', t1000: '707 ± 44 sd', t300: '935 ± 37 sd', asymptote: '229.2 ± 7.7',
  },
  'random-mapping': {
    label: 'random mapping', short: 'Random mapping',
    score: '1201.4 ± 16.4', t1000: '1253 ± 72 sd', t300: '1569 ± 58 sd', asymptote: '284.9 ± 4.4',
  },
  'q-value-reuse': {
    label: "Q-value reuse, Table 1's mapping", short: 'Q-value reuse (Table 1)',
    score: '456.2 ± 14.4', t1000: '451 ± 160 sd', t300: '759 ± 50 sd', asymptote: '223.3 ± 10.2',
  },
  'value-addition-max': {
    label: 'Value-Addition, max-Q', short: 'Value-Addition (max)',
    score: '685.8 ± 6.9', t1000: '709 ± 42 sd', t300: '949 ± 43 sd', asymptote: '223.7 ± 7.7',
  },
  'value-addition-mean': {
    label: 'Value-Addition, mean-Q', short: 'Value-Addition (mean)',
    score: '677.1 ± 5.8', t1000: '700 ± 32 sd', t300: '948 ± 48 sd', asymptote: '219.1 ± 5.9',
  },
};

/** The README's Welch tests, all of Value-Addition (mean) against another agent (score). */
export const WELCH_VA_MEAN = {
  intro: 'Welch p of Value-Addition (mean) against:',
  p: {
    'no-transfer': { phrase: 'no transfer 0.650 (score)', p: '0.650' },
    'random-mapping': { phrase: 'random mapping 2e-16', p: '2e-16' },
    'q-value-reuse': { phrase: 'Q-value reuse 2e-11', p: '2e-11' },
    'value-addition-max': { phrase: 'Value-Addition (max) 0.342 (score)', p: '0.342' },
  },
};

/** Which mappings Value-Addition (mean) chose over the 15 trials. */
export const MAPPING_4 = {
  phrase: 'Value-Addition (mean) chose mapping 4 ("intuitive actions, not states") in 89.8 % of decisions',
  share: '89.8 %',
};

/**
 * The reading of Algorithm 1 under which every Value-Addition figure above was measured
 * (the core's Reading::PAPER, the default of mc_transfer). No figure of the README is of
 * another reading yet: the page says "not measured yet" for one.
 */
export const MEASURED_READING = { start: 'negative-infinity', recognition: 'none', ties: 'first' };
