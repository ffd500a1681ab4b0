//! Circle fitting: the replaceable part of MMED.
//!
//! The seed detects its circles with SURF blob detection; here the detector is one small
//! trait, [`CircleFit`], with three implementations:
//!
//! * [`AreaFit`] (default): the centroid of the component's pixels and the equivalent-area
//!   radius `√(A/π)`. Exact for digital disks up to the digitisation of the area, needs no
//!   pass over the image (the labelling accumulates the sums) and is defined for every
//!   component.
//! * [`KasaFit`]: the algebraic least-squares circle of Kåsa (1976) on the component's
//!   outer boundary, minimising `Σ (x² + y² + D x + E y + F)²`.
//! * [`TaubinFit`]: Taubin's (1991) algebraic fit on the same points, which removes most of
//!   Kåsa's bias towards small circles on short arcs (Chernov's Newton-iteration form).
//!
//! The boundary points of the least-squares fits are the midpoints of the pixel edges
//! between the component and the background that is connected to the outside of its bounding
//! box (holes are excluded), i.e. points on the digitised outline itself rather than pixel
//! centres half a pixel inside it.

pub use ldpm_formats::report::mmed::{Circle, FitMethod};

use crate::label::{Component, Connectivity, Labels};

/// A component and the labelled image it lives in, handed to a [`CircleFit`].
#[derive(Debug, Clone, Copy)]
pub struct Blob<'a> {
    /// The labelled image.
    pub labels: &'a Labels,
    /// The component.
    pub component: &'a Component,
    /// The foreground connectivity the labels were made with.
    pub connectivity: Connectivity,
}

impl Blob<'_> {
    /// Midpoints of the pixel edges on the component's outer boundary, in raster order of
    /// the boundary pixels (W, E, N, S edge of each). On the torus the points are those of
    /// the component's lift (they may lie outside the image).
    pub fn outer_boundary(&self) -> Vec<[f64; 2]> {
        let [i0, j0, i1, j1] = self.component.bbox;
        let id = self.component.label;
        // Local grid: the bounding box (of the lift, on the torus) with a one-pixel frame;
        // local (x, y) is pixel (x − 1 + i0, y − 1 + j0).
        let (w, h) = ((i1 - i0 + 3) as usize, (j1 - j0 + 3) as usize);
        let inside_grid: Vec<bool> = (0..w * h)
            .map(|p| {
                let (x, y) = (p % w, p / w);
                x >= 1
                    && y >= 1
                    && x <= w - 2
                    && y <= h - 2
                    && self
                        .labels
                        .contains(id, x as i64 - 1 + i0, y as i64 - 1 + j0)
            })
            .collect();
        let inside = |x: usize, y: usize| inside_grid[x + w * y];
        // Flood the outside from the frame. The background is connected with the
        // complementary connectivity of the foreground.
        let mut outside = vec![false; w * h];
        let mut stack: Vec<(usize, usize)> = Vec::new();
        for x in 0..w {
            stack.push((x, 0));
            stack.push((x, h - 1));
        }
        for y in 1..h - 1 {
            stack.push((0, y));
            stack.push((w - 1, y));
        }
        let diag = self.connectivity == Connectivity::Four;
        while let Some((x, y)) = stack.pop() {
            let p = x + w * y;
            if outside[p] || inside(x, y) {
                continue;
            }
            outside[p] = true;
            for (dx, dy) in [
                (-1i64, 0i64),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, -1),
                (-1, 1),
                (1, 1),
            ] {
                if !diag && dx != 0 && dy != 0 {
                    continue;
                }
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let q = nx as usize + w * ny as usize;
                if !outside[q] {
                    stack.push((nx as usize, ny as usize));
                }
            }
        }
        let mut pts = Vec::new();
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                if !inside(x, y) {
                    continue;
                }
                // pixel centre in image coordinates
                let cx = (x as i64 - 1 + i0) as f64 + 0.5;
                let cy = (y as i64 - 1 + j0) as f64 + 0.5;
                if outside[x - 1 + w * y] {
                    pts.push([cx - 0.5, cy]);
                }
                if outside[x + 1 + w * y] {
                    pts.push([cx + 0.5, cy]);
                }
                if outside[x + w * (y - 1)] {
                    pts.push([cx, cy - 0.5]);
                }
                if outside[x + w * (y + 1)] {
                    pts.push([cx, cy + 0.5]);
                }
            }
        }
        pts
    }
}

