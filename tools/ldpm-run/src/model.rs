//! The static model: geometry, masses and connectivity from a `.tess`, laid out for speed.
//!
//! Nodes are renumbered internally along a Morton (Z-order) curve and tets are sorted by the
//! Morton key of their centroid, so the facets of one tet are contiguous and the nodes a run
//! of facets touches are close in memory. Outputs map back to the file's numbering.

use ldpm_formats::vec3::bounding_box;
use std::collections::BTreeMap;

use ldpm_formats::particles::NodeKind;
use ldpm_formats::tessellation::{FACETS_PER_TET, Tessellation};

/// Facet geometry used by the hot loop (read-only, one 88-byte record per facet; the hot
/// loop is bound by memory traffic, so l and the second lever arm are recomputed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetGeom {
    /// Unit normal n (edge direction I → J).
    pub n: [f64; 3],
    /// First tangent m.
    pub m: [f64; 3],
    /// Lever arm x_C − x_I.
    pub ci: [f64; 3],
    /// Projected area A, mm².
    pub area: f64,
    /// Edge length ℓ, mm.
    pub length: f64,
}

impl FacetGeom {
    /// Second tangent l = n × m.
    #[inline]
    pub fn l(&self) -> [f64; 3] {
        let (n, m) = (self.n, self.m);
        [
            n[1] * m[2] - n[2] * m[1],
            n[2] * m[0] - n[0] * m[2],
            n[0] * m[1] - n[1] * m[0],
        ]
    }

    /// Lever arm x_C − x_J = (x_C − x_I) − ℓn.
    #[inline]
    pub fn cj(&self) -> [f64; 3] {
        let (c, n, l) = (self.ci, self.n, self.length);
        [c[0] - l * n[0], c[1] - l * n[1], c[2] - l * n[2]]
    }
}

/// The model a run works on.
#[derive(Debug, Clone)]
pub struct Model {
    /// Initial positions (internal order), mm.
    pub positions: Vec<[f64; 3]>,
    /// Node kinds (internal order).
    pub kinds: Vec<NodeKind>,
    /// Node diameters (internal order), mm: the particles', and the fictitious ones of the
    /// surface nodes (for the snapshots: glyphs by size).
    pub diameters: Vec<f64>,
    /// Lumped 6-DOF mass (m, m, m, Ixx, Iyy, Izz), t and t·mm² (internal order).
    pub mass: Vec<[f64; 6]>,
    /// Facet nodes [I, J] (internal node numbers).
    pub facet_nodes: Vec<[u32; 2]>,
    /// Facet geometry.
    pub facet_geom: Vec<FacetGeom>,
    /// Local slots (0–3) of the facet's nodes I and J in its tet's node list, packed as
    /// `I | J << 2` (facet f belongs to tet f / 12: the facets of a tet are contiguous).
    pub facet_slots: Vec<u8>,
    /// Tets (internal node numbers).
    pub tets: Vec<[u32; 4]>,
    /// Initial tet volumes, mm³.
    pub tet_volume0: Vec<f64>,
    /// CSR offsets of each node's tet list.
    pub node_tets_start: Vec<u32>,
    /// The tet lists: entries `tet << 2 | slot` (the node is vertex `slot` of `tet`), each
    /// node's tets in ascending order, so the force gather sums in a fixed order.
    pub node_tets: Vec<u32>,
    /// File node number of each internal node.
    pub file_node: Vec<u32>,
    /// Internal node number of each file node.
    pub internal_node: Vec<u32>,
    /// File facet number of each internal facet.
    pub file_facet: Vec<u32>,
    /// Node sets by face label (internal numbers, ascending).
    pub sets: BTreeMap<String, Vec<u32>>,
    /// Facet vertices (T, F, E) per internal facet, mm, when known (for VTK output).
    pub facet_vertices: Option<Vec<[[f64; 3]; 3]>>,
}

