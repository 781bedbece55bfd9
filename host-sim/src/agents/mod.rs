//! Agents: what drives the ego in an episode.
//!
//! An [`Agent`] sees the true state, the true drivers and the set of unpruned actions, and
//! returns one of those actions (the runner refuses any other). What it *uses* is its own
//! business: the rule-based agents read the state (and `exit-idm`/`idm-mobil` their own normal
//! driver); the search agents see only what the sensor reports and, with `--belief pf`, infer the
//! drivers with the particle filter ([`BeliefMode`]).

mod rule_based;
mod search;

use crate::Result;
pub use rule_based::RuleBased;
pub(crate) use search::with_unit;
pub use search::{
    BeliefMode, BoxedFilter, HostCompactController, HostController, Net, NetEvaluator, NodeKind,
    RootRecord, SearchAgent, Unit, fallback_action, host_controller, host_controller_with,
};
use zerodrive_core::network::baked;
use zerodrive_core::network::int8::QuantizedNetwork;
use zerodrive_core::policy::LaneChangeRule;
use zerodrive_core::search::{SearchConfig, UniformEvaluator};
use zerodrive_core::{Case, Preset};

use crate::weights_io;

use zerodrive_core::action::Action;
use zerodrive_core::scene::{Drivers, Scene};
use zerodrive_core::{ActionMask, GenerativeModel};

/// What an agent sees at one decision.
#[derive(Clone, Copy, Debug)]
pub struct AgentInput<'a> {
    /// The current state.
    pub scene: &'a Scene,
    /// The surrounding drivers (true parameters in simulation).
    pub drivers: &'a Drivers,
    /// The generative model of the episode (case and parameters).
    pub model: &'a GenerativeModel,
    /// The unpruned actions; the agent must return one of them.
    pub legal: ActionMask,
}

/// Something that drives the ego.
pub trait Agent: Send {
    /// Called at the start of every episode with its seed, so random agents are reproducible.
    fn reset(&mut self, _episode_seed: u64) {}

    /// The action to take now; must be in `input.legal`.
    fn act(&mut self, input: &AgentInput<'_>) -> Action;
}

/// The agents the CLI knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum AgentKind {
    /// IDM only: never changes lane.
    Idm,
    /// IDM + MOBIL with the normal driver's parameters.
    IdmMobil,
    /// IDM that moves right as soon as MOBIL's safety criterion allows (exit-case baseline).
    ExitIdm,
    /// Standard MCTS: UCT, 20-step IDM/MOBIL rollouts.
    Mcts,
    /// MCTS/NN (Algorithm 1), guided by the network.
    MctsNn,
}

/// Default iterations per decision of the search agents, the paper's `n`.
pub const DEFAULT_ITERATIONS: u32 = 2000;

impl AgentKind {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            AgentKind::Idm => "idm",
            AgentKind::IdmMobil => "idm-mobil",
            AgentKind::ExitIdm => "exit-idm",
            AgentKind::Mcts => "mcts",
            AgentKind::MctsNn => "mcts-nn",
        }
    }

    /// Whether the agent searches (and so takes `--iterations` and `--belief`).
    pub fn is_search(self) -> bool {
        matches!(self, AgentKind::Mcts | AgentKind::MctsNn)
    }

    /// A fresh agent of this kind; search agents with the paper's `n = 2000` on the true state.
    pub fn build(self) -> Box<dyn Agent> {
        self.build_with(DEFAULT_ITERATIONS)
    }

    /// A fresh agent; search agents run `iterations` per decision on the true state
    /// (rule-based ones ignore it).
    pub fn build_with(self, iterations: u32) -> Box<dyn Agent> {
        self.build_full(iterations, BeliefMode::TrueState)
    }

    /// A fresh agent; search agents run `iterations` per decision from `belief` with the
    /// default network (MCTS/NN: the baked int8 weights of the case); rule-based ones ignore both.
    pub fn build_full(self, iterations: u32, belief: BeliefMode) -> Box<dyn Agent> {
        let opts = AgentOptions {
            iterations,
            belief,
            ..AgentOptions::default()
        };
        match self.build_opts(&opts, Preset::PaperText, Case::Continuous) {
            Ok(a) => a,
            // Only a weights file can fail, and the defaults name none.
            Err(e) => panic!("{e}"),
        }
    }

    /// A fresh agent with every option; `preset` and `case` pick the baked weights of MCTS/NN
    /// (the network trained on that preset's model for that case).
    pub fn build_opts(
        self,
        opts: &AgentOptions,
        preset: Preset,
        case: Case,
    ) -> Result<Box<dyn Agent>> {
        let (iterations, belief) = (opts.iterations, opts.belief);
        Ok(match self {
            AgentKind::Idm => Box::new(RuleBased::new(LaneChangeRule::Never)),
            AgentKind::IdmMobil => Box::new(RuleBased::new(LaneChangeRule::Mobil)),
            AgentKind::ExitIdm => Box::new(RuleBased::new(LaneChangeRule::ExitRight)),
            AgentKind::Mcts => {
                let net = Net::Uniform(UniformEvaluator { value: 0.0 });
                Box::new(
                    SearchAgent::new(SearchConfig::STANDARD_MCTS, iterations, belief, net)
                        .with_nodes(opts.nodes),
                )
            }
            AgentKind::MctsNn => {
                let (w, calib) = match &opts.weights {
                    Some(path) => weights_io::read(path)?,
                    None => (
                        baked::f32_weights(preset, case).clone(),
                        *baked::calibration(preset, case),
                    ),
                };
                let net = match opts.net {
                    NetKind::F32 => Net::F32(Box::new(w)),
                    NetKind::I8 if opts.weights.is_none() => {
                        Net::I8(Box::new(baked::i8_network(preset, case).clone()))
                    }
                    NetKind::I8 => Net::I8(Box::new(QuantizedNetwork::from_f32(&w, &calib))),
                };
                Box::new(
                    SearchAgent::new(SearchConfig::MCTS_NN, iterations, belief, net)
                        .with_nodes(opts.nodes),
                )
            }
        })
    }
}

/// Which forward pass MCTS/NN runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, clap::ValueEnum)]
pub enum NetKind {
    /// The f32 network.
    F32,
    /// The int8 network (the deployed path).
    #[default]
    I8,
}

/// Options of the search agents.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentOptions {
    /// Iterations per decision.
    pub iterations: u32,
    /// What the search starts from.
    pub belief: BeliefMode,
    /// Forward pass of MCTS/NN.
    pub net: NetKind,
    /// A weights file to use instead of the baked weights (MCTS/NN).
    pub weights: Option<std::path::PathBuf>,
    /// What the search tree's nodes keep of a scene.
    pub nodes: NodeKind,
}

impl Default for AgentOptions {
    fn default() -> Self {
        Self {
            iterations: DEFAULT_ITERATIONS,
            belief: BeliefMode::TrueState,
            net: NetKind::I8,
            weights: None,
            nodes: NodeKind::Exact,
        }
    }
}
