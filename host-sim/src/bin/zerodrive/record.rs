//! `zerodrive record`: drives of the deployed planner (sensor view + particle filter) recorded
//! to a `.zdlog` — every step's observation, decision, iterations and timing.

use crate::*;

/// Options of `zerodrive record`.
#[derive(clap::Args)]
pub struct Args {
    /// Test case.
    #[arg(long, value_enum)]
    pub case: CaseArg,
    /// Search agent.
    #[arg(long, value_enum, default_value_t = SearchAgentArg::MctsNn)]
    pub agent: SearchAgentArg,
    /// Forward pass of mcts-nn.
    #[arg(long, value_enum, default_value_t = NetKind::I8)]
    pub net: NetKind,
    /// Episodes (the first ones of --seed's evaluation set).
    #[arg(long, default_value_t = 1)]
    pub episodes: u64,
    /// Evaluation seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Iterations per decision.
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    pub iterations: u32,
    /// What the planner's tree nodes keep of a scene (recorded in the log's header).
    #[arg(long, value_enum, default_value_t = NodeKind::Exact)]
    pub nodes: NodeKind,
    /// Model preset of the drive and of the planner (recorded in the log's header).
    #[arg(long, value_enum, default_value_t = DEFAULT_MODEL)]
    pub model: ModelArg,
    /// Output file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `zerodrive record`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        case,
        agent,
        net,
        episodes,
        seed,
        iterations,
        nodes,
        model,
        out,
    } = a;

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
