//! Benchmarks of the search: one full n = 2000 decision of MCTS/NN (uniform evaluator) and of
//! standard MCTS on typical continuous-case scenes (initial states of validation seeds, never the
//! evaluation seed), and the planner's size at the paper's parameters. Results: BENCHMARKS.md.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use zerodrive_core::scene::Scene;
use zerodrive_core::search::{
    Budget, NoClock, Node, PaperPlanner, Planner, SearchConfig, UniformEvaluator,
};
use zerodrive_core::{Case, GenerativeModel};
use zerodrive_sim::episode::initial_state;
use zerodrive_sim::seeds::episode_seed;

/// Validation seed for benchmark scenes (the evaluation seed is 1).
const SCENE_SEED: u64 = 9001;

fn decisions(c: &mut Criterion) {
    eprintln!(
        "size_of::<PaperPlanner>() = {} bytes ({:.1} KiB); size_of::<Node<Scene>>() = {} bytes",
        std::mem::size_of::<PaperPlanner>(),
        std::mem::size_of::<PaperPlanner>() as f64 / 1024.0,
        std::mem::size_of::<Node<Scene>>()
    );
    let model = GenerativeModel::paper(Case::Continuous);
    let mut group = c.benchmark_group("decision n=2000");
    group.sample_size(10);
    for k in 0..3u64 {
        let (scene, drivers) = initial_state(
            Case::Continuous,
            model.params(),
            episode_seed(SCENE_SEED, k),
        );
        for (name, config) in [
            ("mcts-nn uniform", SearchConfig::MCTS_NN),
            ("standard mcts", SearchConfig::STANDARD_MCTS),
        ] {
            let storage = vec![Node::<Scene>::EMPTY; 2001].into_boxed_slice();
            let mut planner = Planner::with_storage(storage, config, 1).unwrap();
            let id = BenchmarkId::new(name, format!("scene {k} ({} cars)", scene.others.len()));
            group.bench_function(id, |b| {
                b.iter(|| {
                    let mut ev = UniformEvaluator { value: 0.0 };
                    planner
                        .decide(
                            &model,
                            &drivers,
                            black_box(&scene),
                            &mut ev,
                            Budget::iterations(2000),
                            &NoClock,
                        )
                        .unwrap()
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, decisions);
criterion_main!(benches);
