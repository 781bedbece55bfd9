//! int8 quantisation arithmetic, self-contained so `core/build.rs` compiles this same file
//! (`#[path]`) and bakes constants that are bit-identical to what the core computes at run time.
//!
//! - Weights: symmetric per output channel, `s_w[c] = max|W[c,·]|/127`, `q = round(w/s_w)` in
//!   [−127, 127] (a zero row gets `s_w = 1`).
//! - Biases: int32, `round(b / (s_in·s_w[c]))`, saturated.
//! - Activations: asymmetric per tensor from a calibrated range `[min, max]` widened to contain 0:
//!   `s = (max − min)/255`, `z = round(−128 − min/s)` in [−128, 127], `q = clamp(round(x/s) + z)`.
//! - Requantisation: the real multiplier `M = s_in·s_w[c]/s_out` is stored as a Q31 mantissa
//!   `m0 ∈ [2^30, 2^31)` and a right shift `r`, `M ≈ m0·2^(−31−r)`; an int32 accumulator becomes
//!   `round(acc·m0 / 2^(31+r))` computed exactly in i64.
//! - **Rounding mode: round half away from zero**, everywhere (the float roundings use
//!   `libm::round`, which rounds half away from zero; the integer shift does the same), so the
//!   int8 path is bit-exact and testable against a plain integer reference.

/// Quantisation parameters of one activation tensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActivationQuant {
    /// Real value of one step.
    pub scale: f32,
    /// The int8 code of real 0.
    pub zero_point: i32,
}

/// Parameters for a tensor whose values span `[min, max]` (widened to contain 0; a degenerate or
/// non-finite range gets scale 1/255 around 0).
pub fn activation_params(min: f32, max: f32) -> ActivationQuant {
    let (lo, hi) = (min.min(0.0), max.max(0.0));
    let span = hi - lo;
    let scale = if span.is_finite() && span > 1e-12 {
        span / 255.0
    } else {
        1.0 / 255.0
    };
    let lo = if lo.is_finite() { lo } else { 0.0 };
    let z = libm::round((-128.0 - lo / scale) as f64) as i32;
    ActivationQuant {
        scale,
        zero_point: z.clamp(-128, 127),
    }
}

/// `clamp(round(x/s) + z, −128, 127)`.
///
/// In `f32` throughout, so a single-precision FPU (Cortex-M4F) needs no soft-float `f64`: `x/s` is
/// an `f32` either way, `roundf` of it equals `round` of its exact `f64` widening, and adding the
/// zero point is exact while `|round(x/s)| < 2^24`; beyond that both sums are far outside
/// [−128, 127] and clamp alike (NaN stays NaN and casts to 0 in both). Bit-identical to the former
/// `f64` formulation.
///
/// The rounding is done in integers where it can matter: for `|x/s| ≤ 1024` the truncation `t`
/// is exact, so is the fraction `x/s − t`, and `round` (half away from zero) is `t ± 1` when the
/// fraction reaches ±½ — one float-to-int conversion instead of `roundf`'s bit manipulation, the
/// same integer (`round_small`); beyond ±1024 (and NaN) the `f32` formula, which clamps alike.
pub fn quantize_activation(x: f32, q: ActivationQuant) -> i8 {
    let r = x / q.scale;
    match round_small(r) {
        Some(n) => (n + q.zero_point).clamp(-128, 127) as i8,
        None => (libm::roundf(r) + q.zero_point as f32).clamp(-128.0, 127.0) as i8,
    }
}

/// `round(r)` (half away from zero) for `|r| ≤ 1024`, else `None` (NaN included): `r − trunc(r)`
/// is exact for a float of that size, so the comparisons with ±½ decide exactly.
#[inline]
fn round_small(r: f32) -> Option<i32> {
    // One comparison for both: NaN fails it too (a test for NaN and one for the size cost three
    // instructions more per input on the Cortex-M4F).
    let small = libm::fabsf(r) <= 1024.0;
    small.then(|| {
        let t = r as i32;
        let fraction = r - t as f32;
        t + (fraction >= 0.5) as i32 - (fraction <= -0.5) as i32
    })
}

/// `(q − z)·s`.
pub fn dequantize_activation(q: i8, p: ActivationQuant) -> f32 {
    (q as i32 - p.zero_point) as f32 * p.scale
}

