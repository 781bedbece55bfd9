//! Search agents: standard MCTS (`mcts`) and MCTS/NN (`mcts-nn`) through the core's deployed
//! unit, [`Controller`].
//!
//! What the planner searches from depends on the [`BeliefMode`]:
//! - `true-state`: the whole true state and the true drivers (every vehicle, even beyond the
//!   sensor range) — the setting of the M2 measurements;
//! - `omniscient`: the observation (vehicles within `x_sensor`) with their true drivers, as in the
//!   authors' published runs;
//! - `pf`: the observation with the most likely drivers of the particle filter (MODEL.md §4).
//!
//! `pf` against `omniscient` is the value of inferring driver intent; `omniscient` against
//! `true-state` the cost of the sensor horizon.
//!
//! Evaluators: standard MCTS uses the [`UniformEvaluator`] (UCT ignores the prior, and leaf values
//! come from rollouts); MCTS/NN uses the network — int8 (the deployed path) or f32, with the
//! weights baked into the core or read from a file at run time (`weights/manifest.json` says which
//! training run and snapshot each shipped file comes from).

use zerodrive_core::action::Action;
use zerodrive_core::belief::PaperFilter;
use zerodrive_core::controller::{Controller, EvaluatorKind, SLOT_CACHE_SETS, Setup, Start};
use zerodrive_core::network::int8::{NetworkI8, QuantizedNetwork};
use zerodrive_core::network::slot_cache::SlotSet;
use zerodrive_core::network::{Features, NetworkF32, NetworkWeights};
use zerodrive_core::observation::Observation;
use zerodrive_core::rng::splitmix64;
use zerodrive_core::scene::{Drivers, Scene};
use zerodrive_core::search::Evaluation;
use zerodrive_core::search::{
    Belief, Budget, CompactScene, Evaluator, NoClock, Node, NodeState, SearchConfig,
    UniformEvaluator,
};
use zerodrive_core::{ActionMask, Case, Error, GenerativeModel, Params};

use super::{Agent, AgentInput};
use crate::seeds::Stream;
use crate::sensor;

/// What the search starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum BeliefMode {
    /// The whole true state with the true drivers.
    TrueState,
    /// The observed vehicles with their true drivers.
    Omniscient,
    /// The observed vehicles with the particle filter's most likely drivers.
    Pf,
}

impl BeliefMode {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            BeliefMode::TrueState => "true-state",
            BeliefMode::Omniscient => "omniscient",
            BeliefMode::Pf => "pf",
        }
    }
}

/// The paper's particle filter on the heap (it is 376 KiB; a `static` holds it on an ECU).
#[derive(Clone, Debug)]
pub struct BoxedFilter(pub Box<PaperFilter>);

impl Belief for BoxedFilter {
    fn observe(&mut self, obs: &Observation, model: &GenerativeModel) -> Result<(), Error> {
        self.0.observe(obs, model)
    }
    fn scene(&self) -> Option<&Scene> {
        self.0.last_scene()
    }
    fn drivers(&self) -> Drivers {
        self.0.most_likely_drivers()
    }
    fn reseed(&mut self, seed: u64) {
        self.0.reseed(seed)
    }
}

/// The host's deployed unit: the core's [`Controller`] over a heap tree of `iterations + 1`
/// nodes (each iteration adds at most one) and the paper's filter on the heap.
pub type HostController = HostControllerOf<Scene>;

/// [`HostController`] with [`CompactScene`] nodes (`--nodes compact`), the host twin of the
/// core's `CompactPaperController`.
pub type HostCompactController = HostControllerOf<CompactScene>;

/// What the search tree's nodes keep of a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, clap::ValueEnum)]
pub enum NodeKind {
    /// The scene itself: the paper preset's 336-byte nodes.
    #[default]
    Exact,
    /// [`CompactScene`]: 156-byte nodes, lossy (positions to 5 cm, speeds to 0.04 m/s).
    Compact,
}

impl NodeKind {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            NodeKind::Exact => "exact",
            NodeKind::Compact => "compact",
        }
    }
}

/// A [`HostController`] with room for `iterations` per decision, configured with `setup`.
pub fn host_controller(setup: Setup, iterations: u32) -> Result<HostController, Error> {
    host_controller_with(setup, iterations)
}

/// The host controller whose tree nodes keep `St`, with a slot memo of the deployed size
/// ([`SLOT_CACHE_SETS`]) on the heap.
pub type HostControllerOf<St> = Controller<Box<[Node<St>]>, BoxedFilter, St, Box<[SlotSet]>>;

