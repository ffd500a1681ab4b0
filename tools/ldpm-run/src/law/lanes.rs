//! Lanes of facets: four `f64` values computed together, for the vectorised facet laws.
//!
//! A law's vector path is written once, generic over [`Lanes`], and instantiated twice:
//! with [`Avx2`] (one 256-bit register, `std::arch` intrinsics) inside the solver's pass
//! compiled for AVX2 where the CPU has it, and with [`F4`] (four plain `f64`) everywhere else.
//! Every lane operation is an IEEE-754 add, subtract, multiply, divide or square root, each
//! correctly rounded, or a compare, select, min or max, which are exact; and Rust never fuses
//! a multiply and an add by itself. A lane therefore computes exactly what the scalar
//! expression written in the same order computes, and the vector path equals the scalar law
//! bit for bit (tests/kernels.rs). `min` and `max` reproduce `f64::min` and `f64::max` as
//! the compiler lowers them on x86-64, the sign of a zero included (`f64::max(a, b)` is
//! `b` where `a` is NaN, else `b > a ? b : a`).
//!
//! Why not a crate: `wide` fixes its width when it is compiled, so one binary could not use
//! AVX2 where present and still run everywhere; `pulp` dispatches at run time but brings its
//! own abstraction over these same instructions, for nothing this law lacks. The intrinsics
//! here are a dozen, each one line, behind a type only the runtime [`dispatch`] reaches.

use std::ops::{Add, Div, Mul, Sub};

/// Facets per lane group.
pub const LANES: usize = 4;

/// Four `f64` lanes with the operations the laws use; `Mask` holds four lane conditions.
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Mul<f64, Output = Self>
{
    /// Four lane conditions.
    type Mask: Copy;
    /// The same value in every lane.
    fn splat(v: f64) -> Self;
    /// Lane `i` = `v[i]`.
    fn from_array(v: [f64; LANES]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; LANES];
    /// Lane-wise square root.
    fn sqrt(self) -> Self;
    /// Lane-wise `f64::max`.
    fn max(self, o: Self) -> Self;
    /// Lane-wise `f64::min`.
    fn min(self, o: Self) -> Self;
    /// Lane-wise `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// Lane-wise `self < o`.
    fn lt(self, o: Self) -> Self::Mask;
    /// Lane-wise `self <= o`.
    fn le(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Lane `i` holds `v[i]`.
    fn mask(v: [bool; LANES]) -> Self::Mask;
    /// The lanes of a mask as bits (lane `i` is bit `i`).
    fn bits(m: Self::Mask) -> u32;
    /// Lane-wise `a && !b`.
    fn and_not(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise `a && b`.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
}

/// Four plain `f64` (any target).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F4(pub [f64; LANES]);

macro_rules! f4_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
    };
}
f4_op!(Add, add, +);
f4_op!(Sub, sub, -);
f4_op!(Mul, mul, *);
f4_op!(Div, div, /);

impl Mul<f64> for F4 {
    type Output = F4;
    #[inline(always)]
    fn mul(self, o: f64) -> F4 {
        F4(self.0.map(|v| v * o))
    }
}

