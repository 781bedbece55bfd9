//! The generative model `G(s, a) -> (s', r)` (paper Sect. "Generative model"): one 0.75 s step
//! of the whole road under an ego action, with the surrounding vehicles' speed noise.
//!
//! One step, in this order (the order is part of the model, so it is fixed and documented):
//! 1. **Ego action.** a2/a3 move the ACC setpoint ([`crate::action::apply_acc`]). a4/a5 move the
//!    ego half a lane (start, continue or reverse a change) and reset the ACC to `v_set = v_des`
//!    and `T_set` = the actual time gap to the leader in the lanes it then occupies, rounded to the
//!    grid ([`crate::action::time_gap_on_grid`]).
//! 2. **Surrounding lane changes.** In index order, each car between lanes moves on by half a lane;
//!    each centred car asks MOBIL ([`crate::mobil::decide`]) and, if it changes, moves half a lane
//!    at once. Moving at once means later cars (and the longitudinal step) already see it in both
//!    lanes, so two cars never merge into the same gap in one step.
//! 3. **Longitudinal accelerations** on that lateral configuration: IDM towards the leader in the
//!    occupied lanes (Eq. (8)), plus `(σ_vel/Δt)·w` for surrounding cars (Eq. (10)); then
//!    `v̇ ≥ −b_max`. Every surrounding car draws exactly one normal per step, in index order, so the
//!    noise sequence does not depend on what the ego does.
//! 4. **Noise cap.** Processing vehicles front to back, a surrounding car's acceleration is capped so
//!    that after the step its bumper gap to its leader's *new* position is at least
//!    `noise_min_gap`: the noise can never create a collision (MODEL.md §2). The ego is not capped.
//! 5. **Integration** with constant acceleration (Eqs. (12)–(13)); a vehicle whose speed would go
//!    negative stops within the step at the point where its speed reaches 0.
//! 6. **Reward** `1 − |v_ego − v_des|/v_des`, plus `c_lc` if the ego initiated or reversed a lane
//!    change; in the exit case, reaching `x ≥ x_exit` is terminal and adds `γ/(1−γ)` if the ego is
//!    centred in lane 0.
//!
//! That is [`crate::TrafficUpdate::Sequential`], both presets' order.
//! [`crate::TrafficUpdate::Simultaneous`] (`authors` only, on request: [`Params::traffic_update`])
//! is the authors' `generate_s`: the ego's
//! ACC change and time gap as in 1., but no vehicle moves until every surrounding car's lane
//! change (2.) and every acceleration (3.) have been computed from the state before the step;
//! then their conflict rule (`cancel_conflicting_changes`) may keep a car — the ego too — in
//! its lane; then every vehicle moves half a lane, and 4.–6. follow, the noise cap towards the
//! leaders after the moves.

use crate::action::{self, Action, ActionMask};
use crate::error::Error;
use crate::max_safe::max_safe_acceleration_below;
use crate::minmax::{max, min};
use crate::mobil::{self, idm_towards};
use crate::params::TrafficUpdate;
use crate::params::{Params, Preset};
use crate::rng::Rng;
use crate::scene::{AccState, Drivers, LaneQueries, N_MAX, Neighbour, Order, Ordered, Scene};

/// Which of the paper's two test cases the model runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Case {
    /// Continuous highway driving: 200 steps, never terminal.
    Continuous = 0,
    /// Highway exit: terminal when the ego reaches `x_exit`; success if it is then in lane 0.
    Exit = 1,
}

impl Case {
    /// Lower-case name, as used by the CLI.
    pub const fn name(self) -> &'static str {
        match self {
            Case::Continuous => "continuous",
            Case::Exit => "exit",
        }
    }
}

/// What one step of the generative model produced besides the new state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Reward `r = R(s, a, s')`, terminal reward included.
    pub reward: f32,
    /// The new state is terminal.
    pub terminal: bool,
    /// The ego overlaps another vehicle in the new state.
    pub ego_collision: bool,
    /// The ego initiated or reversed a lane change (and paid `c_lc`).
    pub lane_change_started: bool,
}

/// The generative model `G` for one case and parameter set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GenerativeModel {
    params: Params,
    case: Case,
}

/// Position change and new speed after `dt` at constant acceleration `a`, stopping at `v = 0`.
pub fn integrate(v: f32, a: f32, dt: f32) -> (f32, f32) {
    let v_new = v + a * dt;
    if v_new >= 0.0 {
        (v * dt + 0.5 * a * dt * dt, v_new)
    } else if a < 0.0 {
        (v * v / (-2.0 * a), 0.0)
    } else {
        (0.0, 0.0)
    }
}

pub use crate::max_safe::max_safe_acceleration;
use crate::max_safe::max_safe_discriminant;

