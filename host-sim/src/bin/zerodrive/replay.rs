//! `zerodrive replay`: a `.zdlog` replayed against the planner (in process or in an `ecu` child
//! process), every decision checked bit for bit, per-frame latency reported.

use crate::*;

/// Options of `zerodrive replay`.
#[derive(clap::Args)]
pub struct Args {
    /// The log.
    pub log: PathBuf,
    /// Where the planner runs.
    #[arg(long, value_enum, default_value_t = zerodrive_sim::hil::Via::Inproc)]
    pub via: zerodrive_sim::hil::Via,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `zerodrive replay`.
pub fn run(a: Args) -> Result<()> {
    let Args { log, via, json } = a;

    let exe = std::env::current_exe()?;
    let r = zerodrive_sim::hil::replay(&log, via, &exe)?;
    if r.decided == 0 {
        return Err(format!(
            "{}: none of its {} frames holds a decision (every one was refused): nothing was checked",
            log.display(),
            r.frames
        ).into());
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
        return Err(format!("{} decisions differ from the recording", r.mismatches).into());
    }
    Ok(())
}
