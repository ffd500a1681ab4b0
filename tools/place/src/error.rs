//! The library's error type.

/// Why a placement could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlaceError {
    /// Bad input: an invalid parameter, an unreadable or inconsistent input file. The message
    /// is one line naming the option or file and the fix (exit status 2).
    #[error("{0}")]
    Input(String),
    /// The placement jammed: the attempt budget of one particle was exhausted before the
    /// target volume was reached (exit status 1 unless `--allow-partial`).
    #[error("{0}")]
    Jammed(Box<JamInfo>),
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

impl std::fmt::Display for JamInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "placement jammed: placed {} of {} particles (aggregate volume fraction {:.4} of the \
             target {:.4}); a particle of d = {:.3} mm found no free position in {} attempts; \
             lower the aggregate fraction, raise d0, raise --max-attempts, or pass \
             --allow-partial to keep the partial set",
            self.placed,
            self.total,
            self.fraction_reached,
            self.fraction_target,
            self.diameter,
            self.attempts
        )
    }
}

/// Shorthand for an input error.
pub(crate) fn input(msg: impl Into<String>) -> PlaceError {
    PlaceError::Input(msg.into())
}
