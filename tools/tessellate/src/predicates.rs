//! Exact geometric predicates with the orientation convention of this crate, and the
//! symbolic perturbation (Simulation of Simplicity) that makes the in-sphere test never
//! return "on the sphere".
//!
//! # Conventions
//!
//! * [`orient`]`(a, b, c, d)` is the sign of `det[b − a, c − a, d − a]`: positive for a
//!   right-handed (positively oriented) tetrahedron. This is the *opposite* of Shewchuk's
//!   `orient3d` sign (which the `robust` crate follows), hence the minus signs below.
//! * [`in_sphere`]`(t, q)` for a positively oriented tet `t` is `true` when `q` lies strictly
//!   inside its circumsphere. Exact ties (cospherical points) are broken by lowering the
//!   lifted coordinate `|p|²` of every point by `ε^(rank of its key)` (equivalently: raising
//!   its power weight), the point with the smallest key perturbed most. This is the keyed
//!   scheme of Geogram's `in_sphere_3d_SOS`; the tests check that both agree on every key
//!   order. Keys are the points' original indices, so the perturbation
//!   is global and the Delaunay triangulation of any point set is unique.
//!
//! Both predicates are exact: Shewchuk's adaptive floating-point filters (through `robust`)
//! decide almost every call in a few dozen flops, and fall back to exact expansion
//! arithmetic otherwise.

use robust::Coord3D;

#[inline(always)]
fn c3(p: &[f64; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Exact sign of `det[b − a, c − a, d − a]` (+1 right-handed, 0 coplanar, −1 left-handed).
#[inline(always)]
pub fn orient(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> i8 {
    let s = robust::orient3d(c3(a), c3(b), c3(c), c3(d));
    if s < 0.0 {
        1
    } else if s > 0.0 {
        -1
    } else {
        0
    }
}

/// Exact sign of the in-sphere determinant for a positively oriented tet `p[0..4]` and a
/// query `q`: +1 strictly inside, −1 strictly outside, 0 cospherical (no perturbation).
#[inline(always)]
pub fn in_sphere_exact(p: [&[f64; 3]; 4], q: &[f64; 3]) -> i8 {
    let s = robust::insphere(c3(p[0]), c3(p[1]), c3(p[2]), c3(p[3]), c3(q));
    if s < 0.0 {
        1
    } else if s > 0.0 {
        -1
    } else {
        0
    }
}

/// Perturbed in-sphere test: `true` when `q` is inside the circumsphere of the positively
/// oriented tet `p`. `keys` are the SoS keys of `p[0..4]` and `q` (distinct).
#[inline]
pub fn in_sphere(p: [&[f64; 3]; 4], q: &[f64; 3], keys: [u32; 5]) -> bool {
    match in_sphere_exact(p, q) {
        1 => true,
        -1 => false,
        _ => in_sphere_sos(p, q, keys),
    }
}

/// The symbolic decision for an exactly cospherical configuration.
///
/// Lowering the lift of tet vertex `j` by `ε_j > 0` lowers the lifted hyperplane through the
/// tet's lifted vertices at `q` by `ε_j λ_j(q)` (λ the barycentric coordinates of `q`), which
/// moves `q` outside when `λ_j(q) > 0`; lowering `q`'s own lift moves it inside. The first
/// point in key order with a nonzero effect decides.
#[cold]
pub fn in_sphere_sos(p: [&[f64; 3]; 4], q: &[f64; 3], keys: [u32; 5]) -> bool {
    let mut order = [0usize, 1, 2, 3, 4];
    order.sort_unstable_by_key(|&j| keys[j]);
    for j in order {
        // sign of λ_j(q) · orient(tet): orientation of the tet with p_j replaced by q.
        let o = match j {
            0 => orient(q, p[1], p[2], p[3]),
            1 => orient(p[0], q, p[2], p[3]),
            2 => orient(p[0], p[1], q, p[3]),
            3 => orient(p[0], p[1], p[2], q),
            _ => return true, // q's own lift drops: inside
        };
        if o != 0 {
            return o < 0;
        }
    }
    false
}

/// Six times the signed volume `det[b − a, c − a, d − a]` in floating point.
#[inline(always)]
pub fn det6(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], d: &[f64; 3]) -> f64 {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use geogram_predicates::{Sign, SosPoint, in_sphere_3d_sos};

    const A: [f64; 3] = [0.0, 0.0, 0.0];
    const B: [f64; 3] = [1.0, 0.0, 0.0];
    const C: [f64; 3] = [0.0, 1.0, 0.0];
    const D: [f64; 3] = [0.0, 0.0, 1.0];

    #[test]
    fn orientation_convention() {
        assert_eq!(orient(&A, &B, &C, &D), 1);
        assert_eq!(orient(&A, &C, &B, &D), -1);
        assert_eq!(orient(&A, &B, &C, &[0.3, 0.3, 0.0]), 0);
        assert!(det6(&A, &B, &C, &D) > 0.0);
    }

    #[test]
    fn in_sphere_convention() {
        let t = [&A, &B, &C, &D];
        assert_eq!(in_sphere_exact(t, &[0.2, 0.2, 0.2]), 1);
        assert_eq!(in_sphere_exact(t, &[2.0, 2.0, 2.0]), -1);
        // (1,1,1) lies on the circumsphere of the corner tet of the unit cube
        assert_eq!(in_sphere_exact(t, &[1.0, 1.0, 1.0]), 0);
    }

    /// Our SoS agrees with Geogram's keyed SoS on every key order of exactly cospherical
    /// configurations (unit-cube corners, small integers so Geogram's filter is exact).
    #[test]
    fn sos_matches_geogram() {
        let cube: Vec<[f64; 3]> = (0..8)
            .map(|c| [(c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64])
            .collect();
        let mut checked = 0;
        for a in 0..8 {
            for b in 0..8 {
                for c in 0..8 {
                    for d in 0..8 {
                        for e in 0..8 {
                            let ids = [a, b, c, d, e];
                            let mut s = ids;
                            s.sort();
                            if s.windows(2).any(|w| w[0] == w[1]) {
                                continue;
                            }
                            let p = [&cube[a], &cube[b], &cube[c], &cube[d]];
                            if orient(p[0], p[1], p[2], p[3]) != 1 {
                                continue;
                            }
                            // keys: a permutation that is not the identity order
                            let keys = ids.map(|i| ((i * 5 + 3) % 8) as u32);
                            let ours = in_sphere(p, &cube[e], keys);
                            let sp = |i: usize| SosPoint::new(cube[ids[i]], keys[i] as u64);
                            let theirs = in_sphere_3d_sos(&sp(0), &sp(1), &sp(2), &sp(3), &sp(4));
                            assert_ne!(theirs, Sign::Zero);
                            assert_eq!(ours, theirs == Sign::Positive, "{ids:?}");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 1000, "{checked}");
    }
}
