//! The network's weights (MODEL.md §5; architecture from the authors' code), as plain arrays:
//! one [`Dense`] per row of the layer table ([`super::layers`]), which also gives each layer's
//! shape, role and tensor names in the exported safetensors file.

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

use super::layers::{ACTIONS, LAYER_COUNT, LAYERS, SLOT_FEATURES, with_layers};
pub use super::layers::{DENSE_WIDTH, DENSE1_IN, HEAD_WIDTH, SLOT_WIDTH};

/// One layer's weights seen through the layer table: its row, `W` row-major and `b`.
#[derive(Clone, Copy, Debug)]
pub struct LayerRef<'a> {
    /// The table row (name, shape, wiring).
    pub spec: &'static super::layers::Layer,
    /// `W`, `out × in`, row-major.
    pub weight: &'a [f32],
    /// `b`.
    pub bias: &'a [f32],
}

/// [`LayerRef`], writable.
#[derive(Debug)]
pub struct LayerMut<'a> {
    /// The table row (name, shape, wiring).
    pub spec: &'static super::layers::Layer,
    /// `W`, `out × in`, row-major.
    pub weight: &'a mut [f32],
    /// `b`.
    pub bias: &'a mut [f32],
}

macro_rules! network_weights {
    ($($name:ident: $out:tt x $in:tt, $a_in:literal -> $a_out:expr, $doc:literal;)*) => {
        /// Every weight of the network, one field per row of the layer table.
        #[derive(Clone, Debug, PartialEq)]
        pub struct NetworkWeights {
            $(#[doc = $doc] pub $name: Dense<$out, $in>,)*
        }

        impl NetworkWeights {
            /// All zeros (uniform policy, value 10).
            pub const ZERO: Self = Self { $($name: Dense::ZERO,)* };

            /// Deterministic Glorot-uniform initialisation from `seed`, layer by layer in table
            /// order: the starting point of training and the `untrained` weights shipped before
            /// any training.
            pub fn initialised(seed: u64) -> Self {
                let mut rng = crate::rng::Rng::with_stream(seed, 0x1e7);
                Self { $($name: Dense::glorot(&mut rng),)* }
            }

            /// Every layer, in table order.
            pub fn layers(&self) -> [LayerRef<'_>; LAYER_COUNT] {
                let mut k = 0;
                [$({
                    k += 1;
                    LayerRef {
                        spec: &LAYERS[k - 1],
                        weight: self.$name.weight.as_flattened(),
                        bias: &self.$name.bias,
                    }
                }),*]
            }

            /// Every layer, writable, in table order.
            pub fn layers_mut(&mut self) -> [LayerMut<'_>; LAYER_COUNT] {
                let mut k = 0;
                [$({
                    k += 1;
                    LayerMut {
                        spec: &LAYERS[k - 1],
                        weight: self.$name.weight.as_flattened_mut(),
                        bias: &mut self.$name.bias,
                    }
                }),*]
            }
        }
    };
}
with_layers!(network_weights);

// The table's policy width is the action count.
const _: () = assert!(ACTIONS == crate::action::Action::COUNT);
