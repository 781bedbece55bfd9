//! `zerodrive`: the command line of the zerodrive host crate.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use zerodrive_core::{Case, GenerativeModel, Preset};
use zerodrive_sim::agents::{
    AgentKind, AgentOptions, BeliefMode, DEFAULT_ITERATIONS, NetKind, NodeKind,
};
use zerodrive_sim::belief_run::{PARAMETER_NAMES, error_svg, run_belief_episode};
use zerodrive_sim::episode::{initial_state, run_from};
use zerodrive_sim::eval::evaluate;
use zerodrive_sim::render::episode_svg;
use zerodrive_sim::scenario::ScenarioKind;
use zerodrive_sim::seeds::episode_seed;

/// Tactical decisions for an automated truck on a highway (MCTS/NN, Hoel et al.).
#[derive(Parser)]
#[command(
    name = "zerodrive",
    version,
    about,
    after_help = "Examples:\n  zerodrive demo                                   # the main job, shipped defaults\n  zerodrive eval --case exit --agent mcts-nn       # 100 evaluation episodes, deployed configuration\n  zerodrive help eval                              # every subcommand has an example"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The paper's two test cases.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum CaseArg {
    /// Continuous highway driving, 200 steps.
    Continuous,
    /// Reach the exit 1000 m ahead in the rightmost lane.
    Exit,
}

/// The model preset (MODEL.md §8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
enum ModelArg {
    /// The model of the authors' code, which produced the paper's tables.
    Authors,
    /// The model as the paper's text describes it; the shipped networks were trained on it.
    #[default]
    PaperText,
}

impl From<ModelArg> for Preset {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Authors => Preset::Authors,
            ModelArg::PaperText => Preset::PaperText,
        }
    }
}

/// The agents that search (what `record` can record).
#[derive(Clone, Copy, Debug, ValueEnum)]
enum SearchAgentArg {
    /// MCTS/NN, guided by the network.
    MctsNn,
    /// Standard MCTS.
    Mcts,
}

impl From<SearchAgentArg> for AgentKind {
    fn from(a: SearchAgentArg) -> Self {
        match a {
            SearchAgentArg::MctsNn => AgentKind::MctsNn,
            SearchAgentArg::Mcts => AgentKind::Mcts,
        }
    }
}

