//! Student t-tests of a difference of means: Welch's test for two independent samples and
//! the paired test for matched samples.
//!
//! Both form their statistic here and take the two-sided p-value from the Student t
//! distribution of the `statrs` crate ([`statrs::distribution::StudentsT`], whose tail is the
//! regularized incomplete beta function `I_{df/(df+t²)}(df/2, 1/2)`), through
//! [`student_t_two_sided_p`].
//!
//! # Accuracy
//! Against SciPy 1.17.1 on the ten sample pairs in the tests (n = 2 to 30, p from 1 down to
//! 3e-15) the largest relative errors are 6e-15 for t, 4e-16 for df and 2e-13 for the
//! two-sided p-value; `statrs`'s regularized incomplete beta function agrees with SciPy's
//! `betainc` to 2e-13 relative on the test's nine points.
//!
//! Against 50-digit mpmath 1.3.0 (`betainc(df/2, 1/2, 0, df/(df+t²), regularized=True)`),
//! largest relative error of the p-value over t = 0.5, 1.5, 2.5, 4, 8, with the hand-written
//! incomplete beta and Lanczos `ln Γ` that this module replaced (`src/welch.rs` up to commit
//! 182ee7d) for comparison:
//!
//! | df | `statrs` 0.18.0 | hand-written |
//! |---|---|---|
//! | 10 | 5e-15 | 2e-14 |
//! | 100 | 1e-12 | 5e-14 |
//! | 10⁴ | 1e-11 | 4e-12 |
//! | 10⁶ | 2e-9 | 2e-9 |
//! | 10⁸ | 7e-8 | 6e-7 |
//!
//! The error grows with df because `ln B(df/2, 1/2)` is formed from nearly cancelling
//! `ln Γ` terms. On the 118 p-values that the committed experiments compute (Keepaway
//! tables 3–6, a reduced Mountain Car run; df 7.5 to 14, p from 0.97 down to 9e-12) the
//! largest relative error against mpmath is 8e-14 (hand-written: 8e-15), and the two agree
//! to 7e-14, far below the three printed digits.
//!
//! # References
//! - "Student" (W. S. Gosset) (1908), "The probable error of a mean", *Biometrika* 6(1),
//!   1–25.
//! - B. L. Welch (1947), "The generalization of 'Student's' problem when several different
//!   population variances are involved", *Biometrika* 34(1–2), 28–35.
//! - F. E. Satterthwaite (1946), "An approximate distribution of estimates of variance
//!   components", *Biometrics Bulletin* 2(6), 110–114.
//! - M. Abramowitz and I. A. Stegun, *Handbook of Mathematical Functions*, 26.7.1 (Student
//!   t) and 26.5.27 (its relation to the incomplete beta function).

use super::Summary;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// The result of [`welch_t_test`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchTest {
    /// The t statistic, `(mean(a) − mean(b)) / √(s_a²/n_a + s_b²/n_b)` (dimensionless).
    /// Positive when `a` has the larger mean; `±∞` when both samples have zero variance and
    /// different means.
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom (real-valued, between `min(n_a, n_b) − 1` and
    /// `n_a + n_b − 2`); NaN when both samples have zero variance (the formula is 0/0).
    pub df: f64,
    /// Two-sided p-value `P(|T| ≥ |t|)` for `T ~ Student t(df)`, in `[0, 1]`.
    pub p_two_sided: f64,
    /// `mean(a) − mean(b)`, in the units of the samples.
    pub mean_difference: f64,
}