/// Fits one circle to a component. Implementations must be deterministic.
pub trait CircleFit: Send + Sync + std::fmt::Debug {
    /// A short name for reports (`area`, `kasa`, `taubin`).
    fn name(&self) -> &'static str;
    /// The circle, or `None` when the component admits none (the component is then dropped
    /// and counted as `fit_failed`).
    fn fit(&self, blob: &Blob<'_>) -> Option<Circle>;
}

/// Centroid and equivalent-area radius `√(A/π)`.
#[derive(Debug, Clone, Copy, Default)]
pub struct AreaFit;

impl CircleFit for AreaFit {
    fn name(&self) -> &'static str {
        "area"
    }
    fn fit(&self, blob: &Blob<'_>) -> Option<Circle> {
        Some(Circle {
            center: blob.component.centroid,
            radius: (blob.component.area as f64 / std::f64::consts::PI).sqrt(),
        })
    }
}

/// Kåsa's algebraic least-squares circle on the outer boundary.
#[derive(Debug, Clone, Copy, Default)]
pub struct KasaFit;

impl CircleFit for KasaFit {
    fn name(&self) -> &'static str {
        "kasa"
    }
    fn fit(&self, blob: &Blob<'_>) -> Option<Circle> {
        kasa(&blob.outer_boundary())
    }
}

/// Taubin's algebraic circle on the outer boundary.
#[derive(Debug, Clone, Copy, Default)]
pub struct TaubinFit;

impl CircleFit for TaubinFit {
    fn name(&self) -> &'static str {
        "taubin"
    }
    fn fit(&self, blob: &Blob<'_>) -> Option<Circle> {
        taubin(&blob.outer_boundary())
    }
}

/// The fitter of a [`FitMethod`].
pub trait Fitter {
    /// The fitter.
    fn fitter(self) -> &'static dyn CircleFit;
}

impl Fitter for FitMethod {
    fn fitter(self) -> &'static dyn CircleFit {
        match self {
            FitMethod::Area => &AreaFit,
            FitMethod::Kasa => &KasaFit,
            FitMethod::Taubin => &TaubinFit,
        }
    }
}

/// Centred second moments of a point set: (mean x, mean y, and the moments of the centred
/// coordinates with z = x² + y²).
struct Moments {
    mx: f64,
    my: f64,
    xx: f64,
    yy: f64,
    xy: f64,
    xz: f64,
    yz: f64,
    zz: f64,
}

fn moments(pts: &[[f64; 2]]) -> Option<Moments> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = pts.iter().map(|p| p[1]).sum::<f64>() / n;
    let mut m = Moments {
        mx,
        my,
        xx: 0.0,
        yy: 0.0,
        xy: 0.0,
        xz: 0.0,
        yz: 0.0,
        zz: 0.0,
    };
    for p in pts {
        let (x, y) = (p[0] - mx, p[1] - my);
        let z = x * x + y * y;
        m.xx += x * x;
        m.yy += y * y;
        m.xy += x * y;
        m.xz += x * z;
        m.yz += y * z;
        m.zz += z * z;
    }
    for v in [
        &mut m.xx, &mut m.yy, &mut m.xy, &mut m.xz, &mut m.yz, &mut m.zz,
    ] {
        *v /= n;
    }
    Some(m)
}

fn finite(c: Circle) -> Option<Circle> {
    (c.center.iter().all(|v| v.is_finite()) && c.radius.is_finite() && c.radius > 0.0).then_some(c)
}

/// Kåsa fit of a point set; `None` for fewer than 3 points or collinear points.
pub fn kasa(pts: &[[f64; 2]]) -> Option<Circle> {
    let m = moments(pts)?;
    // In centred coordinates Σx = Σy = 0, so F decouples: F = −mean(z) and
    // [xx xy; xy yy] [D E]ᵀ = −[xz yz]ᵀ.
    let det = m.xx * m.yy - m.xy * m.xy;
    let well_posed = det.abs() > 1e-12 * (m.xx + m.yy).powi(2);
    if !well_posed {
        return None;
    }
    let d = (-m.xz * m.yy + m.yz * m.xy) / det;
    let e = (-m.yz * m.xx + m.xz * m.xy) / det;
    let (cx, cy) = (-d / 2.0, -e / 2.0);
    let r2 = cx * cx + cy * cy + m.xx + m.yy;
    finite(Circle {
        center: [cx + m.mx, cy + m.my],
        radius: r2.sqrt(),
    })
}

