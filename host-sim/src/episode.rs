//! Initial states (MODEL.md §3) and the episode runner.
//!
//! An initial state starts with only the ego on the road at `v_x,0` and runs `n_init` steps with
//! the ego on IDM (normal driver, no lane changes). Each step one random driver is drawn from the
//! copula; it is put `insert_distance` behind the ego if its set speed is above the ego's speed,
//! else as far ahead, in the lane with the largest clearance to any other vehicle (ties broken at
//! random), at its own set speed — unless its gap to its leader is below its `d*`, or its
//! follower's gap to it is below the follower's `d*`. At most `N_max` vehicles are added. Then the
//! ego's driver state is reset to normal and every `x` is shifted so that the ego is at 0.

use zerodrive_core::action::Action;
use zerodrive_core::idm::desired_gap;
use zerodrive_core::scene::{AccState, Drivers, LANES, N_MAX, Scene, VehicleState};
use zerodrive_core::{Case, DriverParams, DriverSampler, Error, GenerativeModel, Params, Rng};

use crate::agents::{Agent, AgentInput};
use crate::seeds::{self, Stream};

/// Builds the initial state of the episode with seed `episode_seed`, by the warm-up of
/// `params.preset`: the paper text's (above) or the authors' ([`authors_initial_state`]).
pub fn initial_state(case: Case, params: &Params, episode_seed: u64) -> (Scene, Drivers) {
    if params.authors() {
        return authors_initial_state(case, params, episode_seed);
    }
    let (mut rng, mut scene, sampler) = warm_up_start(case, params, episode_seed);
    let mut drivers = Drivers::default();
    // The warm-up has no exit: it must never become terminal. The callers hold a validated
    // model, so these constructors only fall back to the paper's values on invalid `params`.
    let model = GenerativeModel::new(*params, Case::Continuous)
        .unwrap_or_else(|_| GenerativeModel::paper(Case::Continuous));
    for _ in 0..params.n_init {
        if scene.others.len() < N_MAX {
            let driver = sampler.sample(&mut rng);
            try_insert(&mut scene, &mut drivers, driver, params, &mut rng);
        }
        model.step_unchecked(&mut scene, &drivers, Action::Keep, &mut rng);
    }
    let x0 = scene.ego.x;
    scene.ego.x = 0.0;
    for car in scene.others.iter_mut() {
        car.x -= x0;
    }
    scene.acc = AccState::NORMAL;
    (scene, drivers)
}

/// What both warm-ups start from: the episode's initial stream (its first draw picks the
/// continuous case's lane), the ego alone at `v_x,0` under the normal setpoint, and the copula.
fn warm_up_start(case: Case, params: &Params, episode_seed: u64) -> (Rng, Scene, DriverSampler) {
    let mut rng = seeds::rng(episode_seed, Stream::Initial);
    let lane = match case {
        Case::Continuous => rng.below(LANES as u32) as u8,
        Case::Exit => LANES - 1,
    };
    let scene = Scene {
        ego: VehicleState::in_lane(0.0, params.ego_initial_speed, lane),
        acc: AccState::NORMAL,
        others: Default::default(),
        terminal: false,
    };
    // The callers hold a validated model, so this only falls back on invalid `params`.
    let sampler = DriverSampler::new(
        params.copula_rho,
        DriverParams::TIMID,
        DriverParams::AGGRESSIVE,
    )
    .unwrap_or_else(|_| DriverSampler::paper());
    (rng, scene, sampler)
}

/// Vehicles of the authors' road besides the ego (`parameters.jl`: `nb_cars = 20` with the ego).
pub const AUTHORS_CARS: usize = 19;

/// The authors' initial state (`relax.jl`, `relaxed_initial_state`, and the car generation at the
/// end of `no_crash_model.jl`'s `generate_s`, with `p_appear = 1`, `vel_sigma = 0.5`): the ego
/// starts alone at `v_x,0` (25 m/s) in its lane and drives the normal IDM without lane changes for
/// `n_init` steps (150 continuous, 250 exit). After each step, cars more than
/// `insert_distance` (300 m) ahead or behind the ego are deleted, and so are slower-than-ego cars
/// more than 270 m behind; then, if fewer than [`AUTHORS_CARS`] remain, one car is generated: a
/// driver from the copula, redrawn while its `v_set` exceeds the ego's speed with probability 0.6
/// each time; speed `v_set + 0.5·N(0, 1)`; put 300 m behind the ego if faster than the ego (and
/// then only with probability 0.5), else 300 m ahead; in the lane whose clearance minus the `d*`
/// of the pair it would form is largest (the lowest such lane), and only if that margin is
/// positive. The ACC then starts from [`Params::initial_acc`] and every `x` is shifted so that the
/// ego is at 0.
pub fn authors_initial_state(case: Case, params: &Params, episode_seed: u64) -> (Scene, Drivers) {
    let (mut rng, mut scene, sampler) = warm_up_start(case, params, episode_seed);
    let mut drivers = Drivers::default();
    // The warm-up ego is the normal driver (`relax.jl`: `BehaviorSolver(NORMAL, …)`).
    let warm_up_params = Params {
        acc_d0: DriverParams::NORMAL.d0,
        ..*params
    };
    let model = GenerativeModel::new(warm_up_params, Case::Continuous)
        .unwrap_or_else(|_| GenerativeModel::paper(Case::Continuous));
    for _ in 0..params.n_init {
        model.step_unchecked(&mut scene, &drivers, Action::Keep, &mut rng);
        authors_delete_far_cars(&mut scene, &mut drivers, params);
        if scene.others.len() < AUTHORS_CARS {
            authors_generate_car(
                &mut scene,
                &mut drivers,
                &sampler,
                &warm_up_params,
                &mut rng,
            );
        }
    }
    let x0 = scene.ego.x;
    scene.ego.x = 0.0;
    for car in scene.others.iter_mut() {
        car.x -= x0;
    }
    scene.acc = params.initial_acc();
    (scene, drivers)
}

