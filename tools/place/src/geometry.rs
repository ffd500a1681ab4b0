//! Specimen geometries behind one trait.
//!
//! A shape is one type implementing [`Geometry`]: inside test with clearance (through the
//! distance to the surface), volume, bounding box, and labelled faces with 2D coordinates
//! (for surface nodes and their triangulation). [`BoxSpecimen`] covers the cube and the prism,
//! [`CylinderSpecimen`] the cylinder with axis z. The bounding box starts at the origin
//! (DESIGN.md "Units and axes"); lengths are in mm.

use ldpm_formats::particles::Specimen;

// The layout types a geometry returns live beside the trait, so `surface` (which builds
// the nodes from a layout) depends on `geometry` and not the other way round.

/// A 2D parameter domain of a face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Domain2 {
    /// `[0, a] × [0, b]`.
    Rect {
        /// Extent along u, mm.
        a: f64,
        /// Extent along v, mm.
        b: f64,
    },
    /// Disc of radius `r` centred at `(cx, cy)`.
    Disc {
        /// Centre u, mm.
        cx: f64,
        /// Centre v, mm.
        cy: f64,
        /// Radius, mm.
        r: f64,
    },
    /// Strip `[0, period) × [0, height]`, periodic in u (the unrolled cylinder mantle).
    Strip {
        /// Period along u (the circumference), mm.
        period: f64,
        /// Extent along v (the height), mm.
        height: f64,
    },
}

impl Domain2 {
    /// Bounding box `(lo, hi)` of the domain.
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        match *self {
            Domain2::Rect { a, b } => ([0.0, 0.0], [a, b]),
            Domain2::Disc { cx, cy, r } => ([cx - r, cy - r], [cx + r, cy + r]),
            Domain2::Strip { period, height } => ([0.0, 0.0], [period, height]),
        }
    }

    /// The period along u, if any.
    pub fn period(&self) -> Option<f64> {
        match *self {
            Domain2::Strip { period, .. } => Some(period),
            _ => None,
        }
    }

    /// True when `p` lies inside the domain at least `margin` away from its border.
    pub fn accepts(&self, p: [f64; 2], margin: f64) -> bool {
        match *self {
            Domain2::Rect { a, b } => {
                p[0] >= margin && p[0] <= a - margin && p[1] >= margin && p[1] <= b - margin
            }
            Domain2::Disc { cx, cy, r } => {
                let rr = r - margin;
                rr > 0.0 && (p[0] - cx).powi(2) + (p[1] - cy).powi(2) <= rr * rr
            }
            Domain2::Strip { height, .. } => p[1] >= margin && p[1] <= height - margin,
        }
    }

    /// Area of the domain, mm².
    pub fn area(&self) -> f64 {
        match *self {
            Domain2::Rect { a, b } => a * b,
            Domain2::Disc { r, .. } => std::f64::consts::PI * r * r,
            Domain2::Strip { period, height } => period * height,
        }
    }
}

/// The nodes of one specimen edge (interior division points; end vertices are separate).
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeNodes {
    /// Positions of the edge's nodes, mm (its end vertices excluded).
    pub points: Vec<[f64; 3]>,
}

/// One face of the layout: label, parameter domain, and the vertices and edges bounding it.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceLayout {
    /// Face label (`x-` … `z+`, `side`).
    pub label: &'static str,
    /// Parameter domain of the face.
    pub domain: Domain2,
    /// Indices of the layout's vertices on this face.
    pub vertices: Vec<usize>,
    /// Indices of the layout's edges on this face.
    pub edges: Vec<usize>,
}

/// What a geometry provides for its surface: vertices, edge nodes and faces.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceLayout {
    /// Vertex positions, mm.
    pub vertices: Vec<[f64; 3]>,
    /// Edges with their nodes.
    pub edges: Vec<EdgeNodes>,
    /// Faces.
    pub faces: Vec<FaceLayout>,
}

