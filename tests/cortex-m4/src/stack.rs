//! Stack high-water mark by painting: before the run, every word between the end of the
//! statics and the current stack pointer is filled with a pattern; afterwards the lowest word
//! no longer holding it marks the deepest the stack went.
//!
//! The one `unsafe` of the firmware: writing and reading RAM that no Rust object owns (the
//! unused stack). This is the measurement harness, not shipped code; the core and its
//! controller stay `forbid(unsafe_code)`.
#![allow(unsafe_code)]

const PAINT: u32 = 0xdead_beef;
/// Words left unpainted just below the stack pointer (the painting function's own frame).
const MARGIN: usize = 64;

unsafe extern "C" {
    /// End of `.bss`/`.uninit` (start of the unused RAM), from cortex-m-rt's `link.x`.
    static __sheap: u32;
    /// Initial stack pointer (top of RAM), from cortex-m-rt's `link.x`.
    static _stack_start: u32;
}

fn bounds() -> (usize, usize) {
    // Only the addresses of the linker symbols are taken, never their contents (safe).
    (
        &raw const __sheap as usize,
        &raw const _stack_start as usize,
    )
}

/// Paints the unused stack. Call once, early, from `main`.
#[inline(never)]
pub fn paint() {
    let (lo, _) = bounds();
    let sp = cortex_m::register::msp::read() as usize - 4 * MARGIN;
    let mut a = (lo + 3) & !3;
    while a < sp {
        // SAFETY: `a` is word-aligned and lies between the end of every static and the live
        // stack (below the stack pointer minus a margin): RAM no object occupies.
        unsafe { (a as *mut u32).write_volatile(PAINT) };
        a += 4;
    }
}

/// Deepest stack use since [`paint`], in bytes from the top of RAM.
pub fn high_water() -> usize {
    let (lo, top) = bounds();
    let mut a = (lo + 3) & !3;
    while a < top {
        // SAFETY: word-aligned address inside RAM between the end of statics and the top.
        if unsafe { (a as *const u32).read_volatile() } != PAINT {
            break;
        }
        a += 4;
    }
    top - a
}

/// RAM between the end of the statics and the top: the most the stack may use.
pub fn available() -> usize {
    let (lo, top) = bounds();
    top - lo
}
