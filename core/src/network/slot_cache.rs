//! A memo of the slot layers. What the two per-slot layers (slot1, slot2 and slot2's ReLU
//! requantisation) make of one vehicle slot depends on nothing but the slot's four int8 inputs,
//! and within one decision the search evaluates the same quantised vehicle many times: a slot
//! input is quantised in steps of ≈ 1.9 m and ≈ 0.11 m/s (the `authors` networks), coarser than
//! what one step moves most vehicles relative to the ego, and sibling nodes share most of their
//! vehicles, so the 2000 network calls of a decision see far fewer distinct vehicles than slots.
//!
//! [`QuantizedNetwork::forward_cached`](super::int8::QuantizedNetwork::forward_cached) looks a
//! slot up here before computing it. The memo holds slot2's int8 outputs, not its 32-bit sums:
//! the max-pool over slots commutes with the requantisation (it is non-decreasing), so pooling
//! the outputs gives the same bits as requantising the pooled sums, and a vehicle takes 36
//! bytes ([`PackedOutputs`], laid out for a max-pool in word or vector operations). A memo of
//! a pure function changes no bit, whatever it holds; it is emptied at the start of every
//! decision ([`SlotCache::new`]) so that no entry outlives the network it was made with.
//!
//! Organisation: sets of [`WAYS`] vehicles; a key has one set (Fibonacci hashing, the high
//! bits of the product by the number of sets, so any number of sets works, none included), and
//! a miss replaces the set's oldest vehicle (round robin), so that two vehicles that hash to
//! the same place do not evict each other at every call.

use super::layers::{SLOT_FEATURES, SLOT_WIDTH};

/// Vehicles per set.
pub const WAYS: usize = 4;

/// slot2's int8 outputs of one slot, each plus 128 (so that the bytes' unsigned order is the
/// outputs' signed order), word-aligned: the max-pool takes four outputs per word operation on
/// Arm ([`max_bytes`]) and a vector's worth at a time on x86-64 (`pmaxub`, which SSE2 has for
/// unsigned bytes and not for signed ones).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(4))]
pub struct PackedOutputs(pub [u8; SLOT_WIDTH]);

impl PackedOutputs {
    /// Every output at −128, the least: what a max-pool starts from.
    pub const LEAST: Self = Self([0; SLOT_WIDTH]);

    /// `outputs` packed.
    #[inline(always)]
    pub fn pack(outputs: &[i8; SLOT_WIDTH]) -> Self {
        Self(outputs.map(|o| o as u8 ^ 0x80))
    }

    /// The outputs back as int8, into `out`.
    #[inline(always)]
    pub fn unpack(&self, out: &mut [i8]) {
        for (o, &b) in out.iter_mut().zip(&self.0) {
            *o = (b ^ 0x80) as i8;
        }
    }
}

/// A max-pool of [`PackedOutputs`] over slots. On Arm it is held as words, so that the pool
/// stays in registers as words between slots ([`max_bytes`]; as bytes, LLVM splits it into
/// one register per output and reassembles the words at every slot); elsewhere as bytes, which
/// x86-64 pools a vector at a time.
#[derive(Clone, Copy, Debug)]
pub struct Pool {
    #[cfg(target_arch = "arm")]
    words: [u32; SLOT_WIDTH / 4],
    #[cfg(not(target_arch = "arm"))]
    bytes: PackedOutputs,
}

impl Pool {
    /// A pool holding `start`.
    #[inline(always)]
    pub fn new(start: &PackedOutputs) -> Self {
        Self {
            #[cfg(target_arch = "arm")]
            words: core::array::from_fn(|w| {
                let at = |j: usize| start.0.get(4 * w + j).copied().unwrap_or(0);
                u32::from_le_bytes([at(0), at(1), at(2), at(3)])
            }),
            #[cfg(not(target_arch = "arm"))]
            bytes: *start,
        }
    }

    /// The pool := the outputwise maximum of the pool and `outputs`.
    #[inline(always)]
    pub fn add(&mut self, outputs: &PackedOutputs) {
        #[cfg(target_arch = "arm")]
        for (w, o) in self.words.iter_mut().zip(outputs.0.as_chunks::<4>().0) {
            *w = max_bytes(*w, u32::from_le_bytes(*o));
        }
        #[cfg(not(target_arch = "arm"))]
        for (p, &o) in self.bytes.0.iter_mut().zip(&outputs.0) {
            *p = (*p).max(o);
        }
    }

