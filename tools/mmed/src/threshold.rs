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

pub use ldpm_formats::report::mmed::{Phase, Threshold};

use rayon::prelude::*;

use crate::MmedError;

/// Pixels per parallel work item (histograms are integer counts, so the split does not
/// change any result).
const CHUNK: usize = 1 << 16;

/// Maps a value to its histogram bin: `⌊min((v − min) · bins / (max − min), bins − 1)⌋`, in
/// f32 (the same function bins the histogram and places the cut, so the split is exact).
#[derive(Debug, Clone, Copy)]
struct Binner {
    lo: f32,
    scale: f32,
    last: usize,
}

impl Binner {
    fn new(lo: f32, hi: f32, bins: usize) -> Self {
        Self {
            lo,
            scale: (bins as f64 / (hi as f64 - lo as f64)) as f32,
            last: bins - 1,
        }
    }

    #[inline(always)]
    fn of(&self, v: f32) -> usize {
        // v ≥ lo, so the product is ≥ 0; `as` saturates, so the index is always in range
        ((v - self.lo) * self.scale).min(self.last as f32) as u32 as usize
    }

    /// Counts per bin. Bins are computed a block at a time (a loop the compiler
    /// vectorises), then counted into four interleaved sub-histograms, which breaks the
    /// store-to-load chain of repeated bins.
    fn histogram(&self, values: &[f32]) -> Vec<u64> {
        let n = self.last + 1;
        let mut h = vec![0u32; 4 * n];
        let mut idx = [0u32; 1024];
        for block in values.chunks(1024) {
            let ids = &mut idx[..block.len()];
            for (o, &v) in ids.iter_mut().zip(block) {
                *o = self.of(v) as u32;
            }
            let mut it = ids.chunks_exact(4);
            for q in &mut it {
                h[q[0] as usize] += 1;
                h[n + q[1] as usize] += 1;
                h[2 * n + q[2] as usize] += 1;
                h[3 * n + q[3] as usize] += 1;
            }
            for &b in it.remainder() {
                h[b as usize] += 1;
            }
        }
        (0..n)
            .map(|b| h[b] as u64 + h[n + b] as u64 + h[2 * n + b] as u64 + h[3 * n + b] as u64)
            .collect()
    }

    /// The smallest f32 `c` in `(lo, hi]` with `of(c) > k` (for `k < last`), so that
    /// `of(v) > k ⇔ v ≥ c` for every value in `[lo, hi]`, because `of` is monotone (rounded
    /// subtraction and multiplication and the floor all preserve order). Found by bisection
    /// on the ordered bit patterns of the floats between `lo` and `hi`.
    fn cut_above(&self, k: usize, hi: f32) -> f32 {
        let (mut a, mut b) = (ordered(self.lo), ordered(hi));
        // invariant: of(a) <= k < of(b)
        while b - a > 1 {
            let m = a + (b - a) / 2;
            if self.of(from_ordered(m)) > k {
                b = m;
            } else {
                a = m;
            }
        }
        from_ordered(b)
    }
}

/// A key with the order of the floats: `x < y ⇔ ordered(x) < ordered(y)` (−0 just below +0).
fn ordered(x: f32) -> u32 {
    let b = x.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// The inverse of [`ordered`].
fn from_ordered(k: u32) -> f32 {
    f32::from_bits(if k & 0x8000_0000 != 0 {
        k & 0x7fff_ffff
    } else {
        !k
    })
}

/// Smallest and largest value (order-independent, so parallel).
fn min_max(values: &[f32]) -> (f32, f32) {
    values
        .par_chunks(CHUNK)
        .map(|c| {
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for &v in c {
                lo = if v < lo { v } else { lo };
                hi = if v > hi { v } else { hi };
            }
            (lo, hi)
        })
        .reduce(
            || (f32::INFINITY, f32::NEG_INFINITY),
            |a, b| (a.0.min(b.0), a.1.max(b.1)),
        )
}
use crate::input::Slice;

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
            name: "bins",
            value: bins.to_string(),
            why: "the Otsu histogram needs 2..=65536 bins (default 256)".into(),
        });
    }
    let (lo, hi) = min_max(&slice.values);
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
        let mut mask = vec![0u8; n];
        mask.par_chunks_mut(CHUNK)
            .zip(levels.par_chunks(CHUNK))
            .for_each(|(m, v)| {
                for (m, &v) in m.iter_mut().zip(v) {
                    *m = u8::from((v > level) == high);
                }
            });
        (
            "otsu on the 256 gray levels of the 8-bit image (imageproc otsu_level)".to_owned(),
            256,
            level as usize,
            level as f64,
            mask,
        )
    } else {
        let bin = Binner::new(lo, hi, bins);
        let hist = slice
            .values
            .par_chunks(CHUNK)
            .map(|c| bin.histogram(c))
            .reduce(
                || vec![0u64; bins],
                |mut a, b| {
                    for (x, y) in a.iter_mut().zip(b) {
                        *x += y;
                    }
                    a
                },
            );
        let k = otsu_bin(&hist).ok_or_else(|| MmedError::ConstantField {
            source_desc: slice.source.clone(),
            value: lo as f64,
        })?;
        // bin(v) is monotone in v, so "bin(v) > k" is exactly "v >= cut"
        let cut = bin.cut_above(k, hi);
        let mut mask = vec![0u8; n];
        mask.par_chunks_mut(CHUNK)
            .zip(slice.values.par_chunks(CHUNK))
            .for_each(|(m, v)| {
                for (m, &v) in m.iter_mut().zip(v) {
                    *m = u8::from((v >= cut) == high);
                }
            });
        (
            format!("otsu on a {bins}-bin histogram of the values over [min, max]"),
            bins,
            k,
            lo as f64 + (k + 1) as f64 * (hi as f64 - lo as f64) / bins as f64,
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
    fn cut_value_reproduces_the_bin_split_exactly() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        for case in 0..50 {
            let lo = -3.0 + case as f32 * 0.37;
            let hi = lo + 0.01 + case as f32 * case as f32 * 0.5;
            let bins = 2 + case * 5;
            let b = Binner::new(lo, hi, bins);
            let vals: Vec<f32> = (0..5000)
                .map(|_| lo + (hi - lo) * rng.random::<f32>())
                .chain([lo, hi])
                .collect();
            for k in [0, bins / 3, bins / 2, bins - 2]
                .into_iter()
                .filter(|&k| k + 1 < bins)
            {
                let c = b.cut_above(k, hi);
                assert!(
                    b.of(c) > k && b.of(from_ordered(ordered(c) - 1)) <= k,
                    "case {case} k {k} bins {bins} lo {lo} hi {hi} c {c} of(c) {} of(lo) {} of(hi) {}",
                    b.of(c),
                    b.of(lo),
                    b.of(hi)
                );
                for &v in &vals {
                    assert_eq!(b.of(v) > k, v >= c, "case {case} k {k} v {v} c {c}");
                }
            }
        }
        for x in [-2.5f32, -1e-30, -0.0, 0.0, 1e-40, 3.0, f32::MAX] {
            assert_eq!(from_ordered(ordered(x)).to_bits(), x.to_bits());
        }
        assert!(ordered(-1.0) < ordered(-0.5) && ordered(-0.0) < ordered(0.0));
        assert!(ordered(0.0) < ordered(1e-45) && ordered(1.0) < ordered(1.0 + f32::EPSILON));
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
