//! The Intelligent Driver Model, paper Eqs. (8)–(9): the longitudinal model of every vehicle and
//! the ego's ACC.
//!
//! `v̇ = a·(1 − (v/v_set)^4 − (d*/d)^2)`, `d* = d0 + max(0, v·T_set + v·Δv/(2√(ab)))`.
//!
//! The `max(0, ·)` on the dynamic part of `d*` is Treiber's formulation of the IDM; the paper
//! writes `d*` without it, which only differs when the leader pulls away so fast that the
//! dynamic term is negative — there the unclamped `d*` can turn negative and its *square* would
//! then demand braking from a vehicle whose leader is escaping. We take the clamp, so `d* ≥ d0`.
//! The gap is floored at 1 mm so that an overlapping or touching leader gives a huge (finite)
//! braking demand instead of a division by zero.

use crate::minmax::max;
use crate::params::DriverParams;

/// Smallest gap used in `(d*/d)^2` (m).
pub const MIN_GAP: f32 = 1e-3;

/// The vehicle ahead as the IDM sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leader {
    /// Bumper-to-bumper gap `d` (m).
    pub gap: f32,
    /// Leader speed (m/s).
    pub v: f32,
}

/// A driver as the IDM evaluates it: its parameters and `2√(ab)` of Eq. (9), computed once.
///
/// One vehicle's IDM runs up to a dozen times per step of `G` (its own acceleration, MOBIL's
/// candidate changes, the followers' gains) and three times per particle of the belief update,
/// always with the same driver; on a Cortex-M4F the square root is software (libm's: the core
/// cannot emit `vsqrt` without `unsafe`). The value is the same expression either way, so every
/// result is the same bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Driver {
    params: DriverParams,
    two_sqrt_ab: f32,
}

impl Driver {
    /// The driver with parameters `params`.
    pub fn new(params: DriverParams) -> Self {
        Self {
            params,
            two_sqrt_ab: 2.0 * libm::sqrtf(params.a * params.b),
        }
    }

    /// Its parameters.
    pub const fn params(&self) -> &DriverParams {
        &self.params
    }

    /// The same driver with another setpoint (the ego's ACC moves `v_set` and `T_set`, and has
    /// its own `d0`): `a` and `b`, and so `2√(ab)`, are kept.
    pub const fn with_setpoint(mut self, v_set: f32, t_set: f32, d0: f32) -> Self {
        self.params.v_set = v_set;
        self.params.t_set = t_set;
        self.params.d0 = d0;
        self
    }

    /// Desired gap `d*(v, Δv)`, Eq. (9), with `Δv = v − v_lead`.
    pub fn desired_gap(&self, v: f32, v_lead: f32) -> f32 {
        let d = &self.params;
        let dv = v - v_lead;
        let dynamic = v * d.t_set + v * dv / self.two_sqrt_ab;
        d.d0 + max(dynamic, 0.0)
    }

    /// IDM acceleration `v̇_IDM`, Eq. (8). With no leader the interaction term is 0.
    pub fn acceleration(&self, v: f32, leader: Option<Leader>) -> f32 {
        let d = &self.params;
        let ratio = v / d.v_set;
        let free = 1.0 - ratio * ratio * ratio * ratio;
        let interaction = match leader {
            Some(l) => {
                let s = self.desired_gap(v, l.v) / max(l.gap, MIN_GAP);
                s * s
            }
            None => 0.0,
        };
        d.a * (free - interaction)
    }
}

/// Desired gap `d*(v, Δv)`, Eq. (9), of `driver` ([`Driver::desired_gap`]).
pub fn desired_gap(driver: &DriverParams, v: f32, v_lead: f32) -> f32 {
    Driver::new(*driver).desired_gap(v, v_lead)
}

/// IDM acceleration `v̇_IDM`, Eq. (8), of `driver` ([`Driver::acceleration`]).
pub fn acceleration(driver: &DriverParams, v: f32, leader: Option<Leader>) -> f32 {
    Driver::new(*driver).acceleration(v, leader)
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: DriverParams = DriverParams::NORMAL;

    fn close(a: f32, b: f32) {
        assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    }

    #[test]
    fn no_leader_is_free_road() {
        // a·(1 − (20/25)^4) = 1.4·(1 − 0.4096) = 0.82656
        close(acceleration(&N, 20.0, None), 0.82656);
        close(acceleration(&N, 25.0, None), 0.0);
        // At rest on an empty road: full acceleration a.
        close(acceleration(&N, 0.0, None), 1.4);
        // Above the set speed it brakes: 1.4·(1 − 1.2^4) = 1.4·(1 − 2.0736) = −1.50304
        close(acceleration(&N, 30.0, None), -1.50304);
    }

    #[test]
    fn same_speed_leader() {
        // v = 20, Δv = 0: d* = 2 + 20·1.5 = 32; d = 40: (32/40)^2 = 0.64
        // 1.4·(1 − 0.4096 − 0.64) = −0.06944
        close(desired_gap(&N, 20.0, 20.0), 32.0);
        close(
            acceleration(&N, 20.0, Some(Leader { gap: 40.0, v: 20.0 })),
            -0.06944,
        );
    }

    #[test]
    fn stopped_leader() {
        // v = 20, leader at rest, Δv = 20: √(ab) = √2.8 = 1.6733201
        // d* = 2 + 30 + 400/(2·1.6733201) = 32 + 119.522861 = 151.522861
        // d = 50: (d*/d)^2 = 9.18387; 1.4·(1 − 0.4096 − 9.18387) = −12.03078
        close(desired_gap(&N, 20.0, 0.0), 151.52286);
        let a = acceleration(&N, 20.0, Some(Leader { gap: 50.0, v: 0.0 }));
        assert!((a - -12.030_78).abs() < 1e-3, "{a}");
        // Standing behind a stopped leader at exactly d0: 1.4·(1 − 0 − 1) = 0.
        close(
            acceleration(&N, 0.0, Some(Leader { gap: 2.0, v: 0.0 })),
            0.0,
        );
    }

    #[test]
    fn escaping_leader_clamps_dynamic_term() {
        // v = 10, leader at 30: dynamic = 15 + 10·(−20)/3.3466 = −44.8 < 0, so d* = d0 = 2.
        close(desired_gap(&N, 10.0, 30.0), 2.0);
        // d = 4: 1.4·(1 − 0.0256 − 0.25) = 1.01416
        close(
            acceleration(&N, 10.0, Some(Leader { gap: 4.0, v: 30.0 })),
            1.01416,
        );
    }

    #[test]
    fn overlapping_leader_is_finite_hard_braking() {
        let a = acceleration(&N, 20.0, Some(Leader { gap: -3.0, v: 20.0 }));
        assert!(a.is_finite() && a < -1e3);
    }

    #[test]
    fn timid_driver_values() {
        // Timid: v_set 19.4, T 2.0, d0 4, a 0.8, b 1.0; v = 15, leader 17 at 30 m.
        // d* = 4 + 30 + 15·(−2)/(2·√0.8) = 34 − 16.770510 = 17.229490
        // (15/19.4)^4 = 0.357397; (17.22949/30)^2 = 0.329842; 0.8·(1 − 0.357397 − 0.329842)
        let t = DriverParams::TIMID;
        close(desired_gap(&t, 15.0, 17.0), 17.229_49);
        close(
            acceleration(&t, 15.0, Some(Leader { gap: 30.0, v: 17.0 })),
            0.250_209,
        );
    }
}
