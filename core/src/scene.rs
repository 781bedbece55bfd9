//! The physical state of the road: the ego truck and up to [`N_MAX`] surrounding cars.
//!
//! A [`Scene`] holds only what changes from step to step (positions, speeds, lanes, the ego's ACC
//! setpoint). The surrounding drivers' parameters do not change during an episode or a search, so
//! they live apart in [`Drivers`]; this keeps a search-tree node small and lets the belief (the
//! particle filter) supply the drivers without touching the state.
//!
//! Lateral positions are kept in *half lanes* (`0` = centre of lane 0, the rightmost; `1` = between
//! lanes 0 and 1; … `6` = centre of lane 3) because a lane change moves exactly half a lane per step
//! (MODEL.md §2). A vehicle between two lanes counts as present in both for every query.
//!
//! Vehicle index `0` is the ego; index `i ≥ 1` is `others[i − 1]`. Where two vehicles share the same
//! `x`, the one with the larger index counts as ahead, so "ahead" is a strict total order.

use heapless::Vec;

use crate::error::{Error, Quantity, check_range};
use crate::idm;
use crate::params::{DriverParams, Params};

/// Number of lanes of the highway.
pub const LANES: u8 = 4;
/// Largest half-lane index (centre of the leftmost lane).
pub const MAX_HALF_LANE: u8 = 2 * (LANES - 1);
/// Fixed capacity for surrounding vehicles, `N_max`.
pub const N_MAX: usize = 20;
/// Largest `|x|` a state may hold (m); beyond it `f32` loses the centimetre resolution the model
/// needs.
pub const MAX_ABS_POSITION: f32 = 1.0e5;
/// Largest speed a state may hold (m/s).
pub const MAX_SPEED: f32 = 100.0;

/// Physical state of one vehicle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleState {
    /// Longitudinal position of the vehicle's centre (m).
    pub x: f32,
    /// Longitudinal speed `v_x` (m/s), never negative.
    pub v: f32,
    /// Lateral position in half lanes, `0..=MAX_HALF_LANE`; odd means between two lanes.
    pub half_lane: u8,
    /// Direction of the ongoing lane change: `+1` left, `-1` right, `0` none. Non-zero exactly
    /// when the vehicle is between lanes.
    pub lane_change: i8,
}

impl VehicleState {
    /// A vehicle centred in `lane` with no lane change going on.
    pub const fn in_lane(x: f32, v: f32, lane: u8) -> Self {
        Self {
            x,
            v,
            half_lane: 2 * lane,
            lane_change: 0,
        }
    }

    /// Lateral position `y` in lane units (lane centres at integers).
    pub fn y(&self) -> f32 {
        self.half_lane as f32 * 0.5
    }

    /// Whether the vehicle is between two lanes.
    pub fn is_between_lanes(&self) -> bool {
        self.half_lane % 2 == 1
    }

    /// The lanes the vehicle occupies, lowest first (the same lane twice when centred).
    pub fn lanes(&self) -> (u8, u8) {
        (self.half_lane / 2, self.half_lane.div_ceil(2))
    }

    /// Whether the vehicle occupies `lane`.
    pub fn occupies(&self, lane: u8) -> bool {
        // lanes() == (h/2, ⌈h/2⌉) contains `lane` exactly when h ∈ {2·lane − 1, 2·lane, 2·lane + 1}.
        (self.half_lane as i16 - 2 * lane as i16).unsigned_abs() <= 1
    }

    /// Moves half a lane in direction `dir` (`+1` left, `-1` right), staying on the road;
    /// `lane_change` becomes `dir` between lanes and 0 once centred.
    pub fn shift_lateral(&mut self, dir: i8) {
        self.half_lane = (self.half_lane as i16 + dir as i16).clamp(0, MAX_HALF_LANE as i16) as u8;
        self.lane_change = if self.is_between_lanes() { dir } else { 0 };
    }

    /// Lateral speed sign `sgn(v_y)`: `+1` moving left, `-1` moving right, `0` none.
    pub fn lateral_sign(&self) -> f32 {
        self.lane_change as f32
    }

