//! Surface nodes: vertices, edges and faces of a specimen, and the 2D triangulation of each
//! face's nodes (spade).
//!
//! # Rule
//!
//! With the surface spacing `h` (default `h = d_0`, option `surface_spacing` in units of
//! `d_0`):
//!
//! 1. a node on every specimen vertex (corner);
//! 2. every edge (a box edge, a cylinder rim) divided into `round(L/h)` equal segments (at
//!    least one; a rim at least 8), nodes at the division points; rim nodes lie on the exact
//!    circle;
//! 3. every face filled by maximal Poisson-disk sampling (Bridson's algorithm, 30 trials per
//!    active node) with minimum distance `h`, grown from the face's boundary nodes, keeping at
//!    least `h/2` from the face's border. A maximal Poisson-disk set has no empty disc of
//!    radius `h`, so triangle edges lie in about `[h, 2h]`, the bounds `[d_0, 2 d_0]` the open
//!    LDPM generator gives its surface mesher;
//! 4. each face's nodes (its boundary nodes included) triangulated in the face's 2D
//!    coordinates with spade (the cylinder mantle unrolled, periodic in the angle), each
//!    triangle oriented counter-clockwise seen from outside.
//!
//! The faces' triangles together close the surface: every triangle edge is shared by exactly
//! two triangles with opposite orientation (tested).

use rand::RngExt;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use ldpm_formats::particles::{NodeKind, SurfaceFace};
use ldpm_formats::vec3::{cross, dot, sub};

use crate::geometry::{Domain2, Geometry};

/// Random stream of the surface nodes of face `f` (added to the face index before
/// [`ldpm_formats::seed::derive`]).
pub const STREAM_SURFACE: u64 = 0x5355_5246_0000_0000;

/// Surface nodes (vertices, then edges, then faces) and the triangulated faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Node positions, mm.
    pub positions: Vec<[f64; 3]>,
    /// Node kinds (`Vertex`, `Edge` or `Face`).
    pub kinds: Vec<NodeKind>,
    /// Faces with node lists and triangles (indices into `positions`).
    pub faces: Vec<SurfaceFace>,
}

