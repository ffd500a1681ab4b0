//! The seed's blob detector: SURF's Fast-Hessian (Bay, Ess, Tuytelaars & Van Gool 2008,
//! "Speeded-up robust features", CVIU 110, §3), run on the binarised image after the
//! boundary and small-component removal.
//!
//! ## The detector
//!
//! * **Box filters on an integral image** (u32 prefix sums, equal to imageproc's
//!   `integral_image`; also an 8 × 8 tile occupancy table to skip empty image): the Gaussian second
//!   derivatives at scale σ are approximated by box filters of side `L = 3l` (l the lobe,
//!   odd): `D_yy` three lobes `l × (2l − 1)` weighted +1, −2, +1 (computed as the whole
//!   `3l × (2l − 1)` box minus three times the middle lobe), `D_xx` its transpose, `D_xy`
//!   four `l × l` lobes ±1 around the centre pixel. Each response is divided by the filter
//!   area `L²`, so on a 0/1 image the responses of a shape and of the same shape magnified
//!   (with the filter magnified) are equal: the threshold below does not depend on the
//!   resolution. The filter of side `L` stands for σ = 1.2 L/9 (SURF's 9 × 9 filter is
//!   σ = 1.2).
//! * **Response** `det = D_xx D_yy − (0.9 D_xy)²`; the trace `D_xx + D_yy` is negative at a
//!   bright (foreground) blob and positive at a dark one.
//! * **Scale space**: octave o (0, 1, …) has `scales` layers of lobes
//!   `l = 1 + (l₀ − 1) 2^o (k + 1)`, k = 0, 1, …, sampled every `sample · 2^o` pixels.
//!   With `l₀ = 3` (`L₀ = 9`), 4 scales and sample 1 these are SURF's filter sizes
//!   9, 15, 21, 27 | 15, 27, 39, 51 | 27, 51, 75, 99 | …
//! * **Maxima**: a sample of an inner layer whose response exceeds `threshold` and all 26
//!   neighbours in its 3 × 3 × 3 scale-space neighbourhood (of equal samples, the first in
//!   layer–row–column order: a disk centred on a pixel corner has four). Only samples whose
//!   middle lobes can hold foreground are searched (elsewhere D_xx, D_yy ≥ 0: no
//!   foreground blob); their inner layers are computed up front, every other response when
//!   the search first reads it. A response is settled as "at most the threshold" from
//!   D_yy alone where |D_yy| times the largest possible |D_xx| cannot exceed it (60 % of
//!   them on a 1024² field); the interpolation computes those it reads in full.
//! * **Interpolation** (Brown & Lowe 2002, as SURF): a quadratic fitted to the 3 × 3 × 3
//!   responses by central differences; the offset −H⁻¹∇ gives the sub-sample position and
//!   the sub-layer scale. A maximum whose offset exceeds half a sample is moved to the
//!   neighbouring sample and fitted again (at most [`MAX_MOVES`] times). Unlike SURF, a fit
//!   that does not settle is clamped to one sample and one layer rather than dropped: on a
//!   binary image the response peaks are kinked, the quadratic is a poor model of them, and
//!   the drop rule lost 18 of 120 test disks; the refinement below finds the maximum
//!   within that reach. A singular fit, or one still moving after [`MAX_MOVES`], starts the
//!   refinement from its sample (`unsettled` in the counts).
//! * **Refinement** at pixel resolution with continuous lobes (the integral image of a
//!   piecewise constant image is bilinear in each pixel, so box sums at real corners are
//!   exact): the lobe by a golden-section search of the det maximum within one layer (the
//!   middle of the top where it is flat), then the position by the vertex of the parabola
//!   through the responses one pixel apart, each axis in turn; three rounds. The coarse
//!   octaves sample every 2^o pixels and their quadratic is a poor model of a kinked peak:
//!   without this step the test disks' radii scattered by ±12 % and centres by up to 0.9 px.
//! * **Duplicates**: a blob whose response lies between the scales of two octaves can be
//!   a maximum in both. Of two detections closer than half the smaller radius the weaker is
//!   dropped.
//! * **Radius**: `r = k σ − ½` px with [`RADIUS_PER_SIGMA`] k = 2.5. Derivation: at the
//!   centre of a disk of radius r, D_xx = D_yy and D_xy = 0, so det = D_yy²; D_yy is the
//!   disk's area in the `(2l − 1) × 3l` column minus three times its area in the middle
//!   `(2l − 1) × l` lobe, over 9l². Its magnitude grows while the middle lobe widens over
//!   the disk and falls once the lobe is wider than the disk, so it peaks where the lobe's
//!   width 2l − 1 equals the diameter: l = r + ½ (computed for continuous disks of r = 4–40:
//!   l* − r = 0.48, 0.48, 0.50, 0.60, 0.40, with det = 0.081–0.083, → 1/12 as r grows).
//!   With σ = 0.4 l that is r = 2.5 σ − ½: proportional to the scale but for SURF's
//!   half-pixel (its cross lobe is 2l − 1, not 2l, pixels wide). The peak is a kink (a
//!   steep rise below l = r + ½, a slow fall above), which is why the scale is refined by
//!   a bracketing search rather than only by the quadratic fit, which is biased toward
//!   larger scales on such a peak (by 10–25 % on disks). Measured on pixel disks in
//!   `tests::disks_are_found_once_with_their_centres_and_radii` (docs/mmed.md).
//!
//! Periodic images (`--boundary periodic`) are read as tori: box sums wrap, and so does the
//! sample grid.

pub use ldpm_formats::report::mmed::{
    DEFAULT_THRESHOLD, DISK_RESPONSE, ResolvedSurf, SurfCounts, SurfParams,
};

use imageproc::integral_image::integral_image;
use rayon::prelude::*;
use serde::Serialize;

use crate::MmedError;

/// r = k σ − ½ px: see the module documentation.
pub const RADIUS_PER_SIGMA: f64 = 2.5;

/// The radius of a blob of scale σ: `RADIUS_PER_SIGMA σ − ½` px (the lobe l − ½).
pub fn radius_of_scale(sigma: f64) -> f64 {
    (RADIUS_PER_SIGMA * sigma - 0.5).max(0.0)
}

/// Largest automatic magnification (see [`SurfParams::upsample`]).
pub const MAX_AUTO_UPSAMPLE: usize = 2;

/// Bracket (px) to which the refinement's golden-section searches run.
const REFINE_TOL: f64 = 0.01;
/// Interpolation moves of a maximum before the refinement takes it from where it is.
pub const MAX_MOVES: usize = 3;
/// Relative weight of D_xy in the determinant (Bay et al. 2008, eq. 4).
const W_XY: f64 = 0.9;

