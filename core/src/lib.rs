//! # zerodrive-core
//!
//! The `no_std`, allocation-free core of zerodrive, a Rust implementation of the MCTS/NN tactical
//! decision-making agent of Hoel et al., *Combining Planning and Deep Reinforcement Learning in
//! Tactical Decision Making for Autonomous Driving* (IEEE T-IV).
//!
//! Data flows one way: observation → belief → search (which calls the generative model and the
//! network) → decision. This crate holds the parts an ECU links; the host crate `zerodrive-sim`
//! wraps it and the core never knows the host exists.
//!
//! Modules, in the order the data flows through them:
//! - [`params`]: every constant of the paper's tables, in one place ([`Params`], [`DriverParams`]).
//! - [`scene`]: the physical state of the road (ego + up to [`N_MAX`] cars) and lane queries.
//! - [`idm`] and [`mobil`]: the longitudinal and lane-change driver models (paper Eqs. (8), (9), (11)).
//! - [`copula`]: the Gaussian-copula sampler of random drivers.
//! - [`observation`] and [`belief`]: what the sensors report, and the particle filter over drivers.
//! - [`action`]: the ego's five actions, the ACC logic and the safety pruning.
//! - [`policy`]: the rule-based ego policies (IDM, IDM/MOBIL, exit IDM) of the baselines.
//! - [`model`]: the generative model `G(s, a) -> (s', r)` with its noise, reward and terminal test.
//! - [`network`]: the policy/value network: features, f32 and int8 forward passes.
//! - [`controller`]: the deployed unit ([`Controller`]) that owns model, planner, belief and
//!   network — what the C ABI, the firmware, the ECU process and the host agents all wrap.
//! - [`rng`]: the seeded random-number generator every random choice flows from.
//! - [`error`]: the typed errors that bad input gets instead of a panic.
//!
//! Everything is `f32`, fixed capacity, and reproducible bit for bit from a seed.
//!
//! # A control loop
//!
//! The deployed unit is the [`Controller`]; [`PaperController`] is the paper's preset (n = 2000,
//! M = 500, N_max = 20, 930 KB, all of it `.bss`). On a Cortex-M target it sits in a `static mut`
//! at the top of the `#[entry]` function (cortex-m-rt hands it out as a `&'static mut`, no
//! `unsafe`); here, on the host, it is a local. Every 0.75 s step: observe, then decide under an
//! iteration budget and a deadline on the caller's clock.
//!
//! ```
//! use zerodrive_core::observation::{Observation, ObservedVehicle};
//! use zerodrive_core::search::{Budget, Clock};
//! use zerodrive_core::{AccState, Case, PaperController, Setup, VehicleState};
//!
//! struct Cycles(core::cell::Cell<u64>); // on a target: SysTick or DWT CYCCNT
//! impl Clock for Cycles {
//!     fn now(&self) -> u64 { self.0.set(self.0.get() + 1000); self.0.get() }
//! }
//!
//! let mut controller = PaperController::new(); // target: `static mut C: PaperController = …`
//! controller.configure(Setup::deployed(Case::Exit, 42))?;
//! let clock = Cycles(core::cell::Cell::new(0));
//! for step in 0..3 {
//!     let ego = VehicleState::in_lane(18.0 * step as f32, 20.0, 3); // from the vehicle bus
//!     let car = ObservedVehicle { id: 7, x: ego.x + 35.0, y: 3.0, vx: 17.0, vy: 0.0 };
//!     controller.observe(&Observation::new(ego, AccState::NORMAL, &[car])?)?;
//!     let deadline = clock.now() + 200_000; // what is left of the step, in clock units
//!     let decision = controller.decide(Budget::iterations_until(2000, deadline), &clock)?;
//!     assert!(decision.iterations >= 1); // actuate `decision.action`
//! }
//! # Ok::<(), zerodrive_core::Error>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod action;
pub mod belief;
pub mod controller;
pub mod copula;
pub mod error;
pub mod idm;
pub mod max_safe;
mod minmax;
pub mod mobil;
pub mod model;
pub mod network;
pub mod observation;
pub mod params;
pub mod policy;
pub mod rng;
pub mod scene;
pub mod search;
pub mod soft_cos;

pub use action::{Action, ActionMask};
pub use controller::{Controller, EvaluatorKind, PaperController, Setup, Start};
pub use copula::DriverSampler;
pub use error::{Error, Quantity};
pub use model::{Case, GenerativeModel, Transition};
pub use params::{DriverParams, Params, Preset, TrafficUpdate};
pub use rng::Rng;
pub use scene::{AccState, Drivers, LANES, N_MAX, Scene, VehicleState};
