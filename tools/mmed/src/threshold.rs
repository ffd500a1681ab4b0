//! Binarisation by Otsu's threshold (Otsu 1979, the seed's reference [33]).
//!
//! Otsu's method picks the histogram split that maximises the between-class variance
//! `w0 · w1 · (μ0 − μ1)²`. Two histograms are used:
//!
//! * 8-bit images: the 256 gray levels themselves, through imageproc's
//!   `contrast::otsu_level` (bit-exact with what any image tool computes on that image);
//! * fields and 16-bit images: a histogram of the float values with `bins` equal bins over
//!   `[min, max]` (default 256, as scikit-image's `threshold_otsu` uses), maximised by the same
//!   rule ([`otsu_bin`]). Pixels are classified by their bin, so the split is exact and does
//!   not depend on rounding at the threshold value.
//!
//! The low class is the bins `0..=k*`, the high class the bins above; ties between splits go
//! to the first (lowest) split, as in imageproc.

use serde::Serialize;

use crate::MmedError;
use crate::input::Slice;

/// Which class of the threshold is foreground (the blobs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Values above the threshold (default).
    #[default]
    High,
    /// Values at or below the threshold.
    Low,
}

impl std::str::FromStr for Phase {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "high" => Ok(Phase::High),
            "low" => Ok(Phase::Low),
            _ => Err(format!("unknown phase '{s}': use high or low")),
        }
    }
}

/// The threshold found, for the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Threshold {
    /// How it was computed (human-readable).
    pub method: String,
    /// Histogram bins.
    pub bins: usize,
    /// The last bin of the low class (k*).
    pub split_bin: usize,
    /// The threshold in value units: the upper edge of bin k* (for 8-bit images the level
    /// k* itself; pixels `> level` are high).
    pub value: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// The foreground class.
    pub phase: Phase,
    /// Fraction of pixels in the foreground.
    pub foreground_fraction: f64,
}

/// The Otsu split of a histogram: the last bin of the low class, or `None` when fewer than
/// two bins are occupied (the split is undefined).
pub fn otsu_bin(hist: &[u64]) -> Option<usize> {
    let total: u64 = hist.iter().sum();
    let total_sum: f64 = hist
        .iter()
        .enumerate()
        .map(|(k, &c)| k as f64 * c as f64)
        .sum();
    let (mut w0, mut sum0) = (0u64, 0f64);
    let mut best: Option<(usize, f64)> = None;
    for (k, &c) in hist.iter().enumerate() {
        w0 += c;
        if w0 == 0 {
            continue;
        }
        let w1 = total - w0;
        if w1 == 0 {
            break;
        }
        sum0 += k as f64 * c as f64;
        let m0 = sum0 / w0 as f64;
        let m1 = (total_sum - sum0) / w1 as f64;
        let var = w0 as f64 * w1 as f64 * (m0 - m1).powi(2);
        if best.is_none_or(|(_, v)| var > v) {
            best = Some((k, var));
        }
    }
    best.map(|(k, _)| k)
}

