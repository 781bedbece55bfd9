//! # zerodrive-sim
//!
//! The `std` host side of zerodrive: it wraps [`zerodrive_core`] with what an ECU never runs —
//! episode generation, the agents that drive the ego, evaluation over fixed seeded episodes,
//! rendering, and the `zerodrive` command line.
//!
//! - [`episode`]: initial states of MODEL.md §3 and the episode runner.
//! - [`agents`]: the [`agents::Agent`] trait and the agents: rule-based (`idm`, `idm-mobil`,
//!   `exit-idm`) and the search agents (`mcts`, `mcts-nn`) around the core's `Controller`.
//! - [`belief_run`]: the particle filter along an episode, and its estimation error.
//! - [`demo`]: `zerodrive demo`, the deployed configuration against IDM/MOBIL in a minute.
//! - [`budget`]: `zerodrive budget`, decision timing through the core's `Clock`.
//! - [`footprint`]: `zerodrive footprint`, planner RAM, network flash, measured stack.
//! - [`hil`]: `record`, `ecu`, `replay` — the `.zdlog` format and bench replay, bit-exact.
//! - [`error`]: the host's one error type, [`Error`] and [`Result`].
//! - [`eval`]: evaluation over the fixed episodes, in parallel, with its summary and JSON.
//! - [`sensor`]: what the ego observes of the true state.
//! - [`render`]: SVG drawings of an episode.
//! - [`worst_case`]: recorded and constructed worst-case scenes for timing and work bounds.
//! - [`weights_io`]: weights files, int8 calibration, the manifest.
//! - `trainer` (feature `train`): the candle trainer (loss of Eq. (7), SGD with momentum).
//! - `training` (feature `train`): Algorithm 2 — self-play, replay memory, checkpoints, resume.
//! - `figures` (features `figures` + `train`): the paper's charts from a run and `results/`.
//! - [`scenario`]: the paper's two hand-built situations (double lane change, exit special).
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod agents;
pub mod belief_run;
pub mod budget;
pub mod demo;
pub mod episode;
pub mod error;
pub mod eval;
#[cfg(all(feature = "figures", feature = "train"))]
pub mod figures;
pub mod footprint;
pub mod hil;
pub mod render;
pub mod scenario;
pub mod seeds;
pub mod sensor;
#[cfg(feature = "train")]
pub mod trainer;
#[cfg(feature = "train")]
pub mod training;
pub mod weights_io;
pub mod worst_case;

pub use error::{Error, Result};
