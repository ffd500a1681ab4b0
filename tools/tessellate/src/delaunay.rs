//! Robust 3D Delaunay tetrahedralization: Bowyer–Watson incremental insertion in BRIO /
//! Hilbert order, on exact predicates with symbolic perturbation.
//!
//! # Algorithm
//!
//! * Points are inserted in the order of [`crate::sort::brio_order`]. The first four
//!   affinely independent points form the initial tet, closed by four *infinite* tets that
//!   share a virtual vertex at infinity, so the convex hull needs no special case.
//! * Point location walks from the last created tet across any face that separates it
//!   from the new point (a visibility walk with a randomized face order). The walk ends in
//!   the tet that contains the point, or in an infinite tet when the point is outside the
//!   current hull.
//! * The cavity (all tets whose circumsphere contains the point) is grown by a
//!   breadth-first search from that tet; its boundary faces are joined to the point and the
//!   new tets are linked to each other through the cavity's boundary edges (a small hash).
//!   Freed tets are reused, so the arrays stay compact.
//! * An infinite tet is in conflict when the point sees its hull face from outside
//!   (exact `orient`); when the point is exactly in the plane of that face, it is in conflict
//!   when the finite tet behind the face is (Geogram's rule, equivalent to a perturbed
//!   in-circle test in the face plane). With the perturbed in-sphere test of
//!   [`crate::predicates`] this yields the unique Delaunay triangulation of the perturbed
//!   points: cospherical and coplanar inputs (lattices, LDPM face grids) give a valid
//!   triangulation with every tet strictly positively oriented and no flat tet.
//!
//! # Output
//!
//! [`Delaunay::tets`] holds vertex indices into the input slice, every tet positively
//! oriented (`det[b − a, c − a, d − a] > 0`); [`Delaunay::neighbors`]`[t][i]` is the tet
//! across the face opposite vertex `i` of `t`, or [`NO_NEIGHBOR`] on the convex hull.

pub use ldpm_formats::report::tess::{CheckReport, DelaunayStats};

use crate::predicates::{
    StaticBounds, det6, in_sphere_exact, in_sphere_sos, in_sphere_static, orient, orient_static,
};
use crate::sort::brio_order;

/// Marks a hull face in [`Delaunay::neighbors`].
pub const NO_NEIGHBOR: u32 = u32::MAX;

/// The vertex at infinity.
const INF: u32 = u32::MAX;
/// Marks a freed tet (in `v[0]`).
const DEAD: u32 = u32::MAX - 1;

/// Why a point set has no Delaunay tetrahedralization.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DelaunayError {
    /// Fewer than four points were given.
    #[error("{n} points given; a tetrahedralization needs at least 4")]
    TooFewPoints {
        /// Number of points.
        n: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("point {index} has a non-finite coordinate")]
    NonFinite {
        /// Index of the point.
        index: usize,
    },
    /// Two points coincide exactly.
    #[error("points {first} and {second} coincide")]
    Duplicate {
        /// Index of the point already inserted.
        first: usize,
        /// Index of its duplicate.
        second: usize,
    },
    /// All points lie on one plane (or line, or are one point): there is no tet.
    #[error("all points are {what}; no tetrahedron can be formed")]
    Degenerate {
        /// `coincident`, `collinear` or `coplanar`.
        what: &'static str,
    },
    /// The triangulation failed an internal consistency check (a bug).
    #[error("internal error in the Delaunay construction: {0}")]
    Internal(String),
}

/// A Delaunay tetrahedralization.
#[derive(Debug, Clone, PartialEq)]
pub struct Delaunay {
    /// Vertex indices of each tet, positively oriented.
    pub tets: Vec<[u32; 4]>,
    /// `neighbors[t][i]`: the tet across the face opposite vertex `i`, or [`NO_NEIGHBOR`].
    pub neighbors: Vec<[u32; 4]>,
    /// Counters.
    pub stats: DelaunayStats,
}

/// A tet of the construction: vertices, neighbours (opposite each vertex) and the stamp of
/// the last cavity search that looked at it (kept in the same 36 bytes: one cache miss
/// per visited tet instead of two).
#[derive(Clone, Copy)]
struct Tet {
    v: [u32; 4],
    n: [u32; 4],
    mark: u32,
}

#[derive(Clone, Copy)]
struct BoundaryFace {
    /// Conflict tet.
    c: u32,
    /// Face of `c` (opposite vertex `i`).
    i: u8,
    /// Tet outside the cavity across the face.
    nb: u32,
    /// Index of `c` in `nb`'s neighbours.
    j: u8,
}

