//! Shared command-line plumbing: exit statuses and one-line error reporting.
//!
//! Exit status 0 success, 2 bad usage or bad input (the message names the file or option and
//! the fix), 1 a run that could not complete (jammed placement, unstable time step).

use std::fmt;
use std::process::ExitCode;

/// An error that ends a tool, with the exit status it maps to.
#[derive(Debug)]
pub enum CliError {
    /// Bad usage or bad input: exit status 2.
    Input(String),
    /// The run could not complete: exit status 1.
    Run(String),
}

impl CliError {
    /// Exit status of this error.
    pub fn code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Run(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(m) | CliError::Run(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for CliError {}

impl From<crate::Error> for CliError {
    /// Unreadable or invalid artifacts are input errors; a failed write is a run failure.
    fn from(e: crate::Error) -> Self {
        match &e.kind {
            crate::ErrorKind::Encode(_) => CliError::Run(e.to_string()),
            crate::ErrorKind::Io(io) if io.kind() != std::io::ErrorKind::NotFound => {
                CliError::Run(e.to_string())
            }
            _ => CliError::Input(e.to_string()),
        }
    }
}

/// Shorthand for an input error.
pub fn input(msg: impl Into<String>) -> CliError {
    CliError::Input(msg.into())
}

/// Runs a tool's body and maps its result to an exit status, printing `TOOL: message`.
pub fn finish(tool: &str, result: Result<(), CliError>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{tool}: {e}");
            ExitCode::from(e.code())
        }
    }
}

/// Configures the global rayon pool (`--threads N`; 0 = rayon's default, all cores).
///
/// Call it once, before any parallel work. Outputs do not depend on the thread count.
pub fn set_threads(n: usize) -> Result<(), CliError> {
    if n > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| CliError::Run(format!("could not start {n} threads: {e}")))?;
    }
    Ok(())
}
