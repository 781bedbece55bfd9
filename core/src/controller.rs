//! The [`Controller`]: the one deployed unit — generative model, planner (search tree and
//! particle filter), the network that guides the search, and the seed — behind two calls per
//! 0.75 s control step, [`Controller::observe`] and [`Controller::decide`].
//!
//! Everything that runs the planner wraps this type: the C ABI (`zerodrive-capi`), the Cortex-M
//! firmware (`tests/cortex-m4`), the host's `zerodrive ecu` process and `record`, and the host's
//! `mcts`/`mcts-nn` search agents. No other place assembles planner + model + network, so what the
//! C library runs, what HIL replay checks and what the evaluation scores are the same code.
//!
//! # Memory
//!
//! Capacities are const generics: `N` tree nodes (one per iteration plus the root, so an
//! `n`-iteration budget needs `N = n + 1`; more iterations than that still run, the tree just
//! stops growing) and `M` particles per tracked vehicle. [`PaperController`] is the paper's
//! preset (n = 2000, M = 500, N_max = 20). The fourth parameter is the slot memo's storage
//! ([`crate::network::slot_cache`]: [`SLOT_CACHE_SETS`] sets of four vehicles unless a type says
//! otherwise, none in [`CompactPaperController`]); it changes no decision, only how many slots
//! the int8 network computes. [`Controller::new`] is a `const fn` whose result is
//! **all zero bytes**, so a `static` controller lands in `.bss`: it costs RAM and no flash.
//! That is why the case, network and seed are not arguments of `new` but of
//! [`Controller::configure`], called once at start-up; until then every call answers
//! [`Error::NotConfigured`].
//!
//! ```compile_fail,E0080
//! // The tree links nodes with u16 indices: 70 000 nodes cannot be addressed.
//! use zerodrive_core::controller::Controller;
//! use zerodrive_core::belief::ParticleFilter;
//! use zerodrive_core::search::Node;
//! use zerodrive_core::Scene;
//! let c = Controller::<[Node<Scene>; 70_000], ParticleFilter<10>>::new();
//! ```
//!
//! # Choosing the evaluator
//!
//! [`EvaluatorKind::BakedI8`] (the deployed default: the int8 network of the case trained on the
//! model preset's own model, baked into the binary at build time), [`EvaluatorKind::BakedF32`], or [`EvaluatorKind::Uniform`] (uniform prior, value 0:
//! with [`SearchConfig::STANDARD_MCTS`] this is the standard-MCTS baseline). A host that loads
//! weights at run time (training, `--weights file`) passes its evaluator to
//! [`Controller::decide_with`] instead; the rest of the unit is the same.

use crate::belief::ParticleFilter;
use crate::error::Error;
use crate::model::{Case, GenerativeModel};
use crate::network::NetworkF32;
use crate::network::baked;
use crate::network::int8::{NetworkI8, QuantizedNetwork};
use crate::network::slot_cache::SlotSet;
use crate::observation::Observation;
use crate::scene::{Drivers, Scene};
use crate::search::{
    Belief, Budget, Clock, CompactScene, Decision, Evaluator, Node, NodeState, Planner,
    SearchConfig, UniformEvaluator,
};

/// Which evaluator guides the search.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum EvaluatorKind {
    /// The case's int8 network for the model's preset, baked in at build time — the deployed
    /// default.
    #[default]
    BakedI8 = 0,
    /// The case's f32 network for the model's preset, baked in at build time.
    BakedF32 = 1,
    /// Uniform prior over the unpruned actions, value 0 (standard MCTS).
    Uniform = 2,
}

/// Everything [`Controller::configure`] needs: case, evaluator, search parameters and seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// The generative model the search plans with.
    pub model: GenerativeModel,
    /// The evaluator.
    pub network: EvaluatorKind,
    /// The search parameters.
    pub search: SearchConfig,
    /// Seed of the search's and the belief's random streams.
    pub seed: u64,
}

impl Setup {
    /// The deployed configuration: the paper's model of `case`, MCTS/NN on the baked int8
    /// network, evaluation mode.
    pub fn deployed(case: Case, seed: u64) -> Self {
        Self {
            model: GenerativeModel::paper(case),
            network: EvaluatorKind::BakedI8,
            search: SearchConfig::MCTS_NN,
            seed,
        }
    }

