//! The [`Planner`]: search tree + belief + random stream, the engine inside the deployed
//! [`crate::controller::Controller`] (which adds the model and the network; an ECU holds that).
//!
//! Created once — `Planner::new()` is a `const fn`, so its memory can sit in a `static`; on the
//! host [`Planner::with_storage`] takes a boxed slice built element by element, so no megabyte-
//! sized temporary ever lands on a 2 MiB thread stack. Then, every 0.75 s step, [`Planner::decide`]
//! runs the search from the current state under a [`Budget`]: an iteration count and/or a deadline
//! read from a caller-supplied [`Clock`], checked after every iteration. It always runs at least
//! one iteration, so even a deadline already passed yields a valid, unpruned action — after one
//! iteration, the evaluator's choice (the argmax of the masked prior).

use crate::action::{self, Action, ActionMask};
use crate::belief::ParticleFilter;
use crate::error::Error;
use crate::model::GenerativeModel;
use crate::observation::Observation;
use crate::params::DriverParams;
use crate::policy::{LaneChangeRule, rule_based_action};
use crate::rng::Rng;
use crate::scene::{Drivers, Scene};

use super::mcts::{SearchConfig, Selection, Widening, WorkCounts};
use super::tree::{Node, NodeState, SearchState, Tree};
use super::{Evaluator, Problem};

/// The model of standard MCTS's rollout steps: `model` with the ego's minimum gap the normal
/// driver's `d0 = 2 m`, so that the rollout ego is the normal driver's IDM in every parameter
/// but `v_set` and `T` (set per step, [`HighwayProblem::rollout_step`]). The authors' rollout ego is
/// `IDMParam(1.4, 2.0, 1.5, v_des, 2.0, 4.0)` (`scratch_cj/simulation_setup.jl`,
/// `rollout_behavior`: `s0 = 2.0`), while their ACC — and so the `authors` preset's
/// [`Params::acc_d0`](crate::params::Params::acc_d0) — has `d0 = 0`; on `paper-text` the ACC's
/// `d0` is already the normal driver's, and this is `model` itself.
fn rollout_model(model: &GenerativeModel) -> GenerativeModel {
    model.with_acc_d0(DriverParams::NORMAL.d0)
}

/// The authors' rollout ego (`simulation_setup.jl`) on the rollout model (`model`, from
/// [`rollout_model`]): lane changes by MOBIL in the continuous case
/// ([`LaneChangeRule::RolloutMobil`]: the normal driver's, or their `rollout_behavior`'s on
/// `authors`), towards the exit lane whenever safe in the exit case (`IDMLaneSeekingSolver`)
/// (MODEL.md §6).
fn rollout_ego_action(
    model: &GenerativeModel,
    drivers: &Drivers,
    state: &Scene,
    legal: ActionMask,
) -> Action {
    let rule = match model.case() {
        crate::model::Case::Continuous => LaneChangeRule::RolloutMobil,
        crate::model::Case::Exit => LaneChangeRule::ExitRight,
    };
    rule_based_action(rule, state, drivers, model.params(), legal)
}

/// The random stream of the search within a planner's seed.
const SEARCH_STREAM: u64 = 0x5ea7c4;

impl SearchState for Scene {
    const EMPTY: Self = Scene::EMPTY;
}

/// The highway as a search problem: the generative model with a fixed driver table (the belief's
/// most likely drivers, or the true ones in omniscient mode).
#[derive(Clone, Copy, Debug)]
pub struct HighwayProblem<'a> {
    /// The generative model.
    pub model: &'a GenerativeModel,
    /// The surrounding drivers the search assumes.
    pub drivers: &'a Drivers,
}

