//! One search: selection, progressive widening, expansion, backup (Algorithm 1), and the root
//! policy, Eq. (5).
//!
//! An iteration descends from the root with a fixed-size path stack (no recursion): at each state
//! node it selects an unpruned action by [`Selection`]; if `|C(s,a)| ≤ k·N(s,a)^α` (progressive
//! widening) it samples a new child `s' ~ G(s, a)`, evaluates it (`V = 0` if terminal) and backs up
//! `q = r + γ·V(s')`; otherwise it picks an existing child uniformly and descends. New leaves start
//! with `Q(s', ·) = V(s')` and `N(s', ·) = 0`. Every loop is bounded: the descent by
//! [`MAX_DEPTH`], the rollout by its step count, the child walk by the child count.
//!
//! When the arena is full the tree stops growing: an action with children descends as usual, one
//! without children backs up its current `Q(s, a)` — the search keeps refining visit counts and
//! still returns a decision.

use crate::action::{Action, ActionMask};
use crate::error::Error;
use crate::max_safe::ROOT_IS_SOFTWARE;
use crate::rng::Rng;

use super::tree::{NodeState, Tree};
use super::{Evaluation, Evaluator, Problem};

/// Largest magnitude a leaf value may have. Far beyond any return of the model (at most
/// `(1 + exit reward)/(1 − γ)` = 400 at the paper's parameters), yet small enough that sums over
/// the 65 535 visits a tree can hold stay finite in `f32`.
pub const MAX_VALUE: f32 = 1.0e6;

/// An evaluator's or rollout's value made safe for the backup: NaN becomes 0, everything else
/// is clamped to ±[`MAX_VALUE`] (so `f32::MIN` or ±∞ from a broken evaluator cannot make `Q` or
/// the root value infinite). Values of the real evaluators are far inside and pass unchanged.
pub fn sanitize_value(value: f32) -> f32 {
    if value.is_nan() {
        0.0
    } else {
        value.clamp(-MAX_VALUE, MAX_VALUE)
    }
}

/// Longest path of one iteration; a deeper node is treated as a leaf valued by its `V(s)`.
pub const MAX_DEPTH: usize = 64;

/// The selection rule.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u8)] // explicit tags: the all-zero `SearchConfig::ZEROED` is `Puct { c_puct: 0.0 }`
pub enum Selection {
    /// MCTS/NN, Eq. (4): `Q/Q_max + c_puct·P(s,a)·√(Σ_b N(s,b) + 1)/(N(s,a) + 1)`.
    Puct {
        /// Exploration constant `c_puct`.
        c_puct: f32,
    },
    /// Standard MCTS, Eq. (2): `Q + c_uct·√(ln N(s)/N(s,a))` on the raw `Q`; untried actions
    /// first from a node's third visit on ([`uct_score`]), ties broken at random; the decision
    /// is the highest-`Q` root action (the authors' `MCTS.jl`, `dpw.jl`).
    Uct {
        /// Exploration constant `c_uct`.
        c_uct: f32,
    },
}

/// Where a new leaf's value `V(s')` comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u8)] // explicit tags: the all-zero `SearchConfig::ZEROED` is `Evaluator`
pub enum LeafValue {
    /// The evaluator's value (MCTS/NN).
    Evaluator,
    /// The discounted return of a rollout with the problem's default policy (standard MCTS).
    Rollout {
        /// The horizon in steps, counting the tree depth: a leaf `d` edges below the root rolls
        /// out `steps − d` steps, and the tree grows no deeper than `steps` (the authors'
        /// `max_depth = 20`, decremented by both).
        steps: u32,
    },
}

