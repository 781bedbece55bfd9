//! Arbitrary model parameters, scenes and drivers into the generative model, the pruning, the
//! features and both forward passes: typed errors or results, never a panic.
#![no_main]

use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;
use zerodrive_core::network::{Features, baked};
use zerodrive_core::{
    AccState, Action, Case, DriverParams, Drivers, GenerativeModel, Params, Rng, Scene,
    VehicleState,
};

#[derive(Arbitrary, Debug)]
struct Input {
    exit: bool,
    /// Overrides of the paper's parameters: (index, value).
    params: Vec<(u8, f32)>,
    ego: (f32, f32, u8, i8),
    acc: (f32, f32),
    cars: Vec<((f32, f32, u8, i8), [f32; 8])>,
    actions: Vec<u8>,
    seed: u64,
}

fn set(p: &mut Params, k: u8, v: f32) {
    match k % 20 {
        0 => p.dt = v,
        1 => p.sigma_vel = v,
        2 => p.b_max = v,
        3 => p.v_des = v,
        4 => p.gamma = v,
        5 => p.x_sensor = v,
        6 => p.x_exit = v,
        7 => p.ego_length = v,
        8 => p.car_length = v,
        9 => p.a_min = v,
        10 => p.min_lane_change_gap = v,
        11 => p.c_lane_change = v,
        12 => p.t_set_min = v,
        13 => p.t_set_max = v,
        14 => p.t_set_step = v,
        15 => p.v_set_min = v,
        16 => p.v_set_step = v,
        17 => p.copula_rho = v,
        18 => p.noise_min_gap = v,
        _ => p.insert_distance = v,
    }
}

fuzz_target!(|input: Input| {
    let case = if input.exit {
        Case::Exit
    } else {
        Case::Continuous
    };
    let mut params = Params::default();
    for &(k, v) in input.params.iter().take(8) {
        set(&mut params, k, v);
    }
    let Ok(model) = GenerativeModel::new(params, case) else {
        return;
    };
    let v = |(x, v, h, l): (f32, f32, u8, i8)| VehicleState {
        x,
        v,
        half_lane: h,
        lane_change: l,
    };
    let others: Vec<VehicleState> = input.cars.iter().take(22).map(|c| v(c.0)).collect();
    let drivers: Vec<DriverParams> = input
        .cars
        .iter()
        .take(22)
        .map(|c| DriverParams::from_array(c.1))
        .collect();
    let Ok(mut scene) = Scene::new(
        v(input.ego),
        AccState {
            v_set: input.acc.0,
            t_set: input.acc.1,
        },
        &others,
    ) else {
        return;
    };
    let Ok(drivers) = Drivers::new(&drivers) else {
        return;
    };
    let mut rng = Rng::from_seed(input.seed);
    for &a in input.actions.iter().take(30) {
        let f = Features::of(&scene, model.params(), case);
        let _ = baked::i8_network(model.params().preset, case).forward(&f);
        let _ = baked::f32_weights(model.params().preset, case).forward(&f);
        let _ = model.legal_actions(&scene, &drivers);
        let Some(action) = Action::from_index(a as usize % 5) else {
            return;
        };
        if model.step(&mut scene, &drivers, action, &mut rng).is_err() {
            return;
        }
    }
});
