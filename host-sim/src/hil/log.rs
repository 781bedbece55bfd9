//! The `.zdlog` file: a recorded drive, frame by frame, for bench replay.
//!
//! Layout (all integers little-endian):
//! - 8 bytes magic `b"ZDLOG\0\0\0"`, then `u16` format version ([`VERSION`]);
//! - the header: one frame whose payload is a postcard-encoded [`LogHeader`], which (from
//!   version 2) says how many frames follow, so a log cut at a frame boundary is detected;
//! - then one frame per step, payload a postcard-encoded [`LogFrame`].
//!
//! A frame is `u32 length`, `u32 CRC-32` (IEEE, of the payload), `length` bytes of payload; the
//! payload must decode to exactly one value with no bytes left over. Lengths above [`MAX_FRAME`]
//! are refused before anything is allocated. The same framing carries the request/response link
//! of `zerodrive ecu` ([`super::ecu`]), so a bench speaks one format.
//!
//! Version 1 logs (no frame count in the header), version 2 logs (no node kind: exact) and
//! version 3 logs (no model preset: `paper-text`) are still read; a version 1 log cut exactly at a
//! frame boundary cannot be told from a complete one.
//!
//! Every failure is a [`LogError`] that names the frame (0 = the header), never a panic.

use crate::Result;
use std::io::{Read, Write};

use serde::{Deserialize, Serialize};
use zerodrive_core::observation::{Observation, ObservedVehicle};
use zerodrive_core::scene::{AccState, VehicleState};

/// Magic bytes at the start of a log.
pub const MAGIC: [u8; 8] = *b"ZDLOG\0\0\0";
/// Format version this build writes (it also reads versions 1 to 3).
pub const VERSION: u16 = 4;
/// Largest frame payload accepted (bytes).
pub const MAX_FRAME: u32 = 1 << 20;

/// What was recorded and with which planner configuration (enough to rebuild the planner).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogHeader {
    /// `continuous` or `exit`.
    pub case: String,
    /// `mcts-nn` or `mcts`.
    pub agent: String,
    /// `i8` or `f32` (MCTS/NN).
    pub net: String,
    /// Iterations per decision.
    pub iterations: u32,
    /// Evaluation seed of the episodes.
    pub seed: u64,
    /// Episodes recorded.
    pub episodes: u64,
    /// Git commit of the recording build.
    pub source_commit: String,
    /// Frames that follow the header (`None` in version 1 logs, and on the ECU link).
    pub frames: Option<u64>,
    /// What the planner's tree nodes keep of a scene: `exact` or `compact` (version 3; older
    /// logs are `exact`).
    pub nodes: String,
    /// The model preset the planner plans with: `paper-text` or `authors` (version 4; older logs
    /// are `paper-text`).
    pub model: String,
}

/// The header as version 3 wrote it: version 2's, then the node kind.
#[derive(Deserialize)]
struct LogHeaderV3 {
    v2: LogHeaderV2,
    nodes: String,
}

impl From<LogHeaderV3> for LogHeader {
    fn from(h: LogHeaderV3) -> Self {
        let v1 = h.v2.v1;
        Self {
            case: v1.case,
            agent: v1.agent,
            net: v1.net,
            iterations: v1.iterations,
            seed: v1.seed,
            episodes: v1.episodes,
            source_commit: v1.source_commit,
            frames: h.v2.frames,
            nodes: h.nodes,
            model: zerodrive_core::Preset::PaperText.name().into(),
        }
    }
}

/// The header as version 2 wrote it: version 1's, then the frame count (postcard lays a nested
/// struct out field by field, so this reads the same bytes).
#[derive(Deserialize)]
struct LogHeaderV2 {
    v1: LogHeaderV1,
    frames: Option<u64>,
}

impl From<LogHeaderV2> for LogHeader {
    fn from(h: LogHeaderV2) -> Self {
        LogHeaderV3 {
            v2: h,
            nodes: "exact".into(),
        }
        .into()
    }
}