    /// Checks finiteness and ranges, and that `lane_change` agrees with `half_lane`.
    pub fn validate(&self) -> Result<(), Error> {
        check_range(
            self.x,
            -MAX_ABS_POSITION,
            MAX_ABS_POSITION,
            Quantity::Position,
        )?;
        check_range(self.v, 0.0, MAX_SPEED, Quantity::Speed)?;
        if self.half_lane > MAX_HALF_LANE {
            return Err(Error::OutOfRange(Quantity::Lane));
        }
        let consistent = match self.lane_change {
            0 => !self.is_between_lanes(),
            -1 | 1 => self.is_between_lanes(),
            _ => false,
        };
        if consistent {
            Ok(())
        } else {
            Err(Error::OutOfRange(Quantity::LaneChangeDirection))
        }
    }
}

/// The ego's ACC setpoint, its driver state `s_0^d` (paper Sect. "Action space").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccState {
    /// Set speed `v_set` (m/s), on the grid `v_set_min + k·Δv_set` up to `v_des`.
    pub v_set: f32,
    /// Set time gap `T_set` (s), on the grid `{T_min, T_min + ΔT, …, T_max}`.
    pub t_set: f32,
}

impl AccState {
    /// The setpoint of a "normal" driver, where every episode starts.
    pub const NORMAL: Self = Self {
        v_set: DriverParams::NORMAL.v_set,
        t_set: DriverParams::NORMAL.t_set,
    };

    /// Checks the setpoint against the ACC's range.
    pub fn validate(&self, params: &Params) -> Result<(), Error> {
        const TOL: f32 = 1e-3;
        check_range(
            self.v_set,
            params.v_set_min - TOL,
            params.v_des + TOL,
            Quantity::SetSpeed,
        )?;
        check_range(
            self.t_set,
            params.t_set_min - TOL,
            params.t_set_max + TOL,
            Quantity::SetTimeGap,
        )
    }
}

/// The full physical state `s^p` plus the ego driver state and the terminal flag.
#[derive(Debug, PartialEq)]
pub struct Scene {
    /// The ego truck.
    pub ego: VehicleState,
    /// The ego's ACC setpoint.
    pub acc: AccState,
    /// Surrounding cars; their drivers are the entries of [`Drivers`] at the same index.
    pub others: Vec<VehicleState, N_MAX>,
    /// `s_term`: the state is terminal (the exit has been reached).
    pub terminal: bool,
}

/// A neighbour found by a lane query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Vehicle index (0 = ego).
    pub index: usize,
    /// Bumper-to-bumper gap (m); negative when the two overlap.
    pub gap: f32,
    /// The neighbour's speed (m/s).
    pub v: f32,
}

impl Scene {
    /// A placeholder scene: the ego alone at rest in lane 0 with a zero ACC setpoint (empty
    /// tree slots hold it; all zero bytes, so a `static` tree sits in `.bss`).
    pub const EMPTY: Self = Self {
        ego: VehicleState::in_lane(0.0, 0.0, 0),
        acc: AccState {
            v_set: 0.0,
            t_set: 0.0,
        },
        others: Vec::new(),
        terminal: false,
    };

    /// A scene with the ego and the given surrounding vehicles, not terminal.
    pub fn new(ego: VehicleState, acc: AccState, others: &[VehicleState]) -> Result<Self, Error> {
        let others = Vec::from_slice(others).map_err(|_| Error::TooManyVehicles)?;
        Ok(Self {
            ego,
            acc,
            others,
            terminal: false,
        })
    }

    /// Number of vehicles including the ego.
    pub fn len(&self) -> usize {
        self.others.len() + 1
    }

    /// Always false: a scene holds at least the ego.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Vehicle `i` (0 = ego). An index past the end gives the ego, so a query can never panic.
    pub fn vehicle(&self, i: usize) -> &VehicleState {
        // `i − 1` wraps for the ego to `usize::MAX`, past any end: one comparison, not two
        // (a step of `G` looks vehicles up several hundred times).
        self.others.get(i.wrapping_sub(1)).unwrap_or(&self.ego)
    }

