//! `ldpm-run`: the explicit dynamic LDPM solver (ldpmkit stage 5). Logic is in the library.

mod args;
mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    ldpm_formats::cli::finish("ldpm-run", cli::run())
}
