//! LDPM tessellation: hand-computed single tets, volumes, closed cells, mass and inertia
//! sums, boundary sets, determinism.

use ldpm_formats::particles::{Grading, NodeKind, Particles, Specimen};
use ldpm_formats::tessellation::{NO_NEIGHBOR, Tessellation};
use tessellate::ldpm::{EDGES, FACETS, tet_facets, tet_points};
use tessellate::synthetic::{SyntheticSpec, box_particles, cylinder_particles};
use tessellate::{Params, tessellate};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn close3(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|k| close(a[k], b[k], tol))
}

/// The reference's table (§5.3): facets 2e, 2e+1 on edge e through the faces opposite the
/// two remaining vertices, lower first.
#[test]
fn facet_order_is_the_reference_order() {
    let want = [
        ((0, 1), 2),
        ((0, 1), 3),
        ((0, 2), 1),
        ((0, 2), 3),
        ((0, 3), 1),
        ((0, 3), 2),
        ((1, 2), 0),
        ((1, 2), 3),
        ((1, 3), 0),
        ((1, 3), 2),
        ((2, 3), 0),
        ((2, 3), 1),
    ];
    for (f, &(edge, opp)) in want.iter().enumerate() {
        assert_eq!(EDGES[FACETS[f].0], edge, "facet {f}");
        assert_eq!(FACETS[f].1, opp, "facet {f}");
    }
}

