//! The policy/value network `f_θ(s) = (p(s, θ), V(s, θ))`, Eq. (3): features, weights, and the
//! hand-written f32 and int8 forward passes. The core only runs it; training lives on the host.
//!
//! Architecture (MODEL.md §5, from the authors' code): each of the 20 vehicle slots goes through the
//! same two layers 4→32→32 (ReLU) — the paper's 1-D convolutions — and a max-pool over slots
//! makes the result independent of slot order; the pooled 32 values and the 7 ego features go
//! through two dense layers of 64 (ReLU) into a policy head (32, ReLU, 5, softmax) and a value
//! head (32, ReLU, 1, sigmoid × 1/(1−γ)). All empty slots hold the same padding, so its slot
//! embedding is computed once, not once per empty slot.
//!
//! - [`features`]: the input ξ.
//! - [`layers`]: the layer table, the one description of the layers everything else derives from.
//! - [`weights`]: the f32 weights as plain arrays (from RAM during training, or baked in).
//! - [`quantize`]: the int8 arithmetic, shared with `build.rs`.
//! - [`int8`]: the quantised network and its forward pass.
//! - [`slot_cache`]: the memo of the slot layers the deployed int8 pass looks slots up in.
//! - [`baked`]: the weights turned into constants by `core/build.rs`.

pub mod baked;
pub mod features;
pub mod int8;
pub mod layers;
pub mod quantize;
pub mod slot_cache;
pub mod weights;

use crate::action::{Action, ActionMask};
use crate::model::Case;
use crate::params::Params;
use crate::scene::Scene;
use crate::search::{Evaluation, Evaluator};

pub use features::Features;
pub use weights::NetworkWeights;

use features::{EMPTY_SLOT, SLOTS};
use weights::{DENSE1_IN, SLOT_WIDTH};

/// The raw outputs of a forward pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetworkOutput {
    /// Policy logits, by action index.
    pub logits: [f32; Action::COUNT],
    /// Value logit (before the sigmoid).
    pub value_logit: f32,
}

impl NetworkOutput {
    /// Prior `softmax(logits)` and value `sigmoid(value_logit)·q_max`.
    pub fn evaluation(&self, q_max: f32) -> Evaluation {
        let max = self
            .logits
            .iter()
            .copied()
            .fold(f32::NEG_INFINITY, f32::max);
        let mut prior = self.logits.map(|l| libm::expf(l - max));
        let sum: f32 = prior.iter().sum();
        prior.iter_mut().for_each(|p| *p /= sum);
        let value = q_max / (1.0 + libm::expf(-self.value_logit));
        Evaluation { prior, value }
    }
}

/// Per-layer activation ranges seen in forward passes: the int8 calibration data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActivationRanges {
    /// `[min, max]` per quantisation point, in [`ActivationRanges::NAMES`] order.
    pub ranges: [[f32; 2]; 7],
}

impl ActivationRanges {
    /// The quantisation points ([`layers::CALIBRATION_POINTS`]).
    pub const NAMES: [&'static str; 7] = layers::CALIBRATION_POINTS;

    /// Nothing seen yet.
    pub const EMPTY: Self = Self {
        ranges: [[f32::INFINITY, f32::NEG_INFINITY]; 7],
    };

    fn see(&mut self, point: usize, xs: &[f32]) {
        if let Some(r) = self.ranges.get_mut(point) {
            for &x in xs {
                r[0] = r[0].min(x);
                r[1] = r[1].max(x);
            }
        }
    }
}

impl NetworkWeights {
    /// The forward pass.
    pub fn forward(&self, f: &Features) -> NetworkOutput {
        self.forward_recording(f, None)
    }

