//! Rule-based ego policies: the ACC (IDM) plus a lane-change rule, all through [`crate::mobil`].
//!
//! Shared by the host's three baseline agents and by standard MCTS, whose rollouts drive the ego
//! as IDM/MOBIL with the normal driver (MODEL.md §6). Each keeps the ACC setpoint (never a2/a3, as in
//! the paper's action table where IDM/MOBIL shows only keep and lane changes), finishes any lane
//! change it is in, and starts one only if the pruning allows it:
//! - [`LaneChangeRule::Never`] (`idm`): never.
//! - [`LaneChangeRule::Mobil`] (`idm-mobil`): when MOBIL with the ego's normal-driver parameters
//!   wants it.
//! - [`LaneChangeRule::ExitRight`] (`exit-idm`): to the right whenever MOBIL's safety criterion
//!   holds; on the `authors` preset whenever their kinematic check of a heuristic's lane change
//!   holds ([`crate::action::authors_heuristic_lane_change_is_safe`]), as their
//!   `IDMLaneSeekingPolicy` does.
//!
//! A lane change resets the ACC to `v_set = v_des` and `T_set` = the actual time gap on the grid
//! (MODEL.md §3); these policies do not steer `T_set` back to the normal 1.5 s afterwards.

use crate::action::{Action, ActionMask, authors_heuristic_lane_change_is_safe};
use crate::mobil;
use crate::params::Params;
use crate::scene::{Drivers, Scene};

/// When a rule-based ego starts a lane change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LaneChangeRule {
    /// Never changes lane (IDM).
    Never,
    /// MOBIL with the normal driver's politeness, threshold and safe braking (IDM/MOBIL).
    Mobil,
    /// Moves right whenever MOBIL's safety criterion allows (modified IDM/MOBIL for the exit).
    ExitRight,
}

fn lane_action(dir: i8) -> Action {
    if dir > 0 { Action::Left } else { Action::Right }
}

/// The rule-based ego's action in `scene`; always a member of `legal` when `legal` is the
/// pruning's mask for `scene` (between lanes that is a4/a5, centred it contains a1).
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
        LaneChangeRule::Mobil => mobil::decide(scene, drivers, params, 0),
        // The authors' exit heuristic checks its (non-semantic) lane change kinematically, with
        // the ego's own IDM acceleration, not with MOBIL's safety criterion.
        LaneChangeRule::ExitRight if params.authors() => {
            let lane = ego.half_lane / 2;
            let acc = mobil::idm_towards(scene, drivers, params, 0, scene.leader(0, params));
            (lane > 0 && authors_heuristic_lane_change_is_safe(scene, params, lane - 1, acc))
                .then_some(-1)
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
