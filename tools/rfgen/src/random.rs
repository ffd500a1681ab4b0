//! Gaussian random fields by FFT spectral synthesis (the seed's §3).
//!
//! 1. Seeded Gaussian white noise w on the lattice.
//! 2. Its DFT W(k) (real-to-complex).
//! 3. Times the amplitude A(k) = |k|^-e (e = a for the amplitude convention, a/2 for the
//!    power convention), A(0) = 0 (DC removed).
//! 4. Inverse DFT, then standardization to mean 0, variance 1.
//! 5. An optional marginal map ([`MarginalMap`]).

use std::time::Instant;

use ldpm_formats::field::{Field, Generator};
use ldpm_formats::seed::derive;
use ldpm_formats::stage::ParamError;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::fft::{C32, RealFft3, signed_frequency};
use crate::spectrum::Convention;
use crate::{RfgenError, check_shape};

/// Lattice values drawn from one noise stream (fixed, so output does not depend on threads).
pub const NOISE_BLOCK: usize = 1 << 16;
/// Block size of the fixed-order reductions.
const SUM_BLOCK: usize = 1 << 16;

/// Marginal transform applied after standardization.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MarginalMap {
    /// Keep the standard Gaussian marginal (default).
    #[default]
    Gaussian,
    /// Φ(z): uniform on (0, 1).
    Uniform,
    /// exp(μ + σz) with the given mean and coefficient of variation (σ² = ln(1 + cov²),
    /// μ = ln(mean) − σ²/2): positive values, for moduli and strengths.
    Lognormal {
        /// Target mean (> 0).
        mean: f64,
        /// Target coefficient of variation (> 0).
        cov: f64,
    },
    /// The standard normal truncated to [min, max] (in standard units), by quantile mapping:
    /// x = Φ⁻¹(Φ(min) + Φ(z)(Φ(max) − Φ(min))).
    Truncated {
        /// Lower bound (standard units).
        min: f64,
        /// Upper bound (standard units), > min.
        max: f64,
    },
}

impl MarginalMap {
    /// Parses `gaussian`, `uniform`, `lognormal:MEAN:COV`, `truncated:MIN:MAX`.
    pub fn parse(s: &str) -> Result<Self, ParamError> {
        let bad = |why: String| ParamError::new("map", s, why);
        let parts: Vec<&str> = s.split(':').collect();
        let num = |i: usize, what: &str| -> Result<f64, ParamError> {
            parts
                .get(i)
                .and_then(|p| p.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("{what} is missing or not a number")))
        };
        let m = match (parts[0], parts.len()) {
            ("gaussian", 1) => MarginalMap::Gaussian,
            ("uniform", 1) => MarginalMap::Uniform,
            ("lognormal", 3) => MarginalMap::Lognormal {
                mean: num(1, "MEAN")?,
                cov: num(2, "COV")?,
            },
            ("truncated", 3) => MarginalMap::Truncated {
                min: num(1, "MIN")?,
                max: num(2, "MAX")?,
            },
            _ => {
                return Err(bad(
                    "use gaussian, uniform, lognormal:MEAN:COV or truncated:MIN:MAX".into(),
                ));
            }
        };
        m.check().map_err(bad)?;
        Ok(m)
    }

    fn check(&self) -> Result<(), String> {
        match *self {
            MarginalMap::Lognormal { mean, cov } if !(mean > 0.0 && cov > 0.0) => {
                Err("lognormal needs MEAN > 0 and COV > 0".into())
            }
            MarginalMap::Truncated { min, max }
                if max.partial_cmp(&min) != Some(std::cmp::Ordering::Greater) =>
            {
                Err("truncated needs MIN < MAX".into())
            }
            _ => Ok(()),
        }
    }

    /// Canonical text form (as parsed).
    pub fn describe(&self) -> String {
        match *self {
            MarginalMap::Gaussian => "gaussian".into(),
            MarginalMap::Uniform => "uniform".into(),
            MarginalMap::Lognormal { mean, cov } => format!("lognormal:{mean}:{cov}"),
            MarginalMap::Truncated { min, max } => format!("truncated:{min}:{max}"),
        }
    }

    /// Applies the map to standardized values.
    pub fn apply(&self, values: &mut [f32]) {
        use statrs::distribution::{ContinuousCDF, Normal};
        let phi = |z: f64| 0.5 * statrs::function::erf::erfc(-z / std::f64::consts::SQRT_2);
        match *self {
            MarginalMap::Gaussian => {}
            MarginalMap::Uniform => {
                values
                    .par_iter_mut()
                    .for_each(|v| *v = phi(*v as f64) as f32);
            }
            MarginalMap::Lognormal { mean, cov } => {
                let s2 = (1.0 + cov * cov).ln();
                let (mu, s) = (mean.ln() - 0.5 * s2, s2.sqrt());
                values
                    .par_iter_mut()
                    .for_each(|v| *v = (mu + s * *v as f64).exp() as f32);
            }
            MarginalMap::Truncated { min, max } => {
                let n = Normal::standard();
                let (lo, hi) = (phi(min), phi(max));
                values.par_iter_mut().for_each(|v| {
                    let u = lo + phi(*v as f64) * (hi - lo);
                    *v = n.inverse_cdf(u).clamp(min, max) as f32;
                });
            }
        }
    }
}