    /// The forward pass, widening `ranges` by every activation it computes.
    pub fn forward_recording(
        &self,
        f: &Features,
        mut ranges: Option<&mut ActivationRanges>,
    ) -> NetworkOutput {
        let mut see = |point: usize, xs: &[f32]| {
            if let Some(r) = ranges.as_deref_mut() {
                r.see(point, xs);
            }
        };
        let mut pooled = [f32::NEG_INFINITY; SLOT_WIDTH];
        let filled = f.filled.min(SLOTS);
        let padding = (filled < SLOTS).then_some(&EMPTY_SLOT);
        for slot in f.slots[..filled].iter().chain(padding) {
            see(0, slot);
            let h1 = self.slot1.apply(slot, true);
            see(1, &h1);
            let h2 = self.slot2.apply(&h1, true);
            for (p, h) in pooled.iter_mut().zip(h2) {
                *p = p.max(h);
            }
        }
        let mut x = [0.0f32; DENSE1_IN];
        x[..SLOT_WIDTH].copy_from_slice(&pooled);
        x[SLOT_WIDTH..].copy_from_slice(&f.ego);
        see(2, &x);
        let d1 = self.dense1.apply(&x, true);
        see(3, &d1);
        let d2 = self.dense2.apply(&d1, true);
        see(4, &d2);
        let p1 = self.policy1.apply(&d2, true);
        see(5, &p1);
        let v1 = self.value1.apply(&d2, true);
        see(6, &v1);
        NetworkOutput {
            logits: self.policy2.apply(&p1, false),
            value_logit: self.value2.apply(&v1, false)[0],
        }
    }

    /// Multiply-accumulates of one forward pass with `filled` vehicles (plus one padding slot
    /// when any slot is empty).
    pub fn macs(filled: usize) -> usize {
        use weights::Dense;
        let slots = filled.min(SLOTS) + usize::from(filled < SLOTS);
        slots * (Dense::<32, 4>::MACS + Dense::<32, 32>::MACS)
            + Dense::<64, 39>::MACS
            + Dense::<64, 64>::MACS
            + 2 * Dense::<32, 64>::MACS
            + Dense::<5, 32>::MACS
            + Dense::<1, 32>::MACS
    }
}

/// The f32 network as the search's evaluator.
#[derive(Clone, Copy, Debug)]
pub struct NetworkF32<'a> {
    /// The weights.
    pub weights: &'a NetworkWeights,
    /// Model parameters (for ξ and `Q_max`).
    pub params: &'a Params,
    /// The case (for ξ6).
    pub case: Case,
}

impl Evaluator<Scene> for NetworkF32<'_> {
    fn evaluate(&mut self, state: &Scene, _legal: ActionMask) -> Evaluation {
        let f = Features::of(state, self.params, self.case);
        self.weights.forward(&f).evaluation(self.params.q_max())
    }
}

#[cfg(test)]
mod tests {
    use super::int8::QuantizedNetwork;
    use super::quantize::{requantize, rounding_right_shift};
    use super::*;
    use crate::rng::Rng;

    fn random_features(rng: &mut Rng, filled: usize) -> Features {
        let mut f = Features {
            ego: core::array::from_fn(|_| 2.0 * rng.uniform() - 1.0),
            slots: [EMPTY_SLOT; SLOTS],
            filled,
        };
        for s in f.slots[..filled].iter_mut() {
            *s = core::array::from_fn(|_| 2.0 * rng.uniform() - 1.0);
        }
        f
    }

    #[test]
    fn slot_order_and_padding_do_not_matter() {
        let w = NetworkWeights::initialised(3);
        let mut rng = Rng::from_seed(1);
        for filled in [0usize, 1, 7, 19, 20] {
            let f = random_features(&mut rng, filled);
            let out = w.forward(&f);
            // Reverse the filled slots.
            let mut g = f;
            g.slots[..filled].reverse();
            assert_eq!(w.forward(&g), out);
            // Declaring padding slots as filled changes nothing either.
            let mut h = f;
            h.filled = SLOTS;
            assert_eq!(w.forward(&h), out, "filled {filled}");
        }
    }

