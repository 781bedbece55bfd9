//! `zerodrive init-weights`: deterministically initialised (untrained) weights for both cases,
//! with int8 calibration on recorded IDM/MOBIL states, and their manifest.

use crate::*;

/// Options of `zerodrive init-weights`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "weights")]
    pub out: PathBuf,
    /// Initialisation seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Episodes of recorded states for the calibration (seed 7000 + episode index).
    #[arg(long, default_value_t = 20)]
    pub calibration_episodes: u64,
}

/// Runs `zerodrive init-weights`.
pub fn run(a: Args) -> Result<()> {
    let Args {
        out,
        seed,
        calibration_episodes,
    } = a;
    init_weights(out, seed, calibration_episodes)
}

fn init_weights(out: PathBuf, seed: u64, calibration_episodes: u64) -> Result<()> {
    use zerodrive_sim::weights_io::{self, ManifestEntry};
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut manifest = Vec::new();
    for (k, case) in [Case::Continuous, Case::Exit].into_iter().enumerate() {
        let w = zerodrive_core::network::NetworkWeights::initialised(seed.wrapping_add(k as u64));
        let features = weights_io::recorded_features(
            &GenerativeModel::paper(case),
            calibration_episodes,
            7000,
        );
        let calib = weights_io::calibrate(&w, &features);
        let file = format!("{}.safetensors", case.name());
        let bytes = weights_io::to_safetensors(&w, &calib)?;
        std::fs::write(out.join(&file), bytes).map_err(|e| format!("cannot write {file}: {e}"))?;
        manifest.push(ManifestEntry {
            case: case.name().into(),
            file,
            status: "untrained".into(),
            training_samples: 0,
            seed: seed.wrapping_add(k as u64),
            calibration: format!("{} states of {calibration_episodes} IDM/MOBIL episodes, seed 7000", features.len()),
            source_commit: weights_io::source_commit(),
            command: format!("zerodrive init-weights --out {} --seed {seed} --calibration-episodes {calibration_episodes}", out.display()),
            evaluation: None,
            selection: None,
        });
    }
    let text = serde_json::to_string_pretty(&manifest)?;
    std::fs::write(out.join("manifest.json"), text + "\n")?;
    eprintln!(
        "wrote {}/{{continuous,exit}}.safetensors and manifest.json",
        out.display()
    );
    Ok(())
}
