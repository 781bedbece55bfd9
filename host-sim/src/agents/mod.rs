//! Agents: what drives the ego in an episode.
//!
//! An [`Agent`] sees the state (for now the true physical state and, for the rule-based agents
//! that need them, the drivers; the belief-based path arrives with the particle filter) and the
//! set of unpruned actions, and returns one of those actions. The runner refuses any other.

mod rule_based;
mod search;

pub use rule_based::RuleBased;
pub use search::{BeliefMode, BoxedFilter, SearchAgent};
use zerodrive_core::policy::LaneChangeRule;
use zerodrive_core::search::SearchConfig;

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
    /// MCTS/NN (Algorithm 1); uniform evaluator until the network exists.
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

    /// A fresh agent; search agents run `iterations` per decision from `belief` (rule-based
    /// ones ignore both: they act on the true state).
    pub fn build_full(self, iterations: u32, belief: BeliefMode) -> Box<dyn Agent> {
        match self {
            AgentKind::Idm => Box::new(RuleBased::new(LaneChangeRule::Never)),
            AgentKind::IdmMobil => Box::new(RuleBased::new(LaneChangeRule::Mobil)),
            AgentKind::ExitIdm => Box::new(RuleBased::new(LaneChangeRule::ExitRight)),
            AgentKind::Mcts => Box::new(SearchAgent::new(
                SearchConfig::STANDARD_MCTS,
                iterations,
                belief,
            )),
            AgentKind::MctsNn => {
                Box::new(SearchAgent::new(SearchConfig::MCTS_NN, iterations, belief))
            }
        }
    }
}
