//! zerodrive on an emulated Cortex-M4F (QEMU `mps2-an386`): the deployed
//! [`PaperController`](zerodrive_core::controller::PaperController) in a `static` — or, when
//! the log was recorded with `--nodes compact`, the
//! [`CompactPaperController`](zerodrive_core::controller::CompactPaperController) with all of
//! RAM limited to 512 KiB (the build script writes the memory map) — fed a HIL log recorded on
//! the host frame by frame.
//!
//! For every frame it runs the belief update and the decision exactly as the host's `zerodrive
//! ecu` does, compares the decision bit for bit with the recorded one (action, π and root value
//! by their bits, visits, iterations, nodes — or the same refusal message), and counts the
//! instructions of each part. Then it runs the host's constructed worst cases (all 20 vehicles in
//! sensor range, lane changes everywhere, a degenerate belief), one int8 forward pass and one G
//! step on the densest scene and on a typical replayed frame, and reports the stack high-water
//! mark. It exits non-zero (semihosting) on any mismatch.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod clock;
mod stack;

use core::fmt::Write as _;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use heapless::{String, Vec};
#[cfg(compact_nodes)]
use zerodrive_core::controller::CompactPaperController as Deployed;
#[cfg(not(compact_nodes))]
use zerodrive_core::controller::PaperController as Deployed;
use zerodrive_core::controller::Setup;
use zerodrive_core::network::Features;
use zerodrive_core::network::baked;
use zerodrive_core::observation::{Observation, ObservedVehicle};
use zerodrive_core::params::DriverParams;
use zerodrive_core::scene::{Drivers, N_MAX};
use zerodrive_core::search::{Budget, Decision, NoClock};
use zerodrive_core::{AccState, Action, Error, GenerativeModel, Rng, VehicleState};

use clock::Counter;

/// One observation as recorded.
pub struct Obs {
    ego: VehicleState,
    acc: AccState,
    vehicles: &'static [ObservedVehicle],
}

/// What the host's planner answered for a frame.
pub enum Expected {
    /// A decision, floats by their bits.
    Decision {
        action: u8,
        policy: [u32; 5],
        visits: [u32; 5],
        root_value: u32,
        iterations: u32,
        nodes_used: u32,
    },
    /// The planner refused the frame with this message.
    Refused(&'static str),
}

/// One frame of the log.
pub struct Frame {
    episode: u64,
    step: u32,
    planner_seed: u64,
    obs: Obs,
    expected: Expected,
}

/// A constructed worst case: a short drive of observations.
pub struct WorstCase {
    class: &'static str,
    steps: &'static [Obs],
}

mod log {
    use super::{Expected, Frame, Obs, WorstCase};
    use zerodrive_core::controller::EvaluatorKind;
    use zerodrive_core::observation::ObservedVehicle;
    use zerodrive_core::search::SearchConfig;
    use zerodrive_core::{AccState, Case, Preset, VehicleState};
    include!(concat!(env!("OUT_DIR"), "/frames.rs"));
}

const MAX_FRAMES: usize = 256;
type Msg = String<160>;

fn message(e: Error) -> Msg {
    let mut s = Msg::new();
    let _ = write!(s, "{e}");
    s
}

/// Frame `sequence` of a drive (numbered as the ECU numbers them: by step).
fn observation(o: &Obs, sequence: u32) -> Result<Observation, Error> {
    Observation::new(o.ego, o.acc, o.vehicles).map(|obs| obs.with_sequence(sequence))
}

/// Why a frame's decision differs from the recording, if it does.
fn compare(expected: &Expected, got: &Result<Decision, Msg>) -> Option<&'static str> {
    match (expected, got) {
        (
            Expected::Decision {
                action,
                policy,
                visits,
                root_value,
                iterations,
                nodes_used,
            },
            Ok(d),
        ) => {
            if d.action.index() as u8 != *action {
                Some("action")
            } else if d.policy.map(f32::to_bits) != *policy {
                Some("policy bits")
            } else if d.visits != *visits {
                Some("visits")
            } else if d.root_value.to_bits() != *root_value {
                Some("root value bits")
            } else if d.iterations != *iterations {
                Some("iterations")
            } else if d.nodes_used as u32 != *nodes_used {
                Some("nodes used")
            } else {
                None
            }
        }
        (Expected::Refused(m), Err(g)) if *m == g.as_str() => None,
        (Expected::Refused(_), _) => Some("recorded a refusal, got a decision or another message"),
        (Expected::Decision { .. }, Err(_)) => Some("recorded a decision, got a refusal"),
    }
}

fn median_max(xs: &mut [u64]) -> (u64, u64) {
    xs.sort_unstable();
    match xs.len() {
        0 => (0, 0),
        n => (xs[n / 2], xs[n - 1]),
    }
}

fn mi(x: u64) -> MiFmt {
    MiFmt(x)
}

/// Instructions in millions with one decimal.
struct MiFmt(u64);
impl core::fmt::Display for MiFmt {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let tenths = (self.0 + 50_000) / 100_000;
        write!(f, "{}.{} M", tenths / 10, tenths % 10)
    }
}

