//! A compact encoding of a [`Scene`] for the nodes of a search tree: 88 bytes instead of 268
//! (and the node's priors in 16 bits), so that the paper's tree (`n = 2000`) and particle filter
//! (`M = 500`) fit in 512 KiB of RAM with room for the stack
//! ([`CompactPaperController`](crate::controller::CompactPaperController)).
//!
//! The ego and its ACC setpoint are kept exactly (`f32` bits). Each surrounding vehicle is 28
//! bits, relative to the ego:
//!
//! | field | bits | unit | range |
//! |---|---|---|---|
//! | `x − x_ego` | 13 (signed) | 5 cm | ±204.75 m |
//! | `v` | 10 | 0.04 m/s | 0 … 40.92 m/s |
//! | lateral position | 3 + 2 | half lane, lane-change direction | exact |
//!
//! A value outside its range is clamped (a vehicle more than 204 m away is beyond any sensor
//! range the model uses; no car's desired speed is near 41 m/s). The rounding is to nearest: at
//! most 2.5 cm and 0.02 m/s per stored step, against the model's per-step speed noise of
//! `σ_vel = 0.5 m/s`. This is lossy, so a search over compact nodes does not give the bits of
//! one over exact nodes (`Node<Scene>`): the root is stored compactly too, and every node's
//! children are stepped from its decoded state. Evaluations of a compact tree are therefore
//! measured against the exact one (BENCHMARKS.md, "Compact nodes"), not assumed equal.
//! The network evaluates a new node on the state as it was reached, before it is stored.

use crate::scene::{AccState, MAX_HALF_LANE, N_MAX, Scene, VehicleState};

use super::tree::NodeState;

/// Bytes of the packed vehicles: two vehicles (56 bits) per 7 bytes.
const VEHICLE_BYTES: usize = N_MAX.div_ceil(2) * 7;

/// Full scale of a stored prior.
const PRIOR_SCALE: f32 = u16::MAX as f32;

/// Position step (m).
const DX_UNIT: f32 = 0.05;
/// Speed step (m/s).
const V_UNIT: f32 = 0.04;
/// Bits of the signed position, the speed and the lateral position.
const DX_BITS: u32 = 13;
const V_BITS: u32 = 10;
const LANE_BITS: u32 = 5;
/// Bits of one vehicle.
const VEHICLE_BITS: u32 = DX_BITS + V_BITS + LANE_BITS;

// Every lateral position fits its 3 + 2 bits.
const _: () = assert!(MAX_HALF_LANE < 8 && VEHICLE_BITS == 28);

/// A [`Scene`] in 88 bytes (see the module docs). All zeros is the empty slot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CompactScene {
    /// `x`, `v` of the ego and `v_set`, `T_set` of its ACC, as `f32` bits (bytes, so that the
    /// struct has alignment 1 and no padding inside a node).
    exact: [[u8; 4]; 4],
    /// The ego's lateral position ([`lateral`]) and the terminal flag (bit 5).
    ego_lateral: u8,
    /// Number of surrounding vehicles.
    len: u8,
    /// The surrounding vehicles, 28 bits each ([`pack_vehicle`]), little-endian.
    vehicles: [u8; VEHICLE_BYTES],
}

/// Half lane (3 bits) and lane-change direction (2 bits, two's complement: 0, 1, 3 = −1), so
/// that a vehicle centred in lane 0 is all zeros.
fn lateral(v: &VehicleState) -> u64 {
    (v.half_lane.min(MAX_HALF_LANE) as u64) | (((v.lane_change.clamp(-1, 1) as u8 & 3) as u64) << 3)
}

/// The lateral fields of [`lateral`]'s 5 bits.
fn from_lateral(bits: u64) -> (u8, i8) {
    let dir = ((bits >> 3) & 3) as i8;
    ((bits & 7) as u8, if dir == 3 { -1 } else { dir })
}

/// One vehicle relative to the ego's `x` in 28 bits: position, speed, lateral position.
fn pack_vehicle(v: &VehicleState, ego_x: f32) -> u64 {
    let dx_max = (1i32 << (DX_BITS - 1)) - 1;
    let dx = libm::roundf((v.x - ego_x) / DX_UNIT) as i32; // NaN casts to 0
    let dx = dx.clamp(-dx_max - 1, dx_max) as u64 & ((1 << DX_BITS) - 1);
    let speed = (libm::roundf(v.v / V_UNIT) as i32).clamp(0, (1 << V_BITS) - 1) as u64;
    dx | (speed << DX_BITS) | (lateral(v) << (DX_BITS + V_BITS))
}

/// The vehicle of [`pack_vehicle`]'s 28 bits.
fn unpack_vehicle(bits: u64, ego_x: f32) -> VehicleState {
    let raw = (bits & ((1 << DX_BITS) - 1)) as i32;
    let dx = (raw << (32 - DX_BITS)) >> (32 - DX_BITS); // sign-extend
    let speed = ((bits >> DX_BITS) & ((1 << V_BITS) - 1)) as f32;
    let (half_lane, lane_change) = from_lateral(bits >> (DX_BITS + V_BITS));
    VehicleState {
        x: ego_x + dx as f32 * DX_UNIT,
        v: speed * V_UNIT,
        half_lane,
        lane_change,
    }
}

impl CompactScene {
    /// The empty slot: all zeros.
    pub const EMPTY: Self = Self {
        exact: [[0; 4]; 4],
        ego_lateral: 0,
        len: 0,
        vehicles: [0; VEHICLE_BYTES],
    };