    /// Mutable vehicle `i` (0 = ego); an index past the end gives the ego.
    pub fn vehicle_mut(&mut self, i: usize) -> &mut VehicleState {
        match i.checked_sub(1) {
            Some(k) if k < self.others.len() => &mut self.others[k],
            _ => &mut self.ego,
        }
    }

    /// Length of vehicle `i` (m).
    pub fn length(&self, i: usize, params: &Params) -> f32 {
        if i == 0 {
            params.ego_length
        } else {
            params.car_length
        }
    }

    /// Checks every vehicle and the ACC setpoint.
    pub fn validate(&self, params: &Params) -> Result<(), Error> {
        self.ego.validate()?;
        self.acc.validate(params)?;
        for v in &self.others {
            v.validate()?;
        }
        Ok(())
    }

    /// The nearest vehicle in `lane` ahead of vehicle `r` (whatever lane `r` is in), ignoring `r`
    /// itself and `skip`. Used both for actual leaders and for "if `r` were in that lane".
    pub fn leader_in_lane(
        &self,
        r: usize,
        lane: u8,
        skip: Option<usize>,
        params: &Params,
    ) -> Option<Neighbour> {
        LaneQueries::leader_in_lane(self, r, lane, skip, params)
    }

    /// The nearest vehicle in `lane` behind vehicle `r`, ignoring `r` and `skip`.
    pub fn follower_in_lane(
        &self,
        r: usize,
        lane: u8,
        skip: Option<usize>,
        params: &Params,
    ) -> Option<Neighbour> {
        LaneQueries::follower_in_lane(self, r, lane, skip, params)
    }

    /// The leader of vehicle `r`: the nearest vehicle ahead in any lane `r` occupies.
    pub fn leader(&self, r: usize, params: &Params) -> Option<Neighbour> {
        LaneQueries::leader(self, r, params)
    }

    /// Vehicle `j` as the neighbour of `r` found ahead of (or behind) it: the bumper-to-bumper gap.
    fn neighbour(&self, r: usize, j: usize, ahead: bool, params: &Params) -> Neighbour {
        let (xr, vj) = (self.vehicle(r).x, self.vehicle(j));
        let half = 0.5 * (self.length(j, params) + self.length(r, params));
        let gap = if ahead {
            vj.x - xr - half
        } else {
            xr - vj.x - half
        };
        Neighbour {
            index: j,
            gap,
            v: vj.v,
        }
    }

    /// Whether vehicles `i` and `j` share a lane and overlap longitudinally.
    pub fn overlaps(&self, i: usize, j: usize, params: &Params) -> bool {
        let (a, b) = (self.vehicle(i), self.vehicle(j));
        let (alo, ahi) = a.lanes();
        let share = b.occupies(alo) || b.occupies(ahi);
        let half = 0.5 * (self.length(i, params) + self.length(j, params));
        share && libm::fabsf(a.x - b.x) < half
    }

    /// Whether the ego overlaps any other vehicle (a collision involving the ego).
    pub fn ego_collides(&self, params: &Params) -> bool {
        (1..self.len()).any(|j| self.overlaps(0, j, params))
    }

    /// Whether any two vehicles overlap.
    pub fn any_collision(&self, params: &Params) -> bool {
        (0..self.len()).any(|i| (i + 1..self.len()).any(|j| self.overlaps(i, j, params)))
    }

    /// The ego's actual time gap to its leader (s), `None` with no leader or when standing still.
    pub fn ego_time_gap(&self, params: &Params) -> Option<f32> {
        let l = self.leader(0, params)?;
        if self.ego.v > 0.1 {
            Some(l.gap.max(0.0) / self.ego.v)
        } else {
            None
        }
    }
}