/// A host controller whose nodes keep `St`, with room for `iterations` per decision.
pub fn host_controller_with<St: NodeState<State = Scene>>(
    setup: Setup,
    iterations: u32,
) -> Result<HostControllerOf<St>, Error> {
    if iterations > Budget::MAX_ITERATIONS {
        return Err(Error::TooManyIterations);
    }
    let storage = vec![Node::EMPTY; iterations as usize + 1].into_boxed_slice();
    let memo = vec![SlotSet::EMPTY; SLOT_CACHE_SETS].into_boxed_slice();
    let mut c = Controller::with_storage(storage, BoxedFilter(Box::new(PaperFilter::new())), memo)?;
    c.configure(setup)?;
    Ok(c)
}

/// A host controller of either node kind (the search agents and the ECU process hold one).
pub enum Unit {
    /// Exact nodes.
    Exact(HostController),
    /// Compact nodes.
    Compact(HostCompactController),
}

/// `$body` with `$c` bound to the [`Unit`]'s controller, whichever its node kind.
macro_rules! with_unit {
    ($unit:expr, $c:ident => $body:expr) => {
        match $unit {
            $crate::agents::Unit::Exact($c) => $body,
            $crate::agents::Unit::Compact($c) => $body,
        }
    };
}
pub(crate) use with_unit;

impl Unit {
    /// A controller with `kind` nodes and room for `iterations` per decision.
    pub fn new(kind: NodeKind, setup: Setup, iterations: u32) -> Result<Self, Error> {
        Ok(match kind {
            NodeKind::Exact => Unit::Exact(host_controller_with(setup, iterations)?),
            NodeKind::Compact => Unit::Compact(host_controller_with(setup, iterations)?),
        })
    }
}

/// What to do when the planner refused or chose an action pruned in the true state: keep the ACC,
/// or continue the lane change.
pub fn fallback_action(legal: ActionMask) -> Action {
    if legal.contains(Action::Keep) {
        Action::Keep
    } else {
        legal.iter().next().unwrap_or(Action::Keep)
    }
}

/// Which evaluator guides the search.
#[derive(Clone, Debug)]
pub enum Net {
    /// Uniform prior, constant value (standard MCTS).
    Uniform(UniformEvaluator),
    /// The f32 network.
    F32(Box<NetworkWeights>),
    /// The int8 network.
    I8(Box<QuantizedNetwork>),
}

/// What the search saw and concluded at one decision: the root's features and `π` (training
/// targets are made of these).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RootRecord {
    /// ξ of the state the search started from.
    pub features: Features,
    /// The root policy `π(a) ∝ N(s_0, a)^(1/τ)`; one-hot on the fallback action if the search
    /// refused the state.
    pub policy: [f32; Action::COUNT],
}

/// The evaluator of a [`Net`] for one decision: one type for the planner, whichever network.
#[derive(Debug)]
pub enum NetEvaluator<'a> {
    /// Uniform prior, constant value.
    Uniform(UniformEvaluator),
    /// The f32 network.
    F32(NetworkF32<'a>),
    /// The int8 network.
    I8(Box<NetworkI8<'a>>),
}

impl Evaluator<Scene> for NetEvaluator<'_> {
    fn evaluate(&mut self, state: &Scene, legal: ActionMask) -> Evaluation {
        match self {
            NetEvaluator::Uniform(u) => u.evaluate(state, legal),
            NetEvaluator::F32(n) => n.evaluate(state, legal),
            NetEvaluator::I8(n) => n.evaluate(state, legal),
        }
    }
}

impl Net {
    /// The evaluator for `params` and `case`.
    pub fn evaluator<'a>(&'a self, params: &'a Params, case: Case) -> NetEvaluator<'a> {
        match self {
            Net::Uniform(u) => NetEvaluator::Uniform(*u),
            Net::F32(w) => NetEvaluator::F32(NetworkF32 {
                weights: w,
                params,
                case,
            }),
            Net::I8(q) => NetEvaluator::I8(Box::new(NetworkI8::new(q, params, case))),
        }
    }
}

/// An agent that decides by tree search: the core's [`Controller`], guided by the agent's
/// [`Net`] (run-time weights, so through [`Controller::decide_with`]).
pub struct SearchAgent {
    controller: Unit,
    setup: Setup,
    seed: u64,
    net: Net,
    iterations: u32,
    mode: BeliefMode,
    records: Option<Vec<RootRecord>>,
}