impl Problem for HighwayProblem<'_> {
    type State = Scene;

    fn legal_actions(&self, state: &Scene) -> ActionMask {
        action::legal_actions(state, self.drivers, self.model.params())
    }

    fn step(&self, state: &mut Scene, action: Action, rng: &mut Rng) -> (f32, bool) {
        let t = self.model.step_unchecked(state, self.drivers, action, rng);
        (t.reward, t.terminal)
    }

    /// The authors' rollout ego's action in `state`, on the rollout model (the normal driver's
    /// `d0 = 2 m`; MODEL.md §6). It reads the ego's IDM from `state`'s ACC setpoint, so it is the
    /// rollout ego's choice only in a rollout state, whose setpoint [`Self::rollout_step`] has
    /// set to the fixed IDM's (the search asks rollout steps, never this on a tree node).
    fn rollout_action(&self, state: &Scene, legal: ActionMask) -> Action {
        rollout_ego_action(&rollout_model(self.model), self.drivers, state, legal)
    }

    /// A rollout step drives the ego as a fixed IDM — the normal driver, `v_set = v_des`,
    /// `T = 1.5 s`, `d0 = 2 m` — whatever the ACC setpoint was: the authors' rollout policy acts on
    /// the acceleration directly (`DeterministicBehaviorPolicy` on a non-semantic action space).
    /// The fixed IDM is the ego's from the rollout's first step on: the lane change of that step
    /// too is chosen (and, where the rule asks, pruned) with the fixed IDM in the ego's MOBIL,
    /// not with the leaf's ACC setpoint (until session 24 the first step used the leaf's).
    fn rollout_step(&self, state: &mut Scene, rng: &mut Rng) -> Option<(f32, bool)> {
        let model = rollout_model(self.model);
        let fixed = crate::scene::AccState {
            v_set: model.params().v_des,
            t_set: DriverParams::NORMAL.t_set,
        };
        // `state` is the rollout's own copy: the leaf's ACC setpoint is not needed past here.
        state.acc = fixed;
        let legal = action::legal_actions(state, self.drivers, model.params());
        if legal.is_empty() {
            return None;
        }
        let action = rollout_ego_action(&model, self.drivers, state, legal);
        let t = model.step_with_acc(state, self.drivers, action, fixed, rng);
        Some((t.reward, t.terminal))
    }

    fn gamma(&self) -> f32 {
        self.model.params().gamma
    }
}

/// A time source in the caller's units (µs, cycles, …): a target's cycle counter plugs in here.
pub trait Clock {
    /// The current time.
    fn now(&self) -> u64;
}

/// A clock for budgets without a deadline.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoClock;

impl Clock for NoClock {
    fn now(&self) -> u64 {
        0
    }
}

/// When a search stops: after a number of iterations, or once the clock reads the deadline or
/// later. Capped by construction at [`Budget::MAX_ITERATIONS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Budget {
    iterations: u32,
    deadline: Option<u64>,
}

impl Budget {
    /// The most iterations a budget holds: the largest tree (65 535 nodes, `u16` links) has room
    /// for the root and this many new nodes. A larger request is clamped to it — more iterations
    /// would only refine the visit counts of a tree that stopped growing.
    pub const MAX_ITERATIONS: u32 = u16::MAX as u32 - 1;

    /// Exactly `n` iterations (at most [`Budget::MAX_ITERATIONS`]).
    pub const fn iterations(n: u32) -> Self {
        Self {
            iterations: if n > Self::MAX_ITERATIONS {
                Self::MAX_ITERATIONS
            } else {
                n
            },
            deadline: None,
        }
    }

    /// Up to `n` iterations (at most [`Budget::MAX_ITERATIONS`]), stopping early at `deadline`.
    pub const fn iterations_until(n: u32, deadline: u64) -> Self {
        Self {
            deadline: Some(deadline),
            ..Self::iterations(n)
        }
    }

    /// The iteration limit.
    pub const fn max_iterations(&self) -> u32 {
        self.iterations
    }

    /// The deadline, if any.
    pub const fn deadline(&self) -> Option<u64> {
        self.deadline
    }
}

/// Why a search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The iteration budget was used up.
    Iterations,
    /// The deadline was reached.
    Deadline,
}

/// The outcome of one decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The action to take: most visited (evaluation) or sampled from `policy` (training).
    pub action: Action,
    /// The root policy `π(a) ∝ N(s_0, a)^(1/τ)`, by action index.
    pub policy: [f32; Action::COUNT],
    /// Visit counts `N(s_0, a)`.
    pub visits: [u32; Action::COUNT],
    /// The root's value estimate: visit-weighted mean of `Q(s_0, a)`.
    pub root_value: f32,
    /// Iterations run.
    pub iterations: u32,
    /// Tree nodes in use at the end.
    pub nodes_used: usize,
    /// The arena filled up during the search (it then stopped growing).
    pub arena_full: bool,
    /// Why the search stopped.
    pub stop: StopReason,
    /// Work counters (G calls, evaluator calls, depth).
    pub work: WorkCounts,
}

