//! `ldpm-npz`: any ldpmkit artifact (`.particles`, `.field`, `.tess`) as a NumPy `.npz`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use ldpm_formats::cli::{CliError, input};
use ldpm_formats::container::{check_file_output, check_output_kind, peek_header};
use ldpm_formats::field::Field;
use ldpm_formats::particles::Particles;
use ldpm_formats::tessellation::Tessellation;
use ldpm_formats::{load, npz};

/// Writes an ldpmkit artifact (`.particles`, `.field`, `.tess`) as a NumPy `.npz`: every
/// array under a stable name, the scalar parts as the JSON string `meta`; read it with
/// `numpy.load` alone (no pickle). The arrays of each kind are listed in docs/ARCHITECTURE.md
/// ("NumPy").
#[derive(Parser, Debug)]
#[command(name = "ldpm-npz", version)]
struct Cli {
    /// The artifact.
    input: PathBuf,
    /// The `.npz` to write [default: INPUT.npz].
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Deflate the members (as numpy.savez_compressed; smaller, slower).
    #[arg(long)]
    compress: bool,
    /// Print what was written as JSON.
    #[arg(long)]
    json: bool,
}

fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    let out = cli.output.clone().unwrap_or_else(|| {
        let mut s = cli.input.clone().into_os_string();
        s.push(".npz");
        PathBuf::from(s)
    });
    check_output_kind(&out, "a NumPy archive", &["npz"]).map_err(input)?;
    check_file_output(&out).map_err(input)?;
    let kind = peek_header(&cli.input)?.kind;
    let arrays = match kind.as_str() {
        "particles" => npz::particles(&load::<Particles>(&cli.input)?.value),
        "field" => npz::field(&load::<Field>(&cli.input)?.value),
        "tessellation" => npz::tessellation(&load::<Tessellation>(&cli.input)?.value),
        other => {
            return Err(input(format!(
                "{}: a {other} artifact has no NumPy layout (ldpm-npz reads .particles, .field and .tess)",
                cli.input.display()
            )));
        }
    };
    npz::write(&out, &arrays, cli.compress)?;
    let names: Vec<&str> = arrays.iter().map(|a| a.name.as_str()).collect();
    if cli.json {
        println!(
            "{}",
            serde_json::json!({"input": cli.input, "output": out, "kind": kind, "arrays": names})
        );
    } else {
        println!(
            "{} ({kind}) -> {}: {} arrays ({})",
            cli.input.display(),
            out.display(),
            names.len(),
            names.join(", ")
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    ldpm_formats::cli::finish("ldpm-npz", run())
}
