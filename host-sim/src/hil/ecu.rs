//! The planner as an ECU sees it, and `zerodrive ecu`: the same planner behind a framed byte link
//! on stdin/stdout — the shape of a hardware-in-the-loop bench connection.
//!
//! The link uses the log's framing (length, CRC-32, postcard payload; [`super::log`]): the bench
//! sends [`Request`]s, the ECU answers each with one [`Response`]. The first request configures
//! the planner from a log header; `Reset` starts an episode with a planner seed; `Step` carries
//! one observation and is answered with the decision.

use crate::Result;
use std::io::{BufReader, BufWriter, Read, Write};

use serde::{Deserialize, Serialize};
use zerodrive_core::controller::{EvaluatorKind, Setup};
use zerodrive_core::search::{Budget, NoClock, SearchConfig};
use zerodrive_core::{Case, GenerativeModel};

use super::log::{
    LogError, LogHeader, LoggedDecision, LoggedEgo, LoggedVehicle, read_frame, write_frame,
};
use crate::agents::{NodeKind, Unit, with_unit};

/// A bench → ECU message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// Build the planner of this configuration.
    Configure(LogHeader),
    /// Forget everything; seed the planner.
    Reset(u64),
    /// One observation; answer with the decision.
    Step {
        /// The sensor frame's sequence number (+1 per step; a repeat or step back is refused).
        sequence: u32,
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
    Decision(std::result::Result<LoggedDecision, String>),
    /// The request could not be served (e.g. `Step` before `Configure`).
    Error(String),
}

/// The planner of one configuration: the core's [`zerodrive_core::Controller`] (belief, search
/// and baked network), deciding from observations only — the same unit the C ABI and the
/// Cortex-M firmware run.
pub struct EcuPlanner {
    controller: Unit,
    iterations: u32,
}

impl EcuPlanner {
    /// The controller set-up a log header describes.
    pub fn setup(h: &LogHeader) -> Result<Setup> {
        let case = match h.case.as_str() {
            "continuous" => Case::Continuous,
            "exit" => Case::Exit,
            c => return Err(format!("unknown case {c:?}").into()),
        };
        let (search, network) = match (h.agent.as_str(), h.net.as_str()) {
            ("mcts", _) => (SearchConfig::STANDARD_MCTS, EvaluatorKind::Uniform),
            ("mcts-nn", "i8") => (SearchConfig::MCTS_NN, EvaluatorKind::BakedI8),
            ("mcts-nn", "f32") => (SearchConfig::MCTS_NN, EvaluatorKind::BakedF32),
            (a, n) => return Err(format!("no planner for agent {a:?} with net {n:?}").into()),
        };
        let preset = zerodrive_core::Preset::from_name(&h.model)
            .ok_or_else(|| format!("unknown model {:?} (authors or paper-text)", h.model))?;
        Ok(Setup {
            model: GenerativeModel::preset(preset, case),
            network,
            search,
            seed: 0,
        })
    }

    /// The planner a log header describes.
    pub fn new(h: &LogHeader) -> Result<Self> {
        let setup = Self::setup(h)?;
        if h.iterations == 0 {
            return Err("iterations must be at least 1".into());
        }
        let nodes = match h.nodes.as_str() {
            "exact" => NodeKind::Exact,
            "compact" => NodeKind::Compact,
            n => return Err(format!("unknown node kind {n:?} (exact or compact)").into()),
        };
        let controller = Unit::new(nodes, setup, h.iterations)?;
        Ok(Self {
            controller,
            iterations: h.iterations,
        })
    }

    /// Forgets everything and seeds the planner (start of an episode).
    pub fn reset(&mut self, seed: u64) {
        // Configured in `new`, so reseeding cannot fail.
        let _ = with_unit!(&mut self.controller, c => c.reseed(seed));
    }

    /// One control step: belief update with observation number `sequence`, then the decision.
    pub fn step(
        &mut self,
        sequence: u32,
        ego: &LoggedEgo,
        vehicles: &[LoggedVehicle],
    ) -> Result<LoggedDecision> {
        let obs = super::log::observation(ego, vehicles)?.with_sequence(sequence);
        let budget = Budget::iterations(self.iterations);
        let d = with_unit!(&mut self.controller, c => {
            c.observe(&obs)?;
            c.decide(budget, &NoClock)?
        });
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
                Err(e) => Response::Error(e.to_string()),
            },
            Request::Reset(seed) => match planner.as_mut() {
                Some(p) => {
                    p.reset(seed);
                    Response::Ready
                }
                None => Response::Error("Reset before Configure".into()),
            },
            Request::Step {
                sequence,
                ego,
                vehicles,
            } => match planner.as_mut() {
                Some(p) => {
                    Response::Decision(p.step(sequence, &ego, &vehicles).map_err(|e| e.to_string()))
                }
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
