//! The quantised network: int8 weights and activations, int32 accumulators, fixed-point
//! requantisation ([`super::quantize`]); the two heads dequantise to f32 for softmax/sigmoid.
//!
//! Layout for speed, not for different numbers (the integers are exactly those of the plain
//! formula `round(M·(bias + Σ w·(x − z_in)))`, rounded half away from zero):
//! - **inputs at the zero point are skipped.** A layer multiplies `x − z_in`, which is 0 for
//!   every input that is real 0 — after a ReLU most of them — so the accumulators are built
//!   input by input
//!   (column-major), and an input at zero costs one test instead of a multiply-accumulate per
//!   output channel. The integer sums are exact, so neither the order nor the skipping changes
//!   a bit;
//! - the output channels are taken [`LANES`] at a time (eight on Arm, 32 elsewhere), so that a
//!   block's accumulators stay in registers while the inputs stream past, and the int8 weight
//!   values (−127…127) of two neighbouring channels for one input are one [`Pair`]: on Arm the
//!   word `lo + 2^24·hi`,
//!   which one `smlal` multiplies by the input into a 64-bit sum of both channels ([`pack`],
//!   [`unpack`]); elsewhere `[i16; 2]`, so a block is an `i16` vector that x86-64 multiplies
//!   lane-wise;
//! - a block's sums go straight to what follows — the requantisation, the max-pool over slots —
//!   while they are in registers, and a ReLU channel at or below its floor is passed over;
//! - biases are bounded ([`super::quantize::BIAS_LIMIT`]) so that the accumulator cannot overflow
//!   and needs no saturation;
//! - the requantisation shift and its rounding half are precomputed per channel
//!   ([`requantize_shifted`]).

use super::features::{EMPTY_SLOT, Features, SLOTS};
use super::layers::{
    ACTIONS, DENSE_WIDTH, DENSE1_IN, HEAD_WIDTH, SLOT_FEATURES, SLOT_WIDTH, with_layers,
};
use super::quantize::{
    ActivationQuant, LANES, MAX_LAYER_INPUTS, activation_params, quantize_activation,
    quantize_layer, relu_floor, requant_shift, requantize_shifted,
};
use super::slot_cache::{PackedOutputs, Pool, SlotCache, SlotSet};
use super::weights::{Dense, NetworkWeights};
use super::{ActivationRanges, NetworkOutput};
use crate::action::ActionMask;
use crate::model::Case;
use crate::params::Params;
use crate::scene::Scene;
use crate::search::{Evaluation, Evaluator};

/// Words of one block's weights for one input ([`LANES`] channels in pairs).
const LANE_PAIRS: usize = LANES / 2;

/// One quantised dense layer, for an input of known quantisation. `BLOCKS` is
/// `OUT.div_ceil(LANES)`, the blocks of [`LANES`] output channels, and `COLS` is
/// `IN.next_power_of_two()`, the columns a block stores (both checked at compile time): a
/// power of two, so that an input index masked to it needs no bounds check in the inner loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QDense<const OUT: usize, const IN: usize, const BLOCKS: usize, const COLS: usize> {
    /// int8 weight values (−127…127), column-major by blocks: `weight[b][i][j]` pairs channels
    /// `LANES·b + 2j` and `LANES·b + 2j + 1` for input `i` ([`pair`]; channels past `OUT` and
    /// columns past `IN` are 0).
    pub weight: [[[Pair; LANE_PAIRS]; COLS]; BLOCKS],
    /// Biases `round(b/(s_in·s_w[c]))`.
    pub bias: [i32; OUT],
    /// The input's zero point `z_in` (an input equal to it contributes nothing).
    pub input_zero: i32,
    /// Requantisation mantissas `m0` (0 for a head).
    pub multiplier: [i32; OUT],
    /// Total requantisation right shifts `s = 31 + r` (see [`requant_shift`]).
    pub shift: [u32; OUT],
    /// The rounding half `2^(s−1)` of each shift.
    pub half: [i64; OUT],
    /// The largest accumulator whose ReLU output is the zero point ([`relu_floor`]): most
    /// channels after a ReLU are at 0, and they skip the 64-bit requantisation.
    pub relu_floor: [i32; OUT],
    /// Per-channel weight scales `s_w[c]`.
    pub weight_scale: [f32; OUT],
}

