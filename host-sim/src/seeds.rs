//! How seeds become random streams, in one place.
//!
//! An evaluation with seed `S` runs episode `i` from [`episode_seed`]`(S, i)`; each episode then
//! gives its initial-state generation, its traffic noise and its agent separate streams, so two
//! agents evaluated with the same seed face identical initial states *and* identical traffic
//! noise, whatever random numbers the agents themselves draw.

use zerodrive_core::Rng;
use zerodrive_core::rng::splitmix64;

/// Which part of an episode a random stream feeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Drivers, insertion lanes and noise of the initial-state generation.
    Initial = 1,
    /// Speed noise of the surrounding vehicles during the episode.
    Traffic = 2,
    /// The agent's own random choices (search, sampling).
    Agent = 3,
}

/// The seed of episode `index` of an evaluation (or a training run) with seed `seed`.
pub fn episode_seed(seed: u64, index: u64) -> u64 {
    splitmix64(seed ^ splitmix64(index.wrapping_add(0x5eed)))
}

/// The random stream `stream` of the episode with seed `episode_seed`.
pub fn rng(episode_seed: u64, stream: Stream) -> Rng {
    Rng::with_stream(episode_seed, stream as u64)
}