/// The header as version 1 wrote it (no frame count).
#[derive(Deserialize)]
struct LogHeaderV1 {
    case: String,
    agent: String,
    net: String,
    iterations: u32,
    seed: u64,
    episodes: u64,
    source_commit: String,
}

impl From<LogHeaderV1> for LogHeader {
    fn from(h: LogHeaderV1) -> Self {
        LogHeaderV2 {
            v1: h,
            frames: None,
        }
        .into()
    }
}

/// One observed vehicle, as recorded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoggedVehicle {
    /// Track id.
    pub id: u32,
    /// x (m).
    pub x: f32,
    /// y (lanes).
    pub y: f32,
    /// v_x (m/s).
    pub vx: f32,
    /// v_y (lanes/s).
    pub vy: f32,
}

/// The ego's own state as the planner received it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoggedEgo {
    /// x (m).
    pub x: f32,
    /// v (m/s).
    pub v: f32,
    /// Half lanes.
    pub half_lane: u8,
    /// Lane change direction.
    pub lane_change: i8,
    /// ACC set speed.
    pub v_set: f32,
    /// ACC time gap.
    pub t_set: f32,
}

/// A decision, every field needed to compare it bit for bit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoggedDecision {
    /// Action index.
    pub action: u8,
    /// π by action.
    pub policy: [f32; 5],
    /// Root visits by action.
    pub visits: [u32; 5],
    /// Root value.
    pub root_value: f32,
    /// Iterations run.
    pub iterations: u32,
    /// Nodes used.
    pub nodes_used: u32,
}

impl LoggedDecision {
    /// Equal bit for bit (floats compared by their bits, so NaN = NaN and 0 ≠ −0).
    pub fn bit_identical(&self, other: &Self) -> bool {
        let bits = |p: &[f32; 5]| p.map(f32::to_bits);
        self.action == other.action
            && bits(&self.policy) == bits(&other.policy)
            && self.visits == other.visits
            && self.root_value.to_bits() == other.root_value.to_bits()
            && self.iterations == other.iterations
            && self.nodes_used == other.nodes_used
    }
}

/// One recorded step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogFrame {
    /// Episode index within the log.
    pub episode: u64,
    /// Step within the episode (0 = the planner is reset with `planner_seed` first).
    pub step: u32,
    /// Planner seed of the episode.
    pub planner_seed: u64,
    /// The ego state in the observation.
    pub ego: LoggedEgo,
    /// The observed vehicles.
    pub vehicles: Vec<LoggedVehicle>,
    /// The planner's decision, or its error message.
    pub decision: std::result::Result<LoggedDecision, String>,
    /// The action the simulator applied (the decision, or a fallback if it was refused).
    pub applied_action: u8,
    /// Time of belief update + search when recorded (ns).
    pub planner_ns: u64,
}

/// The observation as the core takes it, from its recorded fields.
pub fn observation(
    e: &LoggedEgo,
    vehicles: &[LoggedVehicle],
) -> Result<Observation, zerodrive_core::Error> {
    let ego = VehicleState {
        x: e.x,
        v: e.v,
        half_lane: e.half_lane,
        lane_change: e.lane_change,
    };
    let acc = AccState {
        v_set: e.v_set,
        t_set: e.t_set,
    };
    let vehicles: Vec<ObservedVehicle> = vehicles
        .iter()
        .map(|v| ObservedVehicle {
            id: v.id,
            x: v.x,
            y: v.y,
            vx: v.vx,
            vy: v.vy,
        })
        .collect();
    Observation::new(ego, acc, &vehicles)
}

impl LogFrame {
    /// The observation as the core takes it.
    pub fn observation(&self) -> Result<Observation, zerodrive_core::Error> {
        observation(&self.ego, &self.vehicles)
    }

