//! The MMED measurement: threshold → label → filter → fit → nearest neighbours → statistics.

use std::time::Instant;

use serde::Serialize;

use crate::MmedError;
use crate::fit::{Blob, Circle, FitMethod};
use crate::input::Slice;
use crate::label::{Connectivity, Labels, label_components, label_components_periodic};
use crate::nn::{Neighbour, nearest_neighbours, nearest_neighbours_periodic};
use crate::surf::{ResolvedSurf, SurfCounts, SurfParams};
use crate::threshold::{Phase, Threshold, binarize};

/// The automatic `min_area` of a `width × height` image, pixels: the area of a square of
/// 1/128 of the side, `max(1, round(width · height / 128²))` (16 px at 512², 4 px at 256²,
/// 64 px at 1024²).
///
/// Why: (1) it removes the pixel-level specks that binarising a rough field leaves (a blob
/// of a few pixels has no meaningful centre, and specks next to a large blob's rim add
/// spurious short distances); (2) it scales with the image, so the same field sampled at
/// two resolutions loses the same *relative* structure. The level sets of rough fields
/// (power spectra flatter than k^-4 in 2D) are fractal: a fixed pixel threshold keeps ever
/// smaller blobs as n grows and the RAL falls roughly as 1/n (measured: power a = 3,
/// 9 px fixed: RAL 0.137 at n = 256, 0.061 at n = 512), whereas the relative threshold
/// gives 0.072 and 0.073.
pub fn auto_min_area(width: usize, height: usize) -> usize {
    (((width * height) as f64 / 16384.0).round() as usize).max(1)
}

/// How the image boundary is treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// The seed's method (default): blobs that touch the image boundary are cut by it and
    /// removed.
    #[default]
    Remove,
    /// For periodic fields (rfgen's are): the image is a torus, blobs cut by the edge are
    /// joined with their other part, blobs that wind around the torus are removed, and
    /// distances are minimum-image distances (a blob's own image one period away counts as
    /// a neighbour, so one blob suffices).
    Periodic,
}

impl std::str::FromStr for Boundary {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "remove" => Ok(Boundary::Remove),
            "periodic" => Ok(Boundary::Periodic),
            _ => Err(format!("unknown boundary '{s}': use remove or periodic")),
        }
    }
}

/// How circles are found in the binarised image once the boundary and small components are
/// removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Detector {
    /// One circle per remaining connected component ([`FitMethod`]).
    #[default]
    Components,
    /// The seed's: SURF's Fast-Hessian blob detector on the remaining foreground
    /// ([`crate::surf`]); a component can hold several blobs.
    Surf,
}

impl Detector {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Detector::Components => "components",
            Detector::Surf => "surf",
        }
    }
}

impl std::str::FromStr for Detector {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "components" => Ok(Detector::Components),
            "surf" => Ok(Detector::Surf),
            _ => Err(format!("unknown detector '{s}': use surf or components")),
        }
    }
}

/// Parameters of a measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MmedParams {
    /// Which side of the threshold is foreground. Default `high`.
    pub phase: Phase,
    /// Foreground connectivity. Default 4 (see [`Connectivity`]).
    pub connectivity: Connectivity,
    /// Image boundary treatment. Default `remove` (the seed's method).
    pub boundary: Boundary,
    /// Components smaller than this many pixels are removed; `None` (default) is
    /// [`auto_min_area`] of the image.
    pub min_area: Option<usize>,
    /// Circle detector. Default `components`.
    pub detector: Detector,
    /// SURF parameters (`detector = surf`).
    pub surf: SurfParams,
    /// Circle fit of the components detector. Default `area`.
    pub fit: FitMethod,
    /// Histogram bins of the float Otsu threshold (8-bit images always use their 256
    /// levels). Default 256.
    pub bins: usize,
    /// Side of the specimen, mm, to convert the RAL to an absolute length. Default none.
    pub size_mm: Option<f64>,
}

impl Default for MmedParams {
    fn default() -> Self {
        Self {
            phase: Phase::High,
            connectivity: Connectivity::Four,
            boundary: Boundary::Remove,
            min_area: None,
            detector: Detector::Components,
            surf: SurfParams::default(),
            fit: FitMethod::Area,
            bins: 256,
            size_mm: None,
        }
    }
}

