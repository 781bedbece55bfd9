//! AlphaGo Zero-style training of the network (Algorithm 2, MODEL.md §5–6): self-play with MCTS/NN in
//! training mode, a replay memory, mini-batch SGD, evaluations on the fixed evaluation episodes,
//! checkpoints and exact resumption.
//!
//! - [`targets`]: `z_i` of Eq. (6).
//! - [`replay`]: the replay memory (100,000 samples, FIFO, uniform mini-batches).
//! - [`selfplay`]: one training episode → samples.
//! - [`checkpoint`]: the run's state in one file, written atomically.
//!
//! # How a run proceeds
//! Episodes are played in **rounds** of `episodes_per_round` (default 8), in parallel on
//! `--workers` threads, every episode of a round with the network as it was when the round
//! started. The learner then takes the round's episodes in episode order: it adds each episode's
//! `n_new` samples to the memory and, once the memory holds `start_training` (20,000) samples,
//! trains `n_new` mini-batches of 32 drawn uniformly from it — the paper's "after each finished
//! episode, the network was trained on n_new mini-batches". Every `eval_every` (20,000) samples,
//! and once before training, the current network is evaluated greedily (no noise, most visited
//! action) on the fixed evaluation episodes, with the search on the observed vehicles and their
//! true drivers (`omniscient`) and with the particle filter (`pf`).
//!
//! # How this differs from the paper, and why
//! The authors ran 20 asynchronous workers whose network calls were queued and batched on a GPU,
//! with one learner updating the shared network concurrently; which network version a worker used
//! depended on timing. Here the workers are CPU threads that each run the core's own f32 forward
//! pass per search iteration (a batch of one is what the embedded planner runs, and batching
//! across threads would need the asynchronous, timing-dependent queue), and the learner runs
//! between rounds. The network a self-play episode uses is therefore at most one round (8
//! episodes) old — comparable to the lag of 20 asynchronous workers — and a run is a pure function
//! of its options: the same seed gives the same weights, bit for bit, for any number of workers,
//! and `--resume` continues exactly where a checkpoint left off. Every random choice comes from
//! the seed: episode `i` of the run uses episode seed `episode_seed(training_seed(S), i)` (never
//! the evaluation seeds), mini-batch `k` draws from its own stream of `S`.
//!
//! During self-play the search uses the true driver parameters of the observed vehicles, as the
//! authors' published runs did; the stored state is the observed one.

pub mod checkpoint;
pub mod replay;
pub mod select;
pub mod selfplay;
pub mod targets;

use crate::{Error, Result};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use zerodrive_core::network::{ActivationRanges, NetworkWeights};
use zerodrive_core::rng::splitmix64;
use zerodrive_core::search::SearchConfig;
use zerodrive_core::{Case, GenerativeModel, Params, Preset, Rng, TrafficUpdate};

use crate::agents::{Agent, BeliefMode, Net, SearchAgent};
use crate::eval::{Summary, evaluate};
use crate::seeds::episode_seed;
use crate::trainer::{Batch, TrainConfig, Trainer};
use crate::weights_io;
use checkpoint::Checkpoint;
use replay::ReplayMemory;

/// Everything that defines a training run (stored in its checkpoints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    /// `continuous` or `exit`.
    pub case: String,
    /// Stop once this many samples were added (checked after every round).
    pub samples: u64,
    /// Run seed.
    pub seed: u64,
    /// Search iterations per self-play decision, the paper's `n`.
    pub iterations: u32,
    /// Episodes played in parallel with one network version.
    pub episodes_per_round: usize,
    /// Replay memory size `M_replay`.
    pub replay_capacity: usize,
    /// Samples in memory before learning starts, `N_start`.
    pub start_training: usize,
    /// Mini-batch size `M_mini`.
    pub batch_size: usize,
    /// Evaluate every this many added samples.
    pub eval_every: u64,
    /// Evaluation episodes (of `eval_seed`, the fixed evaluation set).
    pub eval_episodes: usize,
    /// Seed of the evaluation episodes.
    pub eval_seed: u64,
    /// Search iterations per evaluation decision.
    pub eval_iterations: u32,
    /// Belief modes evaluated (`omniscient`, `pf`, `true-state`).
    pub eval_beliefs: Vec<String>,
    /// Write a checkpoint every this many samples (and at every evaluation).
    pub checkpoint_every: u64,
    /// The model preset (`authors` or `paper-text`); runs from before presets are `paper-text`.
    #[serde(default = "paper_text")]
    pub model: String,
    /// The initial network: `None`, Glorot initialisation from `seed`; `Some(file)`, a weights
    /// file — a *warm start* from, e.g., a snapshot an earlier run left in its folder. Only the
    /// network carries over: the replay memory and the optimiser's momentum start empty, so a
    /// warm start is not the earlier run continued (that is `--resume`, from its checkpoint).
    #[serde(default)]
    pub init: Option<String>,
    /// The traffic update of the run's model, `sequential` or `simultaneous` (MODEL.md §7;
    /// `zerodrive train --traffic-update`); `None` — every run from before the option — is the
    /// preset's own order. `simultaneous` needs the `authors` preset
    /// ([`TrainOptions::generative_model`] refuses it otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traffic_update: Option<String>,
}