    /// The pooled outputs as int8, into `out`.
    #[inline(always)]
    pub fn unpack(&self, out: &mut [i8]) {
        #[cfg(target_arch = "arm")]
        {
            let mut bytes = PackedOutputs::LEAST;
            for (b, w) in bytes.0.as_chunks_mut::<4>().0.iter_mut().zip(&self.words) {
                *b = w.to_le_bytes();
            }
            bytes.unpack(out);
        }
        #[cfg(not(target_arch = "arm"))]
        self.bytes.unpack(out);
    }
}

/// The bytewise unsigned maximum of two words, in word operations only (SWAR): per byte, the
/// low seven bits are compared by a subtraction that cannot borrow across bytes, and the top
/// bits decide where they differ. About three operations per byte against six or seven for a
/// byte's load, compare, select and store (the Cortex-M4F has the bytewise `usub8`/`sel`, but
/// only as intrinsics, which the core's `forbid(unsafe_code)` rules out).
#[inline(always)]
pub fn max_bytes(a: u32, b: u32) -> u32 {
    const HIGH: u32 = 0x8080_8080;
    // Per byte (a | 0x80) − (b & 0x7f) ∈ [1, 255]: its top bit is low7(a) ≥ low7(b).
    let low_ge = (a | HIGH).wrapping_sub(b & !HIGH);
    // a ≥ b: the top bit of a set and of b clear, or both equal and the low bits decide.
    let ge = ((a & !b) | (!(a ^ b) & low_ge)) & HIGH;
    let ones = ge >> 7;
    let mask = (ones << 8).wrapping_sub(ones);
    (a & mask) | (b & !mask)
}

/// One set of remembered slots: their quantised inputs and slot2's outputs for them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SlotSet {
    keys: [[i8; SLOT_FEATURES]; WAYS],
    outputs: [PackedOutputs; WAYS],
    /// Ways in use (filled in order from 0).
    filled: u8,
    /// The way the next miss replaces.
    next: u8,
}

impl SlotSet {
    /// A set that holds nothing (all zero bytes, so a `static` memo sits in `.bss`).
    pub const EMPTY: Self = Self {
        keys: [[0; SLOT_FEATURES]; WAYS],
        outputs: [PackedOutputs::LEAST; WAYS],
        filled: 0,
        next: 0,
    };
}

impl Default for SlotSet {
    fn default() -> Self {
        Self::EMPTY
    }
}

/// The memo over caller-provided sets (a controller's array, a host's boxed slice), emptied
/// when made.
#[derive(Debug)]
pub struct SlotCache<'a> {
    sets: &'a mut [SlotSet],
    /// Where a memo with no sets computes.
    scratch: PackedOutputs,
    looked_up: u32,
    computed: u32,
}

impl<'a> SlotCache<'a> {
    /// The memo over `sets`, all of them emptied first.
    pub fn new(sets: &'a mut [SlotSet]) -> Self {
        for s in sets.iter_mut() {
            (s.filled, s.next) = (0, 0);
        }
        Self {
            sets,
            scratch: PackedOutputs::LEAST,
            looked_up: 0,
            computed: 0,
        }
    }

    /// Slots looked up since the memo was made ([`Self::count_lookups`]), and of them those
    /// computed (not found).
    pub fn counts(&self) -> (u32, u32) {
        (self.looked_up, self.computed)
    }

    /// Counts `n` lookups: once per pass for all its slots, not once per slot, so that the
    /// count costs the deployed pass one addition.
    #[inline]
    pub fn count_lookups(&mut self, n: usize) {
        self.looked_up = self.looked_up.wrapping_add(n as u32);
    }

    /// How many slots it can hold.
    pub fn capacity(&self) -> usize {
        self.sets.len() * WAYS
    }

    /// slot2's outputs for the quantised slot `key`: the remembered ones, or those `compute`
    /// writes (then remembered in place of the oldest of the key's set, if the memo has any,
    /// and counted as computed; the caller counts the lookups, [`Self::count_lookups`]).
    #[inline]
    pub fn outputs(
        &mut self,
        key: [i8; SLOT_FEATURES],
        compute: impl FnOnce(&mut PackedOutputs),
    ) -> &PackedOutputs {
        let at = place(key, self.sets.len());
        let Some(set) = self.sets.get_mut(at) else {
            self.computed = self.computed.wrapping_add(1);
            compute(&mut self.scratch);
            return &self.scratch;
        };
        let filled = (set.filled as usize).min(WAYS);
        let found = set.keys[..filled].iter().position(|&k| k == key);
        let way = match found {
            Some(w) => w,
            None => {
                self.computed = self.computed.wrapping_add(1);
                let w = set.next as usize % WAYS;
                compute(&mut set.outputs[w]);
                set.keys[w] = key;
                set.next = ((w + 1) % WAYS) as u8;
                set.filled = filled.max(w + 1) as u8;
                w
            }
        };
        &set.outputs[way % WAYS]
    }
}

