//! `f32::min` and `f32::max` without a call on the Cortex-M4F.
//!
//! On 32-bit Arm `core`'s `min`/`max` compile to calls of compiler-builtins' `fminf`/`fmaxf`
//! (IEEE 754-2008 minNum/maxNum; an FPv4 FPU has no `vminnm`): about twenty instructions a call
//! with the register moves, and the generative model's step makes several per vehicle. Here
//! they are the expressions of those functions (libm's `generic/fmin.rs` and `fmax.rs`), inlined:
//! the result of the call for every input (bit for bit, but for a NaN's payload, which no step
//! makes). Elsewhere they are `core`'s, which the compiler inlines already; the two agree on
//! every value, and minNum lets the sign of a zero result differ when the inputs are zeros of
//! both signs (the firmware's replay checks that host and target decide the same bits).

/// `x.min(y)`: the smaller of the two; the other one if one is NaN.
#[inline(always)]
pub(crate) fn min(x: f32, y: f32) -> f32 {
    #[cfg(target_arch = "arm")]
    {
        min_num(x, y)
    }
    #[cfg(not(target_arch = "arm"))]
    {
        x.min(y)
    }
}

/// `x.max(y)`: the larger of the two; the other one if one is NaN.
#[inline(always)]
pub(crate) fn max(x: f32, y: f32) -> f32 {
    #[cfg(target_arch = "arm")]
    {
        max_num(x, y)
    }
    #[cfg(not(target_arch = "arm"))]
    {
        x.max(y)
    }
}

/// libm's `fminf` (`generic/fmin.rs`) without its canonicalisation of a NaN.
#[cfg(any(target_arch = "arm", test))]
#[inline(always)]
fn min_num(x: f32, y: f32) -> f32 {
    if y.is_nan() || x < y { x } else { y }
}

/// libm's `fmaxf` (`generic/fmax.rs`) without its canonicalisation of a NaN.
#[cfg(any(target_arch = "arm", test))]
#[inline(always)]
fn max_num(x: f32, y: f32) -> f32 {
    if x.is_nan() || x < y { y } else { x }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Arm expressions, checked on the host against `core`'s: the same value wherever both
    /// are defined alike (the sign of an equal zero is either, as minNum allows).
    #[test]
    fn agrees_with_core() {
        let values = [
            -f32::INFINITY,
            -12.5,
            -1e-5,
            0.0,
            1e-5,
            0.75,
            3.0,
            f32::INFINITY,
            f32::NAN,
        ];
        for x in values {
            for y in values {
                for (got, want) in [(min_num(x, y), x.min(y)), (max_num(x, y), x.max(y))] {
                    assert!(got == want || (got.is_nan() && want.is_nan()), "{x} {y}");
                }
            }
        }
    }
}
