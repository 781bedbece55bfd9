//! The particle filter: it learns, it survives awkward input, it is reproducible, and it refuses
//! bad observations without changing.

use zerodrive_core::belief::{PaperFilter, ParticleFilter};
use zerodrive_core::observation::{Observation, ObservedVehicle};
use zerodrive_core::scene::{AccState, N_MAX, VehicleState};
use zerodrive_core::{Case, Error, GenerativeModel};
use zerodrive_sim::agents::AgentKind;
use zerodrive_sim::belief_run::run_belief_episode;
use zerodrive_sim::seeds::episode_seed;

/// Normalised v_set error of the most likely particle at a vehicle's 1st and 20th observation,
/// averaged over every vehicle tracked that long in 30 continuous-case episodes (seed 4242).
#[test]
fn v_set_error_halves_within_20_observations() {
    let model = GenerativeModel::paper(Case::Continuous);
    let (mut first, mut twentieth, mut n1, mut n20) = (0.0, 0.0, 0usize, 0usize);
    for i in 0..30 {
        let mut agent = AgentKind::IdmMobil.build();
        let t = run_belief_episode(&model, agent.as_mut(), episode_seed(4242, i)).unwrap();
        // mean_abs_error_by_age is already a mean over vehicles; weight by the vehicle counts.
        first += t.mean_abs_error_by_age[0][0] * t.vehicles_by_age[0] as f64;
        n1 += t.vehicles_by_age[0];
        if let Some(e) = t.mean_abs_error_by_age.get(19) {
            twentieth += e[0] * t.vehicles_by_age[19] as f64;
            n20 += t.vehicles_by_age[19];
        }
    }
    let (first, twentieth) = (first / n1 as f64, twentieth / n20 as f64);
    eprintln!(
        "v_set error: {first:.4} at the 1st observation ({n1} vehicles), {twentieth:.4} at the 20th ({n20})"
    );
    assert!(n20 > 50, "only {n20} vehicles tracked 20 times");
    assert!(
        twentieth <= 0.5 * first,
        "v_set error {first:.3} → {twentieth:.3}"
    );
}

fn car(id: u32, x: f32, v: f32) -> ObservedVehicle {
    ObservedVehicle {
        id,
        x,
        y: 1.0,
        vx: v,
        vy: 0.0,
    }
}

fn obs(ego_x: f32, cars: &[ObservedVehicle]) -> Observation {
    Observation::new(
        VehicleState::in_lane(ego_x, 20.0, 2),
        AccState::NORMAL,
        cars,
    )
    .unwrap()
}

fn assert_sane<const M: usize>(f: &ParticleFilter<M>) {
    for t in f.tracks() {
        let mut w = [0.0f32; M];
        t.weights(&mut w);
        assert!(w.iter().all(|x| x.is_finite() && *x >= 0.0));
        assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-3);
        assert!((0..500).all(|k| {
            t.particle(k)
                .is_some_and(|d| d.to_array().iter().all(|x| x.is_finite()))
        }));
        assert!(t.most_likely().validate().is_ok());
    }
}

#[test]
fn tracks_come_and_go_and_hard_braking_is_survived() {
    let model = GenerativeModel::paper(Case::Continuous);
    let mut f = Box::new(PaperFilter::new());
    f.reseed(1);
    // Step 0: two cars. Step 1: car 1 gone, car 3 new. Step 2: car 2 brakes from 20 to 2 m/s.
    f.observe(&obs(0.0, &[car(1, 30.0, 20.0), car(2, 60.0, 20.0)]), &model)
        .unwrap();
    assert_eq!(f.tracks().count(), 2);
    f.observe(
        &obs(15.0, &[car(2, 75.0, 20.0), car(3, -40.0, 25.0)]),
        &model,
    )
    .unwrap();
    assert!(f.track(1).is_none() && f.track(3).is_some());
    assert_eq!(f.track(2).unwrap().observations(), 2);
    f.observe(
        &obs(30.0, &[car(2, 85.0, 2.0), car(3, -20.0, 25.0)]),
        &model,
    )
    .unwrap();
    assert_sane(&f);
    // A stop that no particle can explain makes every weight vanish: the track is reseeded.
    assert!(f.reseed_count() >= 1);
    // N_max vehicles at once.
    let many: Vec<ObservedVehicle> = (0..N_MAX as u32)
        .map(|i| car(100 + i, -95.0 + 9.0 * i as f32, 20.0))
        .collect();
    f.observe(&obs(45.0, &many), &model).unwrap();
    f.observe(
        &obs(
            60.0,
            &many
                .iter()
                .map(|c| ObservedVehicle {
                    x: c.x + 15.0,
                    ..*c
                })
                .collect::<Vec<_>>(),
        ),
        &model,
    )
    .unwrap();
    assert_eq!(f.tracks().count(), N_MAX);
    assert_sane(&f);
}

