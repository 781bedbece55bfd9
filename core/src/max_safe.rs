//! The authors' "max safe" acceleration (`no_crash_model.jl`, `max_safe_acc`), and questions
//! about it answered without its square root where the discriminant alone settles them.
//!
//! The acceleration is `−(b_max·Δt + 2v − √D)/(2Δt)` ([`max_safe_acceleration`]), and the
//! `authors` preset asks about it for nearly every vehicle in every step: the noise of a car with
//! a leader is capped by it, and the ego's lane-change pruning compares it with thresholds. Most
//! of the time the answer is far from close — a leader 100 m ahead allows any acceleration a car
//! would take — and the Cortex-M4F has no square root within reach of safe Rust (`f32::sqrt` is
//! `std`'s, and libm's `sqrtf` is ≈ 50 instructions of integer code there), so
//! [`max_safe_acceleration_holds`] first brackets `√D` by two squares and asks the question of
//! the bracket's ends, which decides it exactly whenever the threshold is not within ≈ 0.02 % of
//! the root. The answers are the same bit for bit as asking the computed acceleration
//! (`root_free_answers_are_the_exact_answers` checks it on a million random questions, and the
//! firmware's decisions on the Cortex-M4F, which takes this path, are checked against the host's,
//! which does not: [`ROOT_IS_SOFTWARE`]).

/// Whether the square root is worth avoiding on this target: on Arm (`thumbv7em`) libm's `sqrtf`
/// is software; on x86-64 it is one `sqrtss`, cheaper than the bracket's test.
pub const ROOT_IS_SOFTWARE: bool = cfg!(target_arch = "arm");

/// The largest acceleration this step after which a vehicle at speed `v`, `gap` metres behind a
/// leader at `v_lead`, can still stop behind it if the leader brakes at `b_max` from now on. A
/// negative discriminant (no acceleration is safe) gives `−b_max`.
pub fn max_safe_acceleration(gap: f32, v: f32, v_lead: f32, b_max: f32, dt: f32) -> f32 {
    let discriminant = max_safe_discriminant(gap, v, v_lead, b_max, dt);
    if discriminant < 0.0 {
        return -b_max;
    }
    from_root(b_max * dt + 2.0 * v, libm::sqrtf(discriminant), dt)
}

/// The discriminant `D` of [`max_safe_acceleration`]'s quadratic; negative where no acceleration
/// is safe (the authors' `nullable_max_safe_acc` is then empty).
// Inlined: a `max_safe_acceleration` built on an `Option` compiled worse in the search's hot path
// (callgrind: +2.3 M of 122.8 M for the 2000 iterations).
#[inline(always)]
pub(crate) fn max_safe_discriminant(gap: f32, v: f32, v_lead: f32, b_max: f32, dt: f32) -> f32 {
    8.0 * gap * b_max + b_max * b_max * dt * dt - 4.0 * b_max * dt * v + 4.0 * v_lead * v_lead
}

/// The acceleration `−(k − s)/(2Δt)` of a root `s = √D`, `k = b_max·Δt + 2v`: the one expression
/// both [`max_safe_acceleration`] and the bracket's ends are computed with. Non-decreasing in `s`
/// (in `f32` too: `k − s`, the negation and the division by `2Δt > 0` are each monotone under
/// rounding), which is what lets a bracket of `s` answer for `s`.
#[inline(always)]
fn from_root(k: f32, s: f32, dt: f32) -> f32 {
    -(k - s) / (2.0 * dt)
}

/// Whether `holds` is true of [`max_safe_acceleration`]`(gap, v, v_lead, b_max, dt)` — the
/// same answer bit for bit — for a `holds` that is non-decreasing (false below some value, true
/// from it on: a comparison with a threshold, `m > t`, `m − c ≥ t`) and turns true near `target`.
/// `target` only places the bracket; a poor one costs the square root, never a wrong answer.
///
/// Without the square root wherever the discriminant is not too near the square of the root
/// where the acceleration reaches `target` (the bracket of the module's doc, within ≈ 0.02 %);
/// with it otherwise, or on a target where the root is cheap ([`ROOT_IS_SOFTWARE`]).
#[inline(always)]
pub fn max_safe_acceleration_holds(
    gap: f32,
    v: f32,
    v_lead: f32,
    b_max: f32,
    dt: f32,
    target: f32,
    holds: impl Fn(f32) -> bool,
) -> bool {
    let discriminant = max_safe_discriminant(gap, v, v_lead, b_max, dt);
    if discriminant < 0.0 {
        return holds(-b_max);
    }
    let k = b_max * dt + 2.0 * v;
    if ROOT_IS_SOFTWARE
        && let Some(answer) = answer_without_root(discriminant, k, dt, target, &holds)
    {
        return answer;
    }
    holds(from_root(k, libm::sqrtf(discriminant), dt))
}

