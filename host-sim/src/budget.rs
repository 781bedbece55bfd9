//! `zerodrive budget`: how long one decision takes — the belief update plus the search — on the
//! recorded and constructed worst-case scenes ([`crate::worst_case`]), and how many iterations fit
//! into the 0.75 s step at a safety margin.
//!
//! Every time is read through the core's [`Clock`] trait: the search runs with a deadline that is
//! never reached, so the planner reads the clock after every iteration, and a [`RecordingClock`]
//! keeps those readings — one duration per iteration, measured by the same code path that
//! enforces a deadline in the control loop. On a target, implement [`Clock`] for the cycle
//! counter (e.g. `DWT.CYCCNT` on a Cortex-M, `CNTVCT_EL0` on a Cortex-A), wrap it in the same
//! recording adapter (a fixed array instead of a `Vec`), and run the same scenes; the counts
//! convert to time by the counter's frequency. Nothing in the core changes.
//!
//! "Iterations that fit": `⌊((1 − margin)·Δt − t_belief,max) / t_iteration⌋`, with the
//! 99th-percentile iteration time, with the maximum single iteration (on a host that includes the
//! operating system's interruptions, so it is only meaningful on a target), and with the mean
//! iteration time of the slowest whole decision (the figure to size a budget by on a host).

use crate::Result;
use std::cell::RefCell;
use std::time::Instant;

use serde::Serialize;
use zerodrive_core::controller::{EvaluatorKind, Setup};
use zerodrive_core::search::{Budget, Clock, SearchConfig};
use zerodrive_core::{Case, GenerativeModel};

use crate::agents::{NetKind, host_controller};
use crate::worst_case::{TimingCase, constructed, recorded};

/// Nanoseconds since the clock was made.
#[derive(Clone, Copy, Debug)]
pub struct HostClock(Instant);

impl HostClock {
    /// A clock starting now.
    pub fn new() -> Self {
        Self(Instant::now())
    }
}

impl Default for HostClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for HostClock {
    fn now(&self) -> u64 {
        self.0.elapsed().as_nanos() as u64
    }
}

/// A clock that remembers every reading of an inner clock.
#[derive(Debug)]
pub struct RecordingClock<C> {
    /// The clock read.
    pub inner: C,
    /// Every reading, in order.
    pub readings: RefCell<Vec<u64>>,
}

impl<C: Clock> RecordingClock<C> {
    /// Wraps `inner`.
    pub fn new(inner: C) -> Self {
        Self {
            inner,
            readings: RefCell::new(Vec::new()),
        }
    }
}

impl<C: Clock> Clock for RecordingClock<C> {
    fn now(&self) -> u64 {
        let t = self.inner.now();
        self.readings.borrow_mut().push(t);
        t
    }
}

/// Median, 99th percentile and maximum of a sample (µs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Median.
    pub median: f64,
    /// 99th percentile (nearest rank).
    pub p99: f64,
    /// Maximum.
    pub max: f64,
    /// Sample size.
    pub count: usize,
}

impl Spread {
    /// The spread of `xs`.
    pub fn of(xs: &[f64]) -> Self {
        let mut v = xs.to_vec();
        v.sort_by(f64::total_cmp);
        let rank = |q: f64| {
            let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len().max(1));
            v.get(k - 1).copied().unwrap_or(0.0)
        };
        Self {
            median: rank(0.5),
            p99: rank(0.99),
            max: v.last().copied().unwrap_or(0.0),
            count: v.len(),
        }
    }
}

/// The worst step of one scene class.
#[derive(Clone, Debug, Serialize)]
pub struct ClassWorst {
    /// Scene class.
    pub class: String,
    /// Decisions timed.
    pub decisions: usize,
    /// Slowest step (belief update + search), µs.
    pub step_max_us: f64,
    /// Slowest belief update, µs.
    pub belief_max_us: f64,
}

/// What `zerodrive budget` reports.
#[derive(Clone, Debug, Serialize)]
pub struct BudgetReport {
    /// Test case.
    pub case: String,
    /// Forward pass.
    pub net: String,
    /// Iterations per decision.
    pub iterations: u32,
    /// Safety margin (fraction of the step kept free).
    pub margin: f64,
    /// Step length Δt (s).
    pub dt_s: f64,
    /// Per search iteration (µs).
    pub iteration_us: Spread,
    /// Per belief update (µs).
    pub belief_update_us: Spread,
    /// Per search of `iterations` (µs).
    pub search_us: Spread,
    /// Per step: belief update + search (µs).
    pub step_us: Spread,
    /// `step_us` as fractions of Δt.
    pub step_fraction_of_dt: Spread,
    /// Iterations that fit at the margin, with the p99 iteration time.
    pub iterations_fit_p99: u64,
    /// Iterations that fit at the margin, with the maximum iteration time.
    pub iterations_fit_max: u64,
    /// Iterations that fit at the margin at the mean iteration time of the slowest decision.
    pub iterations_fit_worst_decision: u64,
    /// The slowest step per scene class.
    pub classes: Vec<ClassWorst>,
    /// Recorded decisions timed.
    pub recorded_scenes: usize,
    /// Constructed worst-case drives timed.
    pub constructed_scenes: usize,
    /// Vehicle slots the int8 network looked up in the controller's slot memo over every timed
    /// decision, and of them those computed (0 and 0 with the f32 network): counts, the same
    /// on every machine.
    pub slots_looked_up: u64,
    /// See `slots_looked_up`.
    pub slots_computed: u64,
}