#[test]
fn rejected_observations_leave_the_belief_unchanged() {
    let model = GenerativeModel::paper(Case::Continuous);
    let mut f = Box::new(PaperFilter::new());
    f.reseed(2);
    f.observe(&obs(0.0, &[car(1, 30.0, 20.0)]), &model).unwrap();
    let before = f.clone();
    let bad = [
        obs(15.0, &[car(1, 45.0, f32::NAN)]),
        obs(15.0, &[car(1, 45.0, -3.0)]),
        obs(
            15.0,
            &[ObservedVehicle {
                y: 4.0,
                ..car(1, 45.0, 20.0)
            }],
        ),
        obs(15.0, &[car(1, 45.0, 20.0), car(1, 70.0, 20.0)]),
        obs(f32::INFINITY, &[car(1, 45.0, 20.0)]),
    ];
    for o in &bad {
        assert!(f.observe(o, &model).is_err(), "{o:?} accepted");
        assert!(*f == *before, "belief changed by {o:?}");
    }
    let too_many = vec![car(1, 1.0, 20.0); N_MAX + 1];
    assert_eq!(
        Observation::new(
            VehicleState::in_lane(0.0, 20.0, 1),
            AccState::NORMAL,
            &too_many
        ),
        Err(Error::TooManyVehicles)
    );
}

#[test]
fn same_seed_same_belief() {
    let model = GenerativeModel::paper(Case::Exit);
    let run = |seed| {
        let mut agent = AgentKind::IdmMobil.build();
        run_belief_episode(&model, agent.as_mut(), episode_seed(seed, 0)).unwrap()
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
}

/// M10 row 13: twenty tracked vehicles, then twenty new ids in one observation. The stale
/// tracks must be freed before the new ones are placed, so every new vehicle gets a track (and
/// its own particles) at once, with one observation counted.
#[test]
fn a_whole_new_set_of_vehicles_gets_tracks_at_once() {
    let model = GenerativeModel::paper(Case::Continuous);
    let mut f = Box::new(PaperFilter::new());
    f.reseed(5);
    let first: Vec<_> = (0..N_MAX as u32)
        .map(|k| car(k, -95.0 + 10.0 * k as f32, 22.0))
        .collect();
    f.observe(&obs(0.0, &first), &model).unwrap();
    assert_eq!(f.tracks().count(), N_MAX);
    let second: Vec<_> = (0..N_MAX as u32)
        .map(|k| car(100 + k, -94.0 + 10.0 * k as f32, 22.0))
        .collect();
    f.observe(&obs(16.0, &second), &model).unwrap();
    assert_eq!(f.tracks().count(), N_MAX, "every new vehicle is tracked");
    for k in 0..N_MAX as u32 {
        let t = f.track(100 + k).expect("a track for every new id");
        assert_eq!(t.observations(), 1, "track {k}");
        assert!(f.track(k).is_none(), "stale track {k} freed");
    }
    assert_sane(&f);
}

/// M10 deliverable 2: numbered frames. A repeated or backwards frame is refused with a typed
/// error and leaves the belief unchanged; a gap (dropped frames) is accepted without weighting
/// the particles against a one-step prediction that does not exist; unnumbered observations
/// behave as before.
#[test]
fn numbered_frames_refuse_repeats_and_survive_gaps() {
    let model = GenerativeModel::paper(Case::Continuous);
    let cars = |t: f32| {
        [
            car(1, 40.0 + 19.0 * t, 19.0),
            car(2, -30.0 + 21.0 * t, 21.0),
        ]
    };
    let frame = |k: u32| obs(16.0 * k as f32, &cars(0.75 * k as f32)).with_sequence(k);
    let mut f = Box::new(PaperFilter::new());
    f.reseed(9);
    f.observe(&frame(0), &model).unwrap();
    f.observe(&frame(1), &model).unwrap();
    let before = f.clone();
    for stale in [frame(1), frame(0)] {
        assert_eq!(f.observe(&stale, &model), Err(Error::StaleObservation));
        assert!(*f == *before, "a refused frame changed the belief");
    }
    // Frames 2–4 dropped: frame 5 is taken, the tracks kept (with their particles).
    f.observe(&frame(5), &model).unwrap();
    assert_eq!(f.track(1).map(|t| t.observations()), Some(3));
    assert_eq!(f.last_scene().map(|s| s.ego.x), Some(80.0));
    f.observe(&frame(6), &model).unwrap();
    assert_sane(&f);
    // A reseed starts numbering afresh.
    f.reseed(9);
    f.observe(&frame(0), &model).unwrap();

    // Unnumbered observations are each the next step, as before numbering existed: the same
    // belief as consecutively numbered ones.
    let (mut a, mut b) = (Box::new(PaperFilter::new()), Box::new(PaperFilter::new()));
    a.reseed(4);
    b.reseed(4);
    for k in 0..4 {
        a.observe(&frame(k), &model).unwrap();
        let mut unnumbered = frame(k);
        unnumbered.sequence = None;
        b.observe(&unnumbered, &model).unwrap();
    }
    assert_eq!(a.most_likely_drivers(), b.most_likely_drivers());
}
