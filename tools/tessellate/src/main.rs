//! `tessellate`: particles → LDPM tessellation (ldpmkit stage 3). All logic is in the library.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    ldpm_formats::cli::finish("tessellate", cli::run())
}