/// A belief the planner can keep: it takes in observations and says which state and drivers
/// the search should start from (MODEL.md §4: the observed physical state with the most likely
/// drivers).
pub trait Belief {
    /// Takes in one observation; a refused observation leaves the belief unchanged.
    fn observe(&mut self, obs: &Observation, model: &GenerativeModel) -> Result<(), Error>;
    /// The state to search from, once something was observed.
    fn scene(&self) -> Option<&Scene>;
    /// The drivers the search assumes for that state's vehicles.
    fn drivers(&self) -> Drivers;
    /// Forgets everything and restarts the random stream from `seed`.
    fn reseed(&mut self, seed: u64);
}

impl<const M: usize> Belief for ParticleFilter<M> {
    fn observe(&mut self, obs: &Observation, model: &GenerativeModel) -> Result<(), Error> {
        ParticleFilter::observe(self, obs, model)
    }
    fn scene(&self) -> Option<&Scene> {
        self.last_scene()
    }
    fn drivers(&self) -> Drivers {
        self.most_likely_drivers()
    }
    fn reseed(&mut self, seed: u64) {
        ParticleFilter::reseed(self, seed)
    }
}

/// No belief: the caller passes the state and drivers to [`Planner::decide`] itself (the
/// omniscient mode, or a host that estimates drivers elsewhere).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoBelief;

/// The planner: a search tree, the search parameters, the random stream and a belief. `St` is
/// what a tree node keeps of its scene: the [`Scene`] itself (exact, the default), or a
/// [`CompactScene`](super::CompactScene) (lossy, a third of the size); `S` is the node storage
/// (`[Node<St>; N]`, or a boxed slice on the host).
#[derive(Clone, Debug)]
pub struct Planner<S, B = NoBelief, St = Scene> {
    tree: Tree<St, S>,
    config: SearchConfig,
    rng: Option<Rng>,
    seed: u64,
    belief: B,
}

/// Planner at the paper's parameters: `n = 2000` (one node per iteration plus the root) and
/// the particle filter with `M = 500` particles per track.
pub type PaperPlanner = Planner<[Node<Scene>; 2001], ParticleFilter<500>>;

impl<St: NodeState<State = Scene>, const N: usize> Planner<[Node<St>; N], NoBelief, St> {
    /// A planner with room for `N` nodes and no belief; `const`, so it can live in a `static`.
    /// Seed 0 until [`Planner::reseed`].
    pub const fn new(config: SearchConfig) -> Self {
        Self {
            tree: Tree::new(),
            config,
            rng: None,
            seed: 0,
            belief: NoBelief,
        }
    }
}

impl<St: NodeState<State = Scene>, const N: usize, const M: usize>
    Planner<[Node<St>; N], ParticleFilter<M>, St>
{
    /// A planner with room for `N` nodes and a particle filter of `M` particles per track;
    /// `const`, so it can live in a `static`. Seed 0 until [`Planner::reseed_all`].
    pub const fn with_particle_filter(config: SearchConfig) -> Self {
        Self {
            tree: Tree::new(),
            config,
            rng: None,
            seed: 0,
            belief: ParticleFilter::new(),
        }
    }
}

impl<St: NodeState<State = Scene>, S: AsRef<[Node<St>]> + AsMut<[Node<St>]>>
    Planner<S, NoBelief, St>
{
    /// A planner over caller-provided node storage, without a belief.
    pub fn with_storage(storage: S, config: SearchConfig, seed: u64) -> Result<Self, Error> {
        config.validate()?;
        let tree = Tree::with_storage(storage);
        if tree.capacity() == 0 {
            return Err(Error::ZeroCapacity);
        }
        let rng = Some(Rng::with_stream(seed, SEARCH_STREAM));
        Ok(Self {
            tree,
            config,
            rng,
            seed,
            belief: NoBelief,
        })
    }
}

