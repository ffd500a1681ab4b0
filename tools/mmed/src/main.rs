//! `mmed`: correlation length of a field or image by MMED (see the library docs and
//! `docs/mmed.md`).

use std::process::ExitCode;

mod args;
mod cli;

fn main() -> ExitCode {
    ldpm_formats::cli::finish("mmed", cli::run())
}
