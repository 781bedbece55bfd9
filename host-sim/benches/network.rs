//! Benchmarks of the network: f32 and int8 forward passes (typical 8–15 vehicles in range, and
//! the worst case of 20), and the size of the constants. The training step is in `train.rs`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use zerodrive_core::network::int8::QuantizedNetwork;
use zerodrive_core::network::{Features, NetworkWeights, baked};
use zerodrive_core::{Case, GenerativeModel, Preset};
use zerodrive_sim::episode::initial_state;
use zerodrive_sim::seeds::episode_seed;

/// Features of validation-seed initial states with `filled` cars in range, or padded copies.
fn features_with(filled: usize) -> Features {
    let model = GenerativeModel::paper(Case::Continuous);
    for i in 0..500 {
        let (s, _) = initial_state(Case::Continuous, model.params(), episode_seed(9003, i));
        let f = Features::of(&s, model.params(), Case::Continuous);
        if f.filled >= filled {
            let mut f = f;
            f.filled = filled;
            for slot in f.slots[filled..].iter_mut() {
                *slot = zerodrive_core::network::features::EMPTY_SLOT;
            }
            return f;
        }
    }
    // Not enough cars in range: fill with copies of the first slot.
    let (s, _) = initial_state(Case::Continuous, model.params(), episode_seed(9003, 0));
    let mut f = Features::of(&s, model.params(), Case::Continuous);
    let first = f.slots[0];
    for slot in f.slots[f.filled..filled].iter_mut() {
        *slot = first;
    }
    f.filled = filled;
    f
}

fn forward(c: &mut Criterion) {
    eprintln!(
        "size_of NetworkWeights = {} B, QuantizedNetwork = {} B; MACs: 8 cars {}, 15 cars {}, 20 cars {}",
        std::mem::size_of::<NetworkWeights>(),
        std::mem::size_of::<QuantizedNetwork>(),
        NetworkWeights::macs(8),
        NetworkWeights::macs(15),
        NetworkWeights::macs(20)
    );
    let (w, q) = (
        baked::f32_weights(Preset::PaperText, Case::Continuous),
        baked::i8_network(Preset::PaperText, Case::Continuous),
    );
    let mut group = c.benchmark_group("forward");
    for filled in [8usize, 15, 20] {
        let f = features_with(filled);
        group.bench_with_input(BenchmarkId::new("f32", filled), &f, |b, f| {
            b.iter(|| w.forward(black_box(f)))
        });
        group.bench_with_input(BenchmarkId::new("i8", filled), &f, |b, f| {
            b.iter(|| q.forward(black_box(f)))
        });
        // As the search's evaluator (`NetworkI8`) runs it: the empty slot's accumulators
        // computed once, not per pass.
        let padding = q.padding();
        group.bench_with_input(BenchmarkId::new("i8-deployed", filled), &f, |b, f| {
            b.iter(|| q.forward_padded(black_box(f), padding.as_ref()))
        });
    }
    group.finish();
}

criterion_group!(benches, forward);
criterion_main!(benches);
