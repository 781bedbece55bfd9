//! `zerodrive eval`: an agent on the fixed seeded evaluation episodes (a table, or one JSON line).

use crate::*;

/// Options of `zerodrive eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Test case.
    #[arg(long, value_enum)]
    pub case: CaseArg,
    /// Agent.
    #[arg(long, value_enum)]
    pub agent: AgentKind,
    /// Number of episodes.
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Evaluation seed: the same seed gives the same episodes and numbers, bit for bit.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Search iterations per decision (mcts, mcts-nn), the paper's n [default: 2000].
    #[arg(long, value_parser = parse_iterations)]
    pub iterations: Option<u32>,
    /// What the search starts from (mcts, mcts-nn): the whole true state, the observation
    /// with true drivers, or the observation with the particle filter's drivers
    /// [default: pf, the deployed configuration].
    #[arg(long, value_enum)]
    pub belief: Option<BeliefMode>,
    /// Forward pass of mcts-nn: int8 (the deployed path) or f32 [default: i8].
    #[arg(long, value_enum)]
    pub net: Option<NetKind>,
    /// Weights file for mcts-nn instead of the weights baked into the core.
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// What the search tree's nodes keep of a scene (mcts, mcts-nn): the scene itself, or
    /// the compact 156-byte node of the 512 KiB controller [default: exact].
    #[arg(long, value_enum)]
    pub nodes: Option<NodeKind>,
    /// Model preset of the simulation and of the search's generative model.
    #[arg(long, value_enum, default_value_t = DEFAULT_MODEL)]
    pub model: ModelArg,
    /// Which state each step's lane changes and accelerations come from, in the simulation
    /// and the search's model [default: the preset's own, sequential]; `simultaneous` is the
    /// authors' order (`--model authors` only), a measurement of M9 item 3, not yet a preset's.
    #[arg(long, value_enum)]
    pub traffic_update: Option<TrafficUpdateArg>,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `zerodrive eval`.
pub fn run(a: Args) -> Result<()> {
    let Args {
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
        traffic_update,
        json,
    } = a;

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
    let model = model_of(preset, case.into(), traffic_update)?;
    let opts = AgentOptions {
        iterations,
        belief,
        net: net.unwrap_or_default(),
        weights,
        nodes: nodes.unwrap_or_default(),
    };
    // Fail on a bad weights file once, before the parallel run.
    agent.build_opts(&opts, preset.into(), model.case())?;
    let make = || {
        agent
            .build_opts(&opts, preset.into(), model.case())
            .unwrap_or_else(|_| agent.build())
    };
    let mut summary = evaluate(&model, agent.name(), make, episodes, seed, !json)?;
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
    if model.params().traffic_update == TrafficUpdate::Simultaneous {
        summary.traffic_update = Some(TrafficUpdate::Simultaneous.name().to_string());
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