    /// The standard-MCTS baseline on the paper's model of `case`: UCT with rollouts, uniform
    /// evaluator.
    pub fn standard_mcts(case: Case, seed: u64) -> Self {
        Self {
            network: EvaluatorKind::Uniform,
            search: SearchConfig::STANDARD_MCTS,
            ..Self::deployed(case, seed)
        }
    }
}

/// Where a decision starts from.
#[derive(Clone, Copy, Debug)]
pub enum Start<'a> {
    /// The belief: the last observed state with the particle filter's most likely drivers.
    Belief,
    /// A state and drivers the caller knows (omniscient evaluation, tests).
    State(&'a Scene, &'a Drivers),
}

/// The deployed unit: model, planner with its belief, evaluator choice and seed.
///
/// See the [module docs](self) for memory and set-up. A control loop:
///
/// ```
/// use zerodrive_core::controller::{Controller, Setup};
/// use zerodrive_core::belief::ParticleFilter;
/// use zerodrive_core::observation::{Observation, ObservedVehicle};
/// use zerodrive_core::search::{Budget, NoClock, Node};
/// use zerodrive_core::{AccState, Case, Scene, VehicleState};
///
/// // A small controller for the doctest; on a target: `static mut C: PaperController`.
/// let mut c = Controller::<[Node<Scene>; 101], ParticleFilter<50>>::new();
/// c.configure(Setup::deployed(Case::Exit, 7)).unwrap();
/// for step in 0..3 {
///     let ego = VehicleState::in_lane(20.0 * step as f32, 20.0, 3);
///     let car = ObservedVehicle { id: 1, x: ego.x + 40.0, y: 3.0, vx: 18.0, vy: 0.0 };
///     let obs = Observation::new(ego, AccState::NORMAL, &[car]).unwrap();
///     c.observe(&obs).unwrap();
///     let d = c.decide(Budget::iterations(100), &NoClock).unwrap();
///     assert_eq!(d.iterations, 100);
/// }
/// ```
///
/// `St` is what a tree node keeps of its scene: the [`Scene`] (exact, the default) or a
/// [`CompactScene`] ([`CompactPaperController`]).
#[derive(Clone, Debug)]
pub struct Controller<S, B, St = Scene, Memo = [SlotSet; SLOT_CACHE_SETS]> {
    planner: Planner<S, B, St>,
    model: GenerativeModel,
    network: EvaluatorKind,
    configured: bool,
    slot_cache: Memo,
}

/// The sets of four vehicles a controller's int8 network remembers within a decision
/// ([`crate::network::slot_cache`]), unless its type says otherwise: 4000 vehicles in
/// 148 000 B, which keeps [`PaperController`] under 1 MiB.
pub const SLOT_CACHE_SETS: usize = 1000;

/// The sets [`CompactPaperController`] remembers: none. Its tree and filter take 505 640 of
/// its 512 KiB, and the Cortex-M4F firmware's statics and stack leave 2.6 KB of the rest: room
/// for 17 sets (68 vehicles), not tried — a memo keeps a few thousand vehicles per decision to
/// pay, and one that finds few slots costs more than the plain pass (a computed slot is
/// requantised on its own, while the plain pass pools the sums of all slots and requantises
/// once). With no sets the evaluator takes the plain pass.
pub const COMPACT_SLOT_CACHE_SETS: usize = 0;

/// The paper's preset: a tree for n = 2000 iterations and the particle filter with M = 500
/// particles for each of N_max = 20 tracks.
pub type PaperController = Controller<[Node<Scene>; 2001], ParticleFilter<500>>;

/// The paper's preset with [`CompactScene`] nodes: the same capacities in less than 512 KiB, for
/// microcontrollers with that much SRAM. Lossy (see [`crate::search::compact`]): its decisions
/// are not bit-identical to [`PaperController`]'s, and its evaluations are measured separately.
pub type CompactPaperController = Controller<
    [Node<CompactScene>; 2001],
    ParticleFilter<500>,
    CompactScene,
    [SlotSet; COMPACT_SLOT_CACHE_SETS],
>;

