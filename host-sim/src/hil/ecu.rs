//! The planner as an ECU sees it, and `zerodrive ecu`: the same planner behind a framed byte link
//! on stdin/stdout — the shape of a hardware-in-the-loop bench connection.
//!
//! The link uses the log's framing (length, CRC-32, postcard payload; [`super::log`]): the bench
//! sends [`Request`]s, the ECU answers each with one [`Response`]. The first request configures
//! the planner from a log header; `Reset` starts an episode with a planner seed; `Step` carries
//! one observation and is answered with the decision.

use std::io::{BufReader, BufWriter, Read, Write};

use serde::{Deserialize, Serialize};
use zerodrive_core::network::baked;
use zerodrive_core::network::int8::QuantizedNetwork;
use zerodrive_core::search::{Budget, NoClock, SearchConfig, UniformEvaluator};
use zerodrive_core::{Case, GenerativeModel};

use super::log::{
    LogError, LogHeader, LoggedDecision, LoggedEgo, LoggedVehicle, read_frame, write_frame,
};
use crate::agents::{Net, PfPlanner, pf_planner};

/// A bench → ECU message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// Build the planner of this configuration.
    Configure(LogHeader),
    /// Forget everything; seed the planner.
    Reset(u64),
    /// One observation; answer with the decision.
    Step {
        /// Ego state.
        ego: LoggedEgo,
        /// Observed vehicles.
        vehicles: Vec<LoggedVehicle>,
    },
    /// End the session.
    Shutdown,
}

/// An ECU → bench message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Response {
    /// Configured, reset or shut down.
    Ready,
    /// The decision for a `Step`, or the planner's refusal.
    Decision(Result<LoggedDecision, String>),
    /// The request could not be served (e.g. `Step` before `Configure`).
    Error(String),
}

/// The planner of one configuration: belief + search, deciding from observations only.
pub struct EcuPlanner {
    planner: PfPlanner,
    net: Net,
    model: GenerativeModel,
    iterations: u32,
}

impl EcuPlanner {
    /// The planner a log header describes.
    pub fn new(h: &LogHeader) -> Result<Self, String> {
        let case = match h.case.as_str() {
            "continuous" => Case::Continuous,
            "exit" => Case::Exit,
            c => return Err(format!("unknown case {c:?}")),
        };
        if h.iterations == 0 {
            return Err("iterations must be at least 1".into());
        }
        let (config, net) = match (h.agent.as_str(), h.net.as_str()) {
            ("mcts", _) => (
                SearchConfig::STANDARD_MCTS,
                Net::Uniform(UniformEvaluator { value: 0.0 }),
            ),
            ("mcts-nn", "i8") => (
                SearchConfig::MCTS_NN,
                Net::I8(Box::new(QuantizedNetwork::clone(baked::i8_network(case)))),
            ),
            ("mcts-nn", "f32") => (
                SearchConfig::MCTS_NN,
                Net::F32(Box::new(baked::f32_weights(case).clone())),
            ),
            (a, n) => return Err(format!("no planner for agent {a:?} with net {n:?}")),
        };
        let planner = pf_planner(config, h.iterations, 0).map_err(|e| e.to_string())?;
        Ok(Self {
            planner,
            net,
            model: GenerativeModel::paper(case),
            iterations: h.iterations,
        })
    }

    /// Forgets everything and seeds the planner (start of an episode).
    pub fn reset(&mut self, seed: u64) {
        self.planner.reseed_all(seed);
    }

    /// One control step: belief update with the observation, then the decision.
    pub fn step(
        &mut self,
        ego: &LoggedEgo,
        vehicles: &[LoggedVehicle],
    ) -> Result<LoggedDecision, String> {
        let obs = super::log::observation(ego, vehicles).map_err(|e| e.to_string())?;
        self.planner
            .observe(&obs, &self.model)
            .map_err(|e| e.to_string())?;
        let params = *self.model.params();
        let mut ev = self.net.evaluator(&params, self.model.case());
        let d = self
            .planner
            .decide_from_belief(
                &self.model,
                &mut ev,
                Budget::iterations(self.iterations),
                &NoClock,
            )
            .map_err(|e| e.to_string())?;
        Ok(LoggedDecision {
            action: d.action.index() as u8,
            policy: d.policy,
            visits: d.visits,
            root_value: d.root_value,
            iterations: d.iterations,
            nodes_used: d.nodes_used as u32,
        })
    }
}

/// Serves requests from `input` until `Shutdown` or the end of the stream.
pub fn serve<R: Read, W: Write>(input: R, output: W) -> Result<(), LogError> {
    let (mut input, mut output) = (BufReader::new(input), BufWriter::new(output));
    let mut planner: Option<EcuPlanner> = None;
    let mut frame = 0;
    while let Some(req) = read_frame::<_, Request>(&mut input, frame)? {
        frame += 1;
        let resp = match req {
            Request::Configure(h) => match EcuPlanner::new(&h) {
                Ok(p) => {
                    planner = Some(p);
                    Response::Ready
                }
                Err(e) => Response::Error(e),
            },
            Request::Reset(seed) => match planner.as_mut() {
                Some(p) => {
                    p.reset(seed);
                    Response::Ready
                }
                None => Response::Error("Reset before Configure".into()),
            },
            Request::Step { ego, vehicles } => match planner.as_mut() {
                Some(p) => Response::Decision(p.step(&ego, &vehicles)),
                None => Response::Error("Step before Configure".into()),
            },
            Request::Shutdown => {
                write_frame(&mut output, &Response::Ready)?;
                output.flush().map_err(|e| LogError::Io(e.to_string()))?;
                return Ok(());
            }
        };
        write_frame(&mut output, &resp)?;
        output.flush().map_err(|e| LogError::Io(e.to_string()))?;
    }
    Ok(())
}