/// The 0.75 s step.
const STEP_MS: u64 = 750;

/// Time of `instructions` at one cycle per instruction on a 168 MHz Cortex-M4 and a 300 MHz
/// Cortex-M7, against the step — a lower bound (real cores need more cycles than instructions).
struct Bound(u64);
impl core::fmt::Display for Bound {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let ms = |mhz: u64| self.0 / (mhz * 1000);
        write!(
            f,
            ">= {} ms at 168 MHz, >= {} ms at 300 MHz (step {} ms)",
            ms(168),
            ms(300),
            STEP_MS
        )
    }
}

#[entry]
fn main() -> ! {
    // All zero bytes: in `.bss`, costs no flash.
    static mut CONTROLLER: Deployed = Deployed::new();
    // The per-frame counts live in statics too, so that the stack measured is the decision's.
    static mut SAMPLES: [Vec<u64, MAX_FRAMES>; 4] = [const { Vec::new() }; 4];
    let controller: &'static mut Deployed = CONTROLLER;
    let [observe_i, decide_i, total_i, per_iter] = SAMPLES;

    stack::paint();
    let counter = match cortex_m::Peripherals::take() {
        Some(p) => Counter::start(p.SYST),
        None => finish(false),
    };
    hprintln!("zerodrive on Cortex-M4F (QEMU mps2-an386, -icount)");
    hprintln!("log: {}", log::LOG_DESCRIPTION);
    hprintln!(
        "SysTick calibration: {} ticks per million instructions",
        counter.ticks_per_million()
    );

    let setup = Setup {
        model: GenerativeModel::preset(log::PRESET, log::CASE),
        network: log::NETWORK,
        search: log::SEARCH,
        ..Setup::deployed(log::CASE, 0)
    };
    if let Err(e) = controller.configure(setup) {
        hprintln!("configure failed: {}", e);
        finish(false);
    }

    // Replay, frame by frame, as `zerodrive ecu` does.
    let mut mismatches = 0usize;
    for (k, f) in log::FRAMES.iter().enumerate() {
        if f.step == 0 && controller.reseed(f.planner_seed).is_err() {
            finish(false);
        }
        let t0 = counter.now();
        let observed = observation(&f.obs, f.step).and_then(|o| controller.observe(&o));
        let t1 = counter.now();
        let got = observed
            .and_then(|()| controller.decide(Budget::iterations(log::ITERATIONS), &NoClock))
            .map_err(message);
        let t2 = counter.now();
        if let Some(why) = compare(&f.expected, &got) {
            mismatches += 1;
            hprintln!(
                "MISMATCH frame {} (episode {}, step {}): {}",
                k + 1,
                f.episode,
                f.step,
                why
            );
        }
        if let Ok(d) = &got {
            let _ = observe_i.push(t1 - t0);
            let _ = decide_i.push(t2 - t1);
            let _ = total_i.push(t2 - t0);
            let _ = per_iter.push((t2 - t1) / d.iterations.max(1) as u64);
        }
    }
    let frames = log::FRAMES.len();
    hprintln!(
        "replayed {} frames: {} bit-identical, {} mismatches",
        frames,
        frames - mismatches,
        mismatches
    );
    hprintln!(
        "instructions per frame over the {} decided frames (median / max):",
        decide_i.len()
    );
    let (a, b) = median_max(observe_i);
    hprintln!("  belief update            {:>10} / {:>10}", mi(a), mi(b));
    let (a, b) = median_max(decide_i);
    hprintln!(
        "  search (n = {:>4})        {:>10} / {:>10}",
        log::ITERATIONS,
        mi(a),
        mi(b)
    );
    let (a, b) = median_max(total_i);
    hprintln!("  decision (update+search) {:>10} / {:>10}", mi(a), mi(b));
    hprintln!(
        "    at one cycle per instruction (a lower bound): {}",
        Bound(b)
    );
    let (a, b) = median_max(per_iter);
    hprintln!(
        "  per iteration            {:>10} / {:>10} instructions",
        a,
        b
    );

    // The constructed worst cases: the last step of each drive is the one measured.
    hprintln!(
        "constructed worst cases ({} case, n = {}), last step of each drive:",
        log::CASE.name(),
        log::ITERATIONS
    );
    for w in log::WORST.iter() {
        let _ = controller.reseed(1);
        let (mut update, mut search, mut iters) = (0, 0, 0u32);
        for (k, s) in w.steps.iter().enumerate() {
            let Ok(o) = observation(s, k as u32) else {
                hprintln!("  {}: invalid observation", w.class);
                finish(false);
            };
            let t0 = counter.now();
            let ok = controller.observe(&o).is_ok();
            let t1 = counter.now();
            if k + 1 == w.steps.len() && ok {
                update = t1 - t0;
                if let Ok(d) = controller.decide(Budget::iterations(log::ITERATIONS), &NoClock) {
                    search = counter.now() - t1;
                    iters = d.iterations;
                }
            }
        }
        hprintln!(
            "  {:<18} {:>2} vehicles: update {:>9}, search {:>9}, decision {:>9}, {} per iteration",
            w.class,
            w.steps.last().map_or(0, |s| s.vehicles.len()),
            mi(update),
            mi(search),
            mi(update + search),
            search / iters.max(1) as u64
        );
        hprintln!(
            "    at one cycle per instruction (a lower bound): {}",
            Bound(update + search)
        );
    }

    // One int8 forward pass and one G step on the densest scene (first: scripts/trace-m4.sh
    // traces the first forward pass after this line), then on a typical replayed frame (the
    // drive's median number of vehicles within the log), averaged over repeats.
    if let Some(last) = log::WORST.first().and_then(|w| w.steps.last()) {
        probe_scene(&counter, "densest scene", last);
    }
    // The median by a histogram of the counts (at most N_MAX vehicles): no sort linked in.
    let mut histogram = [0usize; N_MAX + 1];
    for f in log::FRAMES.iter() {
        if let Some(h) = histogram.get_mut(f.obs.vehicles.len()) {
            *h += 1;
        }
    }
    let mut below = 0;
    let median = histogram.iter().position(|&h| {
        below += h;
        2 * below > log::FRAMES.len()
    });
    if let Some(f) = median.and_then(|m| log::FRAMES.iter().find(|f| f.obs.vehicles.len() == m)) {
        probe_scene(&counter, "typical replayed frame", &f.obs);
    }

    hprintln!(
        "stack high-water mark: {} bytes, the firmware's frames included (of {} free above the statics)",
        stack::high_water(),
        stack::available()
    );
    #[cfg(not(compact_nodes))]
    let (name, node) = (
        "PaperController",
        core::mem::size_of::<zerodrive_core::search::Node<zerodrive_core::Scene>>(),
    );
    #[cfg(compact_nodes)]
    let (name, node) = (
        "CompactPaperController",
        core::mem::size_of::<zerodrive_core::search::Node<zerodrive_core::search::CompactScene>>(),
    );
    hprintln!(
        "controller ({}): {} bytes, a static in .bss: tree node {} B x 2001, filter {} B",
        name,
        core::mem::size_of::<Deployed>(),
        node,
        core::mem::size_of::<zerodrive_core::belief::PaperFilter>()
    );
    if log::FRAMES.len() > MAX_FRAMES {
        hprintln!(
            "note: the counts above are over the first {} of {} frames",
            MAX_FRAMES,
            log::FRAMES.len()
        );
    }
    finish(mismatches == 0)
}

