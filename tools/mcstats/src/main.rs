//! `mcstats`: Monte Carlo statistics of ldpm-run run directories (see the library docs and
//! `docs/mcstats.md`).

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    ldpm_formats::cli::finish("mcstats", cli::run())
}