/// The authors' acceleration of a surrounding vehicle (`behavior.jl`, `accel_dist` and
/// `gen_accel`): the IDM acceleration `idm` capped at the max safe acceleration `max_safe`, plus a
/// triangular noise with its mode at 0 on `[max(−a/2, −b_max − acc), min(a/2, max_safe − acc)]`
/// (each end at least 1e-5 from 0), drawn from one uniform `u` by the inverse CDF; then `≥ −b_max`.
pub fn triangular_noise_acceleration(idm: f32, max_safe: f32, a: f32, b_max: f32, u: f32) -> f32 {
    let acc = min(idm, max_safe);
    let lower = min(max(-0.5 * a, -b_max - acc), -1e-5);
    let upper = min(0.5 * a, max(max_safe - acc, 1e-5));
    let width = upper - lower;
    let fc = -lower / width;
    let offset = if u < fc {
        lower + libm::sqrtf(u * width * -lower)
    } else {
        upper - libm::sqrtf((1.0 - u) * width * upper)
    };
    max(acc + offset, -b_max)
}

/// The largest acceleration that moves a vehicle at speed `v` by at most `allowed` metres in `dt`.
fn acceleration_cap(v: f32, allowed: f32, dt: f32) -> f32 {
    if allowed >= 0.5 * v * dt {
        // Still moving (or just stopping) at the end of the step.
        2.0 * (allowed - v * dt) / (dt * dt)
    } else if allowed > 0.0 {
        // Stops within the step after exactly `allowed` metres: v² / (2|a|) = allowed.
        -(v * v) / (2.0 * allowed)
    } else {
        f32::MIN
    }
}

impl GenerativeModel {
    /// A model for `case` with validated `params`.
    pub fn new(params: Params, case: Case) -> Result<Self, Error> {
        params.validate()?;
        Ok(Self { params, case })
    }

    /// All zero bytes (and not a usable model): the model of a controller not yet configured,
    /// so that a `static` controller is all zeros and sits in `.bss`.
    pub(crate) const ZEROED: Self = Self {
        params: Params::ZEROED,
        case: Case::Continuous,
    };

    /// The paper's model for `case`, as its text describes it ([`Preset::PaperText`]).
    pub fn paper(case: Case) -> Self {
        Self::preset(Preset::PaperText, case)
    }

    /// The model of `preset` for `case` ([`Params::preset`]).
    pub fn preset(preset: Preset, case: Case) -> Self {
        Self {
            params: Params::preset(preset, case),
            case,
        }
    }

    /// Whether `scene` is terminal: flagged so, or, in the exit case, the ego at or past
    /// `x_exit` (an observed state cannot carry the flag, so the position decides).
    pub fn is_terminal(&self, scene: &Scene) -> bool {
        scene.terminal || (self.case == Case::Exit && scene.ego.x >= self.params.x_exit)
    }

    /// The model's parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The model's case.
    pub fn case(&self) -> Case {
        self.case
    }

    /// This model with the ego's minimum gap [`Params::acc_d0`] set to `d0` (standard MCTS's
    /// rollout ego, `search::planner`); `d0` is a gap in metres, as [`Params::validate`] accepts.
    pub(crate) fn with_acc_d0(&self, d0: f32) -> Self {
        let mut model = *self;
        model.params.acc_d0 = d0;
        model
    }

    /// Checks a state and its driver table.
    pub fn validate(&self, scene: &Scene, drivers: &Drivers) -> Result<(), Error> {
        scene.validate(&self.params)?;
        drivers.validate(scene)
    }

    /// The unpruned actions in `scene` ([`action::legal_actions`]), after validating the input.
    pub fn legal_actions(&self, scene: &Scene, drivers: &Drivers) -> Result<ActionMask, Error> {
        self.validate(scene, drivers)?;
        Ok(action::legal_actions(scene, drivers, &self.params))
    }

    /// One step `s' ~ G(s, a)`, in place. The input is validated first; on an error `scene` is
    /// unchanged. A pruned action is an error ([`Error::ActionNotAllowed`]), as is a terminal state.
    pub fn step(
        &self,
        scene: &mut Scene,
        drivers: &Drivers,
        action: Action,
        rng: &mut Rng,
    ) -> Result<Transition, Error> {
        self.validate(scene, drivers)?;
        if scene.terminal {
            return Err(Error::TerminalState);
        }
        if !action::legal_actions(scene, drivers, &self.params).contains(action) {
            return Err(Error::ActionNotAllowed(action));
        }
        Ok(self.step_unchecked(scene, drivers, action, rng))
    }

    /// [`Self::step`] without validation, for callers that only step states the model itself
    /// produced from a validated one (the search). Never panics; on invalid input the result is
    /// meaningless but finite-time.
    pub fn step_unchecked(
        &self,
        scene: &mut Scene,
        drivers: &Drivers,
        action: Action,
        rng: &mut Rng,
    ) -> Transition {
        if self.params.traffic_update == TrafficUpdate::Simultaneous {
            return self.step_simultaneous(scene, drivers, action, None, rng);
        }
        let lane_change_started = self.apply_ego_action(scene, action);
        self.step_rest(scene, drivers, lane_change_started, rng)
    }

