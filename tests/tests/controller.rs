//! The deployed unit against the paths its wrappers took before it existed (M7): the C ABI and
//! the ECU built a `Planner` with the particle filter and called `decide_from_belief` with the
//! baked network; the host's search agents did the same with their own evaluator, or called
//! `decide` with a known state (omniscient). The `Controller` must give the same decisions, bit
//! for bit, for every evaluator and both cases. (The committed HIL logs in `tests/fixtures`,
//! recorded before the change, are replayed in `host-sim/tests/hil.rs`.)

use zerodrive_core::belief::PaperFilter;
use zerodrive_core::controller::{EvaluatorKind, Setup, Start};
use zerodrive_core::network::NetworkF32;
use zerodrive_core::network::baked;
use zerodrive_core::network::int8::NetworkI8;
use zerodrive_core::scene::Scene;
use zerodrive_core::search::{
    Budget, Decision, Evaluator, NoClock, Node, Planner, SearchConfig, UniformEvaluator,
};
use zerodrive_core::{Case, GenerativeModel, Preset};
use zerodrive_sim::agents::{BoxedFilter, host_controller};
use zerodrive_sim::sensor;
use zerodrive_sim::worst_case::{TimingCase, constructed, recorded};

const N: u32 = 150;
const SEED: u64 = 0x5eed;

/// The pre-controller assembly: a planner over a boxed tree with the boxed paper filter.
fn old_planner(config: SearchConfig) -> Planner<Box<[Node<Scene>]>, BoxedFilter> {
    let storage = vec![Node::EMPTY; N as usize + 1].into_boxed_slice();
    let mut p = Planner::with_storage(storage, config, 0)
        .unwrap()
        .with_belief(BoxedFilter(Box::new(PaperFilter::new())));
    p.reseed_all(SEED);
    p
}

fn drives(case: Case) -> Vec<TimingCase> {
    let mut c = recorded(case, 1, 25);
    c.truncate(3);
    c.extend(constructed(case).into_iter().take(1));
    c
}

/// The same decision bit for bit. The slot memo's counts are left out: they say how the int8
/// network got its outputs (a controller looks slots up in its memo, the old path computed
/// every one), not what was decided.
fn same(a: &Decision, b: &Decision, what: &str) {
    let unmemoised = |d: &Decision| {
        let mut d = *d;
        (d.work.slots_looked_up, d.work.slots_computed) = (0, 0);
        d
    };
    assert_eq!(unmemoised(a), unmemoised(b), "{what}");
    assert_eq!(a.root_value.to_bits(), b.root_value.to_bits(), "{what}");
    assert_eq!(
        a.policy.map(f32::to_bits),
        b.policy.map(f32::to_bits),
        "{what}"
    );
}

/// Runs every drive through the old path (with `old_ev`) and a controller set up with
/// `network`, from the belief and from the omniscient state.
fn check<E: Evaluator<Scene>>(
    case: Case,
    config: SearchConfig,
    network: EvaluatorKind,
    old_ev: &mut E,
) {
    let model = GenerativeModel::paper(case);
    let setup = Setup {
        model,
        network,
        search: config,
        seed: SEED,
    };
    for drive in drives(case) {
        let mut old = old_planner(config);
        let mut new = host_controller(setup, N).unwrap();
        for (k, step) in drive.steps.iter().enumerate() {
            let what = format!("{} {} step {k} ({network:?})", case.name(), drive.class);
            old.observe(&step.observation, &model).unwrap();
            new.observe(&step.observation).unwrap();
            let a = old
                .decide_from_belief(&model, old_ev, Budget::iterations(N), &NoClock)
                .unwrap();
            let b = new.decide(Budget::iterations(N), &NoClock).unwrap();
            same(&a, &b, &what);
            // Omniscient: the observed state with the true drivers.
            let scene = step.observation.to_scene(model.params()).unwrap();
            let drivers = sensor::true_drivers(&step.observation, &step.drivers);
            let a = old
                .decide(
                    &model,
                    &drivers,
                    &scene,
                    old_ev,
                    Budget::iterations(N),
                    &NoClock,
                )
                .unwrap();
            let b = new
                .decide_at(
                    Start::State(&scene, &drivers),
                    Budget::iterations(N),
                    &NoClock,
                )
                .unwrap();
            same(&a, &b, &format!("{what}, omniscient"));
        }
    }
}

#[test]
fn int8_controller_equals_the_old_c_abi_and_ecu_path() {
    for case in [Case::Exit, Case::Continuous] {
        let model = GenerativeModel::paper(case);
        let mut ev = NetworkI8::new(
            baked::i8_network(Preset::PaperText, case),
            model.params(),
            case,
        );
        check(case, SearchConfig::MCTS_NN, EvaluatorKind::BakedI8, &mut ev);
    }
}

#[test]
fn f32_controller_equals_the_old_path() {
    for case in [Case::Exit, Case::Continuous] {
        let model = GenerativeModel::paper(case);
        let mut ev = NetworkF32 {
            weights: baked::f32_weights(Preset::PaperText, case),
            params: model.params(),
            case,
        };
        check(
            case,
            SearchConfig::MCTS_NN,
            EvaluatorKind::BakedF32,
            &mut ev,
        );
    }
}

#[test]
fn standard_mcts_controller_equals_the_old_agent_path() {
    let mut ev = UniformEvaluator { value: 0.0 };
    check(
        Case::Exit,
        SearchConfig::STANDARD_MCTS,
        EvaluatorKind::Uniform,
        &mut ev,
    );
}

#[test]
fn decide_with_a_callers_evaluator_equals_the_configured_one() {
    let case = Case::Exit;
    let model = GenerativeModel::paper(case);
    let drive = &drives(case)[0];
    let mut a = host_controller(Setup::deployed(case, SEED), N).unwrap();
    let mut b = host_controller(Setup::deployed(case, SEED), N).unwrap();
    let mut ev = NetworkI8::new(
        baked::i8_network(Preset::PaperText, case),
        model.params(),
        case,
    );
    for step in &drive.steps {
        a.observe(&step.observation).unwrap();
        b.observe(&step.observation).unwrap();
        let x = a.decide(Budget::iterations(N), &NoClock).unwrap();
        let y = b
            .decide_with(&mut ev, Start::Belief, Budget::iterations(N), &NoClock)
            .unwrap();
        same(&x, &y, "decide_with");
    }
}