/// The nearer (smaller gap) of two optional neighbours.
pub(crate) fn nearer(a: Option<Neighbour>, b: Option<Neighbour>) -> Option<Neighbour> {
    match (a, b) {
        (Some(x), Some(y)) => Some(if y.gap < x.gap { y } else { x }),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Whether key `(x, i)` comes after key `(y, j)` in the strict order (x, index) of "ahead": where
/// two vehicles share an `x`, the one with the larger index counts as ahead.
fn after(x: f32, i: usize, y: f32, j: usize) -> bool {
    x > y || (x == y && i > j)
}

/// Lane queries — the nearest vehicle ahead or behind in a lane — answered either by scanning
/// every vehicle ([`Scene`] itself) or by walking a precomputed order ([`Ordered`], what `G` uses
/// for the many queries of one step). Both give the same neighbour: the nearest in the strict
/// order (x, index) among the vehicles that occupy the lane.
pub trait LaneQueries {
    /// The scene queried.
    fn scene(&self) -> &Scene;

    /// The nearest vehicle in `lane` ahead of (`ahead`) or behind vehicle `r`, ignoring `r` and
    /// `skip`.
    fn nearest_in_lane(
        &self,
        r: usize,
        lane: u8,
        skip: Option<usize>,
        params: &Params,
        ahead: bool,
    ) -> Option<Neighbour>;

    /// The nearest vehicle in `lane` ahead of `r`, ignoring `r` and `skip`.
    fn leader_in_lane(
        &self,
        r: usize,
        lane: u8,
        skip: Option<usize>,
        params: &Params,
    ) -> Option<Neighbour> {
        self.nearest_in_lane(r, lane, skip, params, true)
    }

    /// The nearest vehicle in `lane` behind `r`, ignoring `r` and `skip`.
    fn follower_in_lane(
        &self,
        r: usize,
        lane: u8,
        skip: Option<usize>,
        params: &Params,
    ) -> Option<Neighbour> {
        self.nearest_in_lane(r, lane, skip, params, false)
    }

    /// The leader of `r`: the nearest vehicle ahead in any lane `r` occupies.
    fn leader(&self, r: usize, params: &Params) -> Option<Neighbour> {
        let (lo, hi) = self.scene().vehicle(r).lanes();
        let a = self.leader_in_lane(r, lo, None, params);
        let b = if hi != lo {
            self.leader_in_lane(r, hi, None, params)
        } else {
            None
        };
        nearer(a, b)
    }
}

impl Clone for Scene {
    fn clone(&self) -> Self {
        Self {
            ego: self.ego,
            acc: self.acc,
            others: self.others.clone(),
            terminal: self.terminal,
        }
    }

    /// In place, copying only the vehicles there are: the search stores a scene in a new tree
    /// node every iteration (`NodeState::store`), and the derived `clone_from` built a copy
    /// first and then moved all of it, the unused capacity included.
    fn clone_from(&mut self, source: &Self) {
        self.ego = source.ego;
        self.acc = source.acc;
        self.terminal = source.terminal;
        self.others.clear();
        // The same capacity: it always fits.
        let _ = self.others.extend_from_slice(&source.others);
    }
}

impl Scene {
    /// The nearest vehicle ahead of the ego in each of `lanes` (`None` for a lane that is
    /// `None`): what [`LaneQueries::leader_in_lane`] finds for the ego in each, in one pass over
    /// the vehicles rather than one per lane (the same tests, in the same order, so the same
    /// neighbours).
    pub(crate) fn ego_leaders_in<const K: usize>(
        &self,
        lanes: [Option<u8>; K],
        params: &Params,
    ) -> [Option<Neighbour>; K] {
        let x0 = self.ego.x;
        let mut best: [Option<(usize, f32)>; K] = [None; K];
        for (k, v) in self.others.iter().enumerate() {
            let j = k + 1;
            if !after(v.x, j, x0, 0) {
                continue;
            }
            for (b, lane) in best.iter_mut().zip(lanes) {
                let nearer = b.is_none_or(|(i, xi)| after(xi, i, v.x, j));
                if nearer && lane.is_some_and(|l| v.occupies(l)) {
                    *b = Some((j, v.x));
                }
            }
        }
        best.map(|b| b.map(|(j, _)| self.neighbour(0, j, true, params)))
    }
}

impl LaneQueries for Scene {
    fn scene(&self) -> &Scene {
        self
    }

    /// One pass over the vehicles in index order, keeping the best (x, index) key so far.
    fn nearest_in_lane(
        &self,
        r: usize,
        lane: u8,
        skip: Option<usize>,
        params: &Params,
        ahead: bool,
    ) -> Option<Neighbour> {
        let xr = self.vehicle(r).x;
        let skip = skip.unwrap_or(usize::MAX);
        let mut best: Option<(usize, f32)> = None;
        for (j, v) in core::iter::once(&self.ego).chain(&self.others).enumerate() {
            if j == r || j == skip || !v.occupies(lane) {
                continue;
            }
            let xj = v.x;
            if after(xj, j, xr, r) != ahead {
                continue;
            }
            // Nearest ahead is the smallest (x, index) ahead of r; nearest behind the largest.
            let better = match best {
                None => true,
                Some((b, xb)) => after(xb, b, xj, j) == ahead,
            };
            if better {
                best = Some((j, xj));
            }
        }
        best.map(|(j, _)| self.neighbour(r, j, ahead, params))
    }
}

/// The vehicles of a scene sorted by the strict order (x, index), each one's rank in it, and
/// per lane the ranks of the vehicles occupying it as a bit set — so a lane query is a mask and
/// a bit scan. Valid while no vehicle moves longitudinally; a lateral move is recorded with
/// [`Order::moved_laterally`]. The generative model computes it once per step for all of the
/// step's lane queries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Order {
    sorted: [u8; N_MAX + 1],
    rank: [u8; N_MAX + 1],
    len: u8,
    /// Bit `k` of `lanes[l]`: the vehicle of rank `k` occupies lane `l`.
    lanes: [u32; LANES as usize],
}

const _: () = assert!(
    N_MAX < 32,
    "the lane masks hold one bit per vehicle in a u32"
);

impl Order {
    /// The order of `scene`'s vehicles (insertion sort: at most 21 of them).
    pub fn of(scene: &Scene) -> Self {
        let n = scene.len().min(N_MAX + 1);
        // The positions gathered once: the sort compares them ≈ n²/4 times on a shuffled road,
        // and two `Scene::vehicle` lookups per comparison were an eighth of this function on
        // the M4 (20-car step: 2 449 → 2 142 instructions).
        // 32 entries, indexed with `& 31`: a vehicle index is below N_MAX + 1 ≤ 32 (asserted
        // above), so the mask never changes it and there is no bounds check to pay.
        let mut xs = [0.0f32; 32];
        xs[0] = scene.ego.x;
        for (x, v) in xs[1..].iter_mut().zip(&scene.others) {
            *x = v.x;
        }
        let x_of = |i: u8| xs[i as usize & 31];
        // Insertion by shifting: the same comparisons, in the same order, as swapping the new
        // vehicle down one place at a time, so the same order (even for keys `after` cannot
        // order, such as a NaN).
        let mut sorted = [0u8; N_MAX + 1];
        for (k, o) in sorted.iter_mut().enumerate().take(n) {
            *o = k as u8;
        }
        for k in 1..n {
            let (i, xi) = (sorted[k], x_of(sorted[k]));
            let mut j = k;
            while j > 0 {
                let p = sorted[j - 1];
                if !after(x_of(p), p as usize, xi, i as usize) {
                    break;
                }
                sorted[j] = p;
                j -= 1;
            }
            sorted[j] = i;
        }
        let mut rank = [0u8; N_MAX + 1];
        for (k, &i) in sorted.iter().enumerate().take(n) {
            rank[i as usize] = k as u8;
        }
        // A fresh order's masks are empty: each vehicle sets its rank's bit in the (one or
        // two) lanes it occupies (`VehicleState::lanes`), instead of testing every lane.
        let mut lanes = [0u32; LANES as usize];
        for (i, &k) in rank.iter().enumerate().take(n) {
            let (lo, hi) = scene.vehicle(i).lanes();
            for lane in [lo, hi] {
                if let Some(mask) = lanes.get_mut(lane as usize) {
                    *mask |= 1 << k;
                }
            }
        }
        Self {
            sorted,
            rank,
            len: n as u8,
            lanes,
        }
    }

    /// Records that vehicle `i` now has the lateral position of `v` (its lane masks).
    pub fn moved_laterally(&mut self, i: usize, v: &VehicleState) {
        let Some(&k) = self.rank.get(i).filter(|_| i < self.len as usize) else {
            return;
        };
        let bit = 1u32 << k;
        for (lane, mask) in self.lanes.iter_mut().enumerate() {
            if v.occupies(lane as u8) {
                *mask |= bit;
            } else {
                *mask &= !bit;
            }
        }
    }

    /// Vehicle indices from the rearmost to the frontmost.
    pub fn rear_to_front(&self) -> &[u8] {
        &self.sorted[..self.len as usize]
    }
}

/// A scene with its [`Order`]: lane queries walk outwards from the vehicle's rank and stop at the
/// first vehicle in the lane, instead of scanning every vehicle.
#[derive(Clone, Copy, Debug)]
pub struct Ordered<'a> {
    /// The scene (its positions must be those the order was computed from).
    pub scene: &'a Scene,
    /// Its order.
    pub order: &'a Order,
}

