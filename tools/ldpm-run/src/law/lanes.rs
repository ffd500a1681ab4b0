//! Lanes of facets: `f64` values computed together, for the vectorised facet laws.
//!
//! A law's vector path is written once, generic over [`Lanes`], and instantiated three times:
//! with `Avx512` (eight lanes in one 512-bit register) compiled for AVX-512F where the CPU
//! has it, with `Avx2` (four lanes in one 256-bit register) compiled for AVX2, and with
//! [`F4`] (four plain `f64`) everywhere else; all through `std::arch` intrinsics. Every lane operation is an IEEE-754 add, subtract,
//! multiply, divide or square root, each correctly rounded, or a compare, select, min or max,
//! which are exact; and Rust never fuses a multiply and an add by itself. A lane therefore
//! computes exactly what the scalar expression written in the same order computes, and the
//! vector path equals the scalar law bit for bit on every width (tests/kernels.rs). `min`
//! and `max` reproduce `f64::min` and `f64::max` as the compiler lowers them on x86-64, the
//! sign of a zero included (`f64::max(a, b)` is `b` where `a` is NaN, else `b > a ? b : a`).
//!
//! A run of facets that does not fill the widest lanes finishes on the [`Lanes::Narrow`]
//! ones (a tet's 12 facets are 8 + 4 on AVX-512), then facet by facet.
//!
//! Why not a crate: `wide` fixes its width when it is compiled, so one binary could not use
//! AVX2 or AVX-512 where present and still run everywhere; `pulp` dispatches at run time but
//! brings its own abstraction over these same instructions, for nothing this law lacks. The
//! intrinsics here are two dozen, each one line, behind types only the runtime
//! [`dispatch_on`] reaches.

use std::ops::{Add, Div, Index, IndexMut, Mul, Sub};

/// The widest [`Lanes::WIDTH`] (scratch arrays sized once for every width).
pub const MAX_WIDTH: usize = 8;