/// Small open-addressing hash from an edge to the new tet face waiting for its partner.
/// Entries are valid for one insertion only (generation stamp), so nothing is cleared;
/// every cavity edge is seen exactly twice, so a matched entry is simply left in place.
struct EdgeMap {
    slots: Vec<EdgeSlot>,
    mask: usize,
    generation: u32,
    /// Lookups and matches in this generation (a closed surface has ops = 2 × matches).
    ops: usize,
    matches: usize,
}

#[derive(Clone, Copy)]
struct EdgeSlot {
    key: u64,
    generation: u32,
    tet: u32,
    face: u8,
}

impl EdgeMap {
    fn new() -> Self {
        Self {
            slots: vec![
                EdgeSlot {
                    key: 0,
                    generation: 0,
                    tet: 0,
                    face: 0
                };
                256
            ],
            mask: 255,
            generation: 0,
            ops: 0,
            matches: 0,
        }
    }

    /// Starts a new generation able to hold `entries` keys.
    fn begin(&mut self, entries: usize) {
        let need = (entries * 2).next_power_of_two().max(256);
        if need > self.slots.len() {
            self.slots = vec![
                EdgeSlot {
                    key: 0,
                    generation: 0,
                    tet: 0,
                    face: 0
                };
                need
            ];
            self.mask = need - 1;
            self.generation = 0;
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            for s in &mut self.slots {
                s.generation = 0;
            }
            self.generation = 1;
        }
        self.ops = 0;
        self.matches = 0;
    }

    /// Stores `(a, b) → val`, or returns the partner stored earlier in this generation.
    #[inline]
    fn pair(&mut self, a: u32, b: u32, val: (u32, u8)) -> Option<(u32, u8)> {
        let key = if a < b {
            (u64::from(a) << 32) | u64::from(b)
        } else {
            (u64::from(b) << 32) | u64::from(a)
        };
        self.ops += 1;
        let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as usize & self.mask;
        loop {
            let s = &mut self.slots[h];
            if s.generation != self.generation {
                *s = EdgeSlot {
                    key,
                    generation: self.generation,
                    tet: val.0,
                    face: val.1,
                };
                return None;
            }
            if s.key == key {
                self.matches += 1;
                return Some((s.tet, s.face));
            }
            h = (h + 1) & self.mask;
        }
    }

    /// True when every edge was seen exactly twice.
    fn closed(&self) -> bool {
        self.ops == 2 * self.matches
    }
}

struct Builder {
    pts: Vec<[f64; 3]>,
    bounds: StaticBounds,
    keys: Vec<u32>,
    tets: Vec<Tet>,
    free: Vec<u32>,
    stamp: u32,
    hint: u32,
    rng: u32,
    stack: Vec<u32>,
    conflict: Vec<u32>,
    boundary: Vec<BoundaryFace>,
    created: Vec<(u32, u8)>,
    new_verts: Vec<[u32; 4]>,
    edges: EdgeMap,
    stats: DelaunayStats,
}

/// Where the walk ended.
enum Located {
    /// A finite tet whose closure contains the point.
    Inside(u32),
    /// An infinite tet whose hull face the point sees from outside.
    Outside(u32),
}

impl Builder {
    #[inline(always)]
    fn p(&self, v: u32) -> &[f64; 3] {
        &self.pts[v as usize]
    }

    #[inline]
    fn next_rand(&mut self) -> u32 {
        // xorshift32: only steers the walk's face order, never the result.
        let mut x = self.rng;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.rng = x;
        x
    }

    fn alloc(&mut self, t: Tet) -> u32 {
        if let Some(id) = self.free.pop() {
            self.tets[id as usize] = t;
            id
        } else {
            self.tets.push(t);
            (self.tets.len() - 1) as u32
        }
    }