/// A specimen shape.
pub trait Geometry: std::fmt::Debug + Send + Sync {
    /// The specimen description stored in the artifact.
    fn specimen(&self) -> Specimen;
    /// Short human description, e.g. `cube 150 mm`.
    fn describe(&self) -> String;
    /// Extents of the bounding box `[lx, ly, lz]`, mm (the box starts at the origin).
    fn bbox(&self) -> [f64; 3];
    /// Volume, mm³.
    fn volume(&self) -> f64;
    /// The diameter of the largest sphere that fits inside, mm.
    fn inscribed_diameter(&self) -> f64;
    /// Distance from `x` to the surface, positive inside and negative outside, mm. Exact
    /// inside (the quantity the clearance tests use).
    fn signed_distance(&self, x: [f64; 3]) -> f64;
    /// True when `x` lies inside with at least `clearance` (mm) to the surface.
    fn contains(&self, x: [f64; 3], clearance: f64) -> bool {
        self.signed_distance(x) >= clearance
    }
    /// A box `(lo, hi)` that contains every point with `clearance` to the surface; uniform
    /// samples in it, filtered with [`Geometry::contains`], are uniform in that region.
    fn sampling_box(&self, clearance: f64) -> ([f64; 3], [f64; 3]) {
        let b = self.bbox();
        (
            [clearance; 3],
            [b[0] - clearance, b[1] - clearance, b[2] - clearance],
        )
    }
    /// The x-interval of the points `(x, y, z)` with [`Geometry::signed_distance`] ≥
    /// `margin` (`margin` may be negative), or `None` when there is none. Shapes are convex,
    /// so the set is one interval.
    fn row_interval(&self, y: f64, z: f64, margin: f64) -> Option<(f64, f64)>;
    /// Face labels, in face order.
    fn face_labels(&self) -> Vec<&'static str>;
    /// Area of face `face`, mm² (of the true surface; a cylinder's triangulation covers a
    /// little less).
    fn face_area(&self, face: usize) -> f64 {
        self.face_domain(face).area()
    }
    /// The 2D parameter domain of face `face`.
    fn face_domain(&self, face: usize) -> Domain2;
    /// 2D coordinates of a point of face `face`.
    fn face_coords(&self, face: usize, x: [f64; 3]) -> [f64; 2];
    /// The point of face `face` at 2D coordinates `uv` (inverse of `face_coords`).
    fn face_point(&self, face: usize, uv: [f64; 2]) -> [f64; 3];
    /// Outward unit normal of face `face` at (or near) `x`.
    fn outward_normal(&self, face: usize, x: [f64; 3]) -> [f64; 3];
    /// The faces `x` lies on, within `tol` (mm); empty when `x` is not on the surface.
    fn faces_at(&self, x: [f64; 3], tol: f64) -> Vec<usize>;
    /// Vertices, edge nodes at spacing `h` (mm) and faces for the surface nodes.
    fn surface_layout(&self, h: f64) -> SurfaceLayout;
}

/// Builds the geometry of a specimen description.
pub fn from_specimen(s: &Specimen) -> Result<Box<dyn Geometry>, String> {
    let check = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(format!(
                "specimen.{name} = {v} mm must be a positive length"
            ))
        }
    };
    match *s {
        Specimen::Cube { edge } => {
            check("edge", edge)?;
            Ok(Box::new(BoxSpecimen {
                l: [edge; 3],
                cube: true,
            }))
        }
        Specimen::Prism { lx, ly, lz } => {
            check("lx", lx)?;
            check("ly", ly)?;
            check("lz", lz)?;
            Ok(Box::new(BoxSpecimen {
                l: [lx, ly, lz],
                cube: false,
            }))
        }
        Specimen::Cylinder { diameter, height } => {
            check("diameter", diameter)?;
            check("height", height)?;
            Ok(Box::new(CylinderSpecimen {
                r: 0.5 * diameter,
                h: height,
            }))
        }
    }
}

/// A rectangular box `[0, lx] × [0, ly] × [0, lz]` (cube or prism).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxSpecimen {
    /// Extents, mm.
    pub l: [f64; 3],
    /// Stored as a cube (all extents equal).
    pub cube: bool,
}