/// Lanes of `f64` with the operations the laws use; `Mask` holds one condition per lane.
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Mul<f64, Output = Self>
{
    /// Facets per lane group.
    const WIDTH: usize;
    /// One condition per lane.
    type Mask: Copy;
    /// `WIDTH` values, lane `i` at index `i`.
    type Array: Copy + Index<usize, Output = f64> + IndexMut<usize>;
    /// The lanes that finish a run too short for these ([`Lanes::WIDTH`] equal to this one's
    /// where there are none narrower: then the run finishes facet by facet).
    type Narrow: Lanes;
    /// The same value in every lane.
    fn splat(v: f64) -> Self;
    /// Lane `i` = `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i` = `v[i]`.
    fn from_array(v: Self::Array) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> Self::Array;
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
    /// Lane `i` holds `f(i)`.
    fn mask_from_fn(f: impl FnMut(usize) -> bool) -> Self::Mask;
    /// The lanes of a mask as bits (lane `i` is bit `i`).
    fn bits(m: Self::Mask) -> u32;
    /// Lane-wise `a && !b`.
    fn and_not(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise `a && b`.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Every lane true.
    #[inline(always)]
    fn all() -> Self::Mask {
        Self::mask_from_fn(|_| true)
    }
}

/// Four plain `f64` (any target).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F4(pub [f64; 4]);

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
    const WIDTH: usize = 4;
    type Mask = [bool; 4];
    type Array = [f64; 4];
    type Narrow = F4;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F4([v; 4])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        F4(std::array::from_fn(f))
    }
    #[inline(always)]
    fn from_array(v: [f64; 4]) -> Self {
        F4(v)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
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
    fn mask_from_fn(f: impl FnMut(usize) -> bool) -> Self::Mask {
        std::array::from_fn(f)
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
#[cfg(target_arch = "x86_64")]
pub(crate) use avx512::Avx512;

/// A computation written once over [`Lanes`], for [`dispatch_on`]. Implementations mark
/// `call` `#[inline(always)]`, so that its body is compiled into each ISA's entry.
pub trait LaneFn: Sized {
    /// What it returns.
    type Output;
    /// The computation on the lanes `V`.
    fn call<V: Lanes>(self) -> Self::Output;
}

/// The instruction sets the lanes are compiled for, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    /// The target's baseline (SSE2 on x86-64): [`F4`].
    Baseline,
    /// AVX2 and FMA: four lanes in a 256-bit register.
    Avx2,
    /// AVX-512F (with AVX2 and FMA): eight lanes in a 512-bit register, the rest on AVX2.
    Avx512,
}

impl Isa {
    /// The widest this CPU has, detected once (the vector kernel asks once per tet).
    pub fn best() -> Isa {
        static BEST: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *BEST.get_or_init(|| {
            #[cfg(target_arch = "x86_64")]
            {
                use std::arch::is_x86_feature_detected as has;
                if has!("avx2") && has!("fma") {
                    return if has!("avx512f") {
                        Isa::Avx512
                    } else {
                        Isa::Avx2
                    };
                }
            }
            Isa::Baseline
        })
    }

    /// `self` where this CPU has it, else the widest it has.
    pub fn on_this_cpu(self) -> Isa {
        self.min(Isa::best())
    }

    /// `baseline`, `avx2` or `avx512`, as summary.json records it.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// Facets per lane group.
    pub fn width(self) -> usize {
        match self {
            Isa::Avx512 => 8,
            _ => 4,
        }
    }
}

/// Runs `f` on the lanes of `isa`, or of the widest this CPU has where it lacks `isa`
/// ([`Isa::on_this_cpu`]): compiled for AVX-512F on `Avx512`, for AVX2 on `Avx2`, and
/// [`F4`] for the baseline. The only way to reach `Avx2` and `Avx512`.
#[inline]
pub fn dispatch_on<F: LaneFn>(isa: Isa, f: F) -> F::Output {
    match isa.on_this_cpu() {
        // SAFETY: the CPU has AVX-512F, AVX2 and FMA (on_this_cpu checked it).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { call_avx512(f) },
        // SAFETY: the CPU has AVX2 and FMA (on_this_cpu checked it).
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { call_avx2(f) },
        _ => f.call::<F4>(),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn call_avx2<F: LaneFn>(f: F) -> F::Output {
    f.call::<Avx2>()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
fn call_avx512<F: LaneFn>(f: F) -> F::Output {
    f.call::<Avx512>()
}

/// `+ - * /` of a one-register lane type `$t` by its four intrinsics, and `* f64` by a splat
/// (the callers' SAFETY comments cover the `unsafe`).
#[cfg(target_arch = "x86_64")]
macro_rules! register_ops {
    ($t:ident, $add:ident, $sub:ident, $mul:ident, $div:ident) => {
        register_ops!(@op $t, Add, add, $add);
        register_ops!(@op $t, Sub, sub, $sub);
        register_ops!(@op $t, Mul, mul, $mul);
        register_ops!(@op $t, Div, div, $div);
        impl Mul<f64> for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, o: f64) -> $t {
                self * $t::splat(o)
            }
        }
    };
    (@op $t:ident, $tr:ident, $f:ident, $intr:ident) => {
        impl $tr for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                $t(unsafe { $intr(self.0, o.0) })
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    use super::Lanes;

    /// Four `f64` in one AVX register. Not nameable outside the crate: code reaches it only
    /// as the `V` of a [`LaneFn`](super::LaneFn) that [`dispatch_on`](super::dispatch_on)
    /// runs.
    #[derive(Debug, Clone, Copy)]
    pub struct Avx2(__m256d);

    // SAFETY (every `unsafe` below): the intrinsics need AVX; a value of this type exists
    // only inside `call_avx2` or `call_avx512` (as `Avx512`'s narrow lanes), both compiled
    // with AVX2 and FMA enabled and entered after `Isa::best()` found them, where these
    // always-inlined wrappers are inlined.
    register_ops!(
        Avx2,
        _mm256_add_pd,
        _mm256_sub_pd,
        _mm256_mul_pd,
        _mm256_div_pd
    );

    impl Lanes for Avx2 {
        const WIDTH: usize = 4;
        type Mask = __m256d;
        type Array = [f64; 4];
        type Narrow = Avx2;
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Avx2(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
            Self::from_array(std::array::from_fn(f))
        }
        #[inline(always)]
        fn from_array(v: [f64; 4]) -> Self {
            // set, not a load: the lanes are usually just computed, and a 256-bit load of
            // four fresh 64-bit stores stalls on store forwarding
            Avx2(unsafe { _mm256_set_pd(v[3], v[2], v[1], v[0]) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            let mut v = [0.0; 4];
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
        fn mask_from_fn(f: impl FnMut(usize) -> bool) -> Self::Mask {
            let w = std::array::from_fn::<bool, 4, _>(f).map(|b| -(b as i64));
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

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    use super::{Avx2, Lanes};

    /// Eight `f64` in one AVX-512 register. Not nameable outside the crate: code reaches it
    /// only as the `V` of a [`LaneFn`](super::LaneFn) that [`dispatch_on`](super::dispatch_on)
    /// runs.
    #[derive(Debug, Clone, Copy)]
    pub struct Avx512(__m512d);

    // SAFETY (every `unsafe` below): the intrinsics need AVX-512F; a value of this type
    // exists only inside `call_avx512`, compiled with
    // `#[target_feature(enable = "avx2,fma,avx512f")]` and entered after `Isa::best()` found
    // AVX-512F, where these always-inlined wrappers are inlined.
    register_ops!(
        Avx512,
        _mm512_add_pd,
        _mm512_sub_pd,
        _mm512_mul_pd,
        _mm512_div_pd
    );

    const _: () = assert!(<Avx512 as Lanes>::WIDTH <= super::MAX_WIDTH);

    impl Lanes for Avx512 {
        const WIDTH: usize = 8;
        /// Bit `i` is lane `i` (an AVX-512 mask register).
        type Mask = __mmask8;
        type Array = [f64; 8];
        type Narrow = Avx2;
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Avx512(unsafe { _mm512_set1_pd(v) })
        }
        #[inline(always)]
        fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
            Self::from_array(std::array::from_fn(f))
        }
        #[inline(always)]
        fn from_array(v: [f64; 8]) -> Self {
            // set, not a load, as for Avx2 (store forwarding)
            Avx512(unsafe { _mm512_set_pd(v[7], v[6], v[5], v[4], v[3], v[2], v[1], v[0]) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 8] {
            let mut v = [0.0; 8];
            unsafe { _mm512_storeu_pd(v.as_mut_ptr(), self.0) };
            v
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Avx512(unsafe { _mm512_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // f64::max(a, b): b where a is NaN, else (b > a ? b : a) = _mm512_max_pd(b, a);
            // _mm512_mask_blend_pd(k, x, y) takes y where k is set
            unsafe {
                let nan = _mm512_cmp_pd_mask::<_CMP_UNORD_Q>(self.0, self.0);
                Avx512(_mm512_mask_blend_pd(nan, _mm512_max_pd(o.0, self.0), o.0))
            }
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            unsafe {
                let nan = _mm512_cmp_pd_mask::<_CMP_UNORD_Q>(self.0, self.0);
                Avx512(_mm512_mask_blend_pd(nan, _mm512_min_pd(o.0, self.0), o.0))
            }
        }
        #[inline(always)]
        fn gt(self, o: Self) -> Self::Mask {
            unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn lt(self, o: Self) -> Self::Mask {
            unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn le(self, o: Self) -> Self::Mask {
            unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn select(m: Self::Mask, a: Self, b: Self) -> Self {
            Avx512(unsafe { _mm512_mask_blend_pd(m, b.0, a.0) })
        }
        #[inline(always)]
        fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> Self::Mask {
            (0..8).fold(0, |m, i| m | ((f(i) as u8) << i))
        }
        #[inline(always)]
        fn bits(m: Self::Mask) -> u32 {
            m as u32
        }
        #[inline(always)]
        fn and_not(a: Self::Mask, b: Self::Mask) -> Self::Mask {
            a & !b
        }
        #[inline(always)]
        fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
            a & b
        }
    }
}