    /// Links tets that share the vertex at position `pos` (`created`) through their faces
    /// that contain it: the face opposite `k` is identified by the other two vertices.
    fn link_created(&mut self) -> Result<(), DelaunayError> {
        /// The two positions other than `pos` and `k`.
        const OTHER: [[(u8, u8); 4]; 4] = [
            [(0, 0), (2, 3), (1, 3), (1, 2)],
            [(2, 3), (0, 0), (0, 3), (0, 2)],
            [(1, 3), (0, 3), (0, 0), (0, 1)],
            [(1, 2), (0, 2), (0, 1), (0, 0)],
        ];
        self.edges.begin(self.created.len() * 3);
        for ci in 0..self.created.len() {
            let (t, pos) = self.created[ci];
            let v = self.tets[t as usize].v;
            for k in 0..4u8 {
                if k == pos {
                    continue;
                }
                let (a, b) = OTHER[pos as usize][k as usize];
                if let Some((t2, k2)) = self.edges.pair(v[a as usize], v[b as usize], (t, k)) {
                    self.tets[t as usize].n[k as usize] = t2;
                    self.tets[t2 as usize].n[k2 as usize] = t;
                }
            }
        }
        if !self.edges.closed() {
            return Err(DelaunayError::Internal(
                "cavity boundary is not a closed surface".into(),
            ));
        }
        Ok(())
    }

    fn init(&mut self, t0: [u32; 4]) -> Result<(), DelaunayError> {
        let root = self.alloc(Tet {
            v: t0,
            n: [INF; 4],
            mark: 0,
        });
        self.created.clear();
        for i in 0..4 {
            let mut v = t0;
            v[i] = INF;
            // odd permutation of the finite vertices: the vertex at infinity lies beyond
            // the face, so the infinite tet is positively oriented
            let others: Vec<usize> = (0..4).filter(|&q| q != i).collect();
            v.swap(others[0], others[1]);
            let mut n = [INF; 4];
            n[i] = root;
            let id = self.alloc(Tet { v, n, mark: 0 });
            self.tets[root as usize].n[i] = id;
            self.created.push((id, i as u8));
        }
        self.link_created()?;
        self.hint = root;
        Ok(())
    }

    fn in_sphere_finite(&mut self, t: u32, q: u32) -> bool {
        let v = self.tets[t as usize].v;
        let p = [self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(v[3])];
        let pq = self.p(q);
        match in_sphere_static(p, pq, &self.bounds) {
            1 => true,
            -1 => false,
            _ => {
                let keys = [
                    self.keys[v[0] as usize],
                    self.keys[v[1] as usize],
                    self.keys[v[2] as usize],
                    self.keys[v[3] as usize],
                    self.keys[q as usize],
                ];
                let r = in_sphere_sos(p, pq, keys);
                self.stats.sos_decisions += 1;
                r
            }
        }
    }

    fn in_conflict(&mut self, t: u32, q: u32) -> bool {
        let v = self.tets[t as usize].v;
        match v.iter().position(|&x| x == INF) {
            None => self.in_sphere_finite(t, q),
            Some(i) => {
                let pq = self.p(q);
                let mut c = [pq; 4];
                for k in 0..4 {
                    if k != i {
                        c[k] = self.p(v[k]);
                    }
                }
                match orient_static(c[0], c[1], c[2], c[3], &self.bounds) {
                    1 => true,
                    -1 => false,
                    _ => {
                        let f = self.tets[t as usize].n[i];
                        self.in_sphere_finite(f, q)
                    }
                }
            }
        }
    }