impl LaneQueries for Ordered<'_> {
    fn scene(&self) -> &Scene {
        self.scene
    }

    // Inlined into each of a step's ≈ 200 queries (most with constant `ahead` and `skip`):
    // callgrind 130.9 → 127.9 M for the 2000 iterations, the M4's G step 29 159 → 29 111.
    #[inline(always)]
    fn nearest_in_lane(
        &self,
        r: usize,
        lane: u8,
        skip: Option<usize>,
        params: &Params,
        ahead: bool,
    ) -> Option<Neighbour> {
        let order = self.order;
        let len = order.len as usize;
        let rank_of = |i: usize| (i < len).then(|| order.rank[i] as u32);
        let k = rank_of(r).unwrap_or(0);
        // The lane's vehicles by rank, without r and skip.
        let mut m = order.lanes.get(lane as usize).copied().unwrap_or(0) & !(1u32 << k);
        if let Some(ks) = skip.and_then(rank_of) {
            m &= !(1u32 << ks);
        }
        // Nearest ahead: the lowest rank above k; behind: the highest below k.
        let found = if ahead {
            let above = m & (u32::MAX << (k + 1));
            (above != 0).then(|| above.trailing_zeros())
        } else {
            let below = m & ((1u32 << k) - 1);
            (below != 0).then(|| 31 - below.leading_zeros())
        };
        found.map(|rank| {
            self.scene
                .neighbour(r, order.sorted[rank as usize] as usize, ahead, params)
        })
    }
}