impl<const OUT: usize, const IN: usize, const BLOCKS: usize, const COLS: usize>
    QDense<OUT, IN, BLOCKS, COLS>
{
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
            assert!(
                BLOCKS == OUT.div_ceil(LANES),
                "BLOCKS must be OUT.div_ceil(LANES)"
            );
            assert!(
                COLS == IN.next_power_of_two(),
                "COLS must be IN.next_power_of_two()"
            );
        };
        let mut q = Self {
            weight: [[[pair(0, 0); LANE_PAIRS]; COLS]; BLOCKS],
            bias: [0; OUT],
            input_zero: input.zero_point,
            multiplier: [0; OUT],
            shift: [0; OUT],
            half: [0; OUT],
            relu_floor: [0; OUT],
            weight_scale: [0.0; OUT],
        };
        let mut w8 = [[0i8; IN]; OUT];
        let mut r = [0i32; OUT];
        let flat: &[f32] = d.weight.as_flattened();
        // The shapes are the const generics of `Dense` and `Self`: they always fit.
        let _fits = quantize_layer(
            flat,
            &d.bias,
            input.scale,
            out,
            w8.as_flattened_mut(),
            &mut q.bias,
            &mut q.multiplier,
            &mut r,
            &mut q.weight_scale,
        );
        q.weight = block_columns(&w8);
        for (c, &r) in r.iter().enumerate() {
            let (shift, half) = requant_shift(r);
            (q.shift[c], q.half[c]) = (shift, half);
            q.relu_floor[c] = relu_floor(q.multiplier[c], shift, half);
        }
        q
    }

    /// The inputs of `x` away from the zero point ([`Live`]).
    #[inline]
    fn live(&self, x: &[i8; IN]) -> Live<IN> {
        let mut live = Live::new();
        self.live_into(x, &mut live);
        live
    }

    /// [`Self::live`] into `live` (cleared first): a list filled in place is not copied out of
    /// a return value.
    #[inline]
    fn live_into(&self, x: &[i8; IN], live: &mut Live<IN>) {
        live.clear();
        for (i, &v) in x.iter().enumerate() {
            // |x − z_in| ≤ 255: exact as i16, which is what the 16-bit multiplies take.
            let d = (v as i32 - self.input_zero) as i16;
            if d != 0 {
                // The list has room for every input.
                let _ = live.push(live_entry(i, d));
            }
        }
    }

    /// `bias + Σ w·(x − z_in)` of every output channel from the live inputs ([`Self::live`]),
    /// handed to `out(c, acc)` block by block while the block's sums are still in registers —
    /// so that what follows (the requantisation, the max-pool) reads no accumulator array back
    /// from memory ([`block_sums`], then the bias: by the bias bound within ±2^31, no
    /// saturation; the integers are exact, so the order changes no bit).
    #[inline(always)]
    fn for_each_accumulator(&self, live: &[u32], out: impl FnMut(usize, i32)) {
        self.for_each_block::<true>(live, out);
    }

    /// The bare sums `Σ w·(x − z_in)` of [`Self::for_each_accumulator`], without the bias:
    /// what the max-pool over slots takes, adding the bias once after it.
    #[inline(always)]
    fn for_each_sum(&self, live: &[u32], out: impl FnMut(usize, i32)) {
        self.for_each_block::<false>(live, out);
    }

    /// [`Self::for_each_accumulator`] (`BIASED`) or [`Self::for_each_sum`].
    #[inline(always)]
    fn for_each_block<const BIASED: bool>(&self, live: &[u32], mut out: impl FnMut(usize, i32)) {
        // On Arm each block's epilogue runs while its sums are in registers; on x86-64 the
        // blocks' loops run back to back into an array first (criterion: the interleaved
        // epilogue made the x86-64 pass a third slower in wall time, though not in
        // instructions).
        #[cfg(target_arch = "arm")]
        for (b, (block, biases)) in self.weight.iter().zip(self.bias.chunks(LANES)).enumerate() {
            let sums = block_sums(block, if BIASED { biases } else { &[] }, live);
            // A whole number of blocks (every layer but the heads) needs no test per lane.
            for (l, &a) in sums.iter().enumerate() {
                let c = LANES * b + l;
                if OUT % LANES == 0 || c < OUT {
                    out(c, a);
                }
            }
        }
        #[cfg(not(target_arch = "arm"))]
        for (c, &a) in self.accumulate_blocks::<BIASED>(live).iter().enumerate() {
            out(c, a);
        }
    }

    /// The accumulators `bias + Σ w·(x − z_in)` as an array, block by block ([`block_sums`]).
    #[inline]
    fn accumulate(&self, live: &[u32]) -> [i32; OUT] {
        self.accumulate_blocks::<true>(live)
    }

    /// [`Self::accumulate`], with the biases (`BIASED`) or without.
    #[inline]
    fn accumulate_blocks<const BIASED: bool>(&self, live: &[u32]) -> [i32; OUT] {
        let mut acc = [0i32; OUT];
        let blocks = self.weight.iter().zip(self.bias.chunks(LANES));
        for ((block, biases), out) in blocks.zip(acc.chunks_mut(LANES)) {
            let biases = if BIASED { biases } else { &[] };
            for (o, s) in out.iter_mut().zip(block_sums(block, biases, live)) {
                *o = s;
            }
        }
        acc
    }

    /// Channel `c`'s accumulator to int8 with the output's zero point `z`, clamped below at
    /// `z` (a ReLU) if `relu`, else at −128. Non-decreasing in `acc` for a non-negative
    /// multiplier and non-increasing for a negative one (every step is: the product, the
    /// rounding shift, the clamps), which is what lets [`QuantizedNetwork::forward`] max-pool
    /// before requantising.
    #[inline]
    fn requantize(&self, c: usize, acc: i32, z: i32, relu: bool) -> i8 {
        if relu {
            if acc <= self.relu_floor[c] {
                return z.clamp(-128, 127) as i8;
            }
            if self.shift[c] >= 32 {
                return relu_above_floor(acc, self.multiplier[c], self.shift[c], self.half[c], z);
            }
        }
        let lo = if relu { z } else { -128 };
        let v = requantize_shifted(acc, self.multiplier[c], self.shift[c], self.half[c]);
        (v + z).clamp(lo, 127) as i8
    }

    /// int8 → int8 with the output's zero point; `relu` clamps at real 0 (the zero point).
    pub fn apply(&self, x: &[i8; IN], out: ActivationQuant, relu: bool) -> [i8; OUT] {
        self.apply_live(&self.live(x), out, relu)
    }

    /// [`Self::apply`] from the live inputs.
    #[inline]
    fn apply_live(&self, live: &[u32], out: ActivationQuant, relu: bool) -> [i8; OUT] {
        let acc = self.accumulate(live);
        core::array::from_fn(|c| self.requantize(c, acc[c], out.zero_point, relu))
    }

    /// The ReLU outputs (zero point `z_out`) as the live inputs of a layer whose input zero
    /// point is `next_zero`, into `out` (cleared first; filled in place, not copied out of a
    /// return value): the same numbers as [`Self::apply`] then that layer's `live`, without the
    /// int8 vector in between.
    #[inline]
    fn relu_live_into(&self, live: &[u32], z_out: i32, next_zero: i32, out: &mut Live<OUT>) {
        out.clear();
        // A channel at or below its floor outputs the zero point `z_out`, which is the next
        // layer's input zero point whenever the two layers share the activation point (every
        // network `from_f32` builds): then it is not live, and is passed over without a
        // requantisation.
        let floor_is_dead = z_out.clamp(-128, 127) == next_zero;
        self.for_each_accumulator(live, |c, a| {
            if floor_is_dead && self.relu_floor.get(c).is_some_and(|&f| a <= f) {
                return;
            }
            let d = (self.requantize(c, a, z_out, true) as i32 - next_zero) as i16;
            if d != 0 {
                // Room for every output.
                let _ = out.push(live_entry(c, d));
            }
        });
    }

    /// int8 → f32 (a head): `acc·s_in·s_w[c]`.
    pub fn apply_dequantised(&self, x: &[i8; IN], input: ActivationQuant) -> [f32; OUT] {
        self.dequantise_live(&self.live(x), input)
    }

    /// [`Self::apply_dequantised`] from the live inputs.
    #[inline]
    fn dequantise_live(&self, live: &[u32], input: ActivationQuant) -> [f32; OUT] {
        let acc = self.accumulate(live);
        core::array::from_fn(|c| acc[c] as f32 * input.scale * self.weight_scale[c])
    }
}