/// The authors' deletion rule of the warm-up (`generate_s` with `fix_number_cars = false`).
fn authors_delete_far_cars(scene: &mut Scene, drivers: &mut Drivers, params: &Params) {
    let (ego_x, ego_v, range) = (scene.ego.x, scene.ego.v, params.insert_distance);
    let mut k = 0;
    while k < scene.others.len() {
        let car = scene.others[k];
        let rel = car.x - ego_x;
        if rel < -range || rel >= range || (rel < -range + 30.0 && car.v < ego_v) {
            scene.others.remove(k);
            drivers.remove(k);
        } else {
            k += 1;
        }
    }
}

/// One car generation of the authors' warm-up ([`authors_initial_state`]).
fn authors_generate_car(
    scene: &mut Scene,
    drivers: &mut Drivers,
    sampler: &DriverSampler,
    params: &Params,
    rng: &mut Rng,
) {
    let ego_v = scene.ego.v;
    let mut driver = sampler.sample(rng);
    // "Reducing number of fast vehicles": a faster driver is kept with probability 0.4 per draw.
    while driver.v_set > ego_v && rng.uniform() > 0.4 {
        driver = sampler.sample(rng);
    }
    let v = (driver.v_set + 0.5 * rng.normal()).max(0.0);
    let behind = v > ego_v;
    let x = if behind {
        scene.ego.x - params.insert_distance
    } else {
        scene.ego.x + params.insert_distance
    };
    // Per lane: the clearance from the insertion point to the nearest vehicle (bumper to bumper,
    // one car length as the authors take it), minus the d* of the pair the new car would form.
    let mut margin = [f32::INFINITY; LANES as usize];
    for (lane, m) in margin.iter_mut().enumerate() {
        let nearest = (0..scene.len())
            .filter(|&i| scene.vehicle(i).occupies(lane as u8))
            .min_by(|&i, &j| {
                let (a, b) = (scene.vehicle(i).x, scene.vehicle(j).x);
                if behind {
                    a.total_cmp(&b)
                } else {
                    b.total_cmp(&a)
                }
            });
        if let Some(i) = nearest {
            let other = scene.vehicle(i);
            let clearance = (other.x - x).abs() - params.car_length;
            let d_star = if behind {
                desired_gap(&driver, v, other.v)
            } else {
                desired_gap(&drivers.driver(scene, i, params), other.v, v)
            };
            *m = clearance - d_star;
        }
    }
    let (mut lane, mut best) = (0u8, margin[0]);
    for (l, &m) in margin.iter().enumerate().skip(1) {
        if m > best {
            (lane, best) = (l as u8, m);
        }
    }
    if best <= 0.0 || (behind && rng.uniform() <= 0.5) {
        return;
    }
    let car = VehicleState::in_lane(x, v, lane);
    if scene.others.push(car).is_ok() && drivers.push(driver).is_err() {
        scene.others.pop();
    }
}

/// One insertion attempt of the warm-up; returns whether the vehicle was added.
fn try_insert(
    scene: &mut Scene,
    drivers: &mut Drivers,
    driver: DriverParams,
    params: &Params,
    rng: &mut Rng,
) -> bool {
    let v = driver.v_set;
    let x = if v > scene.ego.v {
        scene.ego.x - params.insert_distance
    } else {
        scene.ego.x + params.insert_distance
    };
    // Clearance of each lane: distance from x to the nearest vehicle in it (infinite if none).
    let mut clearance = [f32::INFINITY; LANES as usize];
    for (lane, c) in clearance.iter_mut().enumerate() {
        for i in 0..scene.len() {
            let other = scene.vehicle(i);
            if other.occupies(lane as u8) {
                *c = c.min((other.x - x).abs());
            }
        }
    }
    let best = clearance.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let candidates: Vec<u8> = (0..LANES)
        .filter(|&l| clearance[l as usize] == best)
        .collect();
    let lane = candidates[rng.below(candidates.len() as u32) as usize];

    let car = VehicleState::in_lane(x, v, lane);
    if scene.others.push(car).is_err() || drivers.push(driver).is_err() {
        return false;
    }
    let me = scene.len() - 1;
    let leader_ok = scene
        .leader_in_lane(me, lane, None, params)
        .is_none_or(|l| l.gap >= desired_gap(&driver, v, l.v));
    let follower_ok = scene
        .follower_in_lane(me, lane, None, params)
        .is_none_or(|f| {
            let fd = drivers.driver(scene, f.index, params);
            f.gap >= desired_gap(&fd, f.v, v)
        });
    if leader_ok && follower_ok {
        true
    } else {
        scene.others.pop();
        drivers.pop();
        false
    }
}