/// Taubin fit of a point set (Newton iteration on the characteristic polynomial, after
/// N. Chernov's `CircleFitByTaubin`); `None` for fewer than 3 or collinear points.
pub fn taubin(pts: &[[f64; 2]]) -> Option<Circle> {
    let m = moments(pts)?;
    let mz = m.xx + m.yy;
    let cov_xy = m.xx * m.yy - m.xy * m.xy;
    let well_posed = cov_xy.abs() > 1e-12 * mz * mz;
    if !well_posed {
        return None;
    }
    let var_z = m.zz - mz * mz;
    let a3 = 4.0 * mz;
    let a2 = -3.0 * mz * mz - m.zz;
    let a1 = var_z * mz + 4.0 * cov_xy * mz - m.xz * m.xz - m.yz * m.yz;
    let a0 =
        m.xz * (m.xz * m.yy - m.yz * m.xy) + m.yz * (m.yz * m.xx - m.xz * m.xy) - var_z * cov_xy;
    let (a22, a33) = (2.0 * a2, 3.0 * a3);
    let (mut x, mut y) = (0.0f64, a0);
    for _ in 0..100 {
        let dy = a1 + x * (a22 + a33 * x);
        let xn = x - y / dy;
        if xn == x || !xn.is_finite() {
            break;
        }
        let yn = a0 + xn * (a1 + xn * (a2 + xn * a3));
        if yn.abs() >= y.abs() {
            break;
        }
        x = xn;
        y = yn;
    }
    let det = x * x - x * mz + cov_xy;
    let cx = (m.xz * (m.yy - x) - m.yz * m.xy) / det / 2.0;
    let cy = (m.yz * (m.xx - x) - m.xz * m.xy) / det / 2.0;
    finite(Circle {
        center: [cx + m.mx, cy + m.my],
        radius: (cx * cx + cy * cy + mz).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::label::label_components;

    fn circle_points(cx: f64, cy: f64, r: f64, n: usize, arc: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|k| {
                let t = arc * k as f64 / n as f64;
                [cx + r * t.cos(), cy + r * t.sin()]
            })
            .collect()
    }

    #[test]
    fn exact_points_are_recovered() {
        for f in [kasa, taubin] {
            let c = f(&circle_points(50.0, -20.0, 13.0, 40, std::f64::consts::TAU)).unwrap();
            assert!((c.center[0] - 50.0).abs() < 1e-9 && (c.center[1] + 20.0).abs() < 1e-9);
            assert!((c.radius - 13.0).abs() < 1e-9);
            // a half circle is still exact without noise
            let c = f(&circle_points(5.0, 7.0, 3.0, 30, std::f64::consts::PI)).unwrap();
            assert!((c.radius - 3.0).abs() < 1e-8, "{c:?}");
        }
        assert!(kasa(&[[0.0, 0.0], [1.0, 1.0]]).is_none());
        assert!(kasa(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]).is_none());
        assert!(taubin(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).is_none());
    }

    #[test]
    fn boundary_of_a_square_and_holes_excluded() {
        // 5×5 square with a 1-pixel hole in the middle, inside a 9×9 image.
        let mut m = vec![0u8; 81];
        for j in 2..7 {
            for i in 2..7 {
                m[i + 9 * j] = 1;
            }
        }
        m[4 + 9 * 4] = 0;
        for conn in [Connectivity::Four, Connectivity::Eight] {
            let l = label_components(&m, 9, 9, conn);
            assert_eq!(l.components.len(), 1);
            let b = Blob {
                labels: &l,
                component: &l.components[0],
                connectivity: conn,
            };
            let pts = b.outer_boundary();
            assert_eq!(pts.len(), 20, "{conn:?}"); // 4 sides × 5 edges, no hole edges
            for p in &pts {
                let on_x = (p[0] == 2.0 || p[0] == 7.0) && (2.0..=7.0).contains(&p[1]);
                let on_y = (p[1] == 2.0 || p[1] == 7.0) && (2.0..=7.0).contains(&p[0]);
                assert!(on_x || on_y, "{p:?}");
            }
            let c = AreaFit.fit(&b).unwrap();
            assert_eq!(c.center, [4.5, 4.5]);
            assert!((c.radius - (24.0 / std::f64::consts::PI).sqrt()).abs() < 1e-12);
        }
        // A hole that is diagonally open: outside for 4-connected foreground (the
        // background is then 8-connected), a hole for 8-connected foreground.
        #[rustfmt::skip]
        let ring = [
            0, 0, 0, 0, 0,
            0, 1, 1, 0, 0,
            0, 1, 0, 1, 0,
            0, 0, 1, 1, 0,
            0, 0, 0, 0, 0,
        ];
        let l8 = label_components(&ring, 5, 5, Connectivity::Eight);
        assert_eq!(l8.components.len(), 1);
        let b8 = Blob {
            labels: &l8,
            component: &l8.components[0],
            connectivity: Connectivity::Eight,
        };
        // centre pixel (2,2) is a hole: its 4 edges are not outer boundary
        assert!(!b8.outer_boundary().contains(&[2.0, 2.5]));
        let l4 = label_components(&ring, 5, 5, Connectivity::Four);
        assert_eq!(l4.components.len(), 2);
    }

    #[test]
    fn method_names_parse() {
        assert_eq!("lsq".parse::<FitMethod>().unwrap(), FitMethod::Taubin);
        assert_eq!("kasa".parse::<FitMethod>().unwrap().fitter().name(), "kasa");
        assert_eq!(FitMethod::default().fitter().name(), "area");
        assert!("surf".parse::<FitMethod>().is_err());
    }
}
