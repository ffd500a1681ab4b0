//! Command line of `place`: the flags ([`crate::args`]) as a library job, the job run, its
//! report printed, the library's errors with the flags they came from.

use clap::Parser;
use ldpm_formats::cli::{CliError, Terminal};
use place::PlaceError;
use place::placement::{Sampler, Scheme};
use place::run;
use place::stage::{self, Job, Outputs, Source};

use crate::args::{
    Cli, Cmd, CoarsenArgs, CommonArgs, GenerateArgs, ImportArgs, SamplerArg, SchemeArg,
};

fn lib_err(e: PlaceError) -> CliError {
    match e {
        PlaceError::Jammed(j) => CliError::Run(j.describe(
            "lower the aggregate fraction, raise d0, raise --max-attempts, or pass \
             --allow-partial to keep the partial set",
        )),
        PlaceError::NoField => CliError::Input(
            "--scheme pggf needs a governing field: pass --field FILE.field (from rfgen random or rfgen gradient)"
                .into(),
        ),
        PlaceError::Strict(m) => {
            CliError::Input(format!("{m}; drop --strict to keep the list, or fix it"))
        }
        PlaceError::Output(m) => CliError::Run(m),
        PlaceError::Input(m) => CliError::Input(m),
        PlaceError::Override { key, message } => {
            CliError::Input(format!("{}: {message}", crate::args::flag_of_key(&key)))
        }
    }
}

/// The job the shared flags describe, for `source` (`-o` is checked by [`run_job`]: a dry
/// run needs none).
fn job(c: &CommonArgs, source: Source, mut overrides: place::config::ConfigLayer) -> Job {
    overrides = overrides.merged(&c.layer());
    Job {
        config_files: c.config.clone(),
        overrides,
        field: c.field.clone(),
        source,
        outputs: Outputs {
            particles: c.output.clone().unwrap_or_default(),
            vtk: c.vtk.clone(),
            report: c.report.clone(),
            sieve_plot: c.sieve_plot.clone(),
        },
    }
}

/// Runs the job and prints its report.
fn run_job(c: &CommonArgs, job: &Job) -> Result<(), CliError> {
    if c.output.is_none() {
        return Err(CliError::Input(
            "no output: give -o FILE.particles (or --dry-run to only print the plan)".into(),
        ));
    }
    let outcome = stage::run(job, &mut Terminal::new("place", &c.shared)).map_err(lib_err)?;
    print_report(c, &outcome)
}

fn print_report(c: &CommonArgs, o: &run::Outcome) -> Result<(), CliError> {
    if c.shared.json {
        let text = ldpm_formats::report::to_json_text(&o.report)
            .map_err(|e| CliError::Run(e.to_string()))?;
        println!("{text}");
    } else {
        print!("{}", o.report.summary());
    }
    Ok(())
}

fn generate(a: GenerateArgs) -> Result<(), CliError> {
    let c = &a.common;
    c.shared.start_threads()?;
    let mut own = place::config::ConfigLayer::default();
    own.placement.scheme = a.scheme.map(|s| match s {
        SchemeArg::Irpp => Scheme::Irpp,
        SchemeArg::Pggf => Scheme::Pggf,
    });
    own.placement.sampler = a.sampler.map(|s| match s {
        SamplerArg::Voxel => Sampler::Voxel,
        SamplerArg::Uniform => Sampler::Uniform,
    });
    own.placement.max_attempts = a.max_attempts;
    let source = Source::Generate {
        allow_partial: a.allow_partial,
    };
    let job = job(c, source, own);
    if a.dry_run {
        let cfg = job.resolve().map_err(lib_err)?;
        let plan = run::plan(&cfg).map_err(lib_err)?;
        let text = if c.shared.json {
            serde_json::to_string_pretty(&plan).map_err(|e| CliError::Run(e.to_string()))?
        } else {
            format!(
                "plan: {} ({:.6e} mm³); v_a = {:.4} by {} (absolute volume {:.4}, a/c {:.4}); target {:.6e} mm³ ({:.4}); about {:.0} particles and {:.0} surface nodes at spacing {} mm",
                plan.specimen,
                plan.specimen_volume,
                plan.mix.aggregate_fraction,
                plan.mix.route,
                plan.mix.absolute_volume_fraction,
                plan.mix.ac_fraction,
                plan.target_volume,
                plan.target_fraction,
                plan.expected_particles,
                plan.expected_surface_nodes,
                plan.surface_spacing
            )
        };
        println!("{text}");
        return Ok(());
    }
    run_job(c, &job)
}

fn import(a: ImportArgs) -> Result<(), CliError> {
    let c = &a.common;
    c.shared.start_threads()?;
    let source = Source::Import {
        csv: a.csv.clone(),
        strict: a.strict,
    };
    run_job(c, &job(c, source, place::config::ConfigLayer::default()))
}

fn coarsen(a: CoarsenArgs) -> Result<(), CliError> {
    let c = &a.common;
    c.shared.start_threads()?;
    let source = Source::Coarsen {
        fine: a.fine.clone(),
    };
    run_job(c, &job(c, source, place::config::ConfigLayer::default()))
}

/// Parses the command line and runs the tool.
pub fn run() -> Result<(), CliError> {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // one line: clap's first line without its "error: " prefix
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("bad arguments");
            let first = first.strip_prefix("error: ").unwrap_or(first);
            return Err(CliError::Input(format!("{first}; see place --help")));
        }
    };
    match cli.cmd {
        Some(Cmd::Import(a)) => import(*a),
        Some(Cmd::Coarsen(a)) => coarsen(*a),
        Some(Cmd::Info { file, json }) => {
            let i = stage::info(&file).map_err(lib_err)?;
            if json {
                let text =
                    serde_json::to_string_pretty(&i).map_err(|e| CliError::Run(e.to_string()))?;
                println!("{text}");
            } else {
                print!("{}", i.text());
            }
            Ok(())
        }
        None => generate(cli.generate),
    }
}