    /// [`Self::step_unchecked`] with the ego driven by the setpoint `acc` this step, whatever the
    /// action did to its ACC (standard MCTS's rollouts, whose ego is a fixed IDM): the action's
    /// lateral move and lane-change cost apply, and `scene.acc` is `acc` afterwards.
    pub fn step_with_acc(
        &self,
        scene: &mut Scene,
        drivers: &Drivers,
        action: Action,
        acc: AccState,
        rng: &mut Rng,
    ) -> Transition {
        if self.params.traffic_update == TrafficUpdate::Simultaneous {
            return self.step_simultaneous(scene, drivers, action, Some(acc), rng);
        }
        let lane_change_started = self.apply_ego_action(scene, action);
        scene.acc = acc;
        self.step_rest(scene, drivers, lane_change_started, rng)
    }

    /// Steps 2–6, after the ego's action.
    fn step_rest(
        &self,
        scene: &mut Scene,
        drivers: &Drivers,
        lane_change_started: bool,
        rng: &mut Rng,
    ) -> Transition {
        let p = &self.params;
        // Nothing moves longitudinally before the integration at the end of the step: one order
        // of the vehicles serves every lane query of the lateral and the longitudinal phase.
        let mut order = Order::of(scene);
        self.surrounding_lane_changes(scene, drivers, &mut order);
        self.longitudinal(scene, drivers, &order, rng);

        let (reward, terminal) = self.reward(scene, lane_change_started);
        scene.terminal = terminal;
        Transition {
            reward,
            terminal,
            ego_collision: scene.ego_collides(p),
            lane_change_started,
        }
    }

    /// Step 6, the reward `R(s, a, s')` of the step that reached `scene` (paper Sect. "Reward
    /// model"), and whether `scene` is terminal: `1 − |v_ego − v_des|/v_des`, plus `c_lc` if the
    /// ego initiated or reversed a lane change; in the exit case, reaching `x_exit` is terminal and
    /// adds `r_term = γ/(1−γ)` if the ego is centred in lane 0 (else 0).
    pub fn reward(&self, scene: &Scene, lane_change_started: bool) -> (f32, bool) {
        let p = &self.params;
        let v = scene.ego.v;
        let mut reward = 1.0 - libm::fabsf(v - p.v_des) / p.v_des;
        if lane_change_started {
            reward += p.c_lane_change;
        }
        let mut terminal = false;
        if self.case == Case::Exit && scene.ego.x >= p.x_exit {
            terminal = true;
            if scene.ego.half_lane == 0 {
                reward += p.exit_reward();
            } else if p.authors() {
                // The authors' reward (`success_model.jl`): a failed exit's step earns nothing.
                reward = 0.0;
            }
        }
        (reward, terminal)
    }

    /// Step 1: the ego's action. Returns whether a lane change was initiated or reversed.
    ///
    /// After a lane action the ACC's `T_set` is the actual time gap on the grid: rounded to the
    /// nearest grid value and measured after the move (paper text), or rounded down and measured
    /// before the move ([`Preset::Authors`](crate::Preset): `no_crash_model.jl`, `generate_s`).
    fn apply_ego_action(&self, scene: &mut Scene, action: Action) -> bool {
        let p = &self.params;
        let Some(dir) = action.lane_direction() else {
            scene.acc = action::apply_acc(scene.acc, action, p);
            return false;
        };
        let started = scene.ego.lane_change != dir;
        let t_set = if p.authors() {
            let t = action::time_gap_on_grid_below(scene.ego_time_gap(p), p);
            scene.ego.shift_lateral(dir);
            t
        } else {
            scene.ego.shift_lateral(dir);
            action::time_gap_on_grid(scene.ego_time_gap(p), p)
        };
        scene.acc.v_set = p.v_des;
        scene.acc.t_set = t_set;
        started
    }

    /// Step 2: lane changes of the surrounding vehicles.
    fn surrounding_lane_changes(&self, scene: &mut Scene, drivers: &Drivers, order: &mut Order) {
        for i in 1..scene.len() {
            let car = *scene.vehicle(i);
            let dir = if car.is_between_lanes() {
                Some(car.lane_change)
            } else {
                let lanes = Ordered { scene, order };
                mobil::decide_in(&lanes, drivers, &self.params, i)
            };
            if let Some(dir) = dir {
                scene.vehicle_mut(i).shift_lateral(dir);
                order.moved_laterally(i, scene.vehicle(i));
            }
        }
    }

    /// Steps 3–5: accelerations, noise, the noise cap and integration.
    fn longitudinal(&self, scene: &mut Scene, drivers: &Drivers, order: &Order, rng: &mut Rng) {
        let p = &self.params;
        let n = scene.len();
        let lanes = Ordered { scene, order };
        let mut accel = [0.0f32; N_MAX + 1];
        let mut leader = [usize::MAX; N_MAX + 1];
        for i in 0..n {
            let l = lanes.leader(i, p);
            leader[i] = l.map_or(usize::MAX, |l| l.index);
            accel[i] = self.acceleration(scene, drivers, i, l, rng);
        }
        integrate_capped(scene, order, &accel, &leader, p);
    }

