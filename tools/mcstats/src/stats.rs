//! Sample statistics and the quantiles of the Student-t and χ² distributions.
//!
//! Conventions (used everywhere in mcstats):
//! - the standard deviation is the sample one, with the n − 1 denominator;
//! - the coefficient of variation is sd / |mean| (a fraction; tables print it in %);
//! - a p-fractile of a sample is the linearly interpolated order statistic of Hyndman and
//!   Fan's definition 7 (NumPy's and R's default): with the values sorted, h = (m − 1)·p and
//!   x_⌊h⌋ + (h − ⌊h⌋)(x_⌊h⌋+1 − x_⌊h⌋);
//! - a confidence level C gives the two-sided interval with probability (1 − C)/2 in each tail.

use serde::Serialize;
use statrs::distribution::{ChiSquared, ContinuousCDF, StudentsT};

/// Summary statistics of one quantity over a group of runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1 denominator).
    pub sd: f64,
    /// Coefficient of variation sd / |mean| (fraction, not %).
    pub cov: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// The arithmetic mean of `x` (NaN for an empty slice). Summed in index order.
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The sample standard deviation of `x` (n − 1 denominator; NaN for fewer than 2 values).
/// Two-pass: the mean first, then the squared deviations, which avoids the cancellation of
/// the one-pass formula.
pub fn sd(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return f64::NAN;
    }
    let m = mean(x);
    (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}

