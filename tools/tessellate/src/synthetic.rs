//! Synthetic `Particles` for tests and benchmarks: regular grids of surface nodes on every
//! face (kinds Vertex / Edge / Face, faces with triangles) and randomly placed,
//! non-overlapping interior particles with Fuller-distributed diameters in `[d_0, d_a]`.
//!
//! This is *not* the placement tool (`place` implements the reference's algorithm); it is a
//! small, seeded stand-in so the tessellation can be tested on LDPM-like inputs.

use std::collections::HashMap;

use ldpm_formats::particles::{Grading, NodeKind, Particles, Specimen, SurfaceFace};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Parameters of a synthetic specimen.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticSpec {
    /// Minimum diameter d_0, mm.
    pub d0: f64,
    /// Maximum diameter d_a, mm.
    pub da: f64,
    /// Target particle volume as a fraction of the specimen volume (e.g. 0.3).
    pub fraction: f64,
    /// Surface node spacing, mm (the grid is adjusted to fit each edge exactly).
    pub spacing: f64,
    /// Gap factor δ: centre distance ≥ (1 + δ)(r_1 + r_2).
    pub gap: f64,
    /// Placement attempts per particle before it is dropped.
    pub attempts: usize,
    /// Seed.
    pub seed: u64,
}

impl Default for SyntheticSpec {
    fn default() -> Self {
        Self {
            d0: 4.0,
            da: 18.0,
            fraction: 0.3,
            spacing: 6.0,
            gap: 0.1,
            attempts: 2000,
            seed: 1,
        }
    }
}

/// Fuller (n = 0.5) diameters until their volume reaches `target`, largest first.
fn diameters(spec: &SyntheticSpec, target: f64, rng: &mut Pcg64Mcg) -> Vec<f64> {
    let q = 2.5f64;
    let ratio = (spec.d0 / spec.da).powf(q);
    let mut out = Vec::new();
    let mut vol = 0.0;
    while vol < target {
        let u: f64 = rng.random();
        let d = spec.d0 * (1.0 - u * (1.0 - ratio)).powf(-1.0 / q);
        vol += std::f64::consts::PI / 6.0 * d * d * d;
        out.push(d);
    }
    out.sort_by(|a, b| b.total_cmp(a));
    out
}

/// Random sequential addition inside a region given by `sample` (a centre for radius r)
/// with a uniform grid for the overlap checks.
fn place(
    spec: &SyntheticSpec,
    extent: [f64; 3],
    diams: &[f64],
    rng: &mut Pcg64Mcg,
    mut sample: impl FnMut(f64, &mut Pcg64Mcg) -> [f64; 3],
) -> Vec<([f64; 3], f64)> {
    let cell = spec.da * (1.0 + spec.gap);
    let dims = extent.map(|e| ((e / cell).ceil() as usize).max(1));
    let mut grid: HashMap<(usize, usize, usize), Vec<usize>> = HashMap::new();
    let key = |x: &[f64; 3]| {
        let k = |a: usize| ((x[a] / cell).floor().max(0.0) as usize).min(dims[a] - 1);
        (k(0), k(1), k(2))
    };
    let mut placed: Vec<([f64; 3], f64)> = Vec::new();
    for &d in diams {
        let r = 0.5 * d;
        for _ in 0..spec.attempts {
            let x = sample(r, rng);
            let (i, j, k) = key(&x);
            let mut ok = true;
            'near: for a in i.saturating_sub(1)..=(i + 1).min(dims[0] - 1) {
                for b in j.saturating_sub(1)..=(j + 1).min(dims[1] - 1) {
                    for c in k.saturating_sub(1)..=(k + 1).min(dims[2] - 1) {
                        if let Some(list) = grid.get(&(a, b, c)) {
                            for &o in list {
                                let (y, ro) = placed[o];
                                let dd = (0..3).map(|q| (x[q] - y[q]).powi(2)).sum::<f64>();
                                if dd < ((1.0 + spec.gap) * (r + ro)).powi(2) {
                                    ok = false;
                                    break 'near;
                                }
                            }
                        }
                    }
                }
            }
            if ok {
                grid.entry(key(&x)).or_default().push(placed.len());
                placed.push((x, r));
                break;
            }
        }
    }
    placed
}

