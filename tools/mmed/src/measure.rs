//! The MMED measurement: threshold → label → filter → fit → nearest neighbours → statistics.

pub use ldpm_formats::report::mmed::{
    Boundary, CircleRecord, Detector, DistanceStats, MmedCounts as Counts, MmedParams, MmedReport,
    MmedTimings as Timings, PooledReport, SliceResult, SurfReport,
};

use std::time::Instant;

use serde::Serialize;

use crate::MmedError;
use crate::fit::{Blob, Circle, Fitter};
use crate::input::Slice;
use crate::label::{Labels, label_components, label_components_periodic};
use crate::nn::{Neighbour, nearest_neighbours, nearest_neighbours_periodic};
use crate::threshold::binarize;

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
        detector: params.detector.name().into(),
        fit: if params.detector == Detector::Surf {
            "none".into()
        } else {
            fitter.name().into()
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
