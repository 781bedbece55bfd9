//! Scenes for timing and work bounds: steps recorded from simulated episodes, and the constructed
//! worst cases of the embedding — every one of the 20 vehicles in sensor range, lane changes in
//! progress everywhere, and a degenerate belief (observations no particle explains, so every track
//! is reseeded at every step).
//!
//! Each [`TimingCase`] is a short *sequence* of observations of one drive, so the particle filter
//! has tracks with history when the last one arrives, as it would in a control loop; the true
//! scene and drivers at every step come along for the omniscient search and for `G`.

use zerodrive_core::observation::Observation;
use zerodrive_core::scene::{AccState, Drivers, LANES, N_MAX, Scene, VehicleState};
use zerodrive_core::{Action, Case, GenerativeModel, Rng};

use crate::agents::{AgentInput, AgentKind};
use crate::episode::initial_state;
use crate::seeds::{self, Stream, episode_seed};
use crate::sensor;

/// One step of a drive: what the sensor saw and the truth behind it.
#[derive(Clone, Debug)]
pub struct TimingStep {
    /// The observation (input of the particle filter).
    pub observation: Observation,
    /// The true scene.
    pub scene: Scene,
    /// The true drivers.
    pub drivers: Drivers,
}

/// A named sequence of steps.
#[derive(Clone, Debug)]
pub struct TimingCase {
    /// Scene class (`recorded`, `full-sensor-range`, `lane-changes`, `degenerate-belief`).
    pub class: &'static str,
    /// Steps in order.
    pub steps: Vec<TimingStep>,
}

/// Steps recorded from `episodes` IDM/MOBIL episodes of `case` (seed 9000 + episode, a
/// validation seed set), every `stride`-th step kept as its own case with the steps before it.
pub fn recorded(case: Case, episodes: u64, stride: usize) -> Vec<TimingCase> {
    let model = GenerativeModel::paper(case);
    let p = *model.params();
    let mut out = Vec::new();
    for e in 0..episodes {
        let es = episode_seed(9000, e);
        let (mut scene, drivers) = initial_state(case, &p, es);
        let mut traffic = seeds::rng(es, Stream::Traffic);
        let mut agent = AgentKind::IdmMobil.build();
        agent.reset(es);
        let mut steps = Vec::new();
        for _ in 0..p.episode_steps {
            steps.push(TimingStep {
                observation: sensor::observe(&scene, &p),
                scene: scene.clone(),
                drivers: drivers.clone(),
            });
            let Ok(legal) = model.legal_actions(&scene, &drivers) else {
                break;
            };
            let a = agent.act(&AgentInput {
                scene: &scene,
                drivers: &drivers,
                model: &model,
                legal,
            });
            match model.step(&mut scene, &drivers, a, &mut traffic) {
                Ok(t) if !t.terminal && !t.ego_collision => {}
                _ => break,
            }
        }
        for end in (stride.max(1)..=steps.len()).step_by(stride.max(1)) {
            // Keep a short history (the filter's tracks need a few observations).
            let start = end.saturating_sub(5);
            out.push(TimingCase {
                class: "recorded",
                steps: steps[start..end].to_vec(),
            });
        }
    }
    out
}

