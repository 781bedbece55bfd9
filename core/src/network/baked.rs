//! The weights baked in at build time (`core/build.rs` from `weights/*.safetensors`):
//! `CONTINUOUS_F32`, `EXIT_F32` ([`NetworkWeights`]), their calibration ranges, and
//! `CONTINUOUS_I8`, `EXIT_I8` ([`QuantizedNetwork`]) — quantised by the build with the core's
//! own arithmetic, so they equal [`QuantizedNetwork::from_f32`] of the f32 weights bit for bit.
//!
//! Which weights these are (trained or the deterministic `untrained` initialisation) is
//! recorded in `weights/manifest.json`.
#![allow(missing_docs, clippy::all)]

use super::ActivationRanges;
use super::int8::{QDense, QuantizedNetwork, pair};
use super::quantize::ActivationQuant;
use super::weights::{Dense, NetworkWeights};
use crate::model::Case;

include!(concat!(env!("OUT_DIR"), "/weights.rs"));

/// The baked f32 weights of `case`.
pub fn f32_weights(case: Case) -> &'static NetworkWeights {
    match case {
        Case::Continuous => &CONTINUOUS_F32,
        Case::Exit => &EXIT_F32,
    }
}

/// The baked int8 network of `case`.
pub fn i8_network(case: Case) -> &'static QuantizedNetwork {
    match case {
        Case::Continuous => &CONTINUOUS_I8,
        Case::Exit => &EXIT_I8,
    }
}

/// The baked calibration ranges of `case`.
pub fn calibration(case: Case) -> &'static ActivationRanges {
    match case {
        Case::Continuous => &CONTINUOUS_CALIBRATION,
        Case::Exit => &EXIT_CALIBRATION,
    }
}
