//! Sines and cosines of the joint angles for the generated code (issue 14, item 1): two joints
//! per call of [`sin_cos2`], one straight-line evaluation on two SSE2 lanes inlined into the
//! caller, instead of one libm call per joint (each a call that spills the caller's registers
//! and blocks overlap of the surrounding arithmetic).
//!
//! The method is fdlibm's (Sun, 1993; FreeBSD's `e_rem_pio2.c`, `k_sin.c`, `k_cos.c`): a
//! Cody–Waite reduction x = n·π/2 + (y₀ + y₁) with π/2 in pieces of 33, 33 and 53 bits, then the
//! minimax kernels on [−π/4, π/4] with the tail y₁. The results are within one ulp of
//! `f64::sin_cos` (the tests compare over the whole range). Arguments beyond [`FAST_RANGE`]
//! (and NaN, ±∞) take libm's path, whose reduction is exact for every double.
//!
//! The generated functions that have an AVX2 copy take their kernel width as a [`Width`]:
//! [`Pairs`] (two SSE2 lanes, any CPU) or [`Avx2`] (four lanes, one kernel for four joints;
//! a token only [`Avx2::detect`] makes). Both widths run the same operations lane by lane, so
//! their values are the same bit for bit.

#[cfg(target_arch = "x86_64")]
use crate::lanes::F4;
use crate::lanes::{Lanes, F2, ROUND};

/// Largest |x| of the fast path: n = round(2x/π) < 2¹⁹ keeps n·(π/2)₁ and n·(π/2)₂ exact.
pub const FAST_RANGE: f64 = 823_549.6;

const INV_PIO2: f64 = f64::from_bits(0x3FE45F30_6DC9C883);
/// π/2 = PIO2_1 + PIO2_2 + PIO2_2T: 33 + 33 + 53 bits.
const PIO2_1: f64 = f64::from_bits(0x3FF921FB_54400000);
const PIO2_2: f64 = f64::from_bits(0x3DD0B461_1A600000);
const PIO2_2T: f64 = f64::from_bits(0x3BA3198A_2E037073);

const S1: f64 = f64::from_bits(0xBFC55555_55555549);
const S2: f64 = f64::from_bits(0x3F811111_1110F8A6);
const S3: f64 = f64::from_bits(0xBF2A01A0_19C161D5);
const S4: f64 = f64::from_bits(0x3EC71DE3_57B1FE7D);
const S5: f64 = f64::from_bits(0xBE5AE5E6_8A2B9CEB);
const S6: f64 = f64::from_bits(0x3DE5D93A_5ACFD57C);

const C1: f64 = f64::from_bits(0x3FA55555_5555554C);
const C2: f64 = f64::from_bits(0xBF56C16C_16C15177);
const C3: f64 = f64::from_bits(0x3EFA01A0_19CB1590);
const C4: f64 = f64::from_bits(0xBE927E4F_809C52AD);
const C5: f64 = f64::from_bits(0x3E21EE9E_BDB4B1C4);
const C6: f64 = f64::from_bits(0xBDA8FAE9_BE8838D4);

/// (sin xᵢ, cos xᵢ) for every i.
#[inline(always)]
pub fn sin_cos<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    for k in (0..N).step_by(2) {
        let hi = if k + 1 < N { x[k + 1] } else { 0.0 };
        let ([s0, s1], [c0, c1]) = sin_cos2(x[k], hi);
        (s[k], c[k]) = (s0, c0);
        if k + 1 < N {
            (s[k + 1], c[k + 1]) = (s1, c1);
        }
    }
    (s, c)
}

/// ([sin a, sin b], [cos a, cos b]): the generated code's trigonometric statement, one per pair
/// of joints, inlined into the straight-line code (no loop, no array in memory).
#[inline(always)]
pub fn sin_cos2(a: f64, b: f64) -> ([f64; 2], [f64; 2]) {
    // One predictable branch: joint angles are never near 10⁶ rad.
    let x = F2::new(a, b);
    if x.all_within(FAST_RANGE) {
        let (s, c) = kernel(x);
        (s.lanes(), c.lanes())
    } else {
        libm2(a, b)
    }
}

/// libm's exact reduction for arguments beyond [`FAST_RANGE`], NaN and ±∞: out of line, so
/// that the caller's straight-line code keeps its registers.
#[cold]
#[inline(never)]
fn libm2(a: f64, b: f64) -> ([f64; 2], [f64; 2]) {
    let ((sa, ca), (sb, cb)) = (a.sin_cos(), b.sin_cos());
    ([sa, sb], [ca, cb])
}

