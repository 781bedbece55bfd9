//! The two hand-built scenarios behave as the paper describes, on seeds 0–7 (the positions were
//! chosen on seeds 100–161; see the module doc of `zerodrive_sim::scenario`).

use zerodrive_core::Action;
use zerodrive_sim::agents::{Agent, AgentInput, AgentKind};
use zerodrive_sim::scenario::ScenarioKind;

const SEEDS: std::ops::Range<u64> = 0..8;

fn solved(kind: ScenarioKind, make: &dyn Fn() -> Box<dyn Agent>) -> usize {
    let sc = kind.build().unwrap();
    SEEDS
        .filter(|&seed| {
            let o = sc.run(make().as_mut(), seed).unwrap();
            assert!(!o.result.ego_collision);
            o.solved
        })
        .count()
}

#[test]
fn double_lane_change_needs_planning() {
    let kind = ScenarioKind::DoubleLaneChange;
    // IDM/MOBIL stays behind the slow cars, bar the rare run where the speed noise opens lane 1
    // (0 of 62 calibration seeds; seed 1 here is such a run, which is why this is "≤ 1").
    let mobil = solved(kind, &|| AgentKind::IdmMobil.build());
    assert!(mobil <= 1, "IDM/MOBIL solved {mobil}/8");
    assert_eq!(solved(kind, &|| AgentKind::Idm.build()), 0);
    // Standard MCTS at n = 2000 overtakes both within 15 s in most runs (18 of 24 calibration
    // seeds); the threshold is half.
    let mcts = solved(kind, &|| AgentKind::Mcts.build_with(2000));
    assert!(mcts >= 4, "MCTS solved {mcts}/8");
}

/// Slows down for a few steps, then moves right whenever allowed: the maneuver the paper says
/// solves exit-special, scripted to show the scenario is solvable.
struct SlowThenRight(u32);

impl Agent for SlowThenRight {
    fn reset(&mut self, _: u64) {
        self.0 = 0;
    }
    fn act(&mut self, input: &AgentInput<'_>) -> Action {
        self.0 += 1;
        if input.scene.ego.is_between_lanes() || (self.0 > 2 && input.legal.contains(Action::Right))
        {
            Action::Right
        } else if self.0 <= 6 && input.legal.contains(Action::AccDown) {
            Action::AccDown
        } else {
            Action::Keep
        }
    }
}

#[test]
fn exit_special_needs_slowing_down_first() {
    let kind = ScenarioKind::ExitSpecial;
    assert_eq!(solved(kind, &|| AgentKind::IdmMobil.build()), 0);
    assert_eq!(solved(kind, &|| AgentKind::ExitIdm.build()), 0);
    let scripted = solved(kind, &|| Box::new(SlowThenRight(0)));
    assert!(scripted >= 4, "slow-then-right solved {scripted}/8");
}