    /// Step 3 for vehicle `i` behind `leader`: IDM, then a surrounding vehicle's noise, then
    /// `v̇ ≥ −b_max`.
    // Inlined into both updates' loops: the sequential one compiles exactly as before it was
    // shared (callgrind, the search's 2000 iterations: 122 841 326 instructions either way).
    #[inline(always)]
    fn acceleration(
        &self,
        scene: &Scene,
        drivers: &Drivers,
        i: usize,
        leader: Option<Neighbour>,
        rng: &mut Rng,
    ) -> f32 {
        let p = &self.params;
        let a = idm_towards(scene, drivers, p, i, leader);
        if p.authors() {
            // Eq. (10) as the authors' code has it: capped at the max safe acceleration,
            // triangular noise for surrounding vehicles (MODEL.md §8).
            // A cap at or above the noise's upper end `a + a_max/2` (the ego's: above `a`) is
            // the same as none, which the cap's question without its square root can tell.
            let v = scene.vehicle(i).v;
            if i > 0 {
                let a_max = drivers.driver(scene, i, p).a;
                let half = 0.5 * a_max;
                let max_safe = leader.map_or(f32::INFINITY, |l| {
                    let above_noise = |m: f32| m - a >= half;
                    max_safe_acceleration_below(l.gap, v, l.v, p.b_max, p.dt, a + half, above_noise)
                });
                triangular_noise_acceleration(a, max_safe, a_max, p.b_max, rng.uniform())
            } else {
                let max_safe = leader.map_or(f32::INFINITY, |l| {
                    max_safe_acceleration_below(l.gap, v, l.v, p.b_max, p.dt, a, |m| m >= a)
                });
                max(min(a, max_safe), -p.b_max)
            }
        } else if i > 0 {
            max(a + p.sigma_vel / p.dt * rng.normal(), -p.b_max)
        } else {
            max(a, -p.b_max)
        }
    }

    /// One step in the authors' order ([`TrafficUpdate::Simultaneous`]): the ego's ACC change as
    /// in step 1; every surrounding car's lane change (MOBIL, or going on between lanes) and
    /// every acceleration from the state before the step; [`cancel_conflicting_changes`]; then
    /// every vehicle's lateral move, the ego's too; then the noise cap towards the leaders after
    /// the moves, the integration and the reward.
    // Out of line, with the scan's lane queries (`Scene`'s, the same answers as the ordered
    // ones), so that the sequential step's code stays as it was: in this arrangement the
    // dispatch costs the deployed step nothing measurable (BENCHMARKS.md, "Session 25"; an
    // earlier one cost the Cortex-M4F's G step 26 378 → 28 132 instructions).
    #[inline(never)]
    fn step_simultaneous(
        &self,
        scene: &mut Scene,
        drivers: &Drivers,
        action: Action,
        acc: Option<AccState>,
        rng: &mut Rng,
    ) -> Transition {
        let p = &self.params;
        let ego_before = scene.ego;
        let started = self.apply_ego_action(scene, action);
        // The ACC setpoint stays; the ego's move waits for the others' decisions.
        scene.ego = ego_before;
        if let Some(acc) = acc {
            scene.acc = acc;
        }
        let n = scene.len();
        let mut dirs = [0i8; N_MAX + 1];
        dirs[0] = action.lane_direction().unwrap_or(0);
        let mut accel = [0.0f32; N_MAX + 1];
        {
            let before: &Scene = scene;
            for i in 0..n {
                let car = before.vehicle(i);
                if i > 0 {
                    dirs[i] = if car.is_between_lanes() {
                        car.lane_change
                    } else {
                        mobil::decide_in(before, drivers, p, i).unwrap_or(0)
                    };
                }
                let l = before.leader(i, p);
                accel[i] = self.acceleration(before, drivers, i, l, rng);
            }
        }
        let mut order = Order::of(scene);
        cancel_conflicting_changes(scene, &order, &accel, &mut dirs, p);
        for (i, &dir) in dirs.iter().enumerate().take(n) {
            if dir != 0 {
                scene.vehicle_mut(i).shift_lateral(dir);
                order.moved_laterally(i, scene.vehicle(i));
            }
        }
        let mut leader = [usize::MAX; N_MAX + 1];
        for (i, l) in leader.iter_mut().enumerate().take(n) {
            *l = scene.leader(i, p).map_or(usize::MAX, |l| l.index);
        }
        integrate_capped(scene, &order, &accel, &leader, p);
        let (reward, terminal) = self.reward(scene, started);
        scene.terminal = terminal;
        Transition {
            reward,
            terminal,
            ego_collision: scene.ego_collides(p),
            lane_change_started: started,
        }
    }
}

