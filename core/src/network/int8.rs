//! The quantised network: int8 weights and activations, int32 accumulators, fixed-point
//! requantisation ([`super::quantize`]); the two heads dequantise to f32 for softmax/sigmoid.
//!
//! Layout for speed, not for different numbers: the int8 weight values (−127…127) are stored
//! widened to `i16`, and each layer's input has its zero point subtracted once into an `i16`
//! vector (−255…255), so the inner loop is a plain i16×i16 → i32 dot product. LLVM turns that
//! into the Cortex-M4's dual 16-bit multiply-accumulate (`smlad`, two MACs per instruction) and
//! into `pmaddwd` on x86-64; the integers summed are exactly the former `w·(x − z)`.

use super::features::{EMPTY_SLOT, Features, SLOTS};
use super::quantize::{
    ActivationQuant, activation_params, quantize_activation, quantize_layer, requantize,
};
use super::weights::{DENSE1_IN, Dense, NetworkWeights, SLOT_WIDTH};
use super::{ActivationRanges, NetworkOutput};
use crate::action::{Action, ActionMask};
use crate::model::Case;
use crate::params::Params;
use crate::scene::Scene;
use crate::search::{Evaluation, Evaluator};

/// One quantised dense layer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QDense<const OUT: usize, const IN: usize> {
    /// int8 weight values (−127…127), one row per output channel, stored as `i16` (see the
    /// module docs).
    pub weight: [[i16; IN]; OUT],
    /// int32 biases (scale `s_in·s_w[c]`).
    pub bias: [i32; OUT],
    /// Requantisation mantissas `m0` (0 for a head).
    pub multiplier: [i32; OUT],
    /// Requantisation right shifts `r`.
    pub shift: [i32; OUT],
    /// Per-channel weight scales `s_w[c]`.
    pub weight_scale: [f32; OUT],
}

impl<const OUT: usize, const IN: usize> QDense<OUT, IN> {
    /// Quantises `d` for an input of scale `s_in`, requantising into `out` (None: a head).
    pub fn from_dense(d: &Dense<OUT, IN>, s_in: f32, out: Option<ActivationQuant>) -> Self {
        let mut q = Self {
            weight: [[0; IN]; OUT],
            bias: [0; OUT],
            multiplier: [0; OUT],
            shift: [0; OUT],
            weight_scale: [0.0; OUT],
        };
        let mut w8 = [[0i8; IN]; OUT];
        let flat: &[f32] = d.weight.as_flattened();
        // The shapes are the const generics of `Dense` and `Self`: they always fit.
        let _fits = quantize_layer(
            flat,
            &d.bias,
            s_in,
            out,
            w8.as_flattened_mut(),
            &mut q.bias,
            &mut q.multiplier,
            &mut q.shift,
            &mut q.weight_scale,
        );
        for (row, row8) in q.weight.iter_mut().zip(&w8) {
            *row = row8.map(i16::from);
        }
        q
    }

    /// `bias + Σ w·(x − z_in)` per output channel (saturating at the end, as before).
    fn accumulate(&self, x: &[i8; IN], z_in: i32) -> [i32; OUT] {
        // x − z with x, z in [−128, 127]: within ±255, exact in i16.
        let xz: [i16; IN] = core::array::from_fn(|i| (x[i] as i32 - z_in) as i16);
        let mut acc = self.bias;
        for (a, row) in acc.iter_mut().zip(&self.weight) {
            *a = a.saturating_add(dot(row, &xz));
        }
        acc
    }

    /// int8 → int8 with the output's zero point; `relu` clamps at real 0 (the zero point).
    pub fn apply(&self, x: &[i8; IN], z_in: i32, out: ActivationQuant, relu: bool) -> [i8; OUT] {
        let acc = self.accumulate(x, z_in);
        let lo = if relu { out.zero_point } else { -128 };
        core::array::from_fn(|c| {
            let v = requantize(acc[c], self.multiplier[c], self.shift[c]) + out.zero_point;
            v.clamp(lo, 127) as i8
        })
    }

