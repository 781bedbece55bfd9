//! The simulator's sensor: what the ego observes of the true state (MODEL.md §4).
//!
//! Every surrounding vehicle within `x_sensor` of the ego is reported exactly, with its index in
//! the episode as the track id (vehicles never enter or leave an episode's state, so the index is
//! stable); nothing beyond is reported. Lateral speed is `±0.5 lane/Δt` during a lane change.

use zerodrive_core::observation::{Observation, ObservedVehicle};
use zerodrive_core::scene::{Drivers, N_MAX, Scene};
use zerodrive_core::{DriverParams, Params};

/// The observation of `scene`.
pub fn observe(scene: &Scene, params: &Params) -> Observation {
    let lane_change_speed = 0.5 / params.dt;
    let mut candidates = [ObservedVehicle {
        id: 0,
        x: 0.0,
        y: 0.0,
        vx: 0.0,
        vy: 0.0,
    }; N_MAX];
    for (k, v) in scene.others.iter().enumerate() {
        candidates[k] = ObservedVehicle::of_state(k as u32 + 1, v, lane_change_speed);
    }
    Observation::from_candidates(
        scene.ego,
        scene.acc,
        &candidates[..scene.others.len()],
        params.x_sensor,
    )
}

/// The true drivers of the observed vehicles, in observation order (omniscient mode).
pub fn true_drivers(obs: &Observation, drivers: &Drivers) -> Drivers {
    let mut out = Drivers::default();
    for v in &obs.vehicles {
        let d = drivers
            .get(v.id as usize - 1)
            .copied()
            .unwrap_or(DriverParams::NORMAL);
        let _ = out.push(d);
    }
    out
}