/// Mean, sample standard deviation, COV, minimum and maximum of `x`.
///
/// With fewer than two values the standard deviation and COV are NaN; callers that need them
/// check the count first (mcstats refuses groups of one run).
pub fn summarize(x: &[f64]) -> Summary {
    let m = mean(x);
    let s = sd(x);
    Summary {
        n: x.len(),
        mean: m,
        sd: s,
        cov: s / m.abs(),
        min: x.iter().copied().fold(f64::INFINITY, f64::min),
        max: x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

/// The p-fractile (0 ≤ p ≤ 1) of `x` by linear interpolation between order statistics
/// (Hyndman–Fan definition 7). NaN for an empty slice.
pub fn fractile(x: &[f64], p: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let h = (v.len() - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(v.len() - 1);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

/// The p-quantile of Student's t distribution with `df` degrees of freedom.
///
/// # Panics
/// If `df` is not positive or `p` is outside (0, 1) (programming errors: mcstats only asks
/// for df ≥ 1 and 0 < p < 1).
pub fn t_quantile(p: f64, df: f64) -> f64 {
    assert!(
        df > 0.0 && p > 0.0 && p < 1.0,
        "t quantile needs df > 0 and 0 < p < 1"
    );
    StudentsT::new(0.0, 1.0, df)
        .expect("df > 0 checked")
        .inverse_cdf(p)
}

/// The p-quantile of the χ² distribution with `df` degrees of freedom.
///
/// # Panics
/// If `df` is not positive or `p` is outside (0, 1).
pub fn chi2_quantile(p: f64, df: f64) -> f64 {
    assert!(
        df > 0.0 && p > 0.0 && p < 1.0,
        "chi-square quantile needs df > 0 and 0 < p < 1"
    );
    ChiSquared::new(df).expect("df > 0 checked").inverse_cdf(p)
}

/// Precomputed two-sided interval factors for samples of size k at confidence C.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntervalFactors {
    /// t_{(1+C)/2}(k − 1) / √k: the mean's interval is mean ± factor·s.
    pub t_half_width: f64,
    /// √((k − 1)/χ²_{(1+C)/2}(k − 1)): the lower bound of σ is factor·s.
    pub chi2_lower: f64,
    /// √((k − 1)/χ²_{(1−C)/2}(k − 1)): the upper bound of σ is factor·s.
    pub chi2_upper: f64,
}

impl IntervalFactors {
    /// The factors for sample size `k` ≥ 2 and confidence `c` in (0, 1).
    ///
    /// # Panics
    /// If `k` < 2 or `c` is outside (0, 1).
    pub fn new(k: usize, c: f64) -> Self {
        assert!(k >= 2, "intervals need at least two values");
        let df = (k - 1) as f64;
        let hi = 0.5 * (1.0 + c);
        let lo = 0.5 * (1.0 - c);
        Self {
            t_half_width: t_quantile(hi, df) / (k as f64).sqrt(),
            chi2_lower: (df / chi2_quantile(hi, df)).sqrt(),
            chi2_upper: (df / chi2_quantile(lo, df)).sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn quantiles_match_the_printed_tables() {
        // Student-t and chi-square tables (e.g. NIST/SEMATECH e-Handbook 1.3.6.7.2 and
        // 1.3.6.7.4), three decimals.
        assert!(
            close(t_quantile(0.975, 19.0), 2.093, 5e-4),
            "{}",
            t_quantile(0.975, 19.0)
        );
        assert!(close(t_quantile(0.975, 9.0), 2.262, 5e-4));
        assert!(close(t_quantile(0.975, 1.0), 12.706, 5e-4));
        assert!(close(t_quantile(0.95, 39.0), 1.685, 5e-4));
        assert!(close(t_quantile(0.025, 19.0), -2.093, 5e-4));
        assert!(
            close(chi2_quantile(0.025, 9.0), 2.700, 5e-4),
            "{}",
            chi2_quantile(0.025, 9.0)
        );
        assert!(
            close(chi2_quantile(0.975, 9.0), 19.023, 5e-4),
            "{}",
            chi2_quantile(0.975, 9.0)
        );
        assert!(close(chi2_quantile(0.025, 19.0), 8.907, 5e-4));
        assert!(close(chi2_quantile(0.975, 19.0), 32.852, 5e-4));
        assert!(close(chi2_quantile(0.975, 1.0), 5.024, 5e-4));
    }

    #[test]
    fn quantiles_match_scipy_to_1e9() {
        // scipy 1.17.1 stats.t.ppf / stats.chi2.ppf
        let cases = [
            (t_quantile(0.975, 19.0), 2.0930240544083087),
            (t_quantile(0.975, 1.0), 12.706204736174694),
            (t_quantile(0.975, 39.0), 2.022690920036761),
            (chi2_quantile(0.025, 9.0), 2.7003894999803584),
            (chi2_quantile(0.975, 9.0), 19.02276779864163),
            (chi2_quantile(0.025, 1.0), 0.0009820691171752555),
            (chi2_quantile(0.975, 39.0), 58.12005973468633),
        ];
        for (got, want) in cases {
            assert!(((got - want) / want).abs() < 1e-9, "{got} vs {want}");
        }
    }

    #[test]
    fn summary_of_a_hand_computed_sample() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, squared deviations 32, sd √(32/7).
        let s = summarize(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(s.n, 8);
        assert!(close(s.mean, 5.0, 1e-15));
        assert!(close(s.sd, (32.0f64 / 7.0).sqrt(), 1e-14));
        assert!(close(s.cov, (32.0f64 / 7.0).sqrt() / 5.0, 1e-14));
        assert_eq!((s.min, s.max), (2.0, 9.0));
        // a negative mean: the COV stays positive
        let s = summarize(&[-1.0, -3.0]);
        assert!(close(s.mean, -2.0, 1e-15));
        assert!(close(s.sd, 2f64.sqrt(), 1e-15));
        assert!(close(s.cov, 2f64.sqrt() / 2.0, 1e-15));
        assert!(summarize(&[1.0]).sd.is_nan());
    }

    #[test]
    fn fractile_is_definition_7() {
        let x = [10.0, 1.0, 3.0, 2.0, 4.0];
        // sorted 1 2 3 4 10; h = 4p
        assert_eq!(fractile(&x, 0.0), 1.0);
        assert_eq!(fractile(&x, 1.0), 10.0);
        assert_eq!(fractile(&x, 0.5), 3.0);
        assert!(close(fractile(&x, 0.05), 1.2, 1e-15)); // h = 0.2
        assert!(close(fractile(&x, 0.9), 7.6, 1e-14)); // h = 3.6: 4 + 0.6·6
        assert_eq!(fractile(&[7.0], 0.05), 7.0);
        assert!(fractile(&[], 0.5).is_nan());
    }

    #[test]
    fn interval_factors_for_ten_values() {
        let f = IntervalFactors::new(10, 0.95);
        assert!(close(f.t_half_width, 2.262157 / 10f64.sqrt(), 1e-5));
        assert!(close(f.chi2_lower, (9.0f64 / 19.022768).sqrt(), 1e-6));
        assert!(close(f.chi2_upper, (9.0f64 / 2.700389).sqrt(), 1e-6));
        assert!(f.chi2_lower < 1.0 && f.chi2_upper > 1.0);
    }
}
