//! Benchmarks of the traffic model: one generative-model step with 20 surrounding vehicles, and
//! whole `idm-mobil` episodes of each case. Results go into BENCHMARKS.md.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use zerodrive_core::{Action, Case, GenerativeModel, Rng};
use zerodrive_sim::agents::AgentKind;
use zerodrive_sim::episode::{initial_state, run_episode};
use zerodrive_sim::seeds::episode_seed;

/// The first initial state (seed 1) with the full N_max = 20 surrounding vehicles.
fn full_scene(model: &GenerativeModel) -> (zerodrive_core::Scene, zerodrive_core::Drivers) {
    (0..)
        .map(|i| initial_state(Case::Continuous, model.params(), episode_seed(1, i)))
        .find(|(s, _)| s.others.len() == zerodrive_core::N_MAX)
        .expect("some initial state has 20 vehicles")
}

fn step(c: &mut Criterion) {
    let model = GenerativeModel::paper(Case::Continuous);
    let (scene, drivers) = full_scene(&model);
    let mut rng = Rng::from_seed(7);
    c.bench_function(
        "G step, 20 vehicles (unchecked, as the search calls it)",
        |b| {
            b.iter_batched_ref(
                || scene.clone(),
                |s| model.step_unchecked(s, &drivers, black_box(Action::Keep), &mut rng),
                BatchSize::SmallInput,
            )
        },
    );
    c.bench_function("G step, 20 vehicles (validated + pruning check)", |b| {
        b.iter_batched_ref(
            || scene.clone(),
            |s| model.step(s, &drivers, black_box(Action::Keep), &mut rng),
            BatchSize::SmallInput,
        )
    });
    c.bench_function("legal_actions, 20 vehicles", |b| {
        b.iter(|| model.legal_actions(black_box(&scene), &drivers))
    });
}

fn episodes(c: &mut Criterion) {
    for case in [Case::Continuous, Case::Exit] {
        let model = GenerativeModel::paper(case);
        c.bench_function(
            &format!("initial state ({} case, 200 warm-up steps)", case.name()),
            |b| b.iter(|| initial_state(case, model.params(), black_box(episode_seed(1, 0)))),
        );
        c.bench_function(
            &format!(
                "episode idm-mobil ({} case, incl. initial state)",
                case.name()
            ),
            |b| {
                b.iter(|| {
                    let mut agent = AgentKind::IdmMobil.build();
                    run_episode(&model, agent.as_mut(), black_box(episode_seed(1, 0)), false)
                })
            },
        );
    }
}

criterion_group!(benches, step, episodes);
criterion_main!(benches);