/// Parameters of a search (paper Table "MCTS and NN parameters").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchConfig {
    /// Selection rule and its constant.
    pub selection: Selection,
    /// Leaf values.
    pub leaf_value: LeafValue,
    /// Progressive widening `k`.
    pub progressive_widening_k: f32,
    /// Progressive widening `α`.
    pub progressive_widening_alpha: f32,
    /// Temperature `τ` of the returned policy, Eq. (5).
    pub temperature_tau: f32,
    /// Dirichlet concentration `β` of the root noise.
    pub dirichlet_beta: f32,
    /// Weight `ε` of the root noise.
    pub dirichlet_epsilon: f32,
    /// Training mode: root Dirichlet noise on, action sampled from π. Evaluation mode: no noise,
    /// most visited action.
    pub training: bool,
}

impl SearchConfig {
    /// MCTS/NN with the paper's parameters (evaluation mode).
    pub const MCTS_NN: Self = Self {
        selection: Selection::Puct { c_puct: 0.1 },
        leaf_value: LeafValue::Evaluator,
        progressive_widening_k: 1.0,
        progressive_widening_alpha: 0.3,
        temperature_tau: 1.1,
        dirichlet_beta: 1.0,
        dirichlet_epsilon: 0.25,
        training: false,
    };

    /// Standard MCTS baseline: UCT with `c_uct = 0.1`, same widening, a 20-step horizon.
    pub const STANDARD_MCTS: Self = Self {
        selection: Selection::Uct { c_uct: 0.1 },
        leaf_value: LeafValue::Rollout { steps: 20 },
        ..Self::MCTS_NN
    };

    /// All zero bytes (and invalid: `τ = 0`): the configuration of a controller not yet
    /// configured, so that a `static` one is all zeros and sits in `.bss`.
    pub(crate) const ZEROED: Self = Self {
        selection: Selection::Puct { c_puct: 0.0 },
        leaf_value: LeafValue::Evaluator,
        progressive_widening_k: 0.0,
        progressive_widening_alpha: 0.0,
        temperature_tau: 0.0,
        dirichlet_beta: 0.0,
        dirichlet_epsilon: 0.0,
        training: false,
    };

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), Error> {
        let c = match self.selection {
            Selection::Puct { c_puct } => c_puct,
            Selection::Uct { c_uct } => c_uct,
        };
        let ok = |x: f32, lo: f32, hi: f32| x.is_finite() && (lo..=hi).contains(&x);
        let rollout_ok = match self.leaf_value {
            LeafValue::Rollout { steps } => steps <= 10_000,
            LeafValue::Evaluator => true,
        };
        if ok(c, 0.0, 1e3)
            && ok(self.progressive_widening_k, 1e-6, 1e3)
            && ok(self.progressive_widening_alpha, 0.0, 1.0)
            && ok(self.temperature_tau, 1e-3, 1e3)
            && ok(self.dirichlet_beta, 1e-3, 1e3)
            && ok(self.dirichlet_epsilon, 0.0, 1.0)
            && rollout_ok
        {
            Ok(())
        } else {
            Err(Error::InvalidSearchConfig)
        }
    }
}

/// `prior` restricted to `legal` and renormalised; uniform over `legal` if nothing usable is left
/// (all zero, negative or NaN).
pub fn mask_prior(prior: &[f32; Action::COUNT], legal: ActionMask) -> [f32; Action::COUNT] {
    let mut out = [0.0; Action::COUNT];
    let mut sum = 0.0;
    for a in legal.iter() {
        let p = prior[a.index()];
        if p.is_finite() && p > 0.0 {
            out[a.index()] = p;
            sum += p;
        }
    }
    if sum > 0.0 && sum.is_finite() {
        out.iter_mut().for_each(|p| *p /= sum);
    } else {
        let n = legal.len().max(1) as f32;
        out = [0.0; Action::COUNT];
        legal.iter().for_each(|a| out[a.index()] = 1.0 / n);
    }
    out
}

/// PUCT, Eq. (4): `Q(s,a)/Q_max + c_puct·P(s,a)·√(Σ_b N(s,b) + 1)/(N(s,a) + 1)`, with
/// `sqrt_visits = √(Σ_b N(s,b) + 1)` ([`puct_sqrt_visits`], the same for every action of a
/// node, so computed once per node) and `n = N(s,a)`.
#[inline]
pub fn puct_score(q: f32, q_max: f32, c_puct: f32, prior: f32, sqrt_visits: f32, n: f32) -> f32 {
    q / q_max + c_puct * prior * sqrt_visits / (n + 1.0)
}

