//! The LDPM construction of one tet (`ldpm-reference.md` §5.2–§5.4): its edge, face and tet
//! points and its 12 facets (triangle, normals, areas, sub-volumes). It lives here, beside
//! the `.tess` format, because both the tessellator (`tessellate`, which builds cells from
//! it) and the solver (`ldpm-run`, which draws the facets of its snapshots) need the same
//! construction bit for bit; the derivation is in `tessellate`'s `ldpm` module docs.

use std::sync::OnceLock;

use rayon::prelude::*;

use crate::vec3::{add, cross, det6, dot, norm, scale, sub};

/// Local vertex pairs of the six tet edges, in the reference order.
pub const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// The 12 facets: `(edge index into EDGES, vertex opposite the face used)` (§5.3).
pub const FACETS: [(usize, usize); 12] = [
    (0, 2),
    (0, 3),
    (1, 1),
    (1, 3),
    (2, 1),
    (2, 2),
    (3, 0),
    (3, 3),
    (4, 0),
    (4, 2),
    (5, 0),
    (5, 1),
];

/// The construction points of one tet: `e[edge]` (order of [`EDGES`]), `f[k]` (face
/// opposite local vertex `k`) and the tet point `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetPoints {
    /// Edge points.
    pub e: [[f64; 3]; 6],
    /// Face points.
    pub f: [[f64; 3]; 4],
    /// Tet point.
    pub t: [f64; 3],
    /// Which points were pulled inside their face or tet ([`REPAIR_MARGIN`]): bit `k` for
    /// the face point `f[k]`, bit 4 for the tet point; 0 for a regular tet.
    pub repaired: u8,
}

/// Smallest barycentric coordinate a face point may have in its face, and the tet point in
/// its tet. Points of the reference construction (§5.2) that fall closer to the boundary
/// of their face or tet, or outside it, are moved toward the centroid until every
/// coordinate reaches this margin. This happens only on thin tets (four surface nodes on a
/// curved face, whose thickness is about h²/8R): there the construction puts `Q_v` past
/// `F_v` because `|x_v − F_v| < r_v`, and the tet point leaves the tet, which would give
/// facets whose normal opposes the edge and negative sub-volumes. With both points inside,
/// all 24 sub-tets `(x_v, E, F, T)` have positive volume (each is a triangle of a face
/// with apex `T`), so no facet can be inverted. Regular tets are left bit-identical.
pub const REPAIR_MARGIN: f64 = 0.01;

/// Moves `p` (barycentric coordinates `lam` in a simplex with centroid `c`, coordinates
/// summing to one) along the line to `c` until every coordinate is at least
/// [`REPAIR_MARGIN`]; returns `None` when no move is needed.
#[inline]
fn pull_inside<const N: usize>(p: &[f64; 3], lam: &[f64; N], c: &[f64; 3]) -> Option<[f64; 3]> {
    let centre = 1.0 / N as f64;
    let mut s: f64 = 0.0;
    for &l in lam {
        if !(l >= REPAIR_MARGIN) {
            // l(s) = l + s (1/N − l) reaches the margin at s
            let si = if l.is_finite() {
                (REPAIR_MARGIN - l) / (centre - l)
            } else {
                1.0
            };
            s = s.max(si.min(1.0));
        }
    }
    (s > 0.0).then(|| add(*p, scale(sub(*c, *p), s)))
}

/// Edge point between nodes `i` and `j` (the formula of §5.2, evaluated with `i < j`).
#[inline]
pub fn edge_point(xi: &[f64; 3], ri: f64, xj: &[f64; 3], rj: f64) -> [f64; 3] {
    let d = sub(*xi, *xj);
    let l = norm(d);
    let g = l - ri - rj;
    add(*xj, scale(d, (rj + 0.5 * g) / l))
}

/// The point halfway between `from` and the surface of the particle `(x, r)`, on the line
/// from `from` to `x`.
#[inline]
fn halfway_to_surface(from: &[f64; 3], x: &[f64; 3], r: f64) -> [f64; 3] {
    let d = sub(*x, *from);
    let l = norm(d);
    add(*from, scale(d, 0.5 * (l - r) / l))
}