impl From<CaseArg> for Case {
    fn from(c: CaseArg) -> Self {
        match c {
            CaseArg::Continuous => Case::Continuous,
            CaseArg::Exit => Case::Exit,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Record drives of the deployed planner (sensor view + particle filter) to a .zdlog file:
    /// every step's observation, decision, iterations and timing.
    #[command(
        display_order = 6,
        after_help = "Example: zerodrive record --case exit --episodes 1 --out drive.zdlog"
    )]
    Record {
        /// Test case.
        #[arg(long, value_enum)]
        case: CaseArg,
        /// Search agent.
        #[arg(long, value_enum, default_value_t = SearchAgentArg::MctsNn)]
        agent: SearchAgentArg,
        /// Forward pass of mcts-nn.
        #[arg(long, value_enum, default_value_t = NetKind::I8)]
        net: NetKind,
        /// Episodes (the first ones of --seed's evaluation set).
        #[arg(long, default_value_t = 1)]
        episodes: u64,
        /// Evaluation seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Iterations per decision.
        #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
        iterations: u32,
        /// What the planner's tree nodes keep of a scene (recorded in the log's header).
        #[arg(long, value_enum, default_value_t = NodeKind::Exact)]
        nodes: NodeKind,
        /// Model preset of the drive and of the planner (recorded in the log's header).
        #[arg(long, value_enum, default_value_t = ModelArg::PaperText)]
        model: ModelArg,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run the planner as an ECU process: framed requests on stdin, framed responses on stdout.
    #[command(
        display_order = 8,
        after_help = "Example: zerodrive ecu < requests.bin > responses.bin"
    )]
    Ecu,
    /// Replay a .zdlog against the planner (in process or in an `ecu` child process), check every
    /// decision is bit-identical, and report per-frame latency.
    #[command(
        display_order = 7,
        after_help = "Example: zerodrive replay drive.zdlog --via ecu"
    )]
    Replay {
        /// The log.
        log: PathBuf,
        /// Where the planner runs.
        #[arg(long, value_enum, default_value_t = zerodrive_sim::hil::Via::Inproc)]
        via: zerodrive_sim::hil::Via,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Time belief update and search per iteration and per step on recorded and worst-case
    /// scenes; report how many iterations fit into the 0.75 s step at a margin.
    #[command(
        display_order = 9,
        after_help = "Example: zerodrive budget --case exit --scenes 40"
    )]
    Budget {
        /// Test case.
        #[arg(long, value_enum, default_value_t = CaseArg::Exit)]
        case: CaseArg,
        /// Recorded decisions (from IDM/MOBIL episodes of validation seeds 9000+) besides the
        /// constructed worst cases.
        #[arg(long, default_value_t = 40)]
        scenes: usize,
        /// Forward pass.
        #[arg(long, value_enum, default_value_t = NetKind::I8)]
        net: NetKind,
        /// Fraction of the step kept free.
        #[arg(long, default_value_t = 0.5)]
        margin: f64,
        /// Iterations per decision.
        #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
        iterations: u32,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
        /// Model preset of the recorded drives and of the planner.
        #[arg(long, value_enum, default_value_t = ModelArg::PaperText)]
        model: ModelArg,
    },
    /// Planner RAM at the paper's parameters, network flash, and the measured stack of one
    /// worst-case decision.
    #[command(display_order = 10, after_help = "Example: zerodrive footprint")]
    Footprint {
        /// Skip the stack measurement.
        #[arg(long)]
        no_stack: bool,
        /// Internal: run one worst-case decision on a thread with this stack (the probe's child).
        #[arg(long, hide = true)]
        probe_stack: Option<usize>,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// The main job: MCTS/NN on the shipped int8 weights with the particle filter against
    /// IDM/MOBIL on a few exit-case episodes and the exit-special scenario, plus one SVG.
    #[command(
        display_order = 0,
        after_help = "Example: zerodrive demo --episodes 10"
    )]
    Demo {
        /// Exit-case evaluation episodes (the first of seed 1).
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
        episodes: u64,
        /// Runs of exit-special.
        #[arg(long, default_value_t = 4)]
        scenario_runs: u64,
        /// Search iterations per decision.
        #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
        iterations: u32,
        /// Where to draw episode 0.
        #[arg(long, default_value = "demo-exit.svg")]
        out: PathBuf,
    },
    /// Train the network by self-play (Algorithm 2); resumable, with checkpoints and CSV logs.
    #[cfg(feature = "train")]
    #[command(
        display_order = 11,
        after_help = "Example: cargo run --release --features train -- train --case exit --out runs/exit"
    )]
    Train(TrainArgs),
    /// Draw the paper's figures (SVG, and PNG when a font is found) from training runs and the
    /// evaluation results.
    #[cfg(all(feature = "figures", feature = "train"))]
    #[command(
        display_order = 14,
        after_help = "Example: cargo run --release --features train,figures -- figures --run runs/exit --run runs/continuous"
    )]
    Figures {
        /// Run folders of `zerodrive train` (one per case).
        #[arg(long, required = true)]
        run: Vec<PathBuf>,
        /// The folder of evaluation results (baselines/, sweep/, mcts-*.json).
        #[arg(long, default_value = "results")]
        results: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "docs/figures")]
        out: PathBuf,
    },
    /// Copy a finished run's network into the weights folder and record its provenance in the
    /// manifest (the next build bakes it into the core).
    #[cfg(feature = "train")]
    #[command(
        display_order = 13,
        after_help = "Example: cargo run --release --features train -- export --run runs/exit"
    )]
    Export {
        /// The run folder (`zerodrive train --out`).
        #[arg(long)]
        run: PathBuf,
        /// The weights folder.
        #[arg(long, default_value = "weights")]
        weights: PathBuf,
        /// Export the network the run saved at this evaluation (`network-<samples>.safetensors`)
        /// instead of its last one — e.g. the one `zerodrive select` chose.
        #[arg(long)]
        snapshot: Option<u64>,
    },
    /// Evaluate a run's saved networks on validation episodes (never the evaluation episodes) and
    /// choose the best: exit success then reward per step, or reward per step (continuous).
    /// Writes `<run>/selection.json`, which `export --snapshot` records in the manifest.
    #[cfg(feature = "train")]
    #[command(
        display_order = 12,
        after_help = "Example: cargo run --release --features train -- select --run runs/exit"
    )]
    Select {
        /// The run folder (`zerodrive train --out`), finished.
        #[arg(long)]
        run: PathBuf,
        /// Consider snapshots taken at this many samples or more.
        #[arg(long, default_value_t = 100_000)]
        from: u64,
        /// Validation episodes per snapshot.
        #[arg(long, default_value_t = 100)]
        episodes: usize,
        /// Validation seed.
        #[arg(long, default_value_t = zerodrive_sim::training::select::VALIDATION_SEED)]
        seed: u64,
        /// Threads (default: all cores). Results do not depend on it.
        #[arg(long)]
        workers: Option<usize>,
        /// Print the selection as JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Train the network by self-play — not in this build: needs `--features train`.
    #[cfg(not(feature = "train"))]
    #[command(disable_help_flag = true)]
    #[command(
        display_order = 11,
        after_help = "Example: cargo run --release --features train -- train --case exit --out runs/exit"
    )]
    Train {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
        args: Vec<String>,
    },
    /// Draw the paper's figures — not in this build: needs `--features train,figures`.
    #[cfg(not(all(feature = "figures", feature = "train")))]
    #[command(disable_help_flag = true)]
    #[command(
        display_order = 14,
        after_help = "Example: cargo run --release --features train,figures -- figures --run runs/exit --run runs/continuous"
    )]
    Figures {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
        args: Vec<String>,
    },
    /// Export a run's network to the weights folder — not in this build: needs `--features train`.
    #[cfg(not(feature = "train"))]
    #[command(disable_help_flag = true)]
    #[command(
        display_order = 13,
        after_help = "Example: cargo run --release --features train -- export --run runs/exit"
    )]
    Export {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
        args: Vec<String>,
    },
    /// Choose a run's network on validation episodes — not in this build: needs `--features train`.
    #[cfg(not(feature = "train"))]
    #[command(disable_help_flag = true)]
    #[command(
        display_order = 12,
        after_help = "Example: cargo run --release --features train -- select --run runs/exit"
    )]
    Select {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
        args: Vec<String>,
    },
    /// Write deterministically initialised (untrained) weights for both cases, with int8
    /// calibration on recorded IDM/MOBIL states, and their manifest.
    #[command(
        display_order = 15,
        after_help = "Example: zerodrive init-weights --out weights"
    )]
    InitWeights {
        /// Output folder.
        #[arg(long, default_value = "weights")]
        out: PathBuf,
        /// Initialisation seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Episodes of recorded states for the calibration (seed 7000 + episode index).
        #[arg(long, default_value_t = 20)]
        calibration_episodes: u64,
    },
    /// Run the particle filter along one episode and report its estimation error over time.
    #[command(
        display_order = 5,
        after_help = "Example: zerodrive belief --case continuous --episode 0 --out belief.svg"
    )]
    Belief {
        /// Test case.
        #[arg(long, value_enum)]
        case: CaseArg,
        /// Evaluation seed (the episode is episode `--episode` of that seed's set).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Which episode of the seed's set.
        #[arg(long, default_value_t = 0)]
        episode: u64,
        /// Agent driving the ego.
        #[arg(long, value_enum, default_value_t = AgentKind::IdmMobil)]
        agent: AgentKind,
        /// Model preset.
        #[arg(long, value_enum, default_value_t = ModelArg::PaperText)]
        model: ModelArg,
        /// Where to write the error plot (SVG).
        #[arg(long, default_value = "belief-error.svg")]
        out: PathBuf,
        /// Print the whole trace as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Run one of the paper's hand-built situations with an agent.
    #[command(
        display_order = 4,
        after_help = "Example: zerodrive scenario exit-special --agent mcts-nn --runs 4"
    )]
    Scenario {
        /// Which scenario.
        #[arg(value_enum)]
        name: ScenarioKind,
        /// Agent.
        #[arg(long, value_enum)]
        agent: AgentKind,
        /// Seed of the first run's traffic noise (and agent stream); run k uses seed + k.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Runs, each with its own noise: one run of a noisy scenario proves little.
        #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u64).range(1..))]
        runs: u64,
        /// Search iterations per decision (mcts, mcts-nn).
        #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
        iterations: u32,
        /// What the search starts from (mcts, mcts-nn) [default: pf, the deployed configuration].
        #[arg(long, value_enum)]
        belief: Option<BeliefMode>,
        /// Forward pass of mcts-nn [default: i8, the deployed path].
        #[arg(long, value_enum)]
        net: Option<NetKind>,
        /// Model preset.
        #[arg(long, value_enum, default_value_t = ModelArg::PaperText)]
        model: ModelArg,
        /// Also draw the first run as SVG.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Evaluate an agent on the fixed seeded episodes.
    #[command(
        display_order = 1,
        after_help = "Example: zerodrive eval --case exit --agent mcts-nn --json > exit.json"
    )]
    Eval {
        /// Test case.
        #[arg(long, value_enum)]
        case: CaseArg,
        /// Agent.
        #[arg(long, value_enum)]
        agent: AgentKind,
        /// Number of episodes.
        #[arg(long, default_value_t = 100)]
        episodes: usize,
        /// Evaluation seed: the same seed gives the same episodes and numbers, bit for bit.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Search iterations per decision (mcts, mcts-nn), the paper's n [default: 2000].
        #[arg(long, value_parser = parse_iterations)]
        iterations: Option<u32>,
        /// What the search starts from (mcts, mcts-nn): the whole true state, the observation
        /// with true drivers, or the observation with the particle filter's drivers
        /// [default: pf, the deployed configuration].
        #[arg(long, value_enum)]
        belief: Option<BeliefMode>,
        /// Forward pass of mcts-nn: int8 (the deployed path) or f32 [default: i8].
        #[arg(long, value_enum)]
        net: Option<NetKind>,
        /// Weights file for mcts-nn instead of the weights baked into the core.
        #[arg(long)]
        weights: Option<PathBuf>,
        /// What the search tree's nodes keep of a scene (mcts, mcts-nn): the scene itself, or
        /// the compact 156-byte node of the 512 KiB controller [default: exact].
        #[arg(long, value_enum)]
        nodes: Option<NodeKind>,
        /// Model preset of the simulation and of the search's generative model.
        #[arg(long, value_enum, default_value_t = ModelArg::PaperText)]
        model: ModelArg,
        /// Print one JSON object on stdout instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Compare two `eval --json` results of the same episodes episode by episode: the paired mean
    /// speed difference (a − b) with its standard error.
    #[command(
        display_order = 2,
        after_help = "Example: zerodrive compare exit-a.json exit-b.json"
    )]
    Compare {
        /// First evaluation (JSON of `eval --json`).
        a: PathBuf,
        /// Second evaluation, same case, seed and episodes.
        b: PathBuf,
        /// Print JSON instead of a line of text.
        #[arg(long)]
        json: bool,
    },
    /// Draw one episode (initial state, final state, ego trace) as SVG.
    #[command(
        display_order = 3,
        after_help = "Example: zerodrive render --case exit --agent mcts-nn --episode 0 --out exit0.svg"
    )]
    Render {
        /// Test case.
        #[arg(long, value_enum)]
        case: CaseArg,
        /// Agent.
        #[arg(long, value_enum)]
        agent: AgentKind,
        /// Evaluation seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Which episode of that seed's evaluation set.
        #[arg(long, default_value_t = 0)]
        episode: u64,
        /// Search iterations per decision (mcts, mcts-nn).
        #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
        iterations: u32,
        /// What the search starts from (mcts, mcts-nn) [default: pf, the deployed configuration].
        #[arg(long, value_enum)]
        belief: Option<BeliefMode>,
        /// Forward pass of mcts-nn [default: i8, the deployed path].
        #[arg(long, value_enum)]
        net: Option<NetKind>,
        /// Model preset.
        #[arg(long, value_enum, default_value_t = ModelArg::PaperText)]
        model: ModelArg,
        /// Output SVG file.
        #[arg(long)]
        out: PathBuf,
    },
}