impl<S, B, St> Planner<S, B, St> {
    /// The same planner keeping `belief` (reseeded with the planner's seed).
    pub fn with_belief<B2: Belief>(self, mut belief: B2) -> Planner<S, B2, St> {
        belief.reseed(self.seed);
        Planner {
            tree: self.tree,
            config: self.config,
            rng: self.rng,
            seed: self.seed,
            belief,
        }
    }

    /// The belief.
    pub fn belief(&self) -> &B {
        &self.belief
    }
}

impl<St: NodeState<State = Scene>, S: AsRef<[Node<St>]> + AsMut<[Node<St>]>, B: Belief>
    Planner<S, B, St>
{
    /// Updates the belief with one observation (MODEL.md §4). A refused observation leaves the
    /// belief as it was.
    pub fn observe(&mut self, obs: &Observation, model: &GenerativeModel) -> Result<(), Error> {
        self.belief.observe(obs, model)
    }

    /// Decides from the belief: the last observed state with the most likely drivers.
    /// Before any observation this is [`Error::NoObservation`].
    pub fn decide_from_belief<E, C>(
        &mut self,
        model: &GenerativeModel,
        evaluator: &mut E,
        budget: Budget,
        clock: &C,
    ) -> Result<Decision, Error>
    where
        E: Evaluator<Scene>,
        C: Clock + ?Sized,
    {
        let scene = self.belief.scene().ok_or(Error::NoObservation)?.clone();
        let drivers = self.belief.drivers();
        self.decide(model, &drivers, &scene, evaluator, budget, clock)
    }

    /// Restarts the random streams of the search and the belief from `seed`, forgetting the
    /// belief.
    pub fn reseed_all(&mut self, seed: u64) {
        self.reseed(seed);
        self.belief.reseed(seed);
    }
}

impl<St: NodeState<State = Scene>, S: AsRef<[Node<St>]> + AsMut<[Node<St>]>, B> Planner<S, B, St> {
    /// Restarts the search's random stream from `seed`: the same seed and inputs give the same
    /// decisions. (The belief keeps its own stream; see [`Planner::reseed_all`].)
    pub fn reseed(&mut self, seed: u64) {
        self.seed = seed;
        self.rng = Some(Rng::with_stream(seed, SEARCH_STREAM));
    }

    /// Replaces the search parameters (validated by the caller).
    pub(crate) fn set_config(&mut self, config: SearchConfig) {
        self.config = config;
    }

    /// The search parameters.
    pub fn config(&self) -> &SearchConfig {
        &self.config
    }

    /// Node capacity of the tree.
    pub fn capacity(&self) -> usize {
        self.tree.capacity()
    }

    /// The tree of the last search (for inspection and tests).
    pub fn tree(&self) -> &Tree<St, S> {
        &self.tree
    }

    /// Decides the action in `scene` with `drivers` assumed for the surrounding vehicles.
    pub fn decide<E, C>(
        &mut self,
        model: &GenerativeModel,
        drivers: &Drivers,
        scene: &Scene,
        evaluator: &mut E,
        budget: Budget,
        clock: &C,
    ) -> Result<Decision, Error>
    where
        E: Evaluator<Scene>,
        C: Clock + ?Sized,
    {
        self.config.validate()?;
        model.validate(scene, drivers)?;
        // An observed state past the exit is terminal even though an observation cannot say so.
        if model.is_terminal(scene) {
            return Err(Error::TerminalState);
        }
        if budget.max_iterations() == 0 {
            return Err(Error::EmptyBudget);
        }
        let problem = HighwayProblem { model, drivers };
        let seed = self.seed;
        let rng = self
            .rng
            .get_or_insert_with(|| Rng::with_stream(seed, SEARCH_STREAM));
        run_search(
            &mut self.tree,
            scene,
            &problem,
            evaluator,
            &self.config,
            rng,
            budget,
            clock,
        )
    }
}

