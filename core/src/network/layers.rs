//! The network's layer table — the one description of its layers (MODEL.md §5).
//!
//! Everything that has to know the layers is derived from the table in this file's `with_layers!`
//! macro: the f32 weights
//! ([`NetworkWeights`](super::NetworkWeights): its fields, zero and Glorot initialisation, and
//! [`layers`](super::NetworkWeights::layers) / [`layers_mut`](super::NetworkWeights::layers_mut),
//! the visitor the host's weight I/O and trainer use), the int8 network
//! ([`QuantizedNetwork`](super::int8::QuantizedNetwork) and its quantisation), the weights file's
//! layout (`core/weights_format.rs`, which `core/build.rs` and the host share) and the baked
//! constants that `core/build.rs` writes. The forward passes (f32 and int8 in the core, candle's in
//! the trainer) spell out only the wiring — per-slot layers, max-pool, shared layers, two heads —
//! and name each layer by its field.
//!
//! This file depends on nothing (not even the rest of the core), so that `core/build.rs` can
//! include it with `#[path]`.
//!
//! To add a layer: add its row to the table in `with_layers!` (and its calibration point to
//! [`CALIBRATION_POINTS`] if its output is requantised), then use it in the three forward passes;
//! the weights files then need the new tensors (`zerodrive init-weights`, or a retrain).

/// Features per vehicle slot (the input of `slot1`).
pub const SLOT_FEATURES: usize = 4;
/// Ego features (concatenated to the pooled slots at `dense1`).
pub const EGO_FEATURES: usize = 7;
/// Width of the per-slot layers and of the pooled vector: the authors' 32 filters
/// (`Multilane.jl`, `src/neural_net.py`, `N_conv_filters`); `width` below is the build-time knob.
pub const SLOT_WIDTH: usize = width(option_env!("ZERODRIVE_SLOT_WIDTH"), 32);
/// Width of the shared dense layers (the authors' 64).
pub const DENSE_WIDTH: usize = width(option_env!("ZERODRIVE_DENSE_WIDTH"), 64);
/// Width of the head hidden layers (the authors' 32).
pub const HEAD_WIDTH: usize = width(option_env!("ZERODRIVE_HEAD_WIDTH"), 32);

/// A layer width: `default` (the authors' architecture, which every shipped network has), or
/// the decimal value of a build-time variable (`ZERODRIVE_SLOT_WIDTH`, `ZERODRIVE_DENSE_WIDTH`,
/// `ZERODRIVE_HEAD_WIDTH`).
///
/// An experiment's knob, not a deployment option: a build with other widths cannot read the
/// shipped weights files, so it needs `ZERODRIVE_WEIGHTS_DIR` pointing at weights of its own
/// widths (or `ZERODRIVE_BOOTSTRAP_WEIGHTS=1` to train its first ones). It exists to measure what
/// a narrower network costs and how well it learns (BENCHMARKS.md, "A narrower network"). A
/// value that is not a multiple of 8 from 8 to 256 fails the build (this runs in constants only,
/// at compile time).
pub(crate) const fn width(var: Option<&str>, default: usize) -> usize {
    let Some(text) = var else {
        return default;
    };
    let bytes = text.as_bytes();
    let mut value = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        let digit = bytes[i];
        assert!(
            digit.is_ascii_digit(),
            "a layer width must be a decimal number"
        );
        value = value * 10 + (digit - b'0') as usize;
        assert!(value <= 256, "a layer width must be at most 256");
        i += 1;
    }
    assert!(
        value >= 8 && value.is_multiple_of(8),
        "a layer width must be a multiple of 8, at least 8"
    );
    value
}
/// Input width of `dense1`: pooled slots then ego features.
pub const DENSE1_IN: usize = SLOT_WIDTH + EGO_FEATURES;
/// Policy outputs: one logit per action.
pub const ACTIONS: usize = 5;