    fn locate(&mut self, q: u32) -> Located {
        let pq = *self.p(q);
        let mut t = self.hint;
        let mut prev = INF;
        'walk: loop {
            self.stats.walk_steps += 1;
            let tet = self.tets[t as usize];
            if tet.v.contains(&INF) {
                return Located::Outside(t);
            }
            let c = tet.v.map(|v| *self.p(v));
            let s = self.next_rand() as usize;
            for k in 0..4 {
                let i = (s + k) & 3;
                let nb = tet.n[i];
                if nb == prev {
                    continue;
                }
                let mut w = [&c[0], &c[1], &c[2], &c[3]];
                w[i] = &pq;
                if orient_static(w[0], w[1], w[2], w[3], &self.bounds) < 0 {
                    prev = t;
                    t = nb;
                    continue 'walk;
                }
            }
            return Located::Inside(t);
        }
    }

    fn insert(&mut self, q: u32) -> Result<(), DelaunayError> {
        let start = match self.locate(q) {
            Located::Inside(t) => {
                let pq = self.p(q);
                for &v in &self.tets[t as usize].v {
                    if self.p(v) == pq {
                        return Err(DelaunayError::Duplicate {
                            first: self.keys[v as usize] as usize,
                            second: self.keys[q as usize] as usize,
                        });
                    }
                }
                t
            }
            Located::Outside(t) => t,
        };
        self.stamp += 2;
        let st = self.stamp;
        self.conflict.clear();
        self.boundary.clear();
        self.stack.clear();
        self.tets[start as usize].mark = st;
        self.conflict.push(start);
        self.stack.push(start);
        while let Some(c) = self.stack.pop() {
            for i in 0..4 {
                let nb = self.tets[c as usize].n[i];
                let m = self.tets[nb as usize].mark;
                if m == st {
                    continue;
                }
                if m != st + 1 {
                    if self.in_conflict(nb, q) {
                        self.tets[nb as usize].mark = st;
                        self.conflict.push(nb);
                        self.stack.push(nb);
                        continue;
                    }
                    self.tets[nb as usize].mark = st + 1;
                }
                let j = self.tets[nb as usize]
                    .n
                    .iter()
                    .position(|&x| x == c)
                    .ok_or_else(|| DelaunayError::Internal("asymmetric neighbours".into()))?;
                self.boundary.push(BoundaryFace {
                    c,
                    i: i as u8,
                    nb,
                    j: j as u8,
                });
            }
        }
        self.stats.conflict_tets += self.conflict.len() as u64;

        // Vertices of the new tets, read before any conflict tet is reused.
        let mut new_verts = std::mem::take(&mut self.new_verts);
        new_verts.clear();
        new_verts.extend(self.boundary.iter().map(|b| {
            let mut v = self.tets[b.c as usize].v;
            v[b.i as usize] = q;
            v
        }));
        for k in 0..self.conflict.len() {
            let c = self.conflict[k];
            self.tets[c as usize].v[0] = DEAD;
            self.free.push(c);
        }
        self.created.clear();
        let mut hint = INF;
        for (k, &v) in new_verts.iter().enumerate() {
            let b = self.boundary[k];
            let mut n = [INF; 4];
            n[b.i as usize] = b.nb;
            let id = self.alloc(Tet { v, n, mark: 0 });
            self.tets[b.nb as usize].n[b.j as usize] = id;
            self.created.push((id, b.i));
            if hint == INF && !v.contains(&INF) {
                hint = id;
            }
        }
        self.new_verts = new_verts;
        self.link_created()?;
        if hint == INF {
            return Err(DelaunayError::Internal(
                "insertion created no finite tet".into(),
            ));
        }
        self.hint = hint;
        Ok(())
    }
}

/// Exact equality of all three coordinates.
fn same(a: &[f64; 3], b: &[f64; 3]) -> bool {
    a[0] == b[0] && a[1] == b[1] && a[2] == b[2]
}