/// The search options of `render` and `scenario`: the deployed configuration (particle filter,
/// int8) unless the flags say otherwise; flags that do not apply to `agent` are refused.
fn search_options(
    agent: AgentKind,
    iterations: u32,
    belief: Option<BeliefMode>,
    net: Option<NetKind>,
) -> Result<AgentOptions, String> {
    refuse_inapplicable(
        agent,
        &[
            ("--belief", belief.is_some(), AgentKind::is_search),
            ("--net", net.is_some(), |a| a == AgentKind::MctsNn),
        ],
    )?;
    Ok(AgentOptions {
        iterations,
        belief: belief.unwrap_or(BeliefMode::Pf),
        net: net.unwrap_or_default(),
        ..AgentOptions::default()
    })
}

/// One line saying what a search agent runs with.
fn describe_search(agent: AgentKind, opts: &AgentOptions) -> String {
    let net = match (agent, opts.net) {
        (AgentKind::MctsNn, NetKind::I8) => ", int8 network",
        (AgentKind::MctsNn, NetKind::F32) => ", f32 network",
        _ => "",
    };
    format!(
        "{}: n = {}, belief {}{net}",
        agent.name(),
        opts.iterations,
        opts.belief.name()
    )
}

/// The one output path of the subcommands: `value` as one line of JSON on stdout (`--json`), or
/// the readable `text` (ending with a newline).
fn output<T: serde::Serialize>(
    json: bool,
    value: &T,
    text: impl FnOnce() -> String,
) -> Result<(), String> {
    if json {
        println!(
            "{}",
            serde_json::to_string(value).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", text());
    }
    Ok(())
}

/// The error of a subcommand whose feature this build lacks: how to get a build that has it.
#[allow(dead_code)] // unused in a build with every feature
fn not_built(command: &str, features: &str) -> String {
    format!(
        "`zerodrive {command}` is not in this build: it needs the `{features}` feature(s) — \
         run `cargo run --release --features {features} -- {command} …` (candle/plotters take a \
         few minutes to compile)"
    )
}

/// Parses `--iterations`: 1 …
/// [`Budget::MAX_ITERATIONS`](zerodrive_core::search::Budget::MAX_ITERATIONS), the most a search
/// tree (65 535 nodes, `u16` links) can use — anything larger would only allocate memory the tree cannot address.
fn parse_iterations(s: &str) -> Result<u32, String> {
    let max = zerodrive_core::search::Budget::MAX_ITERATIONS;
    match s.parse::<u64>() {
        Ok(n) if (1..=max as u64).contains(&n) => Ok(n as u32),
        _ => Err(format!(
            "{s:?} is not an iteration count of 1 … {max} (a search tree holds at most 65 535 nodes)"
        )),
    }
}

/// A flag's name, whether it was given, and which agents it applies to.
type FlagUse<'a> = (&'a str, bool, fn(AgentKind) -> bool);

