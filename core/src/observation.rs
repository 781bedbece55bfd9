//! What the ego's sensors report: its own full state and the physical state of every vehicle
//! within `x_sensor`, each with a stable track id (MODEL.md §4). Driver parameters are never observed.
//!
//! Lateral positions are reported in lane units and lateral speeds in lanes/s, as a sensor would;
//! the model only knows positions on the half-lane grid, so `y` must lie on it (within 1e-3
//! lanes), and a vehicle between lanes must report a non-zero `v_y` (its direction).
//!
//! If a sensor offers more candidates than the fixed capacity, [`Observation::from_candidates`]
//! keeps the `N_max` nearest by `|x − x_0|` (ties: lower id first), the ones that matter most for
//! the next decision.

use heapless::Vec;

use crate::error::{Error, Quantity, check_range};
use crate::params::Params;
use crate::scene::{AccState, MAX_HALF_LANE, N_MAX, Scene, VehicleState};

/// One tracked vehicle as the sensor reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservedVehicle {
    /// Stable track id.
    pub id: u32,
    /// Longitudinal position of the centre (m).
    pub x: f32,
    /// Lateral position (lanes; lane centres at integers).
    pub y: f32,
    /// Longitudinal speed (m/s).
    pub vx: f32,
    /// Lateral speed (lanes/s; positive = moving left).
    pub vy: f32,
}

impl ObservedVehicle {
    /// Checks the numbers and converts to the model's vehicle state.
    pub fn to_state(&self) -> Result<VehicleState, Error> {
        check_range(self.y, 0.0, MAX_HALF_LANE as f32 * 0.5, Quantity::Lane)?;
        if !self.vy.is_finite() {
            return Err(Error::NonFinite(Quantity::LaneChangeDirection));
        }
        let half = libm::roundf(2.0 * self.y);
        if libm::fabsf(2.0 * self.y - half) > 2e-3 {
            return Err(Error::OutOfRange(Quantity::Lane));
        }
        let half_lane = half as u8;
        let between = half_lane % 2 == 1;
        if between && self.vy == 0.0 {
            return Err(Error::OutOfRange(Quantity::LaneChangeDirection));
        }
        let lane_change = if !between {
            0
        } else if self.vy > 0.0 {
            1
        } else {
            -1
        };
        let state = VehicleState {
            x: self.x,
            v: self.vx,
            half_lane,
            lane_change,
        };
        state.validate()?;
        Ok(state)
    }

    /// The report a perfect sensor gives of `state` under track `id`.
    pub fn of_state(id: u32, state: &VehicleState, lane_change_speed: f32) -> Self {
        Self {
            id,
            x: state.x,
            y: state.y(),
            vx: state.v,
            vy: state.lane_change as f32 * lane_change_speed,
        }
    }
}

/// One observation `o`: ego state, ego driver state, tracked vehicles.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// The ego's physical state.
    pub ego: VehicleState,
    /// The ego's ACC setpoint.
    pub acc: AccState,
    /// Tracked vehicles in sensor range, at most `N_max`.
    pub vehicles: Vec<ObservedVehicle, N_MAX>,
    /// The sensor frame's sequence number, one per 0.75 s step, if the source numbers its frames
    /// (the C ABI, the ECU link and HIL logs always do). With numbers, the particle filter
    /// refuses a repeated or backwards frame ([`Error::StaleObservation`]) and notices dropped
    /// ones; without (`None`: simulation, tests) each observation is taken as the next step.
    pub sequence: Option<u32>,
}

impl Observation {
    /// A placeholder: the ego at rest in lane 0, zero ACC setpoint, no vehicles (all zero bytes).
    pub const EMPTY: Self = Self {
        ego: VehicleState::in_lane(0.0, 0.0, 0),
        acc: AccState {
            v_set: 0.0,
            t_set: 0.0,
        },
        vehicles: Vec::new(),
        sequence: None,
    };

    /// An observation of exactly these vehicles (more than `N_max` is an error).
    pub fn new(
        ego: VehicleState,
        acc: AccState,
        vehicles: &[ObservedVehicle],
    ) -> Result<Self, Error> {
        let vehicles = Vec::from_slice(vehicles).map_err(|_| Error::TooManyVehicles)?;
        Ok(Self {
            ego,
            acc,
            vehicles,
            sequence: None,
        })
    }

    /// The same observation numbered as sensor frame `sequence`.
    pub fn with_sequence(mut self, sequence: u32) -> Self {
        self.sequence = Some(sequence);
        self
    }

