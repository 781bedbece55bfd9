//! MOBIL, paper Eq. (11): the lane-change model of the surrounding vehicles, shared with the ego's
//! rule-based baselines.
//!
//! A change of vehicle `e` from its lane to a target lane is *safe* when the new follower `n` would
//! not have to brake harder than `b_safe` (of the changing driver): `ã_n > −b_safe`; it is *wanted*
//! when `ã_e − a_e + p·((ã_n − a_n) + (ã_o − a_o)) > a_th`. All accelerations are noise-free IDM
//! ([`crate::idm`]) without the `b_max` limit, so an overlap in the target lane (a huge braking
//! demand) always fails. If both sides qualify, the larger incentive wins; on an exact tie, right.
//!
//! Choices where the paper is silent: only a vehicle centred in a lane evaluates a change (one already
//! between lanes finishes it); the new follower's current acceleration `a_n` is taken towards its
//! leader in the target lane.

use crate::idm::{self, Leader};
use crate::params::{DriverParams, Params};
use crate::scene::{Drivers, LaneQueries, MAX_HALF_LANE, Neighbour, Scene};

/// The two numbers MOBIL computes for one candidate change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneChangeEvaluation {
    /// The safety criterion `ã_n > −b_safe` holds (true with no new follower).
    pub safe: bool,
    /// The incentive `ã_e − a_e + p·((ã_n − a_n) + (ã_o − a_o))` (m/s²).
    pub incentive: f32,
    /// The changing driver's threshold `a_th` (m/s²).
    pub threshold: f32,
}

impl LaneChangeEvaluation {
    /// Whether MOBIL makes this change: safe and the incentive exceeds the threshold.
    pub fn wanted(&self) -> bool {
        self.safe && self.incentive > self.threshold
    }
}

/// IDM acceleration of vehicle `i` towards `leader` (noise-free, unclamped).
pub fn idm_towards(
    scene: &Scene,
    drivers: &Drivers,
    params: &Params,
    i: usize,
    leader: Option<Neighbour>,
) -> f32 {
    let (v, leader) = (scene.vehicle(i).v, as_idm_leader(leader));
    // A surrounding driver by reference: no copy per call.
    match drivers.surrounding(i) {
        Some(d) => d.acceleration(v, leader),
        None => drivers.ego_idm(scene, params).acceleration(v, leader),
    }
}

/// Vehicle `r` as the leader of the follower `f` found by a lane query from `r`.
fn as_leader_of(scene: &Scene, r: usize, f: Neighbour) -> Neighbour {
    Neighbour {
        index: r,
        gap: f.gap,
        v: scene.vehicle(r).v,
    }
}

/// What MOBIL needs to know about the surroundings of vehicle `r` for a change in one direction,
/// apart from `r`'s own driver: `r`'s leaders now and in the target lane, the new follower's
/// acceleration `ã_n` behind `r`, and the followers' summed gain `(ã_n − a_n) + (ã_o − a_o)`.
///
/// Split from [`Surroundings::evaluate`] so that the particle filter, which asks MOBIL the same
/// question for hundreds of candidate drivers of one vehicle in one scene, finds the neighbours
/// and the followers' accelerations once per track instead of once per particle. Evaluating is
/// the same arithmetic in the same order as evaluating in one go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surroundings {
    /// Speed of `r`.
    v: f32,
    /// `r`'s leader in its own lane.
    leader_own: Option<Leader>,
    /// `r`'s leader in the target lane.
    leader_target: Option<Leader>,
    /// `ã_n`, the new follower's acceleration behind `r` (none: no new follower).
    new_follower_accel: Option<f32>,
    /// `(ã_n − a_n) + (ã_o − a_o)`, each term present only if that follower exists (0 for an
    /// [`impolite`] driver, whose politeness weighs it by 0).
    follower_gain: f32,
    /// The authors' model ([`crate::Preset::Authors`]) for a surrounding vehicle: politeness 0.
    impolite: bool,
    /// The authors' gap check: the target lane has room now and after one step (true otherwise).
    room: bool,
    /// The authors' tie rule: an exact tie goes left (else right).
    ties_left: bool,
}