/// Refuses the flags given that do not apply to `agent`, so a typo like `eval --agent idm
/// --weights w.safetensors` is not silently ignored.
fn refuse_inapplicable(agent: AgentKind, flags: &[FlagUse<'_>]) -> Result<(), String> {
    for (flag, given, applies) in flags {
        if *given && !applies(agent) {
            return Err(format!("{flag} does not apply to agent {}", agent.name()));
        }
    }
    Ok(())
}

/// Options of `zerodrive train` (defaults: the paper's, MODEL.md §5–6).
#[cfg(feature = "train")]
#[derive(clap::Args)]
struct TrainArgs {
    /// Test case.
    #[arg(long, value_enum)]
    case: CaseArg,
    /// Run folder: checkpoint, CSV logs, the exported network.
    #[arg(long)]
    out: PathBuf,
    /// Stop after this many training samples.
    #[arg(long, default_value_t = 120_000)]
    samples: u64,
    /// Self-play and evaluation threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    workers: Option<usize>,
    /// Run seed (initial weights, training episodes, mini-batches).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Continue the run in --out from its checkpoint (the same options; --samples may grow).
    #[arg(long)]
    resume: bool,
    /// Search iterations per self-play decision, the paper's n.
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    iterations: u32,
    /// Episodes played with one network version (in parallel).
    #[arg(long, default_value_t = 8)]
    episodes_per_round: usize,
    /// Replay memory size.
    #[arg(long, default_value_t = 100_000)]
    replay: usize,
    /// Samples in memory before learning starts.
    #[arg(long, default_value_t = 20_000)]
    start_training: usize,
    /// Evaluate every this many samples.
    #[arg(long, default_value_t = 20_000)]
    eval_every: u64,
    /// Evaluation episodes (the fixed evaluation set of --eval-seed).
    #[arg(long, default_value_t = 100)]
    eval_episodes: usize,
    /// Search iterations per evaluation decision.
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    eval_iterations: u32,
    /// Belief modes of the evaluations.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [BeliefMode::Omniscient, BeliefMode::Pf])]
    eval_beliefs: Vec<BeliefMode>,
    /// Checkpoint every this many samples (and at every evaluation).
    #[arg(long, default_value_t = 5_000)]
    checkpoint_every: u64,
    /// Model preset of self-play and the evaluations.
    #[arg(long, value_enum, default_value_t = ModelArg::PaperText)]
    model: ModelArg,
}

#[cfg(feature = "train")]
fn train(a: TrainArgs) -> Result<(), String> {
    use zerodrive_sim::training::{self, TrainOptions};
    let case: Case = a.case.into();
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
        print!("{}", e.table());
    }
    Ok(())
}

