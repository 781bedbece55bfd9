//! The network's input ξ (MODEL.md §5): 7 ego features, then 4 per vehicle slot, 20 slots.
//!
//! | ξ | meaning |
//! |---|---|
//! | 1 | `2·y_0/y_max − 1`, `y_max = 4` |
//! | 2 | `2·v_0/25 − 1` |
//! | 3 | `sgn(v_y,0)` |
//! | 4 | `2·v_set/25 − 1` |
//! | 5 | `(T_set − 1.5)/1.0` |
//! | 6 | `1 − 2·x_0/x_exit` in the exit case, 0 in the continuous case |
//! | 7 | `s_term` |
//! | slot i | `(x_i − x_0)/x_sensor`, `(y_i − y_0)/y_max`, `(v_i − v_0)/(30.6 − 19.4)`, `sgn(v_y,i)` |
//!
//! Only vehicles within `x_sensor` fill slots (the network sees what the sensor sees), in scene
//! order; empty slots hold [`EMPTY_SLOT`] `(−1, 0, 0, 0)`.

use crate::model::Case;
use crate::params::{DriverParams, Params};
use crate::scene::{N_MAX, Scene};

// Defined with the layer table, which the build script reads without the rest of the core.
pub use super::layers::{EGO_FEATURES, SLOT_FEATURES};
/// Number of vehicle slots.
pub const SLOTS: usize = N_MAX;
/// Length of ξ.
pub const FEATURES: usize = EGO_FEATURES + SLOTS * SLOT_FEATURES;
/// `y_max` of ξ1 and the slot's lateral feature.
pub const Y_MAX: f32 = 4.0;
/// The padding of an empty slot.
pub const EMPTY_SLOT: [f32; SLOT_FEATURES] = [-1.0, 0.0, 0.0, 0.0];

/// The input ξ of the network, with how many slots are filled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Features {
    /// The ego features ξ1…ξ7.
    pub ego: [f32; EGO_FEATURES],
    /// The vehicle slots; `slots[filled..]` are [`EMPTY_SLOT`].
    pub slots: [[f32; SLOT_FEATURES]; SLOTS],
    /// Number of filled slots.
    pub filled: usize,
}

impl Features {
    /// ξ of `scene` in `case`.
    pub fn of(scene: &Scene, params: &Params, case: Case) -> Self {
        let ego = scene.ego;
        let v_norm = 25.0;
        let ego_features = [
            2.0 * ego.y() / Y_MAX - 1.0,
            2.0 * ego.v / v_norm - 1.0,
            ego.lateral_sign(),
            2.0 * scene.acc.v_set / v_norm - 1.0,
            (scene.acc.t_set - 1.5) / 1.0,
            match case {
                Case::Exit => 1.0 - 2.0 * ego.x / params.x_exit,
                Case::Continuous => 0.0,
            },
            if scene.terminal { 1.0 } else { 0.0 },
        ];
        let dv_range = DriverParams::AGGRESSIVE.v_set - DriverParams::TIMID.v_set;
        let mut slots = [EMPTY_SLOT; SLOTS];
        let mut filled = 0;
        for car in &scene.others {
            if filled == SLOTS || libm::fabsf(car.x - ego.x) > params.x_sensor {
                continue;
            }
            slots[filled] = [
                (car.x - ego.x) / params.x_sensor,
                (car.y() - ego.y()) / Y_MAX,
                (car.v - ego.v) / dv_range,
                car.lateral_sign(),
            ];
            filled += 1;
        }
        Self {
            ego: ego_features,
            slots,
            filled,
        }
    }

    /// ξ as one flat vector: ego features, then the slots in order.
    pub fn to_flat(&self) -> [f32; FEATURES] {
        let mut out = [0.0; FEATURES];
        out[..EGO_FEATURES].copy_from_slice(&self.ego);
        for (k, s) in self.slots.iter().enumerate() {
            let at = EGO_FEATURES + k * SLOT_FEATURES;
            out[at..at + SLOT_FEATURES].copy_from_slice(s);
        }
        out
    }
}
