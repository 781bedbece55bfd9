//! A memo of the slot layers. What the two per-slot layers (slot1, slot2 and slot2's ReLU
//! requantisation) make of one vehicle slot depends on nothing but the slot's four int8 inputs,
//! and within one decision the search evaluates the same quantised vehicle many times: a slot
//! input is quantised in steps of ≈ 1.9 m and ≈ 0.11 m/s (the `authors` networks), coarser than
//! what one step moves most vehicles relative to the ego, so the 2000 network calls of a
//! decision see a few hundred distinct vehicles, not 2000 × 12 (measured on the validation seed
//! 8000: 7–10 % of the slots of a decision on `authors`, 24 % on `paper-text`, are distinct).
//!
//! [`QuantizedNetwork::forward_cached`](super::int8::QuantizedNetwork::forward_cached) looks a
//! slot up here before computing it. The memo holds slot2's int8 outputs, not its 32-bit sums:
//! the max-pool over slots commutes with the requantisation (it is non-decreasing), so pooling
//! the outputs gives the same bits as requantising the pooled sums, and an entry is 37 bytes.
//! A memo of a pure function changes no bit, whatever it holds; it is emptied at the start of
//! every decision ([`SlotCache::new`]) so that no entry outlives the network it was made with.
//!
//! Direct-mapped: a key has one place (Fibonacci hashing, the high bits of the product by the
//! capacity), and a miss overwrites it. Any capacity works, 0 included (nothing is kept).

use super::layers::{SLOT_FEATURES, SLOT_WIDTH};

/// One remembered slot: its quantised inputs and slot2's int8 outputs for them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SlotEntry {
    outputs: [i8; SLOT_WIDTH],
    key: [i8; SLOT_FEATURES],
    full: bool,
}

impl SlotEntry {
    /// An entry that holds nothing (all zero bytes, so a `static` memo sits in `.bss`).
    pub const EMPTY: Self = Self {
        outputs: [0; SLOT_WIDTH],
        key: [0; SLOT_FEATURES],
        full: false,
    };
}

impl Default for SlotEntry {
    fn default() -> Self {
        Self::EMPTY
    }
}

/// The memo over caller-provided entries (a controller's array, a host's boxed slice), emptied
/// when made.
#[derive(Debug)]
pub struct SlotCache<'a> {
    entries: &'a mut [SlotEntry],
}

impl<'a> SlotCache<'a> {
    /// The memo over `entries`, all of them emptied first.
    pub fn new(entries: &'a mut [SlotEntry]) -> Self {
        for e in entries.iter_mut() {
            e.full = false;
        }
        Self { entries }
    }

    /// How many slots it can hold.
    pub fn capacity(&self) -> usize {
        self.entries.len()
    }

    /// slot2's outputs for the quantised slot `key`: the remembered ones, or those `compute`
    /// writes (then remembered in the key's place, if the memo has any).
    #[inline]
    pub fn outputs(
        &mut self,
        key: [i8; SLOT_FEATURES],
        compute: impl FnOnce(&mut [i8; SLOT_WIDTH]),
    ) -> [i8; SLOT_WIDTH] {
        let Some(e) = self.entries.get_mut(place(key, self.entries.len())) else {
            let mut out = [0; SLOT_WIDTH];
            compute(&mut out);
            return out;
        };
        if !(e.full && e.key == key) {
            compute(&mut e.outputs);
            e.key = key;
            e.full = true;
        }
        e.outputs
    }
}

/// The place of `key` among `len` entries: the high half of `hash · len`, below `len` for any
/// `len` (and 0 for none, which `get_mut` then refuses).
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
        let mut entries = [SlotEntry::EMPTY; 8];
        let calls = core::cell::Cell::new(0);
        let key = [1, -2, 3, 0];
        let compute = |out: &mut [i8; SLOT_WIDTH]| {
            calls.set(calls.get() + 1);
            out[0] = 42;
        };
        let mut memo = SlotCache::new(&mut entries);
        assert_eq!(memo.outputs(key, compute)[0], 42);
        assert_eq!(memo.outputs(key, compute)[0], 42);
        assert_eq!(calls.get(), 1);
        let mut memo = SlotCache::new(&mut entries);
        memo.outputs(key, compute);
        assert_eq!(calls.get(), 2, "a new memo starts empty");
    }

    #[test]
    fn keys_that_share_a_place_are_told_apart_and_no_capacity_keeps_nothing() {
        // Every key has a place below the capacity; two keys in one place overwrite each other
        // and are never confused.
        let mut entries = [SlotEntry::EMPTY; 1];
        let mut memo = SlotCache::new(&mut entries);
        let fill = |v: i8| move |out: &mut [i8; SLOT_WIDTH]| out.fill(v);
        assert_eq!(memo.outputs([1, 0, 0, 0], fill(1))[5], 1);
        assert_eq!(memo.outputs([2, 0, 0, 0], fill(2))[5], 2);
        assert_eq!(memo.outputs([1, 0, 0, 0], fill(3))[5], 3);
        let mut none = SlotCache::new(&mut []);
        assert_eq!(none.capacity(), 0);
        assert_eq!(none.outputs([1, 0, 0, 0], fill(4))[5], 4);
        assert_eq!(none.outputs([1, 0, 0, 0], fill(5))[5], 5);
        for len in [1usize, 3, 100, 4096] {
            for k in [[0i8; 4], [-128, 127, -1, 5], [127; 4], [-1; 4]] {
                assert!(place(k, len) < len);
            }
        }
    }
}
