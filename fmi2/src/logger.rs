//! Messages to the importer's logger callback, filtered by the debug-logging settings.

use crate::status::Status;

/// The log categories every FMU of this layer declares, with their descriptions.
pub const LOG_CATEGORIES: [(&str, &str); 5] = [
    ("logEvents", "Mode changes and notable model events"),
    ("logStatusWarning", "Warnings: the call went on, but something deserves attention (always reported)"),
    ("logStatusDiscard", "Messages returned with fmi2Discard"),
    ("logStatusError", "Messages returned with fmi2Error (always reported)"),
    ("logStatusFatal", "Messages returned with fmi2Fatal (always reported)"),
];

/// Which categories are switched on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Categories {
    enabled: [bool; LOG_CATEGORIES.len()],
}

impl Categories {
    /// Logging as an instance starts with it: on when `logging_on`, all categories.
    pub fn new(logging_on: bool) -> Self {
        Categories { enabled: [logging_on; LOG_CATEGORIES.len()] }
    }

    /// Index of a category by name.
    pub fn index(name: &str) -> Option<usize> {
        LOG_CATEGORIES.iter().position(|(n, _)| *n == name)
    }

    /// Switch one category, or all when `index` is `None`.
    pub fn set(&mut self, index: Option<usize>, on: bool) {
        match index {
            Some(i) => self.enabled[i] = on,
            None => self.enabled = [on; LOG_CATEGORIES.len()],
        }
    }

    /// Whether a message of `category` and `status` reaches the importer.
    /// Warnings and errors are always reported: an importer that returns fmi2Error
    /// without a message leaves its user guessing, and a warning (once per run at
    /// most) says why a result is what it is.
    pub fn passes(&self, category: &str, status: Status) -> bool {
        status == Status::Warning || status >= Status::Error || Self::index(category).is_some_and(|i| self.enabled[i])
    }
}

/// Escape `%` so that importers which treat the message as a printf format print it
/// as written.
pub fn escape_percent(message: &str) -> String {
    message.replace('%', "%%")
}
