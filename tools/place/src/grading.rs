//! Fuller grading: the sieve curve, the number-based size distribution of the simulated
//! fraction and inverse-CDF sampling (`ldpm-reference.md` §1.2, §2.1).
//!
//! The Fuller curve gives the volume (mass) fraction passing a sieve of size `d`:
//! `F(d) = (d / d_a)^n`. Only sizes in `[d_0, d_a]` are simulated; the finer share `F(d_0)`
//! is lumped into the matrix, so the simulated aggregate volume is
//! `V_a0 = V · v_a · (1 − (d_0/d_a)^n)`.
//!
//! With `q = 3 − n`, the *number* density of diameters consistent with `F` is
//! `f(d) ∝ d^-(q+1)` on `[d_0, d_a]`, with CDF
//! `P(d) = (1 − (d_0/d)^q) / (1 − (d_0/d_a)^q)` and inverse
//! `d = d_0 · (1 − P·(1 − (d_0/d_a)^q))^(-1/q)`.

pub use ldpm_formats::report::place::SievePoint;

use rand::RngExt;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// A Fuller grading restricted to the simulated range `[d0, da]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fuller {
    /// Fuller exponent n (0.5 classical), in (0, 3).
    pub n: f64,
    /// Minimum simulated diameter d_0, mm.
    pub d0: f64,
    /// Maximum aggregate diameter d_a, mm.
    pub da: f64,
}

impl Fuller {
    /// A checked grading; the error names the offending parameter and the fix.
    pub fn new(n: f64, d0: f64, da: f64) -> Result<Self, String> {
        if !(d0.is_finite() && d0 > 0.0) {
            return Err(format!(
                "grading.d0 = {d0} mm must be a positive size (e.g. 4)"
            ));
        }
        if !(da.is_finite() && da > 0.0) {
            return Err(format!(
                "grading.da = {da} mm must be a positive size (e.g. 18)"
            ));
        }
        if d0 >= da {
            return Err(format!(
                "grading.d0 = {d0} mm must be below grading.da = {da} mm; lower d0 or raise da"
            ));
        }
        if !(n.is_finite() && n > 0.0 && n < 3.0) {
            return Err(format!(
                "grading.fuller_n = {n} must lie in (0, 3) (0.5 is the classical Fuller curve)"
            ));
        }
        Ok(Self { n, d0, da })
    }

    /// `q = 3 − n`, the exponent of the number density `f(d) ∝ d^-(q+1)`.
    pub fn q(&self) -> f64 {
        3.0 - self.n
    }

    /// Volume fraction of all aggregate passing a sieve of size `d` (`(d/d_a)^n`, clamped
    /// to 1 above d_a).
    pub fn passing(&self, d: f64) -> f64 {
        (d / self.da).clamp(0.0, 1.0).powf(self.n)
    }

    /// Share of the aggregate volume that is simulated: `1 − (d_0/d_a)^n`.
    pub fn simulated_share(&self) -> f64 {
        1.0 - (self.d0 / self.da).powf(self.n)
    }

    /// Number-based CDF `P(d)` of the simulated diameters.
    pub fn cdf(&self, d: f64) -> f64 {
        if d <= self.d0 {
            return 0.0;
        }
        if d >= self.da {
            return 1.0;
        }
        let q = self.q();
        (1.0 - (self.d0 / d).powf(q)) / (1.0 - (self.d0 / self.da).powf(q))
    }

    /// Inverse of [`Fuller::cdf`]: the diameter with CDF value `p ∈ [0, 1]`.
    pub fn inverse_cdf(&self, p: f64) -> f64 {
        let q = self.q();
        let d = self.d0 * (1.0 - p * (1.0 - (self.d0 / self.da).powf(q))).powf(-1.0 / q);
        d.clamp(self.d0, self.da)
    }

    /// Mean particle volume `E[π d³ / 6]` under the number distribution, mm³ (analytic).
    pub fn mean_particle_volume(&self) -> f64 {
        let q = self.q();
        let norm = q * self.d0.powf(q) / (1.0 - (self.d0 / self.da).powf(q));
        // ∫ d³ · d^-(q+1) dd = ∫ d^(2-q) dd = [d^(3-q)/(3-q)] = [d^n / n]
        let m3 = norm * (self.da.powf(self.n) - self.d0.powf(self.n)) / self.n;
        std::f64::consts::PI / 6.0 * m3
    }
}

/// Volume of a sphere of diameter `d`.
#[inline]
pub fn sphere_volume(d: f64) -> f64 {
    std::f64::consts::PI / 6.0 * d * d * d
}

/// Draws diameters by inverse-CDF sampling until their volume reaches `target` (mm³), then
/// drops the last one drawn (as the open LDPM generator does), so the total lies in
/// `(target − v_last, target]` with `v_last ≤ π d_a³ / 6`. Returned largest to smallest
/// (placement order).
pub fn sample_diameters(grading: &Fuller, target: f64, rng: &mut Pcg64Mcg) -> Vec<f64> {
    let mut ds = Vec::with_capacity((target / grading.mean_particle_volume()) as usize + 16);
    let mut sum = 0.0;
    while sum < target {
        let d = grading.inverse_cdf(rng.random::<f64>());
        sum += sphere_volume(d);
        ds.push(d);
    }
    if sum > target {
        ds.pop();
    }
    ds.sort_by(|a, b| b.total_cmp(a));
    ds
}

