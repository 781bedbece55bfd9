//! The ego's five tactical actions, the ACC logic behind them, and the safety pruning.
//!
//! Actions (paper Table "Action space"): a1 keep, a2 ACC down, a3 ACC up, a4 lane right,
//! a5 lane left. The ACC is an IDM whose setpoint `(v_set, T_set)` the actions move on a grid
//! (MODEL.md §3). Pruning ([`legal_actions`]) is applied by every planner and to the network prior:
//! it removes actions that leave the road, that are impossible on the ACC grid, that break off a
//! lane change other than by continuing or reversing it, and lane changes that would make the ego
//! or its new follower brake harder than `a_min` or start with a bumper gap under 4.8 m.

use core::fmt;

use crate::max_safe::max_safe_acceleration_holds;
use crate::mobil::idm_towards;
use crate::params::Params;
use crate::scene::{AccState, Drivers, MAX_HALF_LANE, Neighbour, Scene};

/// One of the ego's five actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Action {
    /// a1: stay in the lane, keep the ACC setpoint.
    Keep = 0,
    /// a2: stay in the lane, decrease the ACC setpoint.
    AccDown = 1,
    /// a3: stay in the lane, increase the ACC setpoint.
    AccUp = 2,
    /// a4: change lanes to the right (start, continue or reverse).
    Right = 3,
    /// a5: change lanes to the left (start, continue or reverse).
    Left = 4,
}

impl Action {
    /// Number of actions, `m_act`.
    pub const COUNT: usize = 5;
    /// All actions in index order.
    pub const ALL: [Action; Self::COUNT] = [
        Action::Keep,
        Action::AccDown,
        Action::AccUp,
        Action::Right,
        Action::Left,
    ];

    /// Index `0..5` (a1 → 0).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The action with index `i`, `None` past the end.
    pub fn from_index(i: usize) -> Option<Self> {
        Self::ALL.get(i).copied()
    }

    /// Short name, as used by the CLI and in JSON (`idle, acc_down, acc_up, right, left`).
    pub const fn name(self) -> &'static str {
        match self {
            Action::Keep => "idle",
            Action::AccDown => "acc_down",
            Action::AccUp => "acc_up",
            Action::Right => "right",
            Action::Left => "left",
        }
    }

    /// Lateral direction of a lane-change action: `-1` right, `+1` left, `None` otherwise.
    pub const fn lane_direction(self) -> Option<i8> {
        match self {
            Action::Right => Some(-1),
            Action::Left => Some(1),
            _ => None,
        }
    }
}

