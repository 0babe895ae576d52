//! Summary statistics over independent runs, and the t-tests that compare them.
//!
//! [`Summary`] gives the mean and spread of one sample; [`welch_t_test`] (two independent
//! samples) and [`paired_t_test`] (matched pairs) test a difference of means, with the
//! Student t distribution of the `statrs` crate (see [`t_test`]).

pub mod t_test;

pub use t_test::{PairedTest, WelchTest, paired_t_test, student_t_two_sided_p, welch_t_test};

/// Mean, sample standard deviation and standard error of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator; 0 for one value).
    pub std_dev: f64,
}

impl Summary {
    /// Summarises `values` (which must not be empty).
    ///
    /// # Panics
    /// If `values` is empty.
    pub fn of(values: &[f64]) -> Self {
        assert!(!values.is_empty(), "Summary::of needs at least one value");
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Self {
            n,
            mean,
            std_dev: var.sqrt(),
        }
    }

    /// Standard error of the mean, `std_dev / √n`.
    pub fn std_error(&self) -> f64 {
        self.std_dev / (self.n as f64).sqrt()
    }
}

/// Per-episode means over runs: `curves[r][e]` is run `r`'s value at episode `e`; returns
/// one [`Summary`] per episode (all runs must have the same length).
pub fn per_episode(curves: &[Vec<f64>]) -> Vec<Summary> {
    let episodes = curves.first().map_or(0, Vec::len);
    (0..episodes)
        .map(|e| Summary::of(&curves.iter().map(|c| c[e]).collect::<Vec<_>>()))
        .collect()
}

/// The mean of `curve[range]` for each run, summarised over runs.
pub fn window(curves: &[Vec<f64>], range: std::ops::Range<usize>) -> Summary {
    let means: Vec<f64> = curves
        .iter()
        .map(|c| c[range.clone()].iter().sum::<f64>() / range.len() as f64)
        .collect();
    Summary::of(&means)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_known_sample() {
        let s = Summary::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(s.mean, 5.0);
        assert!((s.std_dev - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert!((s.std_error() - s.std_dev / 8f64.sqrt()).abs() < 1e-12);
    }
}
