//! Self-play (Algorithm 2's inner loop): one episode driven by MCTS/NN in training mode — root
//! Dirichlet noise, actions sampled from `π` with `τ = 1.1` — turned into samples `(s_i, π_i, z_i)`.
//!
//! The search starts from the observed vehicles with their true drivers (`omniscient`), as the
//! authors' published runs did; the states stored are the features of that observed state, which
//! is exactly what the network sees when it is deployed.

use zerodrive_core::GenerativeModel;
use zerodrive_core::network::{Features, NetworkWeights};
use zerodrive_core::search::SearchConfig;

use super::targets::discounted_returns;
use crate::agents::{BeliefMode, Net, SearchAgent};
use crate::episode::{AgentError, EpisodeResult, run_episode};
use crate::trainer::Sample;

/// The search settings of self-play: the paper's MCTS/NN in training mode.
pub const TRAINING_SEARCH: SearchConfig = SearchConfig {
    training: true,
    ..SearchConfig::MCTS_NN
};

/// One self-play episode: its samples and how it went.
#[derive(Clone, Debug)]
pub struct SelfPlayEpisode {
    /// `(s_i, π_i, z_i)` for every step, in order.
    pub samples: Vec<Sample>,
    /// The episode's outcome (reward, speed, success).
    pub result: EpisodeResult,
}

/// Plays episode `episode_seed` with `weights` at `iterations` per decision.
pub fn play(
    model: &GenerativeModel,
    weights: &NetworkWeights,
    iterations: u32,
    episode_seed: u64,
) -> Result<SelfPlayEpisode, AgentError> {
    let net = Net::F32(Box::new(weights.clone()));
    let mut agent =
        SearchAgent::new(TRAINING_SEARCH, iterations, BeliefMode::Omniscient, net).record_roots();
    let result = run_episode(model, &mut agent, episode_seed, true)?;
    let roots = agent.take_records();
    let (params, case) = (model.params(), model.case());
    // v_end: 0 at a terminal state, else the network's value of the last (observed) state.
    let v_end = if result.terminal {
        0.0
    } else {
        let f = Features::of(&result.final_scene, params, case);
        weights.forward(&f).evaluation(params.q_max()).value
    };
    let rewards: Vec<f32> = result.trace.iter().map(|s| s.reward).collect();
    let z = discounted_returns(&rewards, v_end, params.gamma);
    let samples = roots
        .iter()
        .zip(z)
        .map(|(r, value)| Sample {
            features: r.features,
            policy: r.policy,
            value,
        })
        .collect();
    Ok(SelfPlayEpisode { samples, result })
}