fn paper_text() -> String {
    Preset::PaperText.name().to_string()
}

impl TrainOptions {
    /// The paper's settings for `case` (MODEL.md §5–6), 120,000 samples.
    pub fn paper(case: Case) -> Self {
        Self {
            case: case.name().to_string(),
            samples: 120_000,
            seed: 1,
            iterations: 2000,
            episodes_per_round: 8,
            replay_capacity: 100_000,
            start_training: 20_000,
            batch_size: 32,
            eval_every: 20_000,
            eval_episodes: 100,
            eval_seed: 1,
            eval_iterations: 2000,
            eval_beliefs: vec!["omniscient".into(), "pf".into()],
            checkpoint_every: 5_000,
            model: paper_text(),
            init: None,
            traffic_update: None,
        }
    }

    /// The model preset.
    pub fn preset(&self) -> Result<Preset> {
        Preset::from_name(&self.model)
            .ok_or_else(|| format!("unknown model {:?} (authors or paper-text)", self.model).into())
    }

    /// The generative model of the run: its preset and case, and its traffic update if the
    /// run names one.
    pub fn generative_model(&self) -> Result<GenerativeModel> {
        let case = self.case()?;
        let mut params = Params::preset(self.preset()?, case);
        if let Some(update) = &self.traffic_update {
            params.traffic_update = TrafficUpdate::from_name(update).ok_or_else(|| {
                format!("unknown traffic update {update:?} (sequential or simultaneous)")
            })?;
        }
        GenerativeModel::new(params, case).map_err(|e| {
            format!(
                "the run's model ({}, traffic update {}) is not valid: {e}",
                self.model,
                self.traffic_update.as_deref().unwrap_or("the preset's own")
            )
            .into()
        })
    }

    /// The test case.
    pub fn case(&self) -> Result<Case> {
        match self.case.as_str() {
            "continuous" => Ok(Case::Continuous),
            "exit" => Ok(Case::Exit),
            c => Err(format!("unknown case {c:?} (continuous or exit)").into()),
        }
    }

    fn beliefs(&self) -> Result<Vec<BeliefMode>> {
        self.eval_beliefs
            .iter()
            .map(|b| {
                <BeliefMode as clap::ValueEnum>::from_str(b, false)
                    .map_err(|_| Error::from(format!("unknown belief mode {b:?}")))
            })
            .collect()
    }

    /// Checks the options before a run starts.
    pub fn validate(&self) -> Result<()> {
        self.case()?;
        self.preset()?;
        self.beliefs()?;
        let positive = [
            ("iterations", self.iterations as u64),
            ("episodes_per_round", self.episodes_per_round as u64),
            ("replay_capacity", self.replay_capacity as u64),
            ("batch_size", self.batch_size as u64),
            ("eval_every", self.eval_every),
            ("eval_iterations", self.eval_iterations as u64),
            ("checkpoint_every", self.checkpoint_every),
        ];
        match positive.iter().find(|(_, v)| *v == 0) {
            Some((name, _)) => Err(format!("{name} must be at least 1").into()),
            None => Ok(()),
        }
    }

