//! `zerodrive`: the command line of the zerodrive host crate.
//!
//! This file parses and dispatches: the [`Command`] enum (each subcommand's about text and
//! example), the argument types and helpers the subcommands share; every subcommand's options
//! (`Args`) and its work (`run`) live in a module of its own, named after it. The subcommands
//! import what they share from here (`use crate::*`).

use std::path::PathBuf;
use std::process::ExitCode;
use zerodrive_sim::Result;

use clap::{Parser, Subcommand, ValueEnum};
use zerodrive_core::{Case, GenerativeModel, Params, Preset, TrafficUpdate};
use zerodrive_sim::agents::{
    AgentKind, AgentOptions, BeliefMode, DEFAULT_ITERATIONS, NetKind, NodeKind,
};
use zerodrive_sim::belief_run::{PARAMETER_NAMES, error_svg, run_belief_episode};
use zerodrive_sim::episode::{initial_state, run_from};
use zerodrive_sim::eval::evaluate;
use zerodrive_sim::render::episode_svg;
use zerodrive_sim::scenario::ScenarioKind;
use zerodrive_sim::seeds::episode_seed;

/// `println!` for the subcommands' output: a reader that stops early (`zerodrive … | head`)
/// ends the process quietly instead of a "failed printing to stdout" panic ([`write_stdout`]).
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` for the subcommands' output, as [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::write_stdout(format_args!($($arg)*))
    };
}

/// Writes to stdout; a closed pipe (the reader has all it wanted) exits with success, any other
/// write error exits with a message and failure.
fn write_stdout(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    if let Err(e) = std::io::stdout().lock().write_fmt(args) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(1);
    }
}

mod belief;
mod budget;
mod compare;
mod demo;
mod eval;
mod footprint;
mod init_weights;
mod record;
mod render;
mod replay;
mod scenario;
#[cfg(feature = "train")]
mod train;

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
    /// The model of the authors' code, which produced the paper's tables (the default).
    #[default]
    Authors,
    /// The model as the paper's text describes it (the project's model before M9).
    PaperText,
}

/// Which state a step of the traffic computes its lane changes and accelerations from
/// ([`TrafficUpdate`], MODEL.md §7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum TrafficUpdateArg {
    /// This project's order, both presets' own: the ego moves, then each car in turn.
    Sequential,
    /// The authors' order: everything from the state before the step, with their conflict rule
    /// (`--model authors` only; not the preset's own yet).
    Simultaneous,
}

impl From<TrafficUpdateArg> for TrafficUpdate {
    fn from(t: TrafficUpdateArg) -> Self {
        match t {
            TrafficUpdateArg::Sequential => TrafficUpdate::Sequential,
            TrafficUpdateArg::Simultaneous => TrafficUpdate::Simultaneous,
        }
    }
}

/// The model of `preset` for `case`, its traffic updated as `update` says (the preset's own
/// order when `None`); a typed error names an order the preset cannot take.
fn model_of(
    preset: ModelArg,
    case: Case,
    update: Option<TrafficUpdateArg>,
) -> Result<GenerativeModel> {
    let mut params = Params::preset(preset.into(), case);
    if let Some(u) = update {
        if u == TrafficUpdateArg::Simultaneous && preset != ModelArg::Authors {
            return Err(
                "--traffic-update simultaneous needs --model authors (the authors' \
                        order is defined with their time-gap rule)"
                    .into(),
            );
        }
        params.traffic_update = u.into();
    }
    Ok(GenerativeModel::new(params, case)?)
}

/// Every subcommand's `--model` default: `authors`, the code that produced the paper's tables
/// (RESULTS.md, "M9"). Each preset has its own baked networks, so `mcts-nn` on either preset
/// plans with the network trained on that model.
const DEFAULT_MODEL: ModelArg = ModelArg::Authors;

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
    Record(record::Args),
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
    Replay(replay::Args),
    /// Time belief update and search per iteration and per step on recorded and worst-case
    /// scenes; report how many iterations fit into the 0.75 s step at a margin.
    #[command(
        display_order = 9,
        after_help = "Example: zerodrive budget --case exit --scenes 40"
    )]
    Budget(budget::Args),
    /// Planner RAM at the paper's parameters, network flash, and the measured stack of one
    /// worst-case decision.
    #[command(display_order = 10, after_help = "Example: zerodrive footprint")]
    Footprint(footprint::Args),
    /// The main job: MCTS/NN on the shipped int8 weights with the particle filter against
    /// IDM/MOBIL on a few exit-case episodes and the exit-special scenario, plus one SVG.
    #[command(
        display_order = 0,
        after_help = "Example: zerodrive demo --episodes 10"
    )]
    Demo(demo::Args),
    /// Train the network by self-play (Algorithm 2); resumable, with checkpoints and CSV logs.
    #[cfg(feature = "train")]
    #[command(
        display_order = 11,
        after_help = "Example: cargo run --release --features train -- train --case exit --out runs/exit"
    )]
    Train(train::Args),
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
    InitWeights(init_weights::Args),
    /// Run the particle filter along one episode and report its estimation error over time.
    #[command(
        display_order = 5,
        after_help = "Example: zerodrive belief --case continuous --episode 0 --out belief.svg"
    )]
    Belief(belief::Args),
    /// Run one of the paper's hand-built situations with an agent.
    #[command(
        display_order = 4,
        after_help = "Example: zerodrive scenario exit-special --agent mcts-nn --runs 4"
    )]
    Scenario(scenario::Args),
    /// Evaluate an agent on the fixed seeded episodes.
    #[command(
        display_order = 1,
        after_help = "Example: zerodrive eval --case exit --agent mcts-nn --json > exit.json"
    )]
    Eval(eval::Args),
    /// Compare two `eval --json` results of the same episodes episode by episode: the paired mean
    /// speed difference (a − b) with its standard error.
    #[command(
        display_order = 2,
        after_help = "Example: zerodrive compare exit-a.json exit-b.json"
    )]
    Compare(compare::Args),
    /// Draw one episode (initial state, final state, ego trace) as SVG.
    #[command(
        display_order = 3,
        after_help = "Example: zerodrive render --case exit --agent mcts-nn --episode 0 --out exit0.svg"
    )]
    Render(render::Args),
}

/// The search options of `render` and `scenario`: the deployed configuration (particle filter,
/// int8) unless the flags say otherwise; flags that do not apply to `agent` are refused.
fn search_options(
    agent: AgentKind,
    iterations: u32,
    belief: Option<BeliefMode>,
    net: Option<NetKind>,
) -> Result<AgentOptions> {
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
    let weights = match (agent, &opts.weights) {
        (AgentKind::MctsNn, Some(w)) => format!(", weights {}", w.display()),
        _ => String::new(),
    };
    format!(
        "{}: n = {}, belief {}{net}{weights}",
        agent.name(),
        opts.iterations,
        opts.belief.name()
    )
}

/// The one output path of the subcommands: `value` as one line of JSON on stdout (`--json`), or
/// the readable `text` (ending with a newline).
fn output<T: serde::Serialize>(json: bool, value: &T, text: impl FnOnce() -> String) -> Result<()> {
    if json {
        outln!("{}", serde_json::to_string(value)?);
    } else {
        out!("{}", text());
    }
    Ok(())
}

/// The error of a subcommand (or option) whose feature this build lacks: how to get a build that
/// has it.
// Only a build without some feature has a subcommand to refuse.
#[cfg(not(all(feature = "train", feature = "figures")))]
fn not_built(command: &str, features: &str) -> String {
    let slow = if features.contains("train") || features.contains("figures") {
        " (candle/plotters take a few minutes to compile)"
    } else {
        ""
    };
    format!(
        "`zerodrive {command}` is not in this build: it needs the `{features}` feature(s) — \
         run `cargo run --release --features {features} -- {command} …`{slow}"
    )
}

/// Parses `--iterations`: 1 …
/// [`Budget::MAX_ITERATIONS`](zerodrive_core::search::Budget::MAX_ITERATIONS), the most a search
/// tree (65 535 nodes, `u16` links) can use — anything larger would only allocate memory the tree cannot address.
fn parse_iterations(s: &str) -> Result<u32> {
    let max = zerodrive_core::search::Budget::MAX_ITERATIONS;
    match s.parse::<u64>() {
        Ok(n) if (1..=max as u64).contains(&n) => Ok(n as u32),
        _ => Err(format!(
            "{s:?} is not an iteration count of 1 … {max} (a search tree holds at most 65 535 nodes)"
        ).into()),
    }
}

/// A flag's name, whether it was given, and which agents it applies to.
type FlagUse<'a> = (&'a str, bool, fn(AgentKind) -> bool);

/// Refuses the flags given that do not apply to `agent`, so a typo like `eval --agent idm
/// --weights w.safetensors` is not silently ignored.
fn refuse_inapplicable(agent: AgentKind, flags: &[FlagUse<'_>]) -> Result<()> {
    for (flag, given, applies) in flags {
        if *given && !applies(agent) {
            return Err(format!("{flag} does not apply to agent {}", agent.name()).into());
        }
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Record(a) => record::run(a),
        Command::Ecu => Ok(zerodrive_sim::hil::ecu::serve(
            std::io::stdin().lock(),
            std::io::stdout().lock(),
        )?),
        Command::Replay(a) => replay::run(a),
        Command::Budget(a) => budget::run(a),
        Command::Footprint(a) => footprint::run(a),
        Command::Demo(a) => demo::run(a),
        #[cfg(feature = "train")]
        Command::Train(a) => train::run(a),
        #[cfg(not(feature = "train"))]
        Command::Train { .. } => Err(not_built("train", "train").into()),
        #[cfg(not(all(feature = "figures", feature = "train")))]
        Command::Figures { .. } => Err(not_built("figures", "train,figures").into()),
        #[cfg(not(feature = "train"))]
        Command::Export { .. } => Err(not_built("export", "train").into()),
        #[cfg(not(feature = "train"))]
        Command::Select { .. } => Err(not_built("select", "train").into()),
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
                .map_err(|e| format!("cannot start the worker threads: {e}"))?;
            let sel = pool
                .install(|| zerodrive_sim::training::select::select(&run, from, episodes, seed))?;
            if json {
                outln!("{}", serde_json::to_string_pretty(&sel)?);
            } else {
                out!("{}", sel.table());
                outln!("chosen: network-{}.safetensors", sel.chosen);
            }
            Ok(())
        }
        Command::InitWeights(a) => init_weights::run(a),
        Command::Belief(a) => belief::run(a),
        Command::Scenario(a) => scenario::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Render(a) => render::run(a),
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