/// Runs a whole search from `root` on any problem: the shared engine behind
/// [`Planner::decide`] and the tests' toy problems.
#[allow(clippy::too_many_arguments)]
pub fn run_search<St, S, P, E, C>(
    tree: &mut Tree<St, S>,
    root: &St::State,
    problem: &P,
    evaluator: &mut E,
    config: &SearchConfig,
    rng: &mut Rng,
    budget: Budget,
    clock: &C,
) -> Result<Decision, Error>
where
    St: NodeState,
    S: AsRef<[Node<St>]> + AsMut<[Node<St>]>,
    P: Problem<State = St::State>,
    E: Evaluator<St::State>,
    C: Clock + ?Sized,
{
    if budget.max_iterations() == 0 {
        return Err(Error::EmptyBudget);
    }
    let mut work = WorkCounts::default();
    tree.start(root, problem, evaluator, config, rng, &mut work)?;
    if tree.root().is_none_or(|r| r.legal.is_empty()) {
        return Err(Error::TerminalState);
    }
    let (mut iterations, mut arena_full, mut stop) = (0u32, tree.is_full(), StopReason::Iterations);
    // No visit count exceeds the iterations plus the root's own visit.
    let max_visits = u16::try_from(budget.max_iterations().saturating_add(1)).unwrap_or(u16::MAX);
    let widening = Widening::new(config, max_visits);
    while iterations < budget.max_iterations() {
        tree.iterate(problem, evaluator, config, &widening, rng, &mut work);
        iterations += 1;
        arena_full |= tree.is_full();
        if budget.deadline().is_some_and(|d| clock.now() >= d) {
            stop = StopReason::Deadline;
            break;
        }
    }
    let policy = tree.root_policy(config.temperature_tau);
    let root = tree.root().ok_or(Error::ZeroCapacity)?;
    let most_visited = tree.most_visited().ok_or(Error::TerminalState)?;
    let action = if config.training {
        // Sample from π; rounding can leave the cumulative sum just under u, hence the fallback.
        let u = rng.uniform();
        let mut acc = 0.0;
        root.legal
            .iter()
            .find(|a| {
                acc += policy[a.index()];
                u < acc
            })
            .unwrap_or(most_visited)
    } else if matches!(config.selection, Selection::Uct { .. }) {
        // Standard MCTS decides by the highest Q (`MCTS.jl`); PUCT by the visit counts.
        tree.highest_q().unwrap_or(most_visited)
    } else {
        most_visited
    };
    let total = root.total_visits().max(1) as f32;
    let root_value = root
        .legal
        .iter()
        .map(|a| root.visits[a.index()] as f32 * root.q[a.index()])
        .sum::<f32>()
        / total;
    Ok(Decision {
        action,
        policy,
        visits: root.visits.map(u32::from),
        root_value,
        iterations,
        nodes_used: tree.len(),
        arena_full,
        stop,
        work,
    })
}

#[cfg(test)]
mod tests {
    use core::cell::Cell;

    use super::*;
    use crate::model::Case;
    use crate::params::DriverParams;
    use crate::scene::{AccState, VehicleState};
    use crate::search::{Evaluation, UniformEvaluator};

    fn scene() -> (Scene, Drivers) {
        let ego = VehicleState::in_lane(0.0, 22.0, 1);
        let others = [
            VehicleState::in_lane(40.0, 18.0, 1),
            VehicleState::in_lane(-30.0, 26.0, 2),
            VehicleState::in_lane(60.0, 21.0, 0),
        ];
        let d = [
            DriverParams::TIMID,
            DriverParams::AGGRESSIVE,
            DriverParams::NORMAL,
        ];
        (
            Scene::new(ego, AccState::NORMAL, &others).unwrap(),
            Drivers::new(&d).unwrap(),
        )
    }

    /// Puts all prior mass on one action.
    struct Peaked(Action);
    impl Evaluator<Scene> for Peaked {
        fn evaluate(&mut self, _: &Scene, _: ActionMask) -> Evaluation {
            let mut prior = [0.01; Action::COUNT];
            prior[self.0.index()] = 0.96;
            Evaluation { prior, value: 15.0 }
        }
    }

    /// Advances by one tick per reading.
    struct TickClock(Cell<u64>);
    impl Clock for TickClock {
        fn now(&self) -> u64 {
            let t = self.0.get() + 1;
            self.0.set(t);
            t
        }
    }