    /// The compact form of `scene`.
    pub fn of(scene: &Scene) -> Self {
        let mut c = Self::EMPTY;
        <Self as NodeState>::store(scene, &mut c);
        c
    }
}

impl NodeState for CompactScene {
    type State = Scene;
    const EMPTY: Self = CompactScene::EMPTY;

    /// Priors in 16 bits: `round(p·65 535)`, a resolution of 1.5·10⁻⁵.
    type Prior = u16;
    const NO_PRIOR: u16 = 0;
    fn store_prior(p: f32) -> u16 {
        // NaN clamps to NaN and casts to 0.
        libm::roundf(p.clamp(0.0, 1.0) * PRIOR_SCALE) as u16
    }
    fn load_prior(p: u16) -> f32 {
        p as f32 / PRIOR_SCALE
    }

    fn store(scene: &Scene, slot: &mut Self) {
        let e = &scene.ego;
        slot.exact = [e.x, e.v, scene.acc.v_set, scene.acc.t_set].map(f32::to_le_bytes);
        slot.ego_lateral = (lateral(e) | (u64::from(scene.terminal) << LANE_BITS)) as u8;
        slot.len = scene.others.len() as u8;
        slot.vehicles = [0; VEHICLE_BYTES];
        for (pair, cars) in slot.vehicles.chunks_mut(7).zip(scene.others.chunks(2)) {
            let lo = pack_vehicle(&cars[0], e.x);
            let hi = cars.get(1).map_or(0, |c| pack_vehicle(c, e.x));
            let bits = lo | (hi << VEHICLE_BITS);
            pair.copy_from_slice(&bits.to_le_bytes()[..7]);
        }
    }

    fn load(&self) -> Scene {
        let [x, v, v_set, t_set] = self.exact.map(f32::from_le_bytes);
        let (half_lane, lane_change) = from_lateral(self.ego_lateral as u64);
        let mut scene = Scene {
            ego: VehicleState {
                x,
                v,
                half_lane,
                lane_change,
            },
            acc: AccState { v_set, t_set },
            others: heapless::Vec::new(),
            terminal: self.ego_lateral >> LANE_BITS & 1 == 1,
        };
        let len = (self.len as usize).min(N_MAX);
        for (k, pair) in self.vehicles.chunks(7).enumerate() {
            let mut word = [0u8; 8];
            word[..7].copy_from_slice(pair);
            let bits = u64::from_le_bytes(word);
            for half in 0..2 {
                if 2 * k + half < len {
                    let car = unpack_vehicle(bits >> (half as u32 * VEHICLE_BITS), x);
                    // `len ≤ N_MAX`: the push always fits.
                    let _ = scene.others.push(car);
                }
            }
        }
        scene
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(x: f32, v: f32, half_lane: u8, lane_change: i8) -> VehicleState {
        VehicleState {
            x,
            v,
            half_lane,
            lane_change,
        }
    }

    #[test]
    fn size_and_round_trip() {
        assert_eq!(core::mem::size_of::<CompactScene>(), 88);
        let mut scene = Scene {
            ego: car(512.25, 21.3, 3, 1),
            acc: AccState {
                v_set: 22.0,
                t_set: 1.75,
            },
            others: heapless::Vec::new(),
            terminal: true,
        };
        for k in 0..N_MAX {
            let dx = -190.0 + 19.7 * k as f32;
            let lane = (k % 5) as u8;
            let dir = if lane % 2 == 1 { [-1, 1][k % 2] } else { 0 };
            scene
                .others
                .push(car(512.25 + dx, 15.0 + 0.77 * k as f32, lane, dir))
                .unwrap();
        }
        let back = CompactScene::of(&scene).load();
        assert_eq!(back.ego, scene.ego);
        assert_eq!(back.acc, scene.acc);
        assert!(back.terminal);
        assert_eq!(back.others.len(), N_MAX);
        for (a, b) in back.others.iter().zip(&scene.others) {
            assert!((a.x - b.x).abs() <= 0.5 * DX_UNIT + 1e-3, "{a:?} {b:?}");
            assert!((a.v - b.v).abs() <= 0.5 * V_UNIT + 1e-4, "{a:?} {b:?}");
            assert_eq!((a.half_lane, a.lane_change), (b.half_lane, b.lane_change));
        }
        // Storing what was loaded is a fixed point (no drift from re-encoding).
        let again = CompactScene::of(&back);
        assert_eq!(again, CompactScene::of(&scene));
    }

    #[test]
    fn out_of_range_values_are_clamped_and_empty_is_zero() {
        let mut scene = Scene::EMPTY;
        scene.ego = car(0.0, 20.0, 0, 0);
        scene.others.push(car(900.0, 55.0, 4, 0)).unwrap();
        scene.others.push(car(-900.0, -3.0, 2, 0)).unwrap();
        scene.others.push(car(f32::NAN, 10.0, 0, 0)).unwrap();
        let back = CompactScene::of(&scene).load();
        assert!((back.others[0].x - 204.75).abs() < 1e-3 && back.others[0].v > 40.9);
        assert!((back.others[1].x + 204.8).abs() < 1e-3 && back.others[1].v == 0.0);
        assert_eq!(back.others[2].x, 0.0);
        assert_eq!(CompactScene::of(&Scene::EMPTY), CompactScene::EMPTY);
        assert_eq!(CompactScene::EMPTY.load(), Scene::EMPTY);
    }
}
