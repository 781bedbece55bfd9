//! no_std link check: runs the core's generative model and its deployed `Controller` without
//! `std` or `alloc`.
//!
//! Exit status 0 when a few steps of the model ran and stayed valid, 1 otherwise.
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use zerodrive_core::belief::ParticleFilter;
use zerodrive_core::controller::{Controller, Setup, Start};
use zerodrive_core::observation::{Observation, ObservedVehicle};
use zerodrive_core::search::{Budget, NoClock, Node};
use zerodrive_core::{
    AccState, Action, Case, DriverParams, Drivers, GenerativeModel, Rng, Scene, VehicleState,
};

#[panic_handler]
fn panic(_info: &PanicInfo) -> ! {
    loop {}
}

fn drive() -> Result<(), zerodrive_core::Error> {
    let model = GenerativeModel::paper(Case::Exit);
    let ego = VehicleState::in_lane(0.0, 20.0, 3);
    let others = [
        VehicleState::in_lane(40.0, 18.0, 3),
        VehicleState::in_lane(-30.0, 24.0, 2),
    ];
    let mut scene = Scene::new(ego, AccState::NORMAL, &others)?;
    let drivers = Drivers::new(&[DriverParams::TIMID, DriverParams::AGGRESSIVE])?;
    let mut rng = Rng::from_seed(1);
    for _ in 0..20 {
        let legal = model.legal_actions(&scene, &drivers)?;
        let action = if legal.contains(Action::Right) {
            Action::Right
        } else {
            Action::Keep
        };
        let action = if legal.contains(action) {
            action
        } else {
            Action::Left
        };
        model.step(&mut scene, &drivers, action, &mut rng)?;
    }
    scene.validate(model.params())?;

    // The deployed unit (int8 network baked in) on the stack: search from a known state,
    // observe, decide from the belief.
    let mut controller = Controller::<[Node<Scene>; 32], ParticleFilter<16>>::new();
    controller.configure(Setup::deployed(Case::Exit, 7))?;
    controller.decide_at(
        Start::State(&scene, &drivers),
        Budget::iterations(20),
        &NoClock,
    )?;
    let car = ObservedVehicle {
        id: 1,
        x: scene.ego.x + 30.0,
        y: 2.0,
        vx: 18.0,
        vy: 0.0,
    };
    controller.observe(&Observation::new(scene.ego, scene.acc, &[car])?.with_sequence(0))?;
    let d = controller.decide(Budget::iterations(20), &NoClock)?;
    if d.iterations == 20 {
        Ok(())
    } else {
        Err(zerodrive_core::Error::EmptyBudget)
    }
}

// `main` is called by the C runtime's start files; `no_mangle` is the one unsafe attribute here.
#[unsafe(no_mangle)]
pub extern "C" fn main(_argc: i32, _argv: *const *const u8) -> i32 {
    match drive() {
        Ok(()) => 0,
        Err(_) => 1,
    }
}

// The precompiled `core` of a hosted target is built with unwinding and references this
// personality routine; with panic = "abort" it is never called. Defining it is the standard
// stable-Rust way to link a no_std binary on such a target.
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}
