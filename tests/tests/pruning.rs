//! Pruning, checked independently of the core's own pruning code: over the states of many
//! simulated episodes, every offered lane change satisfies MODEL.md §3 (gaps ≥ 4.8 m, IDM braking of
//! the ego and of the new follower ≥ −7 m/s²), and between lanes only a4/a5 are offered.

use zerodrive_core::idm::{Leader, acceleration};
use zerodrive_core::scene::{Drivers, Scene};
use zerodrive_core::{Action, Case, GenerativeModel, Params};
use zerodrive_sim::agents::{Agent, AgentInput, AgentKind};
use zerodrive_sim::episode::{initial_state, run_from};
use zerodrive_sim::seeds::episode_seed;

/// Recomputes lane-change safety from scratch: scan all vehicles occupying `target`.
fn safe_by_hand(scene: &Scene, drivers: &Drivers, p: &Params, target: u8) -> bool {
    let ego = scene.ego;
    let ego_driver = drivers.driver(scene, 0, p);
    let mut ahead: Option<(f32, f32)> = None; // (gap, v)
    let mut behind: Option<(f32, f32, usize)> = None;
    for (k, car) in scene.others.iter().enumerate() {
        if !car.occupies(target) {
            continue;
        }
        let half = 0.5 * (p.ego_length + p.car_length);
        // On equal x the car (index ≥ 1) counts as ahead of the ego (index 0).
        if car.x >= ego.x {
            let gap = car.x - ego.x - half;
            if ahead.is_none_or(|(g, _)| gap < g) {
                ahead = Some((gap, car.v));
            }
        } else {
            let gap = ego.x - car.x - half;
            if behind.is_none_or(|(g, _, _)| gap < g) {
                behind = Some((gap, car.v, k + 1));
            }
        }
    }
    let lead_ok = ahead.is_none_or(|(gap, v)| {
        gap >= 4.8 && acceleration(&ego_driver, ego.v, Some(Leader { gap, v })) >= -7.0
    });
    let follow_ok = behind.is_none_or(|(gap, v, i)| {
        let d = drivers.driver(scene, i, p);
        gap >= 4.8 && acceleration(&d, v, Some(Leader { gap, v: ego.v })) >= -7.0
    });
    lead_ok && follow_ok
}

/// Checks every state it is asked to act in, then acts like IDM/MOBIL (or a random legal action).
struct Checker {
    inner: Box<dyn Agent>,
    seed: u64,
    checked_changes: usize,
    checked_between: usize,
}

impl Agent for Checker {
    fn act(&mut self, input: &AgentInput<'_>) -> Action {
        let (s, d, p) = (input.scene, input.drivers, input.model.params());
        if s.ego.is_between_lanes() {
            assert!(input.legal.contains(Action::Right) && input.legal.contains(Action::Left));
            assert_eq!(input.legal.len(), 2, "between lanes only a4/a5");
            self.checked_between += 1;
        } else {
            let lane = s.ego.half_lane / 2;
            for (a, target) in [
                (Action::Right, lane.checked_sub(1)),
                (Action::Left, Some(lane + 1)),
            ] {
                let expected = target.is_some_and(|t| t < 4 && safe_by_hand(s, d, p, t));
                assert_eq!(input.legal.contains(a), expected, "{a} in {s:?}");
                self.checked_changes += 1;
            }
        }
        // Mix in random legal actions so the ego also visits odd states.
        self.seed = zerodrive_core::rng::splitmix64(self.seed);
        if self.seed.is_multiple_of(4) {
            let options: Vec<Action> = input.legal.iter().collect();
            return options[(self.seed >> 8) as usize % options.len()];
        }
        self.inner.act(input)
    }
}

#[test]
fn offered_lane_changes_are_safe_and_unsafe_ones_are_not_offered() {
    let (mut changes, mut between) = (0, 0);
    for case in [Case::Continuous, Case::Exit] {
        let model = GenerativeModel::paper(case);
        for i in 0..60 {
            let es = episode_seed(314, i);
            let (scene, drivers) = initial_state(case, model.params(), es);
            let mut agent = Checker {
                inner: AgentKind::IdmMobil.build(),
                seed: es,
                checked_changes: 0,
                checked_between: 0,
            };
            let r = run_from(&model, &mut agent, scene, &drivers, es, false).unwrap();
            assert!(!r.ego_collision && !r.any_collision);
            changes += agent.checked_changes;
            between += agent.checked_between;
        }
    }
    assert!(changes > 5000 && between > 100, "{changes} {between}");
}