/// Assembles a `Particles` value: surface nodes (already ordered vertices, edges, faces)
/// then the interior particles.
fn assemble(
    specimen: Specimen,
    spec: &SyntheticSpec,
    surface: Vec<([f64; 3], NodeKind)>,
    faces: Vec<SurfaceFace>,
    interior: Vec<([f64; 3], f64)>,
    target: f64,
) -> Particles {
    let mut positions = Vec::new();
    let mut diameters = Vec::new();
    let mut kinds = Vec::new();
    for (x, k) in surface {
        positions.push(x);
        diameters.push(0.0);
        kinds.push(k);
    }
    let mut placed_volume = 0.0;
    for (x, r) in interior {
        positions.push(x);
        diameters.push(2.0 * r);
        kinds.push(NodeKind::Interior);
        placed_volume += 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    }
    let n = positions.len();
    Particles {
        specimen,
        grading: Grading {
            fuller_n: 0.5,
            d0: spec.d0,
            da: spec.da,
        },
        aggregate_fraction: spec.fraction,
        target_volume: target,
        placed_volume,
        scheme: "synthetic".into(),
        gap_factor: spec.gap,
        positions,
        diameters,
        kinds,
        intensity: vec![0.0; n],
        faces,
        zoning: None,
    }
}

/// A box `[0, lx] × [0, ly] × [0, lz]` (a `Cube` when all sides are equal).
pub fn box_particles(size: [f64; 3], spec: &SyntheticSpec) -> Particles {
    let div = size.map(|l| ((l / spec.spacing).round() as usize).max(1));
    let h = [0, 1, 2].map(|a| size[a] / div[a] as f64);
    // classify grid points on the surface
    let mut by_kind: [Vec<[usize; 3]>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for i in 0..=div[0] {
        for j in 0..=div[1] {
            for k in 0..=div[2] {
                let g = [i, j, k];
                let on = (0..3).filter(|&a| g[a] == 0 || g[a] == div[a]).count();
                if on > 0 {
                    by_kind[3 - on].push(g);
                }
            }
        }
    }
    let kinds = [NodeKind::Vertex, NodeKind::Edge, NodeKind::Face];
    let mut index: HashMap<[usize; 3], u32> = HashMap::new();
    let mut surface = Vec::new();
    for (c, list) in by_kind.iter().enumerate() {
        for g in list {
            index.insert(*g, surface.len() as u32);
            let x = [0, 1, 2].map(|a| {
                if g[a] == div[a] {
                    size[a]
                } else {
                    g[a] as f64 * h[a]
                }
            });
            surface.push((x, kinds[c]));
        }
    }
    let mut faces = Vec::new();
    for axis in 0..3 {
        for (side, label_sign) in [(0usize, '-'), (1, '+')] {
            let label = format!("{}{}", ['x', 'y', 'z'][axis], label_sign);
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let fixed = if side == 0 { 0 } else { div[axis] };
            let at = |a: usize, b: usize| {
                let mut g = [0; 3];
                g[axis] = fixed;
                g[u] = a;
                g[v] = b;
                index[&g]
            };
            let mut nodes = Vec::new();
            for a in 0..=div[u] {
                for b in 0..=div[v] {
                    nodes.push(at(a, b));
                }
            }
            nodes.sort_unstable();
            let mut triangles = Vec::new();
            for a in 0..div[u] {
                for b in 0..div[v] {
                    // e_u × e_v = +e_axis: counter-clockwise seen from +axis
                    let (p, q, r, s) = (at(a, b), at(a + 1, b), at(a + 1, b + 1), at(a, b + 1));
                    if side == 1 {
                        triangles.push([p, q, r]);
                        triangles.push([p, r, s]);
                    } else {
                        triangles.push([p, r, q]);
                        triangles.push([p, s, r]);
                    }
                }
            }
            faces.push(SurfaceFace {
                label,
                nodes,
                triangles,
            });
        }
    }
    let volume = size[0] * size[1] * size[2];
    let target = spec.fraction * volume;
    let mut rng = Pcg64Mcg::seed_from_u64(spec.seed);
    let diams = diameters(spec, target, &mut rng);
    let margin = 0.25 * spec.d0;
    let interior = place(spec, size, &diams, &mut rng, |r, rng| {
        [0, 1, 2].map(|a| {
            let lo = r + margin;
            let hi = (size[a] - r - margin).max(lo);
            lo + (hi - lo) * rng.random::<f64>()
        })
    });
    let specimen = if size[0] == size[1] && size[1] == size[2] {
        Specimen::Cube { edge: size[0] }
    } else {
        Specimen::Prism {
            lx: size[0],
            ly: size[1],
            lz: size[2],
        }
    };
    assemble(specimen, spec, surface, faces, interior, target)
}

/// A cylinder of diameter `diameter` and height `height`, axis z at `(D/2, D/2)`: rim
/// rings (Edge), mantle rings and cap grid points (Face). Cap faces carry nodes only (no
/// triangles); the mantle carries its quad-split triangles.
pub fn cylinder_particles(diameter: f64, height: f64, spec: &SyntheticSpec) -> Particles {
    let r = 0.5 * diameter;
    let ctr = [r, r];
    let nt = ((std::f64::consts::PI * diameter / spec.spacing).round() as usize).max(3);
    let nz = ((height / spec.spacing).round() as usize).max(1);
    let ring = |k: usize, z: f64| -> Vec<[f64; 3]> {
        (0..nt)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * (i as f64 + 0.5 * (k % 2) as f64) / nt as f64;
                [ctr[0] + r * a.cos(), ctr[1] + r * a.sin(), z]
            })
            .collect()
    };
    let mut surface: Vec<([f64; 3], NodeKind)> = Vec::new();
    // rims (edges) first, then mantle rings, then cap interiors
    for x in ring(0, 0.0) {
        surface.push((x, NodeKind::Edge));
    }
    for x in ring(nz, height) {
        surface.push((x, NodeKind::Edge));
    }
    for k in 1..nz {
        for x in ring(k, height * k as f64 / nz as f64) {
            surface.push((x, NodeKind::Face));
        }
    }
    let ring_index = |k: usize, i: usize| -> u32 {
        let i = i % nt;
        (match k {
            0 => i,
            k if k == nz => nt + i,
            k => 2 * nt + (k - 1) * nt + i,
        }) as u32
    };
    let mut caps: [Vec<u32>; 2] = [Vec::new(), Vec::new()];
    let h = spec.spacing;
    let m = (r / h).floor() as i64;
    for (c, z) in [(0usize, 0.0), (1, height)] {
        for a in -m..=m {
            for b in -m..=m {
                let (dx, dy) = (a as f64 * h, b as f64 * h);
                if (dx * dx + dy * dy).sqrt() < r - 0.6 * h {
                    caps[c].push(surface.len() as u32);
                    surface.push(([ctr[0] + dx, ctr[1] + dy, z], NodeKind::Face));
                }
            }
        }
    }
    let mut side_tris = Vec::new();
    for k in 0..nz {
        for i in 0..nt {
            // staggered rings (odd rings turned by half a step): the antiprism pattern,
            // counter-clockwise seen from outside
            let (p, q) = (ring_index(k, i), ring_index(k, i + 1));
            let (s, t) = (ring_index(k + 1, i), ring_index(k + 1, i + 1));
            if k % 2 == 0 {
                side_tris.push([p, q, s]);
                side_tris.push([q, t, s]);
            } else {
                side_tris.push([p, q, t]);
                side_tris.push([p, t, s]);
            }
        }
    }
    let side_nodes: Vec<u32> = (0..((nz + 1) * nt) as u32).collect();
    let mut bottom: Vec<u32> = (0..nt as u32).collect();
    bottom.extend(&caps[0]);
    let mut top: Vec<u32> = (nt as u32..2 * nt as u32).collect();
    top.extend(&caps[1]);
    let faces = vec![
        SurfaceFace {
            label: "z-".into(),
            nodes: bottom,
            triangles: Vec::new(),
        },
        SurfaceFace {
            label: "z+".into(),
            nodes: top,
            triangles: Vec::new(),
        },
        SurfaceFace {
            label: "side".into(),
            nodes: side_nodes,
            triangles: side_tris,
        },
    ];
    let volume = std::f64::consts::PI * r * r * height;
    let target = spec.fraction * volume;
    let mut rng = Pcg64Mcg::seed_from_u64(spec.seed);
    let diams = diameters(spec, target, &mut rng);
    let margin = 0.25 * spec.d0;
    let interior = place(
        spec,
        [diameter, diameter, height],
        &diams,
        &mut rng,
        |rp, rng| {
            let rmax = (r - rp - margin).max(0.0);
            loop {
                let x = [
                    ctr[0] + rmax * (2.0 * rng.random::<f64>() - 1.0),
                    ctr[1] + rmax * (2.0 * rng.random::<f64>() - 1.0),
                ];
                if (x[0] - ctr[0]).powi(2) + (x[1] - ctr[1]).powi(2) <= rmax * rmax {
                    let lo = rp + margin;
                    let hi = (height - rp - margin).max(lo);
                    return [x[0], x[1], lo + (hi - lo) * rng.random::<f64>()];
                }
            }
        },
    );
    assemble(
        Specimen::Cylinder { diameter, height },
        spec,
        surface,
        faces,
        interior,
        target,
    )
}