    /// Standard MCTS's rollout ego is the authors' fixed IDM with `d0 = 2 m` (their
    /// `rollout_behavior`) on `authors` too, whose ACC has `d0 = 0`: a rollout step moves the ego
    /// as the model with that gap does, not as the preset's own ACC would.
    #[test]
    fn the_rollout_ego_keeps_the_normal_drivers_minimum_gap() {
        for case in [Case::Continuous, Case::Exit] {
            let model = GenerativeModel::preset(crate::params::Preset::Authors, case);
            assert_eq!(model.params().acc_d0, 0.0);
            // A leader 30 m ahead at the ego's speed (its desired gap, so its braking, depends on
            // `d0`); cars beside the ego in both neighbouring lanes, so that it keeps its lane.
            let ego = VehicleState::in_lane(0.0, 22.0, 1);
            let others = [
                VehicleState::in_lane(30.0, 22.0, 1),
                VehicleState::in_lane(0.0, 22.0, 0),
                VehicleState::in_lane(0.0, 22.0, 2),
            ];
            let s = Scene::new(ego, AccState::NORMAL, &others).unwrap();
            let d = Drivers::new(&[DriverParams::NORMAL; 3]).unwrap();
            let problem = HighwayProblem {
                model: &model,
                drivers: &d,
            };
            let mut rolled = s.clone();
            problem
                .rollout_step(&mut rolled, &mut Rng::from_seed(7))
                .unwrap();
            let fixed = AccState {
                v_set: 25.0,
                t_set: 1.5,
            };
            let stepped = |m: &GenerativeModel| {
                let mut t = s.clone();
                m.step_with_acc(&mut t, &d, Action::Keep, fixed, &mut Rng::from_seed(7));
                t.ego
            };
            assert_eq!(rolled.ego, stepped(&model.with_acc_d0(2.0)), "{case:?}");
            assert_ne!(rolled.ego.v, stepped(&model).v, "{case:?}");
        }
    }

    /// A rollout step does not depend on the leaf's ACC setpoint: its first step's lane change
    /// too is the fixed IDM's. Behind a car 70 m ahead at the ego's speed, a leaf at `T_set =
    /// 0.5 s` would have little to gain by changing lane (its IDM barely brakes there: `(11.5 m /
    /// 70 m)²`), the fixed IDM (`T = 1.5 s`) enough for MOBIL to move it to a free lane — on
    /// `paper-text`, whose rollout MOBIL asks the ego's IDM, the first step changed lane only
    /// from some setpoints until session 24.
    #[test]
    fn a_rollout_step_ignores_the_leafs_acc_setpoint() {
        use crate::params::Preset;
        for (preset, case) in [
            (Preset::Authors, Case::Continuous),
            (Preset::Authors, Case::Exit),
            (Preset::PaperText, Case::Continuous),
            (Preset::PaperText, Case::Exit),
        ] {
            let model = GenerativeModel::preset(preset, case);
            let p = model.params();
            let ego = VehicleState::in_lane(0.0, 19.0, 1);
            let others = [VehicleState::in_lane(78.4, 19.0, 1)];
            let d = Drivers::new(&[DriverParams::NORMAL]).unwrap();
            let problem = HighwayProblem {
                model: &model,
                drivers: &d,
            };
            let rolled = |v_set: f32, t_set: f32| {
                let mut s = Scene::new(ego, AccState { v_set, t_set }, &others).unwrap();
                problem
                    .rollout_step(&mut s, &mut Rng::from_seed(7))
                    .unwrap();
                s
            };
            let fixed = rolled(p.v_des, DriverParams::NORMAL.t_set);
            assert_ne!(fixed.ego.lane_change, 0, "{preset:?} {case:?}");
            for v_set in [p.v_set_min, p.v_des] {
                for t_set in [p.t_set_min, p.t_set_max] {
                    assert_eq!(
                        rolled(v_set, t_set),
                        fixed,
                        "{preset:?} {case:?} {v_set} {t_set}"
                    );
                }
            }
        }
    }

    #[test]
    fn one_iteration_is_the_evaluators_choice() {
        let model = GenerativeModel::paper(Case::Continuous);
        let (s, d) = scene();
        let mut planner = Planner::<[Node<Scene>; 16]>::new(SearchConfig::MCTS_NN);
        let legal = action::legal_actions(&s, &d, model.params());
        assert!(legal.len() >= 3 && legal.len() < 5, "{legal:?}");
        for a in Action::ALL {
            let dec = planner
                .decide(
                    &model,
                    &d,
                    &s,
                    &mut Peaked(a),
                    Budget::iterations(1),
                    &NoClock,
                )
                .unwrap();
            assert_eq!(dec.iterations, 1);
            if legal.contains(a) {
                assert_eq!(dec.action, a);
            } else {
                // The favourite is pruned: the masked prior is flat, so the first legal action.
                assert_eq!(Some(dec.action), legal.iter().next());
            }
        }
    }

