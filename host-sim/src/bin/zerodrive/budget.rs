//! `zerodrive budget`: belief update and search timed per iteration and per step on recorded and
//! constructed worst-case scenes; how many iterations fit the 0.75 s step at a margin.

use crate::*;

/// Options of `zerodrive budget`.
#[derive(clap::Args)]
pub struct Args {
    /// Test case.
    #[arg(long, value_enum, default_value_t = CaseArg::Exit)]
    pub case: CaseArg,
    /// Recorded decisions (from IDM/MOBIL episodes of validation seeds 9000+) besides the
    /// constructed worst cases.
    #[arg(long, default_value_t = 40)]
    pub scenes: usize,
    /// Forward pass.
    #[arg(long, value_enum, default_value_t = NetKind::I8)]
    pub net: NetKind,
    /// Fraction of the step kept free.
    #[arg(long, default_value_t = 0.5)]
    pub margin: f64,
    /// Iterations per decision.
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = parse_iterations)]
    pub iterations: u32,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Model preset of the recorded drives and of the planner.
    #[arg(long, value_enum, default_value_t = DEFAULT_MODEL)]
    pub model: ModelArg,
}

/// Runs `zerodrive budget`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        case,
        scenes,
        net,
        margin,
        iterations,
        model,
        json,
    } = a;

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
