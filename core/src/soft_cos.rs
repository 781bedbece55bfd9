//! `libm::cosf` on `[0, 2π)`, bit for bit, in 64-bit fixed point — the cosine of the Box–Muller
//! transform ([`crate::Rng::normal`]) on a single-precision FPU.
//!
//! `libm`'s `cosf` (FreeBSD's) reduces its argument and evaluates a short polynomial in `f64`,
//! then rounds to `f32`. A Cortex-M4F has no `f64` hardware, so each of its dozen `f64`
//! operations is a generic soft-float call, and the normals of the acceleration noise and of
//! the particle filter were one of the largest costs of a step there. This module evaluates the
//! same reduction and the same polynomials (libm's constants, in Horner's form: fewer products)
//! in signed Q62 fixed point, about 2^-57 absolute, against the `f64` evaluation's 2^-53; both
//! then round to `f32`, and they can only disagree when the exact value lies within their
//! difference of a rounding boundary. Whether that happens is settled exhaustively, not argued: a test runs every one of
//! the 2^24 arguments `τ·u` that [`crate::Rng::uniform`] can give and requires the same bits as
//! `libm::cosf` for each. Any other argument goes to `libm::cosf` itself.
//!
//! Most arguments do not need that much: the same polynomials in 32-bit products (one `smull`
//! each instead of three) decide the `f32` whenever their value is not within their error of a
//! rounding midpoint (`to_f32_decided`); the rest (about one in 28) take the Q62 path.
//! On the Cortex-M4F that took the dense G step from 28 670 to 27 187 instructions and the
//! dense belief update from 11.6 M to 10.2 M, the same bits (`scripts/target-m4.sh`).

// libm's constants are written as libm writes them (more digits than an f64 holds; they round to
// the same doubles).
#![allow(clippy::excessive_precision)]

use core::f64::consts::FRAC_PI_2;

/// Fractional bits of the fixed-point values (`v = n / 2^62`, `|v| < 2`).
const Q: u32 = 62;

/// An `f64` constant with `frac` fractional bits, rounded to nearest (`|x|·2^frac < 2^63`;
/// evaluated at compile time).
const fn fixed_at(x: f64, frac: u32) -> i64 {
    let r = x * (1u64 << frac) as f64;
    (if r < 0.0 { r - 0.5 } else { r + 0.5 }) as i64
}

/// `a·b / 2^62` for `|a|, |b| < 2^62`, from three 32-bit multiplies: the product of the two
/// low words (below 2^64, i.e. 0 to 4 units of the result) is left out and replaced by its
/// middle, one unit, so the result is within 3 units (2^-60.4) of the floor of the exact
/// product. The polynomials below need about 2^-50, and the fourth multiply and its carry were
/// a fifth of the cosine's instructions on the Cortex-M4; the exhaustive test
/// (`equals_libm_on_every_argument_of_the_normals`) is what settles that the bits are libm's.
#[inline]
fn mul(a: i64, b: i64) -> i64 {
    let (ah, al) = (a >> 32, a & 0xffff_ffff);
    let (bh, bl) = (b >> 32, b & 0xffff_ffff);
    // |ah|, |bh| < 2^30 and al, bl < 2^32: every partial product and `mid` fit in an i64.
    // The 2^30 is one unit of the result: the dropped low product's middle.
    let mid = ah * bl + al * bh + (1 << 30);
    ((ah * bh) << 2) + (mid >> 30)
}

/// A non-negative `f32` in fixed point with `frac` fractional bits; `x·2^frac < 2^63` (below 2
/// in Q62, below 8 in Q60). Exact for the arguments here, whose lowest bit is at 2^-36 or above.
#[inline]
fn of_f32(x: f32, frac: u32) -> i64 {
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 150; // x = m · 2^e
    let m = ((bits & 0x7f_ffff) | 0x80_0000) as i64;
    let s = e + frac as i32;
    if s >= 0 { m << s } else { m >> -s }
}