/// Regular tet with equal diameters: by symmetry the edge points are the edge midpoints,
/// the face points the face centroids, the tet point the centroid; every facet lies in the
/// bisector plane of its edge with area √2/6 (edge 2√2), and all 24 sub-tets have V/24.
#[test]
fn regular_tet_hand_values() {
    let x = [
        [1.0, 1.0, 1.0],
        [-1.0, 1.0, -1.0],
        [1.0, -1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let v = [0u32, 1, 2, 3];
    let r = [0.4; 4];
    let p = tet_points(v, x, r);
    for (e, &(a, b)) in EDGES.iter().enumerate() {
        let mid = [0, 1, 2].map(|k| 0.5 * (x[a][k] + x[b][k]));
        assert!(close3(p.e[e], mid, 1e-12), "edge {e}");
    }
    for k in 0..4 {
        assert!(close3(p.f[k], x[k].map(|c| -c / 3.0), 1e-12), "face {k}");
    }
    assert!(close3(p.t, [0.0; 3], 1e-12));
    let f = tet_facets(v, x, &p);
    let area = 2f64.sqrt() / 6.0;
    let vol = 16.0 / 6.0;
    for (i, g) in f.iter().enumerate() {
        let (e, k) = FACETS[i];
        let (a, b) = EDGES[e];
        assert_eq!(g.nodes, [a as u32, b as u32]);
        assert!(close(g.true_area, area, 1e-12), "{i}: {}", g.true_area);
        assert!(close(g.area, area, 1e-12), "{i}: projected {}", g.area);
        let n = [0, 1, 2].map(|c| (x[b][c] - x[a][c]) / 8f64.sqrt());
        assert!(close3(g.n, n, 1e-12));
        assert!(close3(g.true_normal, n, 1e-12), "facet ⟂ edge");
        assert!(close(g.length, 8f64.sqrt(), 1e-12));
        let c = [0, 1, 2].map(|q| (p.t[q] + p.f[k][q] + p.e[e][q]) / 3.0);
        assert!(close3(g.centroid, c, 1e-12));
        assert!(close(g.sub_volumes[0], vol / 24.0, 1e-12));
        assert!(close(g.sub_volumes[1], vol / 24.0, 1e-12));
        // m, l: orthonormal frame with n
        let dot = |u: [f64; 3], w: [f64; 3]| u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
        assert!(dot(g.m, g.n).abs() < 1e-15 && dot(g.l, g.n).abs() < 1e-15);
        assert!(dot(g.m, g.l).abs() < 1e-15 && close(dot(g.l, g.l), 1.0, 1e-15));
    }
}

/// Unequal diameters, hand-computed from the formulas of §5.2.
#[test]
fn unequal_diameters_hand_values() {
    let x = [
        [0.0, 0.0, 0.0],
        [10.0, 0.0, 0.0],
        [0.0, 10.0, 0.0],
        [0.0, 0.0, 10.0],
    ];
    // edge (0,1) with r0 = 2, r1 = 3: gap 5, E = x1 + 5.5 (x0 − x1)/10 = (4.5, 0, 0)
    let p = tet_points([0, 1, 2, 3], x, [2.0, 3.0, 1.0, 1.0]);
    assert!(close3(p.e[0], [4.5, 0.0, 0.0], 1e-12));
    // same gap rule on (0,2): gap 10 − 3 = 7, E = x2 + (1 + 3.5)(x0 − x2)/10 = (0, 5.5, 0)
    assert!(close3(p.e[1], [0.0, 5.5, 0.0], 1e-12));
    // all radii 1: face (0,1,2) point
    //   P0 = E12 + ½(5√2 − 1)(x0 − E12)/(5√2)  = 2.5 + 1/(2√2) in x and y
    //   P1 = E02 + ½(5√5 − 1)(x1 − E02)/(5√5), P2 symmetric
    //   F3 = ((10 + 1/(2√2) − 1/(2√5))/3, same, 0)
    let p = tet_points([0, 1, 2, 3], x, [1.0; 4]);
    let s2 = 2f64.sqrt();
    let s5 = 5f64.sqrt();
    let fx = (10.0 + 1.0 / (2.0 * s2) - 1.0 / (2.0 * s5)) / 3.0;
    assert!(close3(p.f[3], [fx, fx, 0.0], 1e-12), "{:?} vs {fx}", p.f[3]);
    // the face points do not depend on the local order of the vertices
    let q = tet_points([3, 1, 2, 0], [x[3], x[1], x[2], x[0]], [1.0; 4]);
    assert_eq!(q.f[0], p.f[3]);
    assert_eq!(q.e[3], p.e[3]);
}

/// A thin tet of four equal surface nodes (four mantle nodes of the seed cylinder, 58 mm
/// long and a fraction of a millimetre thick, kept with `--keep-face-tets`):
/// the reference construction puts its tet point outside it (|x_v − F_v| < r_v), which
/// inverts facets; the repaired points lie inside, every sub-volume is positive and the 24
/// sub-tets still tile the tet. A regular tet is left untouched.
#[test]
fn thin_tet_points_are_pulled_inside() {
    let x = [
        [0.0, 0.0, 0.0],
        [-0.068, 0.073, 58.406],
        [-0.025, 0.027, 37.735],
        [-0.252, 0.270, 31.387],
    ];
    let v = [0, 1, 2, 3];
    // orient positively
    let det = |x: &[[f64; 3]; 4]| {
        let d = |k: usize| [x[k][0] - x[0][0], x[k][1] - x[0][1], x[k][2] - x[0][2]];
        let (a, b, c) = (d(1), d(2), d(3));
        a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0])
    };
    let x = if det(&x) > 0.0 {
        x
    } else {
        [x[1], x[0], x[2], x[3]]
    };
    let vol = det(&x) / 6.0;
    let r = [2.2; 4]; // 1.1 d_0 / 2 with d_0 = 4
    let p = tet_points(v, x, r);
    assert!(p.repaired & 16 != 0, "tet point not repaired: {p:?}");
    // barycentric coordinates of T all at least the margin
    for q in 0..4 {
        let mut y = x;
        y[q] = p.t;
        assert!(
            det(&y) / det(&x) >= tessellate::ldpm::REPAIR_MARGIN * (1.0 - 1e-9),
            "{q}"
        );
    }
    let fs = tet_facets(v, x, &p);
    let mut total = 0.0;
    for g in &fs {
        assert!(g.sub_volumes[0] > 0.0 && g.sub_volumes[1] > 0.0, "{g:?}");
        assert!(
            g.true_normal
                .iter()
                .zip(&g.n)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                > 0.0
        );
        total += g.sub_volumes[0] + g.sub_volumes[1];
    }
    assert!(
        close(total, vol, 1e-12 * vol.abs().max(1.0)),
        "{total} vs {vol}"
    );
    // a regular tet: nothing moves
    let reg = [
        [0.0, 0.0, 0.0],
        [10.0, 0.0, 0.0],
        [0.0, 10.0, 0.0],
        [0.0, 0.0, 10.0],
    ];
    assert_eq!(tet_points(v, reg, [2.0, 3.0, 1.0, 1.0]).repaired, 0);
}