/// Resolving a [`SurfParams`] for one image.
pub trait Resolve {
    /// Checks the parameters and resolves the automatic ones for a `width × height` image.
    fn resolve(&self, width: usize, height: usize) -> Result<ResolvedSurf, MmedError>;
}

impl Resolve for SurfParams {
    fn resolve(&self, width: usize, height: usize) -> Result<ResolvedSurf, MmedError> {
        let n0 = width.max(height).max(1);
        let upsample = match self.upsample {
            Some(u) if !(1..=16).contains(&u) || u * n0 > 16384 => {
                return Err(MmedError::BadParameter {
                    name: "surf_upsample",
                    value: u.to_string(),
                    why: "use a magnification 1..=16 with the magnified image at most 16384 px on a side".into(),
                });
            }
            Some(u) => u,
            None => ((512.0 / n0 as f64).round() as usize).clamp(1, MAX_AUTO_UPSAMPLE),
        };
        // the rules below are for the magnified image
        let n = n0 * upsample;
        let bad = |name: &'static str, value: String, why: &str| MmedError::BadParameter {
            name,
            value,
            why: why.into(),
        };
        if !(3..=16).contains(&self.scales) {
            return Err(bad(
                "surf_scales",
                self.scales.to_string(),
                "use 3..=16 layers per octave (default 4)",
            ));
        }
        if !(self.threshold.is_finite() && self.threshold >= 0.0) {
            return Err(bad(
                "surf_threshold",
                self.threshold.to_string(),
                "the response threshold must be a number >= 0",
            ));
        }
        let initial = match self.initial {
            Some(l) => {
                if l < 9 || l % 3 != 0 || (l / 3) % 2 == 0 || l > 3 * n.max(3) {
                    return Err(bad(
                        "surf_initial",
                        l.to_string(),
                        "the first filter side must be 3 × an odd lobe, at least 9 (9, 15, 21, …) and at most 3 × the image side",
                    ));
                }
                l
            }
            None => 3 * (1 + 2 * ((n as f64 / 512.0).round() as usize).max(1)),
        };
        let sample = match self.sample {
            Some(s) => {
                if s == 0 || s > n {
                    return Err(bad(
                        "surf_sample",
                        s.to_string(),
                        "the sampling step must be 1 .. the image side (px)",
                    ));
                }
                s
            }
            None => ((n as f64 / 512.0).round() as usize).max(1),
        };
        let l0 = initial / 3;
        let octaves = match self.octaves {
            Some(o) => {
                if !(1..=12).contains(&o) {
                    return Err(bad("surf_octaves", o.to_string(), "use 1..=12 octaves"));
                }
                o
            }
            None => {
                // the largest inner layer of octave o has lobe 1 + (l0 − 1) 2^o (scales − 2 + 1)
                let mut o = 1;
                while o < 12 {
                    let l = 1 + (l0 - 1) * (1 << (o - 1)) * (self.scales - 1);
                    if radius_of_scale(sigma_of_lobe(l as f64)) >= 0.25 * n as f64 {
                        break;
                    }
                    o += 1;
                }
                o
            }
        };
        Ok(ResolvedSurf {
            octaves,
            scales: self.scales,
            initial,
            sample,
            upsample,
        })
    }
}

/// One detected blob.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SurfBlob {
    /// Centre `[x, y]`, px (pixel centres at i + ½).
    pub center: [f64; 2],
    /// Scale σ, px.
    pub scale: f64,
    /// Radius, px: [`radius_of_scale`] on the (magnified) detection grid, so 2.5 σ − ½ px
    /// without magnification.
    pub radius: f64,
    /// The interpolated det response.
    pub response: f64,
    /// Octave it was found in.
    pub octave: usize,
}

/// The integral image read as an unbounded plane: zero outside (`remove`), or the image
/// repeated (`periodic`).
struct Plane {
    w: i64,
    h: i64,
    /// (w + 1) × (h + 1) prefix sums, row-major: `p[x + (w+1) y]` = Σ over `[0,x) × [0,y)`.
    p: Vec<u32>,
    periodic: bool,
    /// Occupancy of `TILE × TILE` tiles as a summed-area table ((tw + 1) × (th + 1)): lets
    /// the scale-space loop skip filters over empty image in a few cache-resident reads
    /// (after the filters, most of a binarised field is background).
    tiles: Vec<u32>,
    tw: i64,
    th: i64,
}

/// Tile side of [`Plane::tiles`], px.
const TILE: i64 = 8;

impl Plane {
    #[cfg(test)]
    fn new(mask: &[u8], w: usize, h: usize, periodic: bool) -> Self {
        Self::new_in(mask, w, h, periodic, Vec::new())
    }