fn run_scenario(
    name: ScenarioKind,
    preset: Preset,
    agent: AgentKind,
    seeds: std::ops::Range<u64>,
    opts: &AgentOptions,
    out: Option<PathBuf>,
    json: bool,
) -> Result<(), String> {
    let sc = name.build_with(preset).map_err(|e| e.to_string())?;
    let p = sc.model.params();
    let (mut runs, mut solved) = (Vec::new(), 0usize);
    if !json && agent.is_search() {
        println!("{}", describe_search(agent, opts));
    }
    let bar = zerodrive_sim::eval::progress_bar(seeds.end - seeds.start, "runs", true);
    bar.set_message(format!("{} ", name.name()));
    for seed in seeds.clone() {
        let mut a = agent.build_opts(opts, sc.model.case())?;
        let o = sc.run(a.as_mut(), seed).map_err(|e| e.to_string())?;
        let r = &o.result;
        solved += o.solved as usize;
        bar.inc(1);
        if !json {
            bar.suspend(|| {
                println!(
                    "  seed {seed}: {} after {:.2} s; ego ends in lane {} at x = {:.1} m, mean speed {:.2} m/s",
                    if o.solved { "solved" } else { "not solved" },
                    r.duration_s(p),
                    r.final_scene.ego.y(),
                    r.final_scene.ego.x,
                    r.mean_speed()
                )
            });
        }
        runs.push(serde_json::json!({
            "seed": seed, "solved": o.solved, "time_s": r.duration_s(p),
            "final_lane": r.final_scene.ego.y(), "final_x": r.final_scene.ego.x,
            "mean_speed": r.mean_speed(), "collision": r.ego_collision,
        }));
        if let (Some(path), true) = (&out, seed == seeds.start) {
            let who = if agent.is_search() {
                describe_search(agent, opts)
            } else {
                format!("agent {}", agent.name())
            };
            let title = format!(
                "scenario {}, {who}, seed {seed}: {}",
                name.name(),
                if o.solved { "solved" } else { "not solved" }
            );
            let svg = episode_svg(sc.model.case(), p, &sc.scene, &sc.drivers, r, &title);
            std::fs::write(path, svg)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            bar.suspend(|| eprintln!("wrote {}", path.display()));
        }
    }
    bar.finish_and_clear();
    if json {
        // Search settings only where they apply (a rule-based agent has no iterations).
        let search = agent.is_search().then(|| {
            serde_json::json!({
                "iterations": opts.iterations, "belief": opts.belief.name(),
                "net": (agent == AgentKind::MctsNn).then_some(match opts.net {
                    NetKind::I8 => "i8",
                    NetKind::F32 => "f32",
                }),
            })
        });
        let v = serde_json::json!({
            "scenario": name.name(), "agent": agent.name(), "search": search,
            "solved": solved, "runs": runs,
        });
        println!("{v}");
    } else {
        println!(
            "{} with {}: solved {solved}/{}",
            name.name(),
            agent.name(),
            runs.len()
        );
    }
    Ok(())
}