/// A single tet through the whole tool: positive orientation, 12 facets, cells = V.
#[test]
fn single_tet_through_tessellate() {
    let x = vec![
        [0.0, 0.0, 0.0],
        [0.0, 10.0, 0.0],
        [10.0, 0.0, 0.0],
        [0.0, 0.0, 10.0],
    ];
    let p = Particles {
        specimen: Specimen::Cube { edge: 10.0 },
        grading: Grading {
            fuller_n: 0.5,
            d0: 1.0,
            da: 2.0,
        },
        aggregate_fraction: 0.0,
        target_volume: 0.0,
        placed_volume: 0.0,
        scheme: "test".into(),
        gap_factor: 0.0,
        positions: x,
        diameters: vec![2.0, 2.0, 2.0, 2.0],
        kinds: vec![NodeKind::Interior; 4],
        intensity: vec![0.0; 4],
        faces: vec![],
        zoning: None,
    };
    let out = tessellate(&p, &Params::default(), &[]).unwrap();
    let t = &out.tess;
    assert_eq!(t.tets.len(), 1);
    assert_eq!(t.tet_neighbors[0], [NO_NEIGHBOR; 4]);
    assert_eq!(t.facets.len(), 12);
    let v: f64 = t.cells.volume.iter().sum();
    assert!(close(v, 1000.0 / 6.0, 1e-12), "{v}");
    let m: f64 = t.cells.mass.iter().sum();
    assert!(close(m, 2.4e-9 * 1000.0 / 6.0, 1e-21));
    for k in 0..12 {
        let [i, j] = t.facets.nodes[k];
        assert!(i < j);
        let xi = t.nodes.positions[i as usize];
        let xj = t.nodes.positions[j as usize];
        let l = ((0..3).map(|c| (xj[c] - xi[c]).powi(2)).sum::<f64>()).sqrt();
        assert!(close(t.facets.length[k], l, 1e-12));
        assert!(close3(
            t.facets.normal[k],
            [0, 1, 2].map(|c| (xj[c] - xi[c]) / l),
            1e-12
        ));
    }
}

fn volume_sum(t: &Tessellation) -> f64 {
    t.cells.volume.iter().sum()
}

#[test]
fn cube_and_prism_cells_fill_the_specimen() {
    let spec = SyntheticSpec::default();
    for size in [[60.0, 60.0, 60.0], [100.0, 30.0, 40.0]] {
        let p = box_particles(size, &spec);
        let out = tessellate(&p, &Params::default(), &[]).unwrap();
        let v = size[0] * size[1] * size[2];
        let rel = (volume_sum(&out.tess) - v) / v;
        eprintln!(
            "{size:?}: cell volume rel error {rel:e}, report {:?}",
            out.report.facet_quality
        );
        assert!(rel.abs() < 1e-9, "{size:?}: {rel:e}");
        assert!((out.report.cell_vs_specimen - rel).abs() < 1e-15);
        // every sub-volume positive: no inverted facet on these inputs
        assert_eq!(out.report.facet_quality.negative_sub_volumes, 0, "{size:?}");
        assert_eq!(out.report.facet_quality.inverted, 0, "{size:?}");
        assert!(out.report.facet_quality.min_area > 0.0);
    }
}

/// Volume of the convex hull by the divergence theorem over the Delaunay hull faces only.
fn hull_volume(t: &Tessellation) -> f64 {
    let x = &t.nodes.positions;
    let mut v = 0.0;
    for (tet, nb) in t.tets.iter().zip(&t.tet_neighbors) {
        for i in 0..4 {
            if nb[i] != NO_NEIGHBOR {
                continue;
            }
            // cone from the origin over the face, oriented as the tet with vertex i at O
            let mut c = tet.map(|k| x[k as usize]);
            c[i] = [0.0; 3];
            v += tessellate::predicates::det6(&c[0], &c[1], &c[2], &c[3]) / 6.0;
        }
    }
    v
}