/// `√(Σ_b N(s,b) + 1)` of Eq. (4), from `total = Σ_b N(s,b)`.
///
/// Where the square root is software (the Cortex-M4F: [`ROOT_IS_SOFTWARE`]), a visit count
/// below [`SQRT_VISITS`]'s length — every node's, at the paper's n = 2000 — takes its root
/// from that table: the same correctly rounded values, in one load instead of ≈ 50
/// instructions per node on the path.
#[inline]
pub fn puct_sqrt_visits(total: u32) -> f32 {
    if ROOT_IS_SOFTWARE && let Some(&root) = SQRT_VISITS.get(total as usize) {
        return root;
    }
    libm::sqrtf(total as f32 + 1.0)
}

/// `SQRT_VISITS[t] = √(t + 1)` rounded to the nearest `f32`, for the visit counts of
/// [`puct_sqrt_visits`] (8 KiB; `the_table_of_roots_is_sqrtf` compares every entry with
/// `libm::sqrtf`).
pub static SQRT_VISITS: [f32; 2048] = sqrt_table();

/// [`SQRT_VISITS`], at compile time: Newton's iteration in `f64` (no `sqrt` is `const`), then
/// rounded to `f32` — within an `f64` ulp of the root, so the rounding is the correct one unless
/// the root is that close to halfway between two `f32`s, which the test rules out entry by entry.
const fn sqrt_table() -> [f32; 2048] {
    let mut table = [0.0f32; 2048];
    let mut t = 0;
    while t < table.len() {
        let x = (t + 1) as f64;
        let mut y = x;
        let mut step = 0;
        while step < 64 {
            y = 0.5 * (y + x / y);
            step += 1;
        }
        table[t] = y as f32;
        t += 1;
    }
    table
}

/// UCT of standard MCTS, Eq. (2): `Q(s,a) + c_uct·√(ln N(s)/N(s,a))` on the raw `Q`, with
/// `ln_total = ln N(s)` (once per node), as the authors' `MCTS.jl` evaluates it (`dpw.jl`,
/// `simulate`): an untried action scores `+∞` (tried first) — except while `ln N(s) ≤ 0`, i.e.
/// on a node's first two visits, where `√(ln N(s)/0)` is not defined and their code takes the
/// action's initial `Q`, which is 0 (`init_Q`). So the first visit picks an action at random
/// (every score 0), and the second takes the same action again unless its `Q` is not positive
/// (`Q + c_uct·√(0/1) = Q` against 0); untried actions come from the third visit on. (Until
/// session 17 an untried action scored `+∞` on the second visit too, and standard MCTS kept its
/// ACC setpoint far more often than the paper's: RESULTS.md, M9.)
#[inline]
pub fn uct_score(q: f32, c_uct: f32, ln_total: f32, n: f32) -> f32 {
    if n > 0.0 {
        q + c_uct * libm::sqrtf(ln_total / n)
    } else if ln_total <= 0.0 {
        UNTRIED_Q
    } else {
        f32::INFINITY
    }
}

/// The initial `Q` of an untried action in [`uct_score`] (`MCTS.jl`'s default `init_Q`).
const UNTRIED_Q: f32 = 0.0;

/// Progressive widening (paper Sect. "Monte Carlo tree search", Algorithm 1): `(s, a)` with
/// `children = |C(s,a)|` and `visits = N(s,a)` gets a new child iff `|C(s,a)| ≤ k·N(s,a)^α`.
#[inline]
pub fn progressive_widening_allows(children: usize, visits: u16, config: &SearchConfig) -> bool {
    children as f32 <= progressive_widening_bound(visits, config)
}

/// `k·N(s,a)^α`, the right-hand side of [`progressive_widening_allows`].
#[inline]
fn progressive_widening_bound(visits: u16, config: &SearchConfig) -> f32 {
    config.progressive_widening_k * libm::powf(visits as f32, config.progressive_widening_alpha)
}

