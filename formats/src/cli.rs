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

/// Most worker threads `--threads` accepts: beyond this a thread pool only costs memory
/// and start-up time (a 2-core machine took 18 s to start 1,196 threads and never finished).
pub const MAX_THREADS: usize = 1024;

/// The flags every tool takes, declared once (`#[command(flatten)]` in each CLI).
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct Shared {
    /// Print the report as JSON on stdout instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// No progress bar and no log lines on stderr.
    #[arg(short, long)]
    pub quiet: bool,
    /// Worker threads (0 = all cores); outputs do not depend on it.
    #[arg(long, value_name = "N", default_value_t = 0, value_parser = parse_threads)]
    pub threads: usize,
}

impl Shared {
    /// Configures the thread pool from `--threads` ([`set_threads`]).
    pub fn start_threads(&self) -> Result<(), CliError> {
        set_threads(self.threads)
    }
}

fn parse_threads(s: &str) -> Result<usize, String> {
    let n: usize = s.parse().map_err(|_| {
        format!("'{s}' is not a thread count; give an integer 0..={MAX_THREADS} (0 = all cores)")
    })?;
    if n > MAX_THREADS {
        return Err(format!(
            "{n} threads is too many; give at most {MAX_THREADS} (0 = all cores)"
        ));
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_counts_are_bounded() {
        assert_eq!(parse_threads("0"), Ok(0));
        assert_eq!(parse_threads("1024"), Ok(1024));
        assert!(parse_threads("1025").unwrap_err().contains("at most 1024"));
        assert!(
            parse_threads("100000")
                .unwrap_err()
                .contains("at most 1024")
        );
        assert!(
            parse_threads("-1")
                .unwrap_err()
                .contains("not a thread count")
        );
    }
}
