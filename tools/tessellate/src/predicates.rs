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

/// Shewchuk's error-bound coefficient of the fast in-sphere stage, `(16 + 224ε)ε`.
const ISPERRBOUND_A: f64 = (16.0 + 224.0 * f64::EPSILON / 2.0) * (f64::EPSILON / 2.0);

/// Exact sign of the in-sphere determinant for a positively oriented tet `p[0..4]` and a
/// query `q`: +1 strictly inside, −1 strictly outside, 0 cospherical (no perturbation).
///
/// Shewchuk's fast stage is evaluated here, his permanent error bound included (the
/// `robust` crate zero-fills large scratch arrays on every call, which costs more than the
/// predicate); only the cases it cannot decide go to `robust::insphere`, which adapts up to
/// exact arithmetic.
#[inline(always)]
pub fn in_sphere_exact(p: [&[f64; 3]; 4], q: &[f64; 3]) -> i8 {
    let (a, b, c, d) = (p[0], p[1], p[2], p[3]);
    let aex = a[0] - q[0];
    let bex = b[0] - q[0];
    let cex = c[0] - q[0];
    let dex = d[0] - q[0];
    let aey = a[1] - q[1];
    let bey = b[1] - q[1];
    let cey = c[1] - q[1];
    let dey = d[1] - q[1];
    let aez = a[2] - q[2];
    let bez = b[2] - q[2];
    let cez = c[2] - q[2];
    let dez = d[2] - q[2];
    let aexbey = aex * bey;
    let bexaey = bex * aey;
    let bexcey = bex * cey;
    let cexbey = cex * bey;
    let cexdey = cex * dey;
    let dexcey = dex * cey;
    let dexaey = dex * aey;
    let aexdey = aex * dey;
    let aexcey = aex * cey;
    let cexaey = cex * aey;
    let bexdey = bex * dey;
    let dexbey = dex * bey;
    let ab = aexbey - bexaey;
    let bc = bexcey - cexbey;
    let cd = cexdey - dexcey;
    let da = dexaey - aexdey;
    let ac = aexcey - cexaey;
    let bd = bexdey - dexbey;
    let abc = aez * bc - bez * ac + cez * ab;
    let bcd = bez * cd - cez * bd + dez * bc;
    let cda = cez * da + dez * ac + aez * cd;
    let dab = dez * ab + aez * bd + bez * da;
    let alift = aex * aex + aey * aey + aez * aez;
    let blift = bex * bex + bey * bey + bez * bez;
    let clift = cex * cex + cey * cey + cez * cez;
    let dlift = dex * dex + dey * dey + dez * dez;
    let det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd);
    // Shewchuk's permanent, term by term as in his fast stage
    let (aez, bez, cez, dez) = (aez.abs(), bez.abs(), cez.abs(), dez.abs());
    let abp = aexbey.abs() + bexaey.abs();
    let bcp = bexcey.abs() + cexbey.abs();
    let cdp = cexdey.abs() + dexcey.abs();
    let dap = dexaey.abs() + aexdey.abs();
    let acp = aexcey.abs() + cexaey.abs();
    let bdp = bexdey.abs() + dexbey.abs();
    let permanent = (cdp * bez + bdp * cez + bcp * dez) * alift
        + (dap * cez + acp * dez + cdp * aez) * blift
        + (abp * dez + bdp * aez + dap * bez) * clift
        + (bcp * aez + acp * bez + abp * cez) * dlift;
    let bound = ISPERRBOUND_A * permanent;
    if det > bound {
        return -1;
    }
    if det < -bound {
        return 1;
    }
    in_sphere_adaptive(p, q)
}

