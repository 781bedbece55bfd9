//! The candle trainer against the core: same forward pass, a loss that goes down, and int8
//! agreement on recorded states with weights from a short training run.
//! Needs the `train` feature: `cargo test -p zerodrive-tests --features train --test trainer`.
#![cfg(feature = "train")]

use zerodrive_core::network::features::EMPTY_SLOT;
use zerodrive_core::network::int8::QuantizedNetwork;
use zerodrive_core::network::{Features, NetworkWeights};
use zerodrive_core::{Action, Case, GenerativeModel, Rng};
use zerodrive_sim::trainer::{Batch, Sample, TrainConfig, Trainer};
use zerodrive_sim::weights_io::{calibrate, int8_agreement, recorded_steps};

fn random_weights(seed: u64) -> NetworkWeights {
    // Glorot weights plus non-zero biases, so every term of the forward pass is exercised.
    let mut w = NetworkWeights::initialised(seed);
    let mut rng = Rng::from_seed(seed);
    let mut jitter = |b: &mut [f32]| b.iter_mut().for_each(|x| *x = 0.2 * (rng.uniform() - 0.5));
    jitter(&mut w.slot1.bias);
    jitter(&mut w.slot2.bias);
    jitter(&mut w.dense1.bias);
    jitter(&mut w.dense2.bias);
    jitter(&mut w.policy1.bias);
    jitter(&mut w.policy2.bias);
    jitter(&mut w.value1.bias);
    jitter(&mut w.value2.bias);
    w
}

fn random_features(rng: &mut Rng, filled: usize) -> Features {
    let mut f = Features {
        ego: core::array::from_fn(|_| 2.0 * rng.uniform() - 1.0),
        slots: [EMPTY_SLOT; 20],
        filled,
    };
    for s in f.slots[..filled].iter_mut() {
        *s = core::array::from_fn(|_| 2.0 * rng.uniform() - 1.0);
    }
    f
}

#[test]
fn core_forward_equals_candle_forward() {
    let w = random_weights(11);
    let trainer = Trainer::new(&w, TrainConfig::default()).unwrap();
    let mut rng = Rng::from_seed(12);
    for k in 0..200 {
        let f = random_features(&mut rng, k % 21);
        let (a, b) = (w.forward(&f), trainer.forward_one(&f).unwrap());
        for (x, y) in a.logits.iter().zip(b.logits) {
            assert!((x - y).abs() < 1e-5, "logit {x} vs {y}");
        }
        assert!((a.value_logit - b.value_logit).abs() < 1e-5);
    }
    // Exported weights are the trainer's weights.
    assert_eq!(trainer.weights().unwrap(), w);
}

#[test]
fn a_few_hundred_steps_reduce_the_loss_on_a_fixed_batch() {
    let mut rng = Rng::from_seed(21);
    let samples: Vec<Sample> = (0..32)
        .map(|k| {
            let mut policy = [0.05; Action::COUNT];
            policy[k % Action::COUNT] = 0.8;
            Sample {
                features: random_features(&mut rng, k % 21),
                policy,
                value: 2.0 + 0.5 * k as f32,
            }
        })
        .collect();
    let batch = Batch::new(&samples).unwrap();
    let mut t = Trainer::new(&NetworkWeights::initialised(3), TrainConfig::default()).unwrap();
    let first = t.step(&batch).unwrap();
    let mut last = first;
    for _ in 0..300 {
        last = t.step(&batch).unwrap();
    }
    assert!(
        last.is_finite() && last < 0.5 * first,
        "loss {first} → {last}"
    );
}

/// Recorded IDM/MOBIL steps as samples: π leans on the action taken, z is the discounted return.
fn recorded_samples(case: Case, episodes: u64, seed: u64) -> Vec<Sample> {
    let gamma = GenerativeModel::paper(case).params().gamma;
    let steps = recorded_steps(
        &zerodrive_core::GenerativeModel::paper(case),
        episodes,
        seed,
    );
    let mut out = vec![
        Sample {
            features: steps[0].features,
            policy: [0.2; 5],
            value: 0.0
        };
        steps.len()
    ];
    let mut z = 0.0;
    for (k, s) in steps.iter().enumerate().rev() {
        z = if s.last {
            s.reward
        } else {
            s.reward + gamma * z
        };
        let mut policy = [0.02; Action::COUNT];
        policy[s.action.index()] = 0.92;
        out[k] = Sample {
            features: s.features,
            policy,
            value: z,
        };
    }
    out
}

/// MODEL.md §5's int8 thresholds on ≥ 10,000 recorded states, with weights from a short training
/// run (the stand-in the issue names until M5 ships trained weights).
#[test]
fn int8_agrees_with_f32_after_a_short_training_run() {
    let case = Case::Continuous;
    let train = recorded_samples(case, 20, 8200);
    let mut t = Trainer::new(&NetworkWeights::initialised(5), TrainConfig::default()).unwrap();
    let mut rng = Rng::from_seed(9);
    for _ in 0..400 {
        let batch: Vec<Sample> = (0..32)
            .map(|_| train[rng.below(train.len() as u32) as usize])
            .collect();
        t.step(&Batch::new(&batch).unwrap()).unwrap();
    }
    let w = t.weights().unwrap();
    let features: Vec<Features> = train.iter().map(|s| s.features).collect();
    let q = QuantizedNetwork::from_f32(&w, &calibrate(&w, &features));
    let test: Vec<Features> = recorded_samples(case, 55, 8300)
        .iter()
        .map(|s| s.features)
        .collect();
    assert!(test.len() >= 10_000);
    let r = int8_agreement(&w, &q, &test, 20.0);
    eprintln!(
        "trained: argmax agreement {:.4}, |ΔV| ≤ 0.25 on {:.4} of {}",
        r.argmax, r.value_within_quarter, r.states
    );
    assert!(r.argmax >= 0.99, "{r:?}");
    assert!(r.value_within_quarter >= 0.99, "{r:?}");
}
