//! Weights files: writing and reading `weights/<case>.safetensors` (layout in
//! `core/weights_format.rs`, shared with `core/build.rs`), calibrating the int8 ranges on recorded
//! states, and the manifest that says how each file was made.

use crate::Result;
use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, TensorView};
use serde::Serialize;
use zerodrive_core::network::int8::QuantizedNetwork;
use zerodrive_core::network::weights::NetworkWeights;
use zerodrive_core::network::{ActivationRanges, Features};
use zerodrive_core::{Action, GenerativeModel};

use crate::agents::{AgentInput, AgentKind};
use crate::episode::initial_state;
use crate::seeds::{self, Stream, episode_seed};

#[path = "../../core/weights_format.rs"]
mod weights_format;

/// Every weight and bias in the file's order, as one flat vector (checkpoints store this).
pub fn flatten(w: &NetworkWeights) -> Vec<f32> {
    w.layers()
        .into_iter()
        .flat_map(|l| l.weight.iter().chain(l.bias).copied())
        .collect()
}

/// The inverse of [`flatten`]; `None` if `xs` has the wrong length.
pub fn unflatten(xs: &[f32]) -> Option<NetworkWeights> {
    if xs.len() != flatten(&NetworkWeights::ZERO).len() {
        return None;
    }
    let mut w = NetworkWeights::ZERO;
    let mut rest = xs;
    for l in w.layers_mut() {
        for dst in [l.weight, l.bias] {
            let (head, tail) = rest.split_at(dst.len());
            dst.copy_from_slice(head);
            rest = tail;
        }
    }
    Some(w)
}

/// The bytes of a weights file.
pub fn to_safetensors(w: &NetworkWeights, calib: &ActivationRanges) -> Result<Vec<u8>> {
    let mut tensors: Vec<(String, Vec<usize>, Vec<u8>)> = Vec::new();
    let bytes = |xs: &[f32]| xs.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    for l in w.layers() {
        let (name, out) = (l.spec.name, l.spec.out);
        tensors.push((
            format!("{name}.weight"),
            vec![out, l.spec.inputs],
            bytes(l.weight),
        ));
        tensors.push((format!("{name}.bias"), vec![out], bytes(l.bias)));
    }
    for (point, r) in weights_format::CALIBRATION.iter().zip(calib.ranges) {
        tensors.push((format!("calib.{point}"), vec![2], bytes(&r)));
    }
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .map(|(n, s, d)| TensorView::new(Dtype::F32, s.clone(), d).map(|v| (n.clone(), v)))
        .collect::<Result<_, _>>()?;
    Ok(safetensors::serialize(
        views,
        None::<HashMap<String, String>>,
    )?)
}

/// Parses a weights file (the same checks as the build).
pub fn from_safetensors(bytes: &[u8]) -> Result<(NetworkWeights, ActivationRanges)> {
    let file = weights_format::parse(bytes)?;
    let mut w = NetworkWeights::ZERO;
    // `parse` checked every tensor's shape against the same table.
    for (l, (weight, bias)) in w.layers_mut().into_iter().zip(&file.layers) {
        l.weight.copy_from_slice(weight);
        l.bias.copy_from_slice(bias);
    }
    let mut calib = ActivationRanges::EMPTY;
    for (r, c) in calib.ranges.iter_mut().zip(&file.calibration) {
        *r = *c;
    }
    Ok((w, calib))
}

/// Reads a weights file from disk.
pub fn read(path: &Path) -> Result<(NetworkWeights, ActivationRanges)> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    from_safetensors(&bytes).map_err(|e| format!("{}: {e}", path.display()).into())
}

/// One recorded step: the state's features, the action IDM/MOBIL took, the reward it got.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordedStep {
    /// ξ of the state.
    pub features: Features,
    /// The action taken.
    pub action: Action,
    /// The reward of the step.
    pub reward: f32,
    /// The step ends its episode.
    pub last: bool,
}

/// Every step of `episodes` IDM/MOBIL episodes of `case` from `seed`: the recorded states the
/// int8 ranges are calibrated on and checked against.
pub fn recorded_steps(model: &GenerativeModel, episodes: u64, seed: u64) -> Vec<RecordedStep> {
    let case = model.case();
    let mut out = Vec::new();
    for i in 0..episodes {
        let es = episode_seed(seed, i);
        let (mut scene, drivers) = initial_state(case, model.params(), es);
        let mut traffic = seeds::rng(es, Stream::Traffic);
        let mut agent = AgentKind::IdmMobil.build();
        for k in 0..model.params().episode_steps {
            let features = Features::of(&scene, model.params(), case);
            let Ok(legal) = model.legal_actions(&scene, &drivers) else {
                break;
            };
            let action = agent.act(&AgentInput {
                scene: &scene,
                drivers: &drivers,
                model,
                legal,
            });
            let Ok(t) = model.step(&mut scene, &drivers, action, &mut traffic) else {
                break;
            };
            let last = t.terminal || k + 1 == model.params().episode_steps;
            out.push(RecordedStep {
                features,
                action,
                reward: t.reward,
                last,
            });
            if last {
                break;
            }
        }
    }
    out
}