/// MOBIL's safety criterion for a change by `driver`: the new follower (if any) would not brake
/// harder than the changing driver's `b_safe` (`ã_n > −b_safe`, `new_follower_accel = ã_n`),
/// and on the `authors` preset the target lane has `room`.
fn safe(room: bool, new_follower_accel: Option<f32>, driver: &DriverParams) -> bool {
    room && new_follower_accel.is_none_or(|a| a > -driver.b_safe)
}

/// Clearance beyond one car length that the authors' MOBIL wants to the new leader and follower,
/// now and after one step at constant speeds (`MOBIL.jl`, `is_lanechange_dangerous`: 0.5 m).
pub const AUTHORS_LANE_CHANGE_CLEARANCE: f32 = 0.5;

/// The authors' gap check for a change of a vehicle at speed `v` (`MOBIL.jl`,
/// `is_lanechange_dangerous`): both bumper gaps in the target lane at least `l_car + 0.5 m`, now
/// and after one step of the current speeds.
fn authors_room(
    v: f32,
    leader: Option<Neighbour>,
    follower: Option<Neighbour>,
    p: &Params,
) -> bool {
    let min = p.car_length + AUTHORS_LANE_CHANGE_CLEARANCE;
    let ok = |gap: f32, closing: f32| gap >= min && gap - closing * p.dt >= min;
    leader.is_none_or(|l| ok(l.gap, v - l.v)) && follower.is_none_or(|f| ok(f.gap, f.v - v))
}

/// Whether vehicle `r` is a driver of politeness 0 whatever its parameters: a surrounding car
/// on the `authors` preset (`simulation_setup.jl` sets every car's politeness to 0). Its
/// followers' gain `(ã_n − a_n) + (ã_o − a_o)` is then not computed ([`Surroundings`] holds 0):
/// per car with a safe side, the old follower's two lane queries and two IDM calls fewer, and
/// one of each for every safe side's new follower. The same decisions bit for bit: IDM's
/// accelerations are finite (its gap is floored), so the gain weighed by 0 was ±0, and an
/// incentive `x + ±0` compares as `x`.
fn impolite(params: &Params, r: usize) -> bool {
    params.authors() && r > 0
}

fn as_idm_leader(n: Option<Neighbour>) -> Option<Leader> {
    n.map(|l| Leader { gap: l.gap, v: l.v })
}

/// What both directions of a change of vehicle `r` share: its leader in its own lane, and the
/// old follower's gain `ã_o − a_o` (none without an old follower).
#[derive(Clone, Copy)]
struct OwnLane {
    leader: Option<Leader>,
    follower_gain: Option<f32>,
}

/// [`OwnLane`] of vehicle `r`, centred in `lane`. For an [`impolite`] driver the old
/// follower's gain is left out (`None`): politeness 0 weighs it by 0.
fn own_lane<Q: LaneQueries + ?Sized>(
    lanes: &Q,
    drivers: &Drivers,
    params: &Params,
    r: usize,
    lane: u8,
) -> OwnLane {
    let scene = lanes.scene();
    let old_follower = if impolite(params, r) {
        None
    } else {
        lanes.follower_in_lane(r, lane, None, params)
    };
    let follower_gain = old_follower.map(|o| {
        let a_o = idm_towards(
            scene,
            drivers,
            params,
            o.index,
            Some(as_leader_of(scene, r, o)),
        );
        let a_o_new = idm_towards(
            scene,
            drivers,
            params,
            o.index,
            lanes.leader_in_lane(o.index, lane, Some(r), params),
        );
        a_o_new - a_o
    });
    OwnLane {
        leader: as_idm_leader(lanes.leader_in_lane(r, lane, None, params)),
        follower_gain,
    }
}

/// The surroundings of vehicle `r` for a change in direction `dir` (`+1` left, `-1` right).
/// `None` when `r` is between lanes or the target is off the road.
pub fn surroundings<Q: LaneQueries + ?Sized>(
    lanes: &Q,
    drivers: &Drivers,
    params: &Params,
    r: usize,
    dir: i8,
) -> Option<Surroundings> {
    let me = lanes.scene().vehicle(r);
    if me.is_between_lanes() || target_lane(me.half_lane, dir).is_none() {
        return None;
    }
    let own = own_lane(lanes, drivers, params, r, me.half_lane / 2);
    side(lanes, drivers, params, r, dir, &own)
}

