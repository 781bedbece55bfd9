//! The weights baked in at build time (`core/build.rs` from `weights/*.safetensors` for the
//! `paper-text` preset and `weights/authors/*.safetensors` for `authors`): `CONTINUOUS_F32`,
//! `EXIT_F32`, `AUTHORS_CONTINUOUS_F32`, `AUTHORS_EXIT_F32` ([`NetworkWeights`]), their
//! calibration ranges, and the `_I8` networks ([`QuantizedNetwork`]) — quantised by the build
//! with the core's own arithmetic, so they equal [`QuantizedNetwork::from_f32`] of the f32
//! weights bit for bit. Each preset's networks were trained on that preset's model: a
//! [`crate::Controller`] on a preset decides with that preset's network.
//!
//! Which weights these are (trained or the deterministic `untrained` initialisation) is
//! recorded in `weights/manifest.json`.
#![allow(missing_docs, clippy::all)]

use super::ActivationRanges;
use super::int8::{QDense, QuantizedNetwork, pair};
use super::quantize::ActivationQuant;
use super::weights::{Dense, NetworkWeights};
use crate::model::Case;
use crate::params::Preset;

include!(concat!(env!("OUT_DIR"), "/weights.rs"));

/// The baked f32 weights of `case`, trained on `preset`.
pub fn f32_weights(preset: Preset, case: Case) -> &'static NetworkWeights {
    match (preset, case) {
        (Preset::PaperText, Case::Continuous) => &CONTINUOUS_F32,
        (Preset::PaperText, Case::Exit) => &EXIT_F32,
        (Preset::Authors, Case::Continuous) => &AUTHORS_CONTINUOUS_F32,
        (Preset::Authors, Case::Exit) => &AUTHORS_EXIT_F32,
    }
}

/// The baked int8 network of `case`, trained on `preset`.
pub fn i8_network(preset: Preset, case: Case) -> &'static QuantizedNetwork {
    match (preset, case) {
        (Preset::PaperText, Case::Continuous) => &CONTINUOUS_I8,
        (Preset::PaperText, Case::Exit) => &EXIT_I8,
        (Preset::Authors, Case::Continuous) => &AUTHORS_CONTINUOUS_I8,
        (Preset::Authors, Case::Exit) => &AUTHORS_EXIT_I8,
    }
}

/// The baked calibration ranges of `case`'s network trained on `preset`.
pub fn calibration(preset: Preset, case: Case) -> &'static ActivationRanges {
    match (preset, case) {
        (Preset::PaperText, Case::Continuous) => &CONTINUOUS_CALIBRATION,
        (Preset::PaperText, Case::Exit) => &EXIT_CALIBRATION,
        (Preset::Authors, Case::Continuous) => &AUTHORS_CONTINUOUS_CALIBRATION,
        (Preset::Authors, Case::Exit) => &AUTHORS_EXIT_CALIBRATION,
    }
}
