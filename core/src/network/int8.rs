//! The quantised network: int8 weights and activations, int32 accumulators, fixed-point
//! requantisation ([`super::quantize`]); the two heads dequantise to f32 for softmax/sigmoid.
//!
//! Layout for speed, not for different numbers (the integers are exactly those of the plain
//! formula `round(M·(bias + Σ w·(x − z_in)))`, rounded half away from zero):
//! - the int8 weight values (−127…127) are stored in pairs of 16-bit values ([`Pair`]), and each
//!   layer pairs its input the same way once: on Arm a pair is one word, so the Cortex-M4 does two
//!   16-bit multiply-accumulates (`smlabb` + `smlatt`) per two loads; elsewhere it is `[i16; 2]`,
//!   a plain i16 dot product that x86-64 vectorises (`pmaddwd`);
//! - each layer's input zero point is folded into its bias once, when the layer is quantised
//!   (`bias − (z_in + 128)·Σ w`, see [`INPUT_OFFSET`]), so a layer reads its int8 input with a
//!   constant offset instead of subtracting a zero point; biases are bounded
//!   ([`super::quantize::BIAS_LIMIT`]) so that the accumulator cannot overflow and needs no
//!   saturation;
//! - the requantisation shift and its rounding half are precomputed per channel
//!   ([`requantize_shifted`]).

use super::features::{EMPTY_SLOT, Features, SLOTS};
use super::layers::{
    ACTIONS, DENSE_WIDTH, DENSE1_IN, HEAD_WIDTH, SLOT_FEATURES, SLOT_WIDTH, with_layers,
};
use super::quantize::{
    ActivationQuant, INPUT_OFFSET, MAX_LAYER_INPUTS, activation_params, fold_zero_point,
    quantize_activation, quantize_layer, requant_shift, requantize_shifted,
};
use super::weights::{Dense, NetworkWeights};
use super::{ActivationRanges, NetworkOutput};
use crate::action::ActionMask;
use crate::model::Case;
use crate::params::Params;
use crate::scene::Scene;
use crate::search::{Evaluation, Evaluator};

/// One quantised dense layer, for an input of known quantisation (its zero point is folded in).
/// `PAIRS` is `IN.div_ceil(2)`, the words of one packed row (checked at compile time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QDense<const OUT: usize, const IN: usize, const PAIRS: usize> {
    /// int8 weight values (−127…127), one row per output channel, inputs `2j` and `2j + 1` in
    /// pair `j` ([`pair`]; an odd row's last high half is 0).
    pub weight: [[Pair; PAIRS]; OUT],
    /// Biases with the input zero point folded in: `round(b/(s_in·s_w[c])) − z_in·Σ_i w[c][i]`.
    pub bias: [i32; OUT],
    /// Requantisation mantissas `m0` (0 for a head).
    pub multiplier: [i32; OUT],
    /// Total requantisation right shifts `s = 31 + r` (see [`requant_shift`]).
    pub shift: [u32; OUT],
    /// The rounding half `2^(s−1)` of each shift.
    pub half: [i64; OUT],
    /// Per-channel weight scales `s_w[c]`.
    pub weight_scale: [f32; OUT],
}

impl<const OUT: usize, const IN: usize, const PAIRS: usize> QDense<OUT, IN, PAIRS> {
    /// Quantises `d` for an input quantised as `input`, requantising into `out` (None: a head).
    pub fn from_dense(
        d: &Dense<OUT, IN>,
        input: ActivationQuant,
        out: Option<ActivationQuant>,
    ) -> Self {
        const {
            assert!(
                IN <= MAX_LAYER_INPUTS,
                "a quantised layer has at most 128 inputs"
            );
            assert!(PAIRS == IN.div_ceil(2), "PAIRS must be IN.div_ceil(2)");
        };
        let mut q = Self {
            weight: [[pair(0, 0); PAIRS]; OUT],
            bias: [0; OUT],
            multiplier: [0; OUT],
            shift: [0; OUT],
            half: [0; OUT],
            weight_scale: [0.0; OUT],
        };
        let mut w8 = [[0i8; IN]; OUT];
        let (mut b32, mut r) = ([0i32; OUT], [0i32; OUT]);
        let flat: &[f32] = d.weight.as_flattened();
        // The shapes are the const generics of `Dense` and `Self`: they always fit.
        let _fits = quantize_layer(
            flat,
            &d.bias,
            input.scale,
            out,
            w8.as_flattened_mut(),
            &mut b32,
            &mut q.multiplier,
            &mut r,
            &mut q.weight_scale,
        );
        for c in 0..OUT {
            q.weight[c] = pair_weights(&w8[c]);
            q.bias[c] = fold_zero_point(b32[c], &w8[c], input.zero_point);
            (q.shift[c], q.half[c]) = requant_shift(r[c]);
        }
        q
    }