    /// int8 → f32 (a head): `acc·s_in·s_w[c]`.
    pub fn apply_dequantised(&self, x: &[i8; IN], input: ActivationQuant) -> [f32; OUT] {
        let acc = self.accumulate(x, input.zero_point);
        core::array::from_fn(|c| acc[c] as f32 * input.scale * self.weight_scale[c])
    }
}

/// `Σ w·x` over i16 vectors, in i32 (at most 127·255·IN in magnitude: no overflow for IN < 66 000).
#[inline]
fn dot<const IN: usize>(w: &[i16; IN], x: &[i16; IN]) -> i32 {
    let mut s = 0i32;
    for (&wi, &xi) in w.iter().zip(x) {
        s += wi as i32 * xi as i32;
    }
    s
}

/// The whole quantised network.
#[derive(Clone, Debug, PartialEq)]
pub struct QuantizedNetwork {
    /// Per-slot layer 1.
    pub slot1: QDense<SLOT_WIDTH, 4>,
    /// Per-slot layer 2.
    pub slot2: QDense<SLOT_WIDTH, SLOT_WIDTH>,
    /// Shared dense layer 1.
    pub dense1: QDense<64, DENSE1_IN>,
    /// Shared dense layer 2.
    pub dense2: QDense<64, 64>,
    /// Policy hidden layer.
    pub policy1: QDense<32, 64>,
    /// Policy logits (dequantised).
    pub policy2: QDense<{ Action::COUNT }, 32>,
    /// Value hidden layer.
    pub value1: QDense<32, 64>,
    /// Value logit (dequantised).
    pub value2: QDense<1, 32>,
    /// Activation parameters, in [`ActivationRanges::NAMES`] order.
    pub activations: [ActivationQuant; 7],
}

impl QuantizedNetwork {
    /// Quantises f32 weights with calibrated activation ranges.
    pub fn from_f32(w: &NetworkWeights, ranges: &ActivationRanges) -> Self {
        let a: [ActivationQuant; 7] =
            core::array::from_fn(|k| activation_params(ranges.ranges[k][0], ranges.ranges[k][1]));
        Self {
            slot1: QDense::from_dense(&w.slot1, a[0].scale, Some(a[1])),
            // slot2 writes straight into dense1's input tensor (pooled slots + ego features).
            slot2: QDense::from_dense(&w.slot2, a[1].scale, Some(a[2])),
            dense1: QDense::from_dense(&w.dense1, a[2].scale, Some(a[3])),
            dense2: QDense::from_dense(&w.dense2, a[3].scale, Some(a[4])),
            policy1: QDense::from_dense(&w.policy1, a[4].scale, Some(a[5])),
            policy2: QDense::from_dense(&w.policy2, a[5].scale, None),
            value1: QDense::from_dense(&w.value1, a[4].scale, Some(a[6])),
            value2: QDense::from_dense(&w.value2, a[6].scale, None),
            activations: a,
        }
    }

    /// The int8 forward pass.
    pub fn forward(&self, f: &Features) -> NetworkOutput {
        let a = &self.activations;
        let mut pooled = [i8::MIN; SLOT_WIDTH];
        let filled = f.filled.min(SLOTS);
        let padding = (filled < SLOTS).then_some(&EMPTY_SLOT);
        for slot in f.slots[..filled].iter().chain(padding) {
            let x = slot.map(|v| quantize_activation(v, a[0]));
            let h1 = self.slot1.apply(&x, a[0].zero_point, a[1], true);
            let h2 = self.slot2.apply(&h1, a[1].zero_point, a[2], true);
            for (p, h) in pooled.iter_mut().zip(h2) {
                *p = (*p).max(h);
            }
        }
        let mut x = [0i8; DENSE1_IN];
        x[..SLOT_WIDTH].copy_from_slice(&pooled);
        for (q, &e) in x[SLOT_WIDTH..].iter_mut().zip(&f.ego) {
            *q = quantize_activation(e, a[2]);
        }
        let d1 = self.dense1.apply(&x, a[2].zero_point, a[3], true);
        let d2 = self.dense2.apply(&d1, a[3].zero_point, a[4], true);
        let p1 = self.policy1.apply(&d2, a[4].zero_point, a[5], true);
        let v1 = self.value1.apply(&d2, a[4].zero_point, a[6], true);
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
