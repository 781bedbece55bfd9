//! `zerodrive train`: Algorithm 2 — self-play, replay memory, mini-batch SGD, periodic evaluations;
//! resumable from its checkpoint (needs the `train` feature).

use crate::*;

/// Options of `zerodrive train` (defaults: the paper's, MODEL.md §5–6).
#[derive(clap::Args)]
pub struct Args {
    /// Test case.
    #[arg(long, value_enum)]
    pub case: CaseArg,
    /// Run folder: checkpoint, CSV logs, the exported network.
    #[arg(long)]
    pub out: PathBuf,
    /// Stop after this many training samples.
    #[arg(long, default_value_t = 120_000)]
    pub samples: u64,
    /// Self-play and evaluation threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub workers: Option<usize>,
    /// Run seed (initial weights, training episodes, mini-batches).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Continue the run in --out from its checkpoint (the same options; --samples may grow).
    #[arg(long)]
    pub resume: bool,
    /// Search iterations per self-play decision, the paper's n.
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    pub iterations: u32,
    /// Episodes played with one network version (in parallel).
    #[arg(long, default_value_t = 8)]
    pub episodes_per_round: usize,
    /// Replay memory size.
    #[arg(long, default_value_t = 100_000)]
    pub replay: usize,
    /// Samples in memory before learning starts.
    #[arg(long, default_value_t = 20_000)]
    pub start_training: usize,
    /// Evaluate every this many samples.
    #[arg(long, default_value_t = 20_000)]
    pub eval_every: u64,
    /// Evaluation episodes (the fixed evaluation set of --eval-seed).
    #[arg(long, default_value_t = 100)]
    pub eval_episodes: usize,
    /// Search iterations per evaluation decision.
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    pub eval_iterations: u32,
    /// Belief modes of the evaluations.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [BeliefMode::Omniscient, BeliefMode::Pf])]
    pub eval_beliefs: Vec<BeliefMode>,
    /// Checkpoint every this many samples (and at every evaluation).
    #[arg(long, default_value_t = 5_000)]
    pub checkpoint_every: u64,
    /// Model preset of self-play and the evaluations.
    #[arg(long, value_enum, default_value_t = DEFAULT_MODEL)]
    pub model: ModelArg,
    /// Warm start: the initial network from this weights file (e.g. a run's
    /// `network-<samples>.safetensors` snapshot) instead of a fresh initialisation. The replay
    /// memory and the optimiser's momentum start empty.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Which state each step's lane changes and accelerations come from, in self-play, the
    /// run's evaluations and `select` [default: the preset's own, sequential]; `simultaneous` is
    /// the authors' order (`--model authors` only). Stored in the run's checkpoints and
    /// summary.
    #[arg(long, value_enum)]
    pub traffic_update: Option<TrafficUpdateArg>,
}

/// Runs `zerodrive train`.
pub fn run(a: Args) -> Result<()> {
    use zerodrive_sim::training::{self, TrainOptions};
    let case: Case = a.case.into();
    // The same refusal as `eval --traffic-update` (the preset), before any work.
    model_of(a.model, case, a.traffic_update)?;
    let opts = TrainOptions {
        samples: a.samples,
        seed: a.seed,
        iterations: a.iterations,
        episodes_per_round: a.episodes_per_round,
        replay_capacity: a.replay,
        start_training: a.start_training,
        eval_every: a.eval_every,
        eval_episodes: a.eval_episodes,
        eval_iterations: a.eval_iterations,
        eval_beliefs: a
            .eval_beliefs
            .iter()
            .map(|b| b.name().to_string())
            .collect(),
        checkpoint_every: a.checkpoint_every,
        model: Preset::from(a.model).name().to_string(),
        init: a.init.map(|p| p.display().to_string()),
        traffic_update: a
            .traffic_update
            .map(|u| TrafficUpdate::from(u).name().to_string()),
        ..TrainOptions::paper(case)
    };
    let workers = a
        .workers
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let out = training::run(&opts, &a.out, workers, a.resume, true)?;
    let s = &out.state;
    eprintln!(
        "{} samples, {} episodes, {} mini-batches, {:.0} s; wrote {}/{{network.safetensors,summary.json,progress.csv,evaluations.csv}}",
        s.samples,
        s.episodes,
        s.minibatches,
        s.wall_s,
        a.out.display()
    );
    for e in &s.last_evaluation {
        out!("{}", e.table());
    }
    Ok(())
}
