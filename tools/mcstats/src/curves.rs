//! The mean load–displacement curve of a group and its min–max envelope (the seed's
//! Figure 5).
//!
//! The curves of the members are sampled on a common grid of D (strain, or mm for beams)
//! from 0 to the smallest final D of the members, so that every member contributes to every
//! grid point. Each curve is first made monotone in D by its running maximum (the loading
//! plate moves one way; this only guards against round-off and a possible first step at
//! rest), and F at a grid point is interpolated linearly on the first segment that reaches it.

use serde::Serialize;

use crate::input::Curve;

/// Mean curve and envelope on a grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Envelope {
    /// Grid of D.
    pub d: Vec<f64>,
    /// Mean F over the members at each grid point.
    pub mean: Vec<f64>,
    /// Smallest F.
    pub min: Vec<f64>,
    /// Largest F.
    pub max: Vec<f64>,
    /// Members contributing (all of them, by construction).
    pub members: usize,
}

/// F of `c` at `x` (first arrival, linear interpolation on the running maximum of D);
/// `None` when the curve does not reach `x`.
pub fn sample(c: &Curve, x: f64) -> Option<f64> {
    let mut dmax = f64::NEG_INFINITY;
    let mut prev: Option<(f64, f64)> = None;
    for (&d, &f) in c.d.iter().zip(&c.f) {
        let d = d.max(dmax);
        dmax = d;
        if d >= x {
            return Some(match prev {
                Some((d0, f0)) if d > d0 && x > d0 => f0 + (f - f0) * (x - d0) / (d - d0),
                Some((d0, f0)) if x <= d0 => f0,
                _ => f,
            });
        }
        prev = Some((d, f));
    }
    None
}

/// The envelope of `curves` on `points` grid points, or `None` when the common range is
/// empty (a member that never moved) or `curves` is empty.
pub fn envelope(curves: &[&Curve], points: usize) -> Option<Envelope> {
    let points = points.max(2);
    let end = curves
        .iter()
        .map(|c| c.d.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        .fold(f64::INFINITY, f64::min);
    if curves.is_empty() || !(end > 0.0) || !end.is_finite() {
        return None;
    }
    let mut e = Envelope {
        d: Vec::with_capacity(points),
        mean: Vec::with_capacity(points),
        min: Vec::with_capacity(points),
        max: Vec::with_capacity(points),
        members: curves.len(),
    };
    for i in 0..points {
        // clamped: end·i/(points − 1) can round above end at the last point
        let x = (end * i as f64 / (points - 1) as f64).min(end);
        let vals: Vec<f64> = curves.iter().filter_map(|c| sample(c, x)).collect();
        if vals.len() != curves.len() {
            return None;
        }
        e.d.push(x);
        e.mean.push(crate::stats::mean(&vals));
        e.min
            .push(vals.iter().copied().fold(f64::INFINITY, f64::min));
        e.max
            .push(vals.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    }
    Some(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampling_interpolates_on_the_first_arrival() {
        let c = Curve {
            d: vec![0.0, 1.0, 2.0, 1.5, 3.0],
            f: vec![0.0, 10.0, 20.0, 99.0, 5.0],
        };
        assert_eq!(sample(&c, 0.0), Some(0.0));
        assert_eq!(sample(&c, 0.5), Some(5.0));
        assert_eq!(sample(&c, 2.0), Some(20.0));
        // the step back to 1.5 counts as 2.0 (running maximum); 2.5 lies on (2.0, 99) → (3, 5)
        assert_eq!(sample(&c, 2.5), Some(52.0));
        assert_eq!(sample(&c, 3.5), None);
    }

    #[test]
    fn envelope_of_two_linear_curves() {
        let a = Curve {
            d: vec![0.0, 1.0, 2.0],
            f: vec![0.0, 2.0, 4.0],
        };
        let b = Curve {
            d: vec![0.0, 1.5],
            f: vec![0.0, 6.0],
        };
        let e = envelope(&[&a, &b], 4).unwrap();
        // common range 0 … 1.5 on 4 points: 0, 0.5, 1, 1.5
        assert_eq!(e.d, vec![0.0, 0.5, 1.0, 1.5]);
        assert_eq!(e.min, vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(e.max, vec![0.0, 2.0, 4.0, 6.0]);
        assert_eq!(e.mean, vec![0.0, 1.5, 3.0, 4.5]);
        assert_eq!(e.members, 2);
        let flat = Curve {
            d: vec![0.0, 0.0],
            f: vec![0.0, 0.0],
        };
        assert!(envelope(&[&a, &flat], 4).is_none());
        assert!(envelope(&[], 4).is_none());
        // the last grid point is the common end exactly, whatever the rounding
        let c = Curve {
            d: vec![0.0, 0.003590562962],
            f: vec![0.0, 1.0],
        };
        let e = envelope(&[&c, &a], 300).unwrap();
        assert_eq!(*e.d.last().unwrap(), 0.003590562962);
    }
}