/// Component counts through the filters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Counts {
    /// Components of the binarised image.
    pub total: usize,
    /// Removed: touching the image boundary (`remove`).
    pub touching_boundary: usize,
    /// Removed: winding around the torus (`periodic`).
    pub wrapping: usize,
    /// Left after the boundary filter.
    pub after_boundary: usize,
    /// Removed: smaller than `min_area` (among those not touching the boundary).
    pub small: usize,
    /// Left after the area filter.
    pub after_min_area: usize,
    /// Removed: no circle could be fitted (least-squares fits on degenerate outlines;
    /// components detector).
    pub fit_failed: usize,
    /// Circles measured.
    pub kept: usize,
}

/// Summary statistics of a set of distances, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DistanceStats {
    /// Number of distances.
    pub count: usize,
    /// Mean (this is the MMED).
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Sample standard deviation (divides by n − 1; 0 for one value).
    pub std: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

impl DistanceStats {
    /// Statistics of `d` (summed in the given order).
    pub fn of(d: &[f64]) -> Self {
        if d.is_empty() {
            return Self::default();
        }
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let var = if d.len() > 1 {
            d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        let mut s = d.to_vec();
        s.sort_by(f64::total_cmp);
        let m = s.len() / 2;
        let median = if s.len() % 2 == 1 {
            s[m]
        } else {
            0.5 * (s[m - 1] + s[m])
        };
        Self {
            count: d.len(),
            mean,
            median,
            std: var.sqrt(),
            min: s[0],
            max: s[s.len() - 1],
        }
    }
}

/// One measured circle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CircleRecord {
    /// Component label in the labelled image (SURF: the component under the centre, 0 if
    /// the centre falls on background).
    pub label: u32,
    /// Component area, pixels (SURF: of that component, 0 on background).
    pub area: usize,
    /// The fitted circle, pixels.
    pub circle: Circle,
    /// Index (in the circle list) of the nearest other circle.
    pub nn: usize,
    /// Distance to it, pixels.
    pub nn_distance: f64,
    /// Period shift of the neighbour's image (`periodic`; `[0, 0]` otherwise).
    pub nn_image: [i32; 2],
    /// SURF: the det response of the blob.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<f64>,
    /// SURF: the blob's scale σ, pixels (radius = 2.5 σ − ½).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
}

/// Wall time of the stages, milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Timings {
    /// Otsu threshold and mask.
    pub threshold: f64,
    /// Connected components.
    pub label: f64,
    /// Boundary and area filters.
    pub filter: f64,
    /// Circle fits, or the SURF detection.
    pub fit: f64,
    /// Delaunay nearest neighbours.
    pub nn: f64,
    /// Everything.
    pub total: f64,
}

/// The report of one measurement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MmedReport {
    /// What was measured.
    pub source: String,
    /// Pixels along x.
    pub width: usize,
    /// Pixels along y.
    pub height: usize,
    /// The length the RAL is relative to, pixels.
    pub side_px: usize,
    /// The parameters.
    pub params: MmedParams,
    /// The `min_area` applied, pixels (resolved when automatic).
    pub min_area_px: usize,
    /// The detector used.
    pub detector: &'static str,
    /// The circle fit used (components detector; `"none"` with SURF).
    pub fit: &'static str,
    /// SURF: the resolved parameters and what the detector did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surf: Option<SurfReport>,
    /// The threshold.
    pub threshold: Threshold,
    /// Component counts.
    pub components: Counts,
    /// Nearest-neighbour distances, pixels.
    pub nn_px: DistanceStats,
    /// MMED, pixels (= `nn_px.mean`).
    pub mmed_px: f64,
    /// Relative autocorrelation length: MMED / side.
    pub ral: f64,
    /// MMED in mm (RAL × size) when a size was given.
    pub length_mm: Option<f64>,
    /// Mean fitted radius, pixels.
    pub mean_radius_px: f64,
    /// Stage timings.
    pub timings_ms: Timings,
}

/// The SURF part of a report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SurfReport {
    /// Parameters with the automatic ones resolved for this image.
    pub resolved: ResolvedSurf,
    /// The response threshold.
    pub threshold: f64,
    /// What the detector did.
    pub counts: SurfCounts,
}