/// Child counts [`Widening`] tabulates; a larger count takes the formula.
const WIDENING_TABLE: usize = 32;

/// [`progressive_widening_allows`] for one search without a `powf` per call: for each child
/// count `c`, the fewest visits at which `c` children allow another, found by evaluating the
/// bound once for every visit count the search can reach. Where the bound is non-decreasing
/// over those counts (checked while building; otherwise the table is not used) "allowed" is
/// monotone in the visits, so the table gives the formula's answer exactly.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Widening {
    /// `first[c]`: the fewest visits `N ≤ max_visits` with `c ≤ k·N^α`, or `u16::MAX` if none.
    first: [u16; WIDENING_TABLE],
    /// The visit counts the table covers, `0..=max_visits` (below `u16::MAX`).
    max_visits: u16,
    /// Whether the bound was non-decreasing over them.
    exact: bool,
}

impl Widening {
    /// The table of `config` for visit counts up to `max_visits` (a search of n iterations
    /// never exceeds n + 1).
    pub(crate) fn new(config: &SearchConfig, max_visits: u16) -> Self {
        let max_visits = max_visits.min(u16::MAX - 1);
        let mut first = [u16::MAX; WIDENING_TABLE];
        let (mut exact, mut previous, mut next) = (true, f32::NEG_INFINITY, 0usize);
        for visits in 0..=max_visits {
            let bound = progressive_widening_bound(visits, config);
            if bound.is_nan() || bound < previous {
                exact = false;
                break;
            }
            previous = bound;
            while let Some(f) = first.get_mut(next) {
                if next as f32 > bound {
                    break;
                }
                *f = visits;
                next += 1;
            }
        }
        Self {
            first,
            max_visits,
            exact,
        }
    }

    /// Exactly [`progressive_widening_allows`]`(children, visits, config)` for the `config` the
    /// table was built from.
    #[inline]
    pub(crate) fn allows(&self, children: usize, visits: u16, config: &SearchConfig) -> bool {
        match self.first.get(children) {
            Some(&f) if self.exact && visits <= self.max_visits => visits >= f,
            _ => progressive_widening_allows(children, visits, config),
        }
    }
}

/// Discounted return of a rollout from `state` with the problem's default policy.
fn rollout<P: Problem>(problem: &P, state: &P::State, steps: u32, rng: &mut Rng) -> f32 {
    let mut s = state.clone();
    let (mut ret, mut discount) = (0.0, 1.0);
    for _ in 0..steps {
        let Some((r, terminal)) = problem.rollout_step(&mut s, rng) else {
            break;
        };
        ret += discount * r;
        discount *= problem.gamma();
        if terminal {
            break;
        }
    }
    ret
}

/// Counts of the work one search did, for the per-iteration bounds of the embedding tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WorkCounts {
    /// Calls of `G` in the tree (one per expansion), excluding rollouts.
    pub tree_steps: u32,
    /// Calls of `G` inside rollouts.
    pub rollout_steps: u32,
    /// Calls of the evaluator.
    pub evaluations: u32,
    /// Deepest path of an iteration.
    pub max_depth: u32,
    /// Vehicle slots the int8 network looked up in the controller's slot memo
    /// ([`crate::network::slot_cache`]); 0 where there was none (another evaluator, a
    /// controller without one).
    pub slots_looked_up: u32,
    /// Of those, the slots it did not find and computed.
    pub slots_computed: u32,
}

