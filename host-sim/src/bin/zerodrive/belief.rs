//! `zerodrive belief`: the particle filter run along one episode, its estimation error by track
//! age (SVG and a table).

use crate::*;

/// Options of `zerodrive belief`.
#[derive(clap::Args)]
pub struct Args {
    /// Test case.
    #[arg(long, value_enum)]
    pub case: CaseArg,
    /// Evaluation seed (the episode is episode `--episode` of that seed's set).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Which episode of the seed's set.
    #[arg(long, default_value_t = 0)]
    pub episode: u64,
    /// Agent driving the ego.
    #[arg(long, value_enum, default_value_t = AgentKind::IdmMobil)]
    pub agent: AgentKind,
    /// Model preset.
    #[arg(long, value_enum, default_value_t = DEFAULT_MODEL)]
    pub model: ModelArg,
    /// Where to write the error plot (SVG).
    #[arg(long, default_value = "belief-error.svg")]
    pub out: PathBuf,
    /// Print the whole trace as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `zerodrive belief`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        case,
        seed,
        episode,
        agent,
        model,
        out,
        json,
    } = a;
    run_belief(
        GenerativeModel::preset(model.into(), case.into()),
        seed,
        episode,
        agent,
        out,
        json,
    )
}

fn run_belief(
    model: GenerativeModel,
    seed: u64,
    episode: u64,
    agent: AgentKind,
    out: PathBuf,
    json: bool,
) -> Result<()> {
    let case = model.case();
    let mut a = agent.build();
    let trace = run_belief_episode(&model, a.as_mut(), episode_seed(seed, episode))?;
    let title = format!(
        "belief error, {} case, seed {seed}, episode {episode}",
        case.name()
    );
    std::fs::write(&out, error_svg(&trace, model.params().dt, &title))
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    if json {
        outln!("{}", serde_json::to_string(&trace)?);
    } else {
        outln!("normalised error of the most likely particle, by track age (mean over vehicles):");
        outln!(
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
                outln!("  {:>3}  {n:>8}  {cols}", age + 1);
            }
        }
        outln!("  reseeds: {}", trace.reseeds);
    }
    eprintln!("wrote {}", out.display());
    Ok(())
}