const BOX_LABELS: [&str; 6] = ["x-", "x+", "y-", "y+", "z-", "z+"];

impl BoxSpecimen {
    /// `(axis, side)` of face `f` (face order `x-, x+, y-, y+, z-, z+`).
    fn face_axis(f: usize) -> (usize, usize) {
        (f / 2, f % 2)
    }
}

fn round_segments(len: f64, h: f64, min: usize) -> usize {
    ((len / h).round() as usize).max(min)
}

impl Geometry for BoxSpecimen {
    fn specimen(&self) -> Specimen {
        if self.cube {
            Specimen::Cube { edge: self.l[0] }
        } else {
            Specimen::Prism {
                lx: self.l[0],
                ly: self.l[1],
                lz: self.l[2],
            }
        }
    }

    fn describe(&self) -> String {
        if self.cube {
            format!("cube {} mm", self.l[0])
        } else {
            format!("prism {} × {} × {} mm", self.l[0], self.l[1], self.l[2])
        }
    }

    fn bbox(&self) -> [f64; 3] {
        self.l
    }

    fn volume(&self) -> f64 {
        self.l[0] * self.l[1] * self.l[2]
    }

    fn inscribed_diameter(&self) -> f64 {
        self.l[0].min(self.l[1]).min(self.l[2])
    }

    fn signed_distance(&self, x: [f64; 3]) -> f64 {
        let mut d = f64::INFINITY;
        for a in 0..3 {
            d = d.min(x[a]).min(self.l[a] - x[a]);
        }
        d
    }

    fn row_interval(&self, y: f64, z: f64, margin: f64) -> Option<(f64, f64)> {
        let l = self.l;
        let ok = y >= margin && y <= l[1] - margin && z >= margin && z <= l[2] - margin;
        (ok && margin <= l[0] - margin).then_some((margin, l[0] - margin))
    }

    fn face_labels(&self) -> Vec<&'static str> {
        BOX_LABELS.to_vec()
    }

    fn face_domain(&self, face: usize) -> Domain2 {
        let (a, _) = Self::face_axis(face);
        Domain2::Rect {
            a: self.l[(a + 1) % 3],
            b: self.l[(a + 2) % 3],
        }
    }

    fn face_coords(&self, face: usize, x: [f64; 3]) -> [f64; 2] {
        let (a, _) = Self::face_axis(face);
        [x[(a + 1) % 3], x[(a + 2) % 3]]
    }

    fn face_point(&self, face: usize, uv: [f64; 2]) -> [f64; 3] {
        let (a, s) = Self::face_axis(face);
        let mut x = [0.0; 3];
        x[a] = if s == 1 { self.l[a] } else { 0.0 };
        x[(a + 1) % 3] = uv[0];
        x[(a + 2) % 3] = uv[1];
        x
    }

    fn outward_normal(&self, face: usize, _x: [f64; 3]) -> [f64; 3] {
        let (a, s) = Self::face_axis(face);
        let mut n = [0.0; 3];
        n[a] = if s == 1 { 1.0 } else { -1.0 };
        n
    }

    fn faces_at(&self, x: [f64; 3], tol: f64) -> Vec<usize> {
        let inside = (0..3).all(|a| x[a] >= -tol && x[a] <= self.l[a] + tol);
        if !inside {
            return Vec::new();
        }
        (0..6)
            .filter(|&f| {
                let (a, s) = Self::face_axis(f);
                let plane = if s == 1 { self.l[a] } else { 0.0 };
                (x[a] - plane).abs() <= tol
            })
            .collect()
    }

    fn surface_layout(&self, h: f64) -> SurfaceLayout {
        let l = self.l;
        // corner c = i + 2 j + 4 k at (i lx, j ly, k lz)
        let corner = |c: usize| {
            [
                (c & 1) as f64 * l[0],
                ((c >> 1) & 1) as f64 * l[1],
                ((c >> 2) & 1) as f64 * l[2],
            ]
        };
        let vertices: Vec<[f64; 3]> = (0..8).map(corner).collect();
        // 12 edges: for axis a, the two other bits select the edge
        let mut edges = Vec::with_capacity(12);
        let mut edge_desc: Vec<(usize, usize)> = Vec::with_capacity(12); // (axis, start corner)
        for a in 0..3 {
            let n = round_segments(l[a], h, 1);
            for other in 0..4usize {
                let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                let start = ((other & 1) << b) | (((other >> 1) & 1) << c);
                let p0 = corner(start);
                let points = (1..n)
                    .map(|m| {
                        let mut p = p0;
                        p[a] = l[a] * m as f64 / n as f64;
                        p
                    })
                    .collect();
                edges.push(EdgeNodes { points });
                edge_desc.push((a, start));
            }
        }
        let faces = (0..6)
            .map(|f| {
                let (a, s) = Self::face_axis(f);
                let vs: Vec<usize> = (0..8).filter(|&c| (c >> a) & 1 == s).collect();
                let es: Vec<usize> = edge_desc
                    .iter()
                    .enumerate()
                    .filter(|(_, (ea, start))| *ea != a && (start >> a) & 1 == s)
                    .map(|(i, _)| i)
                    .collect();
                FaceLayout {
                    label: BOX_LABELS[f],
                    domain: self.face_domain(f),
                    vertices: vs,
                    edges: es,
                }
            })
            .collect();
        SurfaceLayout {
            vertices,
            edges,
            faces,
        }
    }
}

