//! The three rule-based baselines, one type: the ego's ACC (IDM) plus a lane-change policy.
//!
//! All three keep the ACC setpoint (they never take a2/a3, as in the paper's action table where
//! IDM/MOBIL shows only keep and lane changes) and finish any lane change they start. They differ
//! only in when they start one, and all of them go through the core's MOBIL ([`mobil`]):
//! - `Never` (agent `idm`): never.
//! - `Mobil` (agent `idm-mobil`): when MOBIL with the ego's normal-driver parameters wants it.
//! - `ExitRight` (agent `exit-idm`): to the right whenever MOBIL's safety criterion holds.
//!
//! A change is only started if the core's pruning also allows it.
//! Note: a lane change resets the ACC to `v_set = v_des` and `T_set` = the actual time gap on the
//! grid (SPEC §3); these agents do not steer `T_set` back to the normal 1.5 s afterwards.

use zerodrive_core::action::Action;
use zerodrive_core::mobil;

use super::{Agent, AgentInput};

/// When a rule-based agent starts a lane change.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LaneChangePolicy {
    /// Never changes lane (IDM).
    Never,
    /// MOBIL with the normal driver's politeness, threshold and safe braking (IDM/MOBIL).
    Mobil,
    /// Moves right whenever MOBIL's safety criterion allows (modified IDM/MOBIL for the exit).
    ExitRight,
}

/// An IDM ego with a lane-change policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RuleBased {
    policy: LaneChangePolicy,
}

impl RuleBased {
    /// An agent with `policy`.
    pub fn new(policy: LaneChangePolicy) -> Self {
        Self { policy }
    }
}

fn lane_action(dir: i8) -> Action {
    if dir > 0 { Action::Left } else { Action::Right }
}

impl Agent for RuleBased {
    fn act(&mut self, input: &AgentInput<'_>) -> Action {
        let ego = &input.scene.ego;
        if ego.is_between_lanes() {
            return lane_action(ego.lane_change);
        }
        let params = input.model.params();
        let wanted = match self.policy {
            LaneChangePolicy::Never => None,
            LaneChangePolicy::Mobil => mobil::decide(input.scene, input.drivers, params, 0),
            LaneChangePolicy::ExitRight => {
                mobil::evaluate(input.scene, input.drivers, params, 0, -1)
                    .filter(|e| e.safe)
                    .map(|_| -1)
            }
        };
        match wanted.map(lane_action) {
            Some(a) if input.legal.contains(a) => a,
            _ => Action::Keep,
        }
    }
}
