//! Checks of a particle set: clear gaps between particles, to surface nodes and to the
//! boundary, on a uniform grid (O(N)); a brute-force O(N²) version is the test oracle.

pub use ldpm_formats::report::place::GapReport;

use rayon::prelude::*;

use crate::geometry::Geometry;
use crate::grid::SphereGrid;

/// Relative tolerance of the violation counts (rounding of the accepted distances).
const TOL: f64 = 1e-9;

#[derive(Debug, Clone, Copy)]
struct Local {
    min_gap: f64,
    min_ratio: f64,
    pair: Option<(usize, usize)>,
    violations: usize,
    overlaps: usize,
    min_surf: f64,
    surf_violations: usize,
}

impl Local {
    const EMPTY: Local = Local {
        min_gap: f64::INFINITY,
        min_ratio: f64::INFINITY,
        pair: None,
        violations: 0,
        overlaps: 0,
        min_surf: f64::INFINITY,
        surf_violations: 0,
    };

    fn merge(mut self, o: Local) -> Local {
        self.min_gap = self.min_gap.min(o.min_gap);
        if o.min_ratio < self.min_ratio
            || (o.min_ratio == self.min_ratio && o.pair.is_some() && o.pair < self.pair)
        {
            self.min_ratio = o.min_ratio;
            self.pair = o.pair;
        }
        self.violations += o.violations;
        self.overlaps += o.overlaps;
        self.min_surf = self.min_surf.min(o.min_surf);
        self.surf_violations += o.surf_violations;
        self
    }
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// Checks the particles (`positions`, `diameters`) against each other, the surface nodes
/// (`surface`, node `k` counted with radius `surface_radii[k]`) and the boundary of
/// `geometry`, for gap factor `gap_factor`. The result does not depend on the thread count.
pub fn check_gaps(
    geometry: &dyn Geometry,
    surface: &[[f64; 3]],
    surface_radii: &[f64],
    positions: &[[f64; 3]],
    diameters: &[f64],
    gap_factor: f64,
) -> GapReport {
    let search = (2.5 * gap_factor).max(0.25);
    let f = 1.0 + search;
    let d_min = diameters.iter().copied().fold(f64::INFINITY, f64::min);
    let r_s_max = surface_radii.iter().copied().fold(0.0, f64::max);
    let d_max = diameters
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(2.0 * r_s_max);
    let cell = if d_min.is_finite() && d_min > 0.0 {
        f * d_min
    } else {
        f * d_max.max(1e-3)
    };
    let mut grid = SphereGrid::new(geometry.bbox(), f * 0.5 * d_max + 1.0, cell);
    let ns = surface.len();
    for (&p, &r_s) in surface.iter().zip(surface_radii) {
        grid.insert(p, f * r_s);
    }
    for (x, d) in positions.iter().zip(diameters) {
        grid.insert(*x, f * 0.5 * d);
    }
    let limit = |ratio: f64| ratio < gap_factor * (1.0 - TOL) - TOL;
    let local = (0..positions.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            let x = positions[i];
            let ri = 0.5 * diameters[i];
            let mut near: Vec<u32> = Vec::new();
            grid.for_each_near(x, f * ri, |id| near.push(id));
            near.sort_unstable();
            near.dedup();
            let mut l = Local::EMPTY;
            for id in near {
                let c = grid.centre(id);
                let dist =
                    ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt();
                if (id as usize) < ns {
                    let r_s = surface_radii[id as usize];
                    let ratio = (dist - ri - r_s) / (ri + r_s);
                    l.min_surf = l.min_surf.min(ratio);
                    if limit(ratio) {
                        l.surf_violations += 1;
                    }
                    continue;
                }
                let j = id as usize - ns;
                if j >= i {
                    continue; // each pair once, from its later particle
                }
                let rj = 0.5 * diameters[j];
                let gap = dist - ri - rj;
                let ratio = gap / (ri + rj);
                l.min_gap = l.min_gap.min(gap);
                if ratio < l.min_ratio {
                    l.min_ratio = ratio;
                    l.pair = Some((j, i));
                }
                if limit(ratio) {
                    l.violations += 1;
                }
                if gap < 0.0 {
                    l.overlaps += 1;
                }
            }
            l
        })
        .reduce(|| Local::EMPTY, Local::merge);
    let (mut min_b, mut bviol, mut crossing, mut outside) = (f64::INFINITY, 0, 0, 0);
    for (x, d) in positions.iter().zip(diameters) {
        let r = 0.5 * d;
        let sd = geometry.signed_distance(*x);
        let ratio = if r > 0.0 { (sd - r) / r } else { f64::INFINITY };
        min_b = min_b.min(ratio);
        if limit(ratio) {
            bviol += 1;
        }
        if sd < r * (1.0 - TOL) {
            crossing += 1;
        }
        if sd < 0.0 {
            outside += 1;
        }
    }
    GapReport {
        min_gap: finite(local.min_gap),
        min_ratio_pair: local.pair,
        min_ratio: finite(local.min_ratio),
        pair_violations: local.violations,
        overlaps: local.overlaps,
        min_surface_node_ratio: finite(local.min_surf),
        surface_node_violations: local.surf_violations,
        min_boundary_ratio: finite(min_b),
        boundary_violations: bviol,
        crossing_boundary: crossing,
        centres_outside: outside,
        search_ratio: search,
    }
}