/// Exact collinearity: all three coordinate-plane projections have zero area.
fn collinear(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> bool {
    let o2 = |i: usize, j: usize| {
        robust::orient2d(
            robust::Coord { x: a[i], y: a[j] },
            robust::Coord { x: b[i], y: b[j] },
            robust::Coord { x: c[i], y: c[j] },
        )
    };
    o2(0, 1) == 0.0 && o2(1, 2) == 0.0 && o2(2, 0) == 0.0
}

/// Delaunay tetrahedralization of `points`.
///
/// # Errors
/// [`DelaunayError`] for fewer than 4 points, non-finite coordinates, duplicate points, or a
/// point set without volume (all coplanar); `Internal` only on a bug.
pub fn tetrahedralize(points: &[[f64; 3]]) -> Result<Delaunay, DelaunayError> {
    let n = points.len();
    if n < 4 {
        return Err(DelaunayError::TooFewPoints { n });
    }
    if n >= (u32::MAX - 2) as usize {
        return Err(DelaunayError::Internal(
            "too many points for u32 indices".into(),
        ));
    }
    if let Some(index) = points.iter().position(|p| p.iter().any(|x| !x.is_finite())) {
        return Err(DelaunayError::NonFinite { index });
    }
    let mut order = brio_order(points);

    // The first four affinely independent points (in insertion order) open the triangulation.
    let p = |k: usize| &points[order[k] as usize];
    let i1 = (1..n).find(|&k| !same(p(0), p(k)));
    let Some(i1) = i1 else {
        return Err(DelaunayError::Degenerate { what: "coincident" });
    };
    let Some(i2) = (1..n).find(|&k| !collinear(p(0), p(i1), p(k))) else {
        return Err(DelaunayError::Degenerate { what: "collinear" });
    };
    let Some(i3) = (1..n).find(|&k| orient(p(0), p(i1), p(i2), p(k)) != 0) else {
        return Err(DelaunayError::Degenerate { what: "coplanar" });
    };
    let firsts = [order[0], order[i1], order[i2], order[i3]];
    let mut seed_pos = [i1, i2, i3];
    seed_pos.sort_unstable();
    for &k in seed_pos.iter().rev() {
        order.remove(k);
    }
    order.splice(1..1, firsts[1..].iter().copied());
    debug_assert_eq!(&order[..4], &firsts);

    let pts: Vec<[f64; 3]> = order.iter().map(|&o| points[o as usize]).collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &pts {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    let cap = 7 * n + 64;
    let mut b = Builder {
        pts,
        bounds: StaticBounds::for_extent(extent),
        keys: order,
        tets: Vec::with_capacity(cap),
        free: Vec::new(),
        stamp: 2,
        hint: 0,
        rng: 0x2545_F491,
        stack: Vec::new(),
        conflict: Vec::new(),
        boundary: Vec::new(),
        created: Vec::new(),
        new_verts: Vec::new(),
        edges: EdgeMap::new(),
        stats: DelaunayStats::default(),
    };
    let t0 = if orient(b.p(0), b.p(1), b.p(2), b.p(3)) > 0 {
        [0, 1, 2, 3]
    } else {
        [0, 2, 1, 3]
    };
    b.init(t0)?;
    for q in 4..n as u32 {
        b.insert(q)?;
    }

    // Compact: drop dead and infinite tets, map vertices back to input indices.
    let mut new_id = vec![NO_NEIGHBOR; b.tets.len()];
    let mut count = 0u32;
    let mut hull_faces = 0;
    for (t, tet) in b.tets.iter().enumerate() {
        if tet.v[0] == DEAD {
            continue;
        }
        if tet.v.contains(&INF) {
            hull_faces += 1;
            continue;
        }
        new_id[t] = count;
        count += 1;
    }
    let mut tets = Vec::with_capacity(count as usize);
    let mut neighbors = Vec::with_capacity(count as usize);
    for (t, tet) in b.tets.iter().enumerate() {
        if new_id[t] == NO_NEIGHBOR {
            continue;
        }
        tets.push(tet.v.map(|v| b.keys[v as usize]));
        neighbors.push(tet.n.map(|nb| new_id[nb as usize]));
    }
    let mut stats = b.stats;
    stats.points = n;
    stats.tets = tets.len();
    stats.hull_faces = hull_faces;
    Ok(Delaunay {
        tets,
        neighbors,
        stats,
    })
}

/// Full verification of a tetrahedralization of `points` (O(T), exact predicates):
/// every tet strictly positively oriented, neighbours symmetric and sharing the right face,
/// every point a vertex, Euler characteristic V − E + F − T = 1 (a ball), and the empty
/// circumsphere on every interior face (the opposite vertex of the neighbour lies outside,
/// with the same symbolic perturbation as the construction).
///
/// # Errors
/// A description of the first violation.
pub fn check(points: &[[f64; 3]], d: &Delaunay) -> Result<CheckReport, String> {
    let mut rep = CheckReport {
        tets: d.tets.len(),
        ..Default::default()
    };
    if d.neighbors.len() != d.tets.len() {
        return Err("tets and neighbours differ in length".into());
    }
    let n = points.len();
    let mut used = vec![false; n];
    let mut edges: Vec<u64> = Vec::with_capacity(d.tets.len() * 6);
    for (t, v) in d.tets.iter().enumerate() {
        if v.iter().any(|&x| x as usize >= n) {
            return Err(format!("tet {t} refers to a missing point"));
        }
        let c = v.map(|x| &points[x as usize]);
        if orient(c[0], c[1], c[2], c[3]) != 1 {
            return Err(format!("tet {t} {v:?} is not positively oriented"));
        }
        for &x in v {
            used[x as usize] = true;
        }
        for a in 0..4 {
            for b2 in a + 1..4 {
                let (x, y) = (v[a].min(v[b2]), v[a].max(v[b2]));
                edges.push((u64::from(x) << 32) | u64::from(y));
            }
        }
        for i in 0..4 {
            let nb = d.neighbors[t][i];
            if nb == NO_NEIGHBOR {
                rep.hull_faces += 1;
                continue;
            }
            let w = d.tets[nb as usize];
            let Some(j) = d.neighbors[nb as usize]
                .iter()
                .position(|&x| x as usize == t)
            else {
                return Err(format!("tet {nb} does not point back to its neighbour {t}"));
            };
            let mut f1: Vec<u32> = (0..4).filter(|&k| k != i).map(|k| v[k]).collect();
            let mut f2: Vec<u32> = (0..4).filter(|&k| k != j).map(|k| w[k]).collect();
            f1.sort_unstable();
            f2.sort_unstable();
            if f1 != f2 {
                return Err(format!(
                    "tets {t} and {nb} are neighbours but share no face"
                ));
            }
            if t < nb as usize {
                rep.interior_faces += 1;
                let q = w[j];
                let keys = [v[0], v[1], v[2], v[3], q];
                let p = [c[0], c[1], c[2], c[3]];
                let inside = match in_sphere_exact(p, &points[q as usize]) {
                    1 => true,
                    -1 => false,
                    _ => in_sphere_sos(p, &points[q as usize], keys),
                };
                if inside {
                    return Err(format!(
                        "face between tets {t} and {nb} is not locally Delaunay (point {q})"
                    ));
                }
            }
        }
    }
    if let Some(i) = used.iter().position(|u| !u) {
        return Err(format!("point {i} is not a vertex of the triangulation"));
    }
    edges.sort_unstable();
    edges.dedup();
    rep.edges = edges.len();
    rep.vertices = n;
    let faces = rep.interior_faces + rep.hull_faces;
    let euler = n as i64 - rep.edges as i64 + faces as i64 - rep.tets as i64;
    if euler != 1 {
        return Err(format!(
            "Euler characteristic V − E + F − T = {euler}, not 1"
        ));
    }
    Ok(rep)
}

/// Sum of the tet volumes (fixed order).
pub fn total_volume(points: &[[f64; 3]], tets: &[[u32; 4]]) -> f64 {
    tets.iter()
        .map(|v| {
            let c = v.map(|x| &points[x as usize]);
            det6(c[0], c[1], c[2], c[3])
        })
        .sum::<f64>()
        / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut r = Pcg64Mcg::seed_from_u64(seed);
        (0..n)
            .map(|_| [r.random::<f64>(), r.random::<f64>(), r.random::<f64>()])
            .collect()
    }

    #[test]
    fn single_tet() {
        let pts = [
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let d = tetrahedralize(&pts).unwrap();
        assert_eq!(d.tets.len(), 1);
        assert_eq!(d.neighbors[0], [NO_NEIGHBOR; 4]);
        check(&pts, &d).unwrap();
    }

    #[test]
    fn random_sets_pass_the_full_check() {
        for (n, seed) in [(5, 1), (10, 2), (100, 3), (2000, 4)] {
            let pts = random_points(n, seed);
            let d = tetrahedralize(&pts).unwrap();
            let rep = check(&pts, &d).unwrap();
            assert_eq!(rep.vertices, n);
        }
    }

    #[test]
    fn lattice_is_valid_and_fills_the_cube() {
        let k = 6;
        let mut pts = Vec::new();
        for i in 0..k {
            for j in 0..k {
                for l in 0..k {
                    pts.push([i as f64, j as f64, l as f64]);
                }
            }
        }
        let d = tetrahedralize(&pts).unwrap();
        check(&pts, &d).unwrap();
        let v = total_volume(&pts, &d.tets);
        assert_eq!(v, ((k - 1) as f64).powi(3));
        assert!(d.stats.sos_decisions > 0);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        assert!(matches!(
            tetrahedralize(&[[0.0; 3]; 3]),
            Err(DelaunayError::TooFewPoints { n: 3 })
        ));
        let flat: Vec<[f64; 3]> = (0..20).map(|i| [i as f64, (i * i) as f64, 0.0]).collect();
        assert_eq!(
            tetrahedralize(&flat),
            Err(DelaunayError::Degenerate { what: "coplanar" })
        );
        let line: Vec<[f64; 3]> = (0..20).map(|i| [i as f64, 2.0 * i as f64, 3.0]).collect();
        assert_eq!(
            tetrahedralize(&line),
            Err(DelaunayError::Degenerate { what: "collinear" })
        );
        assert_eq!(
            tetrahedralize(&[[1.0; 3]; 9]),
            Err(DelaunayError::Degenerate { what: "coincident" })
        );
        let mut dup = random_points(50, 9);
        dup.push(dup[17]);
        match tetrahedralize(&dup) {
            Err(DelaunayError::Duplicate { first, second }) => {
                let mut s = [first, second];
                s.sort();
                assert_eq!(s, [17, 50]);
            }
            other => panic!("{other:?}"),
        }
        let mut nan = random_points(10, 1);
        nan[4][1] = f64::NAN;
        assert_eq!(
            tetrahedralize(&nan),
            Err(DelaunayError::NonFinite { index: 4 })
        );
    }
}
