//! `zerodrive footprint`: the memory an ECU must reserve for the planner at the paper's
//! parameters — RAM of the planner (tree arena, particle filter, the rest), flash of the baked
//! network constants, and the stack one worst-case decision needs.
//!
//! RAM and flash are `size_of` of the core's types: what a `static` of them occupies.
//!
//! The stack is *measured*, without `unsafe` and without instrumenting the core: the command
//! re-runs itself as a child process (`--probe-stack K`) that performs one worst-case decision —
//! four belief updates on the full-sensor-range scene and a 2000-iteration MCTS/NN search, int8 —
//! on a thread of 256 KiB, *below* a pad of `K` recursive 1 KiB frames, and exits 0 if it
//! completed (an overflow hits the guard page and kills the child). A bisection finds the deepest
//! pad that still lets the decision complete; what was left below it (256 KiB minus the pad's
//! depth, measured from the addresses of locals) bounds the decision's stack use from above, to
//! about 1 KiB. (Simply shrinking the thread stack would not work: the platform rounds small
//! stacks up to its minimum, 16 KiB on Linux.) The planner lives on the heap, moved into the
//! thread, so only the decision's own frames are on the probed stack.

use crate::Result;
use serde::Serialize;
use zerodrive_core::Case;
use zerodrive_core::belief::PaperFilter;
use zerodrive_core::controller::{CompactPaperController, PaperController, SLOT_CACHE_SETS, Setup};
use zerodrive_core::network::NetworkWeights;
use zerodrive_core::network::int8::QuantizedNetwork;
use zerodrive_core::network::slot_cache::{SlotSet, WAYS};
use zerodrive_core::scene::Scene;
use zerodrive_core::search::{Budget, CompactScene, NoClock, Node};

use crate::agents::host_controller;
use crate::worst_case::constructed;

/// What `zerodrive footprint` reports (bytes).
#[derive(Clone, Debug, Serialize)]
pub struct Footprint {
    /// `size_of::<PaperController>()`: n = 2000 (2001 nodes), M = 500, N_max = 20.
    pub planner_ram: usize,
    /// The tree arena's share.
    pub tree_ram: usize,
    /// One tree node.
    pub node: usize,
    /// The particle filter's share.
    pub filter_ram: usize,
    /// The slot memo's share ([`SLOT_CACHE_SETS`] sets of [`WAYS`] vehicles).
    pub slot_memo_ram: usize,
    /// Everything else (configuration, random state, seed).
    pub other_ram: usize,
    /// The 1 MiB target.
    pub ram_target: usize,
    /// `size_of::<CompactPaperController>()`: the same capacities with compact nodes.
    pub compact_planner_ram: usize,
    /// One compact tree node.
    pub compact_node: usize,
    /// The compact controller's 512 KiB target (M8).
    pub compact_ram_target: usize,
    /// f32 constants of one case.
    pub f32_constants: usize,
    /// int8 constants of one case.
    pub i8_constants: usize,
    /// Flash of both cases in both forms.
    pub flash_total: usize,
    /// Measured upper bound of one worst-case decision's stack use (about 1 KiB resolution).
    pub stack_high_water: Option<usize>,
}

/// The sizes, and the stack probe when `probe` is given (the path of this executable).
pub fn measure(probe: Option<&std::path::Path>) -> Result<Footprint> {
    let node = std::mem::size_of::<Node<Scene>>();
    let tree = node * 2001;
    let filter = std::mem::size_of::<PaperFilter>();
    let planner = std::mem::size_of::<PaperController>();
    let memo = std::mem::size_of::<[SlotSet; SLOT_CACHE_SETS]>();
    let f32c = std::mem::size_of::<NetworkWeights>();
    let i8c = std::mem::size_of::<QuantizedNetwork>();
    let stack = match probe {
        Some(exe) => Some(bisect_stack(exe)?),
        None => None,
    };
    Ok(Footprint {
        planner_ram: planner,
        tree_ram: tree,
        node,
        filter_ram: filter,
        slot_memo_ram: memo,
        other_ram: planner.saturating_sub(tree + filter + memo),
        ram_target: 1 << 20,
        compact_planner_ram: std::mem::size_of::<CompactPaperController>(),
        compact_node: std::mem::size_of::<Node<CompactScene>>(),
        compact_ram_target: 512 << 10,
        f32_constants: f32c,
        i8_constants: i8c,
        flash_total: 2 * (f32c + i8c),
        stack_high_water: stack,
    })
}

/// The probe thread's stack: the decision runs below a pad of 1 KiB frames, and the bisection
/// looks for the deepest pad that still lets it complete.
pub const PROBE_STACK: usize = 256 << 10;

/// Recurses `k` frames of at least 1 KiB each, then runs `f`; returns `f`'s result and the
/// address of the deepest pad buffer. The buffer is used after the call, so no frame is elided.
fn pad<R>(k: usize, f: &mut dyn FnMut() -> R) -> (R, usize) {
    let buf = std::hint::black_box([0u8; 1024]);
    let out = if k == 0 {
        (f(), buf.as_ptr() as usize)
    } else {
        pad(k - 1, f)
    };
    std::hint::black_box(&buf);
    out
}