/// Uniform random points in the unit cube (benchmarks).
pub fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut r = Pcg64Mcg::seed_from_u64(seed);
    (0..n)
        .map(|_| [r.random::<f64>(), r.random::<f64>(), r.random::<f64>()])
        .collect()
}

/// An LDPM-like point set of about `n` points in a unit cube: uniform random interior
/// points plus regular grids on the six faces (coplanar and cocircular points), with the
/// face grid about as dense as the interior.
pub fn ldpm_like_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    // interior density ρ = n_int, face grid spacing ≈ ρ^(-1/3): 6 k² + n_int = n
    let k = ((n as f64).cbrt()).round().max(2.0) as usize;
    let mut pts = Vec::new();
    let h = 1.0 / k as f64;
    for i in 0..=k {
        for j in 0..=k {
            for l in 0..=k {
                let g = [i, j, l];
                if g.iter().any(|&c| c == 0 || c == k) {
                    pts.push(g.map(|c| if c == k { 1.0 } else { c as f64 * h }));
                }
            }
        }
    }
    let interior = n.saturating_sub(pts.len());
    let mut r = Pcg64Mcg::seed_from_u64(seed);
    for _ in 0..interior {
        pts.push([0, 1, 2].map(|_| 0.5 * h + (1.0 - h) * r.random::<f64>()));
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;
    use ldpm_formats::Artifact;

    #[test]
    fn box_is_valid_and_ordered() {
        let p = box_particles([60.0, 40.0, 30.0], &SyntheticSpec::default());
        p.validate().unwrap();
        assert_eq!(p.faces.len(), 6);
        assert_eq!(
            p.kinds.iter().filter(|k| **k == NodeKind::Vertex).count(),
            8
        );
        assert!(p.len() - p.surface_count() > 20);
        // triangles are counter-clockwise seen from outside
        for f in &p.faces {
            let axis = (f.label.as_bytes()[0] - b'x') as usize;
            let sign = if f.label.ends_with('+') { 1.0 } else { -1.0 };
            for t in &f.triangles {
                let x = t.map(|i| p.positions[i as usize]);
                let u = [0, 1, 2].map(|a| x[1][a] - x[0][a]);
                let v = [0, 1, 2].map(|a| x[2][a] - x[0][a]);
                let n = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                assert!(n[axis] * sign > 0.0, "{} {t:?}", f.label);
            }
        }
    }

    #[test]
    fn cylinder_is_valid() {
        let p = cylinder_particles(50.0, 80.0, &SyntheticSpec::default());
        p.validate().unwrap();
        for (x, k) in p.positions.iter().zip(&p.kinds) {
            let rr = ((x[0] - 25.0).powi(2) + (x[1] - 25.0).powi(2)).sqrt();
            assert!(rr <= 25.0 + 1e-9);
            if *k == NodeKind::Edge {
                assert!(x[2] == 0.0 || x[2] == 80.0);
            }
        }
    }
}