/// Construction points of the tet with global vertex ids `v`, positions `x` and radii `r`.
pub fn tet_points(v: [u32; 4], x: [[f64; 3]; 4], r: [f64; 4]) -> TetPoints {
    let mut e = [[0.0; 3]; 6];
    for (k, &(a, b)) in EDGES.iter().enumerate() {
        // canonical order: lower global index first
        let (i, j) = if v[a] < v[b] { (a, b) } else { (b, a) };
        e[k] = edge_point(&x[i], r[i], &x[j], r[j]);
    }
    /// Index into EDGES of the edge between local vertices a and b.
    const EDGE_INDEX: [[usize; 4]; 4] = [[9, 0, 1, 2], [0, 9, 3, 4], [1, 3, 9, 5], [2, 4, 5, 9]];
    let mut f = [[0.0; 3]; 4];
    let mut repaired = 0u8;
    for (k, fk) in f.iter_mut().enumerate() {
        // the face's vertices in increasing global index
        let mut face = [(k + 1) % 4, (k + 2) % 4, (k + 3) % 4];
        if v[face[0]] > v[face[1]] {
            face.swap(0, 1);
        }
        if v[face[1]] > v[face[2]] {
            face.swap(1, 2);
        }
        if v[face[0]] > v[face[1]] {
            face.swap(0, 1);
        }
        let mut acc = [0.0; 3];
        for (s, &vv) in face.iter().enumerate() {
            let (o1, o2) = match s {
                0 => (face[1], face[2]),
                1 => (face[0], face[2]),
                _ => (face[0], face[1]),
            };
            let p = halfway_to_surface(&e[EDGE_INDEX[o1][o2]], &x[vv], r[vv]);
            acc = add(acc, p);
        }
        *fk = scale(acc, 1.0 / 3.0);
        let (a, b, c) = (&x[face[0]], &x[face[1]], &x[face[2]]);
        let nn = cross(sub(*b, *a), sub(*c, *a));
        let n2 = dot(nn, nn);
        let lam = [
            dot(cross(sub(*c, *b), sub(*fk, *b)), nn) / n2,
            dot(cross(sub(*a, *c), sub(*fk, *c)), nn) / n2,
            dot(cross(sub(*b, *a), sub(*fk, *a)), nn) / n2,
        ];
        let centroid = scale(add(add(*a, *b), *c), 1.0 / 3.0);
        if let Some(p) = pull_inside(fk, &lam, &centroid) {
            *fk = p;
            repaired |= 1 << k;
        }
    }
    let mut acc = [0.0; 3];
    for q in 0..4 {
        acc = add(acc, halfway_to_surface(&f[q], &x[q], r[q]));
    }
    let mut t = scale(acc, 0.25);
    // barycentric coordinates of t: volume of the tet with vertex q replaced by t
    let det = |p: [&[f64; 3]; 4]| det6(p[0], p[1], p[2], p[3]);
    let vol = det([&x[0], &x[1], &x[2], &x[3]]);
    let lam: [f64; 4] = std::array::from_fn(|q| {
        let mut p = [&x[0], &x[1], &x[2], &x[3]];
        p[q] = &t;
        det(p) / vol
    });
    let centroid = scale(add(add(x[0], x[1]), add(x[2], x[3])), 0.25);
    if let Some(p) = pull_inside(&t, &lam, &centroid) {
        t = p;
        repaired |= 1 << 4;
    }
    TetPoints { e, f, t, repaired }
}

/// Orientation signs of the 12 facets on a positively oriented tet, from the barycentric
/// construction (edge midpoints, face centroids, centroid) on the unit corner tet:
/// `normal[f]`: sign of `((F − T) × (E − T)) · (x_b − x_a)` (edge (a, b), a < b locally);
/// `sub[f][s]`: sign of `det[T − x, F − x, E − x]` for the apex `x` = the edge's vertex `s`.
struct Signs {
    normal: [f64; 12],
    sub: [[f64; 2]; 12],
}