    /// [`Plane::new`] with the prefix sums in `storage` (its values are not read).
    fn new_in(mask: &[u8], w: usize, h: usize, periodic: bool, storage: Vec<u32>) -> Self {
        // the prefix sums by hand rather than imageproc's `integral_image`: no copy into an
        // ImageBuffer, one pass over rows without index arithmetic (equal values:
        // `tests::prefix_sums_equal_imageproc`)
        let s = w + 1;
        let mut p = storage;
        p.clear();
        p.resize(s * (h + 1), 0);
        for (j, mrow) in mask.chunks_exact(w).enumerate() {
            let (prev, cur) = p[j * s..(j + 2) * s].split_at_mut(s);
            let mut row = 0u32;
            for ((c, &up), &m) in cur[1..].iter_mut().zip(&prev[1..]).zip(mrow) {
                row += m as u32;
                *c = up + row;
            }
        }
        let (tw, th) = ((w as i64 + TILE - 1) / TILE, (h as i64 + TILE - 1) / TILE);
        let s = w as i64 + 1;
        let at = |x: i64, y: i64| p[(x.min(w as i64) + s * y.min(h as i64)) as usize] as i64;
        let occupied: Vec<u8> = (0..tw * th)
            .map(|k| {
                let (x0, y0) = ((k % tw) * TILE, (k / tw) * TILE);
                let (x1, y1) = (x0 + TILE, y0 + TILE);
                (at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0) > 0) as u8
            })
            .collect();
        let tiles = integral_image::<_, u32>(
            &image::GrayImage::from_raw(tw as u32, th as u32, occupied).expect("tile grid"),
        )
        .into_raw();
        Self {
            w: w as i64,
            h: h as i64,
            p,
            periodic,
            tiles,
            tw,
            th,
        }
    }

    /// Whether the pixel box `[x0, x1) × [y0, y1)` may hold foreground (false: it is empty).
    #[inline(always)]
    fn may_hold_foreground(&self, x0: i64, x1: i64, y0: i64, y1: i64) -> bool {
        if self.periodic {
            return true;
        }
        let tx0 = (x0.div_euclid(TILE)).clamp(0, self.tw);
        let tx1 = ((x1 + TILE - 1).div_euclid(TILE)).clamp(0, self.tw);
        let ty0 = (y0.div_euclid(TILE)).clamp(0, self.th);
        let ty1 = ((y1 + TILE - 1).div_euclid(TILE)).clamp(0, self.th);
        let s = self.tw + 1;
        let t = |x: i64, y: i64| self.tiles[(x + s * y) as usize] as i64;
        t(tx1, ty1) - t(tx0, ty1) - t(tx1, ty0) + t(tx0, ty0) > 0
    }

    #[inline(always)]
    fn at(&self, x: i64, y: i64) -> i64 {
        self.p[(x + (self.w + 1) * y) as usize] as i64
    }

    /// Σ over `[0, x) × [0, y)` of the extended image.
    #[inline(always)]
    fn g(&self, x: i64, y: i64) -> i64 {
        if self.periodic {
            let (qx, rx) = (x.div_euclid(self.w), x.rem_euclid(self.w));
            let (qy, ry) = (y.div_euclid(self.h), y.rem_euclid(self.h));
            qx * qy * self.at(self.w, self.h)
                + qx * self.at(self.w, ry)
                + qy * self.at(rx, self.h)
                + self.at(rx, ry)
        } else {
            self.at(x.clamp(0, self.w), y.clamp(0, self.h))
        }
    }

    /// Σ over the pixels `[x0, x1) × [y0, y1)`.
    #[inline]
    fn sum(&self, x0: i64, x1: i64, y0: i64, y1: i64) -> i64 {
        self.g(x1, y1) - self.g(x0, y1) - self.g(x1, y0) + self.g(x0, y0)
    }

    /// Σ over `[x0, x1) × [y0, y1)` of a box inside the image (no clamping, no wrapping).
    #[inline(always)]
    fn sum_inside(&self, x0: i64, x1: i64, y0: i64, y1: i64) -> i64 {
        let s = self.w + 1;
        let (r0, r1) = (y0 * s, y1 * s);
        self.at_index(r1 + x1) - self.at_index(r1 + x0) - self.at_index(r0 + x1)
            + self.at_index(r0 + x0)
    }

    #[inline(always)]
    fn at_index(&self, k: i64) -> i64 {
        self.p[k as usize] as i64
    }

    /// (det, trace) of the box-filter Hessian with lobe `l` (odd) at pixel `(cx, cy)`.
    #[inline]
    fn hessian(&self, cx: i64, cy: i64, l: i64) -> (f64, f64) {
        // (where the filter can reach no foreground the octave computes no response at all:
        // `Octave::build` keeps to the candidates and their neighbours)
        if self.filter_inside(cx, cy, l) {
            let sum = |a, b, c, d| self.sum_inside(a, b, c, d);
            response(l, dyy_sum(&sum, cx, cy, l), dxx_dxy_sums(&sum, cx, cy, l))
        } else {
            let sum = |a, b, c, d| self.sum(a, b, c, d);
            response(l, dyy_sum(&sum, cx, cy, l), dxx_dxy_sums(&sum, cx, cy, l))
        }
    }

    /// `hessian(cx, cy, l).0 as f32` where that can exceed `threshold`, else [`BELOW`]:
    /// det ≤ D_xx D_yy ≤ |D_xx|max |D_yy|, with |D_xx| at most two full side lobes,
    /// 2l(2l − 1)/9l², so a small |D_yy| (two box sums) settles most samples without the
    /// other six. The margin keeps the bound above the f32-rounded det.
    #[inline]
    fn det_unless_below(&self, cx: i64, cy: i64, l: i64, threshold: f64) -> f32 {
        let area = (9 * l * l) as f64;
        let settles = |dyy: i64| {
            ((2 * l * (2 * l - 1) * dyy.abs()) as f64) < threshold * area * area * (1.0 - 1e-6)
        };
        if self.filter_inside(cx, cy, l) {
            let sum = |a, b, c, d| self.sum_inside(a, b, c, d);
            let dyy = dyy_sum(&sum, cx, cy, l);
            if settles(dyy) {
                return BELOW;
            }
            response(l, dyy, dxx_dxy_sums(&sum, cx, cy, l)).0 as f32
        } else {
            let sum = |a, b, c, d| self.sum(a, b, c, d);
            let dyy = dyy_sum(&sum, cx, cy, l);
            if settles(dyy) {
                return BELOW;
            }
            response(l, dyy, dxx_dxy_sums(&sum, cx, cy, l)).0 as f32
        }
    }

    /// Whether the filter of lobe `l` at `(cx, cy)` lies inside the image.
    #[inline(always)]
    fn filter_inside(&self, cx: i64, cy: i64, l: i64) -> bool {
        let half = (3 * l - 1) / 2; // filter side 3l, centred on the pixel
        cx - half >= 0 && cy - half >= 0 && cx + half < self.w && cy + half < self.h
    }
}

/// A response known to be at most the threshold but not computed (see
/// [`Plane::det_unless_below`]): never a maximum, never above a neighbour that is one.
const BELOW: f32 = f32::NEG_INFINITY;

/// 9l² D_yy: the `(2l − 1) × 3l` column minus three times its middle lobe.
#[inline(always)]
fn dyy_sum(sum: &impl Fn(i64, i64, i64, i64) -> i64, cx: i64, cy: i64, l: i64) -> i64 {
    let half = (3 * l - 1) / 2;
    let m = (l - 1) / 2; // middle lobe half-size
    let b = l - 1; // half of the 2l − 1 cross extent
    sum(cx - b, cx + b + 1, cy - half, cy + half + 1)
        - 3 * sum(cx - b, cx + b + 1, cy - m, cy + m + 1)
}

