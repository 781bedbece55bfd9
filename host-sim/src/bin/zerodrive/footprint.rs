//! `zerodrive footprint`: planner RAM at the paper's parameters, network flash, and the measured
//! stack of one worst-case decision.

use crate::*;

/// Options of `zerodrive footprint`.
#[derive(clap::Args)]
pub struct Args {
    /// Skip the stack measurement.
    #[arg(long)]
    pub no_stack: bool,
    /// Internal: run one worst-case decision on a thread with this stack (the probe's child).
    #[arg(long, hide = true)]
    pub probe_stack: Option<usize>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `zerodrive footprint`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        no_stack,
        probe_stack,
        json,
    } = a;

    if let Some(bytes) = probe_stack {
        return zerodrive_sim::footprint::probe_stack(bytes);
    }
    let exe = std::env::current_exe()?;
    let f = zerodrive_sim::footprint::measure((!no_stack).then_some(exe.as_path()))?;
    output(json, &f, || f.table())
}
