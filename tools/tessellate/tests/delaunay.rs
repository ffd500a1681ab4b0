//! Delaunay invariants (exact empty sphere on every interior face, orientation, neighbour
//! symmetry, Euler characteristic) on random, lattice and LDPM-like point sets, and equality
//! with a brute-force construction on small sets.

use tessellate::delaunay::{check, tetrahedralize, total_volume};
use tessellate::predicates::{in_sphere, orient};
use tessellate::synthetic::{ldpm_like_points, random_points};

fn lattice(k: usize, h: f64) -> Vec<[f64; 3]> {
    let mut p = Vec::new();
    for i in 0..k {
        for j in 0..k {
            for l in 0..k {
                p.push([i as f64 * h, j as f64 * h, l as f64 * h]);
            }
        }
    }
    p
}

/// All tets whose (perturbed) circumsphere contains no other point: O(n^5).
fn brute_force(p: &[[f64; 3]]) -> Vec<[u32; 4]> {
    let n = p.len();
    let mut out = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    let o = orient(&p[a], &p[b], &p[c], &p[d]);
                    if o == 0 {
                        continue;
                    }
                    let t = if o > 0 { [a, b, c, d] } else { [b, a, c, d] };
                    let empty = (0..n).filter(|q| !t.contains(q)).all(|q| {
                        let keys = [t[0] as u32, t[1] as u32, t[2] as u32, t[3] as u32, q as u32];
                        !in_sphere(t.map(|i| &p[i]), &p[q], keys)
                    });
                    if empty {
                        out.push([a as u32, b as u32, c as u32, d as u32]);
                    }
                }
            }
        }
    }
    out
}

fn sorted_tets(t: &[[u32; 4]]) -> Vec<[u32; 4]> {
    let mut v: Vec<[u32; 4]> = t
        .iter()
        .map(|x| {
            let mut s = *x;
            s.sort_unstable();
            s
        })
        .collect();
    v.sort_unstable();
    v
}

#[test]
fn random_points_full_invariants() {
    for (n, seed) in [(4, 7), (30, 1), (1000, 2), (20_000, 3)] {
        let p = random_points(n, seed);
        let d = tetrahedralize(&p).unwrap();
        let rep = check(&p, &d).unwrap();
        assert_eq!(rep.vertices, n);
        assert_eq!(d.stats.tets, d.tets.len());
        assert_eq!(rep.hull_faces, d.stats.hull_faces);
    }
}

#[test]
fn lattice_full_invariants_and_exact_volume() {
    // 12^3 lattice: every point cospherical with many others, the hull faces coplanar
    let p = lattice(12, 0.5);
    let d = tetrahedralize(&p).unwrap();
    let rep = check(&p, &d).unwrap();
    assert!(d.stats.sos_decisions > 1000, "{:?}", d.stats);
    assert_eq!(total_volume(&p, &d.tets), 5.5f64.powi(3));
    // a lattice of cubes splits into 5 or 6 tets per cube (no flat tets)
    assert!(
        rep.tets >= 5 * 11usize.pow(3) && rep.tets <= 6 * 11usize.pow(3),
        "{rep:?}"
    );
}

/// Every point on one sphere (all 510 integer points of x² + y² + z² = 45²): the whole
/// triangulation is decided by the symbolic perturbation.
#[test]
fn all_cospherical_points() {
    let r2 = 45i64 * 45;
    let mut p = Vec::new();
    for x in -45i64..=45 {
        for y in -45i64..=45 {
            let z2 = r2 - x * x - y * y;
            if z2 < 0 {
                continue;
            }
            let z = (z2 as f64).sqrt() as i64;
            if z * z == z2 {
                p.push([x as f64, y as f64, z as f64]);
                if z != 0 {
                    p.push([x as f64, y as f64, -z as f64]);
                }
            }
        }
    }
    assert_eq!(p.len(), 510);
    let d = tetrahedralize(&p).unwrap();
    check(&p, &d).unwrap();
    assert!(d.stats.sos_decisions > 1000);
}

/// The 20³ lattice of the crate survey (`rust-deps.md` §1): TetGen gave 41,154 tets.
#[test]
fn lattice_20_matches_the_tetgen_count() {
    let p = lattice(20, 1.0);
    let d = tetrahedralize(&p).unwrap();
    check(&p, &d).unwrap();
    assert_eq!(total_volume(&p, &d.tets), 19f64.powi(3));
    assert_eq!(d.tets.len(), 41_154);
}

#[test]
fn ldpm_like_sets_full_invariants() {
    for (n, seed) in [(500, 1), (5000, 2), (30_000, 3)] {
        let p = ldpm_like_points(n, seed);
        let d = tetrahedralize(&p).unwrap();
        check(&p, &d).unwrap();
        let v = total_volume(&p, &d.tets);
        assert!((v - 1.0).abs() < 1e-12, "{v}");
    }
}

#[test]
fn synthetic_specimens_full_invariants() {
    use tessellate::synthetic::{SyntheticSpec, box_particles, cylinder_particles};
    let spec = SyntheticSpec::default();
    for p in [
        box_particles([60.0, 60.0, 60.0], &spec),
        box_particles([100.0, 30.0, 40.0], &spec),
        cylinder_particles(60.0, 90.0, &spec),
    ] {
        let d = tetrahedralize(&p.positions).unwrap();
        check(&p.positions, &d).unwrap();
    }
}

#[test]
fn same_tets_as_brute_force_on_small_sets() {
    let mut sets = vec![
        random_points(12, 11),
        random_points(20, 12),
        lattice(3, 1.0),
        // a cube's corners and its centre: all corners cospherical
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
            [0.0, 1.0, 1.0],
            [1.0, 1.0, 1.0],
        ],
    ];
    // LDPM-like: face grids plus a few interior points
    sets.push(ldpm_like_points(40, 5));
    // a 2×3×2 lattice with points in a different index order
    let mut l = lattice(3, 2.0);
    l.reverse();
    l.truncate(18);
    sets.push(l);
    for p in &sets {
        let d = tetrahedralize(p).unwrap();
        check(p, &d).unwrap();
        assert_eq!(
            sorted_tets(&d.tets),
            sorted_tets(&brute_force(p)),
            "{} points",
            p.len()
        );
    }
}

#[test]
fn input_order_does_not_change_the_triangulation_in_general_position() {
    // the Delaunay triangulation of points in general position is unique: permuting the
    // input (which changes the insertion order) gives the same tets after mapping back
    let r = random_points(3000, 4);
    let n = r.len();
    let perm: Vec<usize> = (0..n).map(|i| (i * 7919) % n).collect();
    let d1 = tetrahedralize(&r).unwrap();
    let r2: Vec<[f64; 3]> = perm.iter().map(|&i| r[i]).collect();
    let d2 = tetrahedralize(&r2).unwrap();
    let m2: Vec<[u32; 4]> = d2
        .tets
        .iter()
        .map(|t| t.map(|i| perm[i as usize] as u32))
        .collect();
    assert_eq!(sorted_tets(&d1.tets), sorted_tets(&m2));
}
