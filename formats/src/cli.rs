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

/// The observer a CLI runs a stage with: a progress bar on stderr (drawn from the first
/// progress event, when stderr is a terminal and `-q` was not given; otherwise a progress
/// line with its ETA every [`PROGRESS_SECONDS_ENV`] seconds), and warnings and log lines
/// as `TOOL: …` on stderr unless `-q`.
#[derive(Debug)]
pub struct Terminal {
    tool: &'static str,
    quiet: bool,
    can_draw: bool,
    bar: Option<indicatif::ProgressBar>,
    /// Without a terminal: a progress line every this often (`None`: never).
    log_every: Option<std::time::Duration>,
    /// When the last progress line was written, and the first progress seen (for the ETA).
    last_log: std::time::Instant,
    first: Option<(std::time::Instant, f64)>,
}

/// Seconds between progress lines when stderr is not a terminal (a log file, a batch
/// job): `LDPMKIT_PROGRESS_SECONDS` (0 = none), default [`DEFAULT_PROGRESS_SECONDS`].
pub const PROGRESS_SECONDS_ENV: &str = "LDPMKIT_PROGRESS_SECONDS";

/// Default of [`PROGRESS_SECONDS_ENV`].
pub const DEFAULT_PROGRESS_SECONDS: f64 = 30.0;

/// `1h 02m`, `4m 10s`, `12s`.
fn human(secs: f64) -> String {
    let s = secs.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s}s"),
        60..3600 => format!("{}m {:02}s", s / 60, s % 60),
        _ => format!("{}h {:02}m", s / 3600, (s % 3600) / 60),
    }
}

/// Positions of [`Terminal`]'s bar (fractions are drawn to 0.1 %).
const BAR_STEPS: u64 = 1000;

impl Terminal {
    /// The observer of `tool` (the name its messages start with) under the shared flags.
    pub fn new(tool: &'static str, shared: &Shared) -> Self {
        use std::io::IsTerminal;
        let can_draw = !shared.quiet && std::io::stderr().is_terminal();
        let every = std::env::var(PROGRESS_SECONDS_ENV)
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(DEFAULT_PROGRESS_SECONDS);
        Self {
            tool,
            quiet: shared.quiet,
            can_draw,
            bar: None,
            log_every: (!shared.quiet && !can_draw && every.is_finite() && every > 0.0)
                .then(|| std::time::Duration::from_secs_f64(every)),
            last_log: std::time::Instant::now(),
            first: None,
        }
    }

    /// Without a terminal: the progress as a line, at most every `log_every`.
    fn log_progress(&mut self, fraction: f64, status: &str) {
        let Some(every) = self.log_every else {
            return;
        };
        let now = std::time::Instant::now();
        let (t0, f0) = *self.first.get_or_insert((now, fraction));
        if now.duration_since(self.last_log) < every {
            return;
        }
        self.last_log = now;
        let done = fraction - f0;
        let eta = if done > 0.0 {
            let secs = now.duration_since(t0).as_secs_f64() * (1.0 - fraction) / done;
            format!(", ETA {}", human(secs))
        } else {
            String::new()
        };
        self.line(format!(
            "{}: {:.1} % {status}{eta}",
            self.tool,
            100.0 * fraction.clamp(0.0, 1.0)
        ));
    }

    fn line(&self, text: String) {
        match &self.bar {
            Some(b) => b.suspend(|| eprintln!("{text}")),
            None => eprintln!("{text}"),
        }
    }
}

impl crate::stage::Observer for Terminal {
    fn event(&mut self, event: crate::stage::Event<'_>) {
        use crate::stage::Event;
        match event {
            Event::Progress { fraction, status } if self.can_draw => {
                let bar = self.bar.get_or_insert_with(|| {
                    let pb = indicatif::ProgressBar::new(BAR_STEPS);
                    let template = "{bar:40} {percent}% {msg} ETA {eta}";
                    if let Ok(st) = indicatif::ProgressStyle::with_template(template) {
                        pb.set_style(st);
                    }
                    pb
                });
                bar.set_position((fraction.clamp(0.0, 1.0) * BAR_STEPS as f64) as u64);
                bar.set_message(status.to_string());
            }
            Event::Progress { fraction, status } => self.log_progress(fraction, status),
            Event::Warning(w) if !self.quiet => self.line(format!("{}: warning: {w}", self.tool)),
            Event::Info(m) if !self.quiet => self.line(format!("{}: {m}", self.tool)),
            _ => {}
        }
    }
}

impl Drop for Terminal {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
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

/// `--seed`, declared once (`#[command(flatten)]` in each CLI that draws random numbers).
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct Seed {
    /// Run seed: every random stream derives from it by `seed::derive` (realization r,
    /// particle k, subset j), so one seed gives the same bytes for any --threads
    /// [default: 1; place: placement.seed of the config, else 1].
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
}

impl Seed {
    /// The seed given, or 1.
    pub fn value(&self) -> u64 {
        self.seed.unwrap_or(1)
    }
}

impl Shared {
    /// Configures the thread pool from `--threads` ([`set_threads`]).
    pub fn start_threads(&self) -> Result<(), CliError> {
        set_threads(self.threads)
    }
}

/// The flag a library parameter comes from by the house rule: `surface_factor` →
/// `--surface-factor` (a CLI whose flag is named otherwise maps that name first).
pub fn flag_of(name: &str) -> String {
    format!("--{}", name.replace('_', "-"))
}

/// Parses `KEY=VALUE` (a non-empty key; the value may be empty or hold `=`), for clap's
/// `value_parser`.
pub fn key_value(s: &str) -> Result<(String, String), String> {
    s.split_once('=')
        .filter(|(k, _)| !k.is_empty())
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .ok_or_else(|| format!("'{s}': give KEY=VALUE"))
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
    fn key_values_need_a_key() {
        assert_eq!(key_value("a=b=c"), Ok(("a".into(), "b=c".into())));
        assert_eq!(key_value("a="), Ok(("a".into(), String::new())));
        assert!(key_value("=b").unwrap_err().contains("KEY=VALUE"));
        assert!(key_value("ab").unwrap_err().contains("KEY=VALUE"));
    }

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