/// The lane a change in direction `dir` from the centre of `half_lane` goes to, if on the road.
fn target_lane(half_lane: u8, dir: i8) -> Option<u8> {
    let target_half = half_lane as i16 + 2 * dir as i16;
    (0..=MAX_HALF_LANE as i16)
        .contains(&target_half)
        .then_some((target_half / 2) as u8)
}

/// [`surroundings`] for one direction, the own-lane part given.
fn side<Q: LaneQueries + ?Sized>(
    lanes: &Q,
    drivers: &Drivers,
    params: &Params,
    r: usize,
    dir: i8,
    own: &OwnLane,
) -> Option<Surroundings> {
    candidate(lanes, drivers, params, r, dir)
        .map(|c| c.surroundings(lanes, drivers, params, r, own))
}

/// What MOBIL's safety criterion needs of a change of vehicle `r` to one side: the target
/// lane's leader and follower, the authors' room check and the new follower's acceleration
/// `ã_n` behind `r` — the part of [`side`] that comes before the followers' gain.
#[derive(Clone, Copy)]
struct Candidate {
    target: u8,
    leader: Option<Neighbour>,
    follower: Option<Neighbour>,
    room: bool,
    new_follower_accel: Option<f32>,
}

/// `ã_n`: the IDM acceleration of the new follower `follower` (found by a lane query from `r`)
/// behind `r` — MOBIL's safety criterion asks it of every candidate side.
#[inline(always)]
fn new_follower_accel(
    scene: &Scene,
    drivers: &Drivers,
    params: &Params,
    r: usize,
    follower: Option<Neighbour>,
) -> Option<f32> {
    follower.map(|n| {
        idm_towards(
            scene,
            drivers,
            params,
            n.index,
            Some(as_leader_of(scene, r, n)),
        )
    })
}

/// The [`Candidate`] change of vehicle `r` in direction `dir`; `None` off the road.
fn candidate<Q: LaneQueries + ?Sized>(
    lanes: &Q,
    drivers: &Drivers,
    params: &Params,
    r: usize,
    dir: i8,
) -> Option<Candidate> {
    let scene = lanes.scene();
    let me = scene.vehicle(r);
    let target = target_lane(me.half_lane, dir)?;
    let leader = lanes.leader_in_lane(r, target, None, params);
    let follower = lanes.follower_in_lane(r, target, None, params);
    let room = !params.authors() || authors_room(me.v, leader, follower, params);
    let new_follower_accel = new_follower_accel(scene, drivers, params, r, follower);
    Some(Candidate {
        target,
        leader,
        follower,
        room,
        new_follower_accel,
    })
}

impl Candidate {
    /// The safety criterion of [`Surroundings::evaluate`] for `driver`.
    fn safe_for(&self, driver: &DriverParams) -> bool {
        safe(self.room, self.new_follower_accel, driver)
    }

    /// The whole [`Surroundings`]: adds the followers' gain (the new follower's `a_n` towards
    /// its present leader, and the old follower's gain of `own`). Inlined: LLVM's own choice
    /// flips with unrelated changes elsewhere (an out-of-line copy cost x86-64's 2000
    /// callgrind iterations 2 M instructions).
    #[inline(always)]
    fn surroundings<Q: LaneQueries + ?Sized>(
        &self,
        lanes: &Q,
        drivers: &Drivers,
        params: &Params,
        r: usize,
        own: &OwnLane,
    ) -> Surroundings {
        let scene = lanes.scene();
        let mut follower_gain = 0.0;
        let impolite = impolite(params, r);
        // An impolite driver's followers' gain is left out, as in `own_lane`.
        let new_follower = if impolite { None } else { self.follower };
        if let (Some(n), Some(a_n_new)) = (new_follower, self.new_follower_accel) {
            let a_n = idm_towards(
                scene,
                drivers,
                params,
                n.index,
                lanes.leader_in_lane(n.index, self.target, Some(r), params),
            );
            follower_gain += a_n_new - a_n;
        }
        if let Some(g) = own.follower_gain {
            follower_gain += g;
        }
        Surroundings {
            v: scene.vehicle(r).v,
            leader_own: own.leader,
            leader_target: as_idm_leader(self.leader),
            new_follower_accel: self.new_follower_accel,
            follower_gain,
            impolite,
            room: self.room,
            ties_left: params.authors(),
        }
    }
}