    #[test]
    fn softmax_and_value_range() {
        let w = NetworkWeights::initialised(4);
        let f = random_features(&mut Rng::from_seed(2), 5);
        let e = w.forward(&f).evaluation(20.0);
        assert!((e.prior.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert!(e.value > 0.0 && e.value < 20.0);
        assert_eq!(NetworkWeights::initialised(4), w);
        assert_ne!(NetworkWeights::initialised(5), w);
    }

    /// Reference: exact rational `acc·m0/2^(31+r)` rounded half away from zero, in i128.
    fn reference(acc: i32, m0: i32, r: i32) -> i64 {
        let p = acc as i128 * m0 as i128;
        let s = 31 + r;
        let v = if s <= 0 {
            p << (-s)
        } else {
            let d = 1i128 << s;
            let q = p.abs() / d;
            let rem = p.abs() % d;
            let q = if 2 * rem >= d { q + 1 } else { q };
            if p < 0 { -q } else { q }
        };
        v.clamp(i32::MIN as i128, i32::MAX as i128) as i64
    }

    #[test]
    fn requantisation_is_bit_exact_on_edge_cases() {
        let accs = [
            0,
            1,
            -1,
            2,
            -2,
            3,
            -3,
            127,
            -128,
            1 << 20,
            -(1 << 20),
            i32::MAX,
            i32::MIN,
            12345,
            -12345,
        ];
        let m0s = [1 << 30, (1 << 30) + 1, i32::MAX, 1_518_500_250];
        let rs = [-1, 0, 1, 5, 13, 20, 31];
        for &acc in &accs {
            for &m0 in &m0s {
                for &r in &rs {
                    assert_eq!(
                        requantize(acc, m0, r) as i64,
                        reference(acc, m0, r),
                        "{acc} {m0} {r}"
                    );
                }
            }
        }
        // The precomputed-shift form used by the forward pass is the same function.
        let mut rng = Rng::from_seed(11);
        let random = (0..2000).map(|_| {
            let acc = ((rng.uniform() - 0.5) * 2.0e7) as i32;
            let m0 = (1 << 30) + (rng.uniform() * (1u32 << 30) as f32) as i32;
            let r = (rng.uniform() * 40.0) as i32 - 8;
            (acc, m0, r)
        });
        let check = |acc: i32, m0: i32, r: i32| {
            let (s, half) = super::quantize::requant_shift(r);
            let fast = super::quantize::requantize_shifted(acc, m0, s, half);
            let exact = reference(acc, m0, r);
            if exact.abs() < 1 << 30 {
                assert_eq!(fast as i64, exact, "{acc} {m0} {r}");
            } else {
                assert_eq!(fast.abs(), 1 << 30, "{acc} {m0} {r}: saturated");
            }
        };
        random.for_each(|(a, m, r)| check(a, m, r));
        for &a in &accs {
            for &m in &m0s {
                for &r in &rs {
                    check(a, m, r);
                }
            }
        }
        // Half-way cases round away from zero.
        assert_eq!(rounding_right_shift(3, 1), 2);
        assert_eq!(rounding_right_shift(-3, 1), -2);
        assert_eq!(rounding_right_shift(5, 2), 1);
        assert_eq!(rounding_right_shift(-6, 2), -2);
    }

    /// The Arm layout's two channels per word (`int8::pack`): a sum of packed weights times
    /// inputs unpacks to both channels' sums exactly, at the extremes of every range — 128
    /// inputs (the most a layer has), weights ±127, inputs ±255 — and on mixed values. Runs on
    /// any host, so the Arm arithmetic is checked here as well as by the firmware's replay.
    #[test]
    fn packed_weight_pairs_unpack_to_both_sums() {
        use int8::{PACKED_START, pack, unpack};
        let mut state = 0x2545_f491_u32;
        let mut next = |m: i32| {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state % (2 * m as u32 + 1)) as i32 - m
        };
        let extremes = [
            (127, 127, 255),
            (-127, -127, 255),
            (127, -127, -255),
            (-127, 127, 255),
        ];
        for round in 0..2000 {
            let n = if round < 4 { 128 } else { 1 + (round % 128) };
            let (mut lo_sum, mut hi_sum, mut packed) = (0i32, 0i32, PACKED_START);
            for _ in 0..n {
                let (lo, hi, d) = match extremes.get(round) {
                    Some(&e) => e,
                    None => (next(127), next(127), next(255)),
                };
                lo_sum += lo * d;
                hi_sum += hi * d;
                packed += pack(lo as i16, hi as i16) as i64 * d as i64;
            }
            assert_eq!(
                unpack(packed),
                (lo_sum, hi_sum),
                "round {round}, {n} inputs"
            );
        }
    }

    /// A layer in column-major blocks that skips the inputs at the zero point (here with a
    /// partial block of channels) computes exactly the plain formula
    /// `clamp(requantize(sat(b + Σ w·(x − z_in))) + z_out)`.
    #[test]
    fn blocked_layer_equals_the_plain_formula() {
        use super::int8::QDense;
        use super::quantize::{ActivationQuant, quantize_layer};
        use super::weights::Dense;
        let mut rng = Rng::from_seed(12);
        let mut u = |k: f32| k * (2.0 * rng.uniform() - 1.0);
        let d: Dense<11, 5> = Dense {
            weight: core::array::from_fn(|_| core::array::from_fn(|_| u(1.0))),
            bias: core::array::from_fn(|_| u(0.5)),
        };
        for (z_in, z_out) in [(-128, -128), (-37, 12), (0, 0), (127, -128)] {
            let input = ActivationQuant {
                scale: 0.013,
                zero_point: z_in,
            };
            let out = ActivationQuant {
                scale: 0.021,
                zero_point: z_out,
            };
            let q: QDense<11, 5, { 11usize.div_ceil(super::quantize::LANES) }, 8> =
                QDense::from_dense(&d, input, Some(out));
            let (mut w8, mut b, mut m, mut r, mut sc) =
                ([0i8; 55], [0i32; 11], [0i32; 11], [0i32; 11], [0f32; 11]);
            quantize_layer(
                d.weight.as_flattened(),
                &d.bias,
                input.scale,
                Some(out),
                &mut w8,
                &mut b,
                &mut m,
                &mut r,
                &mut sc,
            )
            .unwrap();
            for k in 0..400 {
                // Every other input at the zero point half of the time (the skipped case).
                let x: [i8; 5] = core::array::from_fn(|i| {
                    let v = (u(128.0) as i32).clamp(-128, 127) as i8;
                    if k % 2 == 0 && i % 2 == 0 {
                        z_in as i8
                    } else {
                        v
                    }
                });
                for relu in [false, true] {
                    let plain: [i8; 11] = core::array::from_fn(|c| {
                        let dot: i32 = (0..5)
                            .map(|i| w8[c * 5 + i] as i32 * (x[i] as i32 - z_in))
                            .sum();
                        let v = requantize(b[c].saturating_add(dot), m[c], r[c]) + z_out;
                        v.clamp(if relu { z_out } else { -128 }, 127) as i8
                    });
                    assert_eq!(
                        q.apply(&x, out, relu),
                        plain,
                        "z {z_in}/{z_out} relu {relu}"
                    );
                }
            }
        }
    }

    #[test]
    fn int8_tracks_f32_on_calibrated_inputs() {
        let w = NetworkWeights::initialised(6);
        let mut rng = Rng::from_seed(8);
        let mut ranges = ActivationRanges::EMPTY;
        for k in 0..500 {
            w.forward_recording(&random_features(&mut rng, k % 21), Some(&mut ranges));
        }
        let q = QuantizedNetwork::from_f32(&w, &ranges);
        let (mut agree, mut close) = (0, 0);
        for k in 0..500 {
            let f = random_features(&mut rng, k % 21);
            let (a, b) = (
                w.forward(&f).evaluation(20.0),
                q.forward(&f).evaluation(20.0),
            );
            let argmax = |p: &[f32; 5]| (0..5).max_by(|&i, &j| p[i].total_cmp(&p[j])).unwrap();
            agree += usize::from(argmax(&a.prior) == argmax(&b.prior));
            close += usize::from((a.value - b.value).abs() <= 0.25);
        }
        assert!(
            agree >= 475 && close >= 495,
            "argmax agree {agree}/500, |ΔV| ≤ 0.25 {close}/500"
        );
    }

    /// The forward pass as the paper draws it — every slot requantised, then max-pooled —
    /// which `QuantizedNetwork::forward` shortcuts by pooling the accumulators.
    fn pool_after_requantising(q: &QuantizedNetwork, f: &Features) -> NetworkOutput {
        use super::quantize::quantize_activation;
        let a = &q.activations;
        let mut pooled = [i8::MIN; SLOT_WIDTH];
        let padding = (f.filled < SLOTS).then_some(&EMPTY_SLOT);
        for slot in f.slots[..f.filled].iter().chain(padding) {
            let x = slot.map(|v| quantize_activation(v, a[0]));
            let h2 = q.slot2.apply(&q.slot1.apply(&x, a[1], true), a[2], true);
            for (p, h) in pooled.iter_mut().zip(h2) {
                *p = (*p).max(h);
            }
        }
        let mut x = [0i8; DENSE1_IN];
        x[..SLOT_WIDTH].copy_from_slice(&pooled);
        for (x, &e) in x[SLOT_WIDTH..].iter_mut().zip(&f.ego) {
            *x = quantize_activation(e, a[2]);
        }
        let d2 = q.dense2.apply(&q.dense1.apply(&x, a[3], true), a[4], true);
        let (p1, v1) = (
            q.policy1.apply(&d2, a[5], true),
            q.value1.apply(&d2, a[6], true),
        );
        NetworkOutput {
            logits: q.policy2.apply_dequantised(&p1, a[5]),
            value_logit: q.value2.apply_dequantised(&v1, a[6])[0],
        }
    }

    /// The ReLU shortcut's floor is exactly where the requantised value turns positive.
    #[test]
    fn relu_floor_is_the_last_accumulator_at_zero() {
        use super::quantize::{relu_floor, requant_shift, requantize_shifted};
        let mut rng = Rng::from_seed(5);
        for k in 0..2000 {
            let m0 = (1u32 << 30) as i32 + (rng.uniform() * (1u32 << 30) as f32) as i32;
            let (s, half) = requant_shift((k % 40) - 8);
            let f = relu_floor(m0, s, half);
            assert!(requantize_shifted(f, m0, s, half) <= 0, "{m0} {s}");
            if f < i32::MAX {
                assert!(requantize_shifted(f + 1, m0, s, half) > 0, "{m0} {s}");
            }
        }
        assert_eq!(relu_floor(0, 40, 1 << 39), i32::MAX);
        assert_eq!(relu_floor(-5, 40, 1 << 39), i32::MIN);
    }

    #[test]
    fn pooling_the_accumulators_gives_the_same_bits() {
        use super::quantize::relu_floor;
        let w = NetworkWeights::initialised(7);
        let mut rng = Rng::from_seed(9);
        let mut ranges = ActivationRanges::EMPTY;
        for k in 0..200 {
            w.forward_recording(&random_features(&mut rng, k % 21), Some(&mut ranges));
        }
        let mut q = QuantizedNetwork::from_f32(&w, &ranges);
        for k in 0..400 {
            if k == 200 {
                // Negative multipliers never come out of quantisation; pooling must stay exact
                // for them too (the smallest accumulator is the largest output then).
                let l = &mut q.slot2;
                for c in (0..SLOT_WIDTH).step_by(3) {
                    l.multiplier[c] = -l.multiplier[c];
                    l.relu_floor[c] = relu_floor(l.multiplier[c], l.shift[c], l.half[c]);
                }
            }
            let f = random_features(&mut rng, k % 21);
            let (a, b) = (q.forward(&f), pool_after_requantising(&q, &f));
            assert_eq!(a.value_logit.to_bits(), b.value_logit.to_bits(), "{k}");
            assert_eq!(
                a.logits.map(f32::to_bits),
                b.logits.map(f32::to_bits),
                "{k}"
            );
        }
    }
}