/// The layer table. Invokes `$callback!` with one row per layer, in forward order:
///
/// `name: OUT x IN, input point -> output point (or head), "role";`
///
/// where a point indexes [`CALIBRATION_POINTS`] (the int8 activation quantisation the layer
/// reads and, unless it is a head that is dequantised, writes).
macro_rules! with_layers {
    ($callback:ident) => {
        $callback! {
            slot1: SLOT_WIDTH x SLOT_FEATURES, 0 -> Some(1),
                "Per-slot layer 1, ReLU (the paper's first 1-D convolution).";
            // slot2 writes straight into dense1's input tensor (pooled slots + ego features).
            slot2: SLOT_WIDTH x SLOT_WIDTH, 1 -> Some(2),
                "Per-slot layer 2, ReLU; then max-pool over the slots.";
            dense1: DENSE_WIDTH x DENSE1_IN, 2 -> Some(3),
                "Shared dense layer 1, on [pooled slots, ego features], ReLU.";
            dense2: DENSE_WIDTH x DENSE_WIDTH, 3 -> Some(4),
                "Shared dense layer 2, ReLU.";
            policy1: HEAD_WIDTH x DENSE_WIDTH, 4 -> Some(5),
                "Policy head hidden layer, ReLU.";
            policy2: ACTIONS x HEAD_WIDTH, 5 -> None,
                "Policy logits (softmax).";
            value1: HEAD_WIDTH x DENSE_WIDTH, 4 -> Some(6),
                "Value head hidden layer, ReLU.";
            value2: 1 x HEAD_WIDTH, 6 -> None,
                "Value logit (sigmoid, × 1/(1−γ)).";
        }
    };
}

#[allow(unused_imports)] // build.rs includes this file and does not use the macro
pub(crate) use with_layers;

/// One row of the layer table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layer {
    /// The field name, and the tensor name prefix in a weights file (`<name>.weight` of shape
    /// `[out, in]`, row-major, and `<name>.bias` of shape `[out]`).
    pub name: &'static str,
    /// Outputs.
    pub out: usize,
    /// Inputs.
    pub inputs: usize,
    /// The calibration point of its input.
    pub input_point: usize,
    /// The calibration point of its output; `None` for a head (dequantised).
    pub output_point: Option<usize>,
    /// What it is.
    pub role: &'static str,
}

macro_rules! layer_rows {
    ($($name:ident: $out:tt x $in:tt, $a_in:literal -> $a_out:expr, $doc:literal;)*) => {
        /// The table's rows, in forward order.
        pub const LAYERS: [Layer; LAYER_COUNT] = [$(Layer {
            name: stringify!($name),
            out: $out,
            inputs: $in,
            input_point: $a_in,
            output_point: $a_out,
            role: $doc,
        }),*];
    };
}
with_layers!(layer_rows);

/// Layers in the table.
pub const LAYER_COUNT: usize = 8;

/// The int8 quantisation points, in order: slot input, slot1 output, pooled slots together with
/// the ego features (dense1's input is one tensor), dense1, dense2, policy1 and value1 outputs.
/// In a weights file, `calib.<point>` holds a point's `[min, max]`.
pub const CALIBRATION_POINTS: [&str; 7] = [
    "slot_input",
    "slot1",
    "dense1_input",
    "dense1",
    "dense2",
    "policy1",
    "value1",
];

// The table's wiring is consistent: each layer reads a point that exists, and each point but the
// input is written by exactly one layer.
const _: () = {
    let mut k = 0;
    while k < LAYER_COUNT {
        assert!(LAYERS[k].input_point < CALIBRATION_POINTS.len());
        k += 1;
    }
    let mut point = 1;
    while point < CALIBRATION_POINTS.len() {
        let mut writers = 0;
        let mut k = 0;
        while k < LAYER_COUNT {
            if let Some(p) = LAYERS[k].output_point
                && p == point
            {
                writers += 1;
            }
            k += 1;
        }
        assert!(writers == 1);
        point += 1;
    }
};

#[cfg(test)]
mod tests {
    use super::width;

    #[test]
    fn widths_default_to_the_authors_and_parse_the_knob() {
        assert_eq!(width(None, 32), 32);
        assert_eq!(width(Some("16"), 32), 16);
        assert_eq!(width(Some("128"), 64), 128);
    }

    #[test]
    #[should_panic(expected = "multiple of 8")]
    fn a_width_that_the_int8_blocks_cannot_hold_is_refused() {
        width(Some("12"), 32);
    }

    #[test]
    #[should_panic(expected = "decimal")]
    fn a_width_that_is_not_a_number_is_refused() {
        width(Some("sixteen"), 32);
    }
}