/// Both sides' surroundings of vehicle `r`, right (`-1`) first, with the own-lane part found
/// once: the same values as [`surroundings`] per side.
pub fn both_sides_in<Q: LaneQueries + ?Sized>(
    lanes: &Q,
    drivers: &Drivers,
    params: &Params,
    r: usize,
) -> [Option<Surroundings>; 2] {
    let me = lanes.scene().vehicle(r);
    if me.is_between_lanes() {
        return [None, None];
    }
    let own = own_lane(lanes, drivers, params, r, me.half_lane / 2);
    [-1i8, 1].map(|dir| side(lanes, drivers, params, r, dir, &own))
}

impl Surroundings {
    /// MOBIL's verdict for the change if `r` were driven by `driver`.
    // Hinted on the host only. x86-64 builds in four codegen units, and whether the model's step
    // got this inlined moved with unrelated code (callgrind ±1 M of the search's 110 M); on the
    // Cortex-M4F (one unit) the hint had the particle filter inline it too, and its update cost
    // 0.5 M more.
    #[cfg_attr(not(target_arch = "arm"), inline)]
    pub fn evaluate(&self, driver: &idm::Driver) -> LaneChangeEvaluation {
        let a_e = driver.acceleration(self.v, self.leader_own);
        let a_e_new = driver.acceleration(self.v, self.leader_target);
        let driver = driver.params();
        // The authors' surrounding drivers all have politeness 0 (`simulation_setup.jl`).
        let politeness = if self.impolite {
            0.0
        } else {
            driver.politeness
        };
        LaneChangeEvaluation {
            safe: safe(self.room, self.new_follower_accel, driver),
            incentive: a_e_new - a_e + politeness * self.follower_gain,
            threshold: driver.a_threshold,
        }
    }
}

/// Evaluates a change of vehicle `r` from its lane to the adjacent lane in direction `dir`
/// (`+1` left, `-1` right). `None` when `r` is between lanes or the target is off the road.
pub fn evaluate(
    scene: &Scene,
    drivers: &Drivers,
    params: &Params,
    r: usize,
    dir: i8,
) -> Option<LaneChangeEvaluation> {
    surroundings(scene, drivers, params, r, dir).map(|s| s.evaluate(&drivers.idm(scene, r, params)))
}

/// Both sides' surroundings of vehicle `r`, right (`-1`) first, as [`decide_with`] takes them.
pub fn both_sides(
    scene: &Scene,
    drivers: &Drivers,
    params: &Params,
    r: usize,
) -> [Option<Surroundings>; 2] {
    both_sides_in(scene, drivers, params, r)
}

/// MOBIL's decision for vehicle `r`: `Some(dir)` to start a change, `None` to stay.
pub fn decide(scene: &Scene, drivers: &Drivers, params: &Params, r: usize) -> Option<i8> {
    decide_in(scene, drivers, params, r)
}