/// Binarises a slice: returns the threshold and the foreground mask (1 = foreground), row-
/// major like the slice.
///
/// # Errors
/// [`MmedError::ConstantField`] when all values are equal; [`MmedError::BadParameter`] for
/// `bins < 2` or `bins > 65536`.
pub fn binarize(
    slice: &Slice,
    phase: Phase,
    bins: usize,
) -> Result<(Threshold, Vec<u8>), MmedError> {
    if !(2..=65536).contains(&bins) {
        return Err(MmedError::BadParameter {
            name: "--bins",
            value: bins.to_string(),
            why: "the Otsu histogram needs 2..=65536 bins (default 256)".into(),
        });
    }
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for &v in &slice.values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    // (a NaN would also land here; fields and images are validated finite)
    let spread = hi > lo;
    if !spread {
        return Err(MmedError::ConstantField {
            source_desc: slice.source.clone(),
            value: lo as f64,
        });
    }
    let high = phase == Phase::High;
    let n = slice.values.len();
    let (method, nbins, split, value, mask) = if let Some(levels) = &slice.levels_u8 {
        let img =
            image::GrayImage::from_raw(slice.width as u32, slice.height as u32, levels.clone())
                .ok_or_else(|| {
                    MmedError::BadInput(format!("{}: level buffer size", slice.source))
                })?;
        let level = imageproc::contrast::otsu_level(&img);
        let mask: Vec<u8> = levels
            .iter()
            .map(|&v| u8::from((v > level) == high))
            .collect();
        (
            "otsu on the 256 gray levels of the 8-bit image (imageproc otsu_level)".to_owned(),
            256,
            level as usize,
            level as f64,
            mask,
        )
    } else {
        let (lo64, span) = (lo as f64, hi as f64 - lo as f64);
        let scale = bins as f64 / span;
        let last = bins - 1;
        let bin = |v: f32| (((v as f64 - lo64) * scale) as usize).min(last);
        let mut hist = vec![0u64; bins];
        for &v in &slice.values {
            hist[bin(v)] += 1;
        }
        let k = otsu_bin(&hist).ok_or_else(|| MmedError::ConstantField {
            source_desc: slice.source.clone(),
            value: lo64,
        })?;
        let mask: Vec<u8> = slice
            .values
            .iter()
            .map(|&v| u8::from((bin(v) > k) == high))
            .collect();
        (
            format!("otsu on a {bins}-bin histogram of the values over [min, max]"),
            bins,
            k,
            lo64 + (k + 1) as f64 / scale,
            mask,
        )
    };
    let fg = mask.iter().map(|&m| m as usize).sum::<usize>();
    Ok((
        Threshold {
            method,
            bins: nbins,
            split_bin: split,
            value,
            min: lo as f64,
            max: hi as f64,
            phase,
            foreground_fraction: fg as f64 / n as f64,
        },
        mask,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn slice(w: usize, h: usize, values: Vec<f32>) -> Slice {
        Slice {
            width: w,
            height: h,
            side_px: w.max(h),
            values,
            levels_u8: None,
            y_up: true,
            source: "test".into(),
        }
    }

    #[test]
    fn otsu_splits_two_clusters_between_them() {
        // Two well separated clusters: any split between them maximises the variance; the
        // first such split is the last bin of the low cluster.
        let mut h = vec![0u64; 16];
        h[2] = 50;
        h[3] = 50;
        h[11] = 30;
        h[12] = 70;
        assert_eq!(otsu_bin(&h), Some(3));
        assert_eq!(otsu_bin(&[0, 5, 0, 0]), None);
        assert_eq!(otsu_bin(&[0, 0, 0]), None);
        assert_eq!(otsu_bin(&[1, 1]), Some(0));
    }

    #[test]
    fn histogram_otsu_equals_imageproc_on_full_range_levels() {
        // With levels spanning 0..=255 the 256-bin float histogram is the level histogram,
        // so both paths must find the same level.
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        for case in 0..20 {
            let (w, h) = (40, 30);
            let mut levels: Vec<u8> = (0..w * h)
                .map(|_| {
                    let a: f64 = rng.random();
                    let b: f64 = rng.random();
                    // skewed bimodal mixtures
                    if a < 0.3 + 0.02 * case as f64 {
                        (60.0 + 40.0 * b) as u8
                    } else {
                        (150.0 + 90.0 * b * b) as u8
                    }
                })
                .collect();
            levels[0] = 0;
            levels[1] = 255;
            let img = image::GrayImage::from_raw(w as u32, h as u32, levels.clone()).unwrap();
            let want = imageproc::contrast::otsu_level(&img);
            let s = slice(w, h, levels.iter().map(|&v| v as f32).collect());
            let (t, mask) = binarize(&s, Phase::High, 256).unwrap();
            assert_eq!(t.split_bin, want as usize, "case {case}");
            for (m, &v) in mask.iter().zip(&levels) {
                assert_eq!(*m == 1, v > want);
            }
            // and the imageproc path itself
            let mut s8 = s.clone();
            s8.levels_u8 = Some(levels.clone());
            let (t8, mask8) = binarize(&s8, Phase::High, 256).unwrap();
            assert_eq!((t8.split_bin, t8.value), (want as usize, want as f64));
            assert_eq!(mask8, mask);
            assert!(t8.method.contains("imageproc"));
        }
    }

    #[test]
    fn phase_low_is_the_complement_and_constant_fields_fail() {
        let v: Vec<f32> = (0..64).map(|i| ((i * 37) % 64) as f32 / 7.0).collect();
        let s = slice(8, 8, v);
        let (th, mh) = binarize(&s, Phase::High, 256).unwrap();
        let (tl, ml) = binarize(&s, Phase::Low, 256).unwrap();
        assert_eq!(th.value, tl.value);
        assert!(mh.iter().zip(&ml).all(|(a, b)| a + b == 1));
        assert!((th.foreground_fraction + tl.foreground_fraction - 1.0).abs() < 1e-12);
        // the reported value separates the classes
        for (&v, &m) in s.values.iter().zip(&mh) {
            assert_eq!(m == 1, (v as f64) > th.value - 1e-9, "{v} vs {}", th.value);
        }
        let c = slice(8, 8, vec![3.0; 64]);
        let e = binarize(&c, Phase::High, 256).unwrap_err();
        assert!(matches!(e, MmedError::ConstantField { .. }), "{e}");
        assert!(e.to_string().contains("Otsu"));
        assert!(binarize(&s, Phase::High, 1).is_err());
    }
}