#[test]
fn cylinder_cells_fill_the_polygonal_hull() {
    let p = cylinder_particles(60.0, 90.0, &SyntheticSpec::default());
    let out = tessellate(&p, &Params::default(), &[]).unwrap();
    let hull = hull_volume(&out.tess);
    let rel = (volume_sum(&out.tess) - hull) / hull;
    eprintln!(
        "cylinder: cells vs hull rel error {rel:e}; hull/cylinder {}",
        hull / (std::f64::consts::PI * 30.0 * 30.0 * 90.0)
    );
    assert!(rel.abs() < 1e-9, "{rel:e}");
    // the polygonal hull is inscribed in the cylinder
    let cyl = std::f64::consts::PI * 30.0 * 30.0 * 90.0;
    assert!(hull < cyl && hull > 0.97 * cyl, "{hull} vs {cyl}");
}

/// Every cell that does not touch the specimen surface is closed: the area vectors of its
/// facets (true areas, outward) sum to zero.
#[test]
fn interior_cells_are_closed() {
    let p = box_particles([60.0, 60.0, 60.0], &SyntheticSpec::default());
    let out = tessellate(&p, &Params::default(), &[]).unwrap();
    let t = &out.tess;
    let n = t.nodes.positions.len();
    let mut on_hull = vec![false; n];
    for (tet, nb) in t.tets.iter().zip(&t.tet_neighbors) {
        for i in 0..4 {
            if nb[i] == NO_NEIGHBOR {
                for (k, &v) in tet.iter().enumerate() {
                    if k != i {
                        on_hull[v as usize] = true;
                    }
                }
            }
        }
    }
    let mut sum = vec![[0.0f64; 3]; n];
    let mut total = vec![0.0f64; n];
    for (ti, tet) in t.tets.iter().enumerate() {
        let x = tet.map(|k| t.nodes.positions[k as usize]);
        for g in tet_facets(*tet, x, &out.points[ti]) {
            for (node, s) in [(g.nodes[0], 1.0), (g.nodes[1], -1.0)] {
                for c in 0..3 {
                    sum[node as usize][c] += s * g.true_area * g.true_normal[c];
                }
                total[node as usize] += g.true_area;
            }
        }
    }
    let mut checked = 0;
    let mut worst = 0.0f64;
    for i in 0..n {
        if on_hull[i] {
            continue;
        }
        let mag = (sum[i][0].powi(2) + sum[i][1].powi(2) + sum[i][2].powi(2)).sqrt();
        worst = worst.max(mag / total[i]);
        checked += 1;
    }
    eprintln!("closed cells: {checked} interior cells, worst residual {worst:e}");
    assert!(checked > 100, "{checked}");
    assert!(worst < 1e-9, "worst closure residual {worst:e}");
}

