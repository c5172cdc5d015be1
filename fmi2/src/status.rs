//! The error type every fallible call returns, and the log category of each status.

use std::fmt;

pub use crate::types::Status;

// The log categories belong to this layer's logging, not to the standard's types.
impl Status {
    /// The log category under which a message of this status is reported.
    pub fn log_category(self) -> &'static str {
        match self {
            Status::Ok | Status::Pending => "logEvents",
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Error => "logStatusError",
            Status::Fatal => "logStatusFatal",
        }
    }
}

/// A refused or failed call: the status to return and the message to log.
#[derive(Clone, Debug, PartialEq)]
pub struct Error {
    pub status: Status,
    pub message: String,
}

impl Error {
    /// An `fmi2Error` with the given message.
    #[allow(clippy::self_named_constructors)]
    pub fn error(message: impl Into<String>) -> Self {
        Error { status: Status::Error, message: message.into() }
    }

    /// An `fmi2Fatal` with the given message.
    pub fn fatal(message: impl Into<String>) -> Self {
        Error { status: Status::Fatal, message: message.into() }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}: {}", self.status, self.message)
    }
}

impl std::error::Error for Error {}

/// Result of a safe-side FMI operation.
pub type Result<T> = std::result::Result<T, Error>;