    /// Whether `other` describes the same run (everything but the sample target).
    fn same_run(&self, other: &Self) -> bool {
        Self {
            samples: 0,
            ..self.clone()
        } == Self {
            samples: 0,
            ..other.clone()
        }
    }
}

/// The seed the training episodes are drawn from: disjoint from the evaluation seeds (1) and the
/// validation seeds used for decisions (7000+, 100+).
pub fn training_seed(seed: u64) -> u64 {
    splitmix64(seed ^ 0x7a1e_5eed_0000_0000)
}

/// The counters of a run, saved in every checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// The run's options.
    pub options: TrainOptions,
    /// Samples added so far.
    pub samples: u64,
    /// Episodes played so far.
    pub episodes: u64,
    /// Mini-batches trained so far.
    pub minibatches: u64,
    /// The sample count at which the next evaluation is due.
    pub next_eval: u64,
    /// The sample count at which the next checkpoint is due.
    pub next_checkpoint: u64,
    /// Wall time spent in the run, over all its sessions (s).
    pub wall_s: f64,
    /// Worker threads of each session, in order (provenance).
    pub workers: Vec<usize>,
    /// `progress.csv` so far: one row per round.
    pub progress_csv: String,
    /// `evaluations.csv` so far: one row per evaluation and belief mode.
    pub evaluations_csv: String,
    /// The latest evaluation summaries, one per belief mode.
    pub last_evaluation: Vec<Summary>,
}

/// Header of `progress.csv`.
pub const PROGRESS_HEADER: &str = "samples,episodes,minibatches,wall_s,mean_loss,\
                                   episode_reward_per_step,episode_success\n";
/// Header of `evaluations.csv`.
pub const EVALUATIONS_HEADER: &str = "samples,episodes,wall_s,belief,reward_per_step,\
    reward_per_step_stderr,mean_speed,mean_speed_stderr,success_rate,mean_exit_time_s,\
    idle,acc_down,acc_up,right,left,collisions\n";

/// What a finished (or interrupted) run leaves behind.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// The final counters.
    pub state: RunState,
    /// The final weights.
    pub weights: NetworkWeights,
}

fn eval_row(state: &RunState, s: &Summary) -> String {
    let d = &s.action_distribution;
    let opt = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_default();
    format!(
        "{},{},{:.1},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
        state.samples,
        state.episodes,
        state.wall_s,
        s.belief.clone().unwrap_or_default(),
        s.reward_per_step,
        s.reward_per_step_stderr,
        s.mean_speed,
        s.mean_speed_stderr,
        opt(s.success_rate),
        opt(s.mean_exit_time_s.flatten()),
        d.idle,
        d.acc_down,
        d.acc_up,
        d.right,
        d.left,
        s.collisions
    )
}

/// Evaluates `weights` greedily on the options' evaluation episodes, once per belief mode.
pub fn evaluate_weights(opts: &TrainOptions, weights: &NetworkWeights) -> Result<Vec<Summary>> {
    let model = opts.generative_model()?;
    let mut out = Vec::new();
    for belief in opts.beliefs()? {
        let make = || -> Box<dyn Agent> {
            Box::new(SearchAgent::new(
                SearchConfig::MCTS_NN,
                opts.eval_iterations,
                belief,
                Net::F32(Box::new(weights.clone())),
            ))
        };
        let mut s = evaluate(
            &model,
            "mcts-nn",
            make,
            opts.eval_episodes,
            opts.eval_seed,
            false,
        )?;
        s.iterations = Some(opts.eval_iterations);
        s.belief = Some(belief.name().to_string());
        out.push(s);
    }
    Ok(out)
}

/// Where a run keeps its files.
pub struct RunDir(pub PathBuf);

impl RunDir {
    /// The checkpoint file.
    pub fn checkpoint(&self) -> PathBuf {
        self.0.join("checkpoint.safetensors")
    }
    /// The exported network (weights + int8 calibration).
    pub fn network(&self) -> PathBuf {
        self.0.join("network.safetensors")
    }
    /// The run's summary with provenance.
    pub fn summary(&self) -> PathBuf {
        self.0.join("summary.json")
    }
    fn write(&self, name: &str, text: &str) -> Result<()> {
        let p = self.0.join(name);
        std::fs::write(&p, text).map_err(|e| format!("cannot write {}: {e}", p.display()).into())
    }
}

