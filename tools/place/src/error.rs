//! The library's error type.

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
    /// An output could not be written (exit status 1).
    #[error("{0}")]
    Output(String),
}

/// Where and how a placement jammed.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JamInfo {
    /// Particles placed before the jam.
    pub placed: usize,
    /// Particles that were to be placed.
    pub total: usize,
    /// Diameter of the particle that could not be placed, mm.
    pub diameter: f64,
    /// Consecutive attempts spent on it (the budget `max_attempts`).
    pub attempts: u64,
    /// Simulated aggregate volume fraction reached (of the specimen volume).
    pub fraction_reached: f64,
    /// Target simulated aggregate volume fraction.
    pub fraction_target: f64,
}

impl JamInfo {
    /// What jammed, then `fix` (what the user can change, in the caller's words).
    pub fn describe(&self, fix: &str) -> String {
        format!(
            "placement jammed: placed {} of {} particles (aggregate volume fraction {:.4} of the \
             target {:.4}); a particle of d = {:.3} mm found no free position in {} attempts; {fix}",
            self.placed,
            self.total,
            self.fraction_reached,
            self.fraction_target,
            self.diameter,
            self.attempts
        )
    }
}

impl std::fmt::Display for JamInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(
            "lower the aggregate fraction, raise d0, raise placement.max_attempts, or allow a \
             partial placement to keep the partial set",
        ))
    }
}

/// Shorthand for an input error.
pub(crate) fn input(msg: impl Into<String>) -> PlaceError {
    PlaceError::Input(msg.into())
}