/// The symmetric scale of one weight row.
pub fn weight_scale(row: &[f32]) -> f32 {
    let m = row.iter().fold(0.0f32, |m, w| m.max(w.abs()));
    if m > 0.0 && m.is_finite() {
        m / 127.0
    } else {
        1.0
    }
}

/// `clamp(round(w/s), −127, 127)`.
pub fn quantize_weight(w: f32, scale: f32) -> i8 {
    libm::round((w / scale) as f64).clamp(-127.0, 127.0) as i8
}

/// The largest magnitude of a quantised bias, `2^31 − 2^23`: with at most [`MAX_LAYER_INPUTS`]
/// inputs, `|Σ w·(x − z)| ≤ 127·255·128 < 2^22`, so a layer's int32 accumulator never overflows
/// and needs no saturation (a bias this large would saturate every output anyway).
pub const BIAS_LIMIT: i32 = i32::MAX - (1 << 23);

/// The most inputs a quantised layer may have (for [`BIAS_LIMIT`]).
pub const MAX_LAYER_INPUTS: usize = 128;

/// `round(b/(s_in·s_w))`, clamped to `±`[`BIAS_LIMIT`].
pub fn quantize_bias(b: f32, s_in: f32, s_w: f32) -> i32 {
    let v = libm::round(b as f64 / (s_in as f64 * s_w as f64));
    v.clamp(-BIAS_LIMIT as f64, BIAS_LIMIT as f64) as i32
}

/// `M` as `(m0, r)` with `M ≈ m0·2^(−31−r)`, `m0 ∈ [2^30, 2^31)`; `M ≤ 0` or non-finite gives
/// `(0, 0)`, i.e. a zero output.
pub fn quantize_multiplier(m: f64) -> (i32, i32) {
    if !(m > 0.0 && m.is_finite()) {
        return (0, 0);
    }
    let (mant, exp) = libm::frexp(m); // m = mant·2^exp, mant ∈ [0.5, 1)
    let mut m0 = libm::round(mant * 2_147_483_648.0) as i64;
    let mut exp = exp;
    if m0 == 1 << 31 {
        m0 /= 2;
        exp += 1;
    }
    // m = m0·2^(−31)·2^exp, so the right shift beyond 31 is −exp.
    (m0 as i32, (-exp).clamp(-31, 31))
}

/// `x / 2^s`, rounded half away from zero (`s` in 0..=62).
pub fn rounding_right_shift(x: i64, s: u32) -> i64 {
    if s == 0 {
        return x;
    }
    let s = s.min(62);
    let half = 1i64 << (s - 1);
    if x >= 0 {
        (x + half) >> s
    } else {
        -((-x + half) >> s)
    }
}

/// `round(acc·m0 / 2^(31+r))`, saturated to i32. `r` is clamped to [−31, 31] (multipliers up to
/// 2^31), so the shift is never negative.
pub fn requantize(acc: i32, m0: i32, r: i32) -> i32 {
    let p = acc as i64 * m0 as i64;
    let v = rounding_right_shift(p, (31 + r.clamp(-31, 31)) as u32);
    v.clamp(i32::MIN as i64, i32::MAX as i64) as i32
}

/// Output channels per block of a quantised layer (`int8::QDense`) on the target being built
/// ([`lanes`]). The weights' layout depends on it, so `core/build.rs` takes it from [`lanes`]
/// for the target it bakes the weights for (its own `cfg` is the host's).
pub const LANES: usize = lanes(cfg!(target_arch = "arm"));

/// Output channels per block on 32-bit Arm (`arm`) or elsewhere: the accumulators that one pass
/// over the inputs keeps in registers. On Arm eight, four 64-bit `smlal` sums of two channels
/// each (a Cortex-M4 has about a dozen general registers to spare; 4 and 6 were measured and
/// were slower). Elsewhere 32: eight 128-bit vectors of `i32` lanes, within x86-64's sixteen
/// vector registers, so that each live input's column and multiplier are loaded once per 32
/// channels instead of once per 8 (callgrind: 147.5 → 130.9 M instructions for the 2000
/// iterations of `scripts/callgrind.sh`; the integers are the same either way).
pub const fn lanes(arm: bool) -> usize {
    if arm { 8 } else { 32 }
}