/// Steps 4–5, both updates': the noise cap and the integration. Front to back, so each leader's
/// new position is known before its follower's cap; a surrounding car keeps `noise_min_gap` to
/// its `leader`'s new position.
#[inline(always)]
fn integrate_capped(
    scene: &mut Scene,
    order: &Order,
    accel: &[f32; N_MAX + 1],
    leader: &[usize; N_MAX + 1],
    p: &Params,
) {
    let n = scene.len();
    let mut new_x = [0.0f32; N_MAX + 1];
    let mut new_v = [0.0f32; N_MAX + 1];
    let mut done = [false; N_MAX + 1];
    for &i in order.rear_to_front().iter().rev() {
        let i = i as usize;
        let me = *scene.vehicle(i);
        let mut a = accel[i];
        let l = leader[i];
        if i > 0 && l < n && done[l] {
            let half = 0.5 * (scene.length(i, p) + scene.length(l, p));
            let allowed = new_x[l] - me.x - half - p.noise_min_gap;
            a = min(a, acceleration_cap(me.v, allowed, p.dt));
        }
        let (dx, v) = integrate(me.v, a, p.dt);
        new_x[i] = me.x + dx;
        new_v[i] = v;
        done[i] = true;
    }
    for i in 0..n {
        let car = scene.vehicle_mut(i);
        car.x = new_x[i];
        car.v = new_v[i];
    }
}

