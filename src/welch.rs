//! Welch's unequal-variance two-sample t-test, with the special functions it needs.
//!
//! [`welch_t_test`] compares the means of two independent samples without assuming equal
//! variances. Its p-value comes from the Student t distribution, whose CDF is evaluated
//! through the regularized incomplete beta function [`regularized_incomplete_beta`]
//! (a continued fraction evaluated by the modified Lentz method) and [`ln_gamma`]
//! (a Lanczos approximation). Everything is plain `f64` arithmetic from `std`.
//!
//! # Accuracy
//! Measured against SciPy 1.17.1 on the ten sample pairs in the tests (n = 2 to 30, p from
//! 1 down to 3e-15): the largest relative errors are 6e-15 for t, 4e-16 for df and 1e-13
//! for the two-sided p-value. [`regularized_incomplete_beta`] agrees with SciPy's `betainc`
//! to 5e-14 relative (values down to 2e-14, shape parameters 0.5 to 100). For large
//! degrees of freedom the relative error of the p-value grows to about `df · 1e-15`
//! (measured against SciPy: 7e-13 at df = 10⁴, 2e-10 at df = 10⁶, 9e-8 at df = 10⁸),
//! because `ln B(a, b)` is then formed from nearly cancelling `ln Γ` terms.
//!
//! # References
//! - B. L. Welch (1947), "The generalization of 'Student's' problem when several different
//!   population variances are involved", *Biometrika* 34(1–2), 28–35.
//! - F. E. Satterthwaite (1946), "An approximate distribution of estimates of variance
//!   components", *Biometrics Bulletin* 2(6), 110–114.
//! - C. Lanczos (1964), "A precision approximation of the gamma function",
//!   *SIAM J. Numer. Anal. B* 1, 86–96.
//! - W. J. Lentz (1976), *Applied Optics* 15(3), 668–671; modified by I. J. Thompson and
//!   A. R. Barnett (1986), *J. Comput. Phys.* 64, 490–509.
//! - M. Abramowitz and I. A. Stegun, *Handbook of Mathematical Functions*, 26.5.8
//!   (continued fraction for the incomplete beta function) and 26.7.1 (Student t).

use crate::stats::Summary;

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

/// Two-sided tail probability `P(|T| ≥ |t|)` of the Student t distribution with `df > 0`
/// degrees of freedom (real-valued), in `[0, 1]`.
///
/// Computed as `I_{df/(df+t²)}(df/2, 1/2)` without forming `1 − x`, so tiny p-values keep
/// their relative accuracy. Returns NaN for NaN arguments or `df ≤ 0`; `0` for infinite `t`.
///
/// # References
/// Abramowitz and Stegun 26.7.1 and 26.5.27.
pub fn student_t_two_sided_p(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if t.is_infinite() {
        return 0.0;
    }
    let t2 = t * t;
    let denom = df + t2;
    incomplete_beta_xy(0.5 * df, 0.5, df / denom, t2 / denom)
}

/// Cumulative distribution function `P(T ≤ t)` of the Student t distribution with `df > 0`
/// degrees of freedom, in `[0, 1]`. Returns NaN for NaN arguments or `df ≤ 0`.
pub fn student_t_cdf(t: f64, df: f64) -> f64 {
    let tail = 0.5 * student_t_two_sided_p(t, df);
    if t > 0.0 { 1.0 - tail } else { tail }
}

/// Regularized incomplete beta function `I_x(a, b) = B(x; a, b) / B(a, b)` for `a > 0`,
/// `b > 0`, `0 ≤ x ≤ 1` (argument order as SciPy's `betainc(a, b, x)`).
///
/// Evaluated with the continued fraction of Abramowitz and Stegun 26.5.8 by the modified
/// Lentz method, using the symmetry `I_x(a, b) = 1 − I_{1−x}(b, a)` where that converges
/// faster. Relative accuracy is about 1e-14 for `a, b ≤ 100` (see the module docs).
/// Returns NaN for arguments outside the domain.
pub fn regularized_incomplete_beta(a: f64, b: f64, x: f64) -> f64 {
    if !(0.0..=1.0).contains(&x) {
        return f64::NAN;
    }
    incomplete_beta_xy(a, b, x, 1.0 - x)
}

/// `I_x(a, b)` with `y = 1 − x` supplied by the caller (so it can be formed without
/// cancellation).
fn incomplete_beta_xy(a: f64, b: f64, x: f64, y: f64) -> f64 {
    if a.is_nan() || b.is_nan() || a <= 0.0 || b <= 0.0 || x.is_nan() || y.is_nan() {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 0.0;
    }
    if y <= 0.0 {
        return 1.0;
    }
    // x^a y^b / B(a, b), in logs to avoid overflow and underflow.
    let ln_front = a * x.ln() + b * y.ln() - ln_beta(a, b);
    // The continued fraction for I_x(a, b) converges quickly for x < (a+1)/(a+b+2).
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_continued_fraction(a, b, x) / a
    } else {
        1.0 - ln_front.exp() * beta_continued_fraction(b, a, y) / b
    }
}

/// `ln B(a, b) = ln Γ(a) + ln Γ(b) − ln Γ(a + b)`.
fn ln_beta(a: f64, b: f64) -> f64 {
    ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)
}