/// Runs (or with `resume`, continues) a training run in `dir` on `workers` threads.
///
/// With `resume`, the options must describe the same run as the checkpoint's (only the sample
/// target may grow); without it, `dir` must not hold a checkpoint yet.
pub fn run(
    opts: &TrainOptions,
    dir: &Path,
    workers: usize,
    resume: bool,
    progress: bool,
) -> Result<RunOutcome> {
    opts.validate()?;
    let model = opts.generative_model()?;
    let run_dir = RunDir(dir.to_path_buf());
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let config = TrainConfig::default();
    let (mut state, mut trainer, mut memory) = if resume {
        let c = Checkpoint::read(&run_dir.checkpoint())?;
        if !c.state.options.same_run(opts) {
            return Err(format!(
                "{} holds a different run: {:?}",
                run_dir.checkpoint().display(),
                c.state.options
            )
            .into());
        }
        let trainer = Trainer::restore(&c.weights, &c.velocity, config)?;
        let mut state = c.state;
        state.options.samples = opts.samples;
        (state, trainer, c.memory)
    } else {
        if run_dir.checkpoint().exists() {
            return Err(format!(
                "{} already holds a run; pass --resume to continue it",
                dir.display()
            )
            .into());
        }
        let init = match &opts.init {
            Some(file) => weights_io::read(Path::new(file))?.0,
            None => NetworkWeights::initialised(opts.seed),
        };
        let state = RunState {
            options: opts.clone(),
            samples: 0,
            episodes: 0,
            minibatches: 0,
            next_eval: 0,
            next_checkpoint: opts.checkpoint_every,
            wall_s: 0.0,
            workers: Vec::new(),
            progress_csv: PROGRESS_HEADER.to_string(),
            evaluations_csv: EVALUATIONS_HEADER.to_string(),
            last_evaluation: Vec::new(),
        };
        let trainer = Trainer::new(&init, config)?;
        (state, trainer, ReplayMemory::new(opts.replay_capacity))
    };
    state.workers.push(workers);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers.max(1))
        .build()
        .map_err(|e| format!("cannot start {workers} worker threads: {e}"))?;
    let bar = if progress {
        ProgressBar::new(opts.samples)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} samples, {per_sec}, {elapsed} (eta {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_position(state.samples);
    bar.reset_eta();
    let session_start = Instant::now();
    let wall_at_start = state.wall_s;
    let wall = |start: &Instant| wall_at_start + start.elapsed().as_secs_f64();
    let save = |state: &RunState, trainer: &Trainer, memory: &ReplayMemory| {
        run_dir.write("progress.csv", &state.progress_csv)?;
        run_dir.write("evaluations.csv", &state.evaluations_csv)?;
        Checkpoint::write(&run_dir.checkpoint(), state, trainer, memory)
    };

    loop {
        if state.samples >= state.next_eval {
            state.wall_s = wall(&session_start);
            let w = trainer.weights()?;
            let summaries = pool.install(|| evaluate_weights(&state.options, &w))?;
            for s in &summaries {
                state.evaluations_csv += &eval_row(&state, s);
            }
            // Keep the evaluated network, so a checkpoint can be chosen later on validation
            // seeds (never on these evaluation results).
            let (calib, _) = calibration(&w, &memory, &model);
            let snapshot = select::snapshot_path(&run_dir.0, state.samples);
            std::fs::write(&snapshot, weights_io::to_safetensors(&w, &calib)?)
                .map_err(|e| format!("cannot write {}: {e}", snapshot.display()))?;
            bar.set_message(last_eval_message(&summaries));
            state.last_evaluation = summaries;
            while state.next_eval <= state.samples {
                state.next_eval += opts.eval_every;
            }
            state.wall_s = wall(&session_start);
            save(&state, &trainer, &memory)?;
        }
        if state.samples >= opts.samples {
            break;
        }
        // One round: episodes in parallel with the current network, then the learner.
        let weights = trainer.weights()?;
        let first = state.episodes;
        let seeds: Vec<u64> = (first..first + opts.episodes_per_round as u64)
            .map(|i| episode_seed(training_seed(opts.seed), i))
            .collect();
        let episodes = pool.install(|| {
            seeds
                .par_iter()
                .map(|&s| selfplay::play(&model, &weights, opts.iterations, s))
                .collect::<Result<Vec<_>, _>>()
        })?;
        let (mut loss_sum, mut loss_n) = (0.0f64, 0u64);
        let (mut reward_sum, mut successes) = (0.0f64, 0u32);
        for ep in &episodes {
            for s in &ep.samples {
                memory.push(*s);
            }
            let n_new = ep.samples.len() as u64;
            state.samples += n_new;
            state.episodes += 1;
            reward_sum += ep.result.reward_per_step();
            successes += ep.result.success as u32;
            if memory.len() >= opts.start_training {
                for _ in 0..n_new {
                    let mut rng = Rng::with_stream(opts.seed, splitmix64(state.minibatches));
                    let batch = Batch::new(&memory.minibatch(opts.batch_size, &mut rng))?;
                    loss_sum += trainer.step(&batch)? as f64;
                    loss_n += 1;
                    state.minibatches += 1;
                }
            }
        }
        state.wall_s = wall(&session_start);
        let n_eps = episodes.len().max(1) as f64;
        state.progress_csv += &format!(
            "{},{},{},{:.1},{},{},{}\n",
            state.samples,
            state.episodes,
            state.minibatches,
            state.wall_s,
            if loss_n > 0 {
                (loss_sum / loss_n as f64).to_string()
            } else {
                String::new()
            },
            reward_sum / n_eps,
            successes as f64 / n_eps,
        );
        bar.set_position(state.samples);
        if state.samples >= state.next_checkpoint {
            if progress && !std::io::stderr().is_terminal() {
                // A log file gets no progress bar: one line per checkpoint instead.
                eprintln!(
                    "{} samples, {} episodes, {:.0} s, {}",
                    state.samples,
                    state.episodes,
                    state.wall_s,
                    last_eval_message(&state.last_evaluation)
                );
            }
            while state.next_checkpoint <= state.samples {
                state.next_checkpoint += opts.checkpoint_every;
            }
            save(&state, &trainer, &memory)?;
        }
    }
    bar.finish_and_clear();
    state.wall_s = wall(&session_start);
    save(&state, &trainer, &memory)?;
    let weights = trainer.weights()?;
    export(&run_dir, &state, &weights, &memory)?;
    Ok(RunOutcome { state, weights })
}

fn last_eval_message(summaries: &[Summary]) -> String {
    summaries
        .iter()
        .map(|s| match s.success_rate {
            Some(r) => format!(
                "{}: {:.0}% exit",
                s.belief.as_deref().unwrap_or(""),
                r * 100.0
            ),
            None => format!(
                "{}: r̄ {:.3}",
                s.belief.as_deref().unwrap_or(""),
                s.reward_per_step
            ),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Provenance of an exported network (`summary.json`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunSummary {
    /// The run's options.
    pub options: TrainOptions,
    /// Samples trained on.
    pub samples: u64,
    /// Self-play episodes.
    pub episodes: u64,
    /// Mini-batches.
    pub minibatches: u64,
    /// Wall time of the run over all sessions (s).
    pub wall_s: f64,
    /// Worker threads of each session.
    pub workers: Vec<usize>,
    /// Logical CPUs of the machine that finished the run.
    pub cpus: usize,
    /// Git commit of the code that finished the run.
    pub source_commit: String,
    /// The last evaluation, per belief mode (f32 network, greedy).
    pub last_evaluation: Vec<Summary>,
    /// States the int8 calibration ran on.
    pub calibration: String,
}

impl RunSummary {
    /// The `summary.json` of the finished run in `run_dir`.
    pub fn read(run_dir: &Path) -> Result<Self> {
        let path = RunDir(run_dir.to_path_buf()).summary();
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()).into())
    }
}

/// The recorded IDM/MOBIL states every int8 calibration includes (20 episodes of the calibration
/// seeds 7000+), and how [`calibration`]'s description names them.
fn recorded_calibration_states(model: &GenerativeModel) -> Vec<zerodrive_core::network::Features> {
    weights_io::recorded_features(model, 20, 7000)
}
const RECORDED_CALIBRATION: &str = "20 IDM/MOBIL episodes, seed 7000";

/// The int8 activation ranges of `weights` — the same for the exported network and every
/// snapshot — and what they were calibrated on.
///
/// The ranges cover the states the agent visits *and* IDM/MOBIL's (20 episodes of the calibration
/// seeds 7000+): calibrated on the replay memory alone, the trained continuous network clipped
/// activations on states it rarely visits and its int8 argmax agreed with f32 on only 98.95 % of
/// recorded IDM/MOBIL states. The ranges are per-point minima and maxima, so they are the union of
/// the two sets' ranges ([`merge_ranges`]).
fn calibration(
    weights: &NetworkWeights,
    memory: &ReplayMemory,
    model: &GenerativeModel,
) -> (ActivationRanges, String) {
    let mut features: Vec<_> = memory.samples().iter().map(|s| s.features).collect();
    let replay_states = features.len();
    features.extend(recorded_calibration_states(model));
    let text = format!(
        "{replay_states} replay-memory states of the run + {} states of {RECORDED_CALIBRATION}",
        features.len() - replay_states
    );
    (weights_io::calibrate(weights, &features), text)
}

/// The commands after `train` that made an exported file.
fn export_commands(
    run_dir: &Path,
    weights_dir: &Path,
    snapshot: Option<u64>,
    selection: Option<&serde_json::Value>,
) -> String {
    let run = run_dir.display();
    let weights = if weights_dir == Path::new("weights") {
        String::new()
    } else {
        format!(" --weights {}", weights_dir.display())
    };
    match (snapshot, selection) {
        (None, _) => format!("; zerodrive export --run {run}{weights}"),
        (Some(n), None) => format!("; zerodrive export --run {run}{weights} --snapshot {n}"),
        (Some(n), Some(sel)) => format!(
            "; zerodrive select --run {run} --from {} --episodes {} --seed {}; \
             zerodrive export --run {run}{weights} --snapshot {n}",
            sel["from_samples"], sel["episodes"], sel["seed"]
        ),
    }
}

/// The union of two sets of activation ranges: what calibrating on both sets of states gives.
pub fn merge_ranges(a: &ActivationRanges, b: &ActivationRanges) -> ActivationRanges {
    let mut out = *a;
    for (o, r) in out.ranges.iter_mut().zip(b.ranges.iter()) {
        o[0] = o[0].min(r[0]);
        o[1] = o[1].max(r[1]);
    }
    out
}

/// Writes the run's network (weights + int8 ranges, [`calibration`]) and its summary.
fn export(
    dir: &RunDir,
    state: &RunState,
    weights: &NetworkWeights,
    memory: &ReplayMemory,
) -> Result<()> {
    let (calib, calibration) = calibration(weights, memory, &state.options.generative_model()?);
    let bytes = weights_io::to_safetensors(weights, &calib)?;
    std::fs::write(dir.network(), bytes)?;
    let summary = RunSummary {
        options: state.options.clone(),
        samples: state.samples,
        episodes: state.episodes,
        minibatches: state.minibatches,
        wall_s: state.wall_s,
        workers: state.workers.clone(),
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        source_commit: weights_io::source_commit(),
        last_evaluation: state.last_evaluation.clone(),
        calibration,
    };
    let json = serde_json::to_string_pretty(&summary)?;
    dir.write("summary.json", &(json + "\n"))
}

/// Copies a network of the run in `run_dir` to `weights_dir/<case>.safetensors` (checked by the
/// same parser as the build) and replaces that case's entry of `weights_dir/manifest.json` with
/// the run's provenance.
///
/// `snapshot: None` copies the run's last network. `Some(samples)` copies the snapshot taken at
/// that evaluation instead, with its int8 ranges widened to include the recorded IDM/MOBIL states
/// (`calibration`; snapshots written before that rule have replay-memory ranges only, and the
/// union makes them equal to what the rule gives); the manifest then records that snapshot's
/// samples, wall time and evaluation rows, and the run's `selection.json` when it chose it.
pub fn export_to_weights(run_dir: &Path, weights_dir: &Path, snapshot: Option<u64>) -> Result<()> {
    let dir = RunDir(run_dir.to_path_buf());
    let summary = RunSummary::read(run_dir)?;
    let case = summary.options.case()?;
    let (bytes, samples, calibration, evaluation, selection) = match snapshot {
        None => {
            let bytes = std::fs::read(dir.network())
                .map_err(|e| format!("cannot read {}: {e}", dir.network().display()))?;
            weights_io::from_safetensors(&bytes)
                .map_err(|e| format!("{}: {e}", dir.network().display()))?;
            let evaluation = serde_json::to_value(&summary)?;
            let calibration = summary.calibration.clone();
            (bytes, summary.samples, calibration, evaluation, None)
        }
        Some(n) => {
            let path = select::snapshot_path(run_dir, n);
            let (w, ranges) = weights_io::read(&path)?;
            let recorded = recorded_calibration_states(&summary.options.generative_model()?);
            let calib = merge_ranges(&ranges, &weights_io::calibrate(&w, &recorded));
            let bytes = weights_io::to_safetensors(&w, &calib)?;
            let csv = std::fs::read_to_string(run_dir.join("evaluations.csv")).map_err(|e| {
                format!(
                    "cannot read {}: {e}",
                    run_dir.join("evaluations.csv").display()
                )
            })?;
            let rows: Vec<&str> = csv
                .lines()
                .filter(|l| l.split(',').next() == Some(&n.to_string()))
                .collect();
            let wall_s: Option<f64> = rows
                .first()
                .and_then(|l| l.split(',').nth(2))
                .and_then(|w| w.parse().ok());
            let evaluation = serde_json::json!({
                "snapshot_samples": n,
                "wall_s_to_snapshot": wall_s,
                "evaluations_csv_header": EVALUATIONS_HEADER.trim_end(),
                "evaluations_csv_rows": rows,
                "run": summary,
            });
            let selection = select::stored(run_dir)
                .filter(|s| s.chosen == n)
                .map(serde_json::to_value)
                .transpose()?;
            let calibration = format!(
                "the replay memory at the snapshot + {RECORDED_CALIBRATION} \
                 (snapshot ranges ∪ recorded ranges)"
            );
            (bytes, n, calibration, evaluation, selection)
        }
    };
    let file = format!("{}.safetensors", case.name());
    std::fs::create_dir_all(weights_dir)
        .map_err(|e| format!("cannot create {}: {e}", weights_dir.display()))?;
    let path = weights_dir.join(&file);
    std::fs::write(&path, &bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let manifest_path = weights_dir.join("manifest.json");
    let mut manifest: Vec<serde_json::Value> = std::fs::read_to_string(&manifest_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();
    manifest.retain(|e| e["case"] != case.name());
    let o = &summary.options;
    let entry = weights_io::ManifestEntry {
        case: case.name().into(),
        file,
        status: "trained".into(),
        training_samples: samples,
        seed: o.seed,
        calibration,
        source_commit: summary.source_commit.clone(),
        command: format!(
            "zerodrive train --case {} --model {} --out {} --samples {} --seed {} --iterations {} \
             --eval-every {} --eval-episodes {} --eval-beliefs {}{}{}{}",
            o.case,
            // Always named: the default changed once (to `authors`, session 8).
            o.model,
            run_dir.display(),
            o.samples,
            o.seed,
            o.iterations,
            o.eval_every,
            o.eval_episodes,
            o.eval_beliefs.join(","),
            // A warm start names the network it began from (that file's own manifest entry, or
            // its run's README, says how it was made).
            o.init
                .as_ref()
                .map_or(String::new(), |f| format!(" --init {f}")),
            o.traffic_update
                .as_ref()
                .map_or(String::new(), |u| format!(" --traffic-update {u}")),
            export_commands(run_dir, weights_dir, snapshot, selection.as_ref()),
        ),
        evaluation: Some(evaluation),
        selection,
    };
    manifest.push(serde_json::to_value(entry)?);
    manifest.sort_by_key(|e| e["case"].as_str().unwrap_or_default().to_string());
    let text = serde_json::to_string_pretty(&manifest)?;
    std::fs::write(&manifest_path, text + "\n")
        .map_err(|e| format!("cannot write {}: {e}", manifest_path.display()).into())
}