/// Parameters of a random field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RandomParams {
    /// Spectral exponent a of p(k) = 1/k^a (≥ 0; 0 is white noise). Default 3.
    pub a: f64,
    /// Amplitude or power convention. Default amplitude.
    pub convention: Convention,
    /// Marginal map. Default Gaussian.
    pub map: MarginalMap,
}

impl Default for RandomParams {
    fn default() -> Self {
        Self {
            a: 3.0,
            convention: Convention::Amplitude,
            map: MarginalMap::Gaussian,
        }
    }
}

/// Wall time of the stages of the last generation, seconds.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Timings {
    /// Drawing the white noise.
    pub noise: f64,
    /// Forward FFT.
    pub forward: f64,
    /// Multiplying by the amplitude.
    pub filter: f64,
    /// Inverse FFT.
    pub inverse: f64,
    /// Standardization and marginal map.
    pub standardize: f64,
}

impl Timings {
    /// Sum of the stages.
    pub fn total(&self) -> f64 {
        self.noise + self.forward + self.filter + self.inverse + self.standardize
    }
}

/// The seed of realization `r` of a run seeded with `seed`.
pub fn realization_seed(seed: u64, r: u64) -> u64 {
    derive(seed, r)
}

/// A planned random-field generator: FFT plans and the spectrum buffer are made once and
/// reused for every realization.
#[derive(Debug)]
pub struct FieldGenerator {
    params: RandomParams,
    plan: RealFft3,
    spec: Vec<C32>,
    /// Per-axis squared-wavenumber scales (cycles per unit length)².
    scale2: [f64; 3],
    timings: Timings,
}