/// The drivers of the surrounding vehicles, index-aligned with [`Scene::others`].
///
/// In simulation these are the true parameters; in planning they come from the belief (the
/// highest-weight particle of each track) or, in omniscient mode, from the simulator. Each is
/// kept as the IDM evaluates it ([`idm::Driver`]: `2√(ab)` computed once per driver, not once
/// per IDM call), which is why the list is private: a driver is added through [`Self::push`].
#[derive(Clone, Debug, PartialEq)]
pub struct Drivers {
    others: Vec<idm::Driver, N_MAX>,
    /// The ego's driver before its ACC setpoint ([`DriverParams::NORMAL`]).
    ego: idm::Driver,
}

impl Default for Drivers {
    fn default() -> Self {
        Self {
            others: Vec::new(),
            ego: idm::Driver::new(DriverParams::NORMAL),
        }
    }
}

impl Drivers {
    /// A driver table from a slice.
    pub fn new(others: &[DriverParams]) -> Result<Self, Error> {
        let mut d = Self::default();
        others.iter().try_for_each(|&o| d.push(o))?;
        Ok(d)
    }

    /// Adds the driver of the next surrounding vehicle; [`Error::TooManyVehicles`] past
    /// [`N_MAX`].
    pub fn push(&mut self, driver: DriverParams) -> Result<(), Error> {
        self.others
            .push(idm::Driver::new(driver))
            .map_err(|_| Error::TooManyVehicles)
    }

    /// Removes and returns the driver of surrounding vehicle `k` (0-based, as in
    /// [`Scene::others`]); the ones after it move up. `None` past the end.
    pub fn remove(&mut self, k: usize) -> Option<DriverParams> {
        (k < self.others.len()).then(|| *self.others.remove(k).params())
    }

    /// Removes and returns the last driver.
    pub fn pop(&mut self) -> Option<DriverParams> {
        self.others.pop().map(|d| *d.params())
    }