/// 9l² (D_xx, D_xy): D_yy's transpose, and four `l × l` lobes ±1 around the centre pixel.
#[inline(always)]
fn dxx_dxy_sums(sum: &impl Fn(i64, i64, i64, i64) -> i64, cx: i64, cy: i64, l: i64) -> (i64, i64) {
    let half = (3 * l - 1) / 2;
    let m = (l - 1) / 2;
    let b = l - 1;
    let dxx = sum(cx - half, cx + half + 1, cy - b, cy + b + 1)
        - 3 * sum(cx - m, cx + m + 1, cy - b, cy + b + 1);
    let dxy = sum(cx + 1, cx + l + 1, cy + 1, cy + l + 1) + sum(cx - l, cx, cy - l, cy)
        - sum(cx + 1, cx + l + 1, cy - l, cy)
        - sum(cx - l, cx, cy + 1, cy + l + 1);
    (dxx, dxy)
}

/// (det, trace) from the box sums of lobe `l`, each divided by the filter area.
#[inline(always)]
fn response(l: i64, dyy: i64, (dxx, dxy): (i64, i64)) -> (f64, f64) {
    let inv = 1.0 / (9 * l * l) as f64;
    let (dxx, dyy, dxy) = (dxx as f64 * inv, dyy as f64 * inv, dxy as f64 * inv);
    (dxx * dyy - W_XY * W_XY * dxy * dxy, dxx + dyy)
}

impl Plane {
    /// Σ over `[0, x) × [0, y)` at real coordinates: the integral image of a piecewise
    /// constant image is bilinear inside each pixel, so this is exact.
    #[inline]
    fn gf(&self, x: f64, y: f64) -> f64 {
        bilinear(x, y, |xi, yi| {
            [
                self.g(xi, yi),
                self.g(xi + 1, yi),
                self.g(xi, yi + 1),
                self.g(xi + 1, yi + 1),
            ]
        })
    }

    /// [`Plane::gf`] where `[x, x + 1] × [y, y + 1]` lies inside the image (no clamps).
    #[inline(always)]
    fn gf_inside(&self, x: f64, y: f64) -> f64 {
        let s = self.w as usize + 1;
        bilinear(x, y, |xi, yi| {
            let k = (xi + (self.w + 1) * yi) as usize;
            [self.p[k], self.p[k + 1], self.p[k + s], self.p[k + s + 1]].map(i64::from)
        })
    }

    /// (det, trace) of the same filters at a real centre `(x, y)` (pixel centres at
    /// i + ½) and a real lobe `l`; equal to [`Plane::hessian`] at pixel centres and odd `l`.
    fn hessian_f(&self, x: f64, y: f64, l: f64) -> (f64, f64) {
        // every corner is within 1.5 l of the centre
        let r = 1.5 * l;
        let inside = !self.periodic
            && x - r >= 0.0
            && y - r >= 0.0
            && x + r + 1.0 < self.w as f64
            && y + r + 1.0 < self.h as f64;
        if inside {
            Self::hessian_f_with(|x, y| self.gf_inside(x, y), x, y, l)
        } else {
            Self::hessian_f_with(|x, y| self.gf(x, y), x, y, l)
        }
    }

    #[inline(always)]
    fn hessian_f_with(gf: impl Fn(f64, f64) -> f64, x: f64, y: f64, l: f64) -> (f64, f64) {
        let sumf =
            |x0: f64, x1: f64, y0: f64, y1: f64| gf(x1, y1) - gf(x0, y1) - gf(x1, y0) + gf(x0, y0);
        let (b, half, m) = (l - 0.5, 1.5 * l, 0.5 * l);
        let dyy = sumf(x - b, x + b, y - half, y + half) - 3.0 * sumf(x - b, x + b, y - m, y + m);
        let dxx = sumf(x - half, x + half, y - b, y + b) - 3.0 * sumf(x - m, x + m, y - b, y + b);
        let (p, q) = (0.5, 0.5 + l);
        let dxy = sumf(x + p, x + q, y + p, y + q) + sumf(x - q, x - p, y - q, y - p)
            - sumf(x + p, x + q, y - q, y - p)
            - sumf(x - q, x - p, y + p, y + q);
        let inv = 1.0 / (9.0 * l * l);
        let (dxx, dyy, dxy) = (dxx * inv, dyy * inv, dxy * inv);
        (dxx * dyy - W_XY * W_XY * dxy * dxy, dxx + dyy)
    }
}

/// The bilinear blend at `(x, y)` of the integral image's four corners around it
/// (`corners(xi, yi)` reads `[g(xi, yi), g(xi+1, yi), g(xi, yi+1), g(xi+1, yi+1)]`).
#[inline(always)]
fn bilinear(x: f64, y: f64, corners: impl Fn(i64, i64) -> [i64; 4]) -> f64 {
    let (xi, yi) = (floor(x), floor(y));
    let (fx, fy) = (x - xi as f64, y - yi as f64);
    let [g00, g10, g01, g11] = corners(xi, yi).map(|g| g as f64);
    (1.0 - fy) * ((1.0 - fx) * g00 + fx * g10) + fy * ((1.0 - fx) * g01 + fx * g11)
}

/// `x.floor()` as an integer. Without SSE4.1 (the baseline x86-64 target) `f64::floor` is
/// a call into libm, and the refinement takes four per box corner: this is the same value
/// for every finite `x` within ±2^53.
#[inline(always)]
fn floor(x: f64) -> i64 {
    let t = x as i64; // rounds toward zero
    t - ((t as f64) > x) as i64
}

