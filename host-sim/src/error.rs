//! The host's one error type: every fallible host function returns [`Result`].
//!
//! Errors from the libraries the host builds on keep their type (and `source()` chain) — the
//! core's typed [`zerodrive_core::Error`], JSON, weights files, candle — and everything the host
//! itself checks (a command-line value, a log file, a run folder) is [`Error::Invalid`] with a
//! message that names what was wrong and where. A `String` converts into `Invalid`, so
//! `map_err(|e| format!("cannot read {}: {e}", path.display()))?` adds the context an I/O error
//! lacks (which file, doing what).

/// Everything that can go wrong on the host.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The core refused an input (a state, an observation, a configuration).
    #[error(transparent)]
    Core(#[from] zerodrive_core::Error),
    /// An agent failed during an episode (the step and the core's error).
    #[error(transparent)]
    Agent(#[from] crate::episode::AgentError),
    /// A `.zdlog` file or the ECU link is damaged or refused.
    #[error(transparent)]
    Log(#[from] crate::hil::log::LogError),
    /// Reading or writing a file or a pipe failed (where the caller can say which file, it
    /// adds that as [`Error::Invalid`] instead).
    #[error("I/O: {0}")]
    Io(#[from] std::io::Error),
    /// A JSON file or value could not be read or written.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A safetensors file could not be read or written.
    #[error("safetensors: {0}")]
    Safetensors(#[from] safetensors::SafeTensorError),
    /// The trainer's tensor library failed.
    #[cfg(feature = "train")]
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
    /// Anything the host checks itself; the message says what and where.
    #[error("{0}")]
    Invalid(String),
}

impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::Invalid(message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Self {
        Error::Invalid(message.into())
    }
}

/// `Result` with the host's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
