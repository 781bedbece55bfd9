//! Reproducibility: the same seed gives the same bits; different seeds give different episodes.

use zerodrive_core::{Case, GenerativeModel};
use zerodrive_sim::agents::AgentKind;
use zerodrive_sim::episode::{initial_state, run_episode};
use zerodrive_sim::eval::evaluate;
use zerodrive_sim::seeds::episode_seed;

#[test]
fn same_seed_same_trajectory() {
    for case in [Case::Continuous, Case::Exit] {
        let model = GenerativeModel::paper(case);
        for i in 0..5 {
            let s = episode_seed(42, i);
            let a = run_episode(&model, AgentKind::IdmMobil.build().as_mut(), s, true).unwrap();
            let b = run_episode(&model, AgentKind::IdmMobil.build().as_mut(), s, true).unwrap();
            assert_eq!(a, b);
            // Bit for bit, not just approximately.
            for (x, y) in a.trace.iter().zip(&b.trace) {
                assert_eq!(x.ego.x.to_bits(), y.ego.x.to_bits());
                assert_eq!(x.reward.to_bits(), y.reward.to_bits());
            }
            assert!(!a.trace.is_empty());
        }
    }
}

#[test]
fn different_seeds_different_episodes() {
    let model = GenerativeModel::paper(Case::Continuous);
    let (s1, _) = initial_state(Case::Continuous, model.params(), episode_seed(1, 0));
    let (s2, _) = initial_state(Case::Continuous, model.params(), episode_seed(1, 1));
    let (s3, _) = initial_state(Case::Continuous, model.params(), episode_seed(2, 0));
    assert_ne!(s1, s2);
    assert_ne!(s1, s3);
    let a = run_episode(
        &model,
        AgentKind::Idm.build().as_mut(),
        episode_seed(1, 0),
        true,
    )
    .unwrap();
    let b = run_episode(
        &model,
        AgentKind::Idm.build().as_mut(),
        episode_seed(2, 0),
        true,
    )
    .unwrap();
    assert_ne!(a.trace, b.trace);
}

#[test]
fn evaluation_is_bit_identical_across_runs() {
    let model = GenerativeModel::paper(Case::Exit);
    let run = |seed| {
        evaluate(
            &model,
            "exit-idm",
            || AgentKind::ExitIdm.build(),
            40,
            seed,
            false,
        )
        .unwrap()
    };
    let (a, b) = (run(9), run(9));
    // Debug formatting prints every f64 exactly, so equal text means equal bits.
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(a.mean_speed.to_bits(), b.mean_speed.to_bits());
    assert_ne!(a.mean_speed.to_bits(), run(10).mean_speed.to_bits());
}

#[test]
fn initial_states_follow_the_spec() {
    for case in [Case::Continuous, Case::Exit] {
        let model = GenerativeModel::paper(case);
        let mut lanes = [0u32; 4];
        for i in 0..50 {
            let (scene, drivers) = initial_state(case, model.params(), episode_seed(5, i));
            assert!(model.validate(&scene, &drivers).is_ok());
            assert_eq!(scene.ego.x, 0.0);
            assert_eq!(scene.acc, zerodrive_core::AccState::NORMAL);
            assert!(!scene.ego.is_between_lanes());
            assert!(!scene.any_collision(model.params()));
            // The warm-up fills the road: 200 insertion attempts reach well over half of N_max.
            assert!(
                scene.others.len() >= 12,
                "only {} vehicles",
                scene.others.len()
            );
            lanes[(scene.ego.half_lane / 2) as usize] += 1;
        }
        if case == Case::Exit {
            assert_eq!(lanes, [0, 0, 0, 50]);
        } else {
            assert!(lanes.iter().all(|&n| n > 0), "ego lanes {lanes:?}");
        }
    }
}