fn bisect_stack(exe: &std::path::Path) -> Result<usize> {
    // Some(bytes used by the pad) if the decision completed below a pad of `k` frames.
    let run = |k: usize| -> Result<Option<usize>> {
        let out = std::process::Command::new(exe)
            .args(["footprint", "--probe-stack", &k.to_string()])
            .stderr(std::process::Stdio::null())
            .output()
            .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
        Ok(out
            .status
            .success()
            .then(|| String::from_utf8_lossy(&out.stdout).trim().parse().ok())
            .flatten())
    };
    let Some(_) = run(0)? else {
        return Err(
            format!("a worst-case decision does not complete in a {PROBE_STACK} B stack").into(),
        );
    };
    let (mut ok, mut bad) = (0usize, PROBE_STACK / 1024);
    let mut pad_bytes = 0;
    while bad - ok > 1 {
        let mid = (ok + bad) / 2;
        match run(mid)? {
            Some(p) => {
                ok = mid;
                pad_bytes = p;
            }
            None => bad = mid,
        }
    }
    // What the decision had left below the deepest pad that worked; the thread's own
    // bookkeeping at the top of its stack is counted in, so this bounds the use from above.
    Ok(PROBE_STACK - pad_bytes)
}

/// The child side of the stack probe: one worst-case decision below a pad of `pad_frames` 1 KiB
/// frames on a thread of [`PROBE_STACK`] bytes; prints the pad's depth in bytes on success.
pub fn probe_stack(pad_frames: usize) -> Result<()> {
    let case = Case::Exit;
    let steps = constructed(case)
        .into_iter()
        .find(|c| c.class == "full-sensor-range")
        .map(|c| c.steps)
        .ok_or("no full-sensor-range case")?;
    // Built here, on the main thread, and moved into the probe as boxes.
    let mut planner = host_controller(Setup::deployed(case, 1), 2000)?;
    let worker = std::thread::Builder::new().stack_size(PROBE_STACK).spawn(
        move || -> Result<(u32, usize)> {
            let top = std::hint::black_box(0u8);
            let top = &top as *const u8 as usize;
            let mut decide = || -> Result<u32> {
                for s in &steps {
                    planner.observe(&s.observation)?;
                }
                let d = planner.decide(Budget::iterations(2000), &NoClock)?;
                Ok(d.iterations)
            };
            let (n, bottom) = pad(pad_frames, &mut decide);
            Ok((n?, top.saturating_sub(bottom)))
        },
    )?;
    match worker.join() {
        Ok(Ok((2000, pad_bytes))) => {
            println!("{pad_bytes}");
            Ok(())
        }
        Ok(Ok((n, _))) => Err(format!("stopped after {n} iterations").into()),
        Ok(Err(e)) => Err(e),
        Err(_) => Err("the probe thread panicked".into()),
    }
}

impl Footprint {
    /// A readable table.
    pub fn table(&self) -> String {
        let kib = |b: usize| b as f64 / 1024.0;
        let mut t = String::from("planner at n = 2000, M = 500, N_max = 20 (RAM, size_of):\n");
        t += &format!(
            "  tree arena    {:>9} B  ({:.1} KiB; 2001 nodes × {} B)\n",
            self.tree_ram,
            kib(self.tree_ram),
            self.node
        );
        t += &format!(
            "  belief        {:>9} B  ({:.1} KiB)\n",
            self.filter_ram,
            kib(self.filter_ram)
        );
        t += &format!(
            "  slot memo     {:>9} B  ({} vehicles remembered within a decision)\n",
            self.slot_memo_ram,
            SLOT_CACHE_SETS * WAYS
        );
        t += &format!("  other         {:>9} B\n", self.other_ram);
        t += &format!(
            "  whole planner {:>9} B  ({:.1} KiB) — target ≤ {} B (1 MiB): {}\n",
            self.planner_ram,
            kib(self.planner_ram),
            self.ram_target,
            if self.planner_ram <= self.ram_target {
                "met"
            } else {
                "NOT met"
            }
        );
        t += &format!(
            "  with compact nodes (CompactPaperController, lossy): {} B ({:.1} KiB; nodes × {} B) — target ≤ {} B (512 KiB): {}\n",
            self.compact_planner_ram,
            kib(self.compact_planner_ram),
            self.compact_node,
            self.compact_ram_target,
            if self.compact_planner_ram <= self.compact_ram_target {
                "met"
            } else {
                "NOT met"
            }
        );
        t += &format!(
            "network constants (flash): f32 {} B + int8 {} B per case; both cases {} B ({:.1} KiB)\n",
            self.f32_constants,
            self.i8_constants,
            self.flash_total,
            kib(self.flash_total)
        );
        match self.stack_high_water {
            Some(s) => {
                t += &format!(
                    "stack: one worst-case decision needs at most {s} B ({:.1} KiB; measured, see --help)\n",
                    kib(s)
                )
            }
            None => t += "stack: not probed (--no-stack)\n",
        }
        t
    }
}
