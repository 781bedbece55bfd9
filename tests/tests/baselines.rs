//! The rule-based baselines never collide: 500 episodes of each case for each baseline.
//!
//! Seeds 1000+ so these episodes are not the evaluation episodes of seed 1.

use zerodrive_core::{Action, Case, GenerativeModel, Rng};
use zerodrive_sim::agents::{Agent, AgentInput, AgentKind};
use zerodrive_sim::eval::{run_episodes, summarise};

const EPISODES: usize = 500;

fn no_collisions(case: Case, agent: AgentKind) {
    let model = GenerativeModel::paper(case);
    let results = run_episodes(&model, || agent.build(), EPISODES, 1000, false).unwrap();
    let s = summarise(&model, agent.name(), 1000, &results);
    assert_eq!(s.episodes, EPISODES);
    assert_eq!(s.collisions, 0, "{:?} {:?}: ego collisions", case, agent);
    assert_eq!(
        s.any_collisions, 0,
        "{:?} {:?}: vehicle overlaps",
        case, agent
    );
    // The test must be able to fail for a reason: the episodes really were driven.
    let min_steps = if case == Case::Continuous {
        200 * EPISODES as u64
    } else {
        40 * EPISODES as u64
    };
    assert!(s.total_steps >= min_steps, "only {} steps", s.total_steps);
}

#[test]
fn idm_never_collides() {
    no_collisions(Case::Continuous, AgentKind::Idm);
    no_collisions(Case::Exit, AgentKind::Idm);
}

#[test]
fn idm_mobil_never_collides() {
    no_collisions(Case::Continuous, AgentKind::IdmMobil);
    no_collisions(Case::Exit, AgentKind::IdmMobil);
}

#[test]
fn exit_idm_never_collides() {
    no_collisions(Case::Continuous, AgentKind::ExitIdm);
    no_collisions(Case::Exit, AgentKind::ExitIdm);
}

/// The baselines are ordered as in the paper: changing lanes pays in speed, and moving right
/// early is what reaches the exit.
#[test]
fn baselines_behave_as_their_names_say() {
    let cont = GenerativeModel::paper(Case::Continuous);
    let exit = GenerativeModel::paper(Case::Exit);
    let eval = |m: &GenerativeModel, a: AgentKind| {
        summarise(
            m,
            a.name(),
            77,
            &run_episodes(m, || a.build(), 100, 77, false).unwrap(),
        )
    };
    let idm = eval(&cont, AgentKind::Idm);
    let mobil = eval(&cont, AgentKind::IdmMobil);
    assert_eq!(idm.action_distribution.idle, 1.0);
    assert!(mobil.mean_speed > idm.mean_speed);
    let exit_idm = eval(&exit, AgentKind::ExitIdm);
    let exit_mobil = eval(&exit, AgentKind::IdmMobil);
    assert_eq!(eval(&exit, AgentKind::Idm).success_rate, Some(0.0));
    assert!(exit_idm.success_rate > exit_mobil.success_rate);
    assert_eq!(exit_idm.action_distribution.left, 0.0);
}

/// Uniformly random among the unpruned actions: the pruning alone must keep the ego safe.
struct RandomLegal(Rng);

impl Agent for RandomLegal {
    fn reset(&mut self, episode_seed: u64) {
        self.0 = Rng::with_stream(episode_seed, 99);
    }
    fn act(&mut self, input: &AgentInput<'_>) -> Action {
        let options: Vec<Action> = input.legal.iter().collect();
        options[self.0.below(options.len() as u32) as usize]
    }
}

#[test]
fn random_legal_actions_never_collide() {
    for case in [Case::Continuous, Case::Exit] {
        let model = GenerativeModel::paper(case);
        let make = || Box::new(RandomLegal(Rng::from_seed(0))) as Box<dyn Agent>;
        let results = run_episodes(&model, make, EPISODES, 2000, false).unwrap();
        let s = summarise(&model, "random", 2000, &results);
        assert_eq!((s.collisions, s.any_collisions), (0, 0), "{case:?}");
        assert!(s.action_distribution.left > 0.05 && s.action_distribution.acc_up > 0.05);
    }
}
