//! `*.field`: a scalar field on a regular 2D or 3D lattice (written by `rfgen`).
//!
//! # Lattice convention
//!
//! * Shape `[nx, ny, nz]` (`nz = 1` in 2D); values are `f32`, x fastest:
//!   `index = i + nx·(j + ny·k)`.
//! * The lattice is isotropic with spacing `h = 1 / max(nx, ny, nz)` and sample `(i, j, k)` at
//!   the cell centre `((i+½)h, (j+½)h, (k+½)h)`. A cubic lattice therefore covers exactly the
//!   unit box `[0,1]^dim`; a non-cubic one covers the sub-box `[0, nx h] × [0, ny h] × …`.
//! * At use a field is mapped onto `[0, d]^3`, `d` the specimen's largest dimension, by
//!   scaling coordinates by `1/d` ([`Field::sample_unit`]); the seed generates its fields in
//!   a `d × d × d` box, so correlation lengths are relative to `d`.

use serde::{Deserialize, Serialize};

use crate::container::Artifact;

/// A scalar field on a regular lattice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Field {
    /// Dimension, 2 or 3.
    pub dim: u8,
    /// Lattice shape `[nx, ny, nz]` (`nz = 1` when `dim = 2`).
    pub shape: [usize; 3],
    /// Values, x fastest.
    pub values: Vec<f32>,
    /// Statistics of `values` (computed in f64, fixed order).
    pub stats: FieldStats,
    /// How the field was made.
    pub generator: Generator,
}

/// Summary statistics of a field's values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FieldStats {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Standard deviation (population, divides by N).
    pub std: f64,
}

/// The generator parameters stored with a field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Generator {
    /// Gaussian random field by FFT spectral synthesis.
    Random {
        /// Spectral exponent a of p(k) = 1/k^a.
        a: f64,
        /// `amplitude` (|F| ∝ k^-a) or `power` (|F|² ∝ k^-a).
        convention: String,
        /// The seed of this realization (already derived from the run seed).
        seed: u64,
        /// Realization index within the run.
        realization: u64,
        /// Marginal transform applied after standardization (`gaussian`, `uniform`, …).
        map: String,
    },
    /// Directional (gradient) field.
    Gradient {
        /// Axis 0 = x, 1 = y, 2 = z.
        axis: u8,
        /// +1 increasing along the axis, −1 decreasing.
        sign: i8,
        /// Profile name (`linear`, `power:P`).
        profile: String,
    },
    /// Weighted sum of other fields.
    Combine {
        /// Weights, one per input.
        weights: Vec<f64>,
        /// Payload checksums of the inputs.
        inputs: Vec<u64>,
    },
    /// Anything else (tests, imports).
    Other {
        /// Free description.
        description: String,
    },
}

impl Artifact for Field {
    const KIND: &'static str = "field";
    const VERSION: u32 = 1;

    fn validate(&self) -> Result<(), String> {
        if self.dim != 2 && self.dim != 3 {
            return Err(format!("dim is {}, must be 2 or 3", self.dim));
        }
        if self.shape.contains(&0) {
            return Err(format!("shape {:?} has a zero extent", self.shape));
        }
        if self.dim == 2 && self.shape[2] != 1 {
            return Err(format!("2D field with nz = {}", self.shape[2]));
        }
        // the shape comes from a file: its product must not wrap before it is compared
        let Some(n) = self.shape.iter().try_fold(1usize, |a, &b| a.checked_mul(b)) else {
            return Err(format!(
                "shape {:?} has more lattice points than any machine holds",
                self.shape
            ));
        };
        if self.values.len() != n {
            return Err(format!(
                "{} values for shape {:?} ({n})",
                self.values.len(),
                self.shape
            ));
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            return Err(format!("value {i} is not finite"));
        }
        Ok(())
    }
}

impl FieldStats {
    /// Statistics of a slice, accumulated in f64 in index order (deterministic).
    pub fn of(values: &[f32]) -> Self {
        let n = values.len().max(1) as f64;
        let (mut min, mut max, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for &v in values {
            let v = v as f64;
            min = min.min(v);
            max = max.max(v);
            sum += v;
        }
        let mean = sum / n;
        let var = values
            .iter()
            .map(|&v| (v as f64 - mean).powi(2))
            .sum::<f64>()
            / n;
        Self {
            min,
            max,
            mean,
            std: var.sqrt(),
        }
    }
}

impl Field {
    /// A field from values (x fastest); `shape[2] == 1` makes it 2D. Statistics are computed.
    pub fn new(shape: [usize; 3], values: Vec<f32>, generator: Generator) -> Self {
        let dim = if shape[2] == 1 { 2 } else { 3 };
        let stats = FieldStats::of(&values);
        Self {
            dim,
            shape,
            values,
            stats,
            generator,
        }
    }

    /// A field from a function of the lattice indices.
    pub fn from_fn(shape: [usize; 3], f: impl Fn(usize, usize, usize) -> f32) -> Self {
        let mut v = Vec::with_capacity(shape.iter().product());
        for k in 0..shape[2] {
            for j in 0..shape[1] {
                for i in 0..shape[0] {
                    v.push(f(i, j, k));
                }
            }
        }
        Self::new(
            shape,
            v,
            Generator::Other {
                description: "from_fn".into(),
            },
        )
    }

    /// Number of lattice points.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// True for an empty lattice (never the case for a valid field).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Lattice spacing `h = 1 / max(nx, ny, nz)` in unit-box coordinates.
    pub fn spacing(&self) -> f64 {
        1.0 / *self.shape.iter().max().unwrap() as f64
    }