    /// What a sensor of range `x_sensor` reports from `candidates`: those within range, and of
    /// them the `N_max` nearest (ties: lower id first).
    pub fn from_candidates(
        ego: VehicleState,
        acc: AccState,
        candidates: &[ObservedVehicle],
        x_sensor: f32,
    ) -> Self {
        let mut vehicles: Vec<ObservedVehicle, N_MAX> = Vec::new();
        let dist = |v: &ObservedVehicle| libm::fabsf(v.x - ego.x);
        let nearer = |a: &ObservedVehicle, b: &ObservedVehicle| {
            dist(a) < dist(b) || (dist(a) == dist(b) && a.id < b.id)
        };
        for c in candidates.iter().filter(|c| dist(c) <= x_sensor) {
            if vehicles.push(*c).is_err() {
                // Full: replace the farthest if this one is nearer.
                let mut far = 0;
                for k in 1..vehicles.len() {
                    if nearer(&vehicles[far], &vehicles[k]) {
                        far = k;
                    }
                }
                if nearer(c, &vehicles[far]) {
                    vehicles[far] = *c;
                }
            }
        }
        Self {
            ego,
            acc,
            vehicles,
            sequence: None,
        }
    }

    /// Checks every number, that ids are unique, and converts to a scene (vehicles in
    /// observation order).
    pub fn to_scene(&self, params: &Params) -> Result<Scene, Error> {
        let mut scene = Scene {
            ego: self.ego,
            acc: self.acc,
            others: Vec::new(),
            terminal: false,
        };
        scene.ego.validate()?;
        scene.acc.validate(params)?;
        for (k, v) in self.vehicles.iter().enumerate() {
            if self.vehicles[..k].iter().any(|w| w.id == v.id) {
                return Err(Error::DuplicateTrackId);
            }
            scene
                .others
                .push(v.to_state()?)
                .map_err(|_| Error::TooManyVehicles)?;
        }
        Ok(scene)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(id: u32, x: f32) -> ObservedVehicle {
        ObservedVehicle {
            id,
            x,
            y: 1.0,
            vx: 20.0,
            vy: 0.0,
        }
    }

    #[test]
    fn sensor_keeps_nearest_in_range() {
        let ego = VehicleState::in_lane(0.0, 20.0, 1);
        // 30 cars in range and one (id 99) beyond it.
        let cands: [ObservedVehicle; 31] = core::array::from_fn(|i| {
            if i < 30 {
                car(i as u32, -95.0 + 6.5 * i as f32)
            } else {
                car(99, 150.0)
            }
        });
        let o = Observation::from_candidates(ego, AccState::NORMAL, &cands, 100.0);
        assert_eq!(o.vehicles.len(), N_MAX);
        assert!(o.vehicles.iter().all(|v| v.x.abs() <= 100.0 && v.id != 99));
        let worst_kept = o.vehicles.iter().map(|v| v.x.abs()).fold(0.0, f32::max);
        let best_dropped = cands
            .iter()
            .filter(|c| c.x.abs() <= 100.0 && !o.vehicles.iter().any(|v| v.id == c.id))
            .map(|c| c.x.abs())
            .fold(f32::MAX, f32::min);
        assert!(worst_kept <= best_dropped);
    }

    #[test]
    fn bad_observations_are_typed_errors() {
        let p = Params::default();
        let ego = VehicleState::in_lane(0.0, 20.0, 1);
        let check = |v: ObservedVehicle| {
            Observation::new(ego, AccState::NORMAL, &[v])
                .unwrap()
                .to_scene(&p)
        };
        assert_eq!(
            check(ObservedVehicle {
                vx: f32::NAN,
                ..car(1, 5.0)
            }),
            Err(Error::NonFinite(Quantity::Speed))
        );
        assert_eq!(
            check(ObservedVehicle {
                vx: -1.0,
                ..car(1, 5.0)
            }),
            Err(Error::OutOfRange(Quantity::Speed))
        );
        assert_eq!(
            check(ObservedVehicle {
                y: 3.5,
                ..car(1, 5.0)
            }),
            Err(Error::OutOfRange(Quantity::Lane))
        );
        assert_eq!(
            check(ObservedVehicle {
                y: 1.3,
                ..car(1, 5.0)
            }),
            Err(Error::OutOfRange(Quantity::Lane))
        );
        assert_eq!(
            check(ObservedVehicle {
                y: 1.5,
                vy: 0.0,
                ..car(1, 5.0)
            }),
            Err(Error::OutOfRange(Quantity::LaneChangeDirection))
        );
        assert_eq!(
            check(ObservedVehicle {
                x: f32::INFINITY,
                ..car(1, 5.0)
            }),
            Err(Error::NonFinite(Quantity::Position))
        );
        let dup = Observation::new(ego, AccState::NORMAL, &[car(4, 10.0), car(4, 30.0)]).unwrap();
        assert_eq!(dup.to_scene(&p), Err(Error::DuplicateTrackId));
        let many = [car(1, 1.0); N_MAX + 1];
        assert_eq!(
            Observation::new(ego, AccState::NORMAL, &many),
            Err(Error::TooManyVehicles)
        );
        let mid = ObservedVehicle {
            y: 1.5,
            vy: -0.67,
            ..car(1, 5.0)
        }
        .to_state()
        .unwrap();
        assert_eq!((mid.half_lane, mid.lane_change), (3, -1));
    }
}
