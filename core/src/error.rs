//! Typed errors of the core.
//!
//! Every public function that takes numbers from outside (states, parameters, actions) checks them
//! and answers with an [`Error`] instead of panicking. The enum is small and `Copy` so an ECU can
//! pass it around or log it without allocation; [`core::fmt::Display`] gives the message.

use core::fmt;

use crate::action::Action;

/// The quantity an [`Error`] is about, so the message can say what was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// A longitudinal position `x` (m).
    Position,
    /// A longitudinal speed `v_x` (m/s).
    Speed,
    /// A lateral position, in half lanes.
    Lane,
    /// The direction of an ongoing lane change.
    LaneChangeDirection,
    /// The ACC set speed `v_set` of the ego (m/s).
    SetSpeed,
    /// The ACC set time gap `T_set` of the ego (s).
    SetTimeGap,
    /// One of the eight driver parameters of a surrounding vehicle.
    DriverParameter,
    /// A constant of [`crate::Params`].
    ModelParameter,
    /// The correlation of the driver copula.
    CopulaCorrelation,
}

impl Quantity {
    fn name(self) -> &'static str {
        match self {
            Quantity::Position => "position x",
            Quantity::Speed => "speed v_x",
            Quantity::Lane => "lane (half-lane index)",
            Quantity::LaneChangeDirection => "lane-change direction",
            Quantity::SetSpeed => "ACC set speed v_set",
            Quantity::SetTimeGap => "ACC set time gap T_set",
            Quantity::DriverParameter => "driver parameter",
            Quantity::ModelParameter => "model parameter",
            Quantity::CopulaCorrelation => "copula correlation rho",
        }
    }
}

/// Why a core operation refused its input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Error {
    /// A number was NaN or infinite.
    NonFinite(Quantity),
    /// A number was finite but outside the range the model accepts.
    OutOfRange(Quantity),
    /// More surrounding vehicles than the fixed capacity [`crate::N_MAX`].
    TooManyVehicles,
    /// The driver table does not have one entry per surrounding vehicle.
    DriverCountMismatch,
    /// The action is pruned in this state (leaves the road, unsafe, or outside the ACC grid).
    ActionNotAllowed(Action),
    /// The state is terminal; the generative model has no successor for it.
    TerminalState,
    /// A search budget that allows no iteration at all.
    EmptyBudget,
    /// A search tree with no room for even the root node.
    ZeroCapacity,
    /// A search parameter is NaN, infinite or out of range.
    InvalidSearchConfig,
    /// Two vehicles of one observation carry the same track id.
    DuplicateTrackId,
    /// A decision from the belief was asked for before any observation.
    NoObservation,
    /// A [`crate::controller::Controller`] was used before `configure`.
    NotConfigured,
    /// An observation's sequence number does not follow the last one's: a repeated or backwards
    /// sensor frame (the belief is left unchanged).
    StaleObservation,
    /// More iterations (tree nodes) than a search tree can address, [`crate::search::Budget::MAX_ITERATIONS`].
    TooManyIterations,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonFinite(q) => write!(f, "{} is NaN or infinite", q.name()),
            Error::OutOfRange(q) => write!(f, "{} is out of range", q.name()),
            Error::TooManyVehicles => write!(
                f,
                "more than {} surrounding vehicles (the fixed capacity N_max)",
                crate::N_MAX
            ),
            Error::DriverCountMismatch => {
                write!(f, "driver table length differs from the number of vehicles")
            }
            Error::ActionNotAllowed(a) => write!(f, "action {} is pruned in this state", a.name()),
            Error::TerminalState => write!(f, "the state is terminal"),
            Error::EmptyBudget => write!(f, "the search budget allows no iteration"),
            Error::ZeroCapacity => write!(f, "the search tree has no capacity"),
            Error::InvalidSearchConfig => write!(f, "a search parameter is invalid"),
            Error::DuplicateTrackId => write!(f, "two observed vehicles share a track id"),
            Error::NoObservation => write!(f, "no observation has been taken in yet"),
            Error::NotConfigured => write!(f, "the controller has not been configured"),
            Error::StaleObservation => write!(
                f,
                "the observation's sequence number does not follow the last one's (a repeated or backwards frame)"
            ),
            Error::TooManyIterations => write!(
                f,
                "more than {} iterations: a search tree holds at most 65 535 nodes",
                crate::search::Budget::MAX_ITERATIONS
            ),
        }
    }
}

impl core::error::Error for Error {}

/// Checks that `value` is finite and inside `[lo, hi]`.
pub(crate) fn check_range(value: f32, lo: f32, hi: f32, what: Quantity) -> Result<(), Error> {
    if !value.is_finite() {
        Err(Error::NonFinite(what))
    } else if value < lo || value > hi {
        Err(Error::OutOfRange(what))
    } else {
        Ok(())
    }
}