/// Welch's t-test of the null hypothesis that `a` and `b` come from populations with equal
/// means, not assuming equal variances. Matches SciPy's
/// `scipy.stats.ttest_ind(a, b, equal_var=False)`.
///
/// Returns `None` when either sample has fewer than 2 values (the sample variance is
/// undefined).
///
/// When both samples have zero variance the statistic is degenerate: if the means are
/// equal the result has `t = 0` and `p_two_sided = 1`; otherwise `t = ±∞` (the sign of the
/// mean difference) and `p_two_sided = 0`. In both cases `df` is NaN. (SciPy returns NaN
/// for the first case.) When only one sample has zero variance the test is well defined.
///
/// Values should be finite; a NaN in either sample makes every field NaN.
///
/// # References
/// Welch (1947); Satterthwaite (1946): `df = (v_a + v_b)² / (v_a²/(n_a−1) + v_b²/(n_b−1))`
/// with `v = s²/n`.
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Option<WelchTest> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (sa, sb) = (Summary::of(a), Summary::of(b));
    let va = sa.std_dev * sa.std_dev / sa.n as f64;
    let vb = sb.std_dev * sb.std_dev / sb.n as f64;
    let mean_difference = sa.mean - sb.mean;
    let se2 = va + vb;
    if se2 == 0.0 {
        let (t, p) = if mean_difference == 0.0 {
            (0.0, 1.0)
        } else {
            (f64::INFINITY.copysign(mean_difference), 0.0)
        };
        return Some(WelchTest {
            t,
            df: f64::NAN,
            p_two_sided: p,
            mean_difference,
        });
    }
    let t = mean_difference / se2.sqrt();
    let df = se2 * se2 / (va * va / (sa.n - 1) as f64 + vb * vb / (sb.n - 1) as f64);
    Some(WelchTest {
        t,
        df,
        p_two_sided: student_t_two_sided_p(t, df),
        mean_difference,
    })
}

/// The result of [`paired_t_test`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedTest {
    /// `mean(d) / (sd(d) / √n)` with `d = a − b`; `±∞` when all differences are equal and
    /// non-zero, 0 when all are zero.
    pub t: f64,
    /// `n − 1`.
    pub df: f64,
    /// Two-sided p-value.
    pub p_two_sided: f64,
    /// `mean(a − b)`.
    pub mean_difference: f64,
}

/// Paired (dependent-samples) t-test of `mean(a − b) = 0`, as SciPy's
/// `scipy.stats.ttest_rel(a, b)`: Student's one-sample test on the differences
/// `d = a − b`, with `n − 1` degrees of freedom.
///
/// Returns `None` for fewer than 2 pairs or when `a` and `b` have different lengths.
///
/// When all differences are equal the statistic is degenerate: if they are all zero the
/// result has `t = 0` and `p_two_sided = 1` (SciPy returns NaN); otherwise `t = ±∞` (the
/// sign of the mean difference) and `p_two_sided = 0`.
///
/// # References
/// "Student" (1908); Abramowitz and Stegun 26.7.1.
pub fn paired_t_test(a: &[f64], b: &[f64]) -> Option<PairedTest> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let n = a.len() as f64;
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let se = (var / n).sqrt();
    let t = if se > 0.0 {
        mean / se
    } else if mean == 0.0 {
        0.0
    } else {
        mean.signum() * f64::INFINITY
    };
    let p = if t == 0.0 {
        1.0
    } else {
        student_t_two_sided_p(t, n - 1.0)
    };
    Some(PairedTest {
        t,
        df: n - 1.0,
        p_two_sided: p,
        mean_difference: mean,
    })
}