/// The continued fraction `1 / (1 + d₁ / (1 + d₂ / (1 + …)))` of Abramowitz and Stegun
/// 26.5.8, whose product with `x^a (1−x)^b / (a B(a, b))` is `I_x(a, b)`:
///
/// `d_{2m} = m (b − m) x / ((a + 2m − 1)(a + 2m))`,
/// `d_{2m+1} = −(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1))`.
///
/// Modified Lentz: keep `C_n = A_n / A_{n−1}` and `D_n = B_{n−1} / B_n`, replacing a zero
/// denominator by a tiny number instead of failing.
fn beta_continued_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    const EPS: f64 = 1e-16;
    const MAX_TERMS: usize = 10_000;
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };

    // Lentz's first two steps (b₀ = 0, then the partial numerators 1 and d₁) leave
    // C = 1 and f = D = 1 / (1 + d₁).
    let d1 = -(a + b) * x / (a + 1.0);
    let mut c = 1.0;
    let mut d = 1.0 / guard(1.0 + d1);
    let mut f = d;
    for m in 1..=MAX_TERMS {
        let m = m as f64;
        let two_m = 2.0 * m;
        for coeff in [
            m * (b - m) * x / ((a + two_m - 1.0) * (a + two_m)),
            -(a + m) * (a + b + m) * x / ((a + two_m) * (a + two_m + 1.0)),
        ] {
            d = 1.0 / guard(1.0 + coeff * d);
            c = guard(1.0 + coeff / c);
            let delta = c * d;
            f *= delta;
            if (delta - 1.0).abs() < EPS {
                return f;
            }
        }
    }
    // Not reached for the parameters of a t-test; the partial value is still the best
    // estimate available.
    f
}

/// Natural logarithm of the gamma function, `ln Γ(x)`, for `x > 0`; NaN for `x ≤ 0` or NaN.
///
/// Lanczos approximation with `g = 7` and 9 coefficients (relative error of `Γ` about
/// 1e-15 for `x ≥ 0.5`); the reflection formula `Γ(x) Γ(1−x) = π / sin(πx)` covers
/// `0 < x < 0.5`. The absolute error of the result is about `1e-15 · max(1, |ln Γ(x)|)`.
///
/// # References
/// Lanczos (1964); coefficients as tabulated for `g = 7, n = 9`.
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEFFS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    if x < 0.5 {
        // ln Γ(x) = ln π − ln sin(πx) − ln Γ(1 − x); sin(πx) > 0 on (0, 0.5).
        return std::f64::consts::PI.ln()
            - (std::f64::consts::PI * x).sin().ln()
            - ln_gamma(1.0 - x);
    }
    let z = x - 1.0;
    let mut series = COEFFS[0];
    for (k, &coeff) in COEFFS.iter().enumerate().skip(1) {
        series += coeff / (z + k as f64);
    }
    let t = z + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + series.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(ln_gamma(0.0).is_nan() && ln_gamma(-1.5).is_nan() && ln_gamma(f64::NAN).is_nan());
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
            let got = regularized_incomplete_beta(a, b, x);
            let e = rel_err(got, want);
            assert!(e < 1e-12, "I_{x}({a}, {b}) = {got}, SciPy {want}");
            worst = worst.max(e);
        }
        eprintln!("betainc vs SciPy: max relative error {worst:.1e}");
    }

    #[test]
    fn betainc_edges_and_domain() {
        assert_eq!(regularized_incomplete_beta(2.0, 3.0, 0.0), 0.0);
        assert_eq!(regularized_incomplete_beta(2.0, 3.0, 1.0), 1.0);
        assert!(regularized_incomplete_beta(2.0, 3.0, 1.5).is_nan());
        assert!(regularized_incomplete_beta(-1.0, 3.0, 0.5).is_nan());
        assert!(regularized_incomplete_beta(2.0, 0.0, 0.5).is_nan());
        // Symmetry I_x(a, b) = 1 − I_{1−x}(b, a).
        for &(a, b, x) in &[(2.5, 7.0, 0.2), (0.7, 0.3, 0.9), (30.0, 4.0, 0.85)] {
            let lhs = regularized_incomplete_beta(a, b, x);
            let rhs = 1.0 - regularized_incomplete_beta(b, a, 1.0 - x);
            assert!((lhs - rhs).abs() < 1e-14);
        }
    }

    #[test]
    fn student_t_cdf_basics() {
        // df = 1 is the Cauchy distribution: F(t) = 1/2 + atan(t)/π.
        for &t in &[-30.0, -2.0, -0.5, 0.0, 0.3, 1.0, 4.0, 1e3] {
            let want = 0.5 + f64::atan(t) / std::f64::consts::PI;
            assert!((student_t_cdf(t, 1.0) - want).abs() < 1e-14, "t = {t}");
        }
        // df = 2: F(t) = 1/2 + t / (2 √(t² + 2)).
        for &t in &[-5.0f64, -1.0, 0.25, 3.0] {
            let want = 0.5 + t / (2.0 * (t * t + 2.0).sqrt());
            assert!((student_t_cdf(t, 2.0) - want).abs() < 1e-14, "t = {t}");
        }
        assert_eq!(student_t_two_sided_p(0.0, 5.0), 1.0);
        assert_eq!(student_t_two_sided_p(f64::NEG_INFINITY, 5.0), 0.0);
        assert!(student_t_two_sided_p(1.0, 0.0).is_nan());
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
}