/// Options of a budget run.
#[derive(Clone, Debug)]
pub struct BudgetOptions {
    /// Test case.
    pub case: Case,
    /// Recorded scenes (decisions) besides the constructed worst cases.
    pub scenes: usize,
    /// Forward pass.
    pub net: NetKind,
    /// Fraction of the step kept free.
    pub margin: f64,
    /// Iterations per decision.
    pub iterations: u32,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Model preset of the recorded drives and of the planner (the constructed worst cases
    /// are the same scenes either way).
    pub model: zerodrive_core::Preset,
}

fn time_case(
    c: &TimingCase,
    model: &GenerativeModel,
    iterations: u32,
    network: EvaluatorKind,
    out: &mut Samples,
) -> Result<()> {
    let setup = Setup {
        model: *model,
        network,
        search: SearchConfig::MCTS_NN,
        seed: 1,
    };
    let mut planner = host_controller(setup, iterations)?;
    let clock = HostClock::new();
    let (mut step_max, mut belief_max) = (0.0f64, 0.0f64);
    for (k, step) in c.steps.iter().enumerate() {
        let t0 = clock.now();
        planner
            .observe(&step.observation)
            .map_err(|e| format!("{}: {e}", c.class))?;
        let belief_us = (clock.now() - t0) as f64 / 1e3;
        out.belief.push(belief_us);
        belief_max = belief_max.max(belief_us);
        if k + 1 < c.steps.len() {
            continue; // history for the filter
        }
        let rec = RecordingClock::new(clock);
        let start = rec.now();
        let budget = Budget::iterations_until(iterations, u64::MAX);
        let d = planner
            .decide(budget, &rec)
            .map_err(|e| format!("{}: {e}", c.class))?;
        let r = rec.readings.borrow();
        for w in r.windows(2) {
            out.iteration.push((w[1] - w[0]) as f64 / 1e3);
        }
        let search_us = (r.last().copied().unwrap_or(start) - start) as f64 / 1e3;
        debug_assert_eq!(r.len() as u32, d.iterations + 1);
        out.search.push(search_us);
        out.step.push(belief_us + search_us);
        out.slots_looked_up += d.work.slots_looked_up as u64;
        out.slots_computed += d.work.slots_computed as u64;
        step_max = step_max.max(belief_us + search_us);
    }
    match out.classes.iter_mut().find(|w| w.class == c.class) {
        Some(w) => {
            w.decisions += 1;
            w.step_max_us = w.step_max_us.max(step_max);
            w.belief_max_us = w.belief_max_us.max(belief_max);
        }
        None => out.classes.push(ClassWorst {
            class: c.class.to_string(),
            decisions: 1,
            step_max_us: step_max,
            belief_max_us: belief_max,
        }),
    }
    Ok(())
}

#[derive(Default)]
struct Samples {
    iteration: Vec<f64>,
    belief: Vec<f64>,
    search: Vec<f64>,
    step: Vec<f64>,
    classes: Vec<ClassWorst>,
    slots_looked_up: u64,
    slots_computed: u64,
}

/// Runs the budget measurement (single-threaded: one core, as on the ECU).
pub fn run(opts: &BudgetOptions) -> Result<BudgetReport> {
    if !(0.0..1.0).contains(&opts.margin) {
        return Err(format!("--margin must be in [0, 1), got {}", opts.margin).into());
    }
    if opts.iterations == 0 {
        return Err("--iterations must be at least 1".into());
    }
    let model = GenerativeModel::preset(opts.model, opts.case);
    let p = *model.params();
    let mut cases = constructed(opts.case);
    let constructed_scenes = cases.len();
    // One recorded decision every 10 steps of IDM/MOBIL episodes: as many episodes as it takes
    // to give `scenes` of them (an exit episode ends before its 200 steps, so the count per
    // episode is not known in advance).
    let per_episode = (p.episode_steps as usize / 10).max(1);
    let mut episodes = opts.scenes.div_ceil(per_episode).max(1) as u64;
    let mut scenes = recorded(opts.case, episodes, 10);
    while scenes.len() < opts.scenes && episodes < 64 * opts.scenes as u64 {
        episodes *= 2;
        scenes = recorded(opts.case, episodes, 10);
    }
    scenes.truncate(opts.scenes);
    let recorded_scenes = scenes.len();
    cases.extend(scenes);
    let mut s = Samples::default();
    // The deployed unit with the case's baked network: what an ECU would time.
    let network = match opts.net {
        NetKind::I8 => EvaluatorKind::BakedI8,
        NetKind::F32 => EvaluatorKind::BakedF32,
    };
    // Single-threaded on purpose (one core, as on the ECU); the bar is on stderr.
    let bar = crate::eval::progress_bar(cases.len() as u64, "scenes", opts.progress);
    bar.set_message("timing ");
    for c in &cases {
        time_case(c, &model, opts.iterations, network, &mut s)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let dt_us = p.dt as f64 * 1e6;
    let iteration = Spread::of(&s.iteration);
    let belief = Spread::of(&s.belief);
    let step = Spread::of(&s.step);
    let available = (1.0 - opts.margin) * dt_us - belief.max;
    let fit = |t: f64| {
        if t > 0.0 {
            (available.max(0.0) / t) as u64
        } else {
            0
        }
    };
    let fractions: Vec<f64> = s.step.iter().map(|x| x / dt_us).collect();
    Ok(BudgetReport {
        case: opts.case.name().into(),
        net: match opts.net {
            NetKind::I8 => "i8".into(),
            NetKind::F32 => "f32".into(),
        },
        iterations: opts.iterations,
        margin: opts.margin,
        dt_s: p.dt as f64,
        iteration_us: iteration,
        belief_update_us: belief,
        search_us: Spread::of(&s.search),
        step_us: step,
        step_fraction_of_dt: Spread::of(&fractions),
        iterations_fit_p99: fit(iteration.p99),
        iterations_fit_max: fit(iteration.max),
        iterations_fit_worst_decision: fit(Spread::of(&s.search).max / opts.iterations as f64),
        classes: s.classes,
        recorded_scenes,
        constructed_scenes,
        slots_looked_up: s.slots_looked_up,
        slots_computed: s.slots_computed,
    })
}

impl BudgetReport {
    /// A readable table.
    pub fn table(&self) -> String {
        let row = |name: &str, s: &Spread| {
            format!(
                "  {name:<22} {:>10.1} {:>10.1} {:>10.1} {:>7}\n",
                s.median, s.p99, s.max, s.count
            )
        };
        let mut t = format!(
            "{} case, {} network, n = {}, margin {:.0} %, step {:.2} s; {} recorded decisions \
             and {} constructed worst cases\n",
            self.case,
            self.net,
            self.iterations,
            self.margin * 100.0,
            self.dt_s,
            self.recorded_scenes,
            self.constructed_scenes
        );
        t += &format!(
            "  {:<22} {:>10} {:>10} {:>10} {:>7}\n",
            "µs", "median", "p99", "max", "count"
        );
        t += &row("per iteration", &self.iteration_us);
        t += &row("belief update", &self.belief_update_us);
        t += &row("search (n iterations)", &self.search_us);
        t += &row("step (update + search)", &self.step_us);
        let f = &self.step_fraction_of_dt;
        t += &format!(
            "  step / Δt: median {:.4}, p99 {:.4}, max {:.4}\n",
            f.median, f.p99, f.max
        );
        t += &format!(
            "  iterations that fit at {:.0} % margin: {} — size a budget by this one (the mean \
             iteration of the slowest decision); {} with the p99 iteration, {} with the slowest \
             single iteration (on a host that one includes the OS's interruptions: only \
             meaningful on a target)\n",
            self.margin * 100.0,
            self.iterations_fit_worst_decision,
            self.iterations_fit_p99,
            self.iterations_fit_max
        );
        for c in &self.classes {
            t += &format!(
                "  worst step of {:<18} {:>10.1} µs (belief {:.1} µs) over {} decisions\n",
                c.class, c.step_max_us, c.belief_max_us, c.decisions
            );
        }
        if self.slots_looked_up > 0 {
            let found = self.slots_looked_up - self.slots_computed.min(self.slots_looked_up);
            t += &format!(
                "  slot memo: {found} of {} vehicle slots found ({:.1} %), {} computed (counts: \
                 the same on every machine)\n",
                self.slots_looked_up,
                100.0 * found as f64 / self.slots_looked_up as f64,
                self.slots_computed
            );
        }
        t
    }
}