/// A measurement: the report plus the intermediate images for the overlay.
#[derive(Debug, Clone)]
pub struct Measurement {
    /// The report.
    pub report: MmedReport,
    /// The circles (with their nearest neighbours), in label order.
    pub circles: Vec<CircleRecord>,
    /// The foreground mask (1 = foreground).
    pub mask: Vec<u8>,
    /// The labelled mask.
    pub labels: Labels,
    /// Per component (`status[label − 1]`): why it was removed, or kept.
    pub status: Vec<ComponentStatus>,
}

/// What the filters did with a component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ComponentStatus {
    /// Measured.
    Kept,
    /// Touches the image boundary.
    Boundary,
    /// Winds around the torus.
    Wraps,
    /// Smaller than `min_area`.
    Small,
    /// No circle could be fitted.
    FitFailed,
}

/// The 0/1 image of the components the filters kept (what `--detector surf` sees).
pub fn kept_mask(labels: &Labels, status: &[ComponentStatus]) -> Vec<u8> {
    labels
        .labels
        .iter()
        .map(|&l| (l > 0 && status[l as usize - 1] == ComponentStatus::Kept) as u8)
        .collect()
}

/// `x` reduced into `[0, p)`.
fn wrap(x: f64, p: f64) -> f64 {
    let r = x.rem_euclid(p);
    if r >= p { 0.0 } else { r }
}

fn ms(a: Instant, b: Instant) -> f64 {
    (b - a).as_secs_f64() * 1e3
}

/// Checks parameters that do not depend on the input.
pub fn check_params(p: &MmedParams) -> Result<(), MmedError> {
    if let Some(d) = p.size_mm
        && !(d.is_finite() && d > 0.0)
    {
        return Err(MmedError::BadParameter {
            name: "size",
            value: d.to_string(),
            why: "the specimen side must be a positive length in mm".into(),
        });
    }
    if !(2..=65536).contains(&p.bins) {
        return Err(MmedError::BadParameter {
            name: "bins",
            value: p.bins.to_string(),
            why: "the Otsu histogram needs 2..=65536 bins (default 256)".into(),
        });
    }
    Ok(())
}

