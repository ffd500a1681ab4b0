//! The subsampling analysis of the seed's §5.1 (its Figure 8): how well do k realizations
//! estimate the mean and the standard deviation of n?
//!
//! For every subsample size k = 2 … n − 2:
//! - the subsets: all C(n, k) of them when C(n, k) ≤ `max_subsets` (lexicographic order), else
//!   `max_subsets` distinct subsets drawn uniformly without repetition (Floyd's algorithm for
//!   one subset, a set of the drawn subsets to reject repeats). The generator of size k is
//!   `Pcg64Mcg::seed_from_u64(derive(derive(seed, fnv1a(label)), k))`, so the draws depend
//!   only on the seed, the group label and k (not on the thread count or other groups);
//! - per subset: the mean m and sample standard deviation s of each quantity, the Student-t
//!   interval m ± t_{(1+C)/2}(k−1)·s/√k of the mean and the χ² interval
//!   [s·√((k−1)/χ²_{(1+C)/2}(k−1)), s·√((k−1)/χ²_{(1−C)/2}(k−1))] of σ;
//! - per size: the p-fractile (default 5 %) and the mean of the subsample means, the mean and
//!   the extreme (max of the upper, min of the lower) t bounds; the same for the standard
//!   deviations with the χ² bounds.
//!
//! The seed drew 700 subsets per size from 40 realizations, "in order to ensure
//! non-repetitiveness in boundary subsets containing exactly 2 or 38 elements, where only 780
//! combinations exist".

use std::collections::HashSet;

use ldpm_formats::seed::derive;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::Serialize;

use crate::stats::{IntervalFactors, fractile, mean, sd};

/// Parameters of the subsampling analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SubsampleParams {
    /// Largest number of subsets per size (the seed: 700); all subsets when fewer exist.
    pub max_subsets: usize,
    /// Two-sided confidence level of the t and χ² intervals (default 0.95).
    pub confidence: f64,
    /// Fractile of the subsample means and standard deviations (default 0.05).
    pub fractile: f64,
    /// Seed of the subset draws (default 1).
    pub seed: u64,
}

impl Default for SubsampleParams {
    fn default() -> Self {
        Self {
            max_subsets: 700,
            confidence: 0.95,
            fractile: 0.05,
            seed: 1,
        }
    }
}

/// C(n, k), or `None` when it exceeds `u64::MAX`.
pub fn binomial(n: usize, k: usize) -> Option<u64> {
    if k > n {
        return Some(0);
    }
    let k = k.min(n - k);
    let mut c: u128 = 1;
    for i in 0..k {
        // exact at every step: c·(n − i) is divisible by i + 1
        c = c * (n - i) as u128 / (i + 1) as u128;
        if c > u64::MAX as u128 {
            return None;
        }
    }
    Some(c as u64)
}