/// The in-sphere determinant in Shewchuk's fast-stage evaluation order.
#[inline(always)]
fn in_sphere_det(p: [&[f64; 3]; 4], q: &[f64; 3]) -> f64 {
    let (a, b, c, d) = (p[0], p[1], p[2], p[3]);
    let aex = a[0] - q[0];
    let bex = b[0] - q[0];
    let cex = c[0] - q[0];
    let dex = d[0] - q[0];
    let aey = a[1] - q[1];
    let bey = b[1] - q[1];
    let cey = c[1] - q[1];
    let dey = d[1] - q[1];
    let aez = a[2] - q[2];
    let bez = b[2] - q[2];
    let cez = c[2] - q[2];
    let dez = d[2] - q[2];
    let ab = aex * bey - bex * aey;
    let bc = bex * cey - cex * bey;
    let cd = cex * dey - dex * cey;
    let da = dex * aey - aex * dey;
    let ac = aex * cey - cex * aey;
    let bd = bex * dey - dex * bey;
    let abc = aez * bc - bez * ac + cez * ab;
    let bcd = bez * cd - cez * bd + dez * bc;
    let cda = cez * da + dez * ac + aez * cd;
    let dab = dez * ab + aez * bd + bez * da;
    let alift = aex * aex + aey * aey + aez * aez;
    let blift = bex * bex + bey * bey + bez * bez;
    let clift = cex * cex + cey * cey + cez * cez;
    let dlift = dex * dex + dey * dey + dez * dez;
    (dlift * abc - clift * dab) + (blift * cda - alift * bcd)
}

/// Static error bounds for points whose coordinates all lie in a box of largest extent
/// `extent`: every coordinate difference is at most `M = extent`, so Shewchuk's permanent
/// bounds are at most `73 M⁵` (in-sphere) and `6.0001 M³` (orientation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticBounds {
    /// In-sphere: `ISPERRBOUND_A · 73 M⁵`, or infinity when it would overflow.
    pub in_sphere: f64,
    /// Orientation: `O3DERRBOUND_A · 6.0001 M³`, or infinity.
    pub orient: f64,
}

/// Shewchuk's error-bound coefficient of the fast orientation stage, `(7 + 56ε)ε`.
const O3DERRBOUND_A: f64 = (7.0 + 56.0 * f64::EPSILON / 2.0) * (f64::EPSILON / 2.0);

impl StaticBounds {
    /// Bounds for coordinates spanning at most `extent` along every axis.
    pub fn for_extent(extent: f64) -> Self {
        let m = extent * (1.0 + 1e-12);
        if !(m > 1e-40 && m < 1e40) {
            return Self {
                in_sphere: f64::INFINITY,
                orient: f64::INFINITY,
            };
        }
        let m2 = m * m;
        Self {
            in_sphere: ISPERRBOUND_A * 73.0 * (m2 * m2 * m) * (1.0 + 1e-12),
            orient: O3DERRBOUND_A * 6.0001 * (m2 * m) * (1.0 + 1e-12),
        }
    }
}

/// [`in_sphere_exact`] with a static filter first (points inside the box of `bounds`).
#[inline(always)]
pub fn in_sphere_static(p: [&[f64; 3]; 4], q: &[f64; 3], bounds: &StaticBounds) -> i8 {
    let det = in_sphere_det(p, q);
    if det > bounds.in_sphere {
        return -1;
    }
    if det < -bounds.in_sphere {
        return 1;
    }
    in_sphere_exact(p, q)
}

/// [`orient`] with a static filter first (points inside the box of `bounds`); the
/// determinant is evaluated as in Shewchuk's `orient3d`.
#[inline(always)]
pub fn orient_static(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
    d: &[f64; 3],
    bounds: &StaticBounds,
) -> i8 {
    let adx = a[0] - d[0];
    let bdx = b[0] - d[0];
    let cdx = c[0] - d[0];
    let ady = a[1] - d[1];
    let bdy = b[1] - d[1];
    let cdy = c[1] - d[1];
    let adz = a[2] - d[2];
    let bdz = b[2] - d[2];
    let cdz = c[2] - d[2];
    let det = adz * (bdx * cdy - cdx * bdy)
        + bdz * (cdx * ady - adx * cdy)
        + cdz * (adx * bdy - bdx * ady);
    // Shewchuk's sign: positive when d lies below abc, i.e. our negative
    if det > bounds.orient {
        return -1;
    }
    if det < -bounds.orient {
        return 1;
    }
    orient(a, b, c, d)
}