impl<St: NodeState<State = Scene>, const N: usize, const M: usize, const K: usize>
    Controller<[Node<St>; N], ParticleFilter<M>, St, [SlotSet; K]>
{
    /// An unconfigured controller with room for `N` nodes and `M` particles per track;
    /// `const` and all zero bytes, so a `static` one sits in `.bss`. Call
    /// [`Controller::configure`] before anything else.
    pub const fn new() -> Self {
        const {
            assert!(N >= 1, "the tree needs room for at least the root");
            assert!(
                N <= u16::MAX as usize,
                "the tree links nodes with u16 indices: at most 65 535 nodes"
            );
            assert!(M >= 1, "a track needs at least one particle");
        }
        Self {
            planner: Planner::with_particle_filter(SearchConfig::ZEROED),
            model: GenerativeModel::ZEROED,
            network: EvaluatorKind::BakedI8,
            configured: false,
            slot_cache: [SlotSet::EMPTY; K],
        }
    }
}

impl<St: NodeState<State = Scene>, const N: usize, const M: usize, const K: usize> Default
    for Controller<[Node<St>; N], ParticleFilter<M>, St, [SlotSet; K]>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<
    St: NodeState<State = Scene>,
    S: AsRef<[Node<St>]> + AsMut<[Node<St>]>,
    B: Belief,
    Memo: AsMut<[SlotSet]>,
> Controller<S, B, St, Memo>
{
    /// An unconfigured controller over caller-provided tree storage, belief and slot memo (on
    /// the host: a boxed slice of nodes, a boxed filter and a boxed slice of entries, so
    /// nothing megabyte-sized lands on a stack; `[]` for no memo).
    pub fn with_storage(storage: S, belief: B, slot_cache: Memo) -> Result<Self, Error> {
        let planner = Planner::with_storage(storage, SearchConfig::MCTS_NN, 0)?.with_belief(belief);
        Ok(Self {
            planner,
            model: GenerativeModel::ZEROED,
            network: EvaluatorKind::BakedI8,
            configured: false,
            slot_cache,
        })
    }

    /// Sets model, evaluator, search parameters and seed, and forgets the belief. May be called
    /// again at any time (e.g. to switch case); a refused setup leaves the controller as it was.
    pub fn configure(&mut self, setup: Setup) -> Result<(), Error> {
        setup.search.validate()?;
        setup.model.params().validate()?;
        self.planner.set_config(setup.search);
        self.planner.reseed_all(setup.seed);
        self.model = setup.model;
        self.network = setup.network;
        self.configured = true;
        Ok(())
    }

    /// Switches to the model preset `preset` for the configured case (the evaluator and search
    /// parameters stay), forgets the belief and reseeds with `seed`, as [`Self::configure`]
    /// would. The baked evaluators follow the preset: each preset plans with the networks
    /// trained on its own model ([`baked`]).
    pub fn set_preset(&mut self, preset: crate::Preset, seed: u64) -> Result<(), Error> {
        self.check()?;
        self.configure(Setup {
            model: GenerativeModel::preset(preset, self.model.case()),
            network: self.network,
            search: *self.planner.config(),
            seed,
        })
    }

    /// Starts a new episode: forgets the belief and restarts both random streams from `seed`.
    pub fn reseed(&mut self, seed: u64) -> Result<(), Error> {
        self.check()?;
        self.planner.reseed_all(seed);
        Ok(())
    }

    /// Takes in one observation (belief update). A refused observation leaves the belief as it
    /// was.
    pub fn observe(&mut self, obs: &Observation) -> Result<(), Error> {
        self.check()?;
        self.planner.observe(obs, &self.model)
    }

    /// Decides from the belief with the configured evaluator: at most `budget.iterations`
    /// iterations, stopping early once `clock` reads `budget.deadline`.
    pub fn decide<C: Clock + ?Sized>(
        &mut self,
        budget: Budget,
        clock: &C,
    ) -> Result<Decision, Error> {
        self.decide_at(Start::Belief, budget, clock)
    }

    /// Decides from `start` with the configured evaluator.
    pub fn decide_at<C: Clock + ?Sized>(
        &mut self,
        start: Start<'_>,
        budget: Budget,
        clock: &C,
    ) -> Result<Decision, Error> {
        self.check()?;
        let (model, network) = (self.model, self.network);
        let (params, case) = (model.params(), model.case());
        match network {
            EvaluatorKind::BakedI8 => {
                let network = baked::i8_network(params.preset, case);
                self.decide_with_network(network, start, budget, clock)
            }
            EvaluatorKind::BakedF32 => {
                let mut ev = NetworkF32 {
                    weights: baked::f32_weights(params.preset, case),
                    params,
                    case,
                };
                Self::run(&mut self.planner, &model, start, &mut ev, budget, clock)
            }
            EvaluatorKind::Uniform => {
                let mut ev = UniformEvaluator { value: 0.0 };
                Self::run(&mut self.planner, &model, start, &mut ev, budget, clock)
            }
        }
    }

    /// Decides from `start` with an int8 network of the caller's instead of the configured
    /// evaluator (the host's run-time weights), looking slots up in the controller's memo as
    /// the baked network does ([`crate::network::slot_cache`]).
    pub fn decide_with_network<C: Clock + ?Sized>(
        &mut self,
        network: &QuantizedNetwork,
        start: Start<'_>,
        budget: Budget,
        clock: &C,
    ) -> Result<Decision, Error> {
        self.check()?;
        let model = self.model;
        let (params, case) = (model.params(), model.case());
        let mut ev =
            NetworkI8::new(network, params, case).with_slot_cache(self.slot_cache.as_mut());
        let mut decision = Self::run(&mut self.planner, &model, start, &mut ev, budget, clock)?;
        (decision.work.slots_looked_up, decision.work.slots_computed) = ev.slot_counts();
        Ok(decision)
    }

    /// Decides from `start` with a caller's evaluator instead of the configured one (the host's
    /// run-time weights: training candidates, `--weights file`).
    pub fn decide_with<E: Evaluator<Scene>, C: Clock + ?Sized>(
        &mut self,
        evaluator: &mut E,
        start: Start<'_>,
        budget: Budget,
        clock: &C,
    ) -> Result<Decision, Error> {
        self.check()?;
        let model = self.model;
        Self::run(&mut self.planner, &model, start, evaluator, budget, clock)
    }

    /// One decision of `planner` (not `self`: the evaluator may hold the slot memo).
    fn run<E: Evaluator<Scene>, K: Clock + ?Sized>(
        planner: &mut Planner<S, B, St>,
        model: &GenerativeModel,
        start: Start<'_>,
        evaluator: &mut E,
        budget: Budget,
        clock: &K,
    ) -> Result<Decision, Error> {
        match start {
            Start::Belief => planner.decide_from_belief(model, evaluator, budget, clock),
            Start::State(scene, drivers) => {
                planner.decide(model, drivers, scene, evaluator, budget, clock)
            }
        }
    }

    fn check(&self) -> Result<(), Error> {
        if self.configured {
            Ok(())
        } else {
            Err(Error::NotConfigured)
        }
    }
}

