//! The LDPM tessellation: construction points, the 12 facets of every tet and the cells
//! (`ldpm-reference.md` §5 and §11).
//!
//! # Construction points (§5.2)
//!
//! With radii `r = d/2` (surface nodes carry the fictitious diameter, §5.1):
//!
//! * edge point `E_ij = x_j + (r_j + g/2)(x_i − x_j)/ℓ`, `g = ℓ − r_i − r_j` (the middle of
//!   the gap between the two particle surfaces);
//! * face point `F_k` (face opposite vertex `k`): for each face vertex `v`, with `E` the
//!   edge point of the face edge opposite `v`, `P_v = E + ½(|x_v − E| − r_v) û`, `û` the unit
//!   vector from `E` to `x_v`; `F_k = (P_a + P_b + P_c)/3`;
//! * tet point `T = (Q_0 + … + Q_3)/4` with `Q_v = F_v + ½(|x_v − F_v| − r_v) û`.
//!
//! Edge and face points are computed with their nodes in increasing index order, so the two
//! tets that share a face (and all tets around an edge) get bit-identical points and the
//! cells close exactly.
//!
//! # Facets (§5.3, §5.4)
//!
//! Facet `(T, F_k, E_ij)` in the fixed order of [`FACETS`]. Its triangle is oriented so that
//! the normal points from the cell of `I` into the cell of `J` (`I < J` by node index); the
//! orientation is combinatorial (from the tet's orientation), so it stays consistent even
//! for a badly shaped facet, which is then counted as *inverted* (true normal · n ≤ 0).
//! Projected area `A = |n_f · n| A_f`; sub-volumes `(x_I, T, F, E)` and `(x_J, T, F, E)`
//! signed by the same orientation (their 24 per tet tile the tet exactly).
//!
//! # Cells (§11)
//!
//! Per sub-tet with apex `P` and vertices `p_k` relative to `P`: `m = ρV`,
//! `S = m Σp_k / 4`, `Q = m/20 (Σ p_k p_kᵀ + (Σp_k)(Σp_k)ᵀ)`; summed per node in tet order
//! (deterministic for any thread count); inertia `I = tr(Q)𝟙 − Q` about the node.

pub use ldpm_formats::report::tess::FacetQuality;

use ldpm_formats::vec3::{add, cross, dot, scale, sub};

use rayon::prelude::*;

use ldpm_formats::tessellation::{Cells, Facets};

pub use ldpm_formats::construction::{
    EDGES, FACETS, FacetGeom, REPAIR_MARGIN, TetPoints, edge_point, facet_is_tfe, facet_triangles,
    sub_volume_sign, tangent, tet_facets, tet_points,
};

/// Mass moments of one sub-tet about its apex: `(V, S/ρ, Q/ρ)` with `Q` as `[xx, yy, zz,
/// xy, yz, zx]`; `V` is the signed volume given.
#[inline]
fn sub_tet_moments(apex: &[f64; 3], tri: &[[f64; 3]; 3], vol: f64) -> ([f64; 3], [f64; 6]) {
    let p = [sub(tri[0], *apex), sub(tri[1], *apex), sub(tri[2], *apex)];
    let s = add(add(p[0], p[1]), p[2]);
    let first = scale(s, vol / 4.0);
    let mut q = [0.0; 6];
    let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0)];
    for (c, &(i, j)) in pairs.iter().enumerate() {
        let sum = p[0][i] * p[0][j] + p[1][i] * p[1][j] + p[2][i] * p[2][j] + s[i] * s[j];
        q[c] = vol / 20.0 * sum;
    }
    (first, q)
}

/// Everything the facet pass computes.
#[derive(Debug, Clone)]
pub struct Built {
    /// The facet arrays.
    pub facets: Facets,
    /// The cells.
    pub cells: Cells,
    /// The construction points per tet.
    pub points: Vec<TetPoints>,
    /// Quality counters.
    pub quality: FacetQuality,
}

