//! The model presets (MODEL.md §8): `paper-text` is the model every committed result was made
//! with (`reproduce.rs` checks those bit for bit), `authors` switches on the behaviour of the
//! authors' code. Here: the presets' constants, and the authors' initial states.

use zerodrive_core::{Case, GenerativeModel, Params, Preset};
use zerodrive_sim::episode::{AUTHORS_CARS, initial_state};
use zerodrive_sim::seeds::episode_seed;

#[test]
fn paper_text_is_the_default_model_and_names_round_trip() {
    for case in [Case::Exit, Case::Continuous] {
        assert_eq!(Params::preset(Preset::PaperText, case), Params::default());
        assert_eq!(
            GenerativeModel::preset(Preset::PaperText, case),
            GenerativeModel::paper(case)
        );
        assert!(Params::preset(Preset::Authors, case).validate().is_ok());
    }
    for p in Preset::ALL {
        assert_eq!(Preset::from_name(p.name()), Some(p));
    }
    assert_eq!(Preset::from_name("paper"), None);
    let a = Params::preset(Preset::Authors, Case::Exit);
    assert_eq!((a.x_sensor, a.n_init, a.acc_d0), (200.0, 250, 0.0));
    assert_eq!(
        Params::preset(Preset::Authors, Case::Continuous).n_init,
        150
    );
}

#[test]
fn authors_initial_states_fill_the_road_around_the_ego() {
    for case in [Case::Exit, Case::Continuous] {
        let p = Params::preset(Preset::Authors, case);
        let (mut cars, mut ahead) = (0usize, 0usize);
        for e in 0..40 {
            let (s, d) = initial_state(case, &p, episode_seed(1, e));
            assert!(s.validate(&p).is_ok() && d.validate(&s).is_ok());
            assert!(s.others.len() <= AUTHORS_CARS);
            assert!(s.others.iter().all(|c| c.x.abs() <= p.insert_distance));
            assert!(!s.any_collision(&p), "episode {e}");
            assert_eq!((s.ego.x, s.acc.v_set, s.acc.t_set), (0.0, 25.0, 2.5));
            cars += s.others.len();
            ahead += s.others.iter().filter(|c| c.x > 0.0).count();
        }
        // The authors' roads are nearly full (18.9 of 19 in the M9 measurement) and more cars are
        // ahead than behind; the paper-text warm-up leaves only ≈ 13 within ±300 m.
        let (cars, ahead) = (cars as f64 / 40.0, ahead as f64 / 40.0);
        assert!(cars > 18.0, "{case:?}: {cars} cars");
        assert!(ahead > cars / 2.0, "{case:?}: {ahead} of {cars} ahead");
        // Same seed, same bits.
        let e = episode_seed(1, 3);
        assert_eq!(initial_state(case, &p, e), initial_state(case, &p, e));
    }
}