/// Morton key of a point in a box, 21 bits per axis.
fn morton(p: [f64; 3], lo: [f64; 3], inv: [f64; 3]) -> u64 {
    let spread = |v: u64| {
        let mut x = v & 0x1f_ffff;
        x = (x | x << 32) & 0x001f_0000_0000_ffff;
        x = (x | x << 16) & 0x001f_0000_ff00_00ff;
        x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
        x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
        x = (x | x << 2) & 0x1249_2492_4924_9249;
        x
    };
    let q = |a: usize| (((p[a] - lo[a]) * inv[a]).clamp(0.0, 1.0) * 2_097_151.0) as u64;
    spread(q(0)) | spread(q(1)) << 1 | spread(q(2)) << 2
}

fn tet_volume(p: &[[f64; 3]], t: &[u32; 4]) -> f64 {
    let a = p[t[0] as usize];
    let d = |k: usize| {
        let b = p[t[k] as usize];
        [b[0] - a[0], b[1] - a[1], b[2] - a[2]]
    };
    let (u, v, w) = (d(1), d(2), d(3));
    (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0]))
        / 6.0
}

impl Model {
    /// Builds the model from a tessellation (`facet_vertices` optional, file facet order).
    /// The tessellation must pass `Artifact::validate` (as every loaded `.tess` does):
    /// a facet whose nodes are not vertices of its tet is a programming error here.
    pub fn new(tess: &Tessellation, facet_vertices: Option<&[[[f64; 3]; 3]]>) -> Self {
        let np = tess.nodes.positions.len();
        let pos = &tess.nodes.positions;
        let (lo, hi) = bounding_box(pos);
        let inv = [0, 1, 2].map(|a| {
            if hi[a] > lo[a] {
                1.0 / (hi[a] - lo[a])
            } else {
                0.0
            }
        });
        // Node renumbering.
        let mut order: Vec<u32> = (0..np as u32).collect();
        let keys: Vec<u64> = pos.iter().map(|&p| morton(p, lo, inv)).collect();
        order.sort_by_key(|&i| (keys[i as usize], i));
        let file_node = order;
        let mut internal_node = vec![0u32; np];
        for (k, &f) in file_node.iter().enumerate() {
            internal_node[f as usize] = k as u32;
        }
        let positions: Vec<[f64; 3]> = file_node.iter().map(|&f| pos[f as usize]).collect();
        let kinds = file_node
            .iter()
            .map(|&f| tess.nodes.kinds[f as usize])
            .collect();
        let diameters = file_node
            .iter()
            .map(|&f| tess.nodes.diameters[f as usize])
            .collect();
        let mass = file_node
            .iter()
            .map(|&f| tess.cells.lumped_mass(f as usize))
            .collect();
        // Tet order.
        let nt = tess.tets.len();
        let tkeys: Vec<u64> = tess
            .tets
            .iter()
            .map(|t| {
                let mut c = [0.0; 3];
                for &v in t {
                    for a in 0..3 {
                        c[a] += 0.25 * pos[v as usize][a];
                    }
                }
                morton(c, lo, inv)
            })
            .collect();
        let mut tet_order: Vec<u32> = (0..nt as u32).collect();
        tet_order.sort_by_key(|&t| (tkeys[t as usize], t));
        let tets: Vec<[u32; 4]> = tet_order
            .iter()
            .map(|&t| tess.tets[t as usize].map(|v| internal_node[v as usize]))
            .collect();
        let tet_volume0 = tets.iter().map(|t| tet_volume(&positions, t)).collect();
        let nf = nt * FACETS_PER_TET;
        let f = &tess.facets;
        let mut facet_nodes = Vec::with_capacity(nf);
        let mut facet_geom = Vec::with_capacity(nf);
        let mut facet_slots = Vec::with_capacity(nf);
        let mut file_facet = Vec::with_capacity(nf);
        let mut verts = facet_vertices.map(|_| Vec::with_capacity(nf));
        for (it, &t) in tet_order.iter().enumerate() {
            for k in 0..FACETS_PER_TET {
                let ff = t as usize * FACETS_PER_TET + k;
                let [i, j] = f.nodes[ff];
                let (xi, xc) = (pos[i as usize], f.centroid[ff]);
                let (ii, jj) = (internal_node[i as usize], internal_node[j as usize]);
                let q = &tets[it];
                let slot = |v: u32| q.iter().position(|&w| w == v);
                let (Some(si), Some(sj)) = (slot(ii), slot(jj)) else {
                    unreachable!("facet {ff}: its nodes are not vertices of its tet")
                };
                facet_slots.push((si | sj << 2) as u8);
                facet_nodes.push([ii, jj]);
                facet_geom.push(FacetGeom {
                    n: f.normal[ff],
                    m: f.tangent_m[ff],
                    ci: [xc[0] - xi[0], xc[1] - xi[1], xc[2] - xi[2]],
                    area: f.area[ff],
                    length: f.length[ff],
                });
                file_facet.push(ff as u32);
                if let (Some(v), Some(src)) = (verts.as_mut(), facet_vertices) {
                    v.push(src[ff]);
                }
            }
        }
        // Tet lists (CSR), each node's tets in ascending tet order.
        assert!(
            nt < 1 << 30,
            "{nt} tets: the tet lists pack tet << 2 | slot in 32 bits"
        );
        let mut count = vec![0u32; np + 1];
        for q in &tets {
            for &v in q {
                count[v as usize + 1] += 1;
            }
        }
        for k in 0..np {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut node_tets = vec![0u32; 4 * nt];
        for (ti, q) in tets.iter().enumerate() {
            for (slot, &v) in q.iter().enumerate() {
                let at = &mut fill[v as usize];
                node_tets[*at as usize] = (ti as u32) << 2 | slot as u32;
                *at += 1;
            }
        }
        let mut sets = BTreeMap::new();
        for b in &tess.boundary {
            let mut v: Vec<u32> = b.nodes.iter().map(|&n| internal_node[n as usize]).collect();
            v.sort_unstable();
            v.dedup();
            sets.insert(b.label.clone(), v);
        }
        Self {
            positions,
            kinds,
            diameters,
            mass,
            facet_nodes,
            facet_geom,
            facet_slots,
            tets,
            tet_volume0,
            node_tets_start: count,
            node_tets,
            file_node,
            internal_node,
            file_facet,
            sets,
            facet_vertices: verts,
        }
    }

    /// Centroid of facet `f` in the reference configuration, mm.
    pub fn facet_centroid(&self, f: usize) -> [f64; 3] {
        let [i, _] = self.facet_nodes[f];
        let (x, c) = (self.positions[i as usize], self.facet_geom[f].ci);
        [x[0] + c[0], x[1] + c[1], x[2] + c[2]]
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of facets.
    pub fn facet_count(&self) -> usize {
        self.facet_nodes.len()
    }

    /// The tets of internal node `i`, as `tet << 2 | slot` entries.
    #[inline]
    pub fn node_tets(&self, i: usize) -> &[u32] {
        &self.node_tets[self.node_tets_start[i] as usize..self.node_tets_start[i + 1] as usize]
    }

    /// Volume of internal tet `t` with the nodes displaced by `u` (translations).
    #[inline]
    pub fn tet_volume_displaced(&self, t: usize, u: &[[f64; 6]]) -> f64 {
        let q = self.tets[t];
        let p = |k: usize| {
            let (x, d) = (self.positions[q[k] as usize], u[q[k] as usize]);
            [x[0] + d[0], x[1] + d[1], x[2] + d[2]]
        };
        let a = p(0);
        let sub = |b: [f64; 3]| [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let (x, y, z) = (sub(p(1)), sub(p(2)), sub(p(3)));
        (x[0] * (y[1] * z[2] - y[2] * z[1]) - x[1] * (y[0] * z[2] - y[2] * z[0])
            + x[2] * (y[0] * z[1] - y[1] * z[0]))
            / 6.0
    }
}

/// The facet triangles (T, F, E) of a tessellation in file facet order, recomputed from the
/// node positions and diameters with the tessellation's own construction (for VTK output).
pub fn facet_vertices(tess: &Tessellation) -> Vec<[[f64; 3]; 3]> {
    let pos = &tess.nodes.positions;
    let points: Vec<ldpm_formats::construction::TetPoints> = tess
        .tets
        .iter()
        .map(|t| {
            let x = t.map(|v| pos[v as usize]);
            let r = t.map(|v| 0.5 * tess.nodes.diameters[v as usize]);
            ldpm_formats::construction::tet_points(*t, x, r)
        })
        .collect();
    ldpm_formats::construction::facet_triangles(pos, &tess.tets, &points)
}