/// Golden-section search for the maximum of `f` on `[a, b]` to a bracket of `tol`.
fn golden_max(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    const R: f64 = 0.618_033_988_749_895;
    let mut c = b - R * (b - a);
    let mut d = a + R * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > tol {
        if fc >= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - R * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + R * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// The maximum of a unimodal `f` on `[a, b]`, the middle of its top when that is flat (a
/// binary image's response can be constant over a fraction of a pixel).
fn peak_of(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let t = golden_max(f, a, b, REFINE_TOL);
    let top = f(t);
    let level = top - 1e-6 * top.abs();
    // the last point at or above `level` going from t toward `end`, by bisection
    let edge = |end: f64| {
        let (mut inside, mut outside) = (t, end);
        if f(end) >= level {
            return end;
        }
        while (outside - inside).abs() > REFINE_TOL {
            let m = 0.5 * (inside + outside);
            if f(m) >= level {
                inside = m;
            } else {
                outside = m;
            }
        }
        inside
    };
    0.5 * (edge(a) + edge(b))
}

/// The det maximum near `p` at lobe `l`, one axis at a time: the vertex of the parabola
/// through the responses one pixel apart (moved while it lies beyond half a pixel), which
/// averages the sub-pixel steps a binary image puts in the response; where the three are
/// not concave, the middle of the top found by [`peak_of`] within `reach`.
fn fit_position(plane: &Plane, p: [f64; 2], l: f64, reach: f64) -> [f64; 2] {
    let mut c = p;
    for axis in 0..2 {
        let at = |c: [f64; 2], d: f64| {
            let mut q = c;
            q[axis] += d;
            plane.hessian_f(q[0], q[1], l).0
        };
        let start = c[axis];
        let mut done = false;
        for _ in 0..=MAX_MOVES {
            let (m, z, pl) = (at(c, -1.0), at(c, 0.0), at(c, 1.0));
            let curv = m + pl - 2.0 * z;
            if curv >= 0.0 {
                break;
            }
            let off = 0.5 * (m - pl) / curv;
            if off.abs() <= 0.5 {
                c[axis] += off;
                done = true;
                break;
            }
            c[axis] += off.signum();
            if (c[axis] - start).abs() > reach + 1.0 {
                break;
            }
        }
        if !done {
            // the search sets this axis itself: where the parabola left it does not matter
            c[axis] = peak_of(
                &|v| {
                    let mut q = c;
                    q[axis] = v;
                    plane.hessian_f(q[0], q[1], l).0
                },
                start - reach,
                start + reach,
            );
        }
    }
    c
}

/// σ of the filter with lobe `l` (side 3l): 1.2 · 3l / 9.
#[inline]
fn sigma_of_lobe(l: f64) -> f64 {
    0.4 * l
}

/// One octave's responses on its sample grid, stored for the samples the search reads only.
struct Octave {
    step: i64,
    gw: usize,
    gh: usize,
    /// Lobe of each layer.
    lobes: Vec<i64>,
    /// Samples where a foreground blob can be (see [`Octave::build`]), row-major grid indices.
    cands: Vec<usize>,
    /// Per grid sample, its slot in `det` ([`NO_SLOT`]: none read yet). Slot `i < cands.len()`
    /// is `cands[i]`; the neighbours the search reads get theirs as it reads them.
    slot: Vec<u32>,
    /// `det[slot·layers + layer]` (f32: half the memory traffic; the maxima and the
    /// interpolation only compare and difference neighbours). A dense grid of the first
    /// octave would be 16 bytes per sample of which a few per cent are read: its fresh pages
    /// cost more than the responses.
    det: Vec<f32>,
    /// The candidate flags' buffer, kept for the next octave.
    spare: Vec<bool>,
}

/// [`Octave::slot`] of a sample with no responses stored.
const NO_SLOT: u32 = u32::MAX;

/// The allocations a thread keeps from one detection to the next (the slices of a sweep, the
/// repetitions of a benchmark): first-touch page faults cost more than the work on a sparse
/// mask (2.6 µs a page on the VM of docs/BENCHMARK-RECORDS.md, "SURF end to end"; the
/// integral image alone is 4 MB at 1024²). Only the allocations are kept: every value is
/// computed afresh.
#[derive(Default)]
struct Workspace {
    prefix: Vec<u32>,
    octave: Buffers,
}

thread_local! {
    static WORKSPACE: std::cell::RefCell<Workspace> = std::cell::RefCell::new(Workspace::default());
}

/// The octave buffers reused from octave to octave (fresh pages cost more than the
/// responses on a sparse mask).
#[derive(Default)]
struct Buffers {
    slot: Vec<u32>,
    det: Vec<f32>,
    candidate: Vec<bool>,
}

impl Octave {
    /// The octave's responses at its candidates.
    fn build(plane: &Plane, o: usize, r: &ResolvedSurf, threshold: f64, buffers: Buffers) -> Self {
        let step = (r.sample << o) as i64;
        let gw = (plane.w as usize).div_ceil(step as usize);
        let gh = (plane.h as usize).div_ceil(step as usize);
        let l0 = (r.initial / 3) as i64;
        let lobes: Vec<i64> = (0..r.scales)
            .map(|k| 1 + (l0 - 1) * (1 << o) * (k as i64 + 1))
            .collect();
        // Candidates: samples whose middle lobes can hold foreground. Where the square
        // |x − c|, |y − c| ≤ l − 1 (which holds both middle lobes) is empty, D_xx and D_yy
        // are ≥ 0, so the trace is not negative and no foreground blob can be there; the
        // largest inner lobe's square holds every smaller one's. Responses are computed at
        // the candidates and their 8 neighbours only (the 3 × 3 × 3 test reads those),
        // which on a filtered binary field is a few per cent of the image.
        let lc = lobes[r.scales - 2];
        // a tile can hold candidates only if its square grown by lc − 1 holds foreground
        let tile_may: Vec<bool> = (0..plane.th * plane.tw)
            .map(|k| {
                let (tx, ty) = (k % plane.tw, k / plane.tw);
                plane.may_hold_foreground(
                    tx * TILE - (lc - 1),
                    (tx + 1) * TILE + lc,
                    ty * TILE - (lc - 1),
                    (ty + 1) * TILE + lc,
                )
            })
            .collect();
        let Buffers {
            mut slot,
            mut det,
            mut candidate,
        } = buffers;
        candidate.clear();
        candidate.resize(gw * gh, false);
        candidate
            .par_chunks_mut(gw)
            .enumerate()
            .for_each(|(gy, row)| {
                let cy = gy as i64 * step;
                let trow = &tile_may[((cy / TILE) * plane.tw) as usize..][..plane.tw as usize];
                for (gx, c) in row.iter_mut().enumerate() {
                    let cx = gx as i64 * step;
                    if trow[(cx / TILE) as usize] {
                        *c = plane.sum(cx - (lc - 1), cx + lc, cy - (lc - 1), cy + lc) > 0;
                    }
                }
            });
        let cands: Vec<usize> = (0..gw * gh).filter(|&k| candidate[k]).collect();
        slot.clear();
        slot.resize(gw * gh, NO_SLOT);
        for (i, &k) in cands.iter().enumerate() {
            slot[k] = i as u32;
        }
        // The inner layers at the candidates, in parallel; every other response is computed
        // when the search first reads it (`Octave::ensure`): most candidates are below the
        // threshold and never need their neighbours.
        let nl = lobes.len();
        det.clear();
        det.resize(cands.len() * nl, f32::NAN);
        det.par_chunks_mut(nl).zip(&cands).for_each(|(v, &k)| {
            let (cx, cy) = ((k % gw) as i64 * step, (k / gw) as i64 * step);
            for (d, &l) in v.iter_mut().zip(&lobes).take(nl - 1).skip(1) {
                *d = plane.det_unless_below(cx, cy, l, threshold);
            }
        });
        Self {
            step,
            gw,
            gh,
            lobes,
            cands,
            slot,
            det,
            spare: candidate,
        }
    }

    /// The buffers for the next octave.
    fn into_buffers(self) -> Buffers {
        Buffers {
            slot: self.slot,
            det: self.det,
            candidate: self.spare,
        }
    }

    /// Grid index of `(gx, gy)`; off-grid samples wrap (periodic) or are `None`.
    #[inline]
    fn sample(&self, gx: i64, gy: i64, periodic: bool) -> Option<usize> {
        let (gw, gh) = (self.gw as i64, self.gh as i64);
        let (x, y) = if periodic {
            (gx.rem_euclid(gw), gy.rem_euclid(gh))
        } else if (0..gw).contains(&gx) && (0..gh).contains(&gy) {
            (gx, gy)
        } else {
            return None;
        };
        Some((x + gw * y) as usize)
    }

    /// Response at grid `(gx, gy)` of `layer` (computed by [`Octave::ensure`] first; with
    /// a threshold there, possibly [`BELOW`]).
    #[inline]
    fn get(&self, layer: usize, gx: i64, gy: i64, periodic: bool) -> Option<f64> {
        self.sample(gx, gy, periodic).map(|k| {
            let s = self.slot[k];
            debug_assert!(s != NO_SLOT, "read before `ensure`");
            self.det[s as usize * self.lobes.len() + layer] as f64
        })
    }

    /// Computes the responses of the 3 × 3 × 3 block around `(layer, gx, gy)` not yet known:
    /// with `Some(threshold)` those at most the threshold may stay [`BELOW`] (enough for the
    /// maxima test), with `None` every one exactly (the interpolation reads them).
    fn ensure(&mut self, plane: &Plane, layer: usize, gx: i64, gy: i64, bound: Option<f64>) {
        let nl = self.lobes.len();
        for dy in -1..=1 {
            for dx in -1..=1 {
                let Some(k) = self.sample(gx + dx, gy + dy, plane.periodic) else {
                    continue;
                };
                if self.slot[k] == NO_SLOT {
                    self.slot[k] = (self.det.len() / nl) as u32;
                    self.det.resize(self.det.len() + nl, f32::NAN);
                }
                let base = self.slot[k] as usize * nl;
                let (x, y) = (
                    (k % self.gw) as i64 * self.step,
                    (k / self.gw) as i64 * self.step,
                );
                for ds in -1..=1i64 {
                    let l = (layer as i64 + ds) as usize;
                    let d = &mut self.det[base + l];
                    if d.is_nan() || (bound.is_none() && *d == BELOW) {
                        *d = match bound {
                            Some(t) => plane.det_unless_below(x, y, self.lobes[l], t),
                            None => plane.hessian(x, y, self.lobes[l]).0 as f32,
                        };
                    }
                }
            }
        }
    }
}

/// Quadratic-fit offset of a maximum from the 3 × 3 (× 3) samples around it: returns
/// (offset, interpolated value); `f(dx, dy, ds)` reads the neighbours.
fn fit3(f: &dyn Fn(i64, i64, i64) -> f64, with_scale: bool) -> Option<([f64; 3], f64)> {
    let c = f(0, 0, 0);
    let d = |a: [i64; 3]| f(a[0], a[1], a[2]);
    let dims = if with_scale { 3 } else { 2 };
    let unit = |k: usize| {
        let mut a = [0i64; 3];
        a[k] = 1;
        a
    };
    let mut g = [0.0; 3];
    let mut hm = [[0.0; 3]; 3];
    for k in 0..dims {
        let (p, mut m) = (unit(k), unit(k));
        m[k] = -1;
        g[k] = 0.5 * (d(p) - d(m));
        hm[k][k] = d(p) + d(m) - 2.0 * c;
        for j in 0..k {
            let mut pp = unit(k);
            pp[j] = 1;
            let mut pm = unit(k);
            pm[j] = -1;
            let mut mp = [0i64; 3];
            mp[k] = -1;
            mp[j] = 1;
            let mut mm = [0i64; 3];
            mm[k] = -1;
            mm[j] = -1;
            let v = 0.25 * (d(pp) - d(pm) - d(mp) + d(mm));
            hm[k][j] = v;
            hm[j][k] = v;
        }
    }
    let off = if with_scale {
        let h = nalgebra::Matrix3::from_fn(|i, j| hm[i][j]);
        let x = h.lu().solve(&nalgebra::Vector3::new(-g[0], -g[1], -g[2]))?;
        [x[0], x[1], x[2]]
    } else {
        let h = nalgebra::Matrix2::new(hm[0][0], hm[0][1], hm[1][0], hm[1][1]);
        let x = h.lu().solve(&nalgebra::Vector2::new(-g[0], -g[1]))?;
        [x[0], x[1], 0.0]
    };
    if !off.iter().all(|v| v.is_finite()) {
        return None;
    }
    let value = c + 0.5 * (g[0] * off[0] + g[1] * off[1] + g[2] * off[2]);
    Some((off, value))
}

/// Detects the foreground blobs of a 0/1 `mask` (`width × height`, x fastest).
pub fn detect(
    mask: &[u8],
    width: usize,
    height: usize,
    periodic: bool,
    p: &SurfParams,
) -> Result<(Vec<SurfBlob>, SurfCounts, ResolvedSurf), MmedError> {
    let r = p.resolve(width, height)?;
    let u = r.upsample;
    let Workspace {
        prefix,
        octave: mut buffers,
    } = WORKSPACE.with(|w| std::mem::take(&mut *w.borrow_mut()));
    let plane = if u == 1 {
        Plane::new_in(mask, width, height, periodic, prefix)
    } else {
        let (wu, hu) = (width * u, height * u);
        let big: Vec<u8> = (0..wu * hu)
            .map(|k| mask[(k % wu) / u + width * ((k / wu) / u)])
            .collect();
        Plane::new_in(&big, wu, hu, periodic, prefix)
    };
    let uf = u as f64;
    let mut counts = SurfCounts::default();
    let mut found: Vec<SurfBlob> = Vec::new();
    for o in 0..r.octaves {
        let mut oct = Octave::build(&plane, o, &r, p.threshold, std::mem::take(&mut buffers));
        // maxima of the inner layers (rows in parallel, collected in grid order)
        let cands = std::mem::take(&mut oct.cands);
        let mut maxima: Vec<(usize, i64, i64)> = Vec::new();
        for layer in 1..r.scales - 1 {
            'sample: for (i, &k) in cands.iter().enumerate() {
                let v = oct.det[i * oct.lobes.len() + layer] as f64;
                if v <= p.threshold {
                    continue;
                }
                let (gx, gy) = ((k % oct.gw) as i64, (k / oct.gw) as i64);
                oct.ensure(&plane, layer, gx, gy, Some(p.threshold));
                for ds in -1..=1i64 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            if (ds, dy, dx) == (0, 0, 0) {
                                continue;
                            }
                            let n =
                                oct.get((layer as i64 + ds) as usize, gx + dx, gy + dy, periodic);
                            // ties (a blob centred between samples) go to the first sample
                            // in scale-row-column order
                            let before = (ds, dy, dx) < (0, 0, 0);
                            if n.is_some_and(|n| n > v || (before && n == v)) {
                                continue 'sample;
                            }
                        }
                    }
                }
                maxima.push((layer, gx, gy));
            }
        }
        counts.maxima += maxima.len();
        // interpolation on the octave's samples (serial: it completes the responses it reads)
        let mut seeds: Vec<(f64, f64, f64, f64)> = Vec::with_capacity(maxima.len());
        for (layer0, gx0, gy0) in maxima {
            let (layer, mut gx, mut gy) = (layer0, gx0, gy0);
            let mut settled = None;
            for _ in 0..=MAX_MOVES {
                oct.ensure(&plane, layer, gx, gy, None);
                let read = |dx: i64, dy: i64, ds: i64| {
                    oct.get((layer as i64 + ds) as usize, gx + dx, gy + dy, periodic)
                        .unwrap_or(0.0)
                };
                let Some((off, _)) = fit3(&read, true) else {
                    break;
                };
                let mv = |o: f64| {
                    if o > 0.5 {
                        1
                    } else if o < -0.5 {
                        -1
                    } else {
                        0
                    }
                };
                let (mx, my) = (mv(off[0]), mv(off[1]));
                let inside = |gx: i64, gy: i64| {
                    periodic
                        || ((1..oct.gw as i64 - 1).contains(&gx)
                            && (1..oct.gh as i64 - 1).contains(&gy))
                };
                if (mx == 0 && my == 0) || !inside(gx + mx, gy + my) {
                    settled = Some(off.map(|o| o.clamp(-1.0, 1.0)));
                    break;
                }
                gx += mx;
                gy += my;
            }
            let off = settled.unwrap_or_else(|| {
                counts.unsettled += 1;
                [0.0; 3]
            });
            // the sub-layer lobe: layers are (l0 − 1) 2^o lobes apart
            let dl = (oct.lobes[1] - oct.lobes[0]) as f64;
            let lobe = oct.lobes[layer] as f64 + off[2] * dl;
            let x = (gx as f64 + off[0]) * oct.step as f64;
            let y = (gy as f64 + off[1]) * oct.step as f64;
            seeds.push((x, y, lobe, dl));
        }
        // refinement at pixel resolution with continuous lobes (in parallel, in order): the
        // scale by a bracketing search (the peak in scale is a kink), the position by the
        // parabola through samples one pixel apart; three rounds
        let step = oct.step as f64;
        let refined: Vec<(f64, f64, f64, f64, f64)> = seeds
            .par_iter()
            .map(|&(x, y, lobe, dl)| {
                let (mut px, mut py) = (x + 0.5, y + 0.5);
                let mut pl = lobe;
                let mut reach = [step, dl];
                for _ in 0..3 {
                    pl = peak_of(
                        &|v| plane.hessian_f(px, py, v).0,
                        (pl - reach[1]).max(1.0),
                        pl + reach[1],
                    );
                    [px, py] = fit_position(&plane, [px, py], pl, reach[0]);
                    reach = [reach[0].min(1.0), reach[1].min(1.0)];
                }
                let (response, trace) = plane.hessian_f(px, py, pl);
                (px - 0.5, py - 0.5, pl, response, trace)
            })
            .collect();
        for (x, y, lobe, response, trace) in refined {
            if trace >= 0.0 {
                counts.background += 1;
                continue;
            }
            let wrap = |v: f64, n: i64| {
                if periodic {
                    (v + 0.5).rem_euclid(n as f64)
                } else {
                    v + 0.5
                }
            };
            found.push(SurfBlob {
                center: [wrap(x, plane.w) / uf, wrap(y, plane.h) / uf],
                scale: sigma_of_lobe(lobe) / uf,
                radius: radius_of_scale(sigma_of_lobe(lobe)) / uf,
                response,
                octave: o,
            });
        }
        buffers = oct.into_buffers();
    }
    WORKSPACE.with(|w| {
        *w.borrow_mut() = Workspace {
            prefix: plane.p,
            octave: buffers,
        }
    });
    // duplicates across octaves: strongest first, deterministic ties
    let mut order: Vec<usize> = (0..found.len()).collect();
    order.sort_by(|&a, &b| {
        found[b]
            .response
            .total_cmp(&found[a].response)
            .then(found[a].center[0].total_cmp(&found[b].center[0]))
            .then(found[a].center[1].total_cmp(&found[b].center[1]))
    });
    let (pw, ph) = (width as f64, height as f64);
    let mut kept: Vec<SurfBlob> = Vec::with_capacity(found.len());
    for i in order {
        let b = found[i];
        let dup = kept.iter().any(|k| {
            let mut dx = (k.center[0] - b.center[0]).abs();
            let mut dy = (k.center[1] - b.center[1]).abs();
            if periodic {
                dx = dx.min(pw - dx);
                dy = dy.min(ph - dy);
            }
            (dx * dx + dy * dy).sqrt() < 0.5 * k.radius.min(b.radius)
        });
        if dup {
            counts.duplicates += 1;
        } else {
            kept.push(b);
        }
    }
    // report order: by position (row, then column), independent of the octave loop
    kept.sort_by(|a, b| {
        a.center[1]
            .total_cmp(&b.center[1])
            .then(a.center[0].total_cmp(&b.center[0]))
    });
    counts.kept = kept.len();
    Ok((kept, counts, r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefix_sums_equal_imageproc() {
        let (w, h) = (37, 23);
        let m: Vec<u8> = (0..w * h).map(|k| ((k * 31 + 7) % 3 == 0) as u8).collect();
        let img = image::GrayImage::from_raw(w as u32, h as u32, m.clone()).unwrap();
        let want = integral_image::<_, u32>(&img).into_raw();
        assert_eq!(Plane::new(&m, w, h, false).p, want);
    }

    #[test]
    fn periodic_box_sums_wrap() {
        let (w, h) = (7, 5);
        let m: Vec<u8> = (0..w * h).map(|k| ((k * 7 + 3) % 5 == 0) as u8).collect();
        let pl = Plane::new(&m, w, h, true);
        let brute = |x0: i64, x1: i64, y0: i64, y1: i64| {
            let mut s = 0i64;
            for y in y0..y1 {
                for x in x0..x1 {
                    s += m[(x.rem_euclid(w as i64) + w as i64 * y.rem_euclid(h as i64)) as usize]
                        as i64;
                }
            }
            s
        };
        for (x0, x1, y0, y1) in [
            (-3, 4, -2, 9),
            (0, 7, 0, 5),
            (5, 20, -11, -1),
            (-15, -14, 2, 3),
        ] {
            assert_eq!(pl.sum(x0, x1, y0, y1), brute(x0, x1, y0, y1));
        }
        let pz = Plane::new(&m, w, h, false);
        let clipped = |x0: i64, x1: i64, y0: i64, y1: i64| {
            let mut s = 0i64;
            for y in y0.max(0)..y1.min(h as i64) {
                for x in x0.max(0)..x1.min(w as i64) {
                    s += m[(x + w as i64 * y) as usize] as i64;
                }
            }
            s
        };
        assert_eq!(pz.sum(-3, 4, -2, 9), clipped(-3, 4, -2, 9));
    }

    /// The shortcuts of the scale-space loop and of the refinement give the values of the
    /// full computations they replace.
    #[test]
    fn bounded_and_inside_responses_equal_the_full_ones() {
        let (w, h) = (61, 47);
        // blobs and specks: a mask with regions of every response size
        let m: Vec<u8> = (0..w * h)
            .map(|k| {
                let (x, y) = ((k % w) as f64, (k / w) as f64);
                let blob = ((x - 20.0).powi(2) + (y - 22.0).powi(2)) < 81.0
                    || ((x - 45.0).powi(2) + (y - 15.0).powi(2)) < 30.0;
                (blob || (k * 2654435761) % 97 < 9) as u8
            })
            .collect();
        let pl = Plane::new(&m, w, h, false);
        let (mut below, mut computed) = (0, 0);
        for t in [0.0, 1.0 / 60.0, 0.05] {
            for l in [1i64, 3, 5, 7, 9, 13] {
                for cy in -3..h as i64 + 3 {
                    for cx in -3..w as i64 + 3 {
                        let full = pl.hessian(cx, cy, l).0 as f32;
                        let got = pl.det_unless_below(cx, cy, l, t);
                        if got == BELOW {
                            assert!(full as f64 <= t, "l {l} t {t} at {cx},{cy}: {full}");
                            below += 1;
                        } else {
                            assert_eq!(got.to_bits(), full.to_bits(), "l {l} at {cx},{cy}");
                            computed += 1;
                        }
                    }
                }
            }
        }
        assert!(below > 1000 && computed > 1000, "{below} {computed}");
        for (x, y, l) in [(20.3, 22.7, 4.2), (30.5, 23.5, 9.0), (14.01, 9.99, 3.3)] {
            let full = Plane::hessian_f_with(|x, y| pl.gf(x, y), x, y, l);
            assert_eq!(pl.hessian_f(x, y, l), full);
        }
        // the inside path (no clamps) against the clamped one, bit for bit, over a sweep of
        // centres and lobes
        let mut inside = 0;
        for i in 0..400 {
            let (x, y) = (8.0 + 0.137 * i as f64, 6.0 + 0.0913 * i as f64);
            for l in [1.0, 2.5, 3.3, 4.0, 5.75] {
                let full = Plane::hessian_f_with(|x, y| pl.gf(x, y), x, y, l);
                assert_eq!(pl.hessian_f(x, y, l), full, "({x}, {y}) lobe {l}");
                let r = 1.5 * l;
                if x - r >= 0.0 && y - r >= 0.0 && x + r + 1.0 < w as f64 && y + r + 1.0 < h as f64
                {
                    inside += 1;
                }
            }
        }
        assert!(inside > 1000, "only {inside} inside");
        for x in [-2.5, -2.0, -0.3, 0.0, 0.7, 3.0, 1e15 + 0.5, -1e15 - 0.5] {
            assert_eq!(floor(x) as f64, x.floor(), "{x}");
        }
    }

    #[test]
    fn constant_images_give_no_response() {
        for v in [0u8, 1] {
            let m = vec![v; 64 * 48];
            for periodic in [false, true] {
                let (b, c, _) = detect(&m, 64, 48, periodic, &SurfParams::default()).unwrap();
                if v == 0 || periodic {
                    assert!(
                        b.is_empty() && c.maxima == 0,
                        "v {v} periodic {periodic}: {c:?}"
                    );
                }
            }
        }
    }

    /// The kept workspace changes nothing: a detection after others of other sizes and
    /// boundaries on the same thread equals the same detection on a fresh thread.
    #[test]
    fn detections_after_others_on_one_thread_equal_fresh_ones() {
        fn image(w: usize, h: usize, seed: usize) -> Vec<u8> {
            (0..w * h)
                .map(|k| {
                    let (x, y) = ((k % w) as f64, (k / w) as f64);
                    let c = [(0.3, 0.4, 7.0), (0.7, 0.6, 11.0), (0.5, 0.2, 4.5)];
                    let blob = c.iter().any(|&(cx, cy, r)| {
                        (x - cx * w as f64).powi(2) + (y - cy * h as f64).powi(2) < r * r
                    });
                    (blob || (k * 2654435761 + seed * 97) % 101 < 3) as u8
                })
                .collect()
        }
        fn run(
            &(w, h, seed, periodic): &(usize, usize, usize, bool),
        ) -> (Vec<SurfBlob>, SurfCounts) {
            let (b, c, _) =
                detect(&image(w, h, seed), w, h, periodic, &SurfParams::default()).unwrap();
            (b, c)
        }
        let cases = [
            (96, 80, 1, false),
            (160, 120, 2, true),
            (64, 64, 3, false),
            (96, 80, 1, true),
        ];
        let on_one_thread: Vec<_> = cases.iter().chain(cases.iter()).map(run).collect();
        for (i, case) in cases.iter().enumerate() {
            let case = *case;
            let fresh = std::thread::spawn(move || run(&case)).join().unwrap();
            assert!(!fresh.0.is_empty(), "case {i}: no blobs");
            assert_eq!(on_one_thread[i], fresh, "case {i}, first pass");
            assert_eq!(
                on_one_thread[i + cases.len()],
                fresh,
                "case {i}, second pass"
            );
        }
    }
}