/// The `f32` nearest a Q62 value (ties to even); 0 stays 0.
#[inline]
fn to_f32(v: i64) -> f32 {
    let neg = v < 0;
    let m = v.unsigned_abs();
    if m == 0 {
        return 0.0;
    }
    let top = 63 - m.leading_zeros(); // value in [2^(top − 62), 2^(top − 61))
    // Keep 24 bits: shift right by top − 23 (top ≥ 23 for every value reached here).
    let s = top.saturating_sub(23);
    let mut q = (m >> s) as u32;
    if s > 0 {
        let rest = m & ((1u64 << s) - 1);
        let half = 1u64 << (s - 1);
        if rest > half || (rest == half && q & 1 == 1) {
            q += 1;
        }
    }
    let mut top = top as i32;
    if q == 1 << 24 {
        q >>= 1;
        top += 1;
    }
    // q·2^(s − 62), q ∈ [2^23, 2^24): biased exponent (top − 62) + 127.
    let biased = (top - 62 + 127) as u32;
    f32::from_bits((u32::from(neg) << 31) | (biased << 23) | (q & 0x7f_ffff))
}

// libm's polynomial constants (k_cosf.rs: C0…C3, k_sinf.rs: S1…S4) and multiples of π/2
// (cosf.rs).
const COS_COEFFS: [f64; 4] = [
    -0.499999997251031003120,
    0.0416666233237390631894,
    -0.00138867637746099294692,
    0.0000243904487962774090654,
];
const SIN_COEFFS: [f64; 4] = [
    -0.166666666416265235595,
    0.0083333293858894631756,
    -0.000198393348360966317347,
    0.0000027183114939898219064,
];
const ONE: i64 = 1 << Q;

/// `coeffs` with `frac` fractional bits ([`fixed_at`]).
const fn fixed_all(coeffs: [f64; 4], frac: u32) -> [i64; 4] {
    let mut out = [0; 4];
    let mut k = 0;
    while k < 4 {
        out[k] = fixed_at(coeffs[k], frac);
        k += 1;
    }
    out
}

/// The coefficients in Q62 (the exact kernels) and in Q31 (the fast ones; all below 1).
const COS_Q62: [i64; 4] = fixed_all(COS_COEFFS, Q);
const SIN_Q62: [i64; 4] = fixed_all(SIN_COEFFS, Q);
const COS_Q31: [i32; 4] = narrow(fixed_all(COS_COEFFS, 31));
const SIN_Q31: [i32; 4] = narrow(fixed_all(SIN_COEFFS, 31));

/// Values below 2^31 as `i32`.
const fn narrow(v: [i64; 4]) -> [i32; 4] {
    [v[0] as i32, v[1] as i32, v[2] as i32, v[3] as i32]
}

/// π/2, π, 3π/2, 2π as libm's doubles, in Q60 (they exceed 2) for the reduction.
const PIO2_Q60: [i64; 4] = [
    (FRAC_PI_2 * (1u64 << 60) as f64) as i64,
    (2.0 * FRAC_PI_2 * (1u64 << 60) as f64) as i64,
    (3.0 * FRAC_PI_2 * (1u64 << 60) as f64) as i64,
    (4.0 * FRAC_PI_2 * (1u64 << 60) as f64) as i64,
];

/// `a·b / 2^31` rounded to nearest, for Q31 values (one `smull`, where [`mul`] takes three).
#[inline(always)]
fn mul31(a: i32, b: i32) -> i32 {
    ((a as i64 * b as i64 + (1 << 30)) >> 31) as i32
}

/// `z = x²` in Q31 from `x` in Q62 (`|x| < 1`), within 2^-31.
#[inline(always)]
fn square31(x: i64) -> i32 {
    (mul(x, x) >> 31) as i32
}

