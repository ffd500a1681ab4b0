//! `place`: the command-line front end of the placement stage (see `docs/place.md`).

mod args;
mod cli;

fn main() -> std::process::ExitCode {
    ldpm_formats::cli::finish("place", cli::run())
}