/// The authors' rule against two cars changing lanes into each other (`no_crash_model.jl`,
/// `generate_s`, "first prevent lane changes into each other"), on the state before the step.
///
/// Over the vehicles with a lane change this step (`dirs` non-zero; the ego and cars between
/// lanes included), front to back, each consecutive pair that both *start* a change (centred
/// now) within two lanes of each other and in conflict longitudinally keeps the rear one in its
/// lane. In conflict: the two overlap now or after the step (at constant `accel`), or the rear
/// one could not stop behind the front one braking at `b_max` (no max safe acceleration, or one
/// below `−b_max`). The rule does not ask whether the two target the same lane, as theirs does
/// not. Their predicted speeds add `Δt · (Δt · a)` (their `dvs` already holds `Δt · a`, and
/// `v + dt*dvs` multiplies once more); kept as theirs.
fn cancel_conflicting_changes(
    scene: &Scene,
    order: &Order,
    accel: &[f32; N_MAX + 1],
    dirs: &mut [i8; N_MAX + 1],
    p: &Params,
) {
    let dt = p.dt;
    let predicted = |i: usize| {
        let car = scene.vehicle(i);
        let v = car.v + dt * (dt * accel[i]);
        (car.x + dt * (car.v + v) / 2.0, v)
    };
    let mut front: Option<usize> = None;
    for &k in order.rear_to_front().iter().rev() {
        let rear = k as usize;
        if dirs[rear] == 0 {
            continue;
        }
        if let Some(f) = front {
            let (cf, cr) = (scene.vehicle(f), scene.vehicle(rear));
            let near_laterally = (cf.half_lane as i16 - cr.half_lane as i16).abs() <= 4;
            if !cf.is_between_lanes() && !cr.is_between_lanes() && near_laterally {
                let half = 0.5 * (scene.length(f, p) + scene.length(rear, p));
                let ((xf, vf), (xr, vr)) = (predicted(f), predicted(rear));
                let gap_after = xf - xr - half;
                let can_stop = max_safe_discriminant(gap_after, vr, vf, p.b_max, dt) >= 0.0
                    && max_safe_acceleration(gap_after, vr, vf, p.b_max, dt) >= -p.b_max;
                if gap_after <= 0.0 || cf.x - cr.x - half <= 0.0 || !can_stop {
                    dirs[rear] = 0;
                }
            }
        }
        front = Some(rear);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::DriverParams;
    use crate::params::Preset;
    use crate::scene::{AccState, VehicleState};

    fn model(case: Case) -> GenerativeModel {
        GenerativeModel::paper(case)
    }

    #[test]
    fn integrate_stops_at_zero() {
        let (dx, v) = integrate(2.0, -8.0, 0.75);
        assert_eq!(v, 0.0);
        assert!((dx - 0.25).abs() < 1e-6);
        let (dx, v) = integrate(20.0, 1.0, 0.75);
        assert!((dx - (15.0 + 0.28125)).abs() < 1e-5 && (v - 20.75).abs() < 1e-6);
    }

    #[test]
    fn cap_gives_the_allowed_displacement() {
        for (v, allowed) in [(20.0f32, 10.0f32), (20.0, 3.0), (5.0, 30.0), (0.0, 1.0)] {
            let a = acceleration_cap(v, allowed, 0.75);
            let (dx, _) = integrate(v, a, 0.75);
            assert!(
                (dx - allowed).abs() < 1e-3,
                "v {v} allowed {allowed}: dx {dx}"
            );
        }
        let (dx, v) = integrate(20.0, acceleration_cap(20.0, -1.0, 0.75), 0.75);
        assert_eq!((dx, v), (0.0, 0.0));
    }

    #[test]
    fn empty_road_reward_and_ego_has_no_noise() {
        let m = model(Case::Continuous);
        let mut s = Scene::new(VehicleState::in_lane(0.0, 25.0, 1), AccState::NORMAL, &[]).unwrap();
        let t = m
            .step(
                &mut s,
                &Drivers::default(),
                Action::Keep,
                &mut Rng::from_seed(1),
            )
            .unwrap();
        assert_eq!(t.reward, 1.0);
        assert_eq!(s.ego.v, 25.0);
        assert!((s.ego.x - 18.75).abs() < 1e-5);
    }

    #[test]
    fn lane_change_takes_two_steps_and_costs_once() {
        let m = model(Case::Continuous);
        let mut s = Scene::new(VehicleState::in_lane(0.0, 25.0, 1), AccState::NORMAL, &[]).unwrap();
        let d = Drivers::default();
        let mut rng = Rng::from_seed(1);
        let t = m.step(&mut s, &d, Action::Left, &mut rng).unwrap();
        assert!(t.lane_change_started && (t.reward - 0.97).abs() < 1e-6);
        assert_eq!((s.ego.half_lane, s.ego.lane_change), (3, 1));
        // No leader: T_set = T_max.
        assert_eq!(
            s.acc,
            AccState {
                v_set: 25.0,
                t_set: 2.5
            }
        );
        let t = m.step(&mut s, &d, Action::Left, &mut rng).unwrap();
        assert!(!t.lane_change_started);
        assert_eq!((s.ego.half_lane, s.ego.lane_change), (4, 0));
        // Reversal costs again.
        m.step(&mut s, &d, Action::Left, &mut rng).unwrap();
        let t = m.step(&mut s, &d, Action::Right, &mut rng).unwrap();
        assert!(t.lane_change_started);
        assert_eq!((s.ego.half_lane, s.ego.lane_change), (4, 0));
        // A keep between lanes is pruned: typed error, state unchanged.
        m.step(&mut s, &d, Action::Left, &mut rng).unwrap();
        let before = s.clone();
        assert_eq!(
            m.step(&mut s, &d, Action::Keep, &mut rng),
            Err(Error::ActionNotAllowed(Action::Keep))
        );
        assert_eq!(s, before);
    }

    #[test]
    fn exit_reward_only_in_lane_zero() {
        let m = model(Case::Exit);
        let d = Drivers::default();
        let mut rng = Rng::from_seed(1);
        for (lane, bonus) in [(0u8, 19.0f32), (1, 0.0)] {
            let mut s = Scene::new(
                VehicleState::in_lane(990.0, 25.0, lane),
                AccState::NORMAL,
                &[],
            )
            .unwrap();
            let t = m.step(&mut s, &d, Action::Keep, &mut rng).unwrap();
            assert!(t.terminal && s.terminal);
            assert!((t.reward - (1.0 + bonus)).abs() < 1e-4);
            assert_eq!(
                m.step(&mut s, &d, Action::Keep, &mut rng),
                Err(Error::TerminalState)
            );
        }
    }

    #[test]
    fn noise_cannot_push_a_car_into_its_leader() {
        let m = model(Case::Continuous);
        let ego = VehicleState::in_lane(-1000.0, 20.0, 3);
        // A stopped car, and an aggressive car 6 m behind it at 15 m/s.
        let others = [
            VehicleState::in_lane(100.0, 0.0, 0),
            VehicleState::in_lane(89.2, 15.0, 0),
        ];
        let d = Drivers::new(&[DriverParams::NORMAL, DriverParams::AGGRESSIVE]).unwrap();
        for seed in 0..200 {
            let mut s = Scene::new(ego, AccState::NORMAL, &others).unwrap();
            let mut rng = Rng::from_seed(seed);
            for _ in 0..10 {
                m.step(&mut s, &d, Action::Keep, &mut rng).unwrap();
                assert!(!s.any_collision(m.params()), "seed {seed}: {:?}", s.others);
                assert!(s.others.iter().all(|c| c.v >= 0.0 && c.x.is_finite()));
            }
        }
    }

    #[test]
    fn bad_input_is_rejected() {
        let m = model(Case::Continuous);
        let mut s = Scene::new(VehicleState::in_lane(0.0, 25.0, 1), AccState::NORMAL, &[]).unwrap();
        let mut rng = Rng::from_seed(1);
        s.ego.x = f32::INFINITY;
        assert!(
            m.step(&mut s, &Drivers::default(), Action::Keep, &mut rng)
                .is_err()
        );
        s.ego.x = 0.0;
        let d = Drivers::new(&[DriverParams::NORMAL]).unwrap();
        assert_eq!(
            m.step(&mut s, &d, Action::Keep, &mut rng),
            Err(Error::DriverCountMismatch)
        );
        assert!(
            GenerativeModel::new(
                Params {
                    dt: 0.0,
                    ..Params::default()
                },
                Case::Exit
            )
            .is_err()
        );
    }

    #[test]
    fn max_safe_acceleration_lets_the_follower_stop_behind_a_braking_leader() {
        let (b, dt) = (8.0f32, 0.75f32);
        for (gap, v, v_lead) in [
            (20.0f32, 25.0f32, 25.0f32),
            (8.0, 20.0, 15.0),
            (40.0, 30.0, 10.0),
        ] {
            let a = max_safe_acceleration(gap, v, v_lead, b, dt);
            // One step at `a`, then full braking; the leader brakes fully from now on.
            let (dx, v1) = integrate(v, a, dt);
            let follower_stop = dx + v1 * v1 / (2.0 * b);
            let leader_stop = v_lead * v_lead / (2.0 * b);
            assert!(
                follower_stop <= gap + leader_stop + 1e-2,
                "gap {gap} v {v} v_lead {v_lead}: a {a}"
            );
            // And it is the largest such: a little more would not stop in time.
            let (dx, v1) = integrate(v, a + 0.1, dt);
            assert!(dx + v1 * v1 / (2.0 * b) > gap + leader_stop);
        }
        assert_eq!(max_safe_acceleration(-50.0, 30.0, 0.0, b, dt), -b);
    }

    #[test]
    fn triangular_noise_stays_in_its_bounds_and_centres_on_the_mode() {
        let (a, b_max) = (1.4f32, 8.0f32);
        let mut rng = Rng::from_seed(3);
        let (mut sum, mut sq, n) = (0.0f64, 0.0f64, 20_000);
        for _ in 0..n {
            let x = triangular_noise_acceleration(0.3, 5.0, a, b_max, rng.uniform());
            assert!((0.3 - 0.7..=0.3 + 0.7).contains(&x), "{x}");
            sum += x as f64;
            sq += (x as f64 - 0.3).powi(2);
        }
        // Symmetric triangle on ±a/2: mean at the mode, sd (a/2)/√6.
        assert!((sum / n as f64 - 0.3).abs() < 0.01);
        let sd = (sq / n as f64).sqrt();
        assert!((sd - 0.7 / 6f64.sqrt()).abs() < 0.01, "sd {sd}");
        // Capped by the max safe acceleration, never above it (beyond the 1e-5 floor), and never
        // below −b_max.
        for k in 0..100 {
            let u = k as f32 / 100.0;
            assert!(triangular_noise_acceleration(2.0, -1.0, a, b_max, u) <= -1.0 + 1e-4);
            assert!(triangular_noise_acceleration(-7.9, -7.9, a, b_max, u) >= -b_max);
        }
    }

    #[test]
    fn authors_failed_exit_earns_nothing_and_lane_change_gap_rounds_down_before_the_move() {
        let m = GenerativeModel::preset(Preset::Authors, Case::Exit);
        let d = Drivers::default();
        let mut rng = Rng::from_seed(1);
        let mut s = Scene::new(
            VehicleState::in_lane(990.0, 25.0, 1),
            m.params().initial_acc(),
            &[],
        )
        .unwrap();
        let t = m.step(&mut s, &d, Action::Keep, &mut rng).unwrap();
        assert!(t.terminal);
        assert_eq!(t.reward, 0.0);
        // The paper text pays the speed reward of that step.
        let mut s =
            Scene::new(VehicleState::in_lane(990.0, 25.0, 1), AccState::NORMAL, &[]).unwrap();
        let t = model(Case::Exit)
            .step(&mut s, &d, Action::Keep, &mut rng)
            .unwrap();
        assert_eq!(t.reward, 1.0);

        // A leader 2.1 s ahead in the own lane: the authors' ACC rounds the gap down (1.5 s), the
        // paper text's to the nearest grid value (2.5 s).
        let others = [VehicleState::in_lane(8.4 + 52.5, 25.0, 1)];
        let drivers = Drivers::new(&[DriverParams::NORMAL]).unwrap();
        for (preset, t_set) in [(Preset::Authors, 1.5), (Preset::PaperText, 2.5)] {
            let m = GenerativeModel::preset(preset, Case::Continuous);
            let mut s = Scene::new(
                VehicleState::in_lane(0.0, 25.0, 1),
                AccState::NORMAL,
                &others,
            )
            .unwrap();
            m.step(&mut s, &drivers, Action::Left, &mut rng).unwrap();
            assert_eq!(s.acc.t_set, t_set, "{preset:?}");
        }
    }

    /// The `authors` model of `case` with the authors' traffic update.
    fn authors_simultaneous(case: Case) -> GenerativeModel {
        let params = Params {
            traffic_update: TrafficUpdate::Simultaneous,
            ..Params::preset(Preset::Authors, case)
        };
        GenerativeModel::new(params, case).unwrap()
    }

    #[test]
    fn simultaneous_update_is_authors_only_and_no_presets_own() {
        use crate::params::TrafficUpdate;
        let p = Params {
            traffic_update: TrafficUpdate::Simultaneous,
            ..Params::default()
        };
        assert_eq!(
            p.validate(),
            Err(Error::OutOfRange(crate::Quantity::ModelParameter))
        );
        assert!(GenerativeModel::new(p, Case::Continuous).is_err());
        // On `authors` it is there, on request.
        let authors = Params {
            preset: Preset::Authors,
            ..p
        };
        assert_eq!(authors.validate(), Ok(()));
        for preset in Preset::ALL {
            for case in [Case::Continuous, Case::Exit] {
                let own = Params::preset(preset, case).traffic_update;
                assert_eq!(own, TrafficUpdate::Sequential, "{preset:?} {case:?}");
            }
        }
    }

    #[test]
    fn conflict_rule_keeps_the_rear_of_two_nearby_starters_in_its_lane() {
        let p = Params::preset(Preset::Authors, Case::Continuous);
        // Car 1 (front, 20 m/s) and car 2 (rear, 30 m/s) `gap` metres apart bumper to bumper,
        // in lanes `front_lane` and `rear_lane`, both with a change this step; the ego far away.
        let run = |gap: f32, front: VehicleState, rear_lane: u8| {
            let rear = VehicleState::in_lane(front.x - 4.8 - gap, 30.0, rear_lane);
            let ego = VehicleState::in_lane(-500.0, 25.0, 3);
            let scene = Scene::new(ego, AccState::NORMAL, &[front, rear]).unwrap();
            let order = Order::of(&scene);
            let mut dirs = [0i8; N_MAX + 1];
            dirs[1] = if front.is_between_lanes() {
                front.lane_change
            } else {
                1
            };
            dirs[2] = -1;
            cancel_conflicting_changes(&scene, &order, &[0.0; N_MAX + 1], &mut dirs, &p);
            (dirs[1], dirs[2])
        };
        let centred = VehicleState::in_lane(100.0, 20.0, 1);
        // Close, and the rear one could not stop behind the front one braking at b_max.
        assert_eq!(run(10.0, centred, 2), (1, 0));
        // Two lanes apart still counts (the rule does not ask for the same target lane).
        assert_eq!(run(10.0, centred, 3), (1, 0));
        // Far enough to stop, three lanes apart, or the front one already between lanes: both go.
        assert_eq!(run(100.0, centred, 2), (1, -1));
        let three_apart = VehicleState::in_lane(100.0, 20.0, 0);
        assert_eq!(run(10.0, three_apart, 3), (1, -1));
        let between = VehicleState {
            half_lane: 3,
            lane_change: 1,
            ..centred
        };
        assert_eq!(run(10.0, between, 2), (1, -1));
        // Overlapping now: cancelled even at equal speeds.
        let scene = Scene::new(
            VehicleState::in_lane(0.0, 25.0, 1),
            AccState::NORMAL,
            &[VehicleState::in_lane(5.0, 25.0, 2)],
        )
        .unwrap();
        let mut dirs = [0i8; N_MAX + 1];
        (dirs[0], dirs[1]) = (1, -1);
        let order = Order::of(&scene);
        cancel_conflicting_changes(&scene, &order, &[0.0; N_MAX + 1], &mut dirs, &p);
        // The car is in front (x = 5 > 0): the ego, behind, stays.
        assert_eq!((dirs[0], dirs[1]), (0, -1));
    }

    #[test]
    fn simultaneous_update_of_the_ego_alone_is_the_sequential_step() {
        let d = Drivers::default();
        let (seq, sim) = (
            GenerativeModel::preset(Preset::Authors, Case::Continuous),
            authors_simultaneous(Case::Continuous),
        );
        let start = Scene::new(
            VehicleState::in_lane(0.0, 22.0, 1),
            seq.params().initial_acc(),
            &[],
        )
        .unwrap();
        let (mut a, mut b) = (start.clone(), start);
        let (mut ra, mut rb) = (Rng::from_seed(3), Rng::from_seed(3));
        let actions = [Action::AccUp, Action::Left, Action::Left, Action::Keep];
        for action in actions.into_iter().chain([Action::AccDown, Action::Right]) {
            let ta = seq.step(&mut a, &d, action, &mut ra).unwrap();
            let tb = sim.step(&mut b, &d, action, &mut rb).unwrap();
            assert_eq!((ta, &a), (tb, &b), "{action:?}");
        }
        assert_eq!(b.ego.half_lane, 3);
    }

    #[test]
    fn simultaneous_accelerations_come_from_the_lanes_before_the_moves() {
        // The ego starts a change right, into lane 0, 10 m ahead of a car there at its speed.
        let car = VehicleState::in_lane(-6.0 - 2.4 - 10.0, 25.0, 0);
        let d = Drivers::new(&[DriverParams::NORMAL]).unwrap();
        let speed_after = |m: GenerativeModel| {
            let mut s = Scene::new(
                VehicleState::in_lane(0.0, 25.0, 1),
                m.params().initial_acc(),
                &[car],
            )
            .unwrap();
            let t = m.step_unchecked(&mut s, &d, Action::Right, &mut Rng::from_seed(5));
            assert_eq!((s.ego.half_lane, t.lane_change_started), (1, true));
            s.others[0].v
        };
        // In this project's order the car already follows the ego this step and brakes hard; in
        // the authors' it still had no leader before the step (the noise is at most a/2 wide).
        let sequential = speed_after(GenerativeModel::preset(Preset::Authors, Case::Continuous));
        let simultaneous = speed_after(authors_simultaneous(Case::Continuous));
        assert!(sequential < 22.0, "{sequential}");
        assert!(simultaneous > 24.0, "{simultaneous}");
    }
}