/// The `f32` nearest a Q62 value where a small error in it cannot change the rounding, else
/// `None` (values below 2^-31 too): the fast kernels' rounding ([`k_cosf_fast`],
/// [`k_sinf_fast`]).
///
/// The value's top 32 bits `w` decide it: the `f32` keeps `w`'s top 24 bits, and the 8 below
/// must be more than 4 units (2^-30 to 2^-29 of the value) from their midpoint 128. The fast
/// kernels' 32-bit products are within that of libm's polynomials, so the true polynomial value
/// (and libm's `f64` evaluation of it, within 2^-52) rounds to the same `f32` as `w` does, and
/// the conversion `w as f32` (to nearest) is that `f32`, scaled back by a power of two without
/// rounding. About one argument in 28 (9 of the 256 low-byte values) lies closer to a midpoint
/// and takes the exact Q62 path. The margin is settled by the exhaustive test, not only argued:
/// 1 unit already gives libm's bits on every argument of the normals, and 4 leaves a factor of
/// four.
#[inline(always)]
fn to_f32_decided(v: i64) -> Option<f32> {
    let m = v.unsigned_abs();
    let lz = m.leading_zeros();
    if lz > 32 {
        return None;
    }
    let w = ((m << lz) >> 32) as u32;
    if (w & 0xff).abs_diff(0x80) <= 4 {
        return None;
    }
    // v = w·2^(32 − lz) / 2^62, and 2^(−30 − lz) is a normal f32 for lz ≤ 32.
    let scale = f32::from_bits((127 - 30 - lz) << 23);
    let f = w as f32 * scale;
    Some(if v < 0 { -f } else { f })
}

/// [`k_cosf`] in 32-bit products where that decides the `f32` ([`to_f32_decided`]); `None`
/// otherwise. The last product `z·t` is exact (Q31 × Q31 = Q62).
#[inline]
fn k_cosf_fast(x: i64) -> Option<f32> {
    let z = square31(x);
    let [c0, c1, c2, c3] = COS_Q31;
    let t = c0 + mul31(z, c1 + mul31(z, c2 + mul31(z, c3)));
    to_f32_decided(ONE + z as i64 * t as i64)
}

/// [`k_sinf`] likewise: `x·(1 + z·t)`, the bracket in Q62 with its last product exact, then
/// one full product by `x` (whose relative error is 2^-60).
#[inline]
fn k_sinf_fast(x: i64) -> Option<f32> {
    let z = square31(x);
    let [s1, s2, s3, s4] = SIN_Q31;
    let t = s1 + mul31(z, s2 + mul31(z, s3 + mul31(z, s4)));
    to_f32_decided(mul(x, ONE + z as i64 * t as i64))
}

/// The cosine kernel: the fast path, else the exact one.
#[inline]
fn cos_kernel(x: i64) -> f32 {
    k_cosf_fast(x).unwrap_or_else(|| k_cosf(x))
}

/// The sine kernel: the fast path, else the exact one.
#[inline]
fn sin_kernel(x: i64) -> f32 {
    k_sinf_fast(x).unwrap_or_else(|| k_sinf(x))
}

/// libm's `k_cosf`, the polynomial `1 + C0·z + C1·z² + C2·z³ + C3·z⁴` in `z = x²` (libm sums it
/// as `((1 + z·C0) + w·C1) + (w·z)·(C2 + z·C3)`, `w = z²`, in `f64`), here in Horner's form: the
/// same polynomial with five products instead of seven. Both evaluations are within their
/// rounding errors (≈ 2^-53 there, ≈ 2^-57 here) of its exact value, which is what decides the
/// `f32` they round to.
fn k_cosf(x: i64) -> f32 {
    let z = mul(x, x);
    let [c0, c1, c2, c3] = COS_Q62;
    let r = c1 + mul(z, c2 + mul(z, c3));
    to_f32(ONE + mul(z, c0 + mul(z, r)))
}