impl fmt::Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of actions as a bit mask (bit `i` = action with index `i`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct ActionMask(pub u8);

impl ActionMask {
    /// No action.
    pub const EMPTY: Self = Self(0);
    /// Every action.
    pub const ALL: Self = Self(0b1_1111);

    /// Adds `a`.
    pub fn insert(&mut self, a: Action) {
        self.0 |= 1 << a.index();
    }

    /// Whether `a` is in the set.
    pub const fn contains(self, a: Action) -> bool {
        self.0 & (1 << a as u8) != 0
    }

    /// Number of actions in the set.
    pub const fn len(self) -> usize {
        (self.0 & Self::ALL.0).count_ones() as usize
    }

    /// Whether the set is empty.
    pub const fn is_empty(self) -> bool {
        self.len() == 0
    }

    /// The actions in the set, in index order.
    pub fn iter(self) -> impl Iterator<Item = Action> {
        Action::ALL.into_iter().filter(move |a| self.contains(*a))
    }
}

const GRID_TOLERANCE: f32 = 1e-3;

/// Whether a3 can still raise the setpoint (it cannot when `v_set = v_des` and `T_set = T_min`).
pub fn can_increase(acc: &AccState, params: &Params) -> bool {
    acc.v_set < params.v_des - GRID_TOLERANCE || acc.t_set > params.t_set_min + GRID_TOLERANCE
}

/// Whether a2 can still lower the setpoint (it cannot when `v_set` is at its minimum and
/// `T_set = T_max`).
pub fn can_decrease(acc: &AccState, params: &Params) -> bool {
    acc.t_set < params.t_set_max - GRID_TOLERANCE || acc.v_set > params.v_set_min + GRID_TOLERANCE
}

/// The ACC logic of a2/a3 (paper Sect. "Action space"); other actions leave it unchanged.
///
/// a3: if `v_set < v_des`, `v_set += Δv_set`, else `T_set −= ΔT_set`.
/// a2: if `T_set < T_max`, `T_set += ΔT_set`, else `v_set −= Δv_set`.
/// Results are clamped to the grid's ends, so a pruned a2/a3 is a no-op rather than a drift.
pub fn apply_acc(acc: AccState, action: Action, params: &Params) -> AccState {
    let mut out = acc;
    match action {
        Action::AccUp => {
            if acc.v_set < params.v_des - GRID_TOLERANCE {
                out.v_set = (acc.v_set + params.v_set_step).min(params.v_des);
            } else {
                out.t_set = (acc.t_set - params.t_set_step).max(params.t_set_min);
            }
        }
        Action::AccDown => {
            if acc.t_set < params.t_set_max - GRID_TOLERANCE {
                out.t_set = (acc.t_set + params.t_set_step).min(params.t_set_max);
            } else {
                out.v_set = (acc.v_set - params.v_set_step).max(params.v_set_min);
            }
        }
        _ => {}
    }
    out
}

/// A time gap rounded to the ACC's grid `{T_min, T_min + ΔT, …, T_max}`; `None` (no leader, or
/// standing still) counts as an infinite gap and gives `T_max`.
pub fn time_gap_on_grid(gap_s: Option<f32>, params: &Params) -> f32 {
    gap_on_grid(gap_s, params, libm::roundf)
}

/// A time gap rounded *down* to the ACC's grid and clamped to it (the authors' `ACC` reset after a
/// lane change, `no_crash_model.jl`: `floor(T + 0.5) − 0.5` on the 0.5/1.5/2.5 s grid); `None`
/// gives `T_max`.
pub fn time_gap_on_grid_below(gap_s: Option<f32>, params: &Params) -> f32 {
    gap_on_grid(gap_s, params, libm::floorf)
}

/// The grid value `round` picks for a time gap, clamped to the grid; `None` gives `T_max`.
fn gap_on_grid(gap_s: Option<f32>, params: &Params, round: fn(f32) -> f32) -> f32 {
    match gap_s {
        Some(t) if t.is_finite() => {
            let k = round((t - params.t_set_min) / params.t_set_step).max(0.0);
            (params.t_set_min + k * params.t_set_step).min(params.t_set_max)
        }
        _ => params.t_set_max,
    }
}

/// Whether the ego may change into `target` lane now: in that lane, neither the ego (towards its
/// new leader) nor the new follower (towards the ego) would need IDM braking harder than `a_min`,
/// and both bumper gaps are at least `min_lane_change_gap`.
pub fn lane_change_is_safe(scene: &Scene, drivers: &Drivers, params: &Params, target: u8) -> bool {
    let ok = |n: Option<Neighbour>, accel: &dyn Fn(Neighbour) -> f32| match n {
        Some(n) => n.gap >= params.min_lane_change_gap && accel(n) >= params.a_min,
        None => true,
    };
    let leader = scene.leader_in_lane(0, target, None, params);
    let follower = scene.follower_in_lane(0, target, None, params);
    ok(leader, &|l| idm_towards(scene, drivers, params, 0, Some(l)))
        && ok(follower, &|f| {
            let ego_as_leader = Neighbour {
                index: 0,
                gap: f.gap,
                v: scene.ego.v,
            };
            idm_towards(scene, drivers, params, f.index, Some(ego_as_leader))
        })
}

/// The unpruned actions of the ego in `scene` (MODEL.md §3). Never empty: between lanes both a4 and a5
/// are allowed; centred in a lane a1 always is.
pub fn legal_actions(scene: &Scene, drivers: &Drivers, params: &Params) -> ActionMask {
    let mut mask = ActionMask::EMPTY;
    let ego = &scene.ego;
    if ego.is_between_lanes() {
        // Continue or go back: the ego already occupies both lanes, so either is safe. The
        // authors' code prunes both when the ego could not stop behind its leader, and then
        // (its "hack") allows only finishing the change.
        if params.authors()
            && !authors_can_stop_behind(scene, params, scene.leader(0, params), -params.b_max + 1.0)
        {
            mask.insert(lane_action_towards(ego.lane_change));
            return mask;
        }
        mask.insert(Action::Right);
        mask.insert(Action::Left);
        return mask;
    }
    mask.insert(Action::Keep);
    if can_decrease(&scene.acc, params) {
        mask.insert(Action::AccDown);
    }
    if can_increase(&scene.acc, params) {
        mask.insert(Action::AccUp);
    }
    let lane = ego.half_lane / 2;
    let targets = [
        lane.checked_sub(1),
        (ego.half_lane < MAX_HALF_LANE).then_some(lane + 1),
    ];
    let safe = if params.authors() {
        authors_pruning_both_sides(scene, params, lane, targets)
    } else {
        targets.map(|t| t.is_some_and(|t| lane_change_is_safe(scene, drivers, params, t)))
    };
    for (ok, action) in safe.into_iter().zip([Action::Right, Action::Left]) {
        if ok {
            mask.insert(action);
        }
    }
    mask
}

/// [`authors_lane_change_is_safe`] of an ego centred in `lane` towards both `targets` (right,
/// left; `None`: no lane there, not safe) at once: the vehicles ahead in the three lanes found
/// in one pass ([`Scene::ego_leaders_in`]), and every vehicle behind tested once for both sides
/// — its test ([`authors_rear_car_can_stop`]) does not depend on the side — rather than one
/// pass per lane and per side. The same answers as [`authors_is_safe`] side by side
/// (`both_sides_at_once_is_the_pruning_side_by_side` on random scenes).
fn authors_pruning_both_sides(
    scene: &Scene,
    params: &Params,
    lane: u8,
    targets: [Option<u8>; 2],
) -> [bool; 2] {
    let hard = -params.b_max + 1.0;
    let margin = params.min_lane_change_gap;
    let [own, right, left] = scene.ego_leaders_in([Some(lane), targets[0], targets[1]], params);
    // Ahead, as authors_is_safe for a centred ego: its `front` is the nearer of the two leaders.
    let mut ok = [(targets[0], right), (targets[1], left)].map(|(target, in_target)| {
        let ahead = crate::scene::nearer(own, in_target);
        target.is_some()
            && authors_can_stop_behind(scene, params, ahead, hard)
            && !ahead.is_some_and(|l| l.gap <= margin)
    });
    let ego_x = scene.ego.x;
    for i in 1..scene.len() {
        if ok == [false, false] {
            break;
        }
        let car = scene.vehicle(i);
        if car.x >= ego_x {
            continue;
        }
        let in_own = car.occupies(lane);
        let concerns =
            [0, 1].map(|s| ok[s] && (in_own || targets[s].is_some_and(|t| car.occupies(t))));
        if concerns != [false, false] && !authors_rear_car_can_stop(scene, params, i, hard) {
            for (o, c) in ok.iter_mut().zip(concerns) {
                *o &= !c;
            }
        }
    }
    ok
}

/// The authors' test of a vehicle `i` behind the ego in its own or the target lane
/// ([`authors_is_safe`]): more than `min_lane_change_gap` away, with a max safe acceleration
/// behind the ego of at least `rear_at_least`.
fn authors_rear_car_can_stop(scene: &Scene, params: &Params, i: usize, rear_at_least: f32) -> bool {
    let (car, ego) = (scene.vehicle(i), scene.ego);
    let (b_max, dt) = (params.b_max, params.dt);
    let gap = ego.x - car.x - 0.5 * (scene.length(0, params) + scene.length(i, params));
    gap > params.min_lane_change_gap
        && max_safe_acceleration_holds(gap, car.v, ego.v, b_max, dt, rear_at_least, |m| {
            m >= rear_at_least
        })
}

fn lane_action_towards(dir: i8) -> Action {
    if dir > 0 { Action::Left } else { Action::Right }
}

/// The authors' first safety test (`no_crash_model.jl`, `is_safe` with `max_safe_acc`): the
/// nearest vehicle ahead `lead` — in the lanes the ego occupies, and in the target lane of a change
/// — leaves the ego a max safe acceleration above `above`.
fn authors_can_stop_behind(
    scene: &Scene,
    params: &Params,
    lead: Option<Neighbour>,
    above: f32,
) -> bool {
    let (b_max, dt) = (params.b_max, params.dt);
    lead.is_none_or(|l| {
        max_safe_acceleration_holds(l.gap, scene.ego.v, l.v, b_max, dt, above, |m| m > above)
    })
}

/// The authors' `is_safe` (`no_crash_model.jl`) for a lane change from the centre of a lane into
/// `target`, with its two thresholds as parameters: the ego's max safe acceleration behind the
/// nearest vehicle ahead in its own or the target lane must be above `front_above`
/// (`authors_can_stop_behind`); the nearest vehicle ahead in either lane must be more
/// than `min_lane_change_gap` (one car length) away; and *every* vehicle behind in
/// either lane must be more than that away with a max safe acceleration behind the ego of at
/// least `rear_at_least` (an undefined one comes back as `−b_max`, which fails). Kinematic: no
/// IDM or MOBIL test of the vehicles' intentions. `own_leader` is the ego's leader in its own
/// lane `half_lane / 2`. (The search's pruning asks both sides at once, with these tests:
/// [`authors_pruning_both_sides`].)
fn authors_is_safe(
    scene: &Scene,
    params: &Params,
    own_leader: Option<Neighbour>,
    target: u8,
    front_above: f32,
    rear_at_least: f32,
) -> bool {
    let in_target = scene.leader_in_lane(0, target, None, params);
    let ahead = crate::scene::nearer(own_leader, in_target);
    // The first test looks ahead in every lane the ego occupies: for a centred ego that is its
    // own lane, the vehicle `ahead` already is.
    let front = if scene.ego.is_between_lanes() {
        crate::scene::nearer(scene.leader(0, params), in_target)
    } else {
        ahead
    };
    if !authors_can_stop_behind(scene, params, front, front_above) {
        return false;
    }
    let own = scene.ego.half_lane / 2;
    let ego = scene.ego;
    let margin = params.min_lane_change_gap;
    if ahead.is_some_and(|l| l.gap <= margin) {
        return false;
    }
    (1..scene.len()).all(|i| {
        let car = scene.vehicle(i);
        if car.x >= ego.x || !(car.occupies(own) || car.occupies(target)) {
            return true;
        }
        authors_rear_car_can_stop(scene, params, i, rear_at_least)
    })
}

/// The authors' ego lane-change pruning of the search's (semantic) actions: `authors_is_safe`
/// with both thresholds at `−b_max + 1` ("+1 because of time delay when using big sampling
/// steps", their comment): the ego can brake hard enough behind the vehicle ahead, and every
/// vehicle behind can brake hard enough behind the ego.
pub fn authors_lane_change_is_safe(scene: &Scene, params: &Params, target: u8) -> bool {
    let own = scene.leader_in_lane(0, scene.ego.half_lane / 2, None, params);
    authors_pruning_is_safe(scene, params, own, target)
}

/// [`authors_lane_change_is_safe`] with the ego's leader in its own lane given.
fn authors_pruning_is_safe(
    scene: &Scene,
    params: &Params,
    own_leader: Option<Neighbour>,
    target: u8,
) -> bool {
    let hard = -params.b_max + 1.0;
    authors_is_safe(scene, params, own_leader, target, hard, hard)
}

/// The same check for a heuristic's (non-semantic) lane change — the authors' exit baseline and
/// standard MCTS's exit rollouts (`IDMLaneSeekingPolicy` in `heuristics.jl`, `is_safe` with
/// `a.semantic == 0`): the ego's own IDM acceleration `ego_acc` this step must be below its max
/// safe acceleration, and every vehicle behind must be able to *accelerate* at
/// `1.5 × a` of the most aggressive driver (`max_accel` of their behaviour generator,
/// `behavior_gen.jl`) and still stop behind the ego. Much stricter behind than the pruning.
pub fn authors_heuristic_lane_change_is_safe(
    scene: &Scene,
    params: &Params,
    target: u8,
    ego_acc: f32,
) -> bool {
    let max_accel = 1.5 * crate::params::DriverParams::AGGRESSIVE.a;
    let own = scene.leader_in_lane(0, scene.ego.half_lane / 2, None, params);
    authors_is_safe(scene, params, own, target, ego_acc, max_accel)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::DriverParams;
    use crate::scene::VehicleState;

    /// The one-pass pruning of both sides against the per-side test, on random authors scenes
    /// (cars 6 m apart on a short stretch, in every lane and between lanes): the same answers,
    /// with both answers common.
    #[test]
    fn both_sides_at_once_is_the_pruning_side_by_side() {
        use crate::rng::Rng;
        use crate::scene::N_MAX;
        let p = Params::preset(crate::Preset::Authors, crate::Case::Continuous);
        let mut rng = Rng::from_seed(21);
        let mut answers = [0usize; 2];
        for _ in 0..4000 {
            let n = rng.below(N_MAX as u32 + 1) as usize;
            let car = |rng: &mut Rng, half_lane: u8| VehicleState {
                x: (rng.below(30) as f32 - 15.0) * 6.0,
                v: 10.0 + rng.below(9) as f32 * 2.5,
                half_lane,
                lane_change: 0,
            };
            let ego_lane = 2 * rng.below(4) as u8;
            let ego = car(&mut rng, ego_lane);
            let others: heapless::Vec<VehicleState, N_MAX> = (0..n)
                .map(|_| {
                    let h = rng.below(7) as u8;
                    car(&mut rng, h)
                })
                .collect();
            let (s, _) = scene(ego, &others);
            let lane = ego.half_lane / 2;
            let targets = [
                lane.checked_sub(1),
                (ego.half_lane < MAX_HALF_LANE).then_some(lane + 1),
            ];
            let own = s.leader_in_lane(0, lane, None, &p);
            let side_by_side =
                targets.map(|t| t.is_some_and(|t| authors_pruning_is_safe(&s, &p, own, t)));
            assert_eq!(
                authors_pruning_both_sides(&s, &p, lane, targets),
                side_by_side,
                "{s:?}"
            );
            for ok in side_by_side {
                answers[ok as usize] += 1;
            }
        }
        assert!(answers[0] > 1000 && answers[1] > 1000, "{answers:?}");
    }

    fn scene(ego: VehicleState, others: &[VehicleState]) -> (Scene, Drivers) {
        let s = Scene::new(ego, AccState::NORMAL, others).unwrap();
        let d: heapless::Vec<DriverParams, 20> =
            others.iter().map(|_| DriverParams::NORMAL).collect();
        (s, Drivers::new(&d).unwrap())
    }

    #[test]
    fn acc_grid_walks_and_stops() {
        let p = Params::default();
        let mut acc = AccState::NORMAL; // 25, 1.5
        acc = apply_acc(acc, Action::AccUp, &p);
        assert_eq!((acc.v_set, acc.t_set), (25.0, 0.5));
        assert!(!can_increase(&acc, &p));
        acc = apply_acc(acc, Action::AccDown, &p);
        acc = apply_acc(acc, Action::AccDown, &p);
        assert_eq!((acc.v_set, acc.t_set), (25.0, 2.5));
        for _ in 0..5 {
            acc = apply_acc(acc, Action::AccDown, &p);
        }
        assert_eq!((acc.v_set, acc.t_set), (15.0, 2.5));
        assert!(!can_decrease(&acc, &p));
        acc = apply_acc(acc, Action::AccUp, &p);
        assert_eq!((acc.v_set, acc.t_set), (17.0, 2.5));
    }

    #[test]
    fn time_gap_rounds_to_grid() {
        let p = Params::default();
        assert_eq!(time_gap_on_grid(Some(0.1), &p), 0.5);
        assert_eq!(time_gap_on_grid(Some(0.99), &p), 0.5);
        assert_eq!(time_gap_on_grid(Some(1.01), &p), 1.5);
        assert_eq!(time_gap_on_grid(Some(2.2), &p), 2.5);
        assert_eq!(time_gap_on_grid(Some(9.0), &p), 2.5);
        assert_eq!(time_gap_on_grid(None, &p), 2.5);
    }

    #[test]
    fn road_edges_and_acc_limits_are_pruned() {
        let p = Params::default();
        let (s, d) = scene(VehicleState::in_lane(0.0, 20.0, 0), &[]);
        let m = legal_actions(&s, &d, &p);
        assert!(!m.contains(Action::Right) && m.contains(Action::Left));
        let (mut s, d) = scene(VehicleState::in_lane(0.0, 20.0, 3), &[]);
        s.acc = AccState {
            v_set: 25.0,
            t_set: 0.5,
        };
        let m = legal_actions(&s, &d, &p);
        assert!(m.contains(Action::Right) && !m.contains(Action::Left));
        assert!(!m.contains(Action::AccUp) && m.contains(Action::AccDown));
        s.acc = AccState {
            v_set: 15.0,
            t_set: 2.5,
        };
        assert!(!legal_actions(&s, &d, &p).contains(Action::AccDown));
    }

    #[test]
    fn between_lanes_only_lane_actions() {
        let p = Params::default();
        let ego = VehicleState {
            x: 0.0,
            v: 20.0,
            half_lane: 3,
            lane_change: 1,
        };
        // Even with a car right beside, continuing and reversing are both offered.
        let (s, d) = scene(ego, &[VehicleState::in_lane(2.0, 20.0, 2)]);
        let m = legal_actions(&s, &d, &p);
        assert_eq!(m.len(), 2);
        assert!(m.contains(Action::Right) && m.contains(Action::Left));
    }

    #[test]
    fn short_gaps_are_pruned() {
        let p = Params::default();
        let ego = VehicleState::in_lane(0.0, 20.0, 1);
        // Leader in lane 2 with a bumper gap of 4.7 m (centre distance 8.4 + 4.7), same speed.
        let (s, d) = scene(ego, &[VehicleState::in_lane(13.1, 20.0, 2)]);
        assert!(!legal_actions(&s, &d, &p).contains(Action::Left));
        // Follower in lane 0 with a gap of 4.7 m, same speed.
        let (s, d) = scene(ego, &[VehicleState::in_lane(-13.1, 20.0, 0)]);
        assert!(!legal_actions(&s, &d, &p).contains(Action::Right));
        // A 6 m gap at equal speed passes the gap test but the leader braking test?
        // Ego toward leader: d* = 32, d = 6: 1.4·(0.5904 − 28.44) ≪ −7: pruned.
        let (s, d) = scene(ego, &[VehicleState::in_lane(14.4, 20.0, 2)]);
        assert!(!legal_actions(&s, &d, &p).contains(Action::Left));
    }

    #[test]
    fn braking_limit_decides_between_gaps() {
        let p = Params::default();
        let ego = VehicleState::in_lane(0.0, 20.0, 1);
        // Follower in lane 2, same speed, normal driver: ã = 1.4·(0.5904 − (32/d)^2) ≥ −7 needs
        // (32/d)^2 ≤ 5.5904, d ≥ 13.534 m. Centre distance = d + 8.4.
        let (s, d) = scene(ego, &[VehicleState::in_lane(-(8.4 + 13.0), 20.0, 2)]);
        assert!(!legal_actions(&s, &d, &p).contains(Action::Left));
        let (s, d) = scene(ego, &[VehicleState::in_lane(-(8.4 + 14.0), 20.0, 2)]);
        assert!(legal_actions(&s, &d, &p).contains(Action::Left));
        // A fast follower closing in needs a much larger gap.
        let (s, d) = scene(ego, &[VehicleState::in_lane(-(8.4 + 14.0), 30.0, 2)]);
        assert!(!legal_actions(&s, &d, &p).contains(Action::Left));
    }

    #[test]
    fn action_indices_and_names() {
        for (i, a) in Action::ALL.iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(Action::from_index(i), Some(*a));
        }
        assert_eq!(Action::from_index(5), None);
        assert_eq!(ActionMask::ALL.len(), 5);
        assert_eq!(ActionMask::ALL.iter().count(), 5);
    }

    #[test]
    fn authors_pruning_is_kinematic() {
        let p = Params::preset(crate::Preset::Authors, crate::Case::Continuous);
        let ego = VehicleState::in_lane(0.0, 25.0, 1);
        // A car in lane 2 12 m behind the truck's rear (bumper gap 12 − 2.4 … = 3.6 m): too close.
        let close = VehicleState::in_lane(-12.0, 25.0, 2);
        let (s, d) = scene(ego, &[close]);
        assert!(!legal_actions(&s, &d, &p).contains(Action::Left));
        // 20 m behind at the same speed (gap 11.6 m): the follower could still stop behind a
        // braking ego, so the authors allow it; the paper text's IDM test (follower braking
        // ≈ −14 m/s²) does not.
        let follower = VehicleState::in_lane(-20.0, 25.0, 2);
        let (s, d) = scene(ego, &[follower]);
        assert!(legal_actions(&s, &d, &p).contains(Action::Left));
        assert!(!legal_actions(&s, &d, &Params::default()).contains(Action::Left));
        // A much faster car behind cannot stop: pruned.
        let fast = VehicleState::in_lane(-20.0, 40.0, 2);
        let (s, d) = scene(ego, &[fast]);
        assert!(!legal_actions(&s, &d, &p).contains(Action::Left));
        // Between lanes, unable to stop behind a leader: only finishing the change is offered.
        let mut ego = VehicleState::in_lane(0.0, 25.0, 1);
        ego.shift_lateral(1);
        let wall = VehicleState::in_lane(9.0, 0.0, 1);
        let (s, d) = scene(ego, &[wall]);
        let mask = legal_actions(&s, &d, &p);
        assert_eq!((mask.len(), mask.contains(Action::Left)), (1, true));
        assert_eq!(legal_actions(&s, &d, &Params::default()).len(), 2);
    }

    /// The heuristic's check (the exit baseline's) is the pruning's with stricter thresholds:
    /// a follower that could brake behind the ego but not accelerate at 1.5 × 2 m/s² refuses it,
    /// and so does an ego whose own acceleration is above its max safe one.
    #[test]
    fn authors_heuristic_lane_changes_need_room_to_accelerate_behind() {
        let p = Params::preset(crate::Preset::Authors, crate::Case::Exit);
        let ego = VehicleState::in_lane(0.0, 25.0, 1);
        let follower = VehicleState::in_lane(-20.0, 25.0, 0);
        let (s, _) = scene(ego, &[follower]);
        assert!(authors_lane_change_is_safe(&s, &p, 0));
        assert!(!authors_heuristic_lane_change_is_safe(&s, &p, 0, 0.0));
        // Far behind, it could accelerate hard and still stop: allowed.
        let far = VehicleState::in_lane(-120.0, 25.0, 0);
        let (s, _) = scene(ego, &[far]);
        assert!(authors_heuristic_lane_change_is_safe(&s, &p, 0, 0.0));
        // A slower car 38 m ahead in the target lane: the pruning allows the change for an ego
        // that can still brake hard, the heuristic not for an ego that would accelerate.
        let slow = VehicleState::in_lane(38.0, 20.0, 0);
        let (s, _) = scene(ego, &[slow]);
        let max_safe = crate::model::max_safe_acceleration(
            38.0 - 0.5 * (s.length(0, &p) + s.length(1, &p)),
            25.0,
            20.0,
            p.b_max,
            p.dt,
        );
        assert!(max_safe > -p.b_max + 1.0 && max_safe < 1.0, "{max_safe}");
        assert!(authors_lane_change_is_safe(&s, &p, 0));
        assert!(!authors_heuristic_lane_change_is_safe(&s, &p, 0, 1.0));
        assert!(authors_heuristic_lane_change_is_safe(
            &s,
            &p,
            0,
            max_safe - 0.1
        ));
    }

    #[test]
    fn time_gap_rounds_down_for_the_authors() {
        let p = Params::default();
        assert_eq!(time_gap_on_grid_below(Some(1.49), &p), 0.5);
        assert_eq!(time_gap_on_grid_below(Some(1.5), &p), 1.5);
        assert_eq!(time_gap_on_grid_below(Some(0.1), &p), 0.5);
        assert_eq!(time_gap_on_grid_below(Some(9.0), &p), 2.5);
        assert_eq!(time_gap_on_grid_below(None, &p), 2.5);
    }
}