fn signs() -> &'static Signs {
    static S: OnceLock<Signs> = OnceLock::new();
    S.get_or_init(|| {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mid = |a: usize, b: usize| scale(add(x[a], x[b]), 0.5);
        let t = [0.25; 3];
        let mut normal = [0.0; 12];
        let mut subs = [[0.0; 2]; 12];
        for (fi, &(ei, k)) in FACETS.iter().enumerate() {
            let (a, b) = EDGES[ei];
            let face: Vec<usize> = (0..4).filter(|&q| q != k).collect();
            let fc = scale(add(add(x[face[0]], x[face[1]]), x[face[2]]), 1.0 / 3.0);
            let e = mid(a, b);
            let nr = cross(sub(fc, t), sub(e, t));
            normal[fi] = dot(nr, sub(x[b], x[a])).signum();
            for (s, &apex) in [a, b].iter().enumerate() {
                let d = dot(sub(t, x[apex]), cross(sub(fc, x[apex]), sub(e, x[apex])));
                subs[fi][s] = d.signum();
            }
        }
        Signs { normal, sub: subs }
    })
}

/// The sign of sub-volume `side` (0: apex at the edge's first local vertex, 1: its second)
/// of facet `fi` on a positively oriented tet, before the global I < J orientation.
pub fn sub_volume_sign(fi: usize, side: usize) -> f64 {
    signs().sub[fi][side]
}

/// True when facet `fi` of the tet with global vertices `v` is the triangle (T, F, E) with
/// its normal `(F − T) × (E − T)` pointing from node I to node J (`I < J`); false when it
/// is (T, E, F).
pub fn facet_is_tfe(v: [u32; 4], fi: usize) -> bool {
    let (a, b) = EDGES[FACETS[fi].0];
    let flip = if v[a] > v[b] { -1.0 } else { 1.0 };
    signs().normal[fi] * flip > 0.0
}

/// Geometry of one facet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetGeom {
    /// Nodes `[I, J]`, `I < J`.
    pub nodes: [u32; 2],
    /// Projected area, mm².
    pub area: f64,
    /// True triangle area A_f, mm².
    pub true_area: f64,
    /// Unit true normal, oriented from I to J combinatorially.
    pub true_normal: [f64; 3],
    /// Centroid, mm.
    pub centroid: [f64; 3],
    /// n, m, l.
    pub n: [f64; 3],
    /// First tangent.
    pub m: [f64; 3],
    /// Second tangent.
    pub l: [f64; 3],
    /// Edge length, mm.
    pub length: f64,
    /// `[V_I, V_J]`, mm³.
    pub sub_volumes: [f64; 2],
    /// Triangle (T, F, E) or (T, E, F): normal from I to J.
    pub triangle: [[f64; 3]; 3],
}

/// The deterministic tangent m ⟂ n: the coordinate axis least aligned with n, projected.
pub fn tangent(n: &[f64; 3]) -> [f64; 3] {
    let a = [n[0].abs(), n[1].abs(), n[2].abs()];
    let k = if a[0] <= a[1] && a[0] <= a[2] {
        0
    } else if a[1] <= a[2] {
        1
    } else {
        2
    };
    let mut e = [0.0; 3];
    e[k] = 1.0;
    let p = sub(e, scale(*n, n[k]));
    scale(p, 1.0 / norm(p))
}