    /// `bias + Σ w·(x − z_in)` per output channel, for a paired input: within ±2^31 by the
    /// bias bound, no saturation. All channels first, then the requantisation: kept apart,
    /// LLVM vectorises the dot products on x86-64.
    #[inline]
    fn accumulate(&self, x: &[Pair; PAIRS]) -> [i32; OUT] {
        let mut acc = self.bias;
        for (a, row) in acc.iter_mut().zip(&self.weight) {
            *a += dot(row, x);
        }
        acc
    }

    /// The accumulators of a raw int8 input ([`Self::accumulate`] after pairing it).
    #[inline]
    fn accumulate_input(&self, x: &[i8; IN]) -> [i32; OUT] {
        self.accumulate(&pair_input::<IN, PAIRS>(x))
    }

    /// Channel `c`'s accumulator to int8 with the output's zero point `z`, clamped below at
    /// `lo` (`z` for a ReLU, −128 otherwise). Non-decreasing in `acc` for a non-negative
    /// multiplier and non-increasing for a negative one (every step is: the product, the
    /// rounding shift, the clamps), which is what lets [`QuantizedNetwork::forward`] max-pool
    /// before requantising.
    #[inline]
    fn requantize(&self, c: usize, acc: i32, z: i32, lo: i32) -> i8 {
        let v = requantize_shifted(acc, self.multiplier[c], self.shift[c], self.half[c]);
        (v + z).clamp(lo, 127) as i8
    }

    /// int8 → int8 with the output's zero point; `relu` clamps at real 0 (the zero point).
    pub fn apply(&self, x: &[i8; IN], out: ActivationQuant, relu: bool) -> [i8; OUT] {
        let z = out.zero_point;
        let lo = if relu { z } else { -128 };
        let acc = self.accumulate_input(x);
        core::array::from_fn(|c| self.requantize(c, acc[c], z, lo))
    }

    /// int8 → f32 (a head): `acc·s_in·s_w[c]`.
    pub fn apply_dequantised(&self, x: &[i8; IN], input: ActivationQuant) -> [f32; OUT] {
        let x = pair_input::<IN, PAIRS>(x);
        let acc = self.accumulate(&x);
        core::array::from_fn(|c| acc[c] as f32 * input.scale * self.weight_scale[c])
    }
}

/// Two int8 values as one operand of the dot product: on Arm a word whose signed 16-bit halves
/// are the two values (low = first), read with one load by the dual 16-bit multiply-accumulates.
#[cfg(target_arch = "arm")]
pub type Pair = u32;
/// Two int8 values as one operand of the dot product: elsewhere two `i16`s, so that a row is a
/// plain `i16` vector that x86-64 multiplies many lanes at a time.
#[cfg(not(target_arch = "arm"))]
pub type Pair = [i16; 2];

/// The [`Pair`] of `lo` (the even input) and `hi` (the odd one).
pub const fn pair(lo: i16, hi: i16) -> Pair {
    #[cfg(target_arch = "arm")]
    {
        (lo as u16 as u32) | ((hi as u16 as u32) << 16)
    }
    #[cfg(not(target_arch = "arm"))]
    {
        [lo, hi]
    }
}

/// `Σ w·x` over paired vectors (at most 127·128·2·PAIRS in magnitude: exact in i32).
#[inline]
fn dot<const PAIRS: usize>(w: &[Pair; PAIRS], x: &[Pair; PAIRS]) -> i32 {
    let mut s = 0i32;
    #[cfg(target_arch = "arm")]
    for (&w, &x) in w.iter().zip(x) {
        // Low halves times low halves plus high times high: `smlabb` + `smlatt`.
        s += (w as i16 as i32) * (x as i16 as i32);
        s += ((w as i32) >> 16) * ((x as i32) >> 16);
    }
    #[cfg(not(target_arch = "arm"))]
    for (&w, &x) in w.as_flattened().iter().zip(x.as_flattened()) {
        s += w as i32 * x as i32;
    }
    s
}

/// A weight row in pairs ([`pair`]), an odd tail paired with 0.
fn pair_weights<const IN: usize, const PAIRS: usize>(row: &[i8; IN]) -> [Pair; PAIRS] {
    let mut p = [pair(0, 0); PAIRS];
    for (p, two) in p.iter_mut().zip(row.chunks(2)) {
        *p = pair(two[0] as i16, two.get(1).map_or(0, |&w| w as i16));
    }
    p
}

