//! The embedded step on the constructed worst cases (M6): one control step — the belief update
//! with the last observation, then an n = 2000 MCTS/NN decision on the baked int8 network — for
//! each scene class of `zerodrive_sim::worst_case`. Results: BENCHMARKS.md.

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use zerodrive_core::network::baked;
use zerodrive_core::network::int8::NetworkI8;
use zerodrive_core::search::{Budget, NoClock, SearchConfig};
use zerodrive_core::{Case, GenerativeModel};
use zerodrive_sim::agents::pf_planner;
use zerodrive_sim::worst_case::constructed;

fn worst_case_steps(c: &mut Criterion) {
    let case = Case::Exit;
    let model = GenerativeModel::paper(case);
    let p = *model.params();
    let mut group = c.benchmark_group("worst-case step n=2000 int8");
    group.sample_size(10);
    for tc in constructed(case) {
        let mut planner = pf_planner(SearchConfig::MCTS_NN, 2000, 1).unwrap();
        let (history, last) = tc.steps.split_at(tc.steps.len() - 1);
        planner.reseed_all(1);
        for s in history {
            planner.observe(&s.observation, &model).unwrap();
        }
        // Each sample starts from the same filter state (a clone, outside the timing).
        group.bench_function(BenchmarkId::from_parameter(tc.class), |b| {
            b.iter_batched(
                || planner.clone(),
                |mut pl| {
                    pl.observe(&last[0].observation, &model).unwrap();
                    let mut ev = NetworkI8 {
                        network: baked::i8_network(case),
                        params: &p,
                        case,
                    };
                    pl.decide_from_belief(&model, &mut ev, Budget::iterations(2000), &NoClock)
                        .unwrap()
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, worst_case_steps);
criterion_main!(benches);
