//! A memo of the slot layers. What the two per-slot layers (slot1, slot2 and slot2's ReLU
//! requantisation) make of one vehicle slot depends on nothing but the slot's four int8 inputs,
//! and within one decision the search evaluates the same quantised vehicle many times: a slot
//! input is quantised in steps of ≈ 1.9 m and ≈ 0.11 m/s (the `authors` networks), coarser than
//! what one step moves most vehicles relative to the ego, so the 2000 network calls of a
//! decision see far fewer distinct vehicles than slots (measured on the validation seed 8000,
//! one episode of MCTS/NN: 9.5 % of a decision's slots are distinct in the `authors` exit case,
//! 24 % on `paper-text`; 25 % on the constructed full-sensor-range scene).
//!
//! [`QuantizedNetwork::forward_cached`](super::int8::QuantizedNetwork::forward_cached) looks a
//! slot up here before computing it. The memo holds slot2's int8 outputs, not its 32-bit sums:
//! the max-pool over slots commutes with the requantisation (it is non-decreasing), so pooling
//! the outputs gives the same bits as requantising the pooled sums, and a vehicle takes 36
//! bytes. A memo of a pure function changes no bit, whatever it holds; it is emptied at the
//! start of every decision ([`SlotCache::new`]) so that no entry outlives the network it was
//! made with.
//!
//! Organisation: sets of [`WAYS`] vehicles; a key has one set (Fibonacci hashing, the high
//! bits of the product by the number of sets, so any number of sets works, none included), and
//! a miss replaces the set's oldest vehicle (round robin). Replayed on the key streams of the
//! runs above, 4096 vehicles in sets of four find 53–89 % of the slots, against 44–79 % for the
//! same number direct-mapped and 75–91 % for a memo that forgets nothing.

use super::layers::{SLOT_FEATURES, SLOT_WIDTH};

/// Vehicles per set.
pub const WAYS: usize = 4;

/// One set of remembered slots: their quantised inputs and slot2's int8 outputs for them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SlotSet {
    keys: [[i8; SLOT_FEATURES]; WAYS],
    outputs: [[i8; SLOT_WIDTH]; WAYS],
    /// Ways in use (filled in order from 0).
    filled: u8,
    /// The way the next miss replaces.
    next: u8,
}

impl SlotSet {
    /// A set that holds nothing (all zero bytes, so a `static` memo sits in `.bss`).
    pub const EMPTY: Self = Self {
        keys: [[0; SLOT_FEATURES]; WAYS],
        outputs: [[0; SLOT_WIDTH]; WAYS],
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
    scratch: [i8; SLOT_WIDTH],
}

impl<'a> SlotCache<'a> {
    /// The memo over `sets`, all of them emptied first.
    pub fn new(sets: &'a mut [SlotSet]) -> Self {
        for s in sets.iter_mut() {
            (s.filled, s.next) = (0, 0);
        }
        Self {
            sets,
            scratch: [0; SLOT_WIDTH],
        }
    }

    /// How many slots it can hold.
    pub fn capacity(&self) -> usize {
        self.sets.len() * WAYS
    }

    /// slot2's outputs for the quantised slot `key`: the remembered ones, or those `compute`
    /// writes (then remembered in place of the oldest of the key's set, if the memo has any).
    #[inline]
    pub fn outputs(
        &mut self,
        key: [i8; SLOT_FEATURES],
        compute: impl FnOnce(&mut [i8; SLOT_WIDTH]),
    ) -> &[i8; SLOT_WIDTH] {
        let at = place(key, self.sets.len());
        let Some(set) = self.sets.get_mut(at) else {
            compute(&mut self.scratch);
            return &self.scratch;
        };
        let filled = (set.filled as usize).min(WAYS);
        let found = set.keys[..filled].iter().position(|&k| k == key);
        let way = match found {
            Some(w) => w,
            None => {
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

    #[test]
    fn a_remembered_slot_is_not_computed_again_and_a_new_memo_forgets() {
        let mut sets = [SlotSet::EMPTY; 8];
        let calls = core::cell::Cell::new(0);
        let key = [1, -2, 3, 0];
        let compute = |out: &mut [i8; SLOT_WIDTH]| {
            calls.set(calls.get() + 1);
            out[0] = 42;
        };
        let mut memo = SlotCache::new(&mut sets);
        assert_eq!(memo.capacity(), 8 * WAYS);
        assert_eq!(memo.outputs(key, compute)[0], 42);
        assert_eq!(memo.outputs(key, compute)[0], 42);
        assert_eq!(calls.get(), 1);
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
        let fill = |v: i8| move |out: &mut [i8; SLOT_WIDTH]| out.fill(v);
        for k in 1..=5 {
            assert_eq!(memo.outputs([k, 0, 0, 0], fill(k))[5], k);
        }
        for k in 2..=5 {
            assert_eq!(
                memo.outputs([k, 0, 0, 0], fill(100))[5],
                k,
                "vehicle {k} is kept"
            );
        }
        assert_eq!(
            memo.outputs([1, 0, 0, 0], fill(9))[5],
            9,
            "the oldest was replaced"
        );
        assert_eq!(
            memo.outputs([2, 0, 0, 0], fill(9))[5],
            9,
            "and then the next oldest"
        );
        let mut none = SlotCache::new(&mut []);
        assert_eq!(none.capacity(), 0);
        assert_eq!(none.outputs([1, 0, 0, 0], fill(4))[5], 4);
        assert_eq!(none.outputs([1, 0, 0, 0], fill(5))[5], 5);
        for len in [1usize, 3, 100, 1000] {
            for k in [[0i8; 4], [-128, 127, -1, 5], [127; 4], [-1; 4]] {
                assert!(place(k, len) < len);
            }
        }
    }
}