/// The vector width of a generated function's body: four joints per call of
/// [`Width::sin_cos4`], in one four-lane kernel ([`Avx2`]) or two two-lane ones ([`Pairs`]),
/// and the vectors of its small products. Both widths give the same values bit for bit.
pub trait Width: Copy {
    /// ([sin a, sin b, sin c, sin d], [cos a, cos b, cos c, cos d]).
    fn sin_cos4(self, a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], [f64; 4]);
    /// ([sin a, sin b], [cos a, cos b]), in this width's kernel.
    fn sin_cos2(self, a: f64, b: f64) -> ([f64; 2], [f64; 2]);
    /// −A b for the column b, each entry 0 − a₀b₀ − a₁b₁ − … in that order, unfused (a column
    /// of the small models' −M⁻¹ ∂RNEA/∂(q, q̇); `a` holds A's columns).
    fn minus_column<const R: usize, const K: usize>(
        self,
        a: &[[f64; R]; K],
        b: &[f64; K],
    ) -> [f64; R];
}

/// Two lanes per kernel, on every CPU: [`sin_cos2`] twice.
#[derive(Clone, Copy, Debug)]
pub struct Pairs;

impl Width for Pairs {
    #[inline(always)]
    fn sin_cos4(self, a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], [f64; 4]) {
        let ([sa, sb], [ca, cb]) = sin_cos2(a, b);
        let ([sc, sd], [cc, cd]) = sin_cos2(c, d);
        ([sa, sb, sc, sd], [ca, cb, cc, cd])
    }
    #[inline(always)]
    fn sin_cos2(self, a: f64, b: f64) -> ([f64; 2], [f64; 2]) {
        sin_cos2(a, b)
    }
    #[inline(always)]
    fn minus_column<const R: usize, const K: usize>(
        self,
        a: &[[f64; R]; K],
        b: &[f64; K],
    ) -> [f64; R] {
        crate::dense::minus_column_with::<F2, R, K>(a, b)
    }
}

/// Four lanes per kernel (256-bit AVX registers): proof that the CPU has AVX2 and FMA, made
/// only by [`Avx2::detect`]. Its kernel is inlined as vector code into callers compiled with
/// `#[target_feature(enable = "avx2,fma")]` (the generated AVX2 copies).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub struct Avx2(());

#[cfg(target_arch = "x86_64")]
impl Avx2 {
    /// The token, where the CPU has AVX2 and FMA ([`crate::avx2_fma`], cached).
    #[inline]
    pub fn detect() -> Option<Avx2> {
        crate::avx2_fma().then_some(Avx2(()))
    }
}

#[cfg(target_arch = "x86_64")]
impl Width for Avx2 {
    #[inline(always)]
    fn sin_cos4(self, a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], [f64; 4]) {
        // SAFETY: an `Avx2` exists only where the CPU has AVX2 (`detect`).
        let x = unsafe { F4::new(a, b, c, d) };
        if x.all_within(FAST_RANGE) {
            let (s, c) = kernel(x);
            (s.lanes(), c.lanes())
        } else {
            pairs4(a, b, c, d)
        }
    }
    /// Two lanes of the four-lane kernel: its latency is the two-lane one's less the two
    /// instructions FMA and vroundpd save.
    #[inline(always)]
    fn sin_cos2(self, a: f64, b: f64) -> ([f64; 2], [f64; 2]) {
        let ([sa, sb, _, _], [ca, cb, _, _]) = self.sin_cos4(a, b, 0.0, 0.0);
        ([sa, sb], [ca, cb])
    }
    #[inline(always)]
    fn minus_column<const R: usize, const K: usize>(
        self,
        a: &[[f64; R]; K],
        b: &[f64; K],
    ) -> [f64; R] {
        // The four-lane vectors are sound here: the token proves AVX2 (`detect`).
        crate::dense::minus_column_with::<F4, R, K>(a, b)
    }
}

/// [`Pairs`]' values for a batch with an argument beyond [`FAST_RANGE`] (the same values the
/// portable copy computes), out of line as [`libm2`].
#[cfg(target_arch = "x86_64")]
#[cold]
#[inline(never)]
fn pairs4(a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], [f64; 4]) {
    Pairs.sin_cos4(a, b, c, d)
}

