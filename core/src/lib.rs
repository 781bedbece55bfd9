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
//! - [`rng`]: the seeded random-number generator every random choice flows from.
//! - [`error`]: the typed errors that bad input gets instead of a panic.
//!
//! Everything is `f32`, fixed capacity, and reproducible bit for bit from a seed.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod action;
pub mod belief;
pub mod copula;
pub mod error;
pub mod idm;
pub mod mobil;
pub mod model;
pub mod network;
pub mod observation;
pub mod params;
pub mod policy;
pub mod rng;
pub mod scene;
pub mod search;

pub use action::{Action, ActionMask};
pub use copula::DriverSampler;
pub use error::{Error, Quantity};
pub use model::{Case, GenerativeModel, Transition};
pub use params::{DriverParams, Params};
pub use rng::Rng;
pub use scene::{AccState, Drivers, LANES, N_MAX, Scene, VehicleState};
