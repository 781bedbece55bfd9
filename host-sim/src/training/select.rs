//! Choosing which network of a run to ship — on validation episodes, never on the evaluation
//! episodes that RESULTS.md reports.
//!
//! A run keeps the network of every evaluation as `network-<samples>.safetensors`. The paper's
//! training curves wander from evaluation to evaluation (ours by several points of exit success),
//! so "the last network" is one draw from that wander. [`select`] evaluates every snapshot from
//! `from_samples` on, on the validation episodes (seed [`VALIDATION_SEED`], disjoint from the
//! evaluation seed 1, the training stream, calibration 7000+, benchmarks 9000+ and the scenario
//! seeds 100+), the way the training evaluation does — MCTS/NN, greedy, f32, search on the
//! observed vehicles with their true drivers — and ranks them by [`Score`]. The ranking is
//! written to `<run>/selection.json`, which `zerodrive export --snapshot` copies into the
//! manifest as the reason that snapshot was shipped.

use crate::Result;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{RunDir, RunSummary, TrainOptions, evaluate_weights};
use crate::eval::Summary;
use crate::weights_io;

/// Seed of the validation episodes used to choose a snapshot.
pub const VALIDATION_SEED: u64 = 8000;

/// What a snapshot is ranked by: exit case — success rate, then reward per step (which also
/// rewards exiting sooner); continuous case — reward per step (the paper's measure, and mean speed
/// less lane-change costs). Higher is better; ties go to the later snapshot.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Serialize, Deserialize)]
pub struct Score {
    /// Exit success rate (0 in the continuous case).
    pub success_rate: f64,
    /// Mean reward per step.
    pub reward_per_step: f64,
}

impl Score {
    /// The score of one validation summary.
    pub fn of(s: &Summary) -> Self {
        Self {
            success_rate: s.success_rate.unwrap_or(0.0),
            reward_per_step: s.reward_per_step,
        }
    }
}

/// One evaluated snapshot.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Candidate {
    /// Training samples behind the snapshot.
    pub samples: u64,
    /// Its validation score.
    pub score: Score,
    /// Its whole validation summary.
    pub validation: Summary,
}

/// The outcome of [`select`], as stored in `<run>/selection.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Selection {
    /// `continuous` or `exit`.
    pub case: String,
    /// Validation seed.
    pub seed: u64,
    /// Validation episodes per snapshot.
    pub episodes: usize,
    /// Search iterations per decision.
    pub iterations: u32,
    /// Snapshots considered start here.
    pub from_samples: u64,
    /// Every snapshot considered, in sample order.
    pub candidates: Vec<Candidate>,
    /// Samples of the best snapshot.
    pub chosen: u64,
}

impl Selection {
    /// One line per candidate, the chosen one marked.
    pub fn table(&self) -> String {
        let mut out = format!(
            "{} case, validation seed {}, {} episodes, n = {}\n  samples  success  reward/step\n",
            self.case, self.seed, self.episodes, self.iterations
        );
        for c in &self.candidates {
            // The continuous case has no exit to reach: no success column to speak of.
            let success = c
                .validation
                .success_rate
                .map_or("–".to_string(), |r| format!("{:.0} %", r * 100.0));
            out += &format!(
                "{} {:>7}  {:>8}  {:.4}\n",
                if c.samples == self.chosen { '*' } else { ' ' },
                c.samples,
                success,
                c.score.reward_per_step
            );
        }
        out
    }
}

/// The file of the snapshot taken at `samples`.
pub fn snapshot_path(run_dir: &Path, samples: u64) -> PathBuf {
    run_dir.join(format!("network-{samples}.safetensors"))
}

/// The sample counts of the run's snapshots, ascending.
pub fn snapshots(run_dir: &Path) -> Result<Vec<u64>> {
    let entries = std::fs::read_dir(run_dir)
        .map_err(|e| format!("cannot read run folder {}: {e}", run_dir.display()))?;
    let mut out: Vec<u64> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_prefix("network-")?
                .strip_suffix(".safetensors")?
                .parse()
                .ok()
        })
        .collect();
    out.sort_unstable();
    Ok(out)
}

/// Evaluates the run's snapshots from `from_samples` on `episodes` validation episodes of
/// `seed` — in the run's own case, model preset and traffic update, read from its summary — writes
/// `<run>/selection.json` and returns the ranking. Fails when no snapshot is in range or
/// `episodes` is 0.
pub fn select(run_dir: &Path, from_samples: u64, episodes: usize, seed: u64) -> Result<Selection> {
    if episodes == 0 {
        return Err("episodes must be at least 1".into());
    }
    let summary = RunSummary::read(run_dir)?;
    let opts = TrainOptions {
        eval_seed: seed,
        eval_episodes: episodes,
        eval_beliefs: vec!["omniscient".into()],
        ..summary.options.clone()
    };
    let chosen_from: Vec<u64> = snapshots(run_dir)?
        .into_iter()
        .filter(|&s| s >= from_samples)
        .collect();
    if chosen_from.is_empty() {
        return Err(format!(
            "{} holds no network-<samples>.safetensors with samples ≥ {from_samples}",
            run_dir.display()
        )
        .into());
    }
    let mut candidates = Vec::new();
    for samples in chosen_from {
        let path = snapshot_path(run_dir, samples);
        let (w, _) = weights_io::read(&path)?;
        let validation = evaluate_weights(&opts, &w)?
            .pop()
            .ok_or("no validation summary")?;
        candidates.push(Candidate {
            samples,
            score: Score::of(&validation),
            validation,
        });
    }
    let chosen = candidates
        .iter()
        .fold(None::<&Candidate>, |best, c| match best {
            Some(b) if b.score > c.score => Some(b),
            _ => Some(c),
        })
        .map_or(0, |c| c.samples);
    let selection = Selection {
        case: opts.case.clone(),
        seed,
        episodes,
        iterations: opts.eval_iterations,
        from_samples,
        candidates,
        chosen,
    };
    let json = serde_json::to_string_pretty(&selection)?;
    RunDir(run_dir.to_path_buf()).write("selection.json", &(json + "\n"))?;
    Ok(selection)
}

/// The selection stored in the run folder, if any.
pub fn stored(run_dir: &Path) -> Option<Selection> {
    let text = std::fs::read_to_string(run_dir.join("selection.json")).ok()?;
    serde_json::from_str(&text).ok()
}