impl Lanes for F4 {
    type Mask = [bool; LANES];
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F4([v; LANES])
    }
    #[inline(always)]
    fn from_array(v: [f64; LANES]) -> Self {
        F4(v)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; LANES] {
        self.0
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F4(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        F4(std::array::from_fn(|i| self.0[i].max(o.0[i])))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        F4(std::array::from_fn(|i| self.0[i].min(o.0[i])))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> Self::Mask {
        std::array::from_fn(|i| self.0[i] > o.0[i])
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self::Mask {
        std::array::from_fn(|i| self.0[i] < o.0[i])
    }
    #[inline(always)]
    fn le(self, o: Self) -> Self::Mask {
        std::array::from_fn(|i| self.0[i] <= o.0[i])
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        F4(std::array::from_fn(|i| if m[i] { a.0[i] } else { b.0[i] }))
    }
    #[inline(always)]
    fn mask(v: [bool; LANES]) -> Self::Mask {
        v
    }
    #[inline(always)]
    fn bits(m: Self::Mask) -> u32 {
        m.iter().enumerate().map(|(i, &b)| (b as u32) << i).sum()
    }
    #[inline(always)]
    fn and_not(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        std::array::from_fn(|i| a[i] & !b[i])
    }
    #[inline(always)]
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        std::array::from_fn(|i| a[i] & b[i])
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::Avx2;

/// A computation written once over [`Lanes`], for [`dispatch`]. Implementations mark `call`
/// `#[inline(always)]`, so that its body is compiled into the AVX2 entry.
pub trait LaneFn: Sized {
    /// What it returns.
    type Output;
    /// The computation on the lanes `V`.
    fn call<V: Lanes>(self) -> Self::Output;
    /// What [`dispatch`] runs where the CPU has no AVX2: the computation on [`F4`], unless
    /// a scalar version is faster there (the solver's pass: the portable lanes take
    /// 1.1× the scalar law's time on this x86-64 baseline, docs/BENCHMARK-RECORDS.md).
    fn fallback(self) -> Self::Output {
        self.call::<F4>()
    }
}

/// Whether this CPU has AVX2 and FMA (detected once; the standard library caches it).
#[inline]
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The lanes [`dispatch`] uses on this CPU: `avx2` or `baseline`.
pub fn isa() -> &'static str {
    if has_avx2() { "avx2" } else { "baseline" }
}

/// Runs `f` on the widest lanes this CPU has: compiled for AVX2 on [`Avx2`] where the CPU
/// has it, [`LaneFn::fallback`] elsewhere. The only way to reach [`Avx2`].
#[inline]
pub fn dispatch<F: LaneFn>(f: F) -> F::Output {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        return unsafe { call_avx2(f) };
    }
    f.fallback()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn call_avx2<F: LaneFn>(f: F) -> F::Output {
    f.call::<Avx2>()
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    use super::{LANES, Lanes};

    /// Four `f64` in one AVX register. Not nameable outside the crate: code reaches it only
    /// as the `V` of a [`LaneFn`](super::LaneFn) that [`dispatch`](super::dispatch) runs.
    #[derive(Debug, Clone, Copy)]
    pub struct Avx2(__m256d);

    // SAFETY (every `unsafe` below): the intrinsics need AVX; a value of this type exists
    // only inside `call_avx2`, compiled with `#[target_feature(enable = "avx2,fma")]` and
    // entered after `has_avx2()`, where these always-inlined wrappers are inlined.
    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for Avx2 {
                type Output = Avx2;
                #[inline(always)]
                fn $f(self, o: Avx2) -> Avx2 {
                    Avx2(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_pd);
    avx_op!(Sub, sub, _mm256_sub_pd);
    avx_op!(Mul, mul, _mm256_mul_pd);
    avx_op!(Div, div, _mm256_div_pd);

    impl Mul<f64> for Avx2 {
        type Output = Avx2;
        #[inline(always)]
        fn mul(self, o: f64) -> Avx2 {
            self * Avx2::splat(o)
        }
    }

    impl Lanes for Avx2 {
        type Mask = __m256d;
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Avx2(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn from_array(v: [f64; LANES]) -> Self {
            // set, not a load: the lanes are usually just computed, and a 256-bit load of
            // four fresh 64-bit stores stalls on store forwarding
            Avx2(unsafe { _mm256_set_pd(v[3], v[2], v[1], v[0]) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; LANES] {
            let mut v = [0.0; LANES];
            unsafe { _mm256_storeu_pd(v.as_mut_ptr(), self.0) };
            v
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Avx2(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // f64::max(a, b): b where a is NaN, else (b > a ? b : a) = _mm256_max_pd(b, a)
            unsafe {
                let nan = _mm256_cmp_pd::<_CMP_UNORD_Q>(self.0, self.0);
                Avx2(_mm256_blendv_pd(_mm256_max_pd(o.0, self.0), o.0, nan))
            }
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            unsafe {
                let nan = _mm256_cmp_pd::<_CMP_UNORD_Q>(self.0, self.0);
                Avx2(_mm256_blendv_pd(_mm256_min_pd(o.0, self.0), o.0, nan))
            }
        }
        #[inline(always)]
        fn gt(self, o: Self) -> Self::Mask {
            unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn lt(self, o: Self) -> Self::Mask {
            unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn le(self, o: Self) -> Self::Mask {
            unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn select(m: Self::Mask, a: Self, b: Self) -> Self {
            Avx2(unsafe { _mm256_blendv_pd(b.0, a.0, m) })
        }
        #[inline(always)]
        fn mask(v: [bool; LANES]) -> Self::Mask {
            let w = v.map(|b| -(b as i64));
            unsafe { _mm256_castsi256_pd(_mm256_set_epi64x(w[3], w[2], w[1], w[0])) }
        }
        #[inline(always)]
        fn bits(m: Self::Mask) -> u32 {
            unsafe { _mm256_movemask_pd(m) as u32 }
        }
        #[inline(always)]
        fn and_not(a: Self::Mask, b: Self::Mask) -> Self::Mask {
            // _mm256_andnot_pd(x, y) = !x & y
            unsafe { _mm256_andnot_pd(b, a) }
        }
        #[inline(always)]
        fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
            unsafe { _mm256_and_pd(a, b) }
        }
    }
}