    #[test]
    fn deadline_stops_within_one_iteration() {
        let model = GenerativeModel::paper(Case::Continuous);
        let (s, d) = scene();
        let mut planner = Planner::<[Node<Scene>; 512]>::new(SearchConfig::MCTS_NN);
        let clock = TickClock(Cell::new(0));
        let mut ev = UniformEvaluator { value: 15.0 };
        let dec = planner
            .decide(
                &model,
                &d,
                &s,
                &mut ev,
                Budget::iterations_until(10_000, 10),
                &clock,
            )
            .unwrap();
        assert_eq!((dec.iterations, dec.stop), (10, StopReason::Deadline));
        // A deadline already passed still gives one iteration and a legal action.
        let dec = planner
            .decide(
                &model,
                &d,
                &s,
                &mut ev,
                Budget::iterations_until(100, 0),
                &clock,
            )
            .unwrap();
        assert_eq!(dec.iterations, 1);
        assert!(action::legal_actions(&s, &d, model.params()).contains(dec.action));
    }

    #[test]
    fn full_arena_degrades_gracefully() {
        let model = GenerativeModel::paper(Case::Continuous);
        let (s, d) = scene();
        let mut planner = Planner::<[Node<Scene>; 8]>::new(SearchConfig::STANDARD_MCTS);
        let mut ev = UniformEvaluator { value: 0.0 };
        let dec = planner
            .decide(&model, &d, &s, &mut ev, Budget::iterations(300), &NoClock)
            .unwrap();
        assert!(dec.arena_full);
        assert_eq!((dec.nodes_used, dec.iterations), (8, 300));
        assert_eq!(dec.visits.iter().sum::<u32>(), 300);
        assert!(action::legal_actions(&s, &d, model.params()).contains(dec.action));
    }

    #[test]
    fn same_seed_same_decision() {
        let model = GenerativeModel::paper(Case::Exit);
        let (s, d) = scene();
        let run = |seed| {
            let mut p = Planner::<[Node<Scene>; 201]>::new(SearchConfig::STANDARD_MCTS);
            p.reseed(seed);
            let mut ev = UniformEvaluator { value: 0.0 };
            p.decide(&model, &d, &s, &mut ev, Budget::iterations(200), &NoClock)
                .unwrap()
        };
        let (a, b) = (run(3), run(3));
        assert_eq!(a, b);
        assert_eq!(a.root_value.to_bits(), b.root_value.to_bits());
        assert_ne!(run(3).visits, run(4).visits);
    }

    #[test]
    fn planner_decides_from_its_particle_filter() {
        use crate::observation::{Observation, ObservedVehicle};
        let model = GenerativeModel::paper(Case::Continuous);
        let mut p = Planner::<[Node<Scene>; 64], ParticleFilter<50>>::with_particle_filter(
            SearchConfig::MCTS_NN,
        );
        p.reseed_all(3);
        let mut ev = UniformEvaluator { value: 15.0 };
        assert_eq!(
            p.decide_from_belief(&model, &mut ev, Budget::iterations(10), &NoClock),
            Err(Error::NoObservation)
        );
        let ego = VehicleState::in_lane(0.0, 22.0, 1);
        for step in 0..3 {
            let x = 40.0 + 15.0 * step as f32;
            let car = ObservedVehicle {
                id: 7,
                x,
                y: 1.0,
                vx: 19.0,
                vy: 0.0,
            };
            let obs = Observation::new(
                VehicleState {
                    x: 16.0 * step as f32,
                    ..ego
                },
                AccState::NORMAL,
                &[car],
            )
            .unwrap();
            p.observe(&obs, &model).unwrap();
            let d = p
                .decide_from_belief(&model, &mut ev, Budget::iterations(10), &NoClock)
                .unwrap();
            assert_eq!(d.iterations, 10);
        }
        assert_eq!(p.belief().track(7).map(|t| t.observations()), Some(3));
    }