/// Measures the MMED of a slice.
///
/// # Errors
/// [`MmedError::ConstantField`] when Otsu's threshold is undefined,
/// [`MmedError::TooFewBlobs`] when fewer than two circles survive the filters,
/// [`MmedError::BadParameter`] for invalid parameters.
pub fn measure_mmed(slice: &Slice, params: &MmedParams) -> Result<Measurement, MmedError> {
    check_params(params)?;
    let t0 = Instant::now();
    let (threshold, mask) = binarize(slice, params.phase, params.bins)?;
    let t1 = Instant::now();
    let periodic = params.boundary == Boundary::Periodic;
    let labels = if periodic {
        label_components_periodic(&mask, slice.width, slice.height, params.connectivity)
    } else {
        label_components(&mask, slice.width, slice.height, params.connectivity)
    };
    let t2 = Instant::now();

    let min_area = params
        .min_area
        .unwrap_or_else(|| auto_min_area(slice.width, slice.height));
    let mut counts = Counts {
        total: labels.components.len(),
        ..Counts::default()
    };
    let mut status = vec![ComponentStatus::Kept; labels.components.len()];
    for (c, s) in labels.components.iter().zip(status.iter_mut()) {
        if c.touches_border && !periodic {
            *s = ComponentStatus::Boundary;
            counts.touching_boundary += 1;
        } else if c.wraps {
            *s = ComponentStatus::Wraps;
            counts.wrapping += 1;
        } else if c.area < min_area {
            *s = ComponentStatus::Small;
            counts.small += 1;
        }
    }
    counts.after_boundary = counts.total - counts.touching_boundary - counts.wrapping;
    counts.after_min_area = counts.after_boundary - counts.small;
    let t3 = Instant::now();

    let fitter = params.fit.fitter();
    let mut surf_report = None;
    let mut circles: Vec<CircleRecord> = Vec::with_capacity(counts.after_min_area);
    match params.detector {
        Detector::Components => {
            for (c, s) in labels.components.iter().zip(status.iter_mut()) {
                if *s != ComponentStatus::Kept {
                    continue;
                }
                let blob = Blob {
                    labels: &labels,
                    component: c,
                    connectivity: params.connectivity,
                };
                match fitter.fit(&blob) {
                    Some(mut circle) => {
                        if periodic {
                            // a fit on the lift: bring the centre back into the period cell
                            circle.center = [
                                wrap(circle.center[0], slice.width as f64),
                                wrap(circle.center[1], slice.height as f64),
                            ];
                        }
                        circles.push(CircleRecord {
                            label: c.label,
                            area: c.area,
                            circle,
                            nn: 0,
                            nn_distance: 0.0,
                            nn_image: [0, 0],
                            response: None,
                            scale: None,
                        })
                    }
                    None => {
                        *s = ComponentStatus::FitFailed;
                        counts.fit_failed += 1;
                    }
                }
            }
        }
        Detector::Surf => {
            // the seed's order: the detector sees only the components the filters kept
            let kept = kept_mask(&labels, &status);
            let (blobs, sc, resolved) =
                crate::surf::detect(&kept, slice.width, slice.height, periodic, &params.surf)?;
            for b in &blobs {
                let (i, j) = (
                    (b.center[0].floor() as usize).min(slice.width - 1),
                    (b.center[1].floor() as usize).min(slice.height - 1),
                );
                let l = labels.labels[i + slice.width * j];
                let area = if l > 0 {
                    labels.components[l as usize - 1].area
                } else {
                    0
                };
                circles.push(CircleRecord {
                    label: l,
                    area,
                    circle: Circle {
                        center: b.center,
                        radius: b.radius,
                    },
                    nn: 0,
                    nn_distance: 0.0,
                    nn_image: [0, 0],
                    response: Some(b.response),
                    scale: Some(b.scale),
                });
            }
            surf_report = Some(SurfReport {
                resolved,
                threshold: params.surf.threshold,
                counts: sc,
            });
        }
    }
    counts.kept = circles.len();
    let t4 = Instant::now();
    let needed = if periodic { 1 } else { 2 };
    if circles.len() < needed
        && let Some(sr) = &surf_report
    {
        return Err(MmedError::TooFewSurfBlobs {
            source_desc: slice.source.clone(),
            kept: counts.kept,
            components: counts.after_min_area,
            maxima: sr.counts.maxima,
            background: sr.counts.background,
            threshold: sr.threshold,
            needed,
        });
    }
    if circles.len() < needed {
        return Err(MmedError::TooFewBlobs {
            source_desc: slice.source.clone(),
            kept: counts.kept,
            total: counts.total,
            boundary: counts.touching_boundary + counts.wrapping,
            small: counts.small,
            min_area,
            fit_failed: counts.fit_failed,
            needed,
        });
    }
    let centres: Vec<[f64; 2]> = circles.iter().map(|c| c.circle.center).collect();
    let nn: Vec<Neighbour> = if periodic {
        nearest_neighbours_periodic(&centres, [slice.width as f64, slice.height as f64])?
    } else {
        nearest_neighbours(&centres)?
    };
    for (c, n) in circles.iter_mut().zip(&nn) {
        c.nn = n.index;
        c.nn_distance = n.distance;
        c.nn_image = n.image;
    }
    let t5 = Instant::now();

    let d: Vec<f64> = nn.iter().map(|n| n.distance).collect();
    let stats = DistanceStats::of(&d);
    let ral = stats.mean / slice.side_px as f64;
    let mean_radius_px =
        circles.iter().map(|c| c.circle.radius).sum::<f64>() / circles.len() as f64;
    let report = MmedReport {
        source: slice.source.clone(),
        width: slice.width,
        height: slice.height,
        side_px: slice.side_px,
        params: *params,
        min_area_px: min_area,
        detector: params.detector.name(),
        fit: if params.detector == Detector::Surf {
            "none"
        } else {
            fitter.name()
        },
        surf: surf_report,
        threshold,
        components: counts,
        nn_px: stats,
        mmed_px: stats.mean,
        ral,
        length_mm: params.size_mm.map(|s| ral * s),
        mean_radius_px,
        timings_ms: Timings {
            threshold: ms(t0, t1),
            label: ms(t1, t2),
            filter: ms(t2, t3),
            fit: ms(t3, t4),
            nn: ms(t4, t5),
            total: ms(t0, t5),
        },
    };
    Ok(Measurement {
        report,
        circles,
        mask,
        labels,
        status,
    })
}