/// Smallest gap ratio over all particle pairs by brute force (O(N²); the test oracle).
pub fn brute_force_min_ratio(positions: &[[f64; 3]], diameters: &[f64]) -> f64 {
    let mut m = f64::INFINITY;
    for i in 0..positions.len() {
        for j in 0..i {
            let (a, b) = (positions[i], positions[j]);
            let dist =
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            let (ri, rj) = (0.5 * diameters[i], 0.5 * diameters[j]);
            m = m.min((dist - ri - rj) / (ri + rj));
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::BoxSpecimen;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn grid_check_equals_brute_force() {
        let g = BoxSpecimen {
            l: [30.0; 3],
            cube: true,
        };
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let xs: Vec<[f64; 3]> = (0..300)
            .map(|_| [0, 1, 2].map(|_| 30.0 * rng.random::<f64>()))
            .collect();
        let ds: Vec<f64> = (0..300).map(|_| 0.5 + 1.5 * rng.random::<f64>()).collect();
        let r = check_gaps(&g, &[], &[], &xs, &ds, 0.1);
        let brute = brute_force_min_ratio(&xs, &ds);
        assert!(brute < r.search_ratio);
        assert_eq!(r.min_ratio, Some(brute));
        let (i, j) = r.min_ratio_pair.unwrap();
        let dd = ((xs[i][0] - xs[j][0]).powi(2)
            + (xs[i][1] - xs[j][1]).powi(2)
            + (xs[i][2] - xs[j][2]).powi(2))
        .sqrt();
        assert!(((dd - 0.5 * (ds[i] + ds[j])) / (0.5 * (ds[i] + ds[j])) - brute).abs() < 1e-12);
        // violation and overlap counts by brute force
        let (mut v, mut o) = (0, 0);
        for i in 0..300 {
            for j in 0..i {
                let dd = ((xs[i][0] - xs[j][0]).powi(2)
                    + (xs[i][1] - xs[j][1]).powi(2)
                    + (xs[i][2] - xs[j][2]).powi(2))
                .sqrt();
                let rr = 0.5 * (ds[i] + ds[j]);
                if (dd - rr) / rr < 0.1 * (1.0 - TOL) - TOL {
                    v += 1;
                }
                if dd < rr {
                    o += 1;
                }
            }
        }
        assert_eq!((r.pair_violations, r.overlaps), (v, o));
        assert!(v > 0 && o > 0);
    }
}
