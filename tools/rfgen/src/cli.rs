//! Command line of `rfgen`: the flags ([`crate::args`]) as a library job, the job run, its
//! report printed, the library's errors with the flags they came from.

use clap::Parser;
use ldpm_formats::cli::{CliError, Terminal, flag_of, input};
use ldpm_formats::stage::ParamError;
use rfgen::gradient::{GradientParams, Profile};
use rfgen::random::{MarginalMap, RandomParams};
use rfgen::stage::{self, CombineJob, GradientJob, Outputs, RandomJob, StageError};

use crate::args::{Cli, Command, Common, Sign};

/// The flag each parameter comes from.
fn param(e: ParamError) -> CliError {
    input(e.with_flag(&flag_of(e.name)))
}

/// The library's errors as the user reads them; `cmd` names the subcommand.
fn map_err(cmd: &'static str) -> impl Fn(StageError) -> CliError {
    move |e| match e {
        StageError::Param(p) => param(p),
        StageError::Rfgen(e) => input(format!("rfgen {cmd}: {e}")),
        StageError::Combine { .. } => input(format!("rfgen {cmd}: {e}")),
        StageError::File(f) => f.into(),
        StageError::Unreadable { .. } | StageError::Output(_) => input(e.to_string()),
    }
}

fn outputs(c: &Common) -> Outputs {
    Outputs {
        field: c.output.clone(),
        vtk: c.vtk.clone(),
        vtk_domain_mm: c.domain,
    }
}

/// Parses and runs the command line.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    let (json, doc) = match cli.command {
        Command::Random(a) => {
            a.common.shared.start_threads()?;
            let job = RandomJob {
                shape: a.lattice.shape()?,
                params: RandomParams {
                    a: a.a,
                    convention: a.convention,
                    map: MarginalMap::parse(&a.map).map_err(param)?,
                },
                seed: a.seed.value(),
                realizations: a.realizations,
                out: outputs(&a.common),
            };
            let mut term = Terminal::new("rfgen", &a.common.shared);
            let doc = stage::random(&job, &mut term).map_err(map_err("random"))?;
            (a.common.shared.json, doc)
        }
        Command::Gradient(g) => {
            g.common.shared.start_threads()?;
            let job = GradientJob {
                shape: g.lattice.shape()?,
                params: GradientParams {
                    axis: g.axis as usize,
                    sign: match g.sign {
                        Sign::Plus => 1,
                        Sign::Minus => -1,
                    },
                    profile: Profile::parse(&g.profile).map_err(param)?,
                },
                out: outputs(&g.common),
            };
            let doc = stage::gradient(&job).map_err(map_err("gradient"))?;
            (g.common.shared.json, doc)
        }
        Command::Combine(c) => {
            c.common.shared.start_threads()?;
            let job = CombineJob {
                inputs: c.inputs,
                weights: c.weights,
                standardize: c.standardize,
                out: outputs(&c.common),
            };
            let doc = stage::combine(&job).map_err(map_err("combine"))?;
            (c.common.shared.json, doc)
        }
        Command::Info(i) => {
            let info = stage::info(&i.file).map_err(map_err("info"))?;
            let text = ldpm_formats::report::to_json_text(&info).unwrap_or_default();
            if i.json {
                println!("{text}");
            } else {
                print_text(&serde_json::from_str(&text).unwrap_or_default(), 0);
            }
            return Ok(());
        }
        Command::Spectrum(s) => return spectrum(s),
    };
    if json {
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return Ok(());
    }
    for f in doc["files"].as_array().into_iter().flatten() {
        let st = &f["stats"];
        let num = |k: &str| st[k].as_f64().unwrap_or(0.0);
        println!(
            "{}  shape {}  mean {:.3e}  std {:.4}  min {:.4}  max {:.4}",
            f["path"].as_str().unwrap_or(""),
            f["shape"],
            num("mean"),
            num("std"),
            num("min"),
            num("max"),
        );
    }
    Ok(())
}

fn print_text(v: &serde_json::Value, indent: usize) {
    let pad = "  ".repeat(indent);
    for (k, val) in v.as_object().into_iter().flatten() {
        match val {
            serde_json::Value::Object(_) => {
                println!("{pad}{k}:");
                print_text(val, indent + 1);
            }
            serde_json::Value::String(s) => println!("{pad}{k}: {s}"),
            _ => println!("{pad}{k}: {val}"),
        }
    }
}

fn spectrum(s: crate::args::SpectrumArgs) -> Result<(), CliError> {
    let range = match s.k_range.as_deref() {
        None => None,
        Some([lo, hi]) => Some((*lo, *hi)),
        Some(_) => return Err(input("--k-range: give LO,HI with 0 < LO < HI")),
    };
    let sp = stage::spectrum(&s.file, range).map_err(|e| match e {
        StageError::Param(_) => input("--k-range: give LO,HI with 0 < LO < HI"),
        other => map_err("spectrum")(other),
    })?;
    if let Some(path) = &s.csv {
        let mut text = String::from("k,power,modes\n");
        for sh in &sp.shells {
            text.push_str(&format!("{},{},{}\n", sh.k, sh.power, sh.modes));
        }
        ldpm_formats::container::write_atomic(path, |w| {
            std::io::Write::write_all(w, text.as_bytes())
        })?;
    }
    let (lo, hi) = sp.k_range;
    if s.json {
        let text = ldpm_formats::report::to_json_text(&sp.report(&s.file)).unwrap_or_default();
        println!("{text}");
        return Ok(());
    }
    let Some(v) = sp.slope else {
        return Err(input(format!(
            "{}: fewer than three shells in k in [{lo}, {hi}]; widen --k-range",
            s.file.display()
        )));
    };
    let expected = sp.expected.map(|e| format!(", expected {e}"));
    println!(
        "{}: slope {v:.4} over k in [{lo}, {hi}] ({} shells){}",
        s.file.display(),
        sp.shells.len(),
        expected.unwrap_or_default()
    );
    Ok(())
}