/// The pooled result of many slices (`--slices AXIS`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PooledReport {
    /// What was measured.
    pub source: String,
    /// Slices measured.
    pub slices: usize,
    /// Slices skipped because fewer than 2 circles survived.
    pub skipped: usize,
    /// All nearest-neighbour distances of all measured slices (each slice's neighbours
    /// found within the slice), pixels.
    pub nn_px: DistanceStats,
    /// Pooled MMED, pixels.
    pub mmed_px: f64,
    /// Pooled RAL.
    pub ral: f64,
    /// Mean and sample standard deviation of the per-slice RALs.
    pub ral_per_slice_mean: f64,
    /// Sample standard deviation of the per-slice RALs.
    pub ral_per_slice_std: f64,
    /// Pooled MMED in mm, when a size was given.
    pub length_mm: Option<f64>,
    /// Circles in all slices.
    pub circles: usize,
    /// Per slice: plane index and its report (`None` when skipped).
    pub per_slice: Vec<SliceResult>,
}

/// One slice of a pooled measurement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SliceResult {
    /// Plane index along the axis.
    pub plane: usize,
    /// Its RAL, when measured.
    pub ral: Option<f64>,
    /// Circles measured.
    pub circles: usize,
    /// Why it was skipped.
    pub skipped: Option<String>,
}

/// Measures every slice (in parallel, results in plane order) and pools the distances.
///
/// Slices with fewer than two circles are skipped and counted; other errors (a constant
/// slice) are skipped too. Fails only when no slice could be measured.
pub fn measure_pooled(
    slices: &[Slice],
    params: &MmedParams,
    source: &str,
) -> Result<PooledReport, MmedError> {
    use rayon::prelude::*;
    check_params(params)?;
    let results: Vec<Result<Measurement, MmedError>> =
        slices.par_iter().map(|s| measure_mmed(s, params)).collect();
    let mut d = Vec::new();
    let mut rals = Vec::new();
    let mut per_slice = Vec::with_capacity(slices.len());
    let mut circles = 0;
    let mut first_err = None;
    for (p, r) in results.into_iter().enumerate() {
        match r {
            Ok(m) => {
                d.extend(m.circles.iter().map(|c| c.nn_distance));
                rals.push(m.report.ral);
                circles += m.circles.len();
                per_slice.push(SliceResult {
                    plane: p,
                    ral: Some(m.report.ral),
                    circles: m.circles.len(),
                    skipped: None,
                });
            }
            Err(
                e @ (MmedError::TooFewBlobs { .. }
                | MmedError::TooFewSurfBlobs { .. }
                | MmedError::ConstantField { .. }),
            ) => {
                per_slice.push(SliceResult {
                    plane: p,
                    ral: None,
                    circles: 0,
                    skipped: Some(e.to_string()),
                });
                first_err.get_or_insert(e);
            }
            Err(e) => return Err(e),
        }
    }
    if rals.is_empty() {
        return Err(first_err
            .unwrap_or_else(|| MmedError::BadInput(format!("{source}: no slices to measure"))));
    }
    let side = slices[0].side_px as f64;
    let stats = DistanceStats::of(&d);
    let rs = DistanceStats::of(&rals);
    let ral = stats.mean / side;
    Ok(PooledReport {
        source: source.to_owned(),
        slices: slices.len(),
        skipped: slices.len() - rals.len(),
        nn_px: stats,
        mmed_px: stats.mean,
        ral,
        ral_per_slice_mean: rs.mean,
        ral_per_slice_std: rs.std,
        length_mm: params.size_mm.map(|s| ral * s),
        circles,
        per_slice,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_stats() {
        let s = DistanceStats::of(&[4.0, 1.0, 3.0, 2.0]);
        assert_eq!(
            (s.count, s.mean, s.median, s.min, s.max),
            (4, 2.5, 2.5, 1.0, 4.0)
        );
        assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let s = DistanceStats::of(&[7.0]);
        assert_eq!((s.median, s.std), (7.0, 0.0));
        assert_eq!(DistanceStats::of(&[3.0, 1.0, 2.0]).median, 2.0);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let s = Slice {
            width: 8,
            height: 8,
            values: (0..64).map(|i| i as f32).collect(),
            side_px: 8,
            levels_u8: None,
            y_up: true,
            source: "t".into(),
        };
        for p in [
            MmedParams {
                size_mm: Some(-1.0),
                ..Default::default()
            },
            MmedParams {
                bins: 1,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                measure_mmed(&s, &p),
                Err(MmedError::BadParameter { .. })
            ));
        }
    }
}