/// The features of [`recorded_steps`].
pub fn recorded_features(model: &GenerativeModel, episodes: u64, seed: u64) -> Vec<Features> {
    recorded_steps(model, episodes, seed)
        .into_iter()
        .map(|s| s.features)
        .collect()
}

/// How closely an int8 network follows its f32 original (MODEL.md §5's check).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Int8Agreement {
    /// States compared.
    pub states: usize,
    /// Fraction where the argmax of the policy agrees.
    pub argmax: f64,
    /// Fraction where |ΔV| ≤ 0.25 (of the 0–20 value range).
    pub value_within_quarter: f64,
    /// States where the f32 policy is decisive: its best action's probability exceeds the
    /// second best's by at least [`DECISIVE_GAP`].
    pub decisive_states: usize,
    /// Fraction of the decisive states where the argmax agrees.
    pub argmax_decisive: f64,
}

/// The probability gap between the f32 policy's two best actions that makes a state decisive.
pub const DECISIVE_GAP: f32 = 0.05;

/// Compares `q` with `w` on `features` (`q_max` scales the value).
pub fn int8_agreement(
    w: &NetworkWeights,
    q: &QuantizedNetwork,
    features: &[Features],
    q_max: f32,
) -> Int8Agreement {
    let argmax = |p: &[f32; Action::COUNT]| {
        (0..Action::COUNT)
            .max_by(|&i, &j| p[i].total_cmp(&p[j]))
            .unwrap_or(0)
    };
    let (mut agree, mut close, mut decisive, mut agree_decisive) = (0usize, 0usize, 0usize, 0usize);
    for f in features {
        let (a, b) = (
            w.forward(f).evaluation(q_max),
            q.forward(f).evaluation(q_max),
        );
        let same = argmax(&a.prior) == argmax(&b.prior);
        agree += usize::from(same);
        close += usize::from((a.value - b.value).abs() <= 0.25);
        let mut p = a.prior;
        p.sort_by(|x, y| y.total_cmp(x));
        if p[0] - p[1] >= DECISIVE_GAP {
            decisive += 1;
            agree_decisive += usize::from(same);
        }
    }
    let n = features.len().max(1) as f64;
    Int8Agreement {
        states: features.len(),
        argmax: agree as f64 / n,
        value_within_quarter: close as f64 / n,
        decisive_states: decisive,
        argmax_decisive: agree_decisive as f64 / decisive.max(1) as f64,
    }
}

/// Activation ranges of `w` over `features`.
pub fn calibrate(w: &NetworkWeights, features: &[Features]) -> ActivationRanges {
    let mut r = ActivationRanges::EMPTY;
    for f in features {
        w.forward_recording(f, Some(&mut r));
    }
    r
}

/// One entry of `weights/manifest.json`.
#[derive(Clone, Debug, Serialize)]
pub struct ManifestEntry {
    /// `continuous` or `exit`.
    pub case: String,
    /// File name inside the weights folder.
    pub file: String,
    /// `untrained` (deterministic initialisation) or `trained`.
    pub status: String,
    /// Training samples behind the weights (0 when untrained).
    pub training_samples: u64,
    /// Seed of the initialisation or training run.
    pub seed: u64,
    /// Episodes and seed of the calibration states.
    pub calibration: String,
    /// Git commit the generating code was at, when known.
    pub source_commit: String,
    /// The command that made the file.
    pub command: String,
    /// Evaluation summary, once there is one.
    pub evaluation: Option<serde_json::Value>,
    /// Why this network of its run was shipped, when it is not the run's last one (the run's
    /// `selection.json`, from validation episodes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub selection: Option<serde_json::Value>,
}

/// The commit that this binary's source checkout is at now — `git rev-parse HEAD` run in the
/// crate's own directory, so the answer does not depend on where the binary is run from — or
/// "unknown" where git or that checkout is gone. It is read when a file is written, not when the
/// binary was built: a training run that outlives a commit names the later one.
pub fn source_commit() -> String {
    std::process::Command::new("git")
        .arg("-C")
        .arg(env!("CARGO_MANIFEST_DIR"))
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The file layout (shared with build.rs, which cannot see the core) is the core's own
    /// layer table, and flatten/unflatten are inverse.
    #[test]
    fn file_layout_matches_the_core() {
        let w = NetworkWeights::initialised(3);
        for (l, spec) in w.layers().iter().zip(weights_format::LAYERS) {
            assert_eq!(
                (l.spec.name, l.spec.out, l.spec.inputs),
                (spec.name, spec.out, spec.inputs)
            );
            assert_eq!(l.weight.len(), spec.out * spec.inputs);
            assert_eq!(l.bias.len(), spec.out);
        }
        assert_eq!(unflatten(&flatten(&w)), Some(w));
        assert_eq!(unflatten(&[0.0; 3]), None);
        assert_eq!(weights_format::CALIBRATION, ActivationRanges::NAMES);
    }
}
