//! The shape every tool's library has: a validated configuration in, `run`, a typed outcome
//! out, and an [`Observer`] that hears what happens on the way.
//!
//! A library never prints and never exits: it reports progress and warnings as [`Event`]s
//! and returns typed errors. The CLI is the one observer that draws a progress bar and
//! writes warnings to stderr ([`crate::cli::Terminal`]); tests and other programs pass `&mut ()`,
//! which ignores everything, or their own observer to collect the events.
//!
//! ```
//! use ldpm_formats::stage::{Event, Observer};
//! struct Collect(Vec<String>);
//! impl Observer for Collect {
//!     fn event(&mut self, e: Event<'_>) {
//!         if let Event::Warning(w) = e {
//!             self.0.push(w.to_string());
//!         }
//!     }
//! }
//! fn stage(obs: &mut dyn Observer) {
//!     obs.event(Event::Progress { fraction: 0.5, status: "half way" });
//!     obs.event(Event::Warning("the response is close to dynamic"));
//! }
//! let mut c = Collect(Vec::new());
//! stage(&mut c);
//! stage(&mut ()); // ignores everything
//! assert_eq!(c.0, ["the response is close to dynamic"]);
//! ```

/// Something a stage tells whoever runs it, while it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event<'a> {
    /// Work done so far: `fraction` in [0, 1] and a short status (`"step 1200"`).
    Progress {
        /// Fraction of the work done, 0 … 1.
        fraction: f64,
        /// What is being done now, a few words.
        status: &'a str,
    },
    /// Something the user should read that does not stop the stage.
    Warning(&'a str),
    /// A line of what was done (inputs read, outputs written), for a log.
    Info(&'a str),
}

/// Receives a stage's events. Every method has a default that ignores the event, so an
/// observer implements only what it uses; `()` ignores everything.
pub trait Observer {
    /// One event.
    fn event(&mut self, _event: Event<'_>) {}
}

impl Observer for () {}

/// A parameter a library refuses: its name as the library's config spells it (`density`,
/// `surface_factor`), the value given and why it is refused. The CLI maps the name to its
/// flag (`--density`); a library user reads it as it is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{name} = {value}: {why}")]
pub struct ParamError {
    /// The parameter's name in the library's config.
    pub name: &'static str,
    /// The value given, as text.
    pub value: String,
    /// Why it is refused and what would be accepted.
    pub why: String,
}

impl ParamError {
    /// A refused `value` of `name`.
    pub fn new(name: &'static str, value: impl ToString, why: impl Into<String>) -> Self {
        Self {
            name,
            value: value.to_string(),
            why: why.into(),
        }
    }

    /// The message with the parameter shown as `flag` (`--density 0: must be …`).
    pub fn with_flag(&self, flag: &str) -> String {
        format!("{flag} {}: {}", self.value, self.why)
    }
}