    /// The driver of surrounding vehicle `k` (0-based, as in [`Scene::others`]).
    pub fn get(&self, k: usize) -> Option<&DriverParams> {
        self.others.get(k).map(idm::Driver::params)
    }

    /// Number of drivers.
    pub fn len(&self) -> usize {
        self.others.len()
    }

    /// No drivers.
    pub fn is_empty(&self) -> bool {
        self.others.is_empty()
    }

    /// The drivers in order.
    pub fn iter(&self) -> impl Iterator<Item = &DriverParams> {
        self.others.iter().map(idm::Driver::params)
    }

    /// The driver of vehicle `i` (0 = ego: the normal driver under its ACC setpoint, with the
    /// ACC's `d0` of `params`). An index past the end gives the same, so a query can never panic.
    pub fn driver(&self, scene: &Scene, i: usize, params: &Params) -> DriverParams {
        *self.idm(scene, i, params).params()
    }

    /// [`Self::driver`] as the IDM evaluates it.
    pub fn idm(&self, scene: &Scene, i: usize, params: &Params) -> idm::Driver {
        match self.surrounding(i) {
            Some(d) => *d,
            None => self.ego_idm(scene, params),
        }
    }

    /// The driver of vehicle `i` if it is a surrounding vehicle (`i ≥ 1`, not past the end).
    #[inline]
    pub(crate) fn surrounding(&self, i: usize) -> Option<&idm::Driver> {
        // `i − 1` wraps for the ego past any end ([`Scene::vehicle`]).
        self.others.get(i.wrapping_sub(1))
    }

    /// The ego's driver under the ACC setpoint of `scene`.
    #[inline]
    pub(crate) fn ego_idm(&self, scene: &Scene, params: &Params) -> idm::Driver {
        self.ego
            .with_setpoint(scene.acc.v_set, scene.acc.t_set, params.acc_d0)
    }

    /// Checks every driver, and that there is one per surrounding vehicle of `scene`.
    pub fn validate(&self, scene: &Scene) -> Result<(), Error> {
        if self.others.len() != scene.others.len() {
            return Err(Error::DriverCountMismatch);
        }
        self.iter().try_for_each(DriverParams::validate)
    }
}

#[cfg(test)]
mod tests {
    /// `clone_from` in place gives the scene `clone` gives, into a longer or a shorter one.
    #[test]
    fn clone_from_is_clone() {
        let car = |x: f32| VehicleState::in_lane(x, 20.0, 1);
        let long = Scene::new(
            car(0.0),
            AccState::NORMAL,
            &[car(30.0), car(-40.0), car(80.0)],
        )
        .unwrap();
        let mut short = Scene::new(car(5.0), AccState::NORMAL, &[car(50.0)]).unwrap();
        short.terminal = true;
        let (mut a, mut b) = (short.clone(), long.clone());
        a.clone_from(&long);
        b.clone_from(&short);
        assert_eq!((a, b), (long, short));
    }

    /// The walk over a precomputed order finds exactly the neighbour the scan finds, for every
    /// vehicle, lane, skip and direction — ties in `x` included.
    #[test]
    fn ordered_queries_equal_the_scan() {
        let p = Params::default();
        let mut rng = crate::rng::Rng::from_seed(42);
        for _ in 0..300 {
            let n = rng.below(21) as usize;
            let car = |rng: &mut crate::rng::Rng| VehicleState {
                // Coarse positions, so equal x (ties broken by index) are common.
                x: (rng.below(40) as f32 - 20.0) * 5.0,
                v: 20.0,
                half_lane: rng.below(7) as u8,
                lane_change: 0,
            };
            let ego = car(&mut rng);
            let others: heapless::Vec<VehicleState, N_MAX> =
                (0..n).map(|_| car(&mut rng)).collect();
            let mut s = Scene::new(ego, AccState::NORMAL, &others).unwrap();
            let mut order = Order::of(&s);
            // Lateral moves after the order was taken, recorded as the model records them.
            for i in 0..s.len() {
                let v = *s.vehicle(i);
                if rng.below(3) == 0 && v.half_lane > 0 && v.half_lane < MAX_HALF_LANE {
                    s.vehicle_mut(i).half_lane = v.half_lane + 1 - 2 * (rng.below(2) as u8);
                    order.moved_laterally(i, s.vehicle(i));
                }
            }
            let s = s;
            let walk = Ordered {
                scene: &s,
                order: &order,
            };
            for r in 0..s.len() {
                for lane in 0..LANES {
                    for skip in [None, Some(0), Some(1), Some(n / 2 + 1), Some(N_MAX + 5)] {
                        for ahead in [true, false] {
                            assert_eq!(
                                walk.nearest_in_lane(r, lane, skip, &p, ahead),
                                LaneQueries::nearest_in_lane(&s, r, lane, skip, &p, ahead),
                                "r {r} lane {lane} skip {skip:?} ahead {ahead}"
                            );
                        }
                    }
                }
                assert_eq!(walk.leader(r, &p), s.leader(r, &p));
            }
        }
    }