/// Two-sided tail probability `P(|T| ≥ |t|)` of the Student t distribution with `df > 0`
/// degrees of freedom (real-valued), in `[0, 1]`: twice the survival function of
/// [`statrs::distribution::StudentsT`] at `|t|`, which is `I_{df/(df+t²)}(df/2, 1/2)`.
///
/// Returns NaN for NaN arguments, `df ≤ 0` or `df = ∞`; `0` for infinite `t`.
///
/// # References
/// "Student" (1908); Abramowitz and Stegun 26.7.1 and 26.5.27.
pub fn student_t_two_sided_p(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() || df <= 0.0 || df.is_infinite() {
        return f64::NAN;
    }
    if t.is_infinite() {
        return 0.0;
    }
    match StudentsT::new(0.0, 1.0, df) {
        Ok(dist) => 2.0 * dist.sf(t.abs()),
        // Not reached: `df` is finite and positive here.
        Err(_) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use statrs::function::beta::{beta_reg, checked_beta_reg};
    use statrs::function::gamma::ln_gamma;

    fn rel_err(got: f64, want: f64) -> f64 {
        if got == want {
            0.0
        } else {
            ((got - want) / want).abs()
        }
    }

    #[test]
    fn ln_gamma_known_values() {
        // Γ(n) = (n−1)!, Γ(1/2) = √π.
        let mut factorial = 1.0f64;
        for n in 1..=20 {
            if n > 1 {
                factorial *= (n - 1) as f64;
            }
            let got = ln_gamma(n as f64);
            assert!((got - factorial.ln()).abs() < 1e-13 * factorial.ln().abs().max(1.0));
        }
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-14);
    }

    /// (name, a, b, t, df, p) from SciPy 1.17.1 (NumPy 2.4.6):
    /// `scipy.stats.ttest_ind(a, b, equal_var=False)` → `statistic`, `df`, `pvalue`.
    #[allow(clippy::type_complexity)]
    const SCIPY_WELCH: &[(&str, &[f64], &[f64], f64, f64, f64)] = &[
        (
            "n2_each",
            &[1.0, 2.0],
            &[3.0, 5.0],
            -2.23606797749979,
            1.4705882352941178,
            0.19872738893452602,
        ),
        (
            "n3_vs_n2",
            &[1.1, 2.3, 2.9],
            &[4.0, 4.4],
            -3.7123106012293747,
            2.5098039215686287,
            0.04573966414469008,
        ),
        (
            "unequal_sizes",
            &[12.1, 9.8, 11.4, 10.2, 13.0, 8.7, 10.9, 11.6, 9.5, 12.4],
            &[14.2, 7.9, 16.8, 11.0],
            -0.7647460429877926,
            3.3141158423054327,
            0.49520771091698995,
        ),
        (
            "p_1e-10",
            &[
                10.02, 9.98, 10.01, 9.99, 10.03, 9.97, 10.0, 10.02, 9.98, 10.01,
            ],
            &[10.15, 10.13, 10.17, 10.11, 10.14, 10.16, 10.12, 10.14],
            -14.571159230434652,
            15.224647620159132,
            2.376750725918927e-10,
        ),
        (
            "p_1e-15",
            &[
                10.02, 9.98, 10.01, 9.99, 10.03, 9.97, 10.0, 10.02, 9.98, 10.01,
            ],
            &[10.31, 10.29, 10.33, 10.27, 10.3, 10.32, 10.28, 10.3],
            -31.343716617985315,
            15.224647620159091,
            3.0145198843958386e-15,
        ),
        (
            "identical",
            &[1.0, 2.0, 3.0, 4.0],
            &[1.0, 2.0, 3.0, 4.0],
            0.0,
            6.0,
            1.0,
        ),
        (
            "one_constant",
            &[5.0, 5.0, 5.0],
            &[1.0, 2.0, 3.0, 4.0],
            3.872983346207417,
            3.0,
            0.030466291662170977,
        ),
        (
            "negative_steps",
            &[-152.0, -148.5, -160.25, -171.0, -139.75, -155.5],
            &[-131.0, -127.25, -140.5, -125.75, -133.0, -129.5, -136.25],
            -4.746749479571874,
            6.9865396621391165,
            0.002102377066224269,
        ),
        (
            "near_equal_means",
            &[0.5, 1.5, 2.5, 3.5, 4.5],
            &[0.0, 2.0, 2.6, 4.1, 4.0, 2.0],
            0.053144396400401195,
            8.500752016744782,
            0.9588446896006572,
        ),
        (
            "n30_vs_n25",
            &[
                0.0, 1.25, 2.5, 3.75, 5.0, 6.25, 7.5, 1.75, 3.0, 4.25, 5.5, 6.75, 8.0, 9.25, 3.5,
                4.75, 6.0, 7.25, 8.5, 9.75, 11.0, 5.25, 6.5, 7.75, 9.0, 10.25, 11.5, 12.75, 7.0,
                8.25,
            ],
            &[
                1.0, 4.2, 2.4, 5.6, 3.8, 2.0, 5.2, 3.4, 6.6, 4.8, 3.0, 6.2, 4.4, 7.6, 5.8, 4.0,
                7.2, 5.4, 8.6, 6.8, 5.0, 8.2, 6.4, 9.6, 7.8,
            ],
            1.4743642638684935,
            51.30191899136786,
            0.14649407424943978,
        ),
    ];

    /// (a, b, x, I_x(a, b)) from SciPy 1.17.1: `scipy.special.betainc(a, b, x)`.
    const SCIPY_BETAINC: &[(f64, f64, f64, f64)] = &[
        (0.5, 0.5, 0.3, 0.36901011956554536),
        (2.0, 3.0, 0.4, 0.5247999999999999),
        (10.0, 0.5, 0.95, 0.31715157546554495),
        (0.5, 15.0, 0.01, 0.4139350352236643),
        (50.0, 60.0, 0.45, 0.4642352914306031),
        (1.0, 1.0, 0.77, 0.77),
        (3.5, 0.5, 0.001, 9.206637091605295e-12),
        (100.0, 0.5, 0.999, 0.6550435163244294),
        (7.6, 0.5, 0.02, 2.4864592922975158e-14),
    ];

    #[test]
    fn welch_matches_scipy() {
        let (mut worst_t, mut worst_df, mut worst_p) = (0.0f64, 0.0f64, 0.0f64);
        for &(name, a, b, t, df, p) in SCIPY_WELCH {
            let w = welch_t_test(a, b).expect("both samples have two or more values");
            let (et, edf, ep) = (
                rel_err(w.t, t),
                rel_err(w.df, df),
                rel_err(w.p_two_sided, p),
            );
            assert!(et < 1e-9, "{name}: t {} vs {t}", w.t);
            assert!(edf < 1e-9, "{name}: df {} vs {df}", w.df);
            assert!(
                ep < 1e-7 || (p < 1e-10 && (w.p_two_sided - p).abs() < 1e-12),
                "{name}: p {} vs {p}",
                w.p_two_sided
            );
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            assert!((w.mean_difference - (mean(a) - mean(b))).abs() < 1e-12);
            worst_t = worst_t.max(et);
            worst_df = worst_df.max(edf);
            worst_p = worst_p.max(ep);
        }
        eprintln!(
            "welch vs SciPy: max relative error t {worst_t:.1e}, df {worst_df:.1e}, p {worst_p:.1e}"
        );
    }

    #[test]
    fn betainc_matches_scipy() {
        let mut worst = 0.0f64;
        for &(a, b, x, want) in SCIPY_BETAINC {
            let got = beta_reg(a, b, x);
            let e = rel_err(got, want);
            assert!(e < 1e-12, "I_{x}({a}, {b}) = {got}, SciPy {want}");
            worst = worst.max(e);
        }
        eprintln!("betainc vs SciPy: max relative error {worst:.1e}");
    }

    #[test]
    fn betainc_edges_and_domain() {
        assert_eq!(beta_reg(2.0, 3.0, 0.0), 0.0);
        assert_eq!(beta_reg(2.0, 3.0, 1.0), 1.0);
        assert!(checked_beta_reg(2.0, 3.0, 1.5).is_err());
        assert!(checked_beta_reg(-1.0, 3.0, 0.5).is_err());
        assert!(checked_beta_reg(2.0, 0.0, 0.5).is_err());
        // Symmetry I_x(a, b) = 1 − I_{1−x}(b, a).
        for &(a, b, x) in &[(2.5, 7.0, 0.2), (0.7, 0.3, 0.9), (30.0, 4.0, 0.85)] {
            let lhs = beta_reg(a, b, x);
            let rhs = 1.0 - beta_reg(b, a, 1.0 - x);
            assert!((lhs - rhs).abs() < 1e-14);
        }
    }

    #[test]
    fn student_t_cdf_basics() {
        let cdf = |t: f64, df: f64| StudentsT::new(0.0, 1.0, df).unwrap().cdf(t);
        // df = 1 is the Cauchy distribution: F(t) = 1/2 + atan(t)/π.
        for &t in &[-30.0, -2.0, -0.5, 0.0, 0.3, 1.0, 4.0, 1e3] {
            let want = 0.5 + f64::atan(t) / std::f64::consts::PI;
            assert!((cdf(t, 1.0) - want).abs() < 1e-14, "t = {t}");
            let p = 2.0 * want.min(1.0 - want);
            assert!((student_t_two_sided_p(t, 1.0) - p).abs() < 1e-14, "t = {t}");
        }
        // df = 2: F(t) = 1/2 + t / (2 √(t² + 2)).
        for &t in &[-5.0f64, -1.0, 0.25, 3.0] {
            let want = 0.5 + t / (2.0 * (t * t + 2.0).sqrt());
            assert!((cdf(t, 2.0) - want).abs() < 1e-14, "t = {t}");
        }
        assert_eq!(student_t_two_sided_p(0.0, 5.0), 1.0);
        assert_eq!(student_t_two_sided_p(f64::NEG_INFINITY, 5.0), 0.0);
        assert!(student_t_two_sided_p(1.0, 0.0).is_nan());
        assert!(student_t_two_sided_p(1.0, f64::INFINITY).is_nan());
        assert!(student_t_two_sided_p(f64::NAN, 3.0).is_nan());
    }

    #[test]
    fn degenerate_and_short_samples() {
        assert_eq!(welch_t_test(&[], &[1.0, 2.0]), None);
        assert_eq!(welch_t_test(&[1.0], &[1.0, 2.0]), None);
        assert_eq!(welch_t_test(&[1.0, 2.0], &[3.0]), None);

        let same = welch_t_test(&[2.0, 2.0], &[2.0, 2.0, 2.0]).unwrap();
        assert_eq!(
            (same.t, same.p_two_sided, same.mean_difference),
            (0.0, 1.0, 0.0)
        );
        assert!(same.df.is_nan());

        let apart = welch_t_test(&[1.0, 1.0], &[3.0, 3.0]).unwrap();
        assert_eq!((apart.t, apart.p_two_sided), (f64::NEG_INFINITY, 0.0));
        assert_eq!(apart.mean_difference, -2.0);
        let apart = welch_t_test(&[3.0, 3.0], &[1.0, 1.0]).unwrap();
        assert_eq!(apart.t, f64::INFINITY);

        let nan = welch_t_test(&[1.0, f64::NAN], &[1.0, 2.0]).unwrap();
        assert!(nan.t.is_nan() && nan.df.is_nan() && nan.p_two_sided.is_nan());
    }

    #[test]
    fn swapping_samples_flips_t_only() {
        let a = [3.1, 4.7, 2.2, 5.0];
        let b = [1.0, 0.4, 2.9];
        let (ab, ba) = (welch_t_test(&a, &b).unwrap(), welch_t_test(&b, &a).unwrap());
        assert_eq!(ab.t, -ba.t);
        assert_eq!(ab.df, ba.df);
        assert_eq!(ab.p_two_sided, ba.p_two_sided);
    }

    #[test]
    fn paired_t_on_hand_numbers() {
        // d = 1, 2, 2, 3: mean 2, sd √(2/3), t = 2 / (√(2/3)/2) = √24, df 3.
        let p = paired_t_test(&[1.0, 2.0, 3.0, 4.0], &[0.0, 0.0, 1.0, 1.0]).unwrap();
        assert!((p.t - 24f64.sqrt()).abs() < 1e-12);
        assert_eq!(p.df, 3.0);
        assert_eq!(p.mean_difference, 2.0);
        // Student t, 3 df: P(|T| > t) = 1 − (2/π)(u/(1+u²) + atan u), u = t/√3.
        let u = p.t / 3f64.sqrt();
        let exact = 1.0 - 2.0 / std::f64::consts::PI * (u / (1.0 + u * u) + u.atan());
        assert!(
            (p.p_two_sided - exact).abs() < 1e-10,
            "{} vs {exact}",
            p.p_two_sided
        );
        assert!((p.p_two_sided - 0.01625).abs() < 1e-4);
        let z = paired_t_test(&[1.0, 2.0], &[1.0, 2.0]).unwrap();
        assert_eq!((z.t, z.p_two_sided), (0.0, 1.0));
        assert!(paired_t_test(&[1.0], &[2.0]).is_none());
    }

    #[test]
    fn paired_t_degenerate() {
        assert!(paired_t_test(&[1.0, 2.0, 3.0], &[1.0, 2.0]).is_none());
        let up = paired_t_test(&[2.0, 3.0, 4.0], &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!((up.t, up.df, up.p_two_sided), (f64::INFINITY, 2.0, 0.0));
        let down = paired_t_test(&[1.0, 2.0, 3.0], &[2.0, 3.0, 4.0]).unwrap();
        assert_eq!((down.t, down.p_two_sided), (f64::NEG_INFINITY, 0.0));
    }
}
