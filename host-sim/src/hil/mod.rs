//! Hardware-in-the-loop replay: record a drive, run the planner as a separate "ECU" process, and
//! replay the recording against it, checking every decision bit for bit.
//!
//! - [`log`]: the `.zdlog` format (versioned header; length + CRC-32 per frame; serde + postcard).
//! - [`ecu`]: the planner behind a framed stdin/stdout link (`zerodrive ecu`).
//! - [`record`] / [`replay`]: `zerodrive record` and `zerodrive replay`.
//!
//! The recorded planner is the deployed one — it sees only the sensor's observations and keeps
//! its own particle filter (`--belief pf`) — reseeded at every episode start exactly as the
//! evaluation's search agent is, so a recorded drive is the same drive `zerodrive eval --belief
//! pf` scores. Replay feeds the observations to a fresh planner built from the header and
//! compares each decision (action, π, visits, root value, iterations, nodes) with the recorded
//! one, bit for bit.

pub mod ecu;
pub mod log;

use crate::Result;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use serde::Serialize;
use zerodrive_core::Action;
use zerodrive_core::rng::splitmix64;

use crate::agents::{Agent, AgentInput, fallback_action};
use crate::budget::Spread;
use crate::episode::run_episode;
use crate::seeds::{Stream, episode_seed};
use crate::sensor;
use ecu::{EcuPlanner, Request, Response};
use log::{LogError, LogFrame, LogHeader, read_frame, read_log, write_frame, write_header};

/// The planner seed of an episode: the one the evaluation's search agent uses.
pub fn planner_seed(episode_seed: u64) -> u64 {
    splitmix64(episode_seed ^ Stream::Agent as u64)
}

/// An agent that is an [`EcuPlanner`] fed with the sensor's observations, keeping every frame.
struct Recorder {
    ecu: EcuPlanner,
    frames: Vec<LogFrame>,
    episode: u64,
    step: u32,
    seed: u64,
}

impl Agent for Recorder {
    fn reset(&mut self, episode_seed: u64) {
        self.seed = planner_seed(episode_seed);
        self.ecu.reset(self.seed);
        self.step = 0;
    }

    fn act(&mut self, input: &AgentInput<'_>) -> Action {
        let obs = sensor::observe(input.scene, input.model.params());
        let (ego, vehicles) = LogFrame::of_observation(&obs);
        let t = Instant::now();
        // Frames are numbered by step within the episode (the planner is reseeded at step 0).
        let decision = self
            .ecu
            .step(self.step, &ego, &vehicles)
            .map_err(|e| e.to_string());
        let planner_ns = t.elapsed().as_nanos() as u64;
        let decided = decision
            .as_ref()
            .ok()
            .and_then(|d| Action::from_index(d.action as usize))
            .filter(|a| input.legal.contains(*a));
        // The same fallback as the search agent.
        let applied = decided.unwrap_or_else(|| fallback_action(input.legal));
        self.frames.push(LogFrame {
            episode: self.episode,
            step: self.step,
            planner_seed: self.seed,
            ego,
            vehicles,
            decision,
            applied_action: applied.index() as u8,
            planner_ns,
        });
        self.step += 1;
        applied
    }
}

/// Records `header.episodes` episodes of `header.seed` with the planner `header` describes and
/// writes them to `out`; returns the number of frames.
pub fn record(header: &LogHeader, out: &Path) -> Result<usize> {
    record_with_progress(header, out, false)
}

/// [`record`], with a progress bar over the episodes on stderr when `progress`.
pub fn record_with_progress(header: &LogHeader, out: &Path, progress: bool) -> Result<usize> {
    if header.episodes == 0 {
        return Err("--episodes must be at least 1: a log of no episode checks nothing".into());
    }
    let ecu = EcuPlanner::new(header)?;
    // The drive is simulated on the model the planner plans with.
    let model = EcuPlanner::setup(header)?.model;
    let mut rec = Recorder {
        ecu,
        frames: Vec::new(),
        episode: 0,
        step: 0,
        seed: 0,
    };
    let bar = crate::eval::progress_bar(header.episodes, "episodes", progress);
    bar.set_message("recording ");
    for e in 0..header.episodes {
        rec.episode = e;
        run_episode(&model, &mut rec, episode_seed(header.seed, e), false)
            .map_err(|err| err.to_string())?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let file =
        std::fs::File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut w = BufWriter::new(file);
    let header = LogHeader {
        frames: Some(rec.frames.len() as u64),
        ..header.clone()
    };
    write_header(&mut w, &header)?;
    for f in &rec.frames {
        write_frame(&mut w, f)?;
    }
    w.flush()?;
    Ok(rec.frames.len())
}

/// Where replay runs the planner.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Via {
    /// In this process.
    Inproc,
    /// In a `zerodrive ecu` child process over the framed stdin/stdout link.
    Ecu,
}

