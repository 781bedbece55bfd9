//! Agents: what drives the ego in an episode.
//!
//! An [`Agent`] sees the state (for now the true physical state and, for the rule-based agents
//! that need them, the drivers; the belief-based path arrives with the particle filter) and the
//! set of unpruned actions, and returns one of those actions. The runner refuses any other.

mod rule_based;

pub use rule_based::{LaneChangePolicy, RuleBased};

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
}

impl AgentKind {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            AgentKind::Idm => "idm",
            AgentKind::IdmMobil => "idm-mobil",
            AgentKind::ExitIdm => "exit-idm",
        }
    }

    /// A fresh agent of this kind.
    pub fn build(self) -> Box<dyn Agent> {
        match self {
            AgentKind::Idm => Box::new(RuleBased::new(LaneChangePolicy::Never)),
            AgentKind::IdmMobil => Box::new(RuleBased::new(LaneChangePolicy::Mobil)),
            AgentKind::ExitIdm => Box::new(RuleBased::new(LaneChangePolicy::ExitRight)),
        }
    }
}
