//! f64 vectors for the hand-vectorised kernels ([`crate::trig`]'s sines, [`crate::dense`]'s
//! products): [`F2`], two lanes (SSE2 on x86-64, part of every such CPU; plain arrays
//! elsewhere), and on x86-64 [`F4`], four lanes of AVX, only where the CPU has AVX2 and FMA.
//! Each operation is one instruction, so the kernels are what they say.

use std::ops::{Add, Mul, Sub};

/// 1.5·2⁵²: adding it to |x| < 2⁵¹ leaves the nearest integer (ties to even) in the sum's low
/// mantissa bits; subtracting it again gives that integer as a double.
pub(crate) const ROUND: f64 = 6_755_399_441_055_744.0;

/// What the kernels need of a vector of f64 lanes.
pub(crate) trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self>
{
    /// How many f64 lanes.
    const LANES: usize;
    fn splat(v: f64) -> Self;
    /// Lanes from `LANES` consecutive f64 (any alignment).
    ///
    /// # Safety
    /// `p` is valid for reading `LANES` f64.
    unsafe fn load(p: *const f64) -> Self;
    /// # Safety
    /// `p` is valid for writing `LANES` f64.
    unsafe fn store(self, p: *mut f64);
    /// self · a + b, rounded once where the vector type has fused multiply-adds ([`F4`]).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// Each lane rounded to the nearest integer, ties to even; |self| < 2⁵¹.
    fn round(self) -> Self;
    /// |lane| ≤ `limit` in every lane (false where a lane is NaN): one compare and one
    /// branch for the whole vector.
    fn all_within(self, limit: f64) -> bool;
    /// All ones in the lanes whose bit pattern is odd.
    fn low_bit_mask(self) -> Self;
    /// `mask ? a : b`, lane by lane.
    fn select(mask: Self, a: Self, b: Self) -> Self;
    /// The bit pattern plus one (the quadrant n + 1).
    fn plus_one_ulp_bits(self) -> Self;
    /// −self in the lanes where bit 1 of `n`'s pattern is set.
    fn flip_sign_if_bit1(self, n: Self) -> Self;
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;
    use std::ops::{Add, Mul, Sub};

    /// A vector of f64 lanes in one register, every operation one instruction. Its doc says
    /// why the instructions exist on the CPU that runs them.
    macro_rules! vector {
        ($(#[$doc:meta])* $name:ident($reg:ty), $n:literal, $load:ident, $store:ident,
         $fma:ident, $round:ident, $cmp_le:ident, $movemask:ident, $set1:ident, $add:ident, $sub:ident, $mul:ident, $and:ident, $andnot:ident, $or:ident,
         $xor:ident, $to_int:ident, $to_float:ident, $set1_i:ident, $and_i:ident, $add_i:ident,
         $sub_i:ident, $zero_i:ident, $slli:ident) => {
            $(#[$doc])*
            #[derive(Clone, Copy)]
            pub struct $name($reg);

            impl $name {
                #[inline(always)]
                pub fn lanes(self) -> [f64; $n] {
                    // SAFETY: a register of $n f64 has the layout of [f64; $n].
                    unsafe { std::mem::transmute::<$reg, [f64; $n]>(self.0) }
                }
            }

            impl super::Lanes for $name {
                const LANES: usize = $n;
                #[inline(always)]
                unsafe fn load(p: *const f64) -> $name {
                    // SAFETY: the caller's guarantee, and see the type's documentation.
                    unsafe { $name($load(p)) }
                }
                #[inline(always)]
                unsafe fn store(self, p: *mut f64) {
                    // SAFETY: the caller's guarantee, and see the type's documentation.
                    unsafe { $store(p, self.0) }
                }
                #[inline(always)]
                fn mul_add(self, a: $name, b: $name) -> $name {
                    $fma!(self, a, b)
                }
                #[inline(always)]
                fn round(self) -> $name {
                    $round!(self)
                }
                #[inline(always)]
                fn all_within(self, limit: f64) -> bool {
                    // SAFETY: see the type's documentation.
                    unsafe {
                        let abs = $andnot($set1(-0.0), self.0);
                        $movemask($cmp_le!(abs, $set1(limit))) == (1 << $n) - 1
                    }
                }
                #[inline(always)]
                fn splat(v: f64) -> $name {
                    // SAFETY: see the type's documentation.
                    unsafe { $name($set1(v)) }
                }
                #[inline(always)]
                fn low_bit_mask(self) -> $name {
                    // SAFETY: see the type's documentation.
                    unsafe {
                        let one = $and_i($to_int(self.0), $set1_i(1));
                        $name($to_float($sub_i($zero_i(), one)))
                    }
                }
                #[inline(always)]
                fn select(mask: $name, a: $name, b: $name) -> $name {
                    // SAFETY: see the type's documentation.
                    unsafe { $name($or($and(mask.0, a.0), $andnot(mask.0, b.0))) }
                }
                #[inline(always)]
                fn plus_one_ulp_bits(self) -> $name {
                    // SAFETY: see the type's documentation.
                    unsafe { $name($to_float($add_i($to_int(self.0), $set1_i(1)))) }
                }
                #[inline(always)]
                fn flip_sign_if_bit1(self, n: $name) -> $name {
                    // SAFETY: see the type's documentation.
                    unsafe {
                        let bit = $and_i($to_int(n.0), $set1_i(2));
                        $name($xor(self.0, $to_float($slli::<62>(bit))))
                    }
                }
            }

            impl Add for $name {
                type Output = $name;
                #[inline(always)]
                fn add(self, o: $name) -> $name {
                    // SAFETY: see the type's documentation.
                    unsafe { $name($add(self.0, o.0)) }
                }
            }
            impl Sub for $name {
                type Output = $name;
                #[inline(always)]
                fn sub(self, o: $name) -> $name {
                    // SAFETY: see the type's documentation.
                    unsafe { $name($sub(self.0, o.0)) }
                }
            }
            impl Mul for $name {
                type Output = $name;
                #[inline(always)]
                fn mul(self, o: $name) -> $name {
                    // SAFETY: see the type's documentation.
                    unsafe { $name($mul(self.0, o.0)) }
                }
            }
        };
    }

    /// SSE2 has no fused multiply-add: a product, then a sum.
    macro_rules! separate {
        ($x:expr, $a:expr, $b:expr) => {
            $x * $a + $b
        };
    }
    /// FMA's one rounding.
    macro_rules! fused {
        ($x:expr, $a:expr, $b:expr) => {
            // SAFETY: see F4's documentation (its token guarantees FMA too).
            unsafe { F4(_mm256_fmadd_pd($x.0, $a.0, $b.0)) }
        };
    }

    /// SSE2 has no rounding instruction: adding and subtracting [`super::ROUND`] rounds, ties
    /// to even as the rounding mode.
    macro_rules! shifted {
        ($x:expr) => {{
            let shift = <F2 as super::Lanes>::splat(super::ROUND);
            ($x + shift) - shift
        }};
    }
    /// AVX's vroundpd: one instruction (3 cycles) instead of two dependent sums (6).
    macro_rules! vround {
        ($x:expr) => {
            // SAFETY: see F4's documentation.
            unsafe {
                F4(_mm256_round_pd::<
                    { _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC },
                >($x.0))
            }
        };
    }

    /// Ordered ≤ (false for NaN).
    macro_rules! cmple {
        ($a:expr, $b:expr) => {
            _mm_cmple_pd($a, $b)
        };
    }
    macro_rules! vcmple {
        ($a:expr, $b:expr) => {
            _mm256_cmp_pd::<_CMP_LE_OQ>($a, $b)
        };
    }

    vector!(
        /// Two f64 lanes in one SSE2 register: SSE2 is part of every x86-64 CPU.
        F2(__m128d), 2, _mm_loadu_pd, _mm_storeu_pd, separate, shifted, cmple, _mm_movemask_pd, _mm_set1_pd, _mm_add_pd, _mm_sub_pd, _mm_mul_pd,
        _mm_and_pd, _mm_andnot_pd, _mm_or_pd, _mm_xor_pd, _mm_castpd_si128, _mm_castsi128_pd,
        _mm_set1_epi64x, _mm_and_si128, _mm_add_epi64, _mm_sub_epi64, _mm_setzero_si128,
        _mm_slli_epi64
    );
    vector!(
        /// Four f64 lanes in one AVX register, used only where the CPU has AVX2 and FMA:
        /// inside `trig::Avx2::sin_cos4` (its token proves it) and code compiled with
        /// `#[target_feature(enable = "avx2,fma")]`.
        F4(__m256d), 4, _mm256_loadu_pd, _mm256_storeu_pd, fused, vround, vcmple, _mm256_movemask_pd, _mm256_set1_pd, _mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_and_pd, _mm256_andnot_pd, _mm256_or_pd,
        _mm256_xor_pd, _mm256_castpd_si256, _mm256_castsi256_pd, _mm256_set1_epi64x,
        _mm256_and_si256, _mm256_add_epi64, _mm256_sub_epi64, _mm256_setzero_si256,
        _mm256_slli_epi64
    );

    impl F2 {
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> F2 {
            // SAFETY: SSE2 is part of the x86-64 baseline: always available.
            unsafe { F2(_mm_set_pd(hi, lo)) }
        }
    }

    impl F4 {
        /// # Safety
        /// The CPU must have AVX2 and FMA (every operation on the result is an AVX, AVX2 or
        /// FMA instruction).
        #[inline(always)]
        pub unsafe fn new(a: f64, b: f64, c: f64, d: f64) -> F4 {
            // SAFETY: the caller's guarantee.
            unsafe { F4(_mm256_set_pd(d, c, b, a)) }
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod portable {
    use std::ops::{Add, Mul, Sub};

    /// Two f64 lanes (the compiler vectorises where the target allows).
    #[derive(Clone, Copy)]
    pub struct F2([f64; 2]);

    impl F2 {
        #[inline(always)]
        pub fn new(lo: f64, hi: f64) -> F2 {
            F2([lo, hi])
        }
        #[inline(always)]
        pub fn lanes(self) -> [f64; 2] {
            self.0
        }
        #[inline(always)]
        fn bits(self, f: impl Fn(u64) -> u64) -> F2 {
            F2(self.0.map(|v| f64::from_bits(f(v.to_bits()))))
        }
    }

    impl super::Lanes for F2 {
        const LANES: usize = 2;
        #[inline(always)]
        unsafe fn load(p: *const f64) -> F2 {
            // SAFETY: the caller's guarantee.
            unsafe { F2([*p, *p.add(1)]) }
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f64) {
            // SAFETY: the caller's guarantee.
            unsafe { (*p, *p.add(1)) = (self.0[0], self.0[1]) }
        }
        #[inline(always)]
        fn mul_add(self, a: F2, b: F2) -> F2 {
            self * a + b
        }
        #[inline(always)]
        fn all_within(self, limit: f64) -> bool {
            self.0.iter().all(|v| v.abs() <= limit)
        }
        #[inline(always)]
        fn round(self) -> F2 {
            let shift = Self::splat(super::ROUND);
            (self + shift) - shift
        }
        #[inline(always)]
        fn splat(v: f64) -> F2 {
            F2([v, v])
        }
        #[inline(always)]
        fn low_bit_mask(self) -> F2 {
            self.bits(|b| 0u64.wrapping_sub(b & 1))
        }
        #[inline(always)]
        fn select(mask: F2, a: F2, b: F2) -> F2 {
            let m = mask.0.map(f64::to_bits);
            let pick = |i: usize| (a.0[i].to_bits() & m[i]) | (b.0[i].to_bits() & !m[i]);
            F2([f64::from_bits(pick(0)), f64::from_bits(pick(1))])
        }
        #[inline(always)]
        fn plus_one_ulp_bits(self) -> F2 {
            self.bits(|b| b.wrapping_add(1))
        }
        #[inline(always)]
        fn flip_sign_if_bit1(self, n: F2) -> F2 {
            let flip = |i: usize| self.0[i].to_bits() ^ ((n.0[i].to_bits() & 2) << 62);
            F2([f64::from_bits(flip(0)), f64::from_bits(flip(1))])
        }
    }

    impl Add for F2 {
        type Output = F2;
        #[inline(always)]
        fn add(self, o: F2) -> F2 {
            F2([self.0[0] + o.0[0], self.0[1] + o.0[1]])
        }
    }
    impl Sub for F2 {
        type Output = F2;
        #[inline(always)]
        fn sub(self, o: F2) -> F2 {
            F2([self.0[0] - o.0[0], self.0[1] - o.0[1]])
        }
    }
    impl Mul for F2 {
        type Output = F2;
        #[inline(always)]
        fn mul(self, o: F2) -> F2 {
            F2([self.0[0] * o.0[0], self.0[1] * o.0[1]])
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) use portable::F2;
#[cfg(target_arch = "x86_64")]
pub(crate) use x86::{F2, F4};
