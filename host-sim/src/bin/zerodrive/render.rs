//! `zerodrive render`: one episode drawn as SVG (initial state, final state, ego trace).

use crate::*;

/// Options of `zerodrive render`.
#[derive(clap::Args)]
pub struct Args {
    /// Test case.
    #[arg(long, value_enum)]
    pub case: CaseArg,
    /// Agent.
    #[arg(long, value_enum)]
    pub agent: AgentKind,
    /// Evaluation seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Which episode of that seed's evaluation set.
    #[arg(long, default_value_t = 0)]
    pub episode: u64,
    /// Search iterations per decision (mcts, mcts-nn).
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    pub iterations: u32,
    /// What the search starts from (mcts, mcts-nn) [default: pf, the deployed configuration].
    #[arg(long, value_enum)]
    pub belief: Option<BeliefMode>,
    /// Forward pass of mcts-nn [default: i8, the deployed path].
    #[arg(long, value_enum)]
    pub net: Option<NetKind>,
    /// Model preset.
    #[arg(long, value_enum, default_value_t = DEFAULT_MODEL)]
    pub model: ModelArg,
    /// Output SVG file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `zerodrive render`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        case,
        agent,
        seed,
        episode,
        iterations,
        belief,
        net,
        model,
        out,
    } = a;

    let case: Case = case.into();
    let model = GenerativeModel::preset(model.into(), case);
    let es = episode_seed(seed, episode);
    let (scene, drivers) = initial_state(case, model.params(), es);
    let opts = search_options(agent, iterations, belief, net)?;
    let mut a = agent.build_opts(&opts, model.params().preset, case)?;
    let result = run_from(&model, a.as_mut(), scene.clone(), &drivers, es, true)?;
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
    std::fs::write(&out, svg).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
