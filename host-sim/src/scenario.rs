//! The paper's two hand-built situations where planning matters, as runnable scenarios.
//!
//! - **double-lane-change** (paper Fig. "planning is necessary"): the ego truck in lane 0 at
//!   19.4 m/s, 30 m behind a timid car (lane 0) and 22 m behind another (lane 1), both at their
//!   set speed 19.4 m/s; lanes 2 and 3 are free. MOBIL sees a loss in lane 1 (its leader is 8 m
//!   closer), so IDM/MOBIL stays stuck; the way past is two lane changes left, through lane 1
//!   into lane 2. Run for 15 s (20 steps); solved when the ego's rear is ahead of both cars.
//! - **exit-special** (paper Fig. "plan far ahead"): the ego in the leftmost lane, 300 m before the
//!   exit, at 21 m/s; six cars in lanes 0–2, all at 21 m/s with `v_set = 21`, three with timid and
//!   three with aggressive parameters otherwise. They ride abreast of and just ahead of the ego, so
//!   speeding up (what IDM/MOBIL does) leaves no time to get in front of them and across; slowing
//!   down and moving right behind them reaches the exit.
//!
//! How the positions were chosen and checked (traffic seeds 100–161, never the test's 0–7): a
//! grid over the ego's speed (19.4/22/25 m/s), the lane-0 car's distance (30–60 m) and the lane-1
//! car's offset (4/8 m) with IDM/MOBIL and MCTS at n = 400 (seeds 100–107); then lane-0 distances
//! of 30, 34 and 38 m at n = 2000: IDM/MOBIL solved 0 of 62 seeds at each, MCTS 18, 14 and 12 of
//! 24 — closer is better for MCTS, and the offset does not make IDM/MOBIL more stuck. The speed
//! noise can still let the two slow cars drift apart by metres within 15 s and open lane 1, so a
//! single run proves little: `zerodrive scenario` runs several seeds and reports the rate. For
//! exit-special, IDM/MOBIL and exit-IDM missed the exit on every seed tried, and a scripted
//! "slow down, then right" ego solved 4 of 5. `tests/tests/scenarios.rs` asserts both on seeds 0–7.

use zerodrive_core::scene::{AccState, Drivers, Scene, VehicleState};
use zerodrive_core::{Case, DriverParams, Error, GenerativeModel, Params, Preset};

use crate::agents::Agent;
use crate::episode::{AgentError, EpisodeResult, run_from};

/// The scenarios the CLI knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum ScenarioKind {
    /// Two slow timid cars side by side ahead: overtake with two lane changes left.
    DoubleLaneChange,
    /// Leftmost lane, 300 m before the exit, six cars alongside: slow down, then go right.
    ExitSpecial,
}

/// A scenario: a case, an initial state with its drivers, and how long to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Which scenario.
    pub kind: ScenarioKind,
    /// The model (its `episode_steps` is the scenario's length).
    pub model: GenerativeModel,
    /// Initial state.
    pub scene: Scene,
    /// Drivers of the surrounding cars.
    pub drivers: Drivers,
}

/// What a scenario run achieved.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioOutcome {
    /// The episode.
    pub result: EpisodeResult,
    /// double-lane-change: the ego's rear is ahead of both slow cars' fronts at the end.
    /// exit-special: the exit was reached in lane 0.
    pub solved: bool,
}

impl ScenarioKind {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::DoubleLaneChange => "double-lane-change",
            ScenarioKind::ExitSpecial => "exit-special",
        }
    }

    /// Builds the scenario on the `paper-text` model.
    pub fn build(self) -> Result<Scenario, Error> {
        self.build_with(Preset::PaperText)
    }

    /// Builds the scenario on the model of `preset` (the same vehicles and drivers; the ACC
    /// starts from the setpoint of a normal driver either way, as the paper's scenarios do).
    pub fn build_with(self, preset: Preset) -> Result<Scenario, Error> {
        let timid = DriverParams::TIMID;
        match self {
            ScenarioKind::DoubleLaneChange => {
                let v = timid.v_set;
                let ego = VehicleState::in_lane(0.0, v, 0);
                let others = [
                    VehicleState::in_lane(30.0, v, 0),
                    VehicleState::in_lane(22.0, v, 1),
                ];
                let params = Params {
                    episode_steps: 20,
                    ..Params::preset(preset, Case::Continuous)
                };
                Ok(Scenario {
                    kind: self,
                    model: GenerativeModel::new(params, Case::Continuous)?,
                    scene: Scene::new(ego, AccState::NORMAL, &others)?,
                    drivers: Drivers::new(&[timid, timid])?,
                })
            }
            ScenarioKind::ExitSpecial => {
                let params = Params::preset(preset, Case::Exit);
                let v = 21.0;
                let x0 = params.x_exit - 300.0;
                let ego = VehicleState::in_lane(x0, v, 3);
                let with_v_set = |d: DriverParams| DriverParams { v_set: v, ..d };
                let (t, a) = (with_v_set(timid), with_v_set(DriverParams::AGGRESSIVE));
                // Per lane a front (aggressive) and a rear (timid) car, staggered across lanes.
                let cars = [
                    (VehicleState::in_lane(x0 + 42.0, v, 2), a),
                    (VehicleState::in_lane(x0 + 2.0, v, 2), t),
                    (VehicleState::in_lane(x0 + 52.0, v, 1), a),
                    (VehicleState::in_lane(x0 + 12.0, v, 1), t),
                    (VehicleState::in_lane(x0 + 62.0, v, 0), a),
                    (VehicleState::in_lane(x0 + 22.0, v, 0), t),
                ];
                let others: Vec<VehicleState> = cars.iter().map(|c| c.0).collect();
                let drivers: Vec<DriverParams> = cars.iter().map(|c| c.1).collect();
                Ok(Scenario {
                    kind: self,
                    model: GenerativeModel::new(params, Case::Exit)?,
                    scene: Scene::new(ego, AccState::NORMAL, &others)?,
                    drivers: Drivers::new(&drivers)?,
                })
            }
        }
    }
}

impl Scenario {
    /// Runs the scenario with `agent`; `seed` drives the traffic noise (and the agent's stream).
    pub fn run(&self, agent: &mut dyn Agent, seed: u64) -> Result<ScenarioOutcome, AgentError> {
        let result = run_from(
            &self.model,
            agent,
            self.scene.clone(),
            &self.drivers,
            seed,
            true,
        )?;
        let solved = match self.kind {
            ScenarioKind::DoubleLaneChange => {
                let p = self.model.params();
                let s = &result.final_scene;
                let ego_rear = s.ego.x - 0.5 * p.ego_length;
                s.others.iter().all(|c| ego_rear > c.x + 0.5 * p.car_length)
            }
            ScenarioKind::ExitSpecial => result.success,
        };
        Ok(ScenarioOutcome { result, solved })
    }
}
