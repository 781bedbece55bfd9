//! Instruction counting under QEMU: with `-icount shift=N` virtual time advances a fixed 2^N ns per
//! instruction, and SysTick counts the core clock in virtual time — so SysTick ticks are a fixed
//! multiple of instructions executed. A wrap counter in the SysTick exception extends its 24 bits,
//! and [`Counter::calibrate`] measures the ticks-per-instruction ratio against
//! `cortex_m::asm::delay`, whose loop runs a known number of instructions.
//!
//! (DWT CYCCNT reads 0 under QEMU, and semihosting's clocks measure host wall time: neither
//! counts.) On real silicon the same code counts core cycles, which is what a deadline needs.

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::exception;
use zerodrive_core::search::Clock;

const RELOAD: u32 = 0x00ff_ffff;
static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// `cortex_m::asm::delay(c)` (cortex-m 0.7.10) runs `c + 1` iterations of the two-instruction
/// loop `subs; bne`; the difference of two delays is therefore exactly `2·(c_long − c_short)`
/// instructions.
const CAL_LONG: u32 = 20_000_000;
const CAL_SHORT: u32 = 2_000_000;
const CAL_INSTRUCTIONS: u64 = 2 * (CAL_LONG - CAL_SHORT) as u64;

/// A SysTick-based counter of instructions (under QEMU `-icount`).
pub struct Counter {
    /// Ticks measured over the calibration's `CAL_INSTRUCTIONS` instructions.
    cal_ticks: u64,
}

impl Counter {
    /// Starts SysTick on the core clock with the largest reload and its wrap interrupt, then
    /// calibrates.
    pub fn start(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
        // SysTick reads 0 until its first reload after enabling.
        while SYST::get_current() == 0 {}
        let mut c = Counter { cal_ticks: 1 };
        c.cal_ticks = c.calibrate();
        c
    }

    fn calibrate(&self) -> u64 {
        let t0 = self.ticks();
        cortex_m::asm::delay(CAL_SHORT);
        let t1 = self.ticks();
        cortex_m::asm::delay(CAL_LONG);
        let t2 = self.ticks();
        // Both measurements carry the same call overhead, which cancels in the difference.
        ((t2 - t1).saturating_sub(t1 - t0)).max(1)
    }

    /// Raw SysTick ticks since start (monotonic).
    pub fn ticks(&self) -> u64 {
        loop {
            let w = WRAPS.load(Ordering::Acquire);
            let v = SYST::get_current();
            if WRAPS.load(Ordering::Acquire) == w {
                return w as u64 * (RELOAD as u64 + 1) + (RELOAD - v) as u64;
            }
        }
    }

    /// Ticks per million instructions (the calibration, for the report).
    pub fn ticks_per_million(&self) -> u64 {
        self.cal_ticks * 1_000_000 / CAL_INSTRUCTIONS
    }

    /// Instructions in `ticks` SysTick ticks.
    pub fn instructions(&self, ticks: u64) -> u64 {
        ((ticks as u128 * CAL_INSTRUCTIONS as u128) / self.cal_ticks as u128) as u64
    }

    /// Instructions executed since start.
    pub fn now(&self) -> u64 {
        self.instructions(self.ticks())
    }
}

/// The counter as the search's clock (instructions since start): a deadline in instructions.
impl Clock for Counter {
    fn now(&self) -> u64 {
        Counter::now(self)
    }
}