    use super::*;

    fn scene(others: &[VehicleState]) -> Scene {
        Scene::new(
            VehicleState::in_lane(0.0, 20.0, 1),
            AccState::NORMAL,
            others,
        )
        .unwrap()
    }

    #[test]
    fn between_lanes_counts_in_both() {
        let p = Params::default();
        let mid = VehicleState {
            x: 30.0,
            v: 20.0,
            half_lane: 3,
            lane_change: 1,
        };
        let s = scene(&[mid, VehicleState::in_lane(50.0, 20.0, 1)]);
        assert_eq!(mid.lanes(), (1, 2));
        // The car between lanes 1 and 2 is the ego's leader, nearer than the one in lane 1.
        let l = s.leader(0, &p).unwrap();
        assert_eq!(l.index, 1);
        assert!((l.gap - (30.0 - 8.4)).abs() < 1e-5);
        // …and it is also the nearest vehicle in lane 2 ahead of the ego.
        assert_eq!(s.leader_in_lane(0, 2, None, &p).unwrap().index, 1);
        // Skipping it, lane 1's leader is the far car.
        assert_eq!(s.leader_in_lane(0, 1, Some(1), &p).unwrap().index, 2);
        assert!(s.follower_in_lane(0, 1, None, &p).is_none());
        assert_eq!(s.follower_in_lane(2, 1, None, &p).unwrap().index, 1);
    }

    #[test]
    fn overlap_and_validation() {
        let p = Params::default();
        let s = scene(&[VehicleState::in_lane(8.0, 20.0, 1)]);
        assert!(s.ego_collides(&p));
        let s = scene(&[VehicleState::in_lane(8.5, 20.0, 1)]);
        assert!(!s.any_collision(&p));
        assert!(s.validate(&p).is_ok());
        let mut bad = s.clone();
        bad.ego.v = f32::NAN;
        assert_eq!(bad.validate(&p), Err(Error::NonFinite(Quantity::Speed)));
        let mut bad = s.clone();
        bad.others[0].half_lane = 7;
        assert_eq!(bad.validate(&p), Err(Error::OutOfRange(Quantity::Lane)));
        let mut bad = s.clone();
        bad.others[0].lane_change = 1;
        assert_eq!(
            bad.validate(&p),
            Err(Error::OutOfRange(Quantity::LaneChangeDirection))
        );
        let mut bad = s;
        bad.acc.t_set = 3.0;
        assert_eq!(
            bad.validate(&p),
            Err(Error::OutOfRange(Quantity::SetTimeGap))
        );
        let many = [VehicleState::in_lane(0.0, 1.0, 0); N_MAX + 1];
        assert_eq!(
            Scene::new(VehicleState::in_lane(0.0, 0.0, 0), AccState::NORMAL, &many),
            Err(Error::TooManyVehicles)
        );
    }

    #[test]
    fn out_of_range_index_never_panics() {
        let s = scene(&[]);
        assert_eq!(s.vehicle(99), &s.ego);
        let d = Drivers::default();
        assert_eq!(
            d.driver(&s, 5, &Params::default()).a,
            DriverParams::NORMAL.a
        );
        assert_eq!(d.validate(&s), Ok(()));
    }
}