/// One step of a recorded episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord {
    /// The action taken.
    pub action: Action,
    /// Ego state after the step.
    pub ego: VehicleState,
    /// Reward of the step.
    pub reward: f32,
}

/// Outcome of one episode.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeResult {
    /// Steps driven.
    pub steps: u32,
    /// Sum of rewards.
    pub total_reward: f64,
    /// Sum over steps of the ego speed after the step (m/s).
    pub speed_sum: f64,
    /// How often each action was taken, by action index.
    pub action_counts: [u32; Action::COUNT],
    /// The ego collided with another vehicle (the episode stops there).
    pub ego_collision: bool,
    /// Some two vehicles overlapped at some step.
    pub any_collision: bool,
    /// The episode ended in a terminal state (exit case: the exit was reached, in any lane).
    pub terminal: bool,
    /// Exit case: the exit was reached in lane 0.
    pub success: bool,
    /// Every step, when recording was asked for.
    pub trace: Vec<StepRecord>,
    /// The state the episode ended in.
    pub final_scene: Scene,
}

impl EpisodeResult {
    /// Mean ego speed over the episode (m/s).
    pub fn mean_speed(&self) -> f64 {
        self.speed_sum / self.steps.max(1) as f64
    }

    /// Mean reward per step.
    pub fn reward_per_step(&self) -> f64 {
        self.total_reward / self.steps.max(1) as f64
    }

    /// Time driven (s).
    pub fn duration_s(&self, params: &Params) -> f64 {
        self.steps as f64 * params.dt as f64
    }
}

/// An agent returned an action that is pruned in the current state: a bug in the agent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentError {
    /// Step at which it happened.
    pub step: u32,
    /// The model's refusal.
    pub error: Error,
}

impl std::fmt::Display for AgentError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "agent error at step {}: {}", self.step, self.error)
    }
}

impl std::error::Error for AgentError {}

/// Runs one episode with seed `episode_seed` from its initial state.
pub fn run_episode(
    model: &GenerativeModel,
    agent: &mut dyn Agent,
    episode_seed: u64,
    record: bool,
) -> Result<EpisodeResult, AgentError> {
    let (scene, drivers) = initial_state(model.case(), model.params(), episode_seed);
    run_from(model, agent, scene, &drivers, episode_seed, record)
}

/// Runs an episode from a given state (scenarios use this).
pub fn run_from(
    model: &GenerativeModel,
    agent: &mut dyn Agent,
    mut scene: Scene,
    drivers: &Drivers,
    episode_seed: u64,
    record: bool,
) -> Result<EpisodeResult, AgentError> {
    let params = model.params();
    let mut traffic = seeds::rng(episode_seed, Stream::Traffic);
    agent.reset(episode_seed);
    let mut out = EpisodeResult {
        steps: 0,
        total_reward: 0.0,
        speed_sum: 0.0,
        action_counts: [0; Action::COUNT],
        ego_collision: false,
        any_collision: false,
        terminal: false,
        success: false,
        trace: Vec::new(),
        final_scene: scene.clone(),
    };
    for step in 0..params.episode_steps {
        let legal = model
            .legal_actions(&scene, drivers)
            .map_err(|error| AgentError { step, error })?;
        let action = agent.act(&AgentInput {
            scene: &scene,
            drivers,
            model,
            legal,
        });
        let t = model
            .step(&mut scene, drivers, action, &mut traffic)
            .map_err(|error| AgentError { step, error })?;
        out.steps += 1;
        out.total_reward += t.reward as f64;
        out.speed_sum += scene.ego.v as f64;
        out.action_counts[action.index()] += 1;
        out.any_collision |= scene.any_collision(params);
        if record {
            out.trace.push(StepRecord {
                action,
                ego: scene.ego,
                reward: t.reward,
            });
        }
        if t.ego_collision {
            out.ego_collision = true;
            break;
        }
        if t.terminal {
            out.terminal = true;
            out.success = scene.ego.half_lane == 0;
            break;
        }
    }
    out.final_scene = scene;
    Ok(out)
}