/// The set of `key` among `len`: the high half of `hash · len`, below `len` for any `len` (and
/// 0 for none, which `get_mut` then refuses).
#[inline(always)]
fn place(key: [i8; SLOT_FEATURES], len: usize) -> usize {
    let bits = u32::from_le_bytes(key.map(|b| b as u8));
    // Fibonacci hashing: the golden-ratio multiplier spreads neighbouring keys (vehicles one
    // quantisation step apart) over the whole table.
    let hash = bits.wrapping_mul(0x9E37_79B1);
    ((hash as u64 * len as u64) >> 32) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair of bytes in every lane, beside other lanes' values: the signed maximum of the
    /// outputs, and packing round-trips.
    #[test]
    fn the_word_maximum_is_the_maximum_of_each_output() {
        for a in 0..=255u8 {
            for b in 0..=255u8 {
                let (wa, wb) = (
                    u32::from_le_bytes([a, b, 0xff, a ^ 0x55]),
                    u32::from_le_bytes([b, a, 0x00, b ^ 0x55]),
                );
                let m = max_bytes(wa, wb).to_le_bytes();
                assert_eq!(m, [a.max(b), a.max(b), 0xff, (a ^ 0x55).max(b ^ 0x55)]);
            }
        }
        let outputs: [i8; SLOT_WIDTH] = core::array::from_fn(|c| (c as i8).wrapping_mul(37));
        let mut back = [0i8; SLOT_WIDTH];
        PackedOutputs::pack(&outputs).unpack(&mut back);
        assert_eq!(back, outputs);
        let other: [i8; SLOT_WIDTH] = core::array::from_fn(|c| (c as i8).wrapping_mul(-11));
        let mut pooled = Pool::new(&PackedOutputs::pack(&outputs));
        pooled.add(&PackedOutputs::pack(&other));
        pooled.unpack(&mut back);
        let expected: [i8; SLOT_WIDTH] = core::array::from_fn(|c| outputs[c].max(other[c]));
        assert_eq!(back, expected, "the signed maximum of each output");
    }

    #[test]
    fn a_remembered_slot_is_not_computed_again_and_a_new_memo_forgets() {
        let mut sets = [SlotSet::EMPTY; 8];
        let calls = core::cell::Cell::new(0);
        let key = [1, -2, 3, 0];
        let compute = |out: &mut PackedOutputs| {
            calls.set(calls.get() + 1);
            out.0[0] = 42;
        };
        let mut memo = SlotCache::new(&mut sets);
        assert_eq!(memo.capacity(), 8 * WAYS);
        assert_eq!(memo.outputs(key, compute).0[0], 42);
        assert_eq!(memo.outputs(key, compute).0[0], 42);
        assert_eq!(calls.get(), 1);
        memo.count_lookups(2);
        assert_eq!(memo.counts(), (2, 1));
        let mut memo = SlotCache::new(&mut sets);
        memo.outputs(key, compute);
        assert_eq!(calls.get(), 2, "a new memo starts empty");
    }

    #[test]
    fn a_set_keeps_its_last_four_vehicles_and_no_sets_keep_nothing() {
        // One set: every key shares it; the fifth vehicle replaces the first, and keys are
        // never confused.
        let mut sets = [SlotSet::EMPTY; 1];
        let mut memo = SlotCache::new(&mut sets);
        let fill = |v: u8| move |out: &mut PackedOutputs| out.0.fill(v);
        for k in 1..=5 {
            assert_eq!(memo.outputs([k, 0, 0, 0], fill(k as u8)).0[5], k as u8);
        }
        for k in 2..=5 {
            assert_eq!(
                memo.outputs([k, 0, 0, 0], fill(100)).0[5],
                k as u8,
                "vehicle {k} is kept"
            );
        }
        assert_eq!(
            memo.outputs([1, 0, 0, 0], fill(9)).0[5],
            9,
            "the oldest was replaced"
        );
        assert_eq!(
            memo.outputs([2, 0, 0, 0], fill(9)).0[5],
            9,
            "and then the next oldest"
        );
        let mut none = SlotCache::new(&mut []);
        assert_eq!(none.capacity(), 0);
        assert_eq!(none.outputs([1, 0, 0, 0], fill(4)).0[5], 4);
        assert_eq!(none.outputs([1, 0, 0, 0], fill(5)).0[5], 5);
        for len in [1usize, 3, 100, 1000] {
            for k in [[0i8; 4], [-128, 127, -1, 5], [127; 4], [-1; 4]] {
                assert!(place(k, len) < len);
            }
        }
    }
}