/// [`max_safe_acceleration`] where `holds` (as for [`max_safe_acceleration_holds`]) is false of
/// it, or `f32::INFINITY` where it is true: for a caller to whom every acceleration that `holds`
/// is the same as no cap at all (the noise of a car whose cap is above the noise's upper end).
#[inline(always)]
pub fn max_safe_acceleration_below(
    gap: f32,
    v: f32,
    v_lead: f32,
    b_max: f32,
    dt: f32,
    target: f32,
    holds: impl Fn(f32) -> bool,
) -> f32 {
    let discriminant = max_safe_discriminant(gap, v, v_lead, b_max, dt);
    if discriminant < 0.0 {
        return -b_max;
    }
    let k = b_max * dt + 2.0 * v;
    if ROOT_IS_SOFTWARE && answer_without_root(discriminant, k, dt, target, &holds) == Some(true) {
        return f32::INFINITY;
    }
    from_root(k, libm::sqrtf(discriminant), dt)
}

/// `holds(from_root(k, sqrtf(discriminant), dt))` for a non-negative discriminant and a
/// non-decreasing `holds`, where a bracket settles it: `Some(answer)`, else `None`.
///
/// The root `r` at which the acceleration is `target` is `2Δt·target + k`; `above` and `below`
/// are `r` moved out by 2^-12 of itself. If `D ≥ above²·(1 + 2^-20)` (in `f32`), then
/// `√D > above` in real numbers — the two roundings of the product lose at most 2^-23 of it, the
/// factor adds 2^-20 — and so the correctly rounded `sqrtf(D) ≥ above` (rounding is monotone and
/// `above` is a float); the acceleration being non-decreasing in the root ([`from_root`]),
/// `holds` of `above`'s acceleration then means `holds` of `D`'s. Likewise, if
/// `D ≤ below²·(1 − 2^-20)`, then `sqrtf(D) ≤ below`, and `holds` false of `below`'s acceleration
/// means false of `D`'s. The ends must be at least 1 (a square that is not subnormal keeps the
/// relative bound); NaNs fail every comparison and fall through to `None`.
#[inline(always)]
fn answer_without_root(
    discriminant: f32,
    k: f32,
    dt: f32,
    target: f32,
    holds: &impl Fn(f32) -> bool,
) -> Option<bool> {
    const OUT: f32 = 1.0 / 4096.0;
    const SQUARE_UP: f32 = 1.0 + 1.0 / 1_048_576.0;
    const SQUARE_DOWN: f32 = 1.0 - 1.0 / 1_048_576.0;
    let root = 2.0 * dt * target + k;
    let above = root + root * OUT;
    if above >= 1.0 && discriminant >= above * above * SQUARE_UP && holds(from_root(k, above, dt)) {
        return Some(true);
    }
    let below = root - root * OUT;
    if below >= 1.0
        && discriminant <= below * below * SQUARE_DOWN
        && !holds(from_root(k, below, dt))
    {
        return Some(false);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// Random questions of the three shapes the model asks, `m > t`, `m ≥ t` and `m − c ≥ t`,
    /// with the threshold often right at the computed acceleration: the bracket's answer (taken
    /// here on every target) is the exact one, and it does answer most of them.
    #[test]
    fn root_free_answers_are_the_exact_answers() {
        let mut rng = Rng::from_seed(21);
        let (mut answered, mut total) = (0u32, 0u32);
        for _ in 0..1_000_000 {
            let gap = 300.0 * rng.uniform() - 20.0;
            let (v, v_lead) = (40.0 * rng.uniform(), 40.0 * rng.uniform());
            let (b, dt) = (4.0 + 6.0 * rng.uniform(), 0.25 + rng.uniform());
            let d = max_safe_discriminant(gap, v, v_lead, b, dt);
            if d < 0.0 {
                continue;
            }
            let exact = max_safe_acceleration(gap, v, v_lead, b, dt);
            let c = 4.0 * rng.uniform() - 2.0;
            let t = match rng.uniform() {
                u if u < 0.3 => exact,
                u if u < 0.4 => exact - c,
                _ => 20.0 * rng.uniform() - 10.0,
            };
            let k = b * dt + 2.0 * v;
            let questions: [(&dyn Fn(f32) -> bool, f32); 3] =
                [(&|m| m > t, t), (&|m| m >= t, t), (&|m| m - c >= t, t + c)];
            for (holds, target) in questions {
                total += 1;
                if let Some(answer) = answer_without_root(d, k, dt, target, &holds) {
                    answered += 1;
                    assert_eq!(
                        answer,
                        holds(exact),
                        "gap {gap} v {v} {v_lead} b {b} dt {dt} t {t}"
                    );
                }
            }
        }
        assert!(answered > total / 2, "{answered} of {total}");
    }

    #[test]
    fn the_capped_acceleration_is_exact_or_no_cap() {
        let mut rng = Rng::from_seed(22);
        for _ in 0..100_000 {
            let (gap, v, v_lead) = (
                200.0 * rng.uniform(),
                40.0 * rng.uniform(),
                40.0 * rng.uniform(),
            );
            let (idm, half) = (6.0 * rng.uniform() - 4.0, rng.uniform());
            let exact = max_safe_acceleration(gap, v, v_lead, 9.0, 0.75);
            let holds = |m: f32| m - idm >= half;
            let below = max_safe_acceleration_below(gap, v, v_lead, 9.0, 0.75, idm + half, holds);
            if below == f32::INFINITY {
                assert!(holds(exact));
            } else {
                assert_eq!(below.to_bits(), exact.to_bits());
            }
            let holds_now =
                max_safe_acceleration_holds(gap, v, v_lead, 9.0, 0.75, idm, |m| m > idm);
            assert_eq!(holds_now, exact > idm);
        }
    }
}