    /// The observation's fields as recorded.
    pub fn of_observation(obs: &Observation) -> (LoggedEgo, Vec<LoggedVehicle>) {
        let ego = LoggedEgo {
            x: obs.ego.x,
            v: obs.ego.v,
            half_lane: obs.ego.half_lane,
            lane_change: obs.ego.lane_change,
            v_set: obs.acc.v_set,
            t_set: obs.acc.t_set,
        };
        let vehicles = obs
            .vehicles
            .iter()
            .map(|v| LoggedVehicle {
                id: v.id,
                x: v.x,
                y: v.y,
                vx: v.vx,
                vy: v.vy,
            })
            .collect();
        (ego, vehicles)
    }
}

/// Why a log (or a link message) could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LogError {
    /// The file does not start with the magic bytes.
    NotALog,
    /// Another format version.
    Version(u16),
    /// The stream ended inside frame `frame`.
    Truncated {
        /// Frame index (0 = header).
        frame: usize,
        /// Bytes the frame announced (or needed for its prefix).
        wanted: u64,
    },
    /// Frame `frame` announces more than [`MAX_FRAME`] bytes.
    TooLong {
        /// Frame index.
        frame: usize,
        /// The announced length.
        length: u32,
    },
    /// Frame `frame`'s payload does not match its CRC.
    Crc {
        /// Frame index.
        frame: usize,
        /// CRC stored in the frame.
        stored: u32,
        /// CRC of the payload read.
        computed: u32,
    },
    /// Frame `frame`'s payload does not decode.
    Decode {
        /// Frame index.
        frame: usize,
        /// The decoder's message.
        message: String,
    },
    /// The log ends after `found` frames, but its header announced `expected`.
    MissingFrames {
        /// Frames the header announced.
        expected: u64,
        /// Frames present.
        found: u64,
    },
    /// Reading or writing failed.
    Io(String),
}

impl std::fmt::Display for LogError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LogError::NotALog => write!(f, "not a zdlog file (bad magic bytes)"),
            LogError::Version(v) => {
                write!(
                    f,
                    "zdlog format version {v}; this build reads versions 1 to {VERSION}"
                )
            }
            LogError::Truncated { frame, wanted } => {
                write!(f, "frame {frame}: truncated (needs {wanted} more bytes)")
            }
            LogError::TooLong { frame, length } => write!(
                f,
                "frame {frame}: length {length} exceeds the limit of {MAX_FRAME} bytes"
            ),
            LogError::Crc {
                frame,
                stored,
                computed,
            } => write!(
                f,
                "frame {frame}: CRC mismatch (stored {stored:#010x}, payload gives {computed:#010x})"
            ),
            LogError::Decode { frame, message } => write!(f, "frame {frame}: {message}"),
            LogError::MissingFrames { expected, found } => write!(
                f,
                "frame {}: missing — the log ends after {found} of the {expected} frames its header announces",
                found + 1
            ),
            LogError::Io(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for LogError {}

/// Writes one frame.
pub fn write_frame<W: Write, T: Serialize>(w: &mut W, value: &T) -> Result<(), LogError> {
    let payload = postcard::to_stdvec(value).map_err(|e| LogError::Io(e.to_string()))?;
    let len = u32::try_from(payload.len()).map_err(|_| LogError::Io("frame too long".into()))?;
    w.write_all(&len.to_le_bytes())
        .and_then(|_| w.write_all(&crc32fast::hash(&payload).to_le_bytes()))
        .and_then(|_| w.write_all(&payload))
        .map_err(|e| LogError::Io(e.to_string()))
}

/// Fills `buf` from `r`; `Ok(false)` if the stream ended before the first byte.
fn read_exact_or_eof<R: Read>(r: &mut R, buf: &mut [u8], frame: usize) -> Result<bool, LogError> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) if got == 0 => return Ok(false),
            Ok(0) => {
                return Err(LogError::Truncated {
                    frame,
                    wanted: (buf.len() - got) as u64,
                });
            }
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(LogError::Io(e.to_string())),
        }
    }
    Ok(true)
}

