//! The network's trainer on candle: the same architecture as the core's forward pass, the loss of
//! MODEL.md §5 / Eq. (7), and SGD with momentum.
//!
//! - Loss `ℓ = c1·(z·(1−γ) − σ(v))² − c2·πᵀ log p + c3·‖θ‖²`, (c1, c2, c3) = (100, 1, 1e−4): the
//!   value term compares the normalised return with the sigmoid output, means over the batch;
//!   `‖θ‖²` runs over every weight and bias.
//! - SGD with momentum μ = 0.9, learning rate η = 0.01, in the usual form `u ← μ·u + g`,
//!   `θ ← θ − η·u` (candle-nn has no momentum; [`momentum_step`] is the update).
//! - Max-pool over the 20 slots: candle's `max` backward hands the full gradient to *every* tied
//!   maximum, and identical padding slots tie. So the pool takes `argmax` (the first maximal slot
//!   per channel) and `gather`s it: the gradient goes to exactly one slot, like the forward value.
//! - Parameters live in a fixed order (the core's layer order), never in a hash map, so a
//!   training run is reproducible.

use candle_core::{D, DType, Device, Tensor, Var};
use zerodrive_core::Action;
use zerodrive_core::network::features::{EGO_FEATURES, SLOT_FEATURES, SLOTS};
use zerodrive_core::network::layers::LAYERS;
use zerodrive_core::network::weights::{LayerRef, NetworkWeights};
use zerodrive_core::network::{Features, NetworkOutput};

/// Loss weights and optimiser settings (MODEL.md §5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrainConfig {
    /// Value-loss weight `c1`.
    pub c1: f32,
    /// Policy-loss weight `c2`.
    pub c2: f32,
    /// L2 weight `c3`.
    pub c3: f32,
    /// Learning rate `η`.
    pub learning_rate: f32,
    /// Momentum `μ`.
    pub momentum: f32,
    /// Discount `γ` (the value target is `z·(1−γ)`); the model's (`Params::gamma`) by default, so
    /// the constant lives in one place.
    pub gamma: f32,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            c1: 100.0,
            c2: 1.0,
            c3: 1e-4,
            learning_rate: 0.01,
            momentum: 0.9,
            gamma: zerodrive_core::Params::default().gamma,
        }
    }
}

/// One training sample `(s, π, z)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The state's features.
    pub features: Features,
    /// Target policy π (sums to 1).
    pub policy: [f32; Action::COUNT],
    /// Target return z (unnormalised, 0 … 1/(1−γ)).
    pub value: f32,
}

/// A batch as tensors.
pub struct Batch {
    slots: Tensor,
    ego: Tensor,
    policy: Tensor,
    value: Tensor,
}

impl Batch {
    /// Packs samples into tensors on the CPU.
    pub fn new(samples: &[Sample]) -> candle_core::Result<Self> {
        let b = samples.len();
        let mut slots: Vec<f32> = Vec::with_capacity(b * SLOTS * SLOT_FEATURES);
        let mut ego = Vec::with_capacity(b * EGO_FEATURES);
        let mut policy = Vec::with_capacity(b * Action::COUNT);
        let mut value = Vec::with_capacity(b);
        for s in samples {
            slots.extend(s.features.slots.iter().flatten());
            ego.extend(s.features.ego);
            policy.extend(s.policy);
            value.push(s.value);
        }
        let dev = Device::Cpu;
        Ok(Self {
            slots: Tensor::from_vec(slots, (b, SLOTS, SLOT_FEATURES), &dev)?,
            ego: Tensor::from_vec(ego, (b, EGO_FEATURES), &dev)?,
            policy: Tensor::from_vec(policy, (b, Action::COUNT), &dev)?,
            value: Tensor::from_vec(value, b, &dev)?,
        })
    }
}

/// `u ← μ·u + g; θ ← θ − η·u`.
pub fn momentum_step(
    param: &Var,
    velocity: &mut Tensor,
    grad: &Tensor,
    learning_rate: f64,
    momentum: f64,
) -> candle_core::Result<()> {
    // Detached: a gradient carries its autograd graph, and a momentum that kept it would chain
    // every step's graph to the next (memory grows without bound — it did, 24 GB in 50k steps).
    *velocity = ((&*velocity * momentum)? + grad)?.detach();
    param.set(&(param.as_tensor().detach() - (&*velocity * learning_rate)?)?)
}

