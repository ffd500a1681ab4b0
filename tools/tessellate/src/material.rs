//! Material property fields on facets (the seed's abstraction level "IRPP combined with a
//! random or gradient-based field for material characterization").
//!
//! A field is sampled at every facet centroid with [`Field::sample_physical`] (the field's
//! unit box mapped onto `[0, d]³`, `d` the specimen's largest dimension) and standardised
//! with the field's own statistics, `z = (v − mean)/std`. A transform then turns `z` into a
//! property value `X` with target mean `M` and coefficient of variation `C`; the facet
//! stores the multiplier `X / M`. Inadmissible values (zero or negative strength or
//! modulus) are impossible by construction, as the seed requires:
//!
//! * `lognormal`: `X = M exp(σ z − σ²/2)`, `σ² = ln(1 + C²)`: exact mean `M` and CoV `C`
//!   for a Gaussian field, always positive.
//! * `truncated`: the normal `N(M, (CM)²)` truncated below at `floor·M`, by quantile
//!   mapping `X = M + CM Φ⁻¹(Φ(a) + Φ(z)(1 − Φ(a)))`, `a = (floor − 1)/C`. Ranks and the
//!   correlation structure are kept; the mean rises slightly when the truncation bites.
//! * `rescale`: `X = M(1 + C z)`; when the smallest facet value would fall below
//!   `floor·M` the deviations of this realization are shrunk by one factor so that the
//!   minimum is exactly `floor·M` (linear, so correlations are kept; the realized CoV is
//!   reported).

pub use ldpm_formats::report::tess::MaterialStats;

use ldpm_formats::field::Field;
use ldpm_formats::stage::ParamError;
use statrs::distribution::{ContinuousCDF, Normal};

/// How field values become admissible property values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Transform {
    /// Lognormal with the given mean and CoV.
    Lognormal,
    /// Normal truncated below at `floor × mean`.
    Truncated,
    /// Linear, deviations shrunk if needed to keep every value ≥ `floor × mean`.
    Rescale,
}

impl Transform {
    /// Name as written in the artifact and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Transform::Lognormal => "lognormal",
            Transform::Truncated => "truncated",
            Transform::Rescale => "rescale",
        }
    }
}

/// One material property field to put on the facets.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MaterialSpec {
    /// Property name, e.g. `tensile_strength`.
    pub property: String,
    /// Target mean M (in the property's unit), > 0.
    pub mean: f64,
    /// Target coefficient of variation C, ≥ 0.
    pub cov: f64,
    /// The transform.
    pub transform: Transform,
    /// Smallest admissible value as a fraction of the mean (truncated, rescale), in (0, 1).
    /// Default 0.05.
    pub floor: f64,
}

/// Checks a spec; the error names the offending field of [`MaterialSpec`].
pub fn check_spec(s: &MaterialSpec) -> Result<(), ParamError> {
    if s.property.trim().is_empty() {
        return Err(ParamError::new(
            "property",
            "''",
            "name the property (e.g. tensile_strength)",
        ));
    }
    if !(s.mean.is_finite() && s.mean > 0.0) {
        let why = format!("the mean of '{}' must be a positive number", s.property);
        return Err(ParamError::new("mean", s.mean, why));
    }
    if !(s.cov.is_finite() && s.cov >= 0.0) {
        let why = format!("the CoV of '{}' must be ≥ 0", s.property);
        return Err(ParamError::new("cov", s.cov, why));
    }
    if !(s.floor > 0.0 && s.floor < 1.0) {
        return Err(ParamError::new("floor", s.floor, "must lie in (0, 1)"));
    }
    Ok(())
}

/// Why [`multipliers`] could not map a field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialError {
    /// A field of the spec is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The field has no variation to map (std 0).
    #[error("the field for '{0}' is constant (std 0); give a random or gradient field")]
    Constant(String),
}

/// Per-facet multipliers of one property.
///
/// # Errors
/// When the spec is invalid or the field is constant (no variation to map).
pub fn multipliers(
    field: &Field,
    centroids: &[[f64; 3]],
    d: f64,
    spec: &MaterialSpec,
) -> Result<(Vec<f64>, MaterialStats), MaterialError> {
    check_spec(spec)?;
    let (fm, fs) = (field.stats.mean, field.stats.std);
    if fs.is_nan() || fs <= 0.0 {
        return Err(MaterialError::Constant(spec.property.clone()));
    }
    let z: Vec<f64> = centroids
        .iter()
        .map(|c| (field.sample_physical(*c, d) - fm) / fs)
        .collect();
    let c = spec.cov;
    let mut shrink = 1.0;
    let out: Vec<f64> = match spec.transform {
        Transform::Lognormal => {
            let s2 = (1.0 + c * c).ln();
            let s = s2.sqrt();
            z.iter().map(|&z| (s * z - 0.5 * s2).exp()).collect()
        }
        Transform::Truncated => {
            if c == 0.0 {
                vec![1.0; z.len()]
            } else {
                let std = Normal::standard();
                let a = (spec.floor - 1.0) / c;
                let pa = std.cdf(a);
                z.iter()
                    .map(|&z| {
                        let u = (pa + std.cdf(z) * (1.0 - pa)).clamp(pa, 1.0 - 1e-16);
                        let x = 1.0 + c * std.inverse_cdf(u);
                        // Φ⁻¹ rounding could step a hair below the bound
                        x.max(spec.floor)
                    })
                    .collect()
            }
        }
        Transform::Rescale => {
            let zmin = z.iter().copied().fold(f64::INFINITY, f64::min);
            if c > 0.0 && 1.0 + c * zmin < spec.floor {
                shrink = (1.0 - spec.floor) / (-c * zmin);
            }
            z.iter()
                .map(|&z| (1.0 + shrink * c * z).max(spec.floor))
                .collect()
        }
    };
    let stats = stats_of(&out, shrink);
    Ok((out, stats))
}