/// Reads frame number `frame`; `Ok(None)` at a clean end of the stream.
pub fn read_frame<R: Read, T: for<'de> Deserialize<'de>>(
    r: &mut R,
    frame: usize,
) -> Result<Option<T>, LogError> {
    let mut prefix = [0u8; 8];
    if !read_exact_or_eof(r, &mut prefix, frame)? {
        return Ok(None);
    }
    let len = u32::from_le_bytes([prefix[0], prefix[1], prefix[2], prefix[3]]);
    let stored = u32::from_le_bytes([prefix[4], prefix[5], prefix[6], prefix[7]]);
    if len > MAX_FRAME {
        return Err(LogError::TooLong { frame, length: len });
    }
    let mut payload = vec![0u8; len as usize];
    if !read_exact_or_eof(r, &mut payload, frame)? && len > 0 {
        return Err(LogError::Truncated {
            frame,
            wanted: len as u64,
        });
    }
    let computed = crc32fast::hash(&payload);
    if computed != stored {
        return Err(LogError::Crc {
            frame,
            stored,
            computed,
        });
    }
    decode_exact(&payload, frame).map(Some)
}

/// Decodes one value that must use the whole payload: a valid CRC over trailing bytes (or over
/// a megabyte of zeros that decodes to an empty value) is still a damaged frame.
fn decode_exact<T: for<'de> Deserialize<'de>>(payload: &[u8], frame: usize) -> Result<T, LogError> {
    let decode = |message: String| LogError::Decode { frame, message };
    let (value, rest) = postcard::take_from_bytes(payload).map_err(|e| decode(e.to_string()))?;
    if !rest.is_empty() {
        return Err(decode(format!(
            "{} bytes after the payload's value",
            rest.len()
        )));
    }
    Ok(value)
}

/// Writes magic, version and header.
pub fn write_header<W: Write>(w: &mut W, header: &LogHeader) -> Result<(), LogError> {
    w.write_all(&MAGIC)
        .and_then(|_| w.write_all(&VERSION.to_le_bytes()))
        .map_err(|e| LogError::Io(e.to_string()))?;
    write_frame(w, header)
}

/// Reads and checks magic, version and header.
pub fn read_header<R: Read>(r: &mut R) -> Result<LogHeader, LogError> {
    let mut start = [0u8; 10];
    match read_exact_or_eof(r, &mut start, 0) {
        Ok(true) => {}
        Ok(false) | Err(LogError::Truncated { .. }) => return Err(LogError::NotALog),
        Err(e) => return Err(e),
    }
    if start[..8] != MAGIC {
        return Err(LogError::NotALog);
    }
    let version = u16::from_le_bytes([start[8], start[9]]);
    let missing = LogError::Truncated {
        frame: 0,
        wanted: 8,
    };
    match version {
        1 => read_frame::<_, LogHeaderV1>(r, 0)?
            .map(LogHeader::from)
            .ok_or(missing),
        2 => read_frame::<_, LogHeaderV2>(r, 0)?
            .map(LogHeader::from)
            .ok_or(missing),
        3 => read_frame::<_, LogHeaderV3>(r, 0)?
            .map(LogHeader::from)
            .ok_or(missing),
        VERSION => read_frame(r, 0)?.ok_or(missing),
        v => Err(LogError::Version(v)),
    }
}

/// A whole log read into memory: the header and every frame, or the first error.
pub fn read_log<R: Read>(r: &mut R) -> Result<(LogHeader, Vec<LogFrame>), LogError> {
    let header = read_header(r)?;
    let mut frames = Vec::new();
    while let Some(f) = read_frame(r, frames.len() + 1)? {
        frames.push(f);
    }
    if let Some(expected) = header.frames {
        let found = frames.len() as u64;
        if found != expected {
            return Err(LogError::MissingFrames { expected, found });
        }
    }
    Ok((header, frames))
}