/// Σ cell masses = ρV and Σ cell inertias (moved to the origin by the parallel-axis
/// theorem) = the inertia tensor of the solid box about the origin.
#[test]
fn masses_and_inertias_sum_to_the_specimen() {
    let size = [80.0, 50.0, 40.0];
    let p = box_particles(size, &SyntheticSpec::default());
    let rho = 2.4e-9;
    let out = tessellate(&p, &Params::default(), &[]).unwrap();
    let t = &out.tess;
    let [a, b, c] = size;
    let v = a * b * c;
    let m: f64 = t.cells.mass.iter().sum();
    assert!(((m - rho * v) / (rho * v)).abs() < 1e-9);
    // second moments about the origin: Q_O = Q_P + S xᵀ + x Sᵀ + m x xᵀ
    let mut q = [[0.0f64; 3]; 3];
    for i in 0..t.nodes.positions.len() {
        let mi = t.cells.mass[i];
        let x = t.nodes.positions[i];
        let s = t.cells.centroid_offset[i].map(|c| c * mi);
        let j = t.cells.inertia[i];
        let ij = [[j[0], j[3], j[5]], [j[3], j[1], j[4]], [j[5], j[4], j[2]]];
        let half_tr = 0.5 * (j[0] + j[1] + j[2]);
        for r in 0..3 {
            for k in 0..3 {
                let qp = if r == k { half_tr } else { 0.0 } - ij[r][k];
                q[r][k] += qp + s[r] * x[k] + x[r] * s[k] + mi * x[r] * x[k];
            }
        }
    }
    let qx = [
        [
            a * a * a * b * c / 3.0,
            a * a * b * b * c / 4.0,
            a * a * b * c * c / 4.0,
        ],
        [
            a * a * b * b * c / 4.0,
            a * b * b * b * c / 3.0,
            a * b * b * c * c / 4.0,
        ],
        [
            a * a * b * c * c / 4.0,
            a * b * b * c * c / 4.0,
            a * b * c * c * c / 3.0,
        ],
    ]
    .map(|r| r.map(|e| rho * e));
    let tr = |m: &[[f64; 3]; 3]| m[0][0] + m[1][1] + m[2][2];
    let inertia = |m: &[[f64; 3]; 3]| {
        let t = tr(m);
        [0, 1, 2].map(|r| [0, 1, 2].map(|k| if r == k { t } else { 0.0 } - m[r][k]))
    };
    let (ig, iw) = (inertia(&q), inertia(&qx));
    let scale = iw[0][0].abs();
    eprintln!("mass rel error {:e}", (m - rho * v) / (rho * v));
    let worst = (0..9)
        .map(|e| ((ig[e / 3][e % 3] - iw[e / 3][e % 3]) / scale).abs())
        .fold(0.0, f64::max);
    eprintln!("inertia worst rel error {worst:e}");
    for r in 0..3 {
        for k in 0..3 {
            assert!(
                ((ig[r][k] - iw[r][k]) / scale).abs() < 1e-9,
                "I[{r}][{k}] = {} vs {}",
                ig[r][k],
                iw[r][k]
            );
        }
    }
    // the lumped diagonal is positive everywhere
    for i in 0..t.nodes.positions.len() {
        assert!(t.cells.lumped_mass(i).iter().all(|&x| x > 0.0));
    }
}

#[test]
fn boundary_sets_and_diameters_are_carried_over() {
    let p = box_particles([40.0, 40.0, 40.0], &SyntheticSpec::default());
    let out = tessellate(&p, &Params::default(), &[]).unwrap();
    let t = &out.tess;
    assert_eq!(t.boundary.len(), 6);
    for (b, f) in t.boundary.iter().zip(&p.faces) {
        assert_eq!(
            (&b.label, &b.nodes, &b.triangles),
            (&f.label, &f.nodes, &f.triangles)
        );
    }
    for (i, k) in p.kinds.iter().enumerate() {
        let want = if *k == NodeKind::Interior {
            p.diameters[i]
        } else {
            1.1 * 4.0
        };
        assert_eq!(t.nodes.diameters[i], want);
    }
    ldpm_formats::Artifact::validate(t).unwrap();
}

#[test]
fn one_and_two_threads_give_identical_bytes() {
    let p = box_particles([50.0, 50.0, 50.0], &SyntheticSpec::default());
    let prov = ldpm_formats::Provenance::new("test", "0", "{}", None);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let out = tessellate(&p, &Params::default(), &[]).unwrap();
            ldpm_formats::container::to_bytes(&prov, &out.tess).unwrap()
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn degenerate_particles_are_input_errors() {
    let mut p = box_particles([40.0, 40.0, 40.0], &SyntheticSpec::default());
    for x in &mut p.positions {
        x[2] = 0.0;
    }
    match tessellate(&p, &Params::default(), &[]) {
        Err(tessellate::TessellateError::Input(m)) => {
            assert!(m.contains("coincide") || m.contains("coplanar"), "{m}")
        }
        other => panic!("{other:?}"),
    }
    let p = box_particles([40.0, 40.0, 40.0], &SyntheticSpec::default());
    let bad = Params {
        density: -1.0,
        ..Params::default()
    };
    assert!(
        matches!(tessellate(&p, &bad, &[]), Err(tessellate::TessellateError::Param(e)) if e.name == "density" && e.value == "-1")
    );
}