/// What `zerodrive replay` reports.
#[derive(Clone, Debug, Serialize)]
pub struct ReplayReport {
    /// Frames replayed.
    pub frames: usize,
    /// Frames whose recording holds a decision (not a refusal): what was actually checked.
    pub decided: usize,
    /// Frames whose decision differed from the recording.
    pub mismatches: usize,
    /// The first differing frames (1-based, as errors name them).
    pub first_mismatches: Vec<usize>,
    /// Latency per frame (µs): planner call in process, round trip via the ECU link.
    pub latency_us: Spread,
    /// `inproc` or `ecu`.
    pub via: String,
}

/// Replays the log at `path`; `ecu_exe` is the executable to spawn for `Via::Ecu`.
pub fn replay(path: &Path, via: Via, ecu_exe: &Path) -> Result<ReplayReport> {
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let (header, frames) =
        read_log(&mut BufReader::new(file)).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut latencies = Vec::with_capacity(frames.len());
    let mut mismatched = Vec::new();
    let mut check = |k: usize,
                     f: &LogFrame,
                     got: &std::result::Result<log::LoggedDecision, String>,
                     us: f64| {
        latencies.push(us);
        let same = match (&f.decision, got) {
            (Ok(a), Ok(b)) => a.bit_identical(b),
            (Err(a), Err(b)) => a == b,
            _ => false,
        };
        if !same {
            mismatched.push(k + 1);
        }
    };
    match via {
        Via::Inproc => {
            let mut ecu = EcuPlanner::new(&header)?;
            for (k, f) in frames.iter().enumerate() {
                if f.step == 0 {
                    ecu.reset(f.planner_seed);
                }
                let t = Instant::now();
                let got = ecu
                    .step(f.step, &f.ego, &f.vehicles)
                    .map_err(|e| e.to_string());
                check(k, f, &got, t.elapsed().as_secs_f64() * 1e6);
            }
        }
        Via::Ecu => {
            let mut child = Command::new(ecu_exe)
                .arg("ecu")
                .stdin(Stdio::piped())
                .stdout(Stdio::piped())
                .spawn()
                .map_err(|e| format!("cannot start {}: {e}", ecu_exe.display()))?;
            let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
                return Err("no pipes to the ECU process".into());
            };
            let (mut to, mut from) = (BufWriter::new(stdin), BufReader::new(stdout));
            let mut n = 0usize;
            let mut call = |req: &Request| -> Result<Response> {
                write_frame(&mut to, req)?;
                to.flush()?;
                n += 1;
                Ok(read_frame::<_, Response>(&mut from, n)
                    .map_err(|e: LogError| format!("ECU link: {e}"))?
                    .ok_or_else(|| "the ECU process closed the link".to_string())?)
            };
            match call(&Request::Configure(header.clone()))? {
                Response::Ready => {}
                r => return Err(format!("ECU refused the configuration: {r:?}").into()),
            }
            for (k, f) in frames.iter().enumerate() {
                if f.step == 0 {
                    call(&Request::Reset(f.planner_seed))?;
                }
                let req = Request::Step {
                    sequence: f.step,
                    ego: f.ego,
                    vehicles: f.vehicles.clone(),
                };
                let t = Instant::now();
                let got = match call(&req)? {
                    Response::Decision(d) => d,
                    r => Err(format!("unexpected response {r:?}")),
                };
                check(k, f, &got, t.elapsed().as_secs_f64() * 1e6);
            }
            call(&Request::Shutdown)?;
            drop(to);
            let _ = child.wait();
        }
    }
    Ok(ReplayReport {
        frames: frames.len(),
        decided: frames.iter().filter(|f| f.decision.is_ok()).count(),
        mismatches: mismatched.len(),
        first_mismatches: mismatched.iter().take(10).copied().collect(),
        latency_us: Spread::of(&latencies),
        via: match via {
            Via::Inproc => "inproc".into(),
            Via::Ecu => "ecu".into(),
        },
    })
}