/// [`decide`] with the lane queries of `lanes` (the generative model passes a scene with its
/// per-step [`crate::scene::Order`]).
///
/// The same decision as [`decide_with`] of [`both_sides_in`], with less work: a side that fails
/// the safety criterion is never chosen, so its followers' gain — two or three IDM calls and a
/// lane query — is not computed, nor the own-lane part when neither side is safe. Every value
/// that is computed is the same expression as there, so the decision is the same bit for bit.
// Always inlined on the host: the model's step calls it once per car, and whether LLVM inlined
// it on its own moved with unrelated code (x86-64, four codegen units: a change to the pruning
// made it a call, callgrind +1.5 M of the search's 110.1 M). Not on the Cortex-M4F, where
// forcing it cost the `paper-text` G step 315 instructions.
#[cfg_attr(not(target_arch = "arm"), inline(always))]
pub fn decide_in<Q: LaneQueries + ?Sized>(
    lanes: &Q,
    drivers: &Drivers,
    params: &Params,
    r: usize,
) -> Option<i8> {
    let me = lanes.scene().vehicle(r);
    if me.is_between_lanes() {
        return None;
    }
    let ego;
    let driver = match drivers.surrounding(r) {
        Some(d) => d,
        None => {
            ego = drivers.ego_idm(lanes.scene(), params);
            &ego
        }
    };
    if impolite(params, r) {
        return decide_impolite(lanes, drivers, params, r, driver);
    }
    let safe =
        |dir| candidate(lanes, drivers, params, r, dir).filter(|c| c.safe_for(driver.params()));
    let (right, left) = (safe(-1), safe(1));
    if right.is_none() && left.is_none() {
        return None;
    }
    let own = own_lane(lanes, drivers, params, r, me.half_lane / 2);
    let whole = |c: Option<Candidate>| c.map(|c| c.surroundings(lanes, drivers, params, r, &own));
    decide_with(&[whole(right), whole(left)], driver)
}

/// [`decide_in`] for an [`impolite`] driver, whose incentive is its own gain alone, `ã_e − a_e`
/// (the followers' gain is weighed by 0): the same decision bit for bit, in a cheaper order.
///
/// - **No side at all when even a free road would not pay.** The IDM's interaction term is
///   `≥ 0`, so no leader in any lane gives more than the free-road acceleration
///   `a·(1 − (v/v_set)^4)` — in `f32` too: subtracting a non-negative term and multiplying by
///   `a > 0` are monotone under rounding, and so is `− a_e`. If that bound minus `a_e` does not
///   exceed `a_th`, no incentive can, and the target lanes are not looked at.
/// - **The incentive before the safety criterion.** A side is chosen only if wanted, which
///   needs both; the incentive takes one lane query and one IDM call, the safety criterion
///   another lane query, the room check and the new follower's IDM — asked only for a side
///   whose incentive clears `a_th`.
///
/// Every value computed is the expression [`Surroundings::evaluate`] computes
/// (`x + 0·0 = x` for the incentive `x > a_th ≥ 0`), so the decision is that of
/// [`decide_with`] (`lazy_decision_equals_the_whole_evaluation` checks it on random scenes).
fn decide_impolite<Q: LaneQueries + ?Sized>(
    lanes: &Q,
    drivers: &Drivers,
    params: &Params,
    r: usize,
    driver: &idm::Driver,
) -> Option<i8> {
    let scene = lanes.scene();
    let me = scene.vehicle(r);
    let threshold = driver.params().a_threshold;
    let own_leader = lanes.leader_in_lane(r, me.half_lane / 2, None, params);
    let a_e = driver.acceleration(me.v, as_idm_leader(own_leader));
    // `x > a_th`, as `wanted` compares (a NaN is not wanted either way).
    let clears = |incentive: f32| incentive > threshold;
    if !clears(driver.acceleration(me.v, None) - a_e) {
        return None;
    }
    let mut best = None;
    for dir in [-1i8, 1] {
        let Some(target) = target_lane(me.half_lane, dir) else {
            continue;
        };
        let leader = lanes.leader_in_lane(r, target, None, params);
        let incentive = driver.acceleration(me.v, as_idm_leader(leader)) - a_e;
        if !clears(incentive) {
            continue;
        }
        let follower = lanes.follower_in_lane(r, target, None, params);
        let new_follower_accel = new_follower_accel(scene, drivers, params, r, follower);
        let room = authors_room(me.v, leader, follower, params);
        if safe(room, new_follower_accel, driver.params()) {
            best = preferred(best, dir, incentive, params.authors());
        }
    }
    best.map(|(d, _)| d)
}

/// The better of the wanted side so far, `best`, and a wanted side `dir` with `incentive`: the
/// larger incentive; an exact tie keeps `best` (right, tried first) or, with `ties_left`, goes
/// to `dir` (left, tried second).
fn preferred(
    best: Option<(i8, f32)>,
    dir: i8,
    incentive: f32,
    ties_left: bool,
) -> Option<(i8, f32)> {
    match best {
        Some((_, g)) if !(incentive > g || (ties_left && incentive == g)) => best,
        _ => Some((dir, incentive)),
    }
}

