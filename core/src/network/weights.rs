//! The network's weights (MODEL.md §5; architecture from the authors' code), as plain arrays.
//!
//! Layers, in forward order, with their tensor names in the exported safetensors file
//! (`<name>.weight` of shape `[out, in]`, row-major, and `<name>.bias` of shape `[out]`):
//!
//! | name | shape | role |
//! |---|---|---|
//! | `slot1` | 32 × 4 | per-slot layer 1, ReLU (the paper's first 1-D convolution) |
//! | `slot2` | 32 × 32 | per-slot layer 2, ReLU; then max-pool over the 20 slots |
//! | `dense1` | 64 × 39 | on [pooled 32, ego 7], ReLU |
//! | `dense2` | 64 × 64 | ReLU |
//! | `policy1` | 32 × 64 | ReLU |
//! | `policy2` | 5 × 32 | logits; softmax |
//! | `value1` | 32 × 64 | ReLU |
//! | `value2` | 1 × 32 | logit; sigmoid, × 1/(1−γ) |

/// A dense layer `y = W·x + b` with `OUT` outputs and `IN` inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dense<const OUT: usize, const IN: usize> {
    /// `W`, one row per output.
    pub weight: [[f32; IN]; OUT],
    /// `b`.
    pub bias: [f32; OUT],
}

impl<const OUT: usize, const IN: usize> Dense<OUT, IN> {
    /// All zeros.
    pub const ZERO: Self = Self {
        weight: [[0.0; IN]; OUT],
        bias: [0.0; OUT],
    };

    /// `W·x + b`, optionally through a ReLU.
    pub fn apply(&self, x: &[f32; IN], relu: bool) -> [f32; OUT] {
        let mut y = self.bias;
        for (yo, row) in y.iter_mut().zip(&self.weight) {
            let mut acc = *yo;
            for (w, xi) in row.iter().zip(x) {
                acc += w * xi;
            }
            *yo = if relu { acc.max(0.0) } else { acc };
        }
        y
    }

    /// Multiply-accumulates of one application.
    pub const MACS: usize = OUT * IN;

    /// Glorot-uniform weights `U(±√(6/(in+out)))`, zero biases, drawn from `rng`.
    pub fn glorot(rng: &mut crate::rng::Rng) -> Self {
        let limit = libm::sqrtf(6.0 / (IN + OUT) as f32);
        let mut d = Self::ZERO;
        for row in d.weight.iter_mut() {
            for w in row.iter_mut() {
                *w = (2.0 * rng.uniform() - 1.0) * limit;
            }
        }
        d
    }
}

/// Width of the per-slot layers and of the pooled vector.
pub const SLOT_WIDTH: usize = 32;
/// Width of the shared dense layers.
pub const DENSE_WIDTH: usize = 64;
/// Width of the head hidden layers.
pub const HEAD_WIDTH: usize = 32;
/// Input width of `dense1`: pooled slots then ego features.
pub const DENSE1_IN: usize = SLOT_WIDTH + super::features::EGO_FEATURES;

/// Every weight of the network.
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkWeights {
    /// Per-slot layer 1.
    pub slot1: Dense<SLOT_WIDTH, { super::features::SLOT_FEATURES }>,
    /// Per-slot layer 2.
    pub slot2: Dense<SLOT_WIDTH, SLOT_WIDTH>,
    /// Shared dense layer 1.
    pub dense1: Dense<DENSE_WIDTH, DENSE1_IN>,
    /// Shared dense layer 2.
    pub dense2: Dense<DENSE_WIDTH, DENSE_WIDTH>,
    /// Policy head hidden layer.
    pub policy1: Dense<HEAD_WIDTH, DENSE_WIDTH>,
    /// Policy logits.
    pub policy2: Dense<{ crate::action::Action::COUNT }, HEAD_WIDTH>,
    /// Value head hidden layer.
    pub value1: Dense<HEAD_WIDTH, DENSE_WIDTH>,
    /// Value logit.
    pub value2: Dense<1, HEAD_WIDTH>,
}

impl NetworkWeights {
    /// All zeros (uniform policy, value 10).
    pub const ZERO: Self = Self {
        slot1: Dense::ZERO,
        slot2: Dense::ZERO,
        dense1: Dense::ZERO,
        dense2: Dense::ZERO,
        policy1: Dense::ZERO,
        policy2: Dense::ZERO,
        value1: Dense::ZERO,
        value2: Dense::ZERO,
    };

    /// Deterministic Glorot-uniform initialisation from `seed`: the starting point of training and
    /// the `untrained` weights shipped before any training.
    pub fn initialised(seed: u64) -> Self {
        let mut rng = crate::rng::Rng::with_stream(seed, 0x1e7);
        Self {
            slot1: Dense::glorot(&mut rng),
            slot2: Dense::glorot(&mut rng),
            dense1: Dense::glorot(&mut rng),
            dense2: Dense::glorot(&mut rng),
            policy1: Dense::glorot(&mut rng),
            policy2: Dense::glorot(&mut rng),
            value1: Dense::glorot(&mut rng),
            value2: Dense::glorot(&mut rng),
        }
    }

    /// The layer names in forward order, as in the exported file.
    pub const LAYER_NAMES: [&'static str; 8] = [
        "slot1", "slot2", "dense1", "dense2", "policy1", "policy2", "value1", "value2",
    ];

    /// `(out, in)` of each layer, in [`Self::LAYER_NAMES`] order.
    pub const LAYER_SHAPES: [(usize, usize); 8] = [
        (SLOT_WIDTH, super::features::SLOT_FEATURES),
        (SLOT_WIDTH, SLOT_WIDTH),
        (DENSE_WIDTH, DENSE1_IN),
        (DENSE_WIDTH, DENSE_WIDTH),
        (HEAD_WIDTH, DENSE_WIDTH),
        (crate::action::Action::COUNT, HEAD_WIDTH),
        (HEAD_WIDTH, DENSE_WIDTH),
        (1, HEAD_WIDTH),
    ];
}