/// The kernel on every lane at once: each operation one vector instruction. Written for
/// latency (the dynamics wait on it; four joints take 84 cycles in fdlibm's order, 57 here,
/// by llvm-mca's Zen 3 model): the reduction's tail comes from exact sums beside the
/// critical path instead of on it, the polynomials go by Estrin's scheme, and the small terms
/// are summed before the large one is added, as fdlibm's final additions do.
#[inline(always)]
fn kernel<V: Lanes>(x: V) -> (V, V) {
    let k = V::splat;
    let scaled = x * k(INV_PIO2);
    // The quadrant n mod 4, in the low bits of `shifted`'s pattern; f = n as a double.
    let shifted = scaled + k(ROUND);
    let f = scaled.round();
    // x − f·π/2 = r − (f₂ + f₂t), as fdlibm's. r is exact: f·(π/2)₁ has at most 52 bits (one
    // FMA where there is one, the same value). s = f·((π/2)₂ + (π/2)₂t) in one product, and
    // e_s = f₂ + f₂t − s to far below an ulp of s (f₂ − s is exact: they are within a factor
    // of 2). y₀ = r − s, and y₁ its error (2Sum) less e_s: beside the polynomials, which take
    // y₁ late.
    let r = f.mul_add(k(-PIO2_1), x);
    let s = f * k(PIO2_2 + PIO2_2T);
    let e_s = (f * k(PIO2_2) - s) + f * k(PIO2_2T);
    let y0 = r - s;
    let back = y0 - r;
    let y1 = (r - (y0 - back)) - ((s + back) + e_s);
    let z = y0 * y0;
    let z2 = z * z;
    let z4 = z2 * z2;
    // k_sin.c with the tail: sin(y₀ + y₁) on |y| ≤ π/4 is
    // y₀ − ((y₁ (z/2 − 1) − v S1) − z v p), v = z y₀, p = S2 + S3 z + … + S6 z⁴: the terms
    // in the order they are ready, the large y₀ added last.
    let v = z * y0;
    let p = (k(S2) + z * k(S3)) + z2 * (k(S4) + z * k(S5)) + z4 * k(S6);
    let half = k(0.5);
    let hz = half * z;
    let one = k(1.0);
    let early = y1 * (hz - one) - v * k(S1);
    let ks = y0 - (early - (z * v) * p);
    // k_cos.c: 1 − z/2 rounded once, its error added back; q = z²(C1 + C2 z + … + C6 z⁵) as
    // z²(C1 + C2 z) + z⁴(C3 + C4 z) + z⁶(C5 + C6 z).
    let z6 = z2 * z4;
    let q = (z2 * (k(C1) + z * k(C2)) + z4 * (k(C3) + z * k(C4))) + z6 * (k(C5) + z * k(C6));
    let one_hz = one - hz;
    let kc = one_hz + ((((one - one_hz) - hz) - y0 * y1) + q);
    // Odd quadrants swap the kernels; sin flips sign in quadrants 2 and 3, cos in 1 and 2.
    let odd = shifted.low_bit_mask();
    let sin = V::select(odd, kc, ks).flip_sign_if_bit1(shifted);
    let cos = V::select(odd, ks, kc).flip_sign_if_bit1(shifted.plus_one_ulp_bits());
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place of `want` (the libm value).
    fn ulps(got: f64, want: f64) -> f64 {
        if got == want {
            return 0.0;
        }
        let ulp = if want == 0.0 {
            f64::from_bits(1)
        } else {
            let b = want.abs().to_bits();
            f64::from_bits(b + 1) - f64::from_bits(b)
        };
        (got - want).abs() / ulp
    }

    fn worst(xs: impl Iterator<Item = f64>) -> (f64, f64) {
        let mut w = (0.0, 0.0);
        let xs: Vec<f64> = xs.collect();
        for chunk in xs.chunks_exact(5) {
            let a: [f64; 5] = chunk.try_into().unwrap();
            let (s, c) = sin_cos(a);
            for i in 0..5 {
                let (ws, wc) = a[i].sin_cos();
                assert!(
                    s[i].is_nan() == ws.is_nan() && c[i].is_nan() == wc.is_nan(),
                    "x = {:e}: ({}, {}) against libm ({ws}, {wc})",
                    a[i],
                    s[i],
                    c[i]
                );
                if ws.is_nan() {
                    continue;
                }
                assert_eq!(
                    s[i].is_sign_negative(),
                    ws.is_sign_negative(),
                    "sign of sin({:e})",
                    a[i]
                );
                let e = (ulps(s[i], ws), ulps(c[i], wc));
                if e.0 > w.0 || e.1 > w.1 {
                    w = (e.0.max(w.0), e.1.max(w.1));
                }
            }
        }
        w
    }

    /// A deterministic stream (splitmix64) of doubles.
    fn stream(seed: u64) -> impl Iterator<Item = u64> {
        let mut s = seed;
        std::iter::repeat_with(move || {
            s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        })
    }

    fn uniform(seed: u64, half_width: f64) -> impl Iterator<Item = f64> {
        stream(seed).map(move |u| ((u >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * half_width)
    }

    #[test]
    fn within_one_ulp_of_libm_on_joint_angles() {
        let (s, c) = worst(uniform(1, 4.0 * std::f64::consts::PI).take(2_000_000));
        assert!(
            s <= 1.0 && c <= 1.0,
            "worst errors: sin {s} ulp, cos {c} ulp"
        );
    }

    #[test]
    fn within_one_ulp_of_libm_over_the_fast_range() {
        let (s, c) = worst(uniform(2, FAST_RANGE).take(1_000_000));
        assert!(
            s <= 1.0 && c <= 1.0,
            "worst errors: sin {s} ulp, cos {c} ulp"
        );
    }

    #[test]
    fn within_one_ulp_of_libm_near_multiples_of_a_quarter_turn() {
        // The reduction's hardest arguments: x within a few ulps of n·π/2, where y cancels.
        let xs = (1..400_000u64).flat_map(|k| {
            let n = (k * 2_654_435_761) % 524_000;
            let x = n as f64 * std::f64::consts::FRAC_PI_2;
            let b = x.to_bits();
            [
                x,
                f64::from_bits(b + 1),
                f64::from_bits(b.saturating_sub(1)),
                -x,
                x * 0.5,
            ]
        });
        let (s, c) = worst(xs);
        assert!(
            s <= 1.0 && c <= 1.0,
            "worst errors: sin {s} ulp, cos {c} ulp"
        );
    }

    #[test]
    fn every_magnitude_and_the_special_values() {
        // log-uniform magnitudes from subnormal to 1e300, both signs: the fast path below
        // FAST_RANGE, libm above; and ±0, ±∞, NaN.
        let xs = stream(3).take(1_000_000).map(|u| {
            let e = (u % 2100) as f64 / 2100.0 * 1330.0 - 1030.0;
            let m = 1.0 + (u >> 12) as f64 / (1u64 << 52) as f64;
            let x = m * e.exp2();
            if u & (1 << 11) == 0 {
                x
            } else {
                -x
            }
        });
        let (s, c) = worst(xs);
        assert!(
            s <= 1.0 && c <= 1.0,
            "worst errors: sin {s} ulp, cos {c} ulp"
        );
        let special = [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
        worst(special.into_iter());
        let (s, c) = sin_cos([-0.0, 0.0]);
        assert!(s[0] == 0.0 && s[0].is_sign_negative() && c[0] == 1.0 && s[1].is_sign_positive());
        // One large element sends the whole batch to libm: the others stay exact there too.
        let (s, c) = sin_cos([0.5, 1e7, f64::NAN]);
        assert_eq!((s[0], c[0]), 0.5f64.sin_cos());
        assert_eq!((s[1], c[1]), 1e7f64.sin_cos());
        assert!(s[2].is_nan() && c[2].is_nan());
    }
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn four_lanes_give_the_two_lane_values_bit_for_bit() {
        let Some(avx2) = Avx2::detect() else {
            eprintln!("no AVX2 and FMA on this CPU: the four-lane kernel is never used here");
            return;
        };
        // Joint angles, the whole fast range, its edge, and libm's arguments (which send the
        // whole batch to libm), all mixed within one call.
        let mut xs: Vec<f64> = uniform(4, 4.0 * std::f64::consts::PI)
            .take(400_000)
            .collect();
        xs.extend(uniform(5, FAST_RANGE).take(200_000));
        xs.extend([
            FAST_RANGE,
            -FAST_RANGE,
            1e7,
            f64::NAN,
            f64::INFINITY,
            -0.0,
            0.0,
            1e-310,
        ]);
        for x in xs.chunks_exact(4) {
            let (s4, c4) = avx2.sin_cos4(x[0], x[1], x[2], x[3]);
            let (s2, c2) = Pairs.sin_cos4(x[0], x[1], x[2], x[3]);
            for i in 0..4 {
                assert_eq!(s4[i].to_bits(), s2[i].to_bits(), "sin({:e})", x[i]);
                assert_eq!(c4[i].to_bits(), c2[i].to_bits(), "cos({:e})", x[i]);
            }
            // The last one or two joints of a body: four-lane kernel against two-lane one.
            let (s4, c4) = avx2.sin_cos2(x[0], x[3]);
            let (s2, c2) = Pairs.sin_cos2(x[0], x[3]);
            for (i, j) in [(0, 0), (1, 3)] {
                assert_eq!(s4[i].to_bits(), s2[i].to_bits(), "sin({:e})", x[j]);
                assert_eq!(c4[i].to_bits(), c2[i].to_bits(), "cos({:e})", x[j]);
            }
        }
    }
}
