//! A training run's state in one file: `checkpoint.safetensors` holds the weights, the optimiser's
//! momentum and the replay memory as tensors, and the counters, options and logs as JSON in the
//! file's metadata. It is written to a temporary file and renamed, so a run cut at any moment
//! leaves either the previous or the new checkpoint, never half of one.

use crate::{Error, Result};
use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use zerodrive_core::Action;
use zerodrive_core::network::Features;
use zerodrive_core::network::NetworkWeights;
use zerodrive_core::network::features::{EGO_FEATURES, SLOT_FEATURES, SLOTS};

use super::RunState;
use super::replay::ReplayMemory;
use crate::trainer::{Sample, Trainer};
use crate::weights_io::{flatten, unflatten};

/// Version of the checkpoint layout; a different one is refused.
pub const VERSION: &str = "1";

/// Floats stored per replay sample: ego features, slots, filled count, policy, value.
const SAMPLE_FLOATS: usize = EGO_FEATURES + SLOTS * SLOT_FEATURES + 1 + Action::COUNT + 1;

/// A run's state as read back.
pub struct Checkpoint {
    /// Counters, options, logs.
    pub state: RunState,
    /// Network weights.
    pub weights: NetworkWeights,
    /// Optimiser momentum.
    pub velocity: NetworkWeights,
    /// Replay memory.
    pub memory: ReplayMemory,
}

fn encode(s: &Sample, out: &mut Vec<f32>) {
    out.extend(s.features.ego);
    out.extend(s.features.slots.iter().flatten());
    out.push(s.features.filled as f32);
    out.extend(s.policy);
    out.push(s.value);
}

fn decode(xs: &[f32]) -> Sample {
    let mut it = xs.iter().copied();
    let mut next = || it.next().unwrap_or(0.0);
    let ego = core::array::from_fn(|_| next());
    let slots = core::array::from_fn(|_| core::array::from_fn(|_| next()));
    let filled = (next() as usize).min(SLOTS);
    let policy = core::array::from_fn(|_| next());
    let value = next();
    Sample {
        features: Features { ego, slots, filled },
        policy,
        value,
    }
}

fn bytes(xs: &[f32]) -> Vec<u8> {
    xs.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn floats(view: &TensorView<'_>) -> Vec<f32> {
    view.data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

impl Checkpoint {
    /// Writes the run's state to `path` (atomically).
    pub fn write(
        path: &Path,
        state: &RunState,
        trainer: &Trainer,
        memory: &ReplayMemory,
    ) -> Result<()> {
        let w = flatten(&trainer.weights()?);
        let u = flatten(&trainer.velocity()?);
        let mut replay = Vec::with_capacity(memory.len() * SAMPLE_FLOATS);
        memory.samples().iter().for_each(|s| encode(s, &mut replay));
        let data = [
            ("weights", vec![w.len()], bytes(&w)),
            ("velocity", vec![u.len()], bytes(&u)),
            ("replay", vec![memory.len(), SAMPLE_FLOATS], bytes(&replay)),
        ];
        let views: Vec<(&str, TensorView<'_>)> = data
            .iter()
            .map(|(n, shape, d)| TensorView::new(Dtype::F32, shape.clone(), d).map(|v| (*n, v)))
            .collect::<Result<_, _>>()?;
        let meta = HashMap::from([
            ("version".to_string(), VERSION.to_string()),
            ("state".to_string(), serde_json::to_string(state)?),
            ("replay_head".to_string(), memory.head().to_string()),
        ]);
        let file = safetensors::serialize(views, Some(meta))?;
        let tmp = path.with_extension("tmp");
        std::fs::write(&tmp, file).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, path)
            .map_err(|e| format!("cannot write {}: {e}", path.display()).into())
    }

    /// Reads a checkpoint; every inconsistency is an error naming what is wrong.
    pub fn read(path: &Path) -> Result<Self> {
        let fail = |what: String| Error::from(format!("checkpoint {}: {what}", path.display()));
        let bytes = std::fs::read(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        let (_, meta) = SafeTensors::read_metadata(&bytes).map_err(|e| fail(e.to_string()))?;
        let meta = meta.metadata().clone().unwrap_or_default();
        let get = |k: &str| {
            meta.get(k)
                .ok_or_else(|| fail(format!("no {k:?} metadata")))
        };
        if get("version")? != VERSION {
            return Err(fail(format!(
                "version {} (expected {VERSION})",
                get("version")?
            )));
        }
        let state: RunState =
            serde_json::from_str(get("state")?).map_err(|e| fail(format!("state: {e}")))?;
        let head: usize = get("replay_head")?
            .parse()
            .map_err(|e| fail(format!("replay_head: {e}")))?;
        let st = SafeTensors::deserialize(&bytes).map_err(|e| fail(e.to_string()))?;
        let tensor = |name: &str| {
            st.tensor(name)
                .map_err(|e| fail(format!("{name}: {e}")))
                .and_then(|t| {
                    if t.dtype() == Dtype::F32 {
                        Ok((t.shape().to_vec(), floats(&t)))
                    } else {
                        Err(fail(format!("{name}: dtype {:?}, expected F32", t.dtype())))
                    }
                })
        };
        let weights_of = |name: &str| {
            tensor(name).and_then(|(_, xs)| {
                unflatten(&xs).ok_or_else(|| fail(format!("{name}: {} values", xs.len())))
            })
        };
        let (shape, replay) = tensor("replay")?;
        if shape.len() != 2 || shape[1] != SAMPLE_FLOATS {
            return Err(fail(format!("replay: shape {shape:?}")));
        }
        let samples = replay.chunks_exact(SAMPLE_FLOATS).map(decode).collect();
        Ok(Self {
            memory: ReplayMemory::from_parts(samples, state.options.replay_capacity, head),
            weights: weights_of("weights")?,
            velocity: weights_of("velocity")?,
            state,
        })
    }
}