/// libm's `k_sinf`, the polynomial `x + S1·x³ + S2·x⁵ + S3·x⁷ + S4·x⁹` (libm: `(x + s·(S1 +
/// z·S2)) + (s·w)·(S3 + z·S4)`, `z = x²`, `w = z²`, `s = z·x`), in Horner's form in `z`: six
/// products instead of eight.
fn k_sinf(x: i64) -> f32 {
    let z = mul(x, x);
    let [s1, s2, s3, s4] = SIN_Q62;
    let r = s2 + mul(z, s3 + mul(z, s4));
    to_f32(x + mul(mul(z, x), s1 + mul(z, r)))
}

/// `x − k·π/2` in Q62 for `0 ≤ x < 2π` (computed in Q60, where 2π fits, then rescaled).
#[inline]
fn reduced(x: f32, k: usize) -> i64 {
    // |x − k·π/2| < π/4 fits Q62 again.
    (of_f32(x, 60) - PIO2_Q60[k & 3]) << 2
}

/// `libm::cosf(x)` for `0 ≤ x < 2π` (other arguments: `libm::cosf` itself).
pub fn cosf(x: f32) -> f32 {
    let ix = x.to_bits();
    if !(0.0..core::f32::consts::TAU).contains(&x) || ix >> 31 != 0 {
        return libm::cosf(x);
    }
    if ix <= 0x3f49_0fda {
        // x ≲ π/4
        if ix < 0x3980_0000 {
            return 1.0;
        }
        return cos_kernel(of_f32(x, Q));
    }
    if ix <= 0x407b_53d1 {
        // x ≲ 5π/4
        if ix > 0x4016_cbe3 {
            return -cos_kernel(reduced(x, 1));
        }
        return sin_kernel(-reduced(x, 0));
    }
    // x < 2π ≲ 9π/4
    if ix > 0x40af_eddf {
        return cos_kernel(reduced(x, 3));
    }
    sin_kernel(reduced(x, 2))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fixed-point product is within 3 units of the floor of the exact one.
    #[test]
    fn fixed_point_product_is_within_three_units() {
        let mut rng = crate::Rng::from_seed(3);
        for _ in 0..100_000 {
            let a = (rng.next_u64() >> 2) as i64 * if rng.uniform() < 0.5 { -1 } else { 1 };
            let b = (rng.next_u64() >> 2) as i64 * if rng.uniform() < 0.5 { -1 } else { 1 };
            let exact = ((a as i128 * b as i128) >> Q) as i64;
            assert!((mul(a, b) - exact).abs() <= 3, "{a} {b}");
        }
    }

    /// The 32-bit kernels give the exact kernels' bits wherever they decide, and they decide
    /// for nearly every argument (else they would be slower, not faster): two million arguments
    /// spread over `[−π/4, π/4]`, each through both kernels.
    #[test]
    fn fast_kernels_agree_with_the_exact_ones_and_mostly_decide() {
        let end = (core::f32::consts::FRAC_PI_4 as f64 * (1u64 << Q) as f64) as i64;
        let n = 1_000_000i64;
        let mut decided = 0u32;
        for i in -n..=n {
            let x = end / n * i + i % 7; // and some low bits
            if let Some(c) = k_cosf_fast(x) {
                assert_eq!(c.to_bits(), k_cosf(x).to_bits(), "cos {x}");
                decided += 1;
            }
            if let Some(s) = k_sinf_fast(x) {
                assert_eq!(s.to_bits(), k_sinf(x).to_bits(), "sin {x}");
                decided += 1;
            }
        }
        let share = decided as f64 / (4 * n + 2) as f64;
        assert!(share > 0.85, "decided {share}");
    }

    /// Every argument `Rng::normal` can give the cosine: `τ·k/2^24`, `k < 2^24`.
    #[test]
    fn equals_libm_on_every_argument_of_the_normals() {
        let mut mismatches = 0u32;
        for k in 0..1u32 << 24 {
            let u = k as f32 * (1.0 / 16_777_216.0);
            let x = core::f32::consts::TAU * u;
            if cosf(x).to_bits() != libm::cosf(x).to_bits() {
                mismatches += 1;
            }
        }
        assert_eq!(mismatches, 0);
    }
}
