//! Per-iteration work bounds on the recorded and constructed worst-case scenes, by counting (so
//! they hold on any machine): at most one `G` call and one network call per MCTS/NN iteration,
//! selection no deeper than the fixed path stack, rollouts of at most 20 steps per leaf for
//! standard MCTS, and a deadline overrun of at most one iteration on a fake clock.

use std::cell::Cell;

use zerodrive_core::controller::{EvaluatorKind, Setup};
use zerodrive_core::search::mcts::MAX_DEPTH;
use zerodrive_core::search::{Budget, Clock, NoClock, SearchConfig};
use zerodrive_core::{Case, GenerativeModel};
use zerodrive_sim::agents::{HostController, host_controller};
use zerodrive_sim::worst_case::{TimingCase, constructed, recorded};

/// The deployed unit with `config`: the baked int8 network for MCTS/NN, the uniform evaluator
/// for standard MCTS.
fn planner(config: SearchConfig, n: u32, case: Case) -> HostController {
    let network = if config == SearchConfig::MCTS_NN {
        EvaluatorKind::BakedI8
    } else {
        EvaluatorKind::Uniform
    };
    let setup = Setup {
        model: GenerativeModel::paper(case),
        network,
        search: config,
        seed: 3,
    };
    host_controller(setup, n).unwrap()
}

fn cases(case: Case) -> Vec<TimingCase> {
    let mut c = constructed(case);
    c.extend(recorded(case, 1, 40));
    c
}

#[test]
fn mcts_nn_does_at_most_one_model_and_one_network_call_per_iteration() {
    for case in [Case::Exit, Case::Continuous] {
        let (mut depth_high_water, mut nodes_high_water) = (0, 0);
        for c in cases(case) {
            let n = 2000;
            let mut pl = planner(SearchConfig::MCTS_NN, n, case);
            for s in &c.steps {
                pl.observe(&s.observation).unwrap();
            }
            let d = pl.decide(Budget::iterations(n), &NoClock).unwrap();
            let w = d.work;
            assert_eq!(d.iterations, n, "{}", c.class);
            assert!(w.tree_steps <= d.iterations, "{}: {w:?}", c.class);
            // The root's evaluation plus at most one per iteration.
            assert!(w.evaluations <= d.iterations + 1, "{}: {w:?}", c.class);
            assert_eq!(w.rollout_steps, 0, "{}", c.class);
            assert!(w.max_depth as usize <= MAX_DEPTH, "{}: {w:?}", c.class);
            assert!(d.nodes_used <= n as usize + 1);
            depth_high_water = depth_high_water.max(w.max_depth);
            nodes_high_water = nodes_high_water.max(d.nodes_used);
        }
        println!(
            "{}: depth high-water {depth_high_water}, nodes {nodes_high_water}",
            case.name()
        );
    }
}

#[test]
fn standard_mcts_rollouts_are_bounded() {
    for c in cases(Case::Exit) {
        let n = 200;
        let mut pl = planner(SearchConfig::STANDARD_MCTS, n, Case::Exit);
        for s in &c.steps {
            pl.observe(&s.observation).unwrap();
        }
        let d = pl.decide(Budget::iterations(n), &NoClock).unwrap();
        let w = d.work;
        assert!(
            w.tree_steps <= d.iterations && w.evaluations <= d.iterations + 1,
            "{w:?}"
        );
        assert!(w.rollout_steps <= 20 * w.evaluations, "{}: {w:?}", c.class);
        assert!(w.max_depth as usize <= MAX_DEPTH);
    }
}

/// A clock that advances by a fixed cost at every reading, like one iteration's time.
struct StepClock {
    t: Cell<u64>,
    cost: u64,
}

impl Clock for StepClock {
    fn now(&self) -> u64 {
        self.t.set(self.t.get() + self.cost);
        self.t.get()
    }
}

#[test]
fn deadline_overrun_is_at_most_one_iteration_on_worst_cases() {
    for c in constructed(Case::Exit) {
        for deadline in [1u64, 100, 1000, 9999] {
            let clock = StepClock {
                t: Cell::new(0),
                cost: 7,
            };
            let mut pl = planner(SearchConfig::MCTS_NN, 2000, Case::Exit);
            for s in &c.steps {
                pl.observe(&s.observation).unwrap();
            }
            let budget = Budget::iterations_until(2000, deadline);
            let d = pl.decide(budget, &clock).unwrap();
            let elapsed = clock.t.get();
            assert!(d.iterations >= 1);
            if d.iterations < 2000 {
                // Stopped by the deadline: it read a time at or past it, and no more than one
                // iteration's cost past it.
                assert!(
                    elapsed >= deadline && elapsed - deadline < 7,
                    "{}: {elapsed} vs {deadline}",
                    c.class
                );
            }
        }
    }
}