/// The total right shift `s = 31 + clamp(r, −31, 31)` of [`requantize`] and its rounding half
/// `2^(s−1)` (0 when `s = 0`), computed once per channel instead of once per output.
pub fn requant_shift(r: i32) -> (u32, i64) {
    let s = (31 + r.clamp(-31, 31)) as u32;
    (s, if s == 0 { 0 } else { 1i64 << (s - 1) })
}

/// [`requantize`] with the shift precomputed by [`requant_shift`]: `round(acc·m0 / 2^s)` half
/// away from zero, saturated to ±2^30 (the caller clamps to int8, so adding a zero point cannot
/// overflow).
///
/// Branch-free rounding: for `p ≥ 0` it is `(p + half) >> s`; for `p < 0`, `−((−p + half) >> s)`
/// equals `⌊(p + half − 1)/2^s⌋`, and `p >> 63` is that `−1`. With `s ≥ 32` (every multiplier
/// below 1/2, i.e. nearly every channel) the result is the high word shifted, which a 32-bit core
/// does in two instructions instead of a 64-bit shift. Equal to [`requantize`] wherever either
/// is within ±2^30 (a unit test checks edge cases and random values).
#[inline]
pub fn requantize_shifted(acc: i32, m0: i32, s: u32, half: i64) -> i32 {
    const LIMIT: i64 = 1 << 30;
    let p = acc as i64 * m0 as i64;
    if s >= 32 {
        // |p| < 2^62, so the high word shifted by s − 32 ≥ 0 is within ±2^30.
        (((p + half + (p >> 63)) >> 32) as i32) >> (s - 32)
    } else if s == 0 {
        p.clamp(-LIMIT, LIMIT) as i32
    } else {
        ((p + half + (p >> 63)) >> s).clamp(-LIMIT, LIMIT) as i32
    }
}

/// The largest accumulator that [`requantize_shifted`] maps to 0 or below: for every
/// `acc ≤ relu_floor(..)` a ReLU output is its zero point, without the 64-bit product. Exact by
/// bisection, as the requantisation is non-decreasing in `acc` for `m0 ≥ 0`; a negative
/// multiplier (never made by quantisation) gets `i32::MIN`, which no accumulator reaches
/// ([`BIAS_LIMIT`]), so it never takes the shortcut.
pub fn relu_floor(m0: i32, s: u32, half: i64) -> i32 {
    if m0 < 0 {
        return i32::MIN;
    }
    // v(0) = 0, so the floor is in [0, i32::MAX]: keep v(lo) ≤ 0 < v(hi + 1).
    let (mut lo, mut hi) = (0i64, i32::MAX as i64);
    while lo < hi {
        let mid = lo + (hi - lo + 1) / 2;
        if requantize_shifted(mid as i32, m0, s, half) <= 0 {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo as i32
}

/// The slices given to [`quantize_layer`] do not fit together: `weight` is not `out × in` for
/// `out = bias.len()`, or an output slice is shorter than the layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayerShapeError;

impl core::fmt::Display for LayerShapeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "layer shapes do not fit: weight must be bias.len() × in, outputs at least as long"
        )
    }
}

impl core::error::Error for LayerShapeError {}