/// The trainable network: weights and biases as candle variables, in the core's layer order.
pub struct Trainer {
    params: Vec<(Var, Var)>,
    velocity: Vec<(Tensor, Tensor)>,
    config: TrainConfig,
}

fn to_vars(l: &LayerRef<'_>) -> candle_core::Result<(Var, Var)> {
    let dev = Device::Cpu;
    let w = Tensor::from_slice(l.weight, (l.spec.out, l.spec.inputs), &dev)?;
    let b = Tensor::from_slice(l.bias, l.spec.out, &dev)?;
    Ok((Var::from_tensor(&w)?, Var::from_tensor(&b)?))
}

/// (weight, bias) pairs in the layer table's order → the core's layout.
fn to_weights(p: &[(&Tensor, &Tensor)]) -> candle_core::Result<NetworkWeights> {
    let mut w = NetworkWeights::ZERO;
    for (l, (wt, b)) in w.layers_mut().into_iter().zip(p) {
        l.weight
            .copy_from_slice(&wt.flatten_all()?.to_vec1::<f32>()?);
        l.bias.copy_from_slice(&b.to_vec1::<f32>()?);
    }
    Ok(w)
}

fn dense(x: &Tensor, (w, b): &(Var, Var), relu: bool) -> candle_core::Result<Tensor> {
    let y = x
        .matmul(&w.as_tensor().t()?)?
        .broadcast_add(b.as_tensor())?;
    if relu { y.relu() } else { Ok(y) }
}

impl Trainer {
    /// A trainer starting from `init`.
    pub fn new(init: &NetworkWeights, config: TrainConfig) -> candle_core::Result<Self> {
        let params = init
            .layers()
            .iter()
            .map(to_vars)
            .collect::<candle_core::Result<Vec<_>>>()?;
        let velocity = params
            .iter()
            .map(|(w, b)| Ok((w.as_tensor().zeros_like()?, b.as_tensor().zeros_like()?)))
            .collect::<candle_core::Result<_>>()?;
        Ok(Self {
            params,
            velocity,
            config,
        })
    }

    /// A layer's variables, by its name in the layer table.
    fn layer(&self, name: &str) -> candle_core::Result<&(Var, Var)> {
        LAYERS
            .iter()
            .position(|l| l.name == name)
            .and_then(|k| self.params.get(k))
            .ok_or_else(|| candle_core::Error::Msg(format!("no layer `{name}` in the table")))
    }

    /// Policy logits `[B, 5]` and value logits `[B]`.
    pub fn forward(&self, slots: &Tensor, ego: &Tensor) -> candle_core::Result<(Tensor, Tensor)> {
        let p = |name| self.layer(name);
        let b = slots.dim(0)?;
        let x = slots.reshape((b * SLOTS, SLOT_FEATURES))?;
        let h =
            dense(&dense(&x, p("slot1")?, true)?, p("slot2")?, true)?.reshape((b, SLOTS, ()))?;
        // Max-pool with the gradient to one slot: gather the first argmax.
        let idx = h.argmax_keepdim(1)?;
        let pooled = h.gather(&idx, 1)?.squeeze(1)?;
        let x = Tensor::cat(&[&pooled, ego], 1)?;
        let d = dense(&dense(&x, p("dense1")?, true)?, p("dense2")?, true)?;
        let logits = dense(&dense(&d, p("policy1")?, true)?, p("policy2")?, false)?;
        let value = dense(&dense(&d, p("value1")?, true)?, p("value2")?, false)?.squeeze(1)?;
        Ok((logits, value))
    }

    /// The forward pass of one state, as the core reports it (for cross-checks).
    pub fn forward_one(&self, f: &Features) -> candle_core::Result<NetworkOutput> {
        let s = Sample {
            features: *f,
            policy: [0.2; Action::COUNT],
            value: 0.0,
        };
        let batch = Batch::new(&[s])?;
        let (logits, value) = self.forward(&batch.slots, &batch.ego)?;
        let l: Vec<f32> = logits.squeeze(0)?.to_vec1()?;
        Ok(NetworkOutput {
            logits: core::array::from_fn(|k| l[k]),
            value_logit: value.to_vec1::<f32>()?[0],
        })
    }

