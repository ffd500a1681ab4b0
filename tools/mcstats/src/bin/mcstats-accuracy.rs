//! `mcstats-accuracy`: speed-against-accuracy tables and charts of the `make accuracy`
//! studies (see `mcstats::accuracy` and `docs/ACCURACY.md`).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use ldpm_formats::cli::{CliError, input};
use mcstats::accuracy::{self, Spec};

/// Speed against accuracy: for each study of the spec, the error of every setting against
/// the reference (finest setting or exact value) and its cost, as NAME.csv, NAME.md and an
/// error-against-cost chart NAME.png / NAME.svg (failed settings marked), plus accuracy.md
/// and accuracy.json. The cases are the sub-directories of CASES/NAME/ holding a case.json
/// (written by pipelines/accuracy/case.sh).
#[derive(Debug, Parser)]
#[command(name = "mcstats-accuracy", version)]
struct Cli {
    /// Study spec (TOML; pipelines/configs/accuracy/studies.toml).
    #[arg(long)]
    spec: PathBuf,
    /// Folder holding one sub-folder of cases per study.
    #[arg(long)]
    cases: PathBuf,
    /// Output folder.
    #[arg(short, long)]
    output: PathBuf,
    /// Only these studies (comma-separated names).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
}

fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    let text = std::fs::read_to_string(&cli.spec)
        .map_err(|e| input(format!("{}: {e}", cli.spec.display())))?;
    let mut spec: Spec = toml::from_str(&text)
        .map_err(|e| input(format!("{}: {}", cli.spec.display(), e.message())))?;
    if !cli.only.is_empty() {
        for o in &cli.only {
            if !spec.study.iter().any(|s| &s.name == o) {
                return Err(input(format!(
                    "--only {o}: no such study in {}",
                    cli.spec.display()
                )));
            }
        }
        spec.study.retain(|s| cli.only.contains(&s.name));
    }
    let results = accuracy::run(&spec, &cli.cases, &cli.output)?;
    for r in &results {
        let failed = r.groups.iter().filter(|g| g.failed > 0).count();
        println!(
            "{}: {} cases in {} settings ({} failed as expected or not: see {}.md)",
            r.name,
            r.cases.len(),
            r.groups.len(),
            failed,
            r.name
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    ldpm_formats::cli::finish("mcstats-accuracy", run())
}