impl Surface {
    /// Number of surface nodes.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True without nodes.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// Generates the surface nodes of `geometry` at spacing `h` (mm) and triangulates its faces.
/// Faces are filled in parallel, each from its own random stream, so the result does not
/// depend on the thread count.
pub fn build_surface(geometry: &dyn Geometry, h: f64, seed: u64) -> Surface {
    let layout = geometry.surface_layout(h);
    let mut positions = Vec::new();
    let mut kinds = Vec::new();
    positions.extend_from_slice(&layout.vertices);
    kinds.resize(positions.len(), NodeKind::Vertex);
    let mut edge_ids: Vec<Vec<u32>> = Vec::with_capacity(layout.edges.len());
    for e in &layout.edges {
        let start = positions.len() as u32;
        positions.extend_from_slice(&e.points);
        kinds.resize(positions.len(), NodeKind::Edge);
        edge_ids.push((start..positions.len() as u32).collect());
    }
    // boundary nodes of each face
    let boundary: Vec<Vec<u32>> = layout
        .faces
        .iter()
        .map(|f| {
            let mut ids: Vec<u32> = f.vertices.iter().map(|&v| v as u32).collect();
            for &e in &f.edges {
                ids.extend_from_slice(&edge_ids[e]);
            }
            ids
        })
        .collect();
    let fills: Vec<Vec<[f64; 3]>> = layout
        .faces
        .par_iter()
        .enumerate()
        .map(|(fi, f)| {
            let fixed: Vec<[f64; 2]> = boundary[fi]
                .iter()
                .map(|&i| geometry.face_coords(fi, positions[i as usize]))
                .collect();
            let mut rng = Pcg64Mcg::seed_from_u64(ldpm_formats::seed::derive(
                seed,
                STREAM_SURFACE + fi as u64,
            ));
            poisson_disk(&f.domain, &fixed, h, 0.5 * h, &mut rng)
                .into_iter()
                .map(|uv| geometry.face_point(fi, uv))
                .collect()
        })
        .collect();
    let mut face_nodes: Vec<Vec<u32>> = boundary;
    for (fi, fill) in fills.into_iter().enumerate() {
        let start = positions.len() as u32;
        positions.extend(fill);
        kinds.resize(positions.len(), NodeKind::Face);
        face_nodes[fi].extend(start..positions.len() as u32);
    }
    let faces = layout
        .faces
        .par_iter()
        .enumerate()
        .map(|(fi, f)| SurfaceFace {
            label: f.label.to_string(),
            triangles: triangulate_face(geometry, fi, &face_nodes[fi], &positions),
            nodes: face_nodes[fi].clone(),
        })
        .collect();
    Surface {
        positions,
        kinds,
        faces,
    }
}

/// Triangulates the nodes `ids` (indices into `positions`) of face `face` in its 2D
/// coordinates and orients every triangle counter-clockwise seen from outside.
pub fn triangulate_face(
    geometry: &dyn Geometry,
    face: usize,
    ids: &[u32],
    positions: &[[f64; 3]],
) -> Vec<[u32; 3]> {
    let uv: Vec<[f64; 2]> = ids
        .iter()
        .map(|&i| geometry.face_coords(face, positions[i as usize]))
        .collect();
    let local = match geometry.face_domain(face).period() {
        Some(p) => triangulate_periodic(&uv, p),
        None => triangulate(&uv),
    };
    local
        .into_iter()
        .map(|t| {
            let [a, b, c] = t.map(|k| ids[k]);
            let (pa, pb, pc) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            let n = cross(sub(pb, pa), sub(pc, pa));
            let centroid = [
                (pa[0] + pb[0] + pc[0]) / 3.0,
                (pa[1] + pb[1] + pc[1]) / 3.0,
                (pa[2] + pb[2] + pc[2]) / 3.0,
            ];
            if dot(n, geometry.outward_normal(face, centroid)) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect()
}

#[derive(Debug, Clone, Copy)]
struct V2 {
    p: Point2<f64>,
    id: usize,
}

impl HasPosition for V2 {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.p
    }
}

/// Delaunay triangles of 2D points (indices, counter-clockwise in 2D).
pub fn triangulate(points: &[[f64; 2]]) -> Vec<[usize; 3]> {
    if points.len() < 3 {
        return Vec::new();
    }
    let verts: Vec<V2> = points
        .iter()
        .enumerate()
        .map(|(id, p)| V2 {
            p: Point2::new(p[0], p[1]),
            id,
        })
        .collect();
    let Ok(t) = DelaunayTriangulation::<V2>::bulk_load_stable(verts) else {
        return Vec::new();
    };
    t.inner_faces()
        .map(|f| f.vertices().map(|v| v.data().id))
        .collect()
}

/// Delaunay triangles of points in a strip periodic along u with period `period`: the points
/// near both ends are copied across the seam, the copy is triangulated, and each triangle is
/// kept once (the copy whose centroid lies in `[0, period)`).
pub fn triangulate_periodic(points: &[[f64; 2]], period: f64) -> Vec<[usize; 3]> {
    let n = points.len();
    if n < 3 {
        return Vec::new();
    }
    // mean spacing estimate from the strip area and the node count
    let (mut vmin, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in points {
        vmin = vmin.min(p[1]);
        vmax = vmax.max(p[1]);
    }
    let spacing = ((period * (vmax - vmin).max(1e-12)) / n as f64).sqrt();
    let margin = (8.0 * spacing).min(0.5 * period);
    let mut ext: Vec<[f64; 2]> = Vec::with_capacity(n + n / 4);
    let mut orig: Vec<usize> = Vec::with_capacity(n + n / 4);
    for (i, p) in points.iter().enumerate() {
        let u = p[0].rem_euclid(period);
        ext.push([u, p[1]]);
        orig.push(i);
    }
    for i in 0..n {
        let u = ext[i][0];
        if u < margin {
            ext.push([u + period, points[i][1]]);
            orig.push(i);
        }
        if u >= period - margin {
            ext.push([u - period, points[i][1]]);
            orig.push(i);
        }
    }
    triangulate(&ext)
        .into_iter()
        .filter(|t| {
            let c = (ext[t[0]][0] + ext[t[1]][0] + ext[t[2]][0]) / 3.0;
            (0.0..period).contains(&c)
        })
        .map(|t| t.map(|k| orig[k]))
        .collect()
}

/// Maximal Poisson-disk sampling (Bridson 2007) of `domain` with minimum distance `r`,
/// grown from the `fixed` points (which are kept and not returned); new points keep `margin`
/// from the domain's border. Returns the new points in generation order.
pub fn poisson_disk(
    domain: &Domain2,
    fixed: &[[f64; 2]],
    r: f64,
    margin: f64,
    rng: &mut Pcg64Mcg,
) -> Vec<[f64; 2]> {
    const TRIALS: usize = 30;
    let (lo, hi) = domain.bounds();
    let period = domain.period();
    let cell0 = r / std::f64::consts::SQRT_2;
    let nx = match period {
        Some(p) => ((p / cell0).floor() as usize).max(1),
        None => (((hi[0] - lo[0]) / cell0).ceil() as usize).max(1),
    };
    let ny = (((hi[1] - lo[1]) / cell0).ceil() as usize).max(1);
    let cx = match period {
        Some(p) => p / nx as f64,
        None => cell0,
    };
    let reach_x = (r / cx).ceil() as isize;
    let reach_y = (r / cell0).ceil() as isize;
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(fixed.len() * 4);
    let wrap = |p: [f64; 2]| match period {
        Some(per) => [p[0].rem_euclid(per), p[1]],
        None => p,
    };
    let cell_of = |p: [f64; 2]| -> (usize, usize) {
        let i = (((p[0] - lo[0]) / cx).floor().max(0.0) as usize).min(nx - 1);
        let j = (((p[1] - lo[1]) / cell0).floor().max(0.0) as usize).min(ny - 1);
        (i, j)
    };
    let dist2 = |a: [f64; 2], b: [f64; 2]| {
        let mut dx = (a[0] - b[0]).abs();
        if let Some(per) = period {
            dx = dx.min(per - dx);
        }
        dx * dx + (a[1] - b[1]).powi(2)
    };
    let insert = |p: [f64; 2], pts: &mut Vec<[f64; 2]>, cells: &mut Vec<Vec<u32>>| {
        let (i, j) = cell_of(p);
        cells[i + nx * j].push(pts.len() as u32);
        pts.push(p);
    };
    for &p in fixed {
        insert(wrap(p), &mut pts, &mut cells);
    }
    let far = |p: [f64; 2], pts: &Vec<[f64; 2]>, cells: &Vec<Vec<u32>>| -> bool {
        let (i, j) = cell_of(p);
        let xs: Vec<usize> = if period.is_some() && (2 * reach_x + 1) as usize >= nx {
            (0..nx).collect()
        } else {
            (-reach_x..=reach_x)
                .filter_map(|d| {
                    let k = i as isize + d;
                    if period.is_some() {
                        Some(k.rem_euclid(nx as isize) as usize)
                    } else if k >= 0 && (k as usize) < nx {
                        Some(k as usize)
                    } else {
                        None
                    }
                })
                .collect()
        };
        for dy in -reach_y..=reach_y {
            let jj = j as isize + dy;
            if jj < 0 || jj as usize >= ny {
                continue;
            }
            for &ii in &xs {
                for &q in &cells[ii + nx * jj as usize] {
                    if dist2(p, pts[q as usize]) < r * r {
                        return false;
                    }
                }
            }
        }
        true
    };
    let mut active: Vec<u32> = (0..pts.len() as u32).collect();
    if active.is_empty() {
        // no boundary nodes: start from a random accepted point
        for _ in 0..1000 {
            let p = [
                lo[0] + (hi[0] - lo[0]) * rng.random::<f64>(),
                lo[1] + (hi[1] - lo[1]) * rng.random::<f64>(),
            ];
            if domain.accepts(p, margin) {
                insert(wrap(p), &mut pts, &mut cells);
                active.push(0);
                break;
            }
        }
    }
    let nfixed = fixed.len();
    while !active.is_empty() {
        let k = rng.random_range(0..active.len());
        let base = pts[active[k] as usize];
        let mut found = false;
        for _ in 0..TRIALS {
            let theta = std::f64::consts::TAU * rng.random::<f64>();
            let rho = r * (1.0 + 3.0 * rng.random::<f64>()).sqrt();
            let p = [base[0] + rho * theta.cos(), base[1] + rho * theta.sin()];
            if !domain.accepts(p, margin) {
                continue;
            }
            let p = wrap(p);
            if far(p, &pts, &cells) {
                active.push(pts.len() as u32);
                insert(p, &mut pts, &mut cells);
                found = true;
                break;
            }
        }
        if !found {
            active.swap_remove(k);
        }
    }
    pts.split_off(nfixed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poisson_disk_is_maximal_and_respects_spacing() {
        let d = Domain2::Rect { a: 60.0, b: 40.0 };
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let fixed = [[0.0, 0.0], [60.0, 0.0], [0.0, 40.0], [60.0, 40.0]];
        let pts = poisson_disk(&d, &fixed, 4.0, 2.0, &mut rng);
        let all: Vec<[f64; 2]> = fixed.iter().copied().chain(pts.iter().copied()).collect();
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert!((a[0] - b[0]).hypot(a[1] - b[1]) >= 4.0 - 1e-12);
            }
        }
        for p in &pts {
            assert!(d.accepts(*p, 2.0));
        }
        // maximality: no grid probe inside the margin is farther than 2r from every point
        let mut worst: f64 = 0.0;
        for i in 0..=56 {
            for j in 0..=36 {
                let q = [2.0 + i as f64, 2.0 + j as f64];
                let m = all
                    .iter()
                    .map(|p| (p[0] - q[0]).hypot(p[1] - q[1]))
                    .fold(f64::INFINITY, f64::min);
                worst = worst.max(m);
            }
        }
        assert!(worst < 2.0 * 4.0, "largest hole radius {worst}");
        // about 0.7 nodes per r² for a saturated disc packing
        let density = all.len() as f64 / (60.0 * 40.0 / 16.0);
        assert!(density > 0.5 && density < 0.95, "density {density}");
    }

    #[test]
    fn periodic_strip_wraps() {
        let d = Domain2::Strip {
            period: 50.0,
            height: 20.0,
        };
        let fixed: Vec<[f64; 2]> = (0..10)
            .flat_map(|k| [[5.0 * k as f64, 0.0], [5.0 * k as f64, 20.0]])
            .collect();
        let mut rng = Pcg64Mcg::seed_from_u64(4);
        let pts = poisson_disk(&d, &fixed, 5.0, 2.5, &mut rng);
        let all: Vec<[f64; 2]> = fixed.iter().copied().chain(pts).collect();
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                let dx = (a[0] - b[0]).abs();
                let dx = dx.min(50.0 - dx);
                assert!(dx.hypot(a[1] - b[1]) >= 5.0 - 1e-9, "{a:?} {b:?}");
            }
        }
        let tris = triangulate_periodic(&all, 50.0);
        // Euler characteristic of an annulus: V − E + F = 0 with every interior edge shared
        let mut edges = std::collections::HashMap::new();
        for t in &tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        let boundary = edges.values().filter(|&&c| c == 1).count();
        assert!(edges.values().all(|&c| c == 1 || c == 2));
        assert_eq!(boundary, 20, "the two rims of 10 segments each");
        let v = all.len() as i64;
        assert_eq!(v - edges.len() as i64 + tris.len() as i64, 0);
    }
}