    /// The loss of Eq. (7) on a batch.
    pub fn loss(&self, batch: &Batch) -> candle_core::Result<Tensor> {
        let c = &self.config;
        let (logits, value_logit) = self.forward(&batch.slots, &batch.ego)?;
        let v = candle_nn::ops::sigmoid(&value_logit)?;
        let target = (&batch.value * (1.0 - c.gamma) as f64)?;
        let value_loss = (target - v)?.sqr()?.mean_all()?;
        let log_p = candle_nn::ops::log_softmax(&logits, D::Minus1)?;
        let policy_loss = (&batch.policy * log_p)?.sum(1)?.mean_all()?.neg()?;
        let mut l2 = Tensor::zeros((), DType::F32, &Device::Cpu)?;
        for (w, b) in &self.params {
            l2 = ((l2 + w.as_tensor().sqr()?.sum_all()?)? + b.as_tensor().sqr()?.sum_all()?)?;
        }
        ((value_loss * c.c1 as f64)? + (policy_loss * c.c2 as f64)?)? + (l2 * c.c3 as f64)?
    }

    /// One optimiser step on `batch`; returns the loss before the step.
    pub fn step(&mut self, batch: &Batch) -> candle_core::Result<f32> {
        let loss = self.loss(batch)?;
        let grads = loss.backward()?;
        let (lr, mu) = (
            self.config.learning_rate as f64,
            self.config.momentum as f64,
        );
        for ((w, b), (uw, ub)) in self.params.iter().zip(self.velocity.iter_mut()) {
            for (var, u) in [(w, uw), (b, ub)] {
                if let Some(g) = grads.get(var.as_tensor()) {
                    momentum_step(var, u, g, lr, mu)?;
                }
            }
        }
        loss.to_scalar::<f32>()
    }

    /// The current weights, in the core's layout.
    pub fn weights(&self) -> candle_core::Result<NetworkWeights> {
        let p: Vec<(&Tensor, &Tensor)> = self
            .params
            .iter()
            .map(|(w, b)| (w.as_tensor(), b.as_tensor()))
            .collect();
        to_weights(&p)
    }

    /// The optimiser's momentum `u`, shaped like the weights (checkpoints store it).
    pub fn velocity(&self) -> candle_core::Result<NetworkWeights> {
        let u: Vec<(&Tensor, &Tensor)> = self.velocity.iter().map(|(w, b)| (w, b)).collect();
        to_weights(&u)
    }

    /// A trainer resumed from a checkpoint's weights and momentum.
    pub fn restore(
        weights: &NetworkWeights,
        velocity: &NetworkWeights,
        config: TrainConfig,
    ) -> candle_core::Result<Self> {
        let mut t = Self::new(weights, config)?;
        let u = Self::new(velocity, config)?;
        t.velocity = u
            .params
            .iter()
            .map(|(w, b)| (w.as_tensor().clone(), b.as_tensor().clone()))
            .collect();
        Ok(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn momentum_matches_a_hand_computed_step() {
        let p = Var::from_tensor(&Tensor::new(&[1.0f32, -2.0], &Device::Cpu).unwrap()).unwrap();
        let mut u = Tensor::new(&[0.5f32, 0.0], &Device::Cpu).unwrap();
        let g = Tensor::new(&[2.0f32, 1.0], &Device::Cpu).unwrap();
        momentum_step(&p, &mut u, &g, 0.01, 0.9).unwrap();
        // u = 0.9·0.5 + 2 = 2.45, θ = 1 − 0.0245 = 0.9755; u = 1, θ = −2 − 0.01 = −2.01.
        let (uv, pv): (Vec<f32>, Vec<f32>) =
            (u.to_vec1().unwrap(), p.as_tensor().to_vec1().unwrap());
        assert!((uv[0] - 2.45).abs() < 1e-6 && (uv[1] - 1.0).abs() < 1e-6);
        assert!((pv[0] - 0.9755).abs() < 1e-6 && (pv[1] + 2.01).abs() < 1e-6);
        // Second step with the same gradient: u = 0.9·2.45 + 2 = 4.205, θ = 0.9755 − 0.04205.
        momentum_step(&p, &mut u, &g, 0.01, 0.9).unwrap();
        let pv: Vec<f32> = p.as_tensor().to_vec1().unwrap();
        assert!((pv[0] - 0.93345).abs() < 1e-6, "{}", pv[0]);
    }
}
