//! The embedded step on the constructed worst cases (M6): one control step — the belief update
//! with the last observation, then an n = 2000 MCTS/NN decision on the baked int8 network — for
//! each scene class of `zerodrive_sim::worst_case`. Results: BENCHMARKS.md.

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use zerodrive_core::Case;
use zerodrive_core::controller::Setup;
use zerodrive_core::search::{Budget, NoClock};
use zerodrive_sim::agents::host_controller;
use zerodrive_sim::worst_case::constructed;

fn worst_case_steps(c: &mut Criterion) {
    let case = Case::Exit;
    let mut group = c.benchmark_group("worst-case step n=2000 int8");
    group.sample_size(10);
    for tc in constructed(case) {
        let mut planner = host_controller(Setup::deployed(case, 1), 2000).unwrap();
        let (history, last) = tc.steps.split_at(tc.steps.len() - 1);
        for s in history {
            planner.observe(&s.observation).unwrap();
        }
        // Each sample starts from the same filter state (a clone, outside the timing).
        group.bench_function(BenchmarkId::from_parameter(tc.class), |b| {
            b.iter_batched(
                || planner.clone(),
                |mut pl| {
                    pl.observe(&last[0].observation).unwrap();
                    pl.decide(Budget::iterations(2000), &NoClock).unwrap()
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, worst_case_steps);
criterion_main!(benches);
