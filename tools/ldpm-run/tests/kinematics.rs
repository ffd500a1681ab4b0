//! Kinematics: rigid motions give no strain; affine fields give the exact facet strains.

mod common;

use ldpm_run::law::elastic::Elastic;
use ldpm_run::model::Model;
use ldpm_run::solver::{Solver, State, facet_strain};

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn matvec(e: [[f64; 3]; 3], x: [f64; 3]) -> [f64; 3] {
    [dot(e[0], x), dot(e[1], x), dot(e[2], x)]
}

fn model() -> Model {
    Model::new(&common::box_tess([30.0, 24.0, 36.0], 4.0, 3), None)
}

#[test]
fn rigid_translation_and_small_rotation_give_zero_strain() {
    let m = model();
    let t = [0.3, -0.2, 0.7];
    let w = [1e-3, -2e-3, 1.5e-3];
    let q: Vec<[f64; 6]> = m
        .positions
        .iter()
        .map(|&x| {
            let r = cross(w, x);
            [t[0] + r[0], t[1] + r[1], t[2] + r[2], w[0], w[1], w[2]]
        })
        .collect();
    let mut worst: f64 = 0.0;
    for f in 0..m.facet_count() {
        let [i, j] = m.facet_nodes[f];
        let e = facet_strain(&m.facet_geom[f], &q[i as usize], &q[j as usize]);
        worst = worst.max(e.iter().fold(0.0, |a, v| a.max(v.abs())));
    }
    assert!(worst < 1e-12, "largest strain of a rigid motion: {worst:e}");
}

#[test]
fn affine_fields_give_exact_facet_strains() {
    let m = model();
    // Symmetric E with zero rotations: strains n·E·n, m·E·n, l·E·n.
    let s = [
        [1e-3, 2e-4, -3e-4],
        [2e-4, -5e-4, 1e-4],
        [-3e-4, 1e-4, 8e-4],
    ];
    // A general E = S + W with the rotations of its skew part: the rotation part adds no
    // strain, so the strains are those of S.
    let wv = [2e-4, -1e-4, 3e-4];
    let wmat = [
        [0.0, -wv[2], wv[1]],
        [wv[2], 0.0, -wv[0]],
        [-wv[1], wv[0], 0.0],
    ];
    let mut egen = s;
    for a in 0..3 {
        for b in 0..3 {
            egen[a][b] += wmat[a][b];
        }
    }
    for (e, theta) in [(s, [0.0; 3]), (egen, wv)] {
        let q: Vec<[f64; 6]> = m
            .positions
            .iter()
            .map(|&x| {
                let u = matvec(e, x);
                [u[0], u[1], u[2], theta[0], theta[1], theta[2]]
            })
            .collect();
        let mut worst: f64 = 0.0;
        for f in 0..m.facet_count() {
            let g = &m.facet_geom[f];
            let [i, j] = m.facet_nodes[f];
            let got = facet_strain(g, &q[i as usize], &q[j as usize]);
            let sn = matvec(s, g.n);
            let want = [dot(g.n, sn), dot(g.m, sn), dot(g.l(), sn)];
            for k in 0..3 {
                worst = worst.max((got[k] - want[k]).abs());
            }
        }
        assert!(worst < 1e-12, "patch test error {worst:e}");
    }
}

#[test]
fn internal_forces_are_globally_balanced() {
    // Each facet acts on I and J with equal and opposite forces and moments that balance
    // about any point, so the net force and the net moment about the origin vanish for any
    // displacement field. (Interior nodes are NOT individually in equilibrium under a
    // uniform strain: forces use the projected area times the edge direction, whose sum
    // over a cell does not close; see docs/VALIDATION.md.)
    let m = model();
    let law = Elastic::new(60000.0, 0.25);
    let cons = ldpm_run::bc::Constraints::none();
    let mut solver = Solver::new(&m, &cons, 1.0, 0.0);
    let mut st: State<()> = State::new(&m, 0);
    for (k, u) in st.u.iter_mut().enumerate() {
        let h = |d: u64| {
            (ldpm_formats::seed::splitmix64(k as u64 * 6 + d) >> 11) as f64 / (1u64 << 53) as f64
                - 0.5
        };
        *u = [
            1e-3 * h(0),
            1e-3 * h(1),
            1e-3 * h(2),
            1e-4 * h(3),
            1e-4 * h(4),
            1e-4 * h(5),
        ];
    }
    solver.evaluate(&m, &law, &mut st);
    let f = solver.node_forces();
    let (mut net, mut mom, mut scale) = ([0.0; 3], [0.0; 3], 0.0f64);
    for (i, v) in f.iter().enumerate() {
        let r = cross(m.positions[i], [v[0], v[1], v[2]]);
        for a in 0..3 {
            net[a] += v[a];
            mom[a] += v[3 + a] + r[a];
            scale = scale.max(v[a].abs());
        }
    }
    let size = 36.0;
    for a in 0..3 {
        assert!(net[a].abs() < 1e-9 * scale, "net force {net:?} vs {scale}");
        assert!(mom[a].abs() < 1e-9 * scale * size, "net moment {mom:?}");
    }
}
