//! `zerodrive demo`: the main job — MCTS/NN on the shipped int8 weights with the particle filter
//! against IDM/MOBIL on a few exit-case episodes and the exit-special scenario, plus one SVG.

use crate::*;

/// Options of `zerodrive demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Exit-case evaluation episodes (the first of seed 1).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
    pub episodes: u64,
    /// Runs of exit-special.
    #[arg(long, default_value_t = 4)]
    pub scenario_runs: u64,
    /// Search iterations per decision.
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    pub iterations: u32,
    /// Model preset of the simulation, the search and the baked network.
    #[arg(long, value_enum, default_value_t = DEFAULT_MODEL)]
    pub model: ModelArg,
    /// Where to draw episode 0.
    #[arg(long, default_value = "demo-exit.svg")]
    pub out: PathBuf,
}

/// Runs `zerodrive demo`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        episodes,
        scenario_runs,
        iterations,
        model,
        out,
    } = a;

    let opts = zerodrive_sim::demo::DemoOptions {
        episodes: episodes as usize,
        scenario_runs,
        iterations,
        preset: model.into(),
    };
    out!("{}", zerodrive_sim::demo::run(&opts, &out)?);
    eprintln!("wrote {}", out.display());
    Ok(())
}