    /// Flat index of `(i, j, k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.shape[0] * (j + self.shape[1] * k)
    }

    /// Value at lattice point `(i, j, k)`.
    #[inline]
    pub fn get(&self, i: usize, j: usize, k: usize) -> f32 {
        self.values[self.index(i, j, k)]
    }

    /// Recomputes the statistics after `values` changed.
    pub fn refresh_stats(&mut self) {
        self.stats = FieldStats::of(&self.values);
    }

    /// Trilinear (bilinear in 2D) interpolation at unit-box coordinates `p`.
    ///
    /// Sample `(i, j, k)` sits at `((i+½)h, …)`; outside the outermost sample centres the
    /// value of the nearest centre is used (clamped, not periodic), so a field can be
    /// sampled anywhere in its box. For 2D fields `p[2]` is ignored.
    pub fn sample_unit(&self, p: [f64; 3]) -> f64 {
        let h = self.spacing();
        let mut i0 = [0usize; 3];
        let mut t = [0f64; 3];
        for a in 0..3 {
            let n = self.shape[a];
            if n == 1 {
                continue;
            }
            let x = (p[a] / h - 0.5).clamp(0.0, (n - 1) as f64);
            // x ≥ 0, so truncation equals floor (and avoids an out-of-line call: PGGF
            // samples a field tens of millions of times).
            let f = (x as usize).min(n - 2);
            i0[a] = f;
            t[a] = x - f as f64;
        }
        let step = |a: usize| usize::from(self.shape[a] > 1);
        let mut acc = 0.0;
        for c in 0..8usize {
            let (dx, dy, dz) = (c & 1, (c >> 1) & 1, (c >> 2) & 1);
            if (dx > step(0)) || (dy > step(1)) || (dz > step(2)) {
                continue;
            }
            let w = (if dx == 1 { t[0] } else { 1.0 - t[0] })
                * (if dy == 1 { t[1] } else { 1.0 - t[1] })
                * (if dz == 1 { t[2] } else { 1.0 - t[2] });
            if w != 0.0 {
                acc += w * self.get(i0[0] + dx, i0[1] + dy, i0[2] + dz) as f64;
            }
        }
        acc
    }

    /// Interpolates at a physical point `x` (mm) of a specimen whose largest dimension is `d`
    /// (mm): the field's unit box is mapped onto `[0, d]^3` at the origin.
    pub fn sample_physical(&self, x: [f64; 3], d: f64) -> f64 {
        self.sample_unit([x[0] / d, x[1] / d, x[2] / d])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Provenance, load, save};

    #[test]
    fn round_trip_2d_and_3d() {
        let d = tempfile::tempdir().unwrap();
        for shape in [[5, 3, 1], [4, 6, 7]] {
            let f = Field::from_fn(shape, |i, j, k| (i * 100 + j * 10 + k) as f32);
            let p = d.path().join("f.field");
            save(&p, &Provenance::new("t", "0", "{}", Some(1)), &f).unwrap();
            let l = load::<Field>(&p).unwrap();
            assert_eq!(l.value, f);
            assert_eq!(l.value.dim, if shape[2] == 1 { 2 } else { 3 });
        }
    }

    #[test]
    fn stats_are_population_stats() {
        let s = FieldStats::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!((s.min, s.max, s.mean), (1.0, 4.0, 2.5));
        assert!((s.std - 1.25f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn interpolation_is_exact_for_linear_fields() {
        // f = x + 2y + 3z in unit coordinates, sampled at cell centres.
        let shape = [8, 8, 8];
        let h = 1.0 / 8.0;
        let f = Field::from_fn(shape, |i, j, k| {
            ((i as f64 + 0.5) * h + 2.0 * (j as f64 + 0.5) * h + 3.0 * (k as f64 + 0.5) * h) as f32
        });
        for p in [[0.3, 0.41, 0.77], [0.5, 0.5, 0.5], [0.07, 0.93, 0.2]] {
            let want = p[0] + 2.0 * p[1] + 3.0 * p[2];
            assert!((f.sample_unit(p) - want).abs() < 1e-5, "{p:?}");
        }
        // clamped outside the centres
        assert!((f.sample_unit([0.0, 0.0625, 0.0625]) - f.sample_unit([0.0625; 3])).abs() < 1e-6);
        // physical mapping onto [0, d]^3
        assert!(
            (f.sample_physical([45.0, 61.5, 115.5], 150.0) - f.sample_unit([0.3, 0.41, 0.77]))
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn validate_rejects_inconsistent_fields() {
        let mut f = Field::from_fn([3, 3, 1], |_, _, _| 1.0);
        assert!(f.validate().is_ok());
        f.values.pop();
        assert!(f.validate().is_err());
        let mut g = Field::from_fn([3, 3, 1], |_, _, _| 1.0);
        g.values[4] = f32::NAN;
        assert!(g.validate().unwrap_err().contains("not finite"));
        // a shape whose product wraps to the value count ((2^57+128)² is 128² modulo 2^64)
        // is refused; it passed before and then crashed mmed, tessellate and rfgen
        let mut h = Field::from_fn([128, 128, 1], |_, _, _| 1.0);
        h.shape = [(1 << 57) + 128, (1 << 57) + 128, 1];
        assert!(h.validate().unwrap_err().contains("more lattice points"));
        let mut h = Field::from_fn([4, 4, 1], |_, _, _| 1.0);
        h.shape = [1 << 32, 1 << 32, 1];
        h.values.clear();
        assert!(h.validate().is_err());
    }
}