impl<St: NodeState, S: AsRef<[super::Node<St>]> + AsMut<[super::Node<St>]>> Tree<St, S> {
    /// Evaluates a new node `i` whose state is `state` (as it was reached, before the node
    /// stored it): legal actions, masked prior, `V(s)` (0 if terminal), `Q(s,·) = V`.
    #[allow(clippy::too_many_arguments)]
    fn evaluate_node<P, E>(
        &mut self,
        i: u16,
        depth: usize,
        state: &St::State,
        problem: &P,
        evaluator: &mut E,
        config: &SearchConfig,
        rng: &mut Rng,
        work: &mut WorkCounts,
    ) -> f32
    where
        P: Problem<State = St::State>,
        E: Evaluator<St::State>,
    {
        let Some(node) = self.get(i as usize) else {
            return 0.0;
        };
        if node.terminal {
            return 0.0;
        }
        let legal = problem.legal_actions(state);
        let Evaluation { prior, value } = evaluator.evaluate(state, legal);
        work.evaluations += 1;
        let value = match config.leaf_value {
            LeafValue::Evaluator => value,
            LeafValue::Rollout { steps } => {
                // The root's value is never read by UCT (an untried action scores 0 or +∞, not
                // its Q, and the decision takes the visited ones' Q), so it is not rolled out.
                let steps = if depth == 0 {
                    0
                } else {
                    steps.saturating_sub(depth as u32)
                };
                work.rollout_steps += steps;
                rollout(problem, state, steps, rng)
            }
        };
        let value = sanitize_value(value);
        if let Some(node) = self.get_mut(i as usize) {
            node.legal = legal;
            node.prior = mask_prior(&prior, legal).map(St::store_prior);
            node.q = [value; Action::COUNT];
        }
        value
    }

    /// Starts a search from `state`: the root node, evaluated, with Dirichlet noise on its prior
    /// in training mode.
    pub(crate) fn start<P, E>(
        &mut self,
        state: &St::State,
        problem: &P,
        evaluator: &mut E,
        config: &SearchConfig,
        rng: &mut Rng,
        work: &mut WorkCounts,
    ) -> Result<(), Error>
    where
        P: Problem<State = St::State>,
        E: Evaluator<St::State>,
    {
        self.clear();
        let root = self.push(state, 0.0, false).ok_or(Error::ZeroCapacity)?;
        self.evaluate_node(root, 0, state, problem, evaluator, config, rng, work);
        if config.training
            && let Some(node) = self.get_mut(0)
        {
            let mut eta = [0.0f32; Action::COUNT];
            for a in node.legal.iter() {
                eta[a.index()] = rng.gamma(config.dirichlet_beta);
            }
            let eta = mask_prior(&eta, node.legal);
            let eps = config.dirichlet_epsilon;
            for a in node.legal.iter() {
                let k = a.index();
                let p = (1.0 - eps) * St::load_prior(node.prior[k]) + eps * eta[k];
                node.prior[k] = St::store_prior(p);
            }
        }
        Ok(())
    }

    /// The action selection picks at node `i`, Eq. (4) or UCT; `None` if nothing is unpruned.
    ///
    /// PUCT breaks ties towards the lowest action index, deterministically; UCT at random among
    /// the tied actions (as `MCTS.jl` shuffles the children) — with a draw only when there is a
    /// tie, so the stream advances the same way whatever the order of the actions.
    fn select(&self, i: u16, config: &SearchConfig, q_max: f32, rng: &mut Rng) -> Option<Action> {
        let node = self.get(i as usize)?;
        let total = node.total_visits();
        // What Eqs. (2) and (4) share over a node's actions, once per node.
        let per_node = match config.selection {
            Selection::Puct { .. } => puct_sqrt_visits(total),
            Selection::Uct { .. } => libm::logf(total as f32),
        };
        let mut best: Option<(Action, f32)> = None;
        let mut tied = ActionMask::EMPTY;
        for a in node.legal.iter() {
            let k = a.index();
            let n = node.visits[k] as f32;
            let score = match config.selection {
                Selection::Puct { c_puct } => puct_score(
                    node.q[k],
                    q_max,
                    c_puct,
                    St::load_prior(node.prior[k]),
                    per_node,
                    n,
                ),
                Selection::Uct { c_uct } => uct_score(node.q[k], c_uct, per_node, n),
            };
            match best {
                Some((_, s)) if score == s => tied.insert(a),
                Some((_, s)) if score < s => {}
                _ => {
                    best = Some((a, score));
                    tied = ActionMask::EMPTY;
                    tied.insert(a);
                }
            }
        }
        if matches!(config.selection, Selection::Uct { .. }) && tied.len() > 1 {
            let k = rng.below(tied.len() as u32) as usize;
            return tied.iter().nth(k);
        }
        best.map(|(a, _)| a)
    }