/// A ReLU channel's output for an accumulator above its floor ([`relu_floor`]) when its shift
/// `s` is at least 32 (every multiplier below ½: nearly every channel): the same int8 as
/// [`requantize_shifted`] then the clamp to `[z, 127]`, with what cannot happen above the floor
/// left out. The floor is at least 0 and the multiplier positive there, so the product `p` is
/// positive: the rounding needs no sign correction, and the result `v` is at least 1, so
/// `z + v` cannot fall below `z` (nor overflow: `v < 2^30`). Cortex-M4F, 20-car pass: 55 957 →
/// 54 636 instructions, the same bits (`scripts/target-m4.sh`).
#[inline(always)]
fn relu_above_floor(acc: i32, m0: i32, s: u32, half: i64, z: i32) -> i8 {
    let p = acc as i64 * m0 as i64;
    let v = (((p + half) >> 32) as i32) >> (s - 32);
    (v + z).min(127) as i8
}

/// A layer's inputs away from its input zero point: after a ReLU most inputs are at the zero
/// point and contribute nothing. One word per input, [`live_entry`].
type Live<const N: usize> = heapless::Vec<u32, N>;

/// Input `i` with `d = x − z_in` as one word: `d` in the high half, `16·i` in the low half
/// (one load gives both the column and the multiplier). [`entry_column`] masks the column out
/// to a power-of-two column count, and at 16 bytes a column (a block's words for one input, on
/// Arm) the mask is the column's byte offset: one `and` with an immediate, no constant held in
/// a register by the inner loop; the multiplier is the high half's arithmetic shift. (`i` is
/// below 256, the most channels a layer has, so `16·i` fits the low half.)
#[inline(always)]
fn live_entry(i: usize, d: i16) -> u32 {
    ((d as u16 as u32) << 16) | ((i as u32) << 4)
}

