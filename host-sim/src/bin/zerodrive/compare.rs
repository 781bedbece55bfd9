//! `zerodrive compare`: two `eval --json` results of the same episodes compared episode by episode
//! (the paired mean speed difference and its standard error).

use crate::*;

/// Options of `zerodrive compare`.
#[derive(clap::Args)]
pub struct Args {
    /// First evaluation (JSON of `eval --json`).
    pub a: PathBuf,
    /// Second evaluation, same case, seed and episodes.
    pub b: PathBuf,
    /// Print JSON instead of a line of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `zerodrive compare`.
pub fn run(a: Args) -> Result<()> {
    let Args { a, b, json } = a;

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