fn stats_of(v: &[f64], shrink: f64) -> MaterialStats {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    MaterialStats {
        mean,
        cov: if mean != 0.0 { var.sqrt() / mean } else { 0.0 },
        min: v.iter().copied().fold(f64::INFINITY, f64::min),
        max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        shrink,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// A white Gaussian field on 32³ and one centroid at every sample centre.
    fn white(seed: u64) -> (Field, Vec<[f64; 3]>) {
        let mut r = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let n = 32;
        let vals: Vec<f32> = (0..n * n * n)
            .map(|_| {
                let z: f64 = StandardNormal.sample(&mut r);
                z as f32
            })
            .collect();
        let f = Field::new(
            [n, n, n],
            vals,
            ldpm_formats::field::Generator::Other {
                description: "white".into(),
            },
        );
        let h = 100.0 / n as f64;
        let mut c = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    c.push([
                        (i as f64 + 0.5) * h,
                        (j as f64 + 0.5) * h,
                        (k as f64 + 0.5) * h,
                    ]);
                }
            }
        }
        (f, c)
    }

    fn spec(t: Transform, cov: f64) -> MaterialSpec {
        MaterialSpec {
            property: "tensile_strength".into(),
            mean: 2.54,
            cov,
            transform: t,
            floor: 0.05,
        }
    }

    #[test]
    fn lognormal_has_the_target_moments() {
        let (f, c) = white(1);
        let (m, st) = multipliers(&f, &c, 100.0, &spec(Transform::Lognormal, 0.3)).unwrap();
        assert!(m.iter().all(|&x| x > 0.0));
        assert!((st.mean - 1.0).abs() < 0.01, "{st:?}");
        assert!((st.cov - 0.3).abs() < 0.01, "{st:?}");
    }

    #[test]
    fn every_transform_is_admissible_even_at_huge_cov() {
        let (f, c) = white(2);
        for t in [
            Transform::Lognormal,
            Transform::Truncated,
            Transform::Rescale,
        ] {
            let (m, st) = multipliers(&f, &c, 100.0, &spec(t, 2.0)).unwrap();
            assert!(m.iter().all(|&x| x.is_finite() && x > 0.0), "{t:?} {st:?}");
            if t != Transform::Lognormal {
                assert!(st.min >= 0.05 - 1e-15, "{t:?} {st:?}");
            }
        }
        // rescale had to shrink and hits the floor exactly
        let (_, st) = multipliers(&f, &c, 100.0, &spec(Transform::Rescale, 2.0)).unwrap();
        assert!(st.shrink < 1.0);
        assert!((st.min - 0.05).abs() < 1e-12, "{st:?}");
    }

    #[test]
    fn small_cov_transforms_agree_with_the_linear_map() {
        let (f, c) = white(3);
        let (a, _) = multipliers(&f, &c, 100.0, &spec(Transform::Truncated, 0.1)).unwrap();
        let (b, sb) = multipliers(&f, &c, 100.0, &spec(Transform::Rescale, 0.1)).unwrap();
        assert_eq!(sb.shrink, 1.0);
        // at C = 0.1 the truncation at 0.05 M is 9.5σ away: both are the same linear map
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9, "{x} {y}");
        }
    }

    #[test]
    fn bad_specs_name_the_option() {
        let (f, c) = white(4);
        let param = |s: &MaterialSpec| match multipliers(&f, &c, 100.0, s) {
            Err(MaterialError::Param(p)) => (p.name, p.value),
            other => panic!("{other:?}"),
        };
        let mut s = spec(Transform::Lognormal, 0.2);
        s.mean = -1.0;
        assert_eq!(param(&s), ("mean", "-1".to_string()));
        let mut s = spec(Transform::Lognormal, 0.2);
        s.cov = f64::NAN;
        assert_eq!(param(&s), ("cov", "NaN".to_string()));
        let mut s = spec(Transform::Lognormal, 0.2);
        s.floor = 1.0;
        assert_eq!(param(&s), ("floor", "1".to_string()));
        let flat = Field::from_fn([4, 4, 4], |_, _, _| 1.0);
        let e = multipliers(&flat, &c, 100.0, &spec(Transform::Lognormal, 0.2)).unwrap_err();
        assert!(
            matches!(&e, MaterialError::Constant(p) if p == "tensile_strength"),
            "{e:?}"
        );
        assert!(e.to_string().contains("constant"));
    }
}
