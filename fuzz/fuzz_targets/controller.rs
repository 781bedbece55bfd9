//! observe / decide / reseed / configure sequences on the deployed controller, run twice on two
//! controllers and compared bit for bit: no input panics, and the same inputs give the same bits.
#![no_main]

use libfuzzer_sys::arbitrary::{self, Arbitrary};
use libfuzzer_sys::fuzz_target;
use zerodrive_core::belief::ParticleFilter;
use zerodrive_core::controller::{Controller, EvaluatorKind, Setup};
use zerodrive_core::observation::{Observation, ObservedVehicle};
use zerodrive_core::search::{Budget, Clock, Decision, Node, SearchConfig};
use zerodrive_core::{AccState, Case, Error, Scene, VehicleState};

/// A car in plausible units most of the time (so the filter and the search are reached), raw
/// floats otherwise (so validation is exercised).
#[derive(Arbitrary, Debug, Clone)]
enum Car {
    Plausible {
        id: u8,
        dx_dm: i16,
        half_lane: u8,
        v_dm: u8,
        vy: i8,
    },
    Raw {
        id: u8,
        x: f32,
        y: f32,
        vx: f32,
        vy: f32,
    },
}

#[derive(Arbitrary, Debug, Clone)]
enum Op {
    Configure {
        exit: bool,
        network: u8,
        standard: bool,
        seed: u64,
    },
    Reseed(u64),
    Observe {
        ego_x_m: u16,
        ego_v_dm: u8,
        half_lane: u8,
        lane_change: i8,
        v_set: u8,
        t_set: u8,
        cars: Vec<Car>,
        sequence: Option<u8>,
    },
    Decide {
        iterations: u16,
        deadline: Option<u8>,
    },
}

type Small = Controller<[Node<Scene>; 48], ParticleFilter<12>>;

/// A clock that advances one tick per reading.
struct Ticks(core::cell::Cell<u64>);
impl Clock for Ticks {
    fn now(&self) -> u64 {
        self.0.set(self.0.get() + 1);
        self.0.get()
    }
}

fn run(ops: &[Op]) -> Vec<Result<(Decision, u32), Error>> {
    let mut c = Box::new(Small::new());
    let mut out = Vec::new();
    for op in ops {
        match op {
            Op::Configure {
                exit,
                network,
                standard,
                seed,
            } => {
                let case = if *exit { Case::Exit } else { Case::Continuous };
                let network = match network % 3 {
                    0 => EvaluatorKind::BakedI8,
                    1 => EvaluatorKind::BakedF32,
                    _ => EvaluatorKind::Uniform,
                };
                let search = if *standard {
                    SearchConfig::STANDARD_MCTS
                } else {
                    SearchConfig::MCTS_NN
                };
                let _ = c.configure(Setup {
                    network,
                    search,
                    ..Setup::deployed(case, *seed)
                });
            }
            Op::Reseed(s) => {
                let _ = c.reseed(*s);
            }
            Op::Observe {
                ego_x_m,
                ego_v_dm,
                half_lane,
                lane_change,
                v_set,
                t_set,
                cars,
                sequence,
            } => {
                let ego_x = *ego_x_m as f32;
                let vehicles: Vec<ObservedVehicle> = cars
                    .iter()
                    .take(24)
                    .map(|c| match *c {
                        Car::Plausible {
                            id,
                            dx_dm,
                            half_lane,
                            v_dm,
                            vy,
                        } => ObservedVehicle {
                            id: id as u32,
                            x: ego_x + dx_dm as f32 / 100.0,
                            y: (half_lane % 8) as f32 * 0.5,
                            vx: v_dm as f32 / 7.0,
                            vy: (vy % 2) as f32 * 0.5 / 0.75,
                        },
                        Car::Raw { id, x, y, vx, vy } => ObservedVehicle {
                            id: id as u32,
                            x,
                            y,
                            vx,
                            vy,
                        },
                    })
                    .collect();
                let ego = VehicleState {
                    x: ego_x,
                    v: *ego_v_dm as f32 / 7.0,
                    half_lane: *half_lane % 8,
                    lane_change: *lane_change % 2,
                };
                let acc = AccState {
                    v_set: 15.0 + (*v_set % 6) as f32 * 2.0,
                    t_set: 0.5 + (*t_set % 3) as f32,
                };
                if let Ok(o) = Observation::new(ego, acc, &vehicles) {
                    let o = match sequence {
                        Some(n) => o.with_sequence(*n as u32),
                        None => o,
                    };
                    let _ = c.observe(&o);
                }
            }
            Op::Decide {
                iterations,
                deadline,
            } => {
                let n = (*iterations % 60) as u32;
                let budget = match deadline {
                    Some(d) => Budget::iterations_until(n, *d as u64),
                    None => Budget::iterations(n),
                };
                let r = c.decide(budget, &Ticks(core::cell::Cell::new(0)));
                out.push(r.map(|d| (d, d.root_value.to_bits())));
            }
        }
    }
    out
}

fuzz_target!(|ops: Vec<Op>| {
    let ops = &ops[..ops.len().min(24)];
    let (a, b) = (run(ops), run(ops));
    assert_eq!(a, b, "same inputs, different decisions");
    for d in a.iter().flatten() {
        assert!(d.0.root_value.is_finite() && d.0.policy.iter().all(|p| p.is_finite()));
    }
});