/// Quantises one dense layer (`weight` row-major `[out][in]`, `in` = `weight.len()/bias.len()`)
/// whose input has scale `s_in`; with `out_q` the multipliers requantise into that tensor, without
/// (a head) they are left 0 and the head dequantises with `w_scale`. Writes `out`-long slices;
/// slices that do not fit are refused with [`LayerShapeError`] before anything is written.
#[allow(clippy::too_many_arguments)]
pub fn quantize_layer(
    weight: &[f32],
    bias: &[f32],
    s_in: f32,
    out_q: Option<ActivationQuant>,
    w_out: &mut [i8],
    b_out: &mut [i32],
    m_out: &mut [i32],
    r_out: &mut [i32],
    scale_out: &mut [f32],
) -> Result<(), LayerShapeError> {
    let outs = bias.len();
    let ins = weight.len().checked_div(outs).unwrap_or(0);
    let fits = ins * outs == weight.len()
        && w_out.len() >= weight.len()
        && [b_out.len(), m_out.len(), r_out.len(), scale_out.len()]
            .iter()
            .all(|&n| n >= outs);
    if !fits {
        return Err(LayerShapeError);
    }
    for c in 0..outs {
        let row = &weight[c * ins..(c + 1) * ins];
        let s_w = weight_scale(row);
        for (q, &w) in w_out[c * ins..(c + 1) * ins].iter_mut().zip(row) {
            *q = quantize_weight(w, s_w);
        }
        b_out[c] = quantize_bias(bias[c], s_in, s_w);
        scale_out[c] = s_w;
        let (m0, r) = match out_q {
            Some(q) => quantize_multiplier(s_in as f64 * s_w as f64 / q.scale as f64),
            None => (0, 0),
        };
        m_out[c] = m0;
        r_out[c] = r;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integer rounding is `roundf` exactly: every ±(k + ½) and its neighbouring floats up to
    /// the 1024 boundary and past it, and a stride through every bit pattern (NaN, infinities and
    /// subnormals included), for a few scales and zero points.
    #[test]
    fn quantize_activation_equals_the_roundf_formula() {
        let plain = |x: f32, q: ActivationQuant| {
            (libm::roundf(x / q.scale) + q.zero_point as f32).clamp(-128.0, 127.0) as i8
        };
        let quants = [
            (1.0, 0),
            (1.0, -128),
            (0.37, 17),
            (1.0 / 255.0, 127),
            (3.0e-3, -5),
        ]
        .map(|(scale, zero_point)| ActivationQuant { scale, zero_point });
        let mut checked = 0u64;
        let mut check = |x: f32| {
            for q in quants {
                assert_eq!(quantize_activation(x, q), plain(x, q), "x = {x:e}, {q:?}");
            }
            checked += 1;
        };
        for k in 0..1100 {
            let half = k as f32 + 0.5;
            for v in [half, -half, k as f32, -(k as f32)] {
                let b = v.to_bits();
                for d in 0..4 {
                    check(f32::from_bits(b.wrapping_add(d)));
                    check(f32::from_bits(b.wrapping_sub(d)));
                }
            }
        }
        let mut bits = 0u32;
        while let Some(next) = bits.checked_add(40_009) {
            check(f32::from_bits(bits));
            bits = next;
        }
        for x in [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1024.0,
            -1024.0,
            1024.5,
        ] {
            check(x);
        }
        assert!(checked > 100_000);
    }

    /// M10 row 14: slices that do not fit are a typed error, not a panic, and nothing is written.
    #[test]
    fn misfitting_slices_are_refused() {
        let (w, b) = ([0.5f32; 6], [0.1f32; 2]); // 2 × 3
        let (mut wq, mut bq, mut m, mut r, mut sc) =
            ([7i8; 6], [7i32; 2], [7i32; 2], [7i32; 2], [7.0f32; 2]);
        assert_eq!(
            quantize_layer(&w, &b, 0.1, None, &mut wq, &mut bq, &mut m, &mut r, &mut sc),
            Ok(())
        );
        let (mut short_w, mut short_b) = ([7i8; 5], [7i32; 1]);
        assert_eq!(
            quantize_layer(
                &w,
                &b,
                0.1,
                None,
                &mut short_w,
                &mut bq,
                &mut m,
                &mut r,
                &mut sc
            ),
            Err(LayerShapeError)
        );
        assert_eq!(short_w, [7; 5], "nothing written");
        assert_eq!(
            quantize_layer(
                &w,
                &b,
                0.1,
                None,
                &mut wq,
                &mut short_b,
                &mut m,
                &mut r,
                &mut sc
            ),
            Err(LayerShapeError)
        );
        // weight not a multiple of bias.len(), and an empty bias with weights.
        assert!(
            quantize_layer(
                &w[..5],
                &b,
                0.1,
                None,
                &mut wq,
                &mut bq,
                &mut m,
                &mut r,
                &mut sc
            )
            .is_err()
        );
        assert!(
            quantize_layer(
                &w,
                &[],
                0.1,
                None,
                &mut wq,
                &mut bq,
                &mut m,
                &mut r,
                &mut sc
            )
            .is_err()
        );
    }
}