/// Builds the facets and cells of a tetrahedralization. `radii` are the tessellation radii
/// (half the diameters), `density` in t/mm³. Parallel over tets and nodes; the result does
/// not depend on the number of threads.
pub fn build(positions: &[[f64; 3]], radii: &[f64], tets: &[[u32; 4]], density: f64) -> Built {
    let gather = |v: &[u32; 4]| v.map(|i| positions[i as usize]);
    let points: Vec<TetPoints> = tets
        .par_iter()
        .map(|v| tet_points(*v, gather(v), v.map(|i| radii[i as usize])))
        .collect();

    // Facets, in blocks so the per-tet records stay small in memory.
    let nf = tets.len() * 12;
    let mut facets = Facets {
        nodes: Vec::with_capacity(nf),
        tet: Vec::with_capacity(nf),
        area: Vec::with_capacity(nf),
        centroid: Vec::with_capacity(nf),
        normal: Vec::with_capacity(nf),
        tangent_m: Vec::with_capacity(nf),
        tangent_l: Vec::with_capacity(nf),
        length: Vec::with_capacity(nf),
        sub_volumes: Vec::with_capacity(nf),
    };
    let mut quality = FacetQuality {
        min_area: f64::INFINITY,
        min_true_area: f64::INFINITY,
        min_length: f64::INFINITY,
        ..Default::default()
    };
    const BLOCK: usize = 4096;
    for start in (0..tets.len()).step_by(BLOCK) {
        let end = (start + BLOCK).min(tets.len());
        let block: Vec<[FacetGeom; 12]> = (start..end)
            .into_par_iter()
            .map(|t| tet_facets(tets[t], gather(&tets[t]), &points[t]))
            .collect();
        for (k, fs) in block.iter().enumerate() {
            let t = (start + k) as u32;
            let rep = points[start + k].repaired;
            quality.repaired_tet_points += usize::from(rep & 16 != 0);
            quality.repaired_face_points += (rep & 15).count_ones() as usize;
            for g in fs {
                facets.nodes.push(g.nodes);
                facets.tet.push(t);
                facets.area.push(g.area);
                facets.centroid.push(g.centroid);
                facets.normal.push(g.n);
                facets.tangent_m.push(g.m);
                facets.tangent_l.push(g.l);
                facets.length.push(g.length);
                facets.sub_volumes.push(g.sub_volumes);
                if dot(g.true_normal, g.n) <= 0.0 {
                    quality.inverted += 1;
                }
                quality.negative_sub_volumes += g.sub_volumes.iter().filter(|&&v| v < 0.0).count();
                quality.min_area = quality.min_area.min(g.area);
                quality.min_true_area = quality.min_true_area.min(g.true_area);
                quality.min_length = quality.min_length.min(g.length);
            }
        }
    }

    // Cells: node → incident (tet, local vertex), in tet order, gathered in parallel.
    let n = positions.len();
    let mut start = vec![0u32; n + 1];
    for v in tets {
        for &i in v {
            start[i as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut inc = vec![(0u32, 0u8); tets.len() * 4];
    for (t, v) in tets.iter().enumerate() {
        for (q, &i) in v.iter().enumerate() {
            inc[fill[i as usize] as usize] = (t as u32, q as u8);
            fill[i as usize] += 1;
        }
    }
    let per_node: Vec<(f64, [f64; 3], [f64; 6])> = (0..n)
        .into_par_iter()
        .map(|node| {
            let apex = positions[node];
            let mut vol = 0.0;
            let mut s = [0.0; 3];
            let mut q = [0.0; 6];
            for &(t, local) in &inc[start[node] as usize..start[node + 1] as usize] {
                let pts = &points[t as usize];
                let x = gather(&tets[t as usize]);
                for (fi, &(ei, k)) in FACETS.iter().enumerate() {
                    let (a, b) = EDGES[ei];
                    let side = if a == local as usize {
                        0
                    } else if b == local as usize {
                        1
                    } else {
                        continue;
                    };
                    let tri = [pts.t, pts.f[k], pts.e[ei]];
                    let xa = &x[local as usize];
                    let v = sub_volume_sign(fi, side)
                        * dot(sub(tri[0], *xa), cross(sub(tri[1], *xa), sub(tri[2], *xa)))
                        / 6.0;
                    let (fs, fq) = sub_tet_moments(&apex, &tri, v);
                    vol += v;
                    s = add(s, fs);
                    for c in 0..6 {
                        q[c] += fq[c];
                    }
                }
            }
            (vol, s, q)
        })
        .collect();
    let mut cells = Cells {
        volume: Vec::with_capacity(n),
        mass: Vec::with_capacity(n),
        centroid_offset: Vec::with_capacity(n),
        inertia: Vec::with_capacity(n),
    };
    for (vol, s, q) in per_node {
        let mass = density * vol;
        cells.volume.push(vol);
        cells.mass.push(mass);
        cells.centroid_offset.push(if vol != 0.0 {
            scale(s, 1.0 / vol)
        } else {
            [0.0; 3]
        });
        let qd = q.map(|c| c * density);
        let tr = qd[0] + qd[1] + qd[2];
        cells
            .inertia
            .push([tr - qd[0], tr - qd[1], tr - qd[2], -qd[3], -qd[4], -qd[5]]);
    }
    Built {
        facets,
        cells,
        points,
        quality,
    }
}