    #[test]
    fn budgets_are_capped_by_construction() {
        assert_eq!(
            Budget::iterations(u32::MAX).max_iterations(),
            Budget::MAX_ITERATIONS
        );
        let b = Budget::iterations_until(4_000_000_000, 9);
        assert_eq!(
            (b.max_iterations(), b.deadline()),
            (Budget::MAX_ITERATIONS, Some(9))
        );
        assert_eq!(Budget::iterations(2000).max_iterations(), 2000);
    }

    /// M10 row 12: whatever an evaluator returns, the decision's numbers are finite.
    #[test]
    fn broken_evaluator_values_are_sanitised() {
        struct Broken(f32);
        impl Evaluator<Scene> for Broken {
            fn evaluate(&mut self, _: &Scene, _: ActionMask) -> Evaluation {
                Evaluation {
                    prior: [f32::NAN, -1.0, f32::INFINITY, 0.0, f32::MIN],
                    value: self.0,
                }
            }
        }
        let model = GenerativeModel::paper(Case::Exit);
        let (s, d) = scene();
        for v in [
            f32::MIN,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ] {
            let mut p = Planner::<[Node<Scene>; 101]>::new(SearchConfig::MCTS_NN);
            let dec = p
                .decide(
                    &model,
                    &d,
                    &s,
                    &mut Broken(v),
                    Budget::iterations(100),
                    &NoClock,
                )
                .unwrap();
            assert!(dec.root_value.is_finite(), "{v}: {}", dec.root_value);
            assert!(dec.policy.iter().all(|x| x.is_finite()), "{v}");
            let root = p.tree().root().unwrap();
            assert!(
                root.q
                    .iter()
                    .chain(&root.prior)
                    .all(|x: &f32| x.is_finite()),
                "{v}"
            );
        }
    }

    /// M10 row 4: an exit-case state past the exit is terminal, though `terminal` is not set.
    #[test]
    fn a_state_past_the_exit_is_terminal() {
        let model = GenerativeModel::paper(Case::Exit);
        let (mut s, _) = scene();
        s.ego.x = model.params().x_exit + 1.0;
        s.others.clear();
        let d2 = Drivers::new(&[]).unwrap();
        let mut p = Planner::<[Node<Scene>; 8]>::new(SearchConfig::MCTS_NN);
        let mut ev = UniformEvaluator { value: 0.0 };
        assert_eq!(
            p.decide(&model, &d2, &s, &mut ev, Budget::iterations(5), &NoClock),
            Err(Error::TerminalState)
        );
        // The continuous case has no exit.
        let cont = GenerativeModel::paper(Case::Continuous);
        assert!(
            p.decide(&cont, &d2, &s, &mut ev, Budget::iterations(5), &NoClock)
                .is_ok()
        );
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let model = GenerativeModel::paper(Case::Continuous);
        let (s, d) = scene();
        let mut p = Planner::<[Node<Scene>; 4]>::new(SearchConfig::MCTS_NN);
        let mut ev = UniformEvaluator { value: 0.0 };
        assert_eq!(
            p.decide(&model, &d, &s, &mut ev, Budget::iterations(0), &NoClock),
            Err(Error::EmptyBudget)
        );
        let mut bad = s.clone();
        bad.others[0].v = f32::NAN;
        assert!(
            p.decide(&model, &d, &bad, &mut ev, Budget::iterations(5), &NoClock)
                .is_err()
        );
        let mut term = s.clone();
        term.terminal = true;
        assert_eq!(
            p.decide(&model, &d, &term, &mut ev, Budget::iterations(5), &NoClock),
            Err(Error::TerminalState)
        );
        let empty: [Node<Scene>; 0] = [];
        assert_eq!(
            Planner::with_storage(empty, SearchConfig::MCTS_NN, 1).err(),
            Some(Error::ZeroCapacity)
        );
        let cfg = SearchConfig {
            progressive_widening_alpha: f32::NAN,
            ..SearchConfig::MCTS_NN
        };
        assert_eq!(
            Planner::with_storage([Node::<Scene>::EMPTY; 2], cfg, 1).err(),
            Some(Error::InvalidSearchConfig)
        );
    }
}