/// The column of a live entry ([`live_entry`]) among `COLS` (a power of two): masked, so that
/// the indexing needs no bounds check (an index is below `IN` anyway).
#[inline(always)]
fn entry_column<const COLS: usize>(e: u32) -> usize {
    (e >> 4) as usize & (COLS - 1)
}

/// The multiplier `d = x − z_in` of a live entry ([`live_entry`]).
#[inline(always)]
fn entry_multiplier(e: u32) -> i32 {
    e as i32 >> 16
}

/// Two int8 weight values as one operand: on Arm the word `lo + 2^24·hi` ([`pack`]), which one
/// `smlal` multiplies by an input into a 64-bit sum of both channels at once ([`block_sums`]).
#[cfg(target_arch = "arm")]
pub type Pair = i32;
/// Two int8 weight values as one operand: elsewhere two `i16`s, so that a block is a plain
/// `i16` vector that x86-64 multiplies many lanes at a time.
#[cfg(not(target_arch = "arm"))]
pub type Pair = [i16; 2];

/// The [`Pair`] of `lo` (the even channel) and `hi` (the odd one).
pub const fn pair(lo: i16, hi: i16) -> Pair {
    #[cfg(target_arch = "arm")]
    {
        pack(lo, hi)
    }
    #[cfg(not(target_arch = "arm"))]
    {
        [lo, hi]
    }
}

/// Two weight values (−127…127) as `lo + 2^24·hi`, which fits an `i32`. A sum of such words
/// times inputs (|d| ≤ 255), over at most [`MAX_LAYER_INPUTS`] inputs, is `L + 2^24·H` with
/// |L| ≤ 128·127·255 < 2^23: started at [`PACKED_START`], [`unpack`] recovers both channels'
/// sums exactly.
pub const fn pack(lo: i16, hi: i16) -> i32 {
    lo as i32 + ((hi as i32) << 24)
}

/// The start of a packed sum ([`pack`]): 2^23, half the low channel's 2^24, so that the low 24
/// bits of `2^23 + L + 2^24·H` are `L + 2^23` in [0, 2^24) and the rest is `H` — no rounding to
/// unpack, two instructions per pair fewer than from 0.
pub const PACKED_START: i64 = 1 << 23;

/// `(L, H)` of a packed 64-bit sum `PACKED_START + L + 2^24·H` with |L| < 2^23 ([`pack`],
/// [`PACKED_START`]): `L` is the low 24 bits less 2^23, and `H` the sum shifted right by 24.
pub const fn unpack(sum: i64) -> (i32, i32) {
    let lo = (sum as i32 & 0xff_ffff) - (1 << 23);
    (lo, (sum >> 24) as i32)
}

/// `bias[l] + Σ w[l]·d` of one block's lanes over the live inputs (at most 127·255 per term:
/// exact; lanes past `biases` — a partial block — are left at the bare sum), the column and
/// `d` of each live entry from [`entry_column`] and [`entry_multiplier`].
#[inline(always)]
fn block_sums<const COLS: usize>(
    block: &[[Pair; LANE_PAIRS]; COLS],
    biases: &[i32],
    live: &[u32],
) -> [i32; LANES] {
    #[cfg(target_arch = "arm")]
    {
        // Two channels per 64-bit sum: one `smlal` per weight word, half the multiplies; the
        // biases (up to 2^31) cannot share the packing and are added after it.
        let mut packed = [PACKED_START; LANE_PAIRS];
        for &e in live {
            let column = &block[entry_column::<COLS>(e)];
            let d = entry_multiplier(e) as i64;
            for (s, &w) in packed.iter_mut().zip(column) {
                *s += w as i64 * d;
            }
        }
        let mut sums = [0i32; LANES];
        for (two, &s) in sums.chunks_exact_mut(2).zip(&packed) {
            (two[0], two[1]) = unpack(s);
        }
        for (s, &b) in sums.iter_mut().zip(biases) {
            *s += b;
        }
        sums
    }
    #[cfg(not(target_arch = "arm"))]
    {
        let mut sums = [0i32; LANES];
        for (s, &b) in sums.iter_mut().zip(biases) {
            *s = b;
        }
        for &e in live {
            let column = &block[entry_column::<COLS>(e)];
            let d = entry_multiplier(e);
            for (s, &w) in sums.iter_mut().zip(column.as_flattened()) {
                *s += w as i32 * d;
            }
        }
        sums
    }
}