fn finish(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    #[allow(clippy::empty_loop)]
    loop {}
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("panic: {}", info);
    finish(false)
}

/// One int8 forward pass (as the search's evaluator runs it, the padding precomputed) and one
/// step of the generative model with normal drivers on the scene of `obs`, each averaged over
/// repeats, printed as instructions.
fn probe_scene(counter: &Counter, what: &str, obs: &Obs) {
    let model = GenerativeModel::preset(log::PRESET, log::CASE);
    let Ok(scene) = observation(obs, 0).and_then(|o| o.to_scene(model.params())) else {
        return;
    };
    let net = baked::i8_network(log::PRESET, log::CASE);
    let features = Features::of(&scene, model.params(), log::CASE);
    let padding = net.padding();
    const REPEATS: u64 = 50;
    let t0 = counter.now();
    let mut sink = 0.0f32;
    for _ in 0..REPEATS {
        sink += core::hint::black_box(net)
            .forward_padded(core::hint::black_box(&features), padding.as_ref())
            .value_logit;
    }
    let t1 = counter.now();
    let f0 = counter.now();
    for _ in 0..REPEATS {
        sink += Features::of(core::hint::black_box(&scene), model.params(), log::CASE).ego[0];
    }
    let f1 = counter.now();
    core::hint::black_box(sink);
    hprintln!(
        "one int8 forward pass, {} cars ({}): {} instructions (features: {})",
        scene.others.len(),
        what,
        (t1 - t0) / REPEATS,
        (f1 - f0) / REPEATS
    );
    // What an expansion costs besides the network, minus the scene copy it starts from.
    let mut drivers = Drivers::default();
    for _ in 0..scene.others.len() {
        let _ = drivers.push(DriverParams::NORMAL);
    }
    let mut rng = Rng::from_seed(3);
    let g0 = counter.now();
    for _ in 0..REPEATS {
        let mut s = core::hint::black_box(&scene).clone();
        let t = model.step_unchecked(&mut s, &drivers, Action::Keep, &mut rng);
        sink += t.reward + s.ego.x;
    }
    let g1 = counter.now();
    for _ in 0..REPEATS {
        let s = core::hint::black_box(&scene).clone();
        sink += core::hint::black_box(&s).ego.x;
    }
    let g2 = counter.now();
    core::hint::black_box(sink);
    hprintln!(
        "one G step, {} cars ({}): {} instructions",
        scene.others.len(),
        what,
        ((g1 - g0).saturating_sub(g2 - g1)) / REPEATS
    );
}