/// The two-sided Kolmogorov–Smirnov statistic of a sample against `cdf`.
pub fn ks_statistic(sample: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    let mut s = sample.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len() as f64;
    let mut d: f64 = 0.0;
    for (i, &x) in s.iter().enumerate() {
        let f = cdf(x);
        d = d.max(f - i as f64 / n).max((i + 1) as f64 / n - f);
    }
    d
}

/// The asymptotic critical value of the KS statistic at the 1 % level: `1.628 / √n`.
pub fn ks_critical_1pct(n: usize) -> f64 {
    1.628 / (n as f64).sqrt()
}

/// The sieve curve of placed particles against the target Fuller curve at `points` sieve
/// sizes spaced logarithmically over `[d_0, d_a]`.
pub fn sieve_curve(grading: &Fuller, diameters: &[f64], points: usize) -> Vec<SievePoint> {
    let mut sorted: Vec<f64> = diameters.to_vec();
    sorted.sort_by(f64::total_cmp);
    let total: f64 = sorted.iter().map(|&d| sphere_volume(d)).sum();
    let fine = grading.passing(grading.d0);
    let points = points.max(2);
    let (l0, l1) = (grading.d0.ln(), grading.da.ln());
    let mut out = Vec::with_capacity(points);
    let mut acc = 0.0;
    let mut i = 0;
    for k in 0..points {
        let size = if k + 1 == points {
            grading.da
        } else {
            (l0 + (l1 - l0) * k as f64 / (points - 1) as f64).exp()
        };
        while i < sorted.len() && sorted[i] <= size {
            acc += sphere_volume(sorted[i]);
            i += 1;
        }
        let share = if total > 0.0 { acc / total } else { 0.0 };
        out.push(SievePoint {
            size,
            target: grading.passing(size),
            reached: fine + (1.0 - fine) * share,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn seed_grading() -> Fuller {
        Fuller::new(0.5, 4.0, 18.0).unwrap()
    }

    #[test]
    fn cdf_and_inverse_agree() {
        let g = seed_grading();
        for p in [0.0, 0.1, 0.5, 0.9, 0.999, 1.0] {
            let d = g.inverse_cdf(p);
            assert!((g.cdf(d) - p).abs() < 1e-12, "p = {p}");
        }
        assert_eq!(g.inverse_cdf(0.0), 4.0);
        assert!((g.inverse_cdf(1.0) - 18.0).abs() < 1e-12);
    }

    #[test]
    fn simulated_share_matches_reference() {
        // ldpm-reference §15: 1 − (4/18)^0.5 = 0.529
        assert!((seed_grading().simulated_share() - 0.528595).abs() < 1e-6);
    }

    #[test]
    fn mean_volume_matches_monte_carlo() {
        let g = seed_grading();
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let n = 1_000_000;
        let mc: f64 = (0..n)
            .map(|_| sphere_volume(g.inverse_cdf(rng.random::<f64>())))
            .sum::<f64>()
            / n as f64;
        let exact = g.mean_particle_volume();
        assert!((mc / exact - 1.0).abs() < 0.01, "mc {mc} exact {exact}");
    }

    #[test]
    fn sampled_volume_within_one_largest_particle_and_sorted() {
        let g = seed_grading();
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let target = 1.0e6;
        let ds = sample_diameters(&g, target, &mut rng);
        let v: f64 = ds.iter().map(|&d| sphere_volume(d)).sum();
        assert!(v <= target && target - v <= sphere_volume(g.da), "v = {v}");
        assert!(ds.windows(2).all(|w| w[0] >= w[1]));
        assert!(ds.iter().all(|&d| (4.0..=18.0).contains(&d)));
    }

    #[test]
    fn sizes_pass_ks_at_one_percent() {
        let g = seed_grading();
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        let ds = sample_diameters(&g, 2.0e6, &mut rng);
        let d = ks_statistic(&ds, |x| g.cdf(x));
        assert!(d < ks_critical_1pct(ds.len()), "D = {d}, n = {}", ds.len());
        // and the test has power: a wrong exponent fails it
        let wrong = Fuller::new(1.5, 4.0, 18.0).unwrap();
        let dw = ks_statistic(&ds, |x| wrong.cdf(x));
        assert!(dw > ks_critical_1pct(ds.len()), "D = {dw}");
    }

    #[test]
    fn sieve_curve_ends_at_one_and_starts_at_fine_share() {
        let g = seed_grading();
        let mut rng = Pcg64Mcg::seed_from_u64(2);
        let ds = sample_diameters(&g, 5.0e5, &mut rng);
        let c = sieve_curve(&g, &ds, 20);
        assert!((c[0].target - (4.0f64 / 18.0).sqrt()).abs() < 1e-12);
        assert!((c.last().unwrap().reached - 1.0).abs() < 1e-12);
        assert!(c.windows(2).all(|w| w[1].reached >= w[0].reached));
        for p in &c {
            assert!((p.reached - p.target).abs() < 0.05, "{p:?}");
        }
    }

    #[test]
    fn invalid_gradings_are_named() {
        assert!(Fuller::new(0.5, 18.0, 18.0).unwrap_err().contains("d0"));
        assert!(
            Fuller::new(0.5, -1.0, 18.0)
                .unwrap_err()
                .contains("positive")
        );
        assert!(
            Fuller::new(3.5, 4.0, 18.0)
                .unwrap_err()
                .contains("fuller_n")
        );
    }
}
