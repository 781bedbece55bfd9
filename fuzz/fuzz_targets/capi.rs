//! The C ABI driven from Rust with arbitrary calls: observations as raw bytes (every bit
//! pattern), budgets, deadlines, status codes, init/release of caller and static planners.
//! Every call returns a status; none panics or touches memory it was not given.
#![no_main]

use std::alloc::{Layout, alloc_zeroed, dealloc};

use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;
use zerodrive_capi::*;

#[derive(Arbitrary, Debug)]
enum Call {
    Init {
        case: u8,
        seed: u64,
    },
    InitStatic {
        case: u8,
        seed: u64,
    },
    ReleaseStatic,
    Observe {
        on_static: bool,
        bytes: Vec<u8>,
    },
    Decide {
        on_static: bool,
        iterations: u16,
        deadline: Option<u64>,
    },
    Message(i32),
}

extern "C" fn clock(context: *mut core::ffi::c_void) -> u64 {
    // SAFETY: the context is the address of a live `u64` counter (see below).
    let t = unsafe { &mut *context.cast::<u64>() };
    *t += 1;
    *t
}

fuzz_target!(|calls: Vec<Call>| {
    let layout = Layout::from_size_align(zd_planner_size(), zd_planner_align()).unwrap();
    // SAFETY: non-zero size; freed below.
    let memory = unsafe { alloc_zeroed(layout) };
    let mut own: *mut ZdPlanner = std::ptr::null_mut();
    let mut stat: *mut ZdPlanner = std::ptr::null_mut();
    let mut ticks = 0u64;
    for call in calls.iter().take(16) {
        // SAFETY: every pointer handed over is null, a live local, or the planner memory above.
        unsafe {
            match call {
                Call::Init { case, seed } => {
                    let _ = zd_planner_init(memory.cast(), layout.size(), *case, *seed, &mut own);
                }
                Call::InitStatic { case, seed } => {
                    let _ = zd_planner_init_static(*case, *seed, &mut stat);
                }
                Call::ReleaseStatic => {
                    let _ = zd_planner_release_static();
                }
                Call::Observe { on_static, bytes } => {
                    let mut o = std::mem::MaybeUninit::<ZdObservation>::zeroed();
                    let n = bytes.len().min(size_of::<ZdObservation>());
                    std::ptr::copy_nonoverlapping(bytes.as_ptr(), o.as_mut_ptr().cast::<u8>(), n);
                    // Every bit pattern is a valid ZdObservation (integers and floats only).
                    let o = o.assume_init();
                    let p = if *on_static { stat } else { own };
                    let _ = zd_observe(p, &o);
                }
                Call::Decide {
                    on_static,
                    iterations,
                    deadline,
                } => {
                    let p = if *on_static { stat } else { own };
                    let mut d = ZdDecision::default();
                    let (f, t): (ZdClockFn, u64) = match deadline {
                        Some(t) => (Some(clock), *t % 64),
                        None => (None, 0),
                    };
                    let ctx = (&raw mut ticks).cast();
                    let s = zd_decide(p, (*iterations % 80) as u32, t, f, ctx, &mut d);
                    if s == ZdStatus::Ok {
                        assert!(d.action < 5 && d.root_value.is_finite() && d.reserved == [0, 0]);
                    }
                }
                Call::Message(c) => {
                    assert!(!zd_status_message(*c).is_null());
                }
            }
        }
    }
    let _ = zd_planner_release_static();
    // SAFETY: allocated above with this layout.
    unsafe { dealloc(memory, layout) };
});