/// MOBIL's decision from precomputed surroundings ([`both_sides`]) for `driver`: the wanted
/// side with the larger incentive; on an exact tie, right (paper text) or left (the authors'
/// `MOBIL.jl`, `left_crit >= right_crit`).
pub fn decide_with(sides: &[Option<Surroundings>; 2], driver: &idm::Driver) -> Option<i8> {
    let mut best: Option<(i8, f32)> = None;
    for (dir, side) in [-1i8, 1].into_iter().zip(sides) {
        if let Some(s) = side {
            let e = s.evaluate(driver);
            if e.wanted() {
                best = preferred(best, dir, e.incentive, s.ties_left);
            }
        }
    }
    best.map(|(d, _)| d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{AccState, VehicleState};

    /// A surrounding car (index 1) in lane 1 at x = 0, 20 m/s, normal driver.
    fn setup(others: &[(VehicleState, DriverParams)]) -> (Scene, Drivers) {
        let ego = VehicleState::in_lane(-500.0, 20.0, 3);
        let vs: heapless::Vec<VehicleState, 20> = others.iter().map(|o| o.0).collect();
        let ds: heapless::Vec<DriverParams, 20> = others.iter().map(|o| o.1).collect();
        (
            Scene::new(ego, AccState::NORMAL, &vs).unwrap(),
            Drivers::new(&ds).unwrap(),
        )
    }

    const N: DriverParams = DriverParams::NORMAL;

    #[test]
    fn slow_leader_with_free_left_lane_changes_left() {
        let p = Params::default();
        let me = VehicleState::in_lane(0.0, 20.0, 1);
        let slow = VehicleState::in_lane(30.0, 15.0, 1);
        let (s, d) = setup(&[(me, N), (slow, N)]);
        // a_e: d = 25.2, Δv = 5: d* = 2 + 30 + 100/(2·1.6733201) = 61.880715
        //   1.4·(1 − 0.4096 − (61.880715/25.2)^2) = 1.4·(0.5904 − 6.029868) = −7.615255
        // ã_e (empty left lane): 0.82656. Right lane 0 is empty too: same ã_e, equal gains.
        // No followers anywhere: incentive = 0.82656 + 7.615255 = 8.441815 > 0.1.
        let left = evaluate(&s, &d, &p, 1, 1).unwrap();
        assert!(left.safe);
        assert!(
            (left.incentive - 8.441_815).abs() < 1e-3,
            "{}",
            left.incentive
        );
        let right = evaluate(&s, &d, &p, 1, -1).unwrap();
        assert_eq!(left, right);
        // Equal incentives: the tie goes right.
        assert_eq!(decide(&s, &d, &p, 1), Some(-1));
    }

    #[test]
    fn unsafe_follower_blocks_the_change() {
        let p = Params::default();
        let me = VehicleState::in_lane(0.0, 20.0, 1);
        let slow = VehicleState::in_lane(30.0, 15.0, 1);
        // A fast car in lane 2, 10 m behind (gap 5.2 m) at 30 m/s.
        let fast = VehicleState::in_lane(-10.0, 30.0, 2);
        let (s, d) = setup(&[(me, N), (slow, N), (fast, N)]);
        let e = evaluate(&s, &d, &p, 1, 1).unwrap();
        // ã_n: v = 30, Δv = 10, d = 5.2: d* = 2 + 45 + 300/3.3466402 = 136.642145; the braking
        // term 1.4·(136.642145/5.2)^2 ≈ 966.7 far exceeds b_safe = 2.
        assert!(!e.safe);
        assert!(!e.wanted());
        // Lane 0 is free, so it goes right instead.
        assert_eq!(decide(&s, &d, &p, 1), Some(-1));
    }

    #[test]
    fn no_incentive_without_a_slow_leader() {
        let p = Params::default();
        let me = VehicleState::in_lane(0.0, 20.0, 1);
        let (s, d) = setup(&[(me, N)]);
        let e = evaluate(&s, &d, &p, 1, 1).unwrap();
        assert_eq!(e.incentive, 0.0);
        assert_eq!(decide(&s, &d, &p, 1), None);
    }

    #[test]
    fn politeness_counts_old_follower() {
        let p = Params::default();
        // me at 0 (20 m/s) with a leader 100 m ahead at 20; old follower 30 m behind at 25 m/s.
        // Moving left frees the follower; a timid driver (p = 0.1) weighs that.
        let me = VehicleState::in_lane(0.0, 20.0, 1);
        let lead = VehicleState::in_lane(100.0, 20.0, 1);
        let follower = VehicleState::in_lane(-30.0, 25.0, 1);
        let mut polite = N;
        polite.politeness = 0.5;
        let (s, d) = setup(&[(me, polite), (lead, N), (follower, N)]);
        let e = evaluate(&s, &d, &p, 1, 1).unwrap();
        // ã_e − a_e: a_e toward lead (d = 95.2, Δv = 0): d* = 32, 1.4·(0.5904 − 0.112992) =
        //   0.668371; ã_e = 0.82656, difference 0.158189.
        // a_o toward me (d = 25.2, v = 25, Δv = 5): d* = 2 + 37.5 + 125/3.3466402 = 76.851,
        //   1.4·(1 − 1 − (76.851/25.2)^2) = −13.0206; ã_o toward lead (d = 125.2):
        //   d* = 2 + 37.5 + 125/3.3466402 = 76.851; 1.4·(0 − 0.376784) = −0.527498.
        // incentive = 0.158189 + 0.5·(−0.527498 + 13.0206) = 6.4047
        assert!((e.incentive - 6.4047).abs() < 2e-3, "{}", e.incentive);
    }

    #[test]
    fn a_car_between_lanes_counts_in_the_target_lane() {
        let p = Params::default();
        // me in lane 1 behind a slow car; lane 2 is empty except for a car moving from lane 2 to
        // lane 3 (half lane 5), 40 m ahead at 20 m/s: it is me's new leader in lane 2.
        let me = VehicleState::in_lane(0.0, 20.0, 1);
        let slow = VehicleState::in_lane(30.0, 15.0, 1);
        let mover = VehicleState {
            x: 40.0,
            v: 20.0,
            half_lane: 5,
            lane_change: 1,
        };
        let (s, d) = setup(&[(me, N), (slow, N), (mover, N)]);
        let left = evaluate(&s, &d, &p, 1, 1).unwrap();
        // ã_e towards the mover: d = 35.2, Δv = 0, d* = 32: 1.4·(0.5904 − 0.826446) = −0.330464
        // a_e = −7.615255 (slow leader, as above): incentive = 7.284791.
        assert!(
            (left.incentive - 7.284_791).abs() < 1e-3,
            "{}",
            left.incentive
        );
        // IDM of me towards the mover directly, by hand.
        let a = idm_towards(&s, &d, &p, 1, s.leader_in_lane(1, 2, None, &p));
        assert!((a - -0.330_464).abs() < 1e-4, "{a}");
    }

    #[test]
    fn between_lanes_does_not_evaluate() {
        let p = Params::default();
        let me = VehicleState {
            x: 0.0,
            v: 20.0,
            half_lane: 3,
            lane_change: 1,
        };
        let (s, d) = setup(&[(me, N)]);
        assert!(evaluate(&s, &d, &p, 1, 1).is_none());
        assert_eq!(decide(&s, &d, &p, 1), None);
        // Off the road.
        let me = VehicleState::in_lane(0.0, 20.0, 0);
        let (s, d) = setup(&[(me, N)]);
        assert!(evaluate(&s, &d, &p, 1, -1).is_none());
    }

    #[test]
    fn authors_ties_go_left_and_politeness_is_zero() {
        let p = Params::preset(crate::Preset::Authors, crate::Case::Continuous);
        let me = VehicleState::in_lane(0.0, 20.0, 1);
        let slow = VehicleState::in_lane(30.0, 15.0, 1);
        let (s, d) = setup(&[(me, N), (slow, N)]);
        // The same symmetric situation as above: the tie now goes left.
        assert_eq!(decide(&s, &d, &p, 1), Some(1));
        // A follower in the own lane that would gain from the change: politeness 0 ignores it.
        let polite = DriverParams {
            politeness: 1.0,
            ..N
        };
        let behind = VehicleState::in_lane(-12.0, 25.0, 1);
        let (s, d) = setup(&[(me, polite), (slow, N), (behind, N)]);
        let authors = evaluate(&s, &d, &p, 1, 1).unwrap();
        let text = evaluate(&s, &d, &Params::default(), 1, 1).unwrap();
        assert!(text.incentive > authors.incentive);
        let (s0, d0) = setup(&[(me, polite), (slow, N)]);
        assert_eq!(
            authors.incentive,
            evaluate(&s0, &d0, &p, 1, 1).unwrap().incentive
        );
    }

    #[test]
    fn authors_want_room_now_and_after_a_step() {
        let p = Params::preset(crate::Preset::Authors, crate::Case::Continuous);
        let me = VehicleState::in_lane(0.0, 20.0, 1);
        let slow = VehicleState::in_lane(30.0, 15.0, 1);
        // A slower car in lane 2 just ahead: bumper gap 5.6 m now (≥ 5.3) but 5.6 − 2·0.75 = 4.1
        // after one step: no room.
        let side = VehicleState::in_lane(10.4, 18.0, 2);
        let timid_follower = DriverParams { b_safe: 20.0, ..N };
        let (s, d) = setup(&[(me, timid_follower), (slow, N), (side, N)]);
        assert!(!evaluate(&s, &d, &p, 1, 1).unwrap().safe);
        // The same car 3 m farther ahead leaves room.
        let side = VehicleState::in_lane(13.4, 18.0, 2);
        let (s, d) = setup(&[(me, timid_follower), (slow, N), (side, N)]);
        assert!(evaluate(&s, &d, &p, 1, 1).unwrap().safe);
    }

    /// The step's lazy [`decide_in`] makes the decision [`decide_with`] makes from both whole
    /// surroundings, on random dense scenes (coarse positions and speeds, so unsafe, tied and
    /// wanted changes all occur), random drivers, both presets, with and without the step's order.
    #[test]
    fn lazy_decision_equals_the_whole_evaluation() {
        use crate::copula::DriverSampler;
        use crate::rng::Rng;
        use crate::scene::{N_MAX, Order, Ordered};
        let sampler = DriverSampler::paper();
        let mut rng = Rng::from_seed(7);
        // Per preset: the authors' impolite drivers take their own path ([`decide_impolite`]).
        let mut counts = [[0usize; 3]; 2];
        for (k, preset) in [crate::Preset::PaperText, crate::Preset::Authors]
            .into_iter()
            .enumerate()
        {
            let p = Params::preset(preset, crate::Case::Continuous);
            for _ in 0..400 {
                let n = 1 + rng.below(N_MAX as u32) as usize;
                let car = |rng: &mut Rng| VehicleState {
                    x: (rng.below(30) as f32 - 15.0) * 6.0,
                    v: 15.0 + rng.below(5) as f32 * 2.5,
                    half_lane: rng.below(7) as u8,
                    lane_change: 0,
                };
                let ego = car(&mut rng);
                let vs: heapless::Vec<VehicleState, N_MAX> =
                    (0..n).map(|_| car(&mut rng)).collect();
                let ds: heapless::Vec<DriverParams, N_MAX> =
                    (0..n).map(|_| sampler.sample(&mut rng)).collect();
                let s = Scene::new(ego, AccState::NORMAL, &vs).unwrap();
                let d = Drivers::new(&ds).unwrap();
                let order = Order::of(&s);
                let lanes = Ordered {
                    scene: &s,
                    order: &order,
                };
                for r in 0..s.len() {
                    let whole = decide_with(&both_sides(&s, &d, &p, r), &d.idm(&s, r, &p));
                    assert_eq!(decide_in(&lanes, &d, &p, r), whole, "{preset:?} r {r}");
                    assert_eq!(decide_in(&s, &d, &p, r), whole, "{preset:?} r {r}");
                    counts[k][whole.map_or(0, |dir| (dir + 3) as usize / 2)] += 1;
                }
            }
        }
        // Both directions and staying all happen, on each preset.
        assert!(counts.iter().flatten().all(|&c| c > 50), "{counts:?}");
    }
}