/// FNV-1a 64-bit hash of a label (stable across platforms and versions).
pub fn fnv1a(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The subsets of size `k` of `0..n` used for one size: all of them in lexicographic order
/// when C(n, k) ≤ `max`, else `max` distinct uniformly drawn ones (each sorted) in draw
/// order. Returns the subsets and whether the enumeration was exhaustive.
///
/// # Panics
/// If `k` is 0 or greater than `n`, or `max` is 0.
pub fn subsets(n: usize, k: usize, max: usize, rng_seed: u64) -> (Vec<Vec<u32>>, bool) {
    assert!(k >= 1 && k <= n && max >= 1, "subset size must be in 1..=n");
    match binomial(n, k) {
        Some(c) if c <= max as u64 => (all_subsets(n, k), true),
        _ => {
            let mut rng = Pcg64Mcg::seed_from_u64(rng_seed);
            let mut seen: HashSet<Vec<u32>> = HashSet::with_capacity(2 * max);
            let mut out = Vec::with_capacity(max);
            while out.len() < max {
                let s = floyd(n, k, &mut rng);
                if seen.insert(s.clone()) {
                    out.push(s);
                }
            }
            (out, false)
        }
    }
}

/// Every k-subset of 0..n in lexicographic order.
fn all_subsets(n: usize, k: usize) -> Vec<Vec<u32>> {
    let mut out = Vec::new();
    let mut idx: Vec<u32> = (0..k as u32).collect();
    loop {
        out.push(idx.clone());
        // rightmost index that can still move
        let mut i = k;
        loop {
            if i == 0 {
                return out;
            }
            i -= 1;
            if (idx[i] as usize) < n - k + i {
                break;
            }
            if i == 0 {
                return out;
            }
        }
        idx[i] += 1;
        for j in i + 1..k {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// One uniformly distributed k-subset of 0..n (Floyd's algorithm), sorted.
fn floyd(n: usize, k: usize, rng: &mut Pcg64Mcg) -> Vec<u32> {
    let mut s: Vec<u32> = Vec::with_capacity(k);
    for j in (n - k)..n {
        let t = rng.random_range(0..=j) as u32;
        if s.contains(&t) {
            s.push(j as u32);
        } else {
            s.push(t);
        }
    }
    s.sort_unstable();
    s
}

/// The statistics of one subsample size for one quantity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SizeRow {
    /// Subsample size k.
    pub k: usize,
    /// Number of subsets evaluated.
    pub subsets: usize,
    /// C(n, k) (`None` above 2^64).
    pub combinations: Option<u64>,
    /// Whether every subset was evaluated.
    pub exhaustive: bool,
    /// p-fractile of the subsample means.
    pub mean_fractile: f64,
    /// Mean of the subsample means.
    pub mean_of_means: f64,
    /// Mean of the upper t bounds of the mean.
    pub t_upper_mean: f64,
    /// Largest upper t bound.
    pub t_upper_max: f64,
    /// Mean of the lower t bounds.
    pub t_lower_mean: f64,
    /// Smallest lower t bound.
    pub t_lower_min: f64,
    /// p-fractile of the subsample standard deviations.
    pub sd_fractile: f64,
    /// Mean of the subsample standard deviations.
    pub mean_of_sds: f64,
    /// Mean of the upper χ² bounds of σ.
    pub chi2_upper_mean: f64,
    /// Largest upper χ² bound.
    pub chi2_upper_max: f64,
    /// Mean of the lower χ² bounds.
    pub chi2_lower_mean: f64,
    /// Smallest lower χ² bound.
    pub chi2_lower_min: f64,
}

/// The subsampling study of one quantity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// Quantity name (e.g. `F@P`).
    pub quantity: String,
    /// Unit of the quantity.
    pub unit: String,
    /// Size of the full sample.
    pub n: usize,
    /// Mean of the full sample.
    pub full_mean: f64,
    /// Standard deviation of the full sample.
    pub full_sd: f64,
    /// One row per size k = 2 … n − 2.
    pub rows: Vec<SizeRow>,
}

/// Runs the analysis on several quantities measured on the same realizations (the same
/// subsets serve every quantity). `values[q][i]` is quantity q of realization i.
/// Sizes run in parallel; the result does not depend on the thread count.
///
/// Returns one [`Study`] per quantity; its `rows` are empty when n < 4.
///
/// # Panics
/// If the quantities have different lengths or `names`/`units` do not match `values`.
pub fn analyze(
    label: &str,
    names: &[(&str, &str)],
    values: &[Vec<f64>],
    p: &SubsampleParams,
) -> Vec<Study> {
    assert_eq!(names.len(), values.len(), "one name per quantity");
    let n = values.first().map_or(0, Vec::len);
    assert!(
        values.iter().all(|v| v.len() == n),
        "quantities of equal length"
    );
    let base = derive(p.seed, fnv1a(label));
    let sizes: Vec<usize> = if n >= 4 {
        (2..=n - 2).collect()
    } else {
        Vec::new()
    };
    // rows[size][quantity]
    let rows: Vec<Vec<SizeRow>> = sizes
        .par_iter()
        .map(|&k| {
            let (sets, exhaustive) = subsets(n, k, p.max_subsets, derive(base, k as u64));
            let f = IntervalFactors::new(k, p.confidence);
            values
                .iter()
                .map(|v| size_row(v, k, &sets, exhaustive, &f, p.fractile))
                .collect()
        })
        .collect();
    names
        .iter()
        .enumerate()
        .map(|(q, &(name, unit))| Study {
            quantity: name.to_owned(),
            unit: unit.to_owned(),
            n,
            full_mean: mean(&values[q]),
            full_sd: sd(&values[q]),
            rows: rows.iter().map(|r| r[q].clone()).collect(),
        })
        .collect()
}

fn size_row(
    v: &[f64],
    k: usize,
    sets: &[Vec<u32>],
    exhaustive: bool,
    f: &IntervalFactors,
    p: f64,
) -> SizeRow {
    let mut means = Vec::with_capacity(sets.len());
    let mut sds = Vec::with_capacity(sets.len());
    let mut sub = Vec::with_capacity(k);
    for s in sets {
        sub.clear();
        sub.extend(s.iter().map(|&i| v[i as usize]));
        means.push(mean(&sub));
        sds.push(sd(&sub));
    }
    let t_up: Vec<f64> = means
        .iter()
        .zip(&sds)
        .map(|(m, s)| m + f.t_half_width * s)
        .collect();
    let t_lo: Vec<f64> = means
        .iter()
        .zip(&sds)
        .map(|(m, s)| m - f.t_half_width * s)
        .collect();
    let c_up: Vec<f64> = sds.iter().map(|s| f.chi2_upper * s).collect();
    let c_lo: Vec<f64> = sds.iter().map(|s| f.chi2_lower * s).collect();
    let max = |x: &[f64]| x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = |x: &[f64]| x.iter().copied().fold(f64::INFINITY, f64::min);
    SizeRow {
        k,
        subsets: sets.len(),
        combinations: binomial(v.len(), k),
        exhaustive,
        mean_fractile: fractile(&means, p),
        mean_of_means: mean(&means),
        t_upper_mean: mean(&t_up),
        t_upper_max: max(&t_up),
        t_lower_mean: mean(&t_lo),
        t_lower_min: min(&t_lo),
        sd_fractile: fractile(&sds, p),
        mean_of_sds: mean(&sds),
        chi2_upper_mean: mean(&c_up),
        chi2_upper_max: max(&c_up),
        chi2_lower_mean: mean(&c_lo),
        chi2_lower_min: min(&c_lo),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomials() {
        assert_eq!(binomial(40, 2), Some(780));
        assert_eq!(binomial(40, 38), Some(780));
        assert_eq!(binomial(20, 10), Some(184_756));
        assert_eq!(binomial(10, 0), Some(1));
        assert_eq!(binomial(3, 5), Some(0));
        assert_eq!(binomial(67, 33), Some(14_226_520_737_620_288_370));
        assert_eq!(binomial(200, 100), None);
    }

    #[test]
    fn exhaustive_enumeration_is_complete_and_lexicographic() {
        let (s, ex) = subsets(5, 3, 700, 1);
        assert!(ex);
        assert_eq!(s.len(), 10);
        assert_eq!(s[0], vec![0, 1, 2]);
        assert_eq!(s[9], vec![2, 3, 4]);
        let mut sorted = s.clone();
        sorted.sort();
        assert_eq!(s, sorted, "lexicographic order");
        sorted.dedup();
        assert_eq!(sorted.len(), 10, "no repeats");
        let (s, ex) = subsets(4, 4, 700, 1);
        assert!(ex);
        assert_eq!(s, vec![vec![0, 1, 2, 3]]);
    }

    #[test]
    fn random_draws_are_distinct_valid_and_seeded() {
        // C(40, 2) = 780 > 700: the seed's boundary case
        let (a, ex) = subsets(40, 2, 700, 99);
        assert!(!ex);
        assert_eq!(a.len(), 700);
        let set: HashSet<_> = a.iter().cloned().collect();
        assert_eq!(set.len(), 700);
        assert!(a.iter().all(|s| s.len() == 2 && s[0] < s[1] && s[1] < 40));
        let (b, _) = subsets(40, 2, 700, 99);
        assert_eq!(a, b, "same seed, same subsets");
        let (c, _) = subsets(40, 2, 700, 100);
        assert_ne!(a, c);
    }

    #[test]
    fn floyd_is_uniform_over_pairs() {
        // 3-subsets of 6 (20 of them): 40,000 draws, each about 2,000 times
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let mut count = std::collections::HashMap::new();
        for _ in 0..40_000 {
            *count.entry(floyd(6, 3, &mut rng)).or_insert(0usize) += 1;
        }
        assert_eq!(count.len(), 20);
        // χ² with 19 df: the 0.999 quantile is 43.8
        let chi2: f64 = count
            .values()
            .map(|&c| (c as f64 - 2000.0).powi(2) / 2000.0)
            .sum();
        assert!(chi2 < 43.8, "chi2 = {chi2}");
    }

    #[test]
    fn analysis_of_a_small_sample_by_hand() {
        // n = 4: only k = 2, C(4,2) = 6 subsets, exhaustive
        let v = vec![1.0, 2.0, 3.0, 6.0];
        let p = SubsampleParams::default();
        let st = analyze("g", &[("F@P", "MPa")], &[v], &p);
        assert_eq!(st.len(), 1);
        let s = &st[0];
        assert_eq!(s.rows.len(), 1);
        let r = &s.rows[0];
        assert_eq!(
            (r.k, r.subsets, r.exhaustive, r.combinations),
            (2, 6, true, Some(6))
        );
        // pair means: 1.5 2 3.5 2.5 4 4.5 → mean 3 (= full mean, exhaustive)
        assert!((r.mean_of_means - 3.0).abs() < 1e-15);
        // sorted 1.5 2 2.5 3.5 4 4.5; 5 % fractile: h = 0.25 → 1.625
        assert!((r.mean_fractile - 1.625).abs() < 1e-15);
        // pair sds = |a−b|/√2: 1 2 5 1 4 3 (/√2)
        let sds: Vec<f64> = [1.0, 2.0, 5.0, 1.0, 4.0, 3.0]
            .iter()
            .map(|d| d / 2f64.sqrt())
            .collect();
        assert!((r.mean_of_sds - mean(&sds)).abs() < 1e-14);
        let t = crate::stats::t_quantile(0.975, 1.0) / 2f64.sqrt();
        // largest upper bound: the pair (1, 6): 3.5 + t·5/√2
        assert!((r.t_upper_max - (3.5 + t * 5.0 / 2f64.sqrt())).abs() < 1e-12);
        assert!((r.t_lower_min - (3.5 - t * 5.0 / 2f64.sqrt())).abs() < 1e-12);
        let up = (1.0 / crate::stats::chi2_quantile(0.025, 1.0)).sqrt();
        assert!((r.chi2_upper_max - up * 5.0 / 2f64.sqrt()).abs() < 1e-12);
        assert!((s.full_mean - 3.0).abs() < 1e-15);
        assert!((s.full_sd - sd(&[1.0, 2.0, 3.0, 6.0])).abs() < 1e-15);
    }

    #[test]
    fn forty_realizations_sizes_and_counts() {
        let p = SubsampleParams::default();
        let st = analyze(
            "study",
            &[("F@P", "MPa"), ("D@P", "-")],
            &[v40(), v40()],
            &p,
        );
        let r = &st[0].rows;
        assert_eq!(r.len(), 37, "sizes 2 … 38");
        assert_eq!(r[0].k, 2);
        assert_eq!(r[36].k, 38);
        assert!(r.iter().all(|x| x.subsets == 700 && !x.exhaustive));
        // same quantity twice gives the same rows (the subsets are shared)
        assert_eq!(st[0].rows, st[1].rows);
        // bounds bracket the estimates and shrink with k
        for x in r {
            assert!(x.t_lower_min <= x.t_lower_mean && x.t_lower_mean < x.mean_of_means);
            assert!(x.mean_of_means < x.t_upper_mean && x.t_upper_mean <= x.t_upper_max);
            assert!(x.chi2_lower_min <= x.chi2_lower_mean && x.chi2_upper_mean <= x.chi2_upper_max);
        }
        assert!(r[36].t_upper_mean - r[36].t_lower_mean < r[0].t_upper_mean - r[0].t_lower_mean);
        // reproducible for a seed, different for another
        let again = analyze("study", &[("F@P", "MPa")], &[v40()], &p);
        assert_eq!(again[0].rows, st[0].rows);
        let other = SubsampleParams {
            seed: 2,
            ..p.clone()
        };
        let other = analyze("study", &[("F@P", "MPa")], &[v40()], &other);
        assert_ne!(other[0].rows, st[0].rows);
        // and for another group label
        let other = analyze("another", &[("F@P", "MPa")], &[v40()], &p);
        assert_ne!(other[0].rows, st[0].rows);
    }

    fn v40() -> Vec<f64> {
        (0..40).map(|i| (i as f64 * 0.37).sin() + 5.0).collect()
    }

    #[test]
    fn exhaustive_where_few_subsets_exist() {
        // n = 8: C(8,k) = 28, 56, 70, 56, 28 for k = 2..6, all ≤ 700 → exhaustive
        let v: Vec<f64> = (0..8).map(|i| i as f64).collect();
        let st = analyze(
            "g",
            &[("x", "-")],
            std::slice::from_ref(&v),
            &SubsampleParams::default(),
        );
        let counts: Vec<usize> = st[0].rows.iter().map(|r| r.subsets).collect();
        assert_eq!(counts, vec![28, 56, 70, 56, 28]);
        assert!(st[0].rows.iter().all(|r| r.exhaustive));
        // exhaustive: the mean of the subsample means is the full mean exactly (up to rounding)
        assert!(
            st[0]
                .rows
                .iter()
                .all(|r| (r.mean_of_means - 3.5).abs() < 1e-12)
        );
        // with a cap of 30, k = 3..5 are drawn (30 distinct), k = 2 and 6 enumerated
        let p = SubsampleParams {
            max_subsets: 30,
            ..SubsampleParams::default()
        };
        let st = analyze("g", &[("x", "-")], &[v], &p);
        let got: Vec<(usize, bool)> = st[0]
            .rows
            .iter()
            .map(|r| (r.subsets, r.exhaustive))
            .collect();
        assert_eq!(
            got,
            vec![
                (28, true),
                (30, false),
                (30, false),
                (30, false),
                (28, true)
            ]
        );
    }
}