/// The weight rows `w[c][i]` as blocks of columns ([`QDense::weight`]).
fn block_columns<const OUT: usize, const IN: usize, const BLOCKS: usize, const COLS: usize>(
    w: &[[i8; IN]; OUT],
) -> [[[Pair; LANE_PAIRS]; COLS]; BLOCKS] {
    let at = |c: usize, i: usize| w.get(c).and_then(|row| row.get(i)).map_or(0, |&v| v as i16);
    core::array::from_fn(|b| {
        core::array::from_fn(|i| {
            core::array::from_fn(|j| {
                let c = LANES * b + 2 * j;
                pair(at(c, i), at(c + 1, i))
            })
        })
    })
}

macro_rules! quantized_network {
    ($($name:ident: $out:tt x $in:tt, $a_in:literal -> $a_out:expr, $doc:literal;)*) => {
        /// The whole quantised network, one field per row of the layer table.
        #[derive(Clone, Debug, PartialEq)]
        pub struct QuantizedNetwork {
            $(#[doc = $doc] pub $name: QDense<
                $out,
                $in,
                { ($out as usize).div_ceil(LANES) },
                { ($in as usize).next_power_of_two() },
            >,)*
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

/// slot2's sums of an empty slot ([`EMPTY_SLOT`]), without the bias, as the max-pool over the
/// slots takes them: the same for every forward pass of a network ([`QuantizedNetwork::padding`]).
pub type Padding = [i32; SLOT_WIDTH];

/// slot2's int8 outputs of an empty slot ([`QuantizedNetwork::pooled_padding`]), packed as
/// [`QuantizedNetwork::forward_cached`] pools them.
pub type PooledPadding = PackedOutputs;

impl QuantizedNetwork {
    /// The int8 forward pass.
    pub fn forward(&self, f: &Features) -> NetworkOutput {
        self.forward_padded(f, None)
    }

    /// [`Self::forward`] with the padding's accumulators precomputed ([`Self::padding`]): the
    /// same output, one slot less to compute whenever fewer than [`SLOTS`] vehicles are seen
    /// (every empty slot is the same [`EMPTY_SLOT`], and the max-pool needs it once).
    pub fn forward_padded(&self, f: &Features, padding: Option<&Padding>) -> NetworkOutput {
        let a = &self.activations;
        let filled = f.filled.min(SLOTS);
        let padded = filled < SLOTS;
        let mut x = [i8::MIN; DENSE1_IN];
        let pooled = &mut x[..SLOT_WIDTH];
        if self.pools_accumulators() {
            // Max-pooling over the slots commutes with slot2's requantisation, which is
            // non-decreasing in the accumulator for a non-negative multiplier
            // (QDense::requantize): the pooled int8 of a channel is its requantised largest
            // accumulator — 32 requantisations instead of 32 per slot, with the same bits.
            // Quantisation never makes a negative multiplier; a hand-made network with one
            // takes the plain path below.
            // The pool starts from the padding's sums when they are given (the
            // integer max is exact in any order), else the padding is pooled as a slot.
            let precomputed = padding.filter(|_| padded);
            let mut most = precomputed.copied().unwrap_or([i32::MIN; SLOT_WIDTH]);
            let pad_slot = (padded && precomputed.is_none()).then_some(&EMPTY_SLOT);
            let mut h1 = Live::new();
            for slot in f.slots[..filled].iter().chain(pad_slot) {
                self.pool_slot(slot, &mut h1, &mut most);
            }
            // The pool is over the bare sums; the bias, the same for every slot, comes after
            // it (max(s + b) = max(s) + b: one addition per channel, not one per slot).
            for (c, q) in pooled.iter_mut().enumerate() {
                *q = self.slot2_output(c, most[c]);
            }
        } else {
            let mut h1 = Live::new();
            let slots = f.slots[..filled]
                .iter()
                .chain(padded.then_some(&EMPTY_SLOT));
            for slot in slots {
                self.slot_hidden(slot, &mut h1);
                let h2 = self.slot2.apply_live(&h1, a[2], true);
                for (p, h) in pooled.iter_mut().zip(h2) {
                    *p = (*p).max(h);
                }
            }
        }
        self.forward_pooled(f, x)
    }

    /// [`Self::forward_padded`] with each filled slot looked up in `cache` first (and
    /// remembered there): the same output bit for bit, a remembered slot costing a lookup and
    /// 32 maxima instead of both slot layers. `padding` is [`Self::padding`] with its
    /// [`Self::pooled_padding`] (`None`, or a network that does not pool accumulators: the plain
    /// pass).
    pub fn forward_cached(
        &self,
        f: &Features,
        padding: Option<&(Padding, PooledPadding)>,
        cache: &mut SlotCache<'_>,
    ) -> NetworkOutput {
        let Some((_, pooled_padding)) = padding.filter(|_| self.pools_accumulators()) else {
            return self.forward_padded(f, padding.map(|(sums, _)| sums));
        };
        let filled = f.filled.min(SLOTS);
        // The pool over the slots' int8 outputs: requantising is non-decreasing in the sum
        // (QDense::requantize), so the largest output is the requantised largest sum — the
        // bits of forward_padded, which pools the sums first. Packed: 0 is the least output.
        let mut pooled = Pool::new(if filled < SLOTS {
            pooled_padding
        } else {
            &PackedOutputs::LEAST
        });
        let mut h1 = Live::new();
        cache.count_lookups(filled);
        for slot in &f.slots[..filled] {
            let q = self.quantize_slot(slot);
            let outputs = cache.outputs(q, |out| self.slot_outputs(&q, &mut h1, out));
            pooled.add(outputs);
        }
        let mut x = [i8::MIN; DENSE1_IN];
        pooled.unpack(&mut x[..SLOT_WIDTH]);
        self.forward_pooled(f, x)
    }

    /// The pass from the pooled slots in `x[..SLOT_WIDTH]` on: the ego features, the dense
    /// layers and both heads. Not inlined: both passes call it, and a copy in each cost the
    /// Cortex-M4F firmware 27 KB of flash.
    #[inline(never)]
    fn forward_pooled(&self, f: &Features, mut x: [i8; DENSE1_IN]) -> NetworkOutput {
        let a = &self.activations;
        for (q, &e) in x[SLOT_WIDTH..].iter_mut().zip(&f.ego) {
            *q = quantize_activation(e, a[2]);
        }
        // Each layer hands the next the list of its outputs away from the next's zero point,
        // in lists filled in place.
        let mut x_live = Live::new();
        self.dense1.live_into(&x, &mut x_live);
        let mut d1 = Live::new();
        let z_next = self.dense2.input_zero;
        self.dense1
            .relu_live_into(&x_live, a[3].zero_point, z_next, &mut d1);
        // dense2 feeds both heads: one list serves both when they read it with the same zero
        // point (every network `from_f32` builds: the same activation point).
        let (mut d2_policy, mut d2_value) = (Live::new(), Live::new());
        let z_policy = self.policy1.input_zero;
        self.dense2
            .relu_live_into(&d1, a[4].zero_point, z_policy, &mut d2_policy);
        let d2_value = if self.value1.input_zero == z_policy {
            &d2_policy
        } else {
            let z_value = self.value1.input_zero;
            self.dense2
                .relu_live_into(&d1, a[4].zero_point, z_value, &mut d2_value);
            &d2_value
        };
        let (mut p1, mut v1) = (Live::new(), Live::new());
        let z_p2 = self.policy2.input_zero;
        self.policy1
            .relu_live_into(&d2_policy, a[5].zero_point, z_p2, &mut p1);
        let z_v2 = self.value2.input_zero;
        self.value1
            .relu_live_into(d2_value, a[6].zero_point, z_v2, &mut v1);
        NetworkOutput {
            logits: self.policy2.dequantise_live(&p1, a[5]),
            value_logit: self.value2.dequantise_live(&v1, a[6])[0],
        }
    }

    /// The padding's slot2 outputs, as [`Self::forward_cached`] pools them: its sums
    /// ([`Self::padding`]) requantised with the bias.
    pub fn pooled_padding(&self, padding: &Padding) -> PooledPadding {
        PackedOutputs::pack(&core::array::from_fn(|c| self.slot2_output(c, padding[c])))
    }

    /// slot2's int8 output of channel `c` for its bare sum `sum` (without the bias): the bias,
    /// the requantisation and the ReLU — what both passes make of a slot's, or the pool's, sum.
    #[inline(always)]
    fn slot2_output(&self, c: usize, sum: i32) -> i8 {
        let b = self.slot2.bias.get(c).copied().unwrap_or(0);
        let z2 = self.activations[2].zero_point;
        self.slot2.requantize(c, sum.saturating_add(b), z2, true)
    }

    /// The sums of an empty slot for [`Self::forward_padded`] (computed as the forward
    /// pass computes a slot, so the output is the same bit for bit); `None` for a network that
    /// does not pool accumulators (a hand-made one with a negative slot2 multiplier).
    pub fn padding(&self) -> Option<Padding> {
        self.pools_accumulators().then(|| {
            let mut most = [i32::MIN; SLOT_WIDTH];
            self.pool_slot(&EMPTY_SLOT, &mut Live::new(), &mut most);
            most
        })
    }

    /// Whether slot2's accumulators are max-pooled before requantising (every multiplier
    /// non-negative: every network quantisation makes).
    fn pools_accumulators(&self) -> bool {
        self.slot2.multiplier.iter().all(|&m| m >= 0)
    }

    /// slot1 of one slot's features, as slot2's live inputs in `h1`.
    #[inline(always)]
    fn slot_hidden(&self, slot: &[f32; SLOT_FEATURES], h1: &mut Live<SLOT_WIDTH>) {
        self.slot_hidden_quantized(&self.quantize_slot(slot), h1);
    }

    /// A slot's features as slot1's int8 inputs.
    #[inline(always)]
    fn quantize_slot(&self, slot: &[f32; SLOT_FEATURES]) -> [i8; SLOT_FEATURES] {
        // A plain loop, not `array::map`: that is a library function LLVM may keep out of line
        // (it did on both targets, a call and its array moves per slot).
        let mut q = [0i8; SLOT_FEATURES];
        for (q, &v) in q.iter_mut().zip(slot) {
            *q = quantize_activation(v, self.activations[0]);
        }
        q
    }

    /// [`Self::slot_hidden`] of the quantised slot `x`.
    #[inline(always)]
    fn slot_hidden_quantized(&self, x: &[i8; SLOT_FEATURES], h1: &mut Live<SLOT_WIDTH>) {
        let a = &self.activations;
        self.slot1.relu_live_into(
            &self.slot1.live(x),
            a[1].zero_point,
            self.slot2.input_zero,
            h1,
        );
    }

    /// slot2's int8 outputs (bias, requantisation, ReLU) of the quantised slot `x`, packed
    /// into `out` (`h1`: scratch).
    #[inline(always)]
    fn slot_outputs(
        &self,
        x: &[i8; SLOT_FEATURES],
        h1: &mut Live<SLOT_WIDTH>,
        out: &mut PackedOutputs,
    ) {
        self.slot_hidden_quantized(x, h1);
        // The sums with their biases from the blocks (cheaper than slot2_output's addition per
        // channel: x86-64 adds them as a vector), requantised as slot2_output does.
        let z2 = self.activations[2].zero_point;
        let mut outputs = [0i8; SLOT_WIDTH];
        self.slot2.for_each_accumulator(h1, |c, a| {
            if let Some(o) = outputs.get_mut(c) {
                *o = self.slot2.requantize(c, a, z2, true);
            }
        });
        *out = PackedOutputs::pack(&outputs);
    }

    /// One slot's slot2 sums without the bias max-pooled into `most` (`h1`: scratch).
    #[inline(always)]
    fn pool_slot(
        &self,
        slot: &[f32; SLOT_FEATURES],
        h1: &mut Live<SLOT_WIDTH>,
        most: &mut [i32; SLOT_WIDTH],
    ) {
        self.slot_hidden(slot, h1);
        self.slot2.for_each_sum(h1, |c, v| {
            if let Some(m) = most.get_mut(c) {
                *m = (*m).max(v);
            }
        });
    }
}

/// The int8 network as the search's evaluator (the deployed path).
#[derive(Debug)]
pub struct NetworkI8<'a> {
    /// The quantised network.
    pub network: &'a QuantizedNetwork,
    /// Model parameters (for ξ and `Q_max`).
    pub params: &'a Params,
    /// The case (for ξ6).
    pub case: Case,
    /// The network's [`Padding`] and its [`PooledPadding`], computed once for the search's
    /// thousands of passes.
    padding: Option<(Padding, PooledPadding)>,
    /// Where slots are looked up ([`Self::with_slot_cache`]); without one every slot is
    /// computed.
    cache: Option<SlotCache<'a>>,
}

impl<'a> NetworkI8<'a> {
    /// The evaluator of `network` for `params` and `case`, computing every slot.
    pub fn new(network: &'a QuantizedNetwork, params: &'a Params, case: Case) -> Self {
        Self {
            network,
            params,
            case,
            padding: network
                .padding()
                .map(|sums| (sums, network.pooled_padding(&sums))),
            cache: None,
        }
    }

    /// The same evaluator looking slots up in `sets`, emptied first ([`SlotCache`]): the same
    /// evaluations bit for bit, fewer slots computed. No sets, no memo: the plain pass (which
    /// pools slot2's sums before requantising, cheaper than requantising every slot).
    pub fn with_slot_cache(mut self, sets: &'a mut [SlotSet]) -> Self {
        self.cache = (!sets.is_empty()).then(|| SlotCache::new(sets));
        self
    }
}

impl NetworkI8<'_> {
    /// Slots looked up in the memo since it was given, and of them those computed (`(0, 0)`
    /// without one).
    pub fn slot_counts(&self) -> (u32, u32) {
        self.cache.as_ref().map_or((0, 0), SlotCache::counts)
    }
}

impl Evaluator<Scene> for NetworkI8<'_> {
    fn evaluate(&mut self, state: &Scene, _legal: ActionMask) -> Evaluation {
        let f = Features::of(state, self.params, self.case);
        let padding = self.padding.as_ref();
        let out = match &mut self.cache {
            Some(cache) => self.network.forward_cached(&f, padding, cache),
            None => self
                .network
                .forward_padded(&f, padding.map(|(sums, _)| sums)),
        };
        out.evaluation(self.params.q_max())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every column a layer can have (at most 256 channels: `16·i` stays in the low half) and
    /// every multiplier `x − z_in` an int8 input can give come back out of an entry.
    #[test]
    fn live_entries_give_back_their_column_and_multiplier() {
        for i in 0..256 {
            for d in -255i16..=255 {
                let e = live_entry(i, d);
                assert_eq!(entry_column::<256>(e), i);
                assert_eq!(entry_column::<512>(e), i);
                assert_eq!(entry_multiplier(e), d as i32);
            }
        }
    }
}

#[cfg(test)]
mod slot_cache_tests {
    use super::*;
    use crate::network::baked;
    use crate::network::slot_cache::SlotSet;
    use crate::params::Preset;

    /// Features with `filled` slots drawn from a small pool of vehicles (so that slots repeat,
    /// within a pass and between passes, as they do in a search), from the stream `seed`.
    fn features(seed: &mut u64, filled: usize) -> Features {
        let mut next = || {
            *seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (*seed >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        let pool: [[f32; SLOT_FEATURES]; 6] =
            core::array::from_fn(|_| [next(), next() * 0.5, next(), next().signum()]);
        let mut slots = [EMPTY_SLOT; SLOTS];
        for s in &mut slots[..filled] {
            let k = ((next() + 1.0) * 3.0) as usize;
            *s = pool[k.min(5)];
            if next() > 0.5 {
                // A vehicle of its own, seen once.
                s[0] = next();
            }
        }
        Features {
            ego: core::array::from_fn(|_| next()),
            slots,
            filled,
        }
    }

    /// The memo changes no bit: the cached pass equals the plain one for every network, any
    /// number of filled slots, with memos that remember everything, conflict, or hold one slot;
    /// and it is consulted (the plain pass is not silently taken).
    #[test]
    fn the_cached_pass_gives_the_plain_pass_bit_for_bit() {
        for preset in [Preset::PaperText, Preset::Authors] {
            for case in [Case::Exit, Case::Continuous] {
                let net = baked::i8_network(preset, case);
                let sums = net.padding().expect("a quantised network pools its sums");
                let both = (sums, net.pooled_padding(&sums));
                for sets in [1usize, 2, 64] {
                    let mut entries = [SlotSet::EMPTY; 64];
                    let mut memo = SlotCache::new(&mut entries[..sets]);
                    let mut seed = 7 + sets as u64;
                    for pass in 0..60 {
                        let f = features(&mut seed, pass % (SLOTS + 1));
                        let plain = net.forward_padded(&f, Some(&sums));
                        let cached = net.forward_cached(&f, Some(&both), &mut memo);
                        assert_eq!(
                            plain.logits.map(f32::to_bits),
                            cached.logits.map(f32::to_bits)
                        );
                        assert_eq!(plain.value_logit.to_bits(), cached.value_logit.to_bits());
                    }
                }
                // A memo whose entry was planted with other outputs is what the pass reads:
                // proof that a remembered slot is not computed again.
                let f = features(&mut 3, 1);
                let mut entries = [SlotSet::EMPTY; 1];
                let mut memo = SlotCache::new(&mut entries);
                let key = net.quantize_slot(&f.slots[0]);
                memo.outputs(key, |out| out.0.fill(u8::MAX));
                let planted = net.forward_cached(&f, Some(&both), &mut memo);
                let plain = net.forward_padded(&f, Some(&sums));
                assert_ne!(planted, plain);
            }
        }
    }
}
