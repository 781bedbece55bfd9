//! Rule-based ego policies: the ACC (IDM) plus a lane-change rule, all through [`crate::mobil`].
//!
//! Shared by the host's three baseline agents and by standard MCTS, whose rollouts drive the ego
//! as IDM/MOBIL (MODEL.md §6). Each keeps the ACC setpoint (never a2/a3, as in
//! the paper's action table where IDM/MOBIL shows only keep and lane changes), finishes any lane
//! change it is in, and starts one only if the pruning allows it:
//! - [`LaneChangeRule::Never`] (`idm`): never.
//! - [`LaneChangeRule::Mobil`] (`idm-mobil`): when MOBIL with the ego's normal-driver parameters
//!   wants it.
//! - [`LaneChangeRule::RolloutMobil`] (standard MCTS's continuous rollouts): [`LaneChangeRule::Mobil`];
//!   on the `authors` preset their rollout ego's MOBIL ([`AUTHORS_ROLLOUT_DRIVER`]: politeness
//!   0.5) and nothing else — not pruned: their `DeterministicBehaviorPolicy` (`heuristics.jl`)
//!   hands MOBIL's change to the model as it is, with no `is_safe` check (MOBIL's own safety
//!   criterion and the authors' gap check are the only ones).
//! - [`LaneChangeRule::ExitRight`] (`exit-idm`): to the right whenever MOBIL's safety criterion
//!   holds; on the `authors` preset whenever their kinematic check of a heuristic's lane change
//!   holds ([`crate::action::authors_heuristic_lane_change_is_safe`]), as their
//!   `IDMLaneSeekingPolicy` does.
//!
//! A lane change resets the ACC to `v_set = v_des` and `T_set` = the actual time gap on the grid
//! (MODEL.md §3); these policies do not steer `T_set` back to the normal 1.5 s afterwards.

use crate::action::{Action, ActionMask, authors_heuristic_lane_change_is_safe};
use crate::idm;
use crate::mobil;
use crate::params::{DriverParams, Params};
use crate::scene::{Drivers, Scene};

/// When a rule-based ego starts a lane change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LaneChangeRule {
    /// Never changes lane (IDM).
    Never,
    /// MOBIL with the normal driver's politeness, threshold and safe braking (IDM/MOBIL).
    Mobil,
    /// Standard MCTS's rollout ego in the continuous case: [`Self::Mobil`], but on `authors`
    /// the authors' rollout ego ([`AUTHORS_ROLLOUT_DRIVER`], its change not pruned).
    RolloutMobil,
    /// Moves right whenever MOBIL's safety criterion allows (modified IDM/MOBIL for the exit).
    ExitRight,
}

/// The MOBIL parameters of the authors' IDM/MOBIL ego — the rollout policy of their standard
/// MCTS and their IDM/MOBIL reference (`scratch_cj/simulation_setup.jl`, `rollout_behavior =
/// IDMMOBILBehavior(IDMParam(1.4, 2.0, 1.5, v_des, 2.0, 4.0), MOBILParam(0.5, 2.0, 0.1))`):
/// the normal driver's, but politeness 0.5 (the paper's table has 0.05 for a normal driver).
pub const AUTHORS_ROLLOUT_DRIVER: DriverParams = DriverParams {
    politeness: 0.5,
    ..DriverParams::NORMAL
};

/// The authors' kinematic check of a non-semantic ego lane change towards `dir` (−1 right,
/// +1 left; false off the road), with the ego's own IDM acceleration behind its leader.
fn authors_heuristic_allows(scene: &Scene, drivers: &Drivers, params: &Params, dir: i8) -> bool {
    let lane = scene.ego.half_lane / 2;
    let target = if dir < 0 {
        lane.checked_sub(1)
    } else {
        Some(lane + 1)
    };
    let acc = mobil::idm_towards(scene, drivers, params, 0, scene.leader(0, params));
    target.is_some_and(|t| authors_heuristic_lane_change_is_safe(scene, params, t, acc))
}

fn lane_action(dir: i8) -> Action {
    if dir > 0 { Action::Left } else { Action::Right }
}