/// A dense scene: the ego in lane 1 at 22 m/s and all 20 others within ±95 m: five per lane,
/// 38 m apart, staggered by 9 m from lane to lane, the ones in the ego's place left out and two
/// more at the ends of the outer lanes. With `between`, the ego is between lanes 1 and 2 and
/// every second car farther than 30 m from it is between lanes too, moving left or right.
fn dense_scene(between: bool) -> (Scene, Drivers) {
    let mut ego = VehicleState::in_lane(0.0, 22.0, 1);
    if between {
        ego.half_lane = 3;
        ego.lane_change = 1;
    }
    let mut scene = Scene {
        ego,
        acc: AccState::NORMAL,
        others: Default::default(),
        terminal: false,
    };
    let mut drivers = Drivers::default();
    let mut rng = Rng::from_seed(77);
    let sampler = zerodrive_core::DriverSampler::paper();
    let mut cars = Vec::new();
    for lane in 0..LANES {
        for slot in 0..5 {
            let x = -86.0 + 38.0 * slot as f32 + 9.0 * lane as f32;
            let ego_lane = lane == 1 || (between && lane == 2);
            if ego_lane && slot == 2 {
                continue; // the ego's place
            }
            let mut car = VehicleState::in_lane(x, 21.0 + 0.5 * lane as f32, lane);
            if between
                && (slot + lane as usize).is_multiple_of(2)
                && lane + 1 < LANES
                && x.abs() > 30.0
            {
                car.half_lane += 1;
                car.lane_change = if slot % 2 == 0 { 1 } else { -1 };
            }
            cars.push(car);
        }
    }
    cars.push(VehicleState::in_lane(95.0, 20.0, 0));
    cars.push(VehicleState::in_lane(-95.0, 23.0, LANES - 1));
    for car in cars.into_iter().take(N_MAX) {
        let _ = scene.others.push(car);
        let _ = drivers.push(sampler.sample(&mut rng));
    }
    (scene, drivers)
}

/// `len` steps of a drive from `scene`, the ego keeping its ACC (or its lane change), noise seed 5.
fn drive(case: Case, scene: Scene, drivers: Drivers, len: usize) -> Vec<TimingStep> {
    let model = GenerativeModel::paper(case);
    let p = *model.params();
    let mut scene = scene;
    let mut rng = Rng::from_seed(5);
    let mut steps = Vec::new();
    for _ in 0..len {
        steps.push(TimingStep {
            observation: sensor::observe(&scene, &p),
            scene: scene.clone(),
            drivers: drivers.clone(),
        });
        let legal = model.legal_actions(&scene, &drivers).unwrap_or_default();
        let a = if legal.contains(Action::Keep) {
            Action::Keep
        } else {
            legal.iter().next().unwrap_or(Action::Keep)
        };
        model.step_unchecked(&mut scene, &drivers, a, &mut rng);
    }
    steps
}

/// The constructed worst cases for `case`.
pub fn constructed(case: Case) -> Vec<TimingCase> {
    let (dense, d1) = dense_scene(false);
    let (changing, d2) = dense_scene(true);
    let mut degenerate = drive(case, dense.clone(), d1.clone(), 4);
    // Observed speeds jump by ±9 m/s each step: no particle predicts that, every track reseeds.
    for (k, s) in degenerate.iter_mut().enumerate() {
        for v in s.observation.vehicles.iter_mut() {
            v.vx = if (k + v.id as usize).is_multiple_of(2) {
                28.0
            } else {
                10.0
            };
        }
    }
    vec![
        TimingCase {
            class: "full-sensor-range",
            steps: drive(case, dense, d1, 4),
        },
        TimingCase {
            class: "lane-changes",
            // One step only: after it the lane changes have completed.
            steps: drive(case, changing, d2, 1),
        },
        TimingCase {
            class: "degenerate-belief",
            steps: degenerate,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructed_cases_are_valid_and_as_described() {
        let model = GenerativeModel::paper(Case::Exit);
        let p = model.params();
        for c in constructed(Case::Exit) {
            let last = c.steps.last().unwrap();
            model.validate(&last.scene, &last.drivers).unwrap();
            last.observation.to_scene(p).unwrap();
            assert!(!last.scene.any_collision(p), "{}", c.class);
            if c.class == "full-sensor-range" {
                assert_eq!(last.observation.vehicles.len(), N_MAX, "{}", c.class);
            }
            if c.class == "lane-changes" {
                let moving = last
                    .scene
                    .others
                    .iter()
                    .filter(|v| v.lane_change != 0)
                    .count();
                assert!(last.scene.ego.lane_change != 0 && moving >= 6, "{moving}");
            }
        }
    }
}