/// A layer input in pairs, each value offset by [`INPUT_OFFSET`] (its weight is 0 in an odd
/// tail, whose value does not matter).
#[inline]
fn pair_input<const IN: usize, const PAIRS: usize>(x: &[i8; IN]) -> [Pair; PAIRS] {
    let at = |v: i8| (v as i32 + INPUT_OFFSET) as i16;
    let mut p = [pair(0, 0); PAIRS];
    for (p, two) in p.iter_mut().zip(x.chunks(2)) {
        *p = pair(at(two[0]), two.get(1).map_or(0, |&v| at(v)));
    }
    p
}

macro_rules! quantized_network {
    ($($name:ident: $out:tt x $in:tt, $a_in:literal -> $a_out:expr, $doc:literal;)*) => {
        /// The whole quantised network, one field per row of the layer table.
        #[derive(Clone, Debug, PartialEq)]
        pub struct QuantizedNetwork {
            $(#[doc = $doc] pub $name: QDense<$out, $in, { ($in as usize).div_ceil(2) }>,)*
            /// Activation parameters, in [`ActivationRanges::NAMES`] order.
            pub activations: [ActivationQuant; 7],
        }

        impl QuantizedNetwork {
            /// Quantises f32 weights with calibrated activation ranges; each layer reads and
            /// writes the points the table wires it to.
            pub fn from_f32(w: &NetworkWeights, ranges: &ActivationRanges) -> Self {
                let a: [ActivationQuant; 7] = core::array::from_fn(|k| {
                    activation_params(ranges.ranges[k][0], ranges.ranges[k][1])
                });
                let output = |point: Option<usize>| point.map(|k| a[k]);
                Self {
                    $($name: QDense::from_dense(&w.$name, a[$a_in], output($a_out)),)*
                    activations: a,
                }
            }
        }
    };
}
with_layers!(quantized_network);

impl QuantizedNetwork {
    /// The int8 forward pass.
    pub fn forward(&self, f: &Features) -> NetworkOutput {
        let a = &self.activations;
        let filled = f.filled.min(SLOTS);
        let padding = (filled < SLOTS).then_some(&EMPTY_SLOT);
        let slots = f.slots[..filled].iter().chain(padding);
        let slot_input = |slot: &[f32; SLOT_FEATURES]| {
            self.slot1
                .apply(&slot.map(|v| quantize_activation(v, a[0])), a[1], true)
        };
        let mut x = [i8::MIN; DENSE1_IN];
        let pooled = &mut x[..SLOT_WIDTH];
        if self.slot2.multiplier.iter().all(|&m| m >= 0) {
            // Max-pooling over the slots commutes with slot2's requantisation, which is
            // non-decreasing in the accumulator for a non-negative multiplier
            // (QDense::requantize): the pooled int8 of a channel is its requantised largest
            // accumulator — 32 requantisations instead of 32 per slot, with the same bits.
            // Quantisation never makes a negative multiplier; a hand-made network with one
            // takes the plain path below.
            let mut most = [i32::MIN; SLOT_WIDTH];
            for slot in slots {
                let acc = self.slot2.accumulate_input(&slot_input(slot));
                for (m, &v) in most.iter_mut().zip(&acc) {
                    *m = (*m).max(v);
                }
            }
            let z2 = a[2].zero_point;
            for (c, q) in pooled.iter_mut().enumerate() {
                *q = self.slot2.requantize(c, most[c], z2, z2);
            }
        } else {
            for slot in slots {
                let h2 = self.slot2.apply(&slot_input(slot), a[2], true);
                for (p, h) in pooled.iter_mut().zip(h2) {
                    *p = (*p).max(h);
                }
            }
        }
        for (q, &e) in x[SLOT_WIDTH..].iter_mut().zip(&f.ego) {
            *q = quantize_activation(e, a[2]);
        }
        let d1 = self.dense1.apply(&x, a[3], true);
        let d2 = self.dense2.apply(&d1, a[4], true);
        let p1 = self.policy1.apply(&d2, a[5], true);
        let v1 = self.value1.apply(&d2, a[6], true);
        NetworkOutput {
            logits: self.policy2.apply_dequantised(&p1, a[5]),
            value_logit: self.value2.apply_dequantised(&v1, a[6])[0],
        }
    }
}

/// The int8 network as the search's evaluator (the deployed path).
#[derive(Clone, Copy, Debug)]
pub struct NetworkI8<'a> {
    /// The quantised network.
    pub network: &'a QuantizedNetwork,
    /// Model parameters (for ξ and `Q_max`).
    pub params: &'a Params,
    /// The case (for ξ6).
    pub case: Case,
}

impl Evaluator<Scene> for NetworkI8<'_> {
    fn evaluate(&mut self, state: &Scene, _legal: ActionMask) -> Evaluation {
        let f = Features::of(state, self.params, self.case);
        self.network.forward(&f).evaluation(self.params.q_max())
    }
}
