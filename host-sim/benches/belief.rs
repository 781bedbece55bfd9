//! Benchmark of one particle-filter update with 20 tracks × 500 particles, and the filter's
//! memory. Results: BENCHMARKS.md.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use zerodrive_core::belief::PaperFilter;
use zerodrive_core::observation::Observation;
use zerodrive_core::scene::N_MAX;
use zerodrive_core::{Action, Case, GenerativeModel, Rng};
use zerodrive_sim::episode::initial_state;
use zerodrive_sim::seeds::episode_seed;
use zerodrive_sim::sensor;

/// Twenty cars in sensor range: a dense block around the ego, driven one step by the model so
/// the second observation is a real successor of the first.
fn dense_observations(model: &GenerativeModel) -> (Observation, Observation) {
    let (mut scene, drivers) =
        initial_state(Case::Continuous, model.params(), episode_seed(9002, 0));
    for (k, car) in scene.others.iter_mut().enumerate() {
        // Five cars per lane, 40 m apart, all within ±100 m of the ego.
        car.x = scene.ego.x - 90.0 + 40.0 * (k / 4) as f32 + 7.0 * (k % 4) as f32;
        car.half_lane = 2 * (k % 4) as u8;
        car.lane_change = 0;
    }
    scene.ego.x += 3.0;
    let first = sensor::observe(&scene, model.params());
    let mut rng = Rng::from_seed(5);
    model.step_unchecked(&mut scene, &drivers, Action::Keep, &mut rng);
    (first, sensor::observe(&scene, model.params()))
}

fn update(c: &mut Criterion) {
    eprintln!(
        "size_of::<PaperFilter>() = {} bytes ({:.1} KiB)",
        std::mem::size_of::<PaperFilter>(),
        std::mem::size_of::<PaperFilter>() as f64 / 1024.0
    );
    let model = GenerativeModel::paper(Case::Continuous);
    let (first, second) = dense_observations(&model);
    assert_eq!(
        second.vehicles.len(),
        N_MAX,
        "the benchmark needs all 20 tracks in range"
    );
    let mut seeded = Box::new(PaperFilter::new());
    seeded.reseed(1);
    seeded.observe(&first, &model).unwrap();
    let mut group = c.benchmark_group("belief");
    group.sample_size(30);
    group.bench_function("update, 20 tracks x 500 particles", |b| {
        b.iter_batched_ref(
            || seeded.clone(),
            |f| f.observe(&second, &model).unwrap(),
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, update);
criterion_main!(benches);
