//! Search agents: standard MCTS (`mcts`) and MCTS/NN (`mcts-nn`) through the core's [`Planner`].
//!
//! For now the planner sees the true state and the true drivers (omniscient, as the authors'
//! published runs); the particle-filter belief arrives with issue M3. Until the network exists
//! (M4), `mcts-nn` runs with the [`UniformEvaluator`] — uniform prior, constant value 0 — so its
//! numbers say nothing yet about the trained agent.

use zerodrive_core::action::Action;
use zerodrive_core::rng::splitmix64;
use zerodrive_core::scene::Scene;
use zerodrive_core::search::{Budget, NoClock, Node, Planner, SearchConfig, UniformEvaluator};

use super::{Agent, AgentInput};
use crate::seeds::Stream;

/// An agent that decides by tree search.
pub struct SearchAgent {
    planner: Planner<Box<[Node<Scene>]>>,
    evaluator: UniformEvaluator,
    iterations: u32,
}

impl SearchAgent {
    /// A search agent with `config`, `iterations` per decision and a tree of `iterations + 1`
    /// nodes (each iteration adds at most one). `iterations` is at least 1.
    pub fn new(config: SearchConfig, iterations: u32) -> Self {
        let iterations = iterations.max(1);
        let storage = vec![Node::EMPTY; iterations as usize + 1].into_boxed_slice();
        let planner = match Planner::with_storage(storage, config, 0) {
            Ok(p) => p,
            // The configs passed here are the core's validated constants.
            Err(e) => panic!("invalid search configuration: {e}"),
        };
        Self {
            planner,
            evaluator: UniformEvaluator { value: 0.0 },
            iterations,
        }
    }
}

impl Agent for SearchAgent {
    fn reset(&mut self, episode_seed: u64) {
        self.planner
            .reseed(splitmix64(episode_seed ^ Stream::Agent as u64));
    }

    fn act(&mut self, input: &AgentInput<'_>) -> Action {
        let budget = Budget::iterations(self.iterations);
        match self.planner.decide(
            input.model,
            input.drivers,
            input.scene,
            &mut self.evaluator,
            budget,
            &NoClock,
        ) {
            Ok(d) => d.action,
            // The runner validated the state; should the planner still refuse, keep the ACC.
            Err(_) => input.legal.iter().next().unwrap_or(Action::Keep),
        }
    }
}