impl FieldGenerator {
    /// Plans a generator for `shape` (`nz = 1` for 2D).
    ///
    /// # Errors
    /// [`RfgenError::InvalidShape`] or [`RfgenError::InvalidParameter`].
    pub fn new(shape: [usize; 3], params: RandomParams) -> Result<Self, RfgenError> {
        check_shape(shape)?;
        if !(params.a.is_finite() && params.a >= 0.0) {
            return Err(RfgenError::InvalidParameter {
                name: "a",
                value: params.a.to_string(),
                why: "the spectral exponent must be a finite number ≥ 0".into(),
            });
        }
        params
            .map
            .check()
            .map_err(|why| RfgenError::InvalidParameter {
                name: "map",
                value: params.map.describe(),
                why,
            })?;
        let plan = RealFft3::new(shape);
        let nmax = *shape.iter().max().unwrap() as f64;
        // Frequency index i along an axis of n samples is i / (n h) = i · nmax / n cycles.
        let scale2 = shape.map(|n| (nmax / n as f64).powi(2));
        let spec = vec![C32::default(); plan.spectrum_len()];
        Ok(Self {
            params,
            plan,
            spec,
            scale2,
            timings: Timings::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RandomParams {
        &self.params
    }

    /// Stage timings of the last call to [`generate`](Self::generate).
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// Generates realization `realization` with the (already derived) `seed`.
    pub fn generate(&mut self, seed: u64, realization: u64) -> Field {
        let mut values = Vec::new();
        self.generate_into(seed, &mut values);
        Field::new(
            self.plan.shape(),
            values,
            Generator::Random {
                a: self.params.a,
                convention: self.params.convention.name().into(),
                seed,
                realization,
                map: self.params.map.describe(),
            },
        )
    }

    /// Generates into a caller-owned buffer (resized to the lattice), so a Monte Carlo loop
    /// allocates nothing.
    pub fn generate_into(&mut self, seed: u64, values: &mut Vec<f32>) {
        let shape = self.plan.shape();
        values.resize(shape.iter().product(), 0.0);
        let t0 = Instant::now();
        fill_white_noise(seed, values);
        let t1 = Instant::now();
        self.plan.forward(values, &mut self.spec);
        let t2 = Instant::now();
        self.apply_amplitude();
        let t3 = Instant::now();
        self.plan.inverse(&mut self.spec, values);
        let t4 = Instant::now();
        standardize(values);
        self.params.map.apply(values);
        let t5 = Instant::now();
        let s = |a: Instant, b: Instant| (b - a).as_secs_f64();
        self.timings = Timings {
            noise: s(t0, t1),
            forward: s(t1, t2),
            filter: s(t2, t3),
            inverse: s(t3, t4),
            standardize: s(t4, t5),
        };
    }

    /// Multiplies the half spectrum by |k|^-e, zeroing the DC term.
    fn apply_amplitude(&mut self) {
        let [nxh, ny, nz] = self.plan.spectrum_shape();
        let [_, nyl, nzl] = self.plan.shape();
        let half_e = 0.5 * self.params.convention.amplitude_exponent(self.params.a) as f32;
        let [sx, sy, sz] = self.scale2;
        let kx2: Vec<f64> = (0..nxh).map(|i| (i * i) as f64 * sx).collect();
        self.spec
            .par_chunks_mut(nxh * ny)
            .enumerate()
            .for_each(|(iz, plane)| {
                let fz = signed_frequency(iz, nzl);
                let kz2 = fz * fz * sz;
                for (iy, row) in plane.chunks_exact_mut(nxh).enumerate() {
                    let fy = signed_frequency(iy, nyl);
                    let kyz2 = fy * fy * sy + kz2;
                    for (v, &k2x) in row.iter_mut().zip(&kx2) {
                        let k2 = (k2x + kyz2) as f32;
                        // |k|^-e = (k²)^(-e/2); the DC term (k = 0) is removed.
                        *v *= if k2 > 0.0 { k2.powf(-half_e) } else { 0.0 };
                    }
                }
            });
        let _ = nz;
    }
}

/// Fills `values` with standard normal white noise, block `b` from stream `derive(seed, b)`.
pub fn fill_white_noise(seed: u64, values: &mut [f32]) {
    values
        .par_chunks_mut(NOISE_BLOCK)
        .enumerate()
        .for_each(|(b, block)| {
            let mut rng = Pcg64Mcg::seed_from_u64(derive(seed, b as u64));
            for v in block {
                *v = rng.sample::<f32, _>(StandardNormal);
            }
        });
}

/// Mean and population standard deviation, accumulated in f64 over fixed blocks.
pub fn mean_std(values: &[f32]) -> (f64, f64) {
    let n = values.len() as f64;
    let sums: Vec<f64> = values
        .par_chunks(SUM_BLOCK)
        .map(|c| c.iter().map(|&v| v as f64).sum())
        .collect();
    let mean = sums.iter().sum::<f64>() / n;
    let sq: Vec<f64> = values
        .par_chunks(SUM_BLOCK)
        .map(|c| c.iter().map(|&v| (v as f64 - mean).powi(2)).sum())
        .collect();
    (mean, (sq.iter().sum::<f64>() / n).sqrt())
}

/// Standardizes to mean 0 and variance 1 (a constant field is left at 0).
pub fn standardize(values: &mut [f32]) {
    let (mean, std) = mean_std(values);
    let inv = if std > 0.0 { 1.0 / std } else { 0.0 };
    values
        .par_iter_mut()
        .for_each(|v| *v = ((*v as f64 - mean) * inv) as f32);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generator_stream_golden_values() {
        // Guards the portable generator stream (rand_pcg + rand_distr, Cargo.lock pinned).
        let mut rng = Pcg64Mcg::seed_from_u64(12345);
        assert_eq!(rng.random::<u64>(), 0x653e_6e1a_470a_bf05);
        let mut v = vec![0f32; 4];
        fill_white_noise(7, &mut v);
        let bits: Vec<u32> = v.iter().map(|x| x.to_bits()).collect();
        assert_eq!(bits, GOLDEN_NOISE, "noise stream changed: {v:?}");
    }
    // First four noise values of seed 7 (1.8506345, 0.17427824, -1.0520602, -1.3319674).
    const GOLDEN_NOISE: [u32; 4] = [1072488855, 1043494399, 3213273577, 3215621608];

    #[test]
    fn map_parsing() {
        assert_eq!(MarginalMap::parse("uniform").unwrap(), MarginalMap::Uniform);
        assert_eq!(
            MarginalMap::parse("lognormal:2.5:0.2").unwrap(),
            MarginalMap::Lognormal {
                mean: 2.5,
                cov: 0.2
            }
        );
        assert!(MarginalMap::parse("lognormal:-1:0.2").is_err());
        assert!(MarginalMap::parse("truncated:1:0").is_err());
        assert!(MarginalMap::parse("beta:1:2").is_err());
        assert!(
            MarginalMap::parse("lognormal:x:0.2")
                .unwrap_err()
                .why
                .contains("MEAN")
        );
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let p = |a| RandomParams {
            a,
            ..Default::default()
        };
        assert!(FieldGenerator::new([8, 8, 1], p(-1.0)).is_err());
        assert!(FieldGenerator::new([8, 8, 1], p(f64::NAN)).is_err());
        assert!(FieldGenerator::new([0, 8, 1], p(1.0)).is_err());
        assert!(FieldGenerator::new([8, 8, 2], p(1.0)).is_err());
    }
}
