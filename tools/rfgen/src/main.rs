//! `rfgen`: random and gradient fields (ldpmkit stage 1). All logic is in the library.

mod args;
mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    ldpm_formats::cli::finish("rfgen", cli::run())
}