#[cold]
#[inline(never)]
fn in_sphere_adaptive(p: [&[f64; 3]; 4], q: &[f64; 3]) -> i8 {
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

pub use ldpm_formats::vec3::det6;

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

    /// The filtered predicate agrees with `robust` on random and nearly cospherical inputs.
    #[test]
    fn filter_agrees_with_robust() {
        use rand::{RngExt, SeedableRng};
        let mut r = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let mut near = 0;
        for k in 0..200_000 {
            let mut pt = || [r.random::<f64>(), r.random::<f64>(), r.random::<f64>()];
            let (a, b, c, d) = (pt(), pt(), pt(), pt());
            let (a, b) = if orient(&a, &b, &c, &d) > 0 {
                (a, b)
            } else {
                (b, a)
            };
            let q = if k % 2 == 0 {
                pt()
            } else {
                // a point on the circumsphere, rounded: the hard cases
                let s = [&a, &b, &c, &d];
                let ctr = circumcenter(s);
                let rad =
                    ((a[0] - ctr[0]).powi(2) + (a[1] - ctr[1]).powi(2) + (a[2] - ctr[2]).powi(2))
                        .sqrt();
                let u = pt();
                let nrm =
                    ((u[0] - 0.5).powi(2) + (u[1] - 0.5).powi(2) + (u[2] - 0.5).powi(2)).sqrt();
                [0, 1, 2].map(|i| ctr[i] + rad * (u[i] - 0.5) / nrm)
            };
            let s = robust::insphere(c3(&a), c3(&b), c3(&c), c3(&d), c3(&q));
            let want = if s < 0.0 {
                1
            } else if s > 0.0 {
                -1
            } else {
                0
            };
            let got = in_sphere_exact([&a, &b, &c, &d], &q);
            assert_eq!(got, want, "{a:?} {b:?} {c:?} {d:?} {q:?}");
            // static bounds from the box of these five points (near-sphere points can lie
            // far outside the unit cube)
            let all = [&a, &b, &c, &d, &q];
            let ext = (0..3)
                .map(|k| {
                    let lo = all.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
                    let hi = all.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
                    hi - lo
                })
                .fold(0.0, f64::max);
            let sb = StaticBounds::for_extent(ext);
            assert_eq!(in_sphere_static([&a, &b, &c, &d], &q, &sb), want);
            let o = robust::orient3d(c3(&a), c3(&b), c3(&q), c3(&d));
            let ow = if o < 0.0 {
                1
            } else if o > 0.0 {
                -1
            } else {
                0
            };
            assert_eq!(orient_static(&a, &b, &q, &d, &sb), ow);
            if k % 2 == 1 {
                near += 1;
            }
        }
        assert!(near > 0);
    }

    /// Cube corners at mm scale and random offsets: many are exactly cospherical after
    /// rounding; the filter must never claim a sign for those (`robust` is exact).
    #[test]
    fn filter_never_signs_an_exact_zero() {
        use rand::{RngExt, SeedableRng};
        let mut r = rand_pcg::Pcg64Mcg::seed_from_u64(8);
        let mut zeros = 0;
        for _ in 0..50_000 {
            let s = 100.0 / 3.0;
            let o = [0, 1, 2].map(|_| r.random::<f64>() * 50.0);
            let c = |x: f64, y: f64, z: f64| [o[0] + s * x, o[1] + s * y, o[2] + s * z];
            let t = [c(0., 0., 0.), c(1., 0., 0.), c(0., 1., 0.), c(0., 0., 1.)];
            let q = c(1., 1., 1.);
            let rs = robust::insphere(c3(&t[0]), c3(&t[1]), c3(&t[2]), c3(&t[3]), c3(&q));
            let want = if rs < 0.0 {
                1
            } else if rs > 0.0 {
                -1
            } else {
                0
            };
            assert_eq!(in_sphere_exact([&t[0], &t[1], &t[2], &t[3]], &q), want);
            zeros += usize::from(want == 0);
        }
        assert!(zeros > 1000, "{zeros}");
    }

    fn circumcenter(p: [&[f64; 3]; 4]) -> [f64; 3] {
        // solve 2 (p_i − p_0) · x = |p_i|² − |p_0|² by Cramer's rule
        let r = |i: usize| [0, 1, 2].map(|k| 2.0 * (p[i][k] - p[0][k]));
        let rhs = |i: usize| {
            (0..3)
                .map(|k| p[i][k] * p[i][k] - p[0][k] * p[0][k])
                .sum::<f64>()
        };
        let m = [r(1), r(2), r(3)];
        let b = [rhs(1), rhs(2), rhs(3)];
        let det3 = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let d = det3(m);
        [0, 1, 2].map(|c| {
            let mut mc = m;
            for row in 0..3 {
                mc[row][c] = b[row];
            }
            det3(mc) / d
        })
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