/// A circular cylinder with axis z, radius `r` centred at `(r, r)`, from `z = 0` to `z = h`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderSpecimen {
    /// Radius, mm.
    pub r: f64,
    /// Height, mm.
    pub h: f64,
}

const CYL_LABELS: [&str; 3] = ["z-", "z+", "side"];

impl CylinderSpecimen {
    fn radial(&self, x: [f64; 3]) -> (f64, f64) {
        let (dx, dy) = (x[0] - self.r, x[1] - self.r);
        (dx.hypot(dy), dy.atan2(dx).rem_euclid(std::f64::consts::TAU))
    }
}

impl Geometry for CylinderSpecimen {
    fn specimen(&self) -> Specimen {
        Specimen::Cylinder {
            diameter: 2.0 * self.r,
            height: self.h,
        }
    }

    fn describe(&self) -> String {
        format!("cylinder {} × {} mm", 2.0 * self.r, self.h)
    }

    fn bbox(&self) -> [f64; 3] {
        [2.0 * self.r, 2.0 * self.r, self.h]
    }

    fn volume(&self) -> f64 {
        std::f64::consts::PI * self.r * self.r * self.h
    }

    fn inscribed_diameter(&self) -> f64 {
        (2.0 * self.r).min(self.h)
    }

    fn signed_distance(&self, x: [f64; 3]) -> f64 {
        let (rho, _) = self.radial(x);
        (self.r - rho).min(x[2]).min(self.h - x[2])
    }

    fn row_interval(&self, y: f64, z: f64, margin: f64) -> Option<(f64, f64)> {
        if z < margin || z > self.h - margin {
            return None;
        }
        let rr = self.r - margin;
        let dy = y - self.r;
        if rr < 0.0 || dy.abs() > rr {
            return None;
        }
        let w = (rr * rr - dy * dy).sqrt();
        Some((self.r - w, self.r + w))
    }