/// The rule-based ego's action in `scene`; a member of `legal` when `legal` is the pruning's
/// mask for `scene` (between lanes that is a4/a5, centred it contains a1) — but for the
/// `authors` rollout ego ([`LaneChangeRule::RolloutMobil`]), whose lane change is not pruned.
pub fn rule_based_action(
    rule: LaneChangeRule,
    scene: &Scene,
    drivers: &Drivers,
    params: &Params,
    legal: ActionMask,
) -> Action {
    let ego = &scene.ego;
    if ego.is_between_lanes() {
        return lane_action(ego.lane_change);
    }
    let wanted = match rule {
        LaneChangeRule::Never => None,
        // The authors' rollout ego: MOBIL with their parameters, its change given to the model
        // unchecked (`DeterministicBehaviorPolicy`, `heuristics.jl`: no `is_safe`).
        LaneChangeRule::RolloutMobil if params.authors() => {
            let sides = mobil::both_sides(scene, drivers, params, 0);
            let dir = mobil::decide_with(&sides, &idm::Driver::new(AUTHORS_ROLLOUT_DRIVER));
            return dir.map_or(Action::Keep, lane_action);
        }
        LaneChangeRule::Mobil | LaneChangeRule::RolloutMobil => {
            mobil::decide(scene, drivers, params, 0)
        }
        // The authors' exit heuristic checks its (non-semantic) lane change kinematically, with
        // the ego's own IDM acceleration, not with MOBIL's safety criterion.
        LaneChangeRule::ExitRight if params.authors() => {
            Some(-1).filter(|&dir| authors_heuristic_allows(scene, drivers, params, dir))
        }
        LaneChangeRule::ExitRight => mobil::evaluate(scene, drivers, params, 0, -1)
            .filter(|e| e.safe)
            .map(|_| -1),
    };
    match wanted.map(lane_action) {
        Some(a) if legal.contains(a) => a,
        _ => Action::Keep,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::action::legal_actions;
    use crate::model::Case;
    use crate::params::Preset;
    use crate::scene::{AccState, VehicleState};

    /// The ego in lane 0 behind a slow car, lane 1 free but for a car `behind` m behind at
    /// `v_behind`.
    fn behind_a_slow_car(behind: f32, v_behind: f32) -> (Scene, Drivers) {
        let ego = VehicleState::in_lane(0.0, 25.0, 0);
        let others = [
            VehicleState::in_lane(60.0, 20.0, 0),
            VehicleState::in_lane(behind, v_behind, 1),
        ];
        let scene = Scene::new(ego, AccState::NORMAL, &others).unwrap();
        (scene, Drivers::new(&[DriverParams::NORMAL; 2]).unwrap())
    }

    /// The rollout ego's action in [`behind_a_slow_car`], with the pruning's mask, or
    /// (`pruned_left`) with that mask less a5 (as if the pruning refused the change).
    fn rollout_action(preset: Preset, behind: f32, v_behind: f32, pruned_left: bool) -> Action {
        let p = Params::preset(preset, Case::Continuous);
        let (scene, drivers) = behind_a_slow_car(behind, v_behind);
        let mut legal = legal_actions(&scene, &drivers, &p);
        let mobil = rule_based_action(LaneChangeRule::Mobil, &scene, &drivers, &p, legal);
        // The baseline's MOBIL is the same on both presets.
        assert_eq!(mobil, Action::Left);
        if pruned_left {
            legal = ActionMask(legal.0 & !(1 << Action::Left.index()));
        }
        rule_based_action(LaneChangeRule::RolloutMobil, &scene, &drivers, &p, legal)
    }

    /// On `authors` the rollout ego changes lane whenever its MOBIL wants to, pruned or not
    /// (their `DeterministicBehaviorPolicy` checks nothing else): even with a car 20 m behind at
    /// 22 m/s in the target lane, which their heuristic's kinematic check would refuse (it
    /// could not accelerate at 3 m/s² and still stop behind the ego). On `paper-text` the
    /// pruning decides.
    #[test]
    fn authors_rollout_ego_is_not_pruned() {
        for behind in [-20.0, -30.0] {
            let act = |preset, pruned| rollout_action(preset, behind, 22.0, pruned);
            assert_eq!(act(Preset::PaperText, false), Action::Left);
            assert_eq!(act(Preset::PaperText, true), Action::Keep);
            assert_eq!(act(Preset::Authors, false), Action::Left);
            assert_eq!(act(Preset::Authors, true), Action::Left);
        }
        let p = Params::preset(Preset::Authors, Case::Continuous);
        let (scene, drivers) = behind_a_slow_car(-20.0, 22.0);
        assert!(!authors_heuristic_allows(&scene, &drivers, &p, 1));
    }
}