    /// One iteration of Algorithm 1. Returns whether the tree grew.
    pub(crate) fn iterate<P, E>(
        &mut self,
        problem: &P,
        evaluator: &mut E,
        config: &SearchConfig,
        widening: &Widening,
        rng: &mut Rng,
        work: &mut WorkCounts,
    ) -> bool
    where
        P: Problem<State = St::State>,
        E: Evaluator<St::State>,
    {
        let gamma = problem.gamma();
        let q_max = 1.0 / (1.0 - gamma).max(1e-6);
        let mut path = [(0u16, Action::Keep); MAX_DEPTH];
        let mut len = 0usize;
        let mut current = 0u16;
        let mut grew = false;
        // Return of the last edge on the path, once known.
        let q_last: f32 = loop {
            let Some(node) = self.get(current as usize) else {
                break 0.0;
            };
            let (reward, terminal, value) = (node.reward, node.terminal, node.value());
            // Standard MCTS's horizon counts the tree depth: at the horizon a node is worth 0.
            let at_horizon =
                matches!(config.leaf_value, LeafValue::Rollout { steps } if len as u32 >= steps);
            let stop = terminal || at_horizon || len == MAX_DEPTH;
            let action = if stop {
                None
            } else {
                self.select(current, config, q_max, rng)
            };
            let Some(a) = action else {
                // A terminal node or one at the horizon (value 0), an over-deep one or one with
                // nothing unpruned.
                let v = if terminal || at_horizon { 0.0 } else { value };
                break reward + gamma * v;
            };
            let Some(node) = self.get(current as usize) else {
                break 0.0;
            };
            let n_sa = node.visits[a.index()];
            let count = self.child_count(current, a);
            let widen = widening.allows(count, n_sa, config);
            path[len] = (current, a);
            len += 1;
            if widen && !self.is_full() {
                let mut state = St::State::EMPTY;
                node.state.load_into(&mut state);
                let (r, term) = problem.step(&mut state, a, rng);
                work.tree_steps += 1;
                let Some(child) = self.push(&state, r, term) else {
                    break 0.0;
                };
                self.link(current, a, child);
                let v =
                    self.evaluate_node(child, len, &state, problem, evaluator, config, rng, work);
                grew = true;
                break r + gamma * v;
            }
            if count == 0 {
                // Full arena and no child to descend into: back up the current estimate.
                break node.q[a.index()];
            }
            let k = rng.below(count as u32) as usize;
            match self.child(current, a, k) {
                Some(c) => current = c,
                None => break node.q[a.index()],
            }
        };
        work.max_depth = work.max_depth.max(len as u32);
        // If the loop stopped at a node reached by descending, `q_last` already includes that
        // node's reward: it is the return of the edge path[len-1]. Back up from there.
        let mut q = q_last;
        for i in (0..len).rev() {
            let (s, a) = path[i];
            if let Some(node) = self.get_mut(s as usize) {
                let k = a.index();
                node.visits[k] = node.visits[k].saturating_add(1);
                node.q[k] += (q - node.q[k]) / node.visits[k] as f32;
                q = node.reward + gamma * q;
            }
        }
        grew
    }

    /// The root policy `π(a) ∝ N(s_0, a)^(1/τ)`, Eq. (5).
    pub fn root_policy(&self, tau: f32) -> [f32; Action::COUNT] {
        let mut pi = [0.0f32; Action::COUNT];
        let Some(root) = self.root() else { return pi };
        let max = root.visits.iter().copied().max().unwrap_or(0).max(1) as f32;
        let mut sum = 0.0;
        for a in root.legal.iter() {
            // Scaling by the largest count first keeps N^(1/τ) finite for any τ.
            let p = libm::powf(root.visits[a.index()] as f32 / max, 1.0 / tau);
            pi[a.index()] = p;
            sum += p;
        }
        if sum > 0.0 {
            pi.iter_mut().for_each(|p| *p /= sum);
        }
        pi
    }