impl SearchAgent {
    /// A search agent with `config`, `iterations` per decision (at least 1) and a tree of
    /// `iterations + 1` nodes (each iteration adds at most one).
    pub fn new(config: SearchConfig, iterations: u32, mode: BeliefMode, net: Net) -> Self {
        let iterations = iterations.clamp(1, Budget::MAX_ITERATIONS);
        // Configured for the paper's continuous model until the first decision names its model.
        let setup = Setup {
            network: EvaluatorKind::Uniform,
            search: config,
            ..Setup::deployed(Case::Continuous, 0)
        };
        let controller = match Unit::new(NodeKind::Exact, setup, iterations) {
            Ok(c) => c,
            // The configs passed here are the core's validated constants.
            Err(e) => panic!("invalid search configuration: {e}"),
        };
        Self {
            controller,
            setup,
            seed: 0,
            net,
            iterations,
            mode,
            records: None,
        }
    }

    /// The same agent with tree nodes of `kind` (the default is [`NodeKind::Exact`]).
    pub fn with_nodes(mut self, kind: NodeKind) -> Self {
        match Unit::new(kind, self.setup, self.iterations) {
            Ok(c) => self.controller = c,
            // `new` built a controller with this very setup.
            Err(e) => panic!("invalid search configuration: {e}"),
        }
        self
    }

    /// From now on, keep a [`RootRecord`] of every decision (self-play uses this).
    pub fn record_roots(mut self) -> Self {
        self.records = Some(Vec::new());
        self
    }

    /// The records kept since the last call (empty unless [`SearchAgent::record_roots`]).
    pub fn take_records(&mut self) -> Vec<RootRecord> {
        self.records
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    fn decide(&mut self, input: &AgentInput<'_>) -> Result<(Action, RootRecord), Error> {
        let (seed, iterations, mode) = (self.seed, self.iterations, self.mode);
        let net = &self.net;
        with_unit!(&mut self.controller, c => {
            decide_with_controller(c, net, seed, iterations, mode, input)
        })
    }
}

/// One decision of a [`SearchAgent`] with its controller `c`, whichever its node kind.
fn decide_with_controller<St: NodeState<State = Scene>>(
    c: &mut HostControllerOf<St>,
    net: &Net,
    seed: u64,
    iterations: u32,
    mode: BeliefMode,
    input: &AgentInput<'_>,
) -> Result<(Action, RootRecord), Error> {
    let model = input.model;
    if c.model() != model {
        // A new model (the first decision, or another case): configuring reseeds with the
        // episode's seed, the state `reset` left — no decision was taken in between.
        c.configure(Setup {
            model: *model,
            network: EvaluatorKind::Uniform,
            search: *c.planner().config(),
            seed,
        })?;
    }
    let (params, case) = (model.params(), model.case());
    let budget = Budget::iterations(iterations);
    // The int8 network looks its slots up in the controller's memo; the others are evaluators.
    let decide = |c: &mut HostControllerOf<St>, start: Start<'_>| match net {
        Net::I8(q) => c.decide_with_network(q, start, budget, &NoClock),
        _ => c.decide_with(&mut net.evaluator(params, case), start, budget, &NoClock),
    };
    let (decision, root) = match mode {
        BeliefMode::TrueState => (
            decide(c, Start::State(input.scene, input.drivers))?,
            Features::of(input.scene, params, case),
        ),
        BeliefMode::Omniscient => {
            let obs = sensor::observe(input.scene, params);
            let scene = obs.to_scene(params)?;
            let drivers = sensor::true_drivers(&obs, input.drivers);
            let d = decide(c, Start::State(&scene, &drivers))?;
            (d, Features::of(&scene, params, case))
        }
        BeliefMode::Pf => {
            c.observe(&sensor::observe(input.scene, params))?;
            let d = decide(c, Start::Belief)?;
            let scene = c.belief().scene().unwrap_or(input.scene);
            (d, Features::of(scene, params, case))
        }
    };
    Ok((
        decision.action,
        RootRecord {
            features: root,
            policy: decision.policy,
        },
    ))
}

impl Agent for SearchAgent {
    fn reset(&mut self, episode_seed: u64) {
        self.seed = splitmix64(episode_seed ^ Stream::Agent as u64);
        // Configured since `new`, so reseeding cannot fail.
        let seed = self.seed;
        let _ = with_unit!(&mut self.controller, c => c.reseed(seed));
    }
    fn act(&mut self, input: &AgentInput<'_>) -> Action {
        let (action, record) = match self.decide(input) {
            Ok((a, record)) if input.legal.contains(a) => (a, record),
            // The runner validated the state; should the planner still refuse, or pick an
            // action pruned in the true state (the belief's drivers differ), keep the ACC or
            // continue the lane change.
            _ => {
                let a = fallback_action(input.legal);
                let mut policy = [0.0; Action::COUNT];
                policy[a.index()] = 1.0;
                let (params, case) = (input.model.params(), input.model.case());
                let features = Features::of(input.scene, params, case);
                (a, RootRecord { features, policy })
            }
        };
        if let Some(r) = self.records.as_mut() {
            r.push(record);
        }
        action
    }
}