/// The 12 facets of a tet.
pub fn tet_facets(v: [u32; 4], x: [[f64; 3]; 4], pts: &TetPoints) -> [FacetGeom; 12] {
    let sg = signs();
    std::array::from_fn(|fi| {
        let (ei, k) = FACETS[fi];
        let (a, b) = EDGES[ei];
        let (tp, fp, ep) = (pts.t, pts.f[k], pts.e[ei]);
        // orientation from local a to local b, then to global I < J
        let flip_global = v[a] > v[b];
        let sigma = sg.normal[fi] * if flip_global { -1.0 } else { 1.0 };
        let (ia, ib) = if flip_global { (b, a) } else { (a, b) };
        let nr = scale(cross(sub(fp, tp), sub(ep, tp)), sigma);
        let nlen = norm(nr);
        let true_area = 0.5 * nlen;
        let true_normal = scale(nr, 1.0 / nlen);
        let d = sub(x[ib], x[ia]);
        let length = norm(d);
        let n = scale(d, 1.0 / length);
        let area = dot(true_normal, n).abs() * true_area;
        let m = tangent(&n);
        let l = cross(n, m);
        let centroid = scale(add(add(tp, fp), ep), 1.0 / 3.0);
        let vol = |apex: usize, s: usize| {
            let xa = &x[apex];
            sg.sub[fi][s] * dot(sub(tp, *xa), cross(sub(fp, *xa), sub(ep, *xa))) / 6.0
        };
        let (va, vb) = (vol(a, 0), vol(b, 1));
        let sub_volumes = if flip_global { [vb, va] } else { [va, vb] };
        let triangle = if sigma > 0.0 {
            [tp, fp, ep]
        } else {
            [tp, ep, fp]
        };
        FacetGeom {
            nodes: [v[ia], v[ib]],
            area,
            true_area,
            true_normal,
            centroid,
            n,
            m,
            l,
            length,
            sub_volumes,
            triangle,
        }
    })
}

/// The facet triangles of every tet (12 per tet, oriented from I to J), e.g. for VTK output
/// or for a solver that wants to draw its facets.
pub fn facet_triangles(
    positions: &[[f64; 3]],
    tets: &[[u32; 4]],
    points: &[TetPoints],
) -> Vec<[[f64; 3]; 3]> {
    tets.par_iter()
        .zip(points.par_iter())
        .flat_map_iter(|(v, p)| {
            let x = v.map(|i| positions[i as usize]);
            tet_facets(*v, x, p).map(|g| g.triangle)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_are_consistent() {
        let s = signs();
        for f in 0..12 {
            assert!(s.normal[f].abs() == 1.0);
            // the two apices lie on opposite sides of the facet, I behind its normal
            assert_eq!(s.sub[f][0], s.normal[f]);
            assert_eq!(s.sub[f][1], -s.normal[f]);
        }
    }

    #[test]
    fn triangle_orientation_matches_facet_is_tfe() {
        let x = [
            [0.0, 0.0, 0.0],
            [3.0, 0.2, 0.1],
            [0.4, 2.5, 0.3],
            [0.2, 0.1, 2.8],
        ];
        for v in [[0u32, 1, 2, 3], [7, 2, 9, 4], [3, 2, 1, 0]] {
            let p = tet_points(v, x, [0.3, 0.5, 0.2, 0.4]);
            for (fi, g) in tet_facets(v, x, &p).iter().enumerate() {
                let (e, k) = FACETS[fi];
                let tfe = [p.t, p.f[k], p.e[e]];
                assert_eq!(facet_is_tfe(v, fi), g.triangle == tfe, "{v:?} {fi}");
                // the oriented normal points from I to J
                let nr = cross(
                    sub(g.triangle[1], g.triangle[0]),
                    sub(g.triangle[2], g.triangle[0]),
                );
                assert!(dot(nr, g.n) > 0.0);
                assert!(g.sub_volumes[0] > 0.0 && g.sub_volumes[1] > 0.0);
            }
        }
    }

    #[test]
    fn tangents_are_orthonormal() {
        for n in [
            [1.0, 0.0, 0.0],
            [0.6, 0.8, 0.0],
            [0.48, 0.6, 0.64],
            [0.0, 0.0, -1.0],
        ] {
            let m = tangent(&n);
            let l = cross(n, m);
            assert!(dot(n, m).abs() < 1e-15);
            assert!((norm(m) - 1.0).abs() < 1e-15 && (norm(l) - 1.0).abs() < 1e-15);
        }
    }
}
