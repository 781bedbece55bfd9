//! The search on a tiny deterministic toy problem with a known optimum, and never-pruned actions
//! on real highway scenes.

use zerodrive_core::search::planner::run_search;
use zerodrive_core::search::{
    Budget, NoClock, Node, Planner, Problem, SearchConfig, SearchState, Selection, Tree,
    UniformEvaluator,
};
use zerodrive_core::{Action, ActionMask, Case, GenerativeModel, Rng, Scene};
use zerodrive_sim::episode::initial_state;
use zerodrive_sim::seeds::episode_seed;

/// A corridor: position 0..=3. `Left` moves +1 (reward 0), reaching 3 is terminal with reward 10;
/// `Right` moves −1 (reward 0, not allowed at 0); `Keep` stays and pays 0.1. The greedy one-step
/// choice is Keep; the optimum is Left, three times (return γ²·10 = 9.025 against Keep's ≤ 2).
#[derive(Clone, Debug, PartialEq)]
struct Pos(i8);

impl SearchState for Pos {
    const EMPTY: Self = Pos(0);
}

struct Corridor;

impl Problem for Corridor {
    type State = Pos;
    fn legal_actions(&self, s: &Pos) -> ActionMask {
        let mut m = ActionMask::EMPTY;
        m.insert(Action::Keep);
        m.insert(Action::Left);
        if s.0 > 0 {
            m.insert(Action::Right);
        }
        m
    }
    fn step(&self, s: &mut Pos, a: Action, _rng: &mut Rng) -> (f32, bool) {
        match a {
            Action::Left => {
                s.0 += 1;
                if s.0 >= 3 { (10.0, true) } else { (0.0, false) }
            }
            Action::Right => {
                s.0 -= 1;
                (0.0, false)
            }
            _ => (0.1, false),
        }
    }
    fn rollout_action(&self, _: &Pos, _: ActionMask) -> Action {
        Action::Keep
    }
    fn gamma(&self) -> f32 {
        0.95
    }
}

/// The decision and the root's `Q(s_0, Left)`.
fn search(config: SearchConfig, n: u32) -> (zerodrive_core::search::Decision, f32) {
    let storage = vec![Node::<Pos>::EMPTY; n as usize + 1].into_boxed_slice();
    let mut tree = Tree::with_storage(storage);
    let mut rng = Rng::from_seed(1);
    let mut ev = UniformEvaluator { value: 0.0 };
    let d = run_search(
        &mut tree,
        &Pos(0),
        &Corridor,
        &mut ev,
        &config,
        &mut rng,
        Budget::iterations(n),
        &NoClock,
    )
    .unwrap();
    (d, tree.root().unwrap().q[Action::Left.index()])
}

/// Standard MCTS with an exploration constant on this toy's return scale. UCT on the raw `Q`
/// (Eq. (2)) needs `c_uct` of the order of the returns' spread: with the paper's 0.1 (made for the
/// highway's returns, 20 ± a few tenths) it sticks with the first action that returned something
/// here, where returns span 0–10.
fn standard_mcts_for_the_toy() -> SearchConfig {
    SearchConfig {
        selection: Selection::Uct { c_uct: 2.0 },
        ..SearchConfig::STANDARD_MCTS
    }
}

#[test]
fn finds_the_optimum_and_concentrates_visits() {
    for config in [SearchConfig::MCTS_NN, standard_mcts_for_the_toy()] {
        let (small, _) = search(config, 30);
        let (large, q_left) = search(config, 2000);
        assert_eq!(large.action, Action::Left, "{config:?}: {:?}", large.visits);
        let share = |d: &zerodrive_core::search::Decision| {
            d.visits[Action::Left.index()] as f32 / d.iterations as f32
        };
        assert!(share(&large) > 0.8, "{config:?}: {:?}", large.visits);
        assert!(
            share(&large) > share(&small),
            "{:?} vs {:?}",
            small.visits,
            large.visits
        );
        // Q(s_0, Left) is an average of every return backed up through it, the early ones made
        // before the terminal reward was found, so it sits below the optimum γ²·10 = 9.025 — but
        // far above anything Keep can earn (at most 0.1/(1−γ) = 2).
        assert!(
            q_left > 6.5 && q_left <= 9.03,
            "{config:?}: Q(s0, Left) = {q_left}"
        );
    }
}

#[test]
fn never_returns_a_pruned_action_on_highway_scenes() {
    let storage = || vec![Node::<Scene>::EMPTY; 101].into_boxed_slice();
    let mut planners = [
        Planner::with_storage(storage(), SearchConfig::STANDARD_MCTS, 5).unwrap(),
        Planner::with_storage(storage(), SearchConfig::MCTS_NN, 5).unwrap(),
    ];
    let mut checked = 0;
    for case in [Case::Continuous, Case::Exit] {
        let model = GenerativeModel::paper(case);
        for i in 0..24 {
            let planner = &mut planners[i as usize % 2];
            let (mut scene, drivers) = initial_state(case, model.params(), episode_seed(77, i));
            let mut rng = Rng::from_seed(i);
            for step in 0..15u32 {
                let legal = model.legal_actions(&scene, &drivers).unwrap();
                let mut ev = UniformEvaluator { value: 0.0 };
                let n = 1 + (step * 7) % 100;
                let d = planner
                    .decide(
                        &model,
                        &drivers,
                        &scene,
                        &mut ev,
                        Budget::iterations(n),
                        &NoClock,
                    )
                    .unwrap();
                assert!(legal.contains(d.action), "{:?} not in {legal:?}", d.action);
                checked += 1;
                // Drive on with a random legal action to visit lane changes in progress too.
                let options: Vec<Action> = legal.iter().collect();
                let a = options[rng.below(options.len() as u32) as usize];
                if model
                    .step(&mut scene, &drivers, a, &mut rng)
                    .unwrap()
                    .terminal
                {
                    break;
                }
            }
        }
    }
    assert!(checked > 600, "{checked}");
}
