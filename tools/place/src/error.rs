//! The library's error type.

pub use ldpm_formats::report::place::JamInfo;

/// Why a placement could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlaceError {
    /// Bad input: an invalid parameter, an unreadable or inconsistent input file. The message
    /// is one line naming the file or config key and the fix (exit status 2).
    #[error("{0}")]
    Input(String),
    /// The placement jammed: the attempt budget of one particle was exhausted before the
    /// target volume was reached (exit status 1 unless partial placements are allowed).
    #[error("{0}")]
    Jammed(Box<JamInfo>),
    /// The PGGF scheme without a governing field.
    #[error(
        "the pggf scheme needs a governing field (a .field from rfgen random or rfgen gradient)"
    )]
    NoField,
    /// A strict import found particles that break the gap rule (the message says how many).
    #[error("{0}; import without strictness to keep the list, or fix it")]
    Strict(String),
    /// A value given as an override (a command-line flag) is invalid; `key` is its config
    /// key (`grading.d0`), `message` says what is wrong.
    #[error("{message}")]
    Override {
        /// The config key.
        key: String,
        /// What is wrong (starts with the key).
        message: String,
    },
    /// An output could not be written (exit status 1).
    #[error("{0}")]
    Output(String),
}

/// Shorthand for an input error.
pub(crate) fn input(msg: impl Into<String>) -> PlaceError {
    PlaceError::Input(msg.into())
}