fn run_belief(
    model: GenerativeModel,
    seed: u64,
    episode: u64,
    agent: AgentKind,
    out: PathBuf,
    json: bool,
) -> Result<(), String> {
    let case = model.case();
    let mut a = agent.build();
    let trace = run_belief_episode(&model, a.as_mut(), episode_seed(seed, episode))
        .map_err(|e| e.to_string())?;
    let title = format!(
        "belief error, {} case, seed {seed}, episode {episode}",
        case.name()
    );
    std::fs::write(&out, error_svg(&trace, model.params().dt, &title))
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    if json {
        println!(
            "{}",
            serde_json::to_string(&trace).map_err(|e| e.to_string())?
        );
    } else {
        println!(
            "normalised error of the most likely particle, by track age (mean over vehicles):"
        );
        println!(
            "  age  vehicles  {}",
            PARAMETER_NAMES.map(|n| format!("{n:>7}")).join("")
        );
        for (age, (e, n)) in trace
            .mean_abs_error_by_age
            .iter()
            .zip(&trace.vehicles_by_age)
            .enumerate()
        {
            if age < 5 || (age + 1) % 10 == 0 {
                let cols: String = e.iter().map(|x| format!("{x:>7.3}")).collect();
                println!("  {:>3}  {n:>8}  {cols}", age + 1);
            }
        }
        println!("  reseeds: {}", trace.reseeds);
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}

fn init_weights(out: PathBuf, seed: u64, calibration_episodes: u64) -> Result<(), String> {
    use zerodrive_sim::weights_io::{self, ManifestEntry};
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut manifest = Vec::new();
    for (k, case) in [Case::Continuous, Case::Exit].into_iter().enumerate() {
        let w = zerodrive_core::network::NetworkWeights::initialised(seed.wrapping_add(k as u64));
        let features = weights_io::recorded_features(
            &GenerativeModel::paper(case),
            calibration_episodes,
            7000,
        );
        let calib = weights_io::calibrate(&w, &features);
        let file = format!("{}.safetensors", case.name());
        let bytes = weights_io::to_safetensors(&w, &calib)?;
        std::fs::write(out.join(&file), bytes).map_err(|e| format!("cannot write {file}: {e}"))?;
        manifest.push(ManifestEntry {
            case: case.name().into(),
            file,
            status: "untrained".into(),
            training_samples: 0,
            seed: seed.wrapping_add(k as u64),
            calibration: format!("{} states of {calibration_episodes} IDM/MOBIL episodes, seed 7000", features.len()),
            source_commit: weights_io::source_commit(),
            command: format!("zerodrive init-weights --out {} --seed {seed} --calibration-episodes {calibration_episodes}", out.display()),
            evaluation: None,
            selection: None,
        });
    }
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| e.to_string())?;
    std::fs::write(out.join("manifest.json"), text + "\n").map_err(|e| e.to_string())?;
    eprintln!(
        "wrote {}/{{continuous,exit}}.safetensors and manifest.json",
        out.display()
    );
    Ok(())
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Record {
            case,
            agent,
            net,
            episodes,
            seed,
            iterations,
            nodes,
            model,
            out,
        } => {
            let agent = AgentKind::from(agent);
            let header = zerodrive_sim::hil::log::LogHeader {
                case: Case::from(case).name().into(),
                agent: agent.name().into(),
                net: match net {
                    NetKind::I8 => "i8".into(),
                    NetKind::F32 => "f32".into(),
                },
                iterations,
                seed,
                episodes,
                source_commit: zerodrive_sim::weights_io::source_commit(),
                frames: None, // counted by `record`
                nodes: nodes.name().into(),
                model: Preset::from(model).name().into(),
            };
            let n = zerodrive_sim::hil::record_with_progress(&header, &out, true)?;
            eprintln!("wrote {} ({n} frames)", out.display());
            Ok(())
        }
        Command::Ecu => {
            zerodrive_sim::hil::ecu::serve(std::io::stdin().lock(), std::io::stdout().lock())
                .map_err(|e| e.to_string())
        }
        Command::Replay { log, via, json } => {
            let exe = std::env::current_exe().map_err(|e| e.to_string())?;
            let r = zerodrive_sim::hil::replay(&log, via, &exe)?;
            if r.decided == 0 {
                return Err(format!(
                    "{}: none of its {} frames holds a decision (every one was refused): nothing was checked",
                    log.display(),
                    r.frames
                ));
            }
            output(json, &r, || {
                let l = &r.latency_us;
                format!(
                    "{} frames via {}: {} mismatches{}; latency per frame median {:.1} µs, p99 {:.1} µs, max {:.1} µs\n",
                    r.frames,
                    r.via,
                    r.mismatches,
                    if r.first_mismatches.is_empty() {
                        String::new()
                    } else {
                        format!(" (frames {:?})", r.first_mismatches)
                    },
                    l.median,
                    l.p99,
                    l.max
                )
            })?;
            if r.mismatches > 0 {
                return Err(format!(
                    "{} decisions differ from the recording",
                    r.mismatches
                ));
            }
            Ok(())
        }
        Command::Budget {
            case,
            scenes,
            net,
            margin,
            iterations,
            model,
            json,
        } => {
            let opts = zerodrive_sim::budget::BudgetOptions {
                case: case.into(),
                scenes,
                net,
                margin,
                iterations,
                progress: true,
                model: model.into(),
            };
            let r = zerodrive_sim::budget::run(&opts)?;
            output(json, &r, || r.table())
        }
        Command::Footprint {
            no_stack,
            probe_stack,
            json,
        } => {
            if let Some(bytes) = probe_stack {
                return zerodrive_sim::footprint::probe_stack(bytes);
            }
            let exe = std::env::current_exe().map_err(|e| e.to_string())?;
            let f = zerodrive_sim::footprint::measure((!no_stack).then_some(exe.as_path()))?;
            output(json, &f, || f.table())
        }
        Command::Demo {
            episodes,
            scenario_runs,
            iterations,
            out,
        } => {
            let opts = zerodrive_sim::demo::DemoOptions {
                episodes: episodes as usize,
                scenario_runs,
                iterations,
            };
            print!("{}", zerodrive_sim::demo::run(&opts, &out)?);
            eprintln!("wrote {}", out.display());
            Ok(())
        }
        #[cfg(feature = "train")]
        Command::Train(a) => train(a),
        #[cfg(not(feature = "train"))]
        Command::Train { .. } => Err(not_built("train", "train")),
        #[cfg(not(all(feature = "figures", feature = "train")))]
        Command::Figures { .. } => Err(not_built("figures", "train,figures")),
        #[cfg(not(feature = "train"))]
        Command::Export { .. } => Err(not_built("export", "train")),
        #[cfg(not(feature = "train"))]
        Command::Select { .. } => Err(not_built("select", "train")),
        #[cfg(all(feature = "figures", feature = "train"))]
        Command::Figures { run, results, out } => {
            for f in zerodrive_sim::figures::make_figures(&run, &results, &out)? {
                eprintln!("wrote {}", f.display());
            }
            Ok(())
        }
        #[cfg(feature = "train")]
        Command::Export {
            run,
            weights,
            snapshot,
        } => zerodrive_sim::training::export_to_weights(&run, &weights, snapshot),
        #[cfg(feature = "train")]
        Command::Select {
            run,
            from,
            episodes,
            seed,
            workers,
            json,
        } => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(workers.unwrap_or(0))
                .build()
                .map_err(|e| e.to_string())?;
            let sel = pool
                .install(|| zerodrive_sim::training::select::select(&run, from, episodes, seed))?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&sel).map_err(|e| e.to_string())?
                );
            } else {
                print!("{}", sel.table());
                println!("chosen: network-{}.safetensors", sel.chosen);
            }
            Ok(())
        }
        Command::InitWeights {
            out,
            seed,
            calibration_episodes,
        } => init_weights(out, seed, calibration_episodes),
        Command::Belief {
            case,
            seed,
            episode,
            agent,
            model,
            out,
            json,
        } => run_belief(
            GenerativeModel::preset(model.into(), case.into()),
            seed,
            episode,
            agent,
            out,
            json,
        ),
        Command::Scenario {
            name,
            agent,
            seed,
            runs,
            iterations,
            belief,
            net,
            model,
            out,
            json,
        } => {
            let end = seed.checked_add(runs).ok_or("--seed + --runs overflows")?;
            let opts = search_options(agent, iterations, belief, net)?;
            run_scenario(name, model.into(), agent, seed..end, &opts, out, json)
        }
        Command::Eval {
            case,
            agent,
            episodes,
            seed,
            iterations,
            belief,
            net,
            weights,
            nodes,
            model: preset,
            json,
        } => {
            if episodes == 0 {
                return Err("--episodes must be at least 1".into());
            }
            refuse_inapplicable(
                agent,
                &[
                    ("--iterations", iterations.is_some(), AgentKind::is_search),
                    ("--belief", belief.is_some(), AgentKind::is_search),
                    ("--net", net.is_some(), |a| a == AgentKind::MctsNn),
                    ("--weights", weights.is_some(), |a| a == AgentKind::MctsNn),
                    ("--nodes", nodes.is_some(), AgentKind::is_search),
                ],
            )?;
            let (iterations, belief) = (
                iterations.unwrap_or(DEFAULT_ITERATIONS),
                belief.unwrap_or(BeliefMode::Pf),
            );
            let model = GenerativeModel::preset(preset.into(), case.into());
            let opts = AgentOptions {
                iterations,
                belief,
                net: net.unwrap_or_default(),
                weights,
                nodes: nodes.unwrap_or_default(),
            };
            // Fail on a bad weights file once, before the parallel run.
            agent.build_opts(&opts, model.case())?;
            let make = || {
                agent
                    .build_opts(&opts, model.case())
                    .unwrap_or_else(|_| agent.build())
            };
            let mut summary = evaluate(&model, agent.name(), make, episodes, seed, !json)
                .map_err(|e| e.to_string())?;
            if agent.is_search() {
                summary.iterations = Some(iterations);
                summary.belief = Some(belief.name().to_string());
                if opts.nodes != NodeKind::Exact {
                    summary.nodes = Some(opts.nodes.name().to_string());
                }
            }
            if preset != ModelArg::PaperText {
                summary.model = Some(Preset::from(preset).name().to_string());
            }
            if agent == AgentKind::MctsNn {
                let kind = match opts.net {
                    NetKind::I8 => "int8",
                    NetKind::F32 => "f32",
                };
                summary.net = Some(match &opts.weights {
                    Some(w) => format!("{kind}, weights {}", w.display()),
                    None => format!("{kind}, the weights baked into the core"),
                });
            }
            output(json, &summary, || summary.table())
        }
        Command::Compare { a, b, json } => {
            use zerodrive_sim::eval::Summary;
            let (sa, sb) = (Summary::read(&a)?, Summary::read(&b)?);
            let p = zerodrive_sim::eval::paired(&sa, &sb)?;
            output(json, &p, || {
                format!(
                    "{} − {} over {} episodes: {:+.3} ± {:.3} m/s (paired); the first faster in {}, \
                     slower in {}, equal in {} episodes\n",
                    a.display(),
                    b.display(),
                    p.episodes,
                    p.mean_speed_difference,
                    p.mean_speed_difference_stderr,
                    p.a_faster,
                    p.b_faster,
                    p.episodes - p.a_faster - p.b_faster
                )
            })
        }
        Command::Render {
            case,
            agent,
            seed,
            episode,
            iterations,
            belief,
            net,
            model,
            out,
        } => {
            let case: Case = case.into();
            let model = GenerativeModel::preset(model.into(), case);
            let es = episode_seed(seed, episode);
            let (scene, drivers) = initial_state(case, model.params(), es);
            let opts = search_options(agent, iterations, belief, net)?;
            let mut a = agent.build_opts(&opts, case)?;
            let result = run_from(&model, a.as_mut(), scene.clone(), &drivers, es, true)
                .map_err(|e| e.to_string())?;
            let title = format!(
                "{} case, {}, seed {seed}, episode {episode}: mean speed {:.2} m/s{}",
                case.name(),
                if agent.is_search() {
                    describe_search(agent, &opts)
                } else {
                    format!("agent {}", agent.name())
                },
                result.mean_speed(),
                if case == Case::Exit {
                    if result.success {
                        ", exit reached"
                    } else {
                        ", exit missed"
                    }
                } else {
                    ""
                }
            );
            let svg = episode_svg(case, model.params(), &scene, &drivers, &result, &title);
            std::fs::write(&out, svg)
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