impl<S, B, St, Memo> Controller<S, B, St, Memo> {
    /// Whether [`Controller::configure`] has been called.
    pub fn is_configured(&self) -> bool {
        self.configured
    }

    /// The generative model (meaningful once configured).
    pub fn model(&self) -> &GenerativeModel {
        &self.model
    }

    /// The configured evaluator.
    pub fn network(&self) -> EvaluatorKind {
        self.network
    }

    /// The belief.
    pub fn belief(&self) -> &B {
        self.planner.belief()
    }

    /// The planner underneath (tree of the last search, search parameters).
    pub fn planner(&self) -> &Planner<S, B, St> {
        &self.planner
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::ObservedVehicle;
    use crate::scene::{AccState, VehicleState};
    use crate::search::NoClock;

    type Small = Controller<[Node<Scene>; 64], ParticleFilter<20>>;

    fn obs(step: u32) -> Observation {
        let ego = VehicleState::in_lane(16.0 * step as f32, 22.0, 1);
        let car = ObservedVehicle {
            id: 3,
            x: ego.x + 30.0,
            y: 1.0,
            vx: 20.0,
            vy: 0.0,
        };
        Observation::new(ego, AccState::NORMAL, &[car]).unwrap()
    }

    #[test]
    fn unconfigured_refuses_everything() {
        let mut c = Small::new();
        assert!(!c.is_configured());
        assert_eq!(c.observe(&obs(0)), Err(Error::NotConfigured));
        assert_eq!(
            c.decide(Budget::iterations(5), &NoClock),
            Err(Error::NotConfigured)
        );
        assert_eq!(c.reseed(1), Err(Error::NotConfigured));
    }

    #[test]
    fn bad_setup_is_refused_and_changes_nothing() {
        let mut c = Small::new();
        let mut setup = Setup::deployed(Case::Continuous, 1);
        setup.search.temperature_tau = f32::NAN;
        assert_eq!(c.configure(setup), Err(Error::InvalidSearchConfig));
        assert!(!c.is_configured());
    }

    #[test]
    fn same_seed_same_decisions() {
        let run = |seed| {
            let mut c = Small::new();
            c.configure(Setup::deployed(Case::Continuous, seed))
                .unwrap();
            let mut out = [None; 3];
            for (k, o) in out.iter_mut().enumerate() {
                c.observe(&obs(k as u32)).unwrap();
                *o = Some(c.decide(Budget::iterations(40), &NoClock).unwrap());
            }
            out
        };
        assert_eq!(run(5), run(5));
        assert_eq!(c_root_bits(&run(5)), c_root_bits(&run(5)));
    }

    /// The slot memo changes no decision: a controller without one decides the same bits; the
    /// one with a memo says how many slots it looked up and computed, and finds some.
    #[test]
    fn the_slot_memo_changes_no_decision_and_is_counted() {
        type NoMemo = Controller<[Node<Scene>; 64], ParticleFilter<20>, Scene, [SlotSet; 0]>;
        let (mut with, mut without) = (Small::new(), NoMemo::new());
        with.configure(Setup::deployed(Case::Exit, 4)).unwrap();
        without.configure(Setup::deployed(Case::Exit, 4)).unwrap();
        for k in 0..3 {
            with.observe(&obs(k)).unwrap();
            without.observe(&obs(k)).unwrap();
            let mut a = with.decide(Budget::iterations(60), &NoClock).unwrap();
            let b = without.decide(Budget::iterations(60), &NoClock).unwrap();
            assert_eq!((b.work.slots_looked_up, b.work.slots_computed), (0, 0));
            let (looked_up, computed) = (a.work.slots_looked_up, a.work.slots_computed);
            assert!(looked_up >= a.work.evaluations, "one car in every pass");
            assert!(
                0 < computed && computed < looked_up,
                "{computed} of {looked_up}"
            );
            (a.work.slots_looked_up, a.work.slots_computed) = (0, 0);
            assert_eq!(a, b);
        }
    }

    fn c_root_bits(d: &[Option<Decision>; 3]) -> [u32; 3] {
        d.map(|d| d.map_or(0, |d| d.root_value.to_bits()))
    }

    #[test]
    fn every_network_decides() {
        for network in [
            EvaluatorKind::BakedI8,
            EvaluatorKind::BakedF32,
            EvaluatorKind::Uniform,
        ] {
            let mut c = Small::new();
            let setup = Setup {
                network,
                ..Setup::deployed(Case::Exit, 2)
            };
            c.configure(setup).unwrap();
            assert_eq!(
                c.decide(Budget::iterations(5), &NoClock),
                Err(Error::NoObservation)
            );
            c.observe(&obs(0)).unwrap();
            let d = c.decide(Budget::iterations(30), &NoClock).unwrap();
            assert_eq!(d.iterations, 30);
        }
    }

    /// M8's RAM target: the paper's capacities with compact nodes fit in 512 KiB, and the
    /// compact node is 148 bytes on every target (the exact one 344 on x86-64, 336 on the M4).
    #[test]
    fn compact_paper_controller_fits_in_512_kib() {
        assert_eq!(core::mem::size_of::<Node<CompactScene>>(), 148);
        let size = core::mem::size_of::<CompactPaperController>();
        assert!(size <= 512 * 1024, "{size} B");
    }

    /// A compact controller runs the same loop; its decisions are close to, not equal to, the
    /// exact one's (measured on evaluations, not asserted here), but reproducible.
    #[test]
    fn compact_controller_decides_reproducibly() {
        type SmallCompact = Controller<[Node<CompactScene>; 64], ParticleFilter<20>, CompactScene>;
        let run = || {
            let mut c = SmallCompact::new();
            c.configure(Setup::deployed(Case::Exit, 4)).unwrap();
            let mut out = [0u32; 3];
            for (step, o) in out.iter_mut().enumerate() {
                c.observe(&obs(step as u32)).unwrap();
                let d = c.decide(Budget::iterations(40), &NoClock).unwrap();
                assert_eq!(d.iterations, 40);
                *o = d.root_value.to_bits();
            }
            out
        };
        assert_eq!(run(), run());
    }
}