    fn face_labels(&self) -> Vec<&'static str> {
        CYL_LABELS.to_vec()
    }

    fn face_domain(&self, face: usize) -> Domain2 {
        match face {
            0 | 1 => Domain2::Disc {
                cx: self.r,
                cy: self.r,
                r: self.r,
            },
            _ => Domain2::Strip {
                period: std::f64::consts::TAU * self.r,
                height: self.h,
            },
        }
    }

    fn face_coords(&self, face: usize, x: [f64; 3]) -> [f64; 2] {
        match face {
            0 | 1 => [x[0], x[1]],
            _ => {
                let (_, theta) = self.radial(x);
                [self.r * theta, x[2]]
            }
        }
    }

    fn face_point(&self, face: usize, uv: [f64; 2]) -> [f64; 3] {
        match face {
            0 => [uv[0], uv[1], 0.0],
            1 => [uv[0], uv[1], self.h],
            _ => {
                let t = uv[0] / self.r;
                [self.r + self.r * t.cos(), self.r + self.r * t.sin(), uv[1]]
            }
        }
    }

    fn outward_normal(&self, face: usize, x: [f64; 3]) -> [f64; 3] {
        match face {
            0 => [0.0, 0.0, -1.0],
            1 => [0.0, 0.0, 1.0],
            _ => {
                let (dx, dy) = (x[0] - self.r, x[1] - self.r);
                let n = dx.hypot(dy).max(f64::MIN_POSITIVE);
                [dx / n, dy / n, 0.0]
            }
        }
    }

    fn faces_at(&self, x: [f64; 3], tol: f64) -> Vec<usize> {
        let (rho, _) = self.radial(x);
        if rho > self.r + tol || x[2] < -tol || x[2] > self.h + tol {
            return Vec::new();
        }
        let mut out = Vec::new();
        if x[2].abs() <= tol {
            out.push(0);
        }
        if (x[2] - self.h).abs() <= tol {
            out.push(1);
        }
        if (rho - self.r).abs() <= tol {
            out.push(2);
        }
        out
    }

    fn surface_layout(&self, h: f64) -> SurfaceLayout {
        let n = round_segments(std::f64::consts::TAU * self.r, h, 8);
        let rim = |z: f64| EdgeNodes {
            points: (0..n)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / n as f64;
                    [self.r + self.r * t.cos(), self.r + self.r * t.sin(), z]
                })
                .collect(),
        };
        SurfaceLayout {
            vertices: Vec::new(),
            edges: vec![rim(0.0), rim(self.h)],
            faces: vec![
                FaceLayout {
                    label: CYL_LABELS[0],
                    domain: self.face_domain(0),
                    vertices: Vec::new(),
                    edges: vec![0],
                },
                FaceLayout {
                    label: CYL_LABELS[1],
                    domain: self.face_domain(1),
                    vertices: Vec::new(),
                    edges: vec![1],
                },
                FaceLayout {
                    label: CYL_LABELS[2],
                    domain: self.face_domain(2),
                    vertices: Vec::new(),
                    edges: vec![0, 1],
                },
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::build_surface;
    use ldpm_formats::particles::NodeKind;
    use std::collections::HashMap;

    fn closed_and_outward(g: &dyn Geometry, h: f64) -> (crate::surface::Surface, f64) {
        let s = build_surface(g, h, 7);
        // every directed edge appears once and its reverse once
        let mut dir: HashMap<(u32, u32), usize> = HashMap::new();
        let mut vol6 = 0.0;
        for f in &s.faces {
            for t in &f.triangles {
                for k in 0..3 {
                    *dir.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
                }
                let [a, b, c] = t.map(|i| s.positions[i as usize]);
                vol6 += ldpm_formats::vec3::dot(a, ldpm_formats::vec3::cross(b, c));
            }
        }
        for (&(a, b), &c) in &dir {
            assert_eq!(c, 1, "directed edge {a}->{b} used {c} times");
            assert_eq!(dir.get(&(b, a)), Some(&1), "edge {a}-{b} is a border");
        }
        (s, vol6 / 6.0)
    }

    #[test]
    fn box_surface_is_closed_outward_and_on_the_surface() {
        let g = BoxSpecimen {
            l: [40.0, 30.0, 50.0],
            cube: false,
        };
        let (s, vol) = closed_and_outward(&g, 4.0);
        assert!((vol - g.volume()).abs() < 1e-6 * g.volume(), "vol {vol}");
        assert_eq!(
            s.kinds.iter().filter(|k| **k == NodeKind::Vertex).count(),
            8
        );
        // node order: vertices, edges, faces
        assert!(s.kinds.windows(2).all(|w| (w[0] as u8) <= (w[1] as u8)));
        for (p, k) in s.positions.iter().zip(&s.kinds) {
            assert!(g.signed_distance(*p).abs() < 1e-9, "{p:?} off the surface");
            let n = g.faces_at(*p, 1e-9).len();
            match k {
                NodeKind::Vertex => assert_eq!(n, 3),
                NodeKind::Edge => assert_eq!(n, 2),
                _ => assert_eq!(n, 1),
            }
        }
        // minimum distance between face nodes is h
        for f in &s.faces {
            let pts: Vec<_> = f
                .nodes
                .iter()
                .filter(|&&i| s.kinds[i as usize] == NodeKind::Face)
                .map(|&i| s.positions[i as usize])
                .collect();
            for (i, a) in pts.iter().enumerate() {
                for b in &pts[i + 1..] {
                    let d = ldpm_formats::vec3::sub(*a, *b);
                    assert!(ldpm_formats::vec3::dot(d, d).sqrt() >= 4.0 - 1e-9);
                }
            }
        }
    }

    #[test]
    fn cylinder_surface_is_closed_outward_and_exactly_on_the_circle() {
        let g = CylinderSpecimen { r: 25.0, h: 60.0 };
        let (s, vol) = closed_and_outward(&g, 4.0);
        // the polygonal hull is a little smaller than the cylinder
        assert!(vol < g.volume() && vol > 0.98 * g.volume(), "vol {vol}");
        for (p, k) in s.positions.iter().zip(&s.kinds) {
            let rho = (p[0] - 25.0).hypot(p[1] - 25.0);
            let on_cap = p[2] == 0.0 || p[2] == 60.0;
            assert!(on_cap || (rho - 25.0).abs() < 1e-12, "{p:?}");
            if *k == NodeKind::Edge {
                assert!((rho - 25.0).abs() < 1e-12 && on_cap);
            }
            assert!(rho <= 25.0 + 1e-12);
        }
        assert_eq!(
            s.kinds.iter().filter(|k| **k == NodeKind::Vertex).count(),
            0
        );
        assert_eq!(
            s.faces.iter().map(|f| f.label.as_str()).collect::<Vec<_>>(),
            ["z-", "z+", "side"]
        );
    }

    #[test]
    fn row_interval_matches_signed_distance() {
        use rand::{RngExt, SeedableRng};
        let shapes: [Box<dyn Geometry>; 2] = [
            Box::new(CylinderSpecimen { r: 20.0, h: 30.0 }),
            Box::new(BoxSpecimen {
                l: [30.0, 20.0, 25.0],
                cube: false,
            }),
        ];
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2);
        for g in &shapes {
            for _ in 0..20_000 {
                let x = [0, 1, 2].map(|_| -5.0 + 50.0 * rng.random::<f64>());
                let m = -3.0 + 8.0 * rng.random::<f64>();
                let inside = g.signed_distance(x) >= m;
                let by_row = g
                    .row_interval(x[1], x[2], m)
                    .is_some_and(|(a, b)| x[0] >= a && x[0] <= b);
                if inside != by_row {
                    // only exactly on the border may rounding disagree
                    assert!((g.signed_distance(x) - m).abs() < 1e-9, "{x:?} {m}");
                }
            }
        }
    }

    #[test]
    fn signed_distance_and_sampling_box() {
        let c = CylinderSpecimen { r: 75.0, h: 300.0 };
        assert!((c.signed_distance([75.0, 75.0, 150.0]) - 75.0).abs() < 1e-12);
        assert!((c.signed_distance([145.0, 75.0, 150.0]) - 5.0).abs() < 1e-12);
        assert!(c.signed_distance([1.0, 1.0, 150.0]) < 0.0);
        let (lo, hi) = c.sampling_box(10.0);
        assert_eq!(lo, [10.0; 3]);
        assert_eq!(hi, [140.0, 140.0, 290.0]);
        let b = BoxSpecimen {
            l: [400.0, 100.0, 100.0],
            cube: false,
        };
        assert_eq!(b.inscribed_diameter(), 100.0);
        assert!((b.signed_distance([200.0, 3.0, 50.0]) - 3.0).abs() < 1e-12);
        assert!(from_specimen(&Specimen::Cube { edge: -1.0 }).is_err());
    }
}
