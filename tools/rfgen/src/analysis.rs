//! Spectral analysis of fields: the radially averaged power spectrum and its log-log slope.

use ldpm_formats::field::Field;

use crate::fft::{C32, RealFft3, signed_frequency};

/// One shell of the radially averaged power spectrum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shell {
    /// Mean |k| of the modes in the shell (cycles per unit length).
    pub k: f64,
    /// Mean power |F(k)|² of the modes in the shell.
    pub power: f64,
    /// Number of modes (of the half spectrum) in the shell.
    pub modes: usize,
}

/// Radially averaged power spectrum in unit-width shells |k| ∈ [s − ½, s + ½), s = 1, 2, …,
/// up to the smallest Nyquist frequency.
pub fn radial_power_spectrum(field: &Field) -> Vec<Shell> {
    let shape = field.shape;
    let plan = RealFft3::new(shape);
    let mut spec = vec![C32::default(); plan.spectrum_len()];
    let mut work = field.values.clone();
    plan.forward(&mut work, &mut spec);
    let [nxh, ny, nz] = plan.spectrum_shape();
    let nmax = *shape.iter().max().unwrap() as f64;
    let s = shape.map(|n| nmax / n as f64);
    let kmax = shape[..field.dim as usize]
        .iter()
        .map(|&n| (n / 2) as f64 * nmax / n as f64)
        .fold(f64::INFINITY, f64::min);
    let nshell = kmax.floor() as usize;
    let mut acc = vec![(0.0f64, 0.0f64, 0usize); nshell + 1];
    for iz in 0..nz {
        let fz = signed_frequency(iz, shape[2]) * s[2];
        for iy in 0..ny {
            let fy = signed_frequency(iy, shape[1]) * s[1];
            for ix in 0..nxh {
                let fx = ix as f64 * s[0];
                let k = (fx * fx + fy * fy + fz * fz).sqrt();
                let b = k.round() as usize;
                if b == 0 || b > nshell {
                    continue;
                }
                let c = spec[ix + nxh * (iy + ny * iz)];
                let p = (c.re as f64).powi(2) + (c.im as f64).powi(2);
                acc[b].0 += k;
                acc[b].1 += p;
                acc[b].2 += 1;
            }
        }
    }
    acc.into_iter()
        .skip(1)
        .filter(|a| a.2 > 0)
        .map(|(k, p, m)| Shell {
            k: k / m as f64,
            power: p / m as f64,
            modes: m,
        })
        .collect()
}

/// Least-squares slope of log(power) against log(k) over shells with k ∈ [k_lo, k_hi].
/// Returns `None` with fewer than three shells in range.
pub fn spectral_slope(shells: &[Shell], k_lo: f64, k_hi: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = shells
        .iter()
        .filter(|s| s.k >= k_lo && s.k <= k_hi && s.power > 0.0)
        .map(|s| (s.k.ln(), s.power.ln()))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    Some(sxy / sxx)
}
