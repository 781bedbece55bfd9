//! Benchmark of one training step at batch 32 (needs the `train` feature:
//! `cargo bench -p zerodrive-sim --features train --bench train`).

use criterion::{Criterion, criterion_group, criterion_main};
use zerodrive_core::network::{Features, NetworkWeights};
use zerodrive_core::{Action, Case, GenerativeModel};
use zerodrive_sim::episode::initial_state;
use zerodrive_sim::seeds::episode_seed;
use zerodrive_sim::trainer::{Batch, Sample, TrainConfig, Trainer};

fn training_step(c: &mut Criterion) {
    let samples: Vec<Sample> = (0..32)
        .map(|k| Sample {
            features: {
                let m = GenerativeModel::paper(Case::Continuous);
                let (s, _) =
                    initial_state(Case::Continuous, m.params(), episode_seed(9004, k as u64));
                Features::of(&s, m.params(), Case::Continuous)
            },
            policy: [0.2; Action::COUNT],
            value: 15.0,
        })
        .collect();
    let batch = Batch::new(&samples).unwrap();
    let mut t = Trainer::new(&NetworkWeights::initialised(1), TrainConfig::default()).unwrap();
    c.bench_function("training step, batch 32 (candle, CPU)", |b| {
        b.iter(|| t.step(&batch).unwrap())
    });
}

criterion_group!(benches, training_step);
criterion_main!(benches);
