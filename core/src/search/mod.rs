//! Monte Carlo tree search: MCTS/NN (the paper's Algorithm 1) and standard MCTS, on one arena tree.
//!
//! The search is generic over a [`Problem`] (the generative model and its pruning) and an
//! [`Evaluator`] (prior and value of a state; the network, or a uniform stand-in), so the highway
//! planner and the tests' toy problems run the same code. Both variants share the tree, the
//! progressive widening and the backup; they differ only in the selection rule ([`Selection`]) and
//! in where a new leaf's value comes from ([`LeafValue`]).
//!
//! - [`tree`]: the fixed-capacity arena of state nodes.
//! - [`mcts`]: selection, widening, expansion, backup, the root policy.
//! - [`planner`]: the [`planner::Planner`] (tree + belief) inside the deployed controller, with
//!   its budget, clock and decision.

pub mod compact;
pub mod mcts;
pub mod planner;
pub mod tree;

use crate::action::{Action, ActionMask};
use crate::rng::Rng;

/// The generative model the search plans with.
pub trait Problem {
    /// A state of the problem, stored in every tree node.
    type State: tree::SearchState;

    /// The unpruned actions in `state`.
    fn legal_actions(&self, state: &Self::State) -> ActionMask;

    /// One step `s' ~ G(s, a)` in place; returns the reward and whether `s'` is terminal.
    fn step(&self, state: &mut Self::State, action: Action, rng: &mut Rng) -> (f32, bool);

    /// The default policy of standard MCTS's rollouts; must return a member of `legal`.
    fn rollout_action(&self, state: &Self::State, legal: ActionMask) -> Action;

    /// One rollout step in place: the default policy's action and `G`'s step, or `None` when
    /// nothing is unpruned. A problem whose rollout ego drives differently from the tree's (the
    /// highway's: a fixed IDM that ignores the ACC setpoint) overrides it.
    fn rollout_step(&self, state: &mut Self::State, rng: &mut Rng) -> Option<(f32, bool)> {
        let legal = self.legal_actions(state);
        if legal.is_empty() {
            return None;
        }
        let action = self.rollout_action(state, legal);
        Some(self.step(state, action, rng))
    }

    /// The discount factor `γ`.
    fn gamma(&self) -> f32;
}

/// Prior and value of a state, Eq. (3): `(p(s, θ), V(s, θ)) = f_θ(s)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// Prior probability of each action, by action index (masked and renormalised by the search).
    pub prior: [f32; Action::COUNT],
    /// Estimated value of the state, on the return's scale (0 … 1/(1−γ)).
    pub value: f32,
}

/// Something that evaluates states for the search: the network, or a stand-in.
pub trait Evaluator<St> {
    /// Prior and value of `state`, whose unpruned actions are `legal`.
    fn evaluate(&mut self, state: &St, legal: ActionMask) -> Evaluation;
}

/// Uniform prior over the unpruned actions and a constant value: usable before any network
/// exists, and the prior of standard MCTS.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformEvaluator {
    /// The value returned for every state.
    pub value: f32,
}

impl<St> Evaluator<St> for UniformEvaluator {
    fn evaluate(&mut self, _state: &St, legal: ActionMask) -> Evaluation {
        let n = legal.len().max(1) as f32;
        let mut prior = [0.0; Action::COUNT];
        for a in legal.iter() {
            prior[a.index()] = 1.0 / n;
        }
        Evaluation {
            prior,
            value: self.value,
        }
    }
}

pub use compact::CompactScene;
pub use mcts::{LeafValue, SearchConfig, Selection};
pub use planner::{
    Belief, Budget, Clock, Decision, HighwayProblem, NoBelief, NoClock, PaperPlanner, Planner,
    StopReason,
};
pub use tree::{Node, NodeState, SearchState, Tree};