    /// The unpruned root action with the highest `Q` among those visited (standard MCTS's
    /// decision, as `MCTS.jl` takes it); ties go to the lower index. `None` if none was visited.
    pub fn highest_q(&self) -> Option<Action> {
        let root = self.root()?;
        let mut best: Option<(Action, f32)> = None;
        for a in root.legal.iter().filter(|a| root.visits[a.index()] > 0) {
            let q = root.q[a.index()];
            if best.is_none_or(|(_, b)| q > b) {
                best = Some((a, q));
            }
        }
        best.map(|(a, _)| a)
    }

    /// The most visited unpruned root action; ties go to the higher `Q`, then the lower index.
    pub fn most_visited(&self) -> Option<Action> {
        let root = self.root()?;
        let mut best: Option<Action> = None;
        for a in root.legal.iter() {
            let k = a.index();
            let better = match best {
                None => true,
                Some(b) => {
                    let j = b.index();
                    root.visits[k] > root.visits[j]
                        || (root.visits[k] == root.visits[j] && root.q[k] > root.q[j])
                }
            };
            if better {
                best = Some(a);
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_of_roots_is_sqrtf() {
        for (t, &root) in SQRT_VISITS.iter().enumerate() {
            let exact = libm::sqrtf(t as f32 + 1.0);
            assert_eq!(root.to_bits(), exact.to_bits(), "sqrt({})", t + 1);
        }
    }

    /// Eq. (2) as `MCTS.jl` scores it: on a node's first visit (`ln 0 = −∞`) every untried
    /// action scores its initial Q, 0; on the second (`ln 1 = 0`) the tried action scores its Q
    /// and the untried ones 0, so a positive Q is taken again; from the third visit on an
    /// untried action comes first.
    #[test]
    fn uct_scores_untried_actions_as_mcts_jl() {
        let c = 0.1;
        assert_eq!(uct_score(7.0, c, libm::logf(0.0), 0.0), 0.0);
        assert_eq!(uct_score(7.0, c, libm::logf(1.0), 0.0), 0.0);
        assert_eq!(uct_score(7.0, c, libm::logf(1.0), 1.0), 7.0);
        assert!(uct_score(-1.0, c, libm::logf(1.0), 1.0) < uct_score(7.0, c, 0.0, 0.0));
        assert_eq!(uct_score(7.0, c, libm::logf(2.0), 0.0), f32::INFINITY);
        let tried = uct_score(7.0, c, libm::logf(4.0), 2.0);
        assert_eq!(tried, 7.0 + c * libm::sqrtf(libm::logf(4.0) / 2.0));
    }

    /// The widening table answers as the formula for every child count and visit count, inside
    /// the visits it covers and beyond them, for the paper's parameters and others.
    #[test]
    fn widening_table_equals_the_formula() {
        for (k, alpha) in [(1.0, 0.3), (2.5, 0.5), (0.3, 0.9), (7.0, 0.05), (1.0, 0.0)] {
            let config = SearchConfig {
                progressive_widening_k: k,
                progressive_widening_alpha: alpha,
                ..SearchConfig::MCTS_NN
            };
            for max_visits in [0u16, 1, 37, 2001] {
                let table = Widening::new(&config, max_visits);
                assert!(table.exact, "k {k}, α {alpha}: the bound is increasing");
                for children in 0..WIDENING_TABLE + 8 {
                    for visits in 0..=2600u16 {
                        assert_eq!(
                            table.allows(children, visits, &config),
                            progressive_widening_allows(children, visits, &config),
                            "k {k}, α {alpha}, table to {max_visits}: {children} children, {visits} visits"
                        );
                    }
                }
            }
        }
    }
}
