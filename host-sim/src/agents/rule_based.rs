//! The three rule-based baselines: one agent type over the core's
//! [`zerodrive_core::policy::rule_based_action`], which documents the rules.

use zerodrive_core::action::Action;
use zerodrive_core::policy::{LaneChangeRule, rule_based_action};

use super::{Agent, AgentInput};

/// An IDM ego with a lane-change rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RuleBased {
    rule: LaneChangeRule,
}

impl RuleBased {
    /// An agent following `rule`.
    pub fn new(rule: LaneChangeRule) -> Self {
        Self { rule }
    }
}

impl Agent for RuleBased {
    fn act(&mut self, input: &AgentInput<'_>) -> Action {
        let params = input.model.params();
        rule_based_action(self.rule, input.scene, input.drivers, params, input.legal)
    }
}
