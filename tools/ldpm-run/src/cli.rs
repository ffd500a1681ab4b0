//! Command line of `ldpm-run`.

use std::path::PathBuf;
use std::time::Duration;

use clap::Parser;
use ldpm_formats::cli::{CliError, Terminal, input};

use crate::args::Cli;
use ldpm_run::run::{RunError, RunOptions};
use ldpm_run::solver::Kernel;
use ldpm_run::stage::{self, Fresh, Job, Outcome, StageError, Start};

fn parse_every(s: &str) -> Result<(Option<u64>, Option<Duration>), CliError> {
    let bad = || {
        input(format!(
            "--checkpoint-every {s}: give N steps (N ≥ 1), Nm minutes or Ns seconds (at least 1 s)"
        ))
    };
    // a wall-clock cadence of at least a second (0m would checkpoint every step)
    let secs = |v: &str, unit: f64| {
        let v: f64 = v.parse().map_err(|_| bad())?;
        let t = v * unit;
        if t.is_finite() && (1.0..=1e9).contains(&t) {
            Ok(Duration::from_secs_f64(t))
        } else {
            Err(bad())
        }
    };
    if let Some(m) = s.strip_suffix('m') {
        return Ok((None, Some(secs(m, 60.0)?)));
    }
    if let Some(m) = s.strip_suffix('s') {
        return Ok((None, Some(secs(m, 1.0)?)));
    }
    let n: u64 = s.parse().map_err(|_| bad())?;
    if n == 0 {
        return Err(bad());
    }
    Ok((Some(n), None))
}

/// The stage's errors as the user reads them: with the flags they came from.
fn map_err(e: StageError, force_dt: bool) -> CliError {
    let msg = match &e {
        StageError::Override(o) => format!("--set {o}"),
        StageError::Edited { .. } => format!("--restart {e} (--force-edited)"),
        StageError::Restart { .. } | StageError::TessChanged { .. } | StageError::Checkpoint(_) => {
            format!("--restart {e}")
        }
        StageError::Setup {
            config,
            source: RunError::DtAboveStable { dt, stable },
            ..
        } => format!(
            "{config}: time.dt = {dt:.4e} s is above the stable estimate {stable:.4e} s; use dt = \"auto\", a smaller dt, or --force-dt to run it anyway"
        ),
        StageError::Run(RunError::Unstable(u)) if force_dt => format!("{u} or drop --force-dt"),
        StageError::Run(RunError::Aborted(step)) => format!(
            "stopped at step {step} by --abort-after (a testing aid: the run directory is left as a killed run leaves it)"
        ),
        _ => e.to_string(),
    };
    if e.is_input() {
        CliError::Input(msg)
    } else {
        CliError::Run(msg)
    }
}

/// The flags as a job.
fn job(cli: &Cli) -> Result<Job, CliError> {
    let (checkpoint_steps, checkpoint_wall) = match &cli.checkpoint_every {
        Some(s) => parse_every(s)?,
        None => (None, None),
    };
    let options = RunOptions {
        force_dt: cli.force_dt,
        checkpoint_steps,
        checkpoint_wall,
        abort_after: cli.abort_after,
        kernel: Kernel::parse(&cli.kernel).expect("clap checked the kernel's name"),
    };
    let start = match &cli.restart {
        Some(dir) => {
            // a restart continues what the run recorded
            let changed = [
                (!cli.set.is_empty(), "--set"),
                (cli.t_end.is_some(), "--t-end"),
            ];
            if let Some((_, flag)) = changed.iter().find(|c| c.0) {
                return Err(input(format!(
                    "{flag} with --restart: a restart continues the recorded config.toml unchanged"
                )));
            }
            if !cli.tag.is_empty() && dir.join(stage::TAGS).exists() {
                return Err(input(format!(
                    "--tag with --restart: a restart keeps the tags recorded in {}",
                    dir.join(stage::TAGS).display()
                )));
            }
            Start::Restart {
                dir: dir.clone(),
                legacy_tags: cli.tag.iter().cloned().collect(),
                force_edited: cli.force_edited,
            }
        }
        None => {
            let need = |v: &Option<PathBuf>, msg: &str| v.clone().ok_or_else(|| input(msg));
            let mut overrides = cli.set.clone();
            if let Some(t) = cli.t_end {
                // into the recorded text, so a restart continues to the same end
                overrides.push(format!("time.t_end={t:e}"));
            }
            Start::Fresh(Fresh {
                tess: need(&cli.tess, "give the .tess to run (or --restart DIR)")?,
                config: need(&cli.config, "--config: give the run configuration (TOML)")?,
                material: cli.material.clone(),
                overrides,
                dir: need(&cli.output, "-o/--output: give the run directory")?,
                tags: cli.tag.iter().cloned().collect(),
            })
        }
    };
    Ok(Job { start, options })
}

/// `--pilot`: the pass, then the proposal printed (or the report as JSON).
fn pilot(cli: &Cli, job: Job, peak: &str) -> Result<(), CliError> {
    let expected_peak = match peak.parse::<f64>() {
        Ok(f) => stage::ExpectedPeak::Load(f),
        Err(_) => stage::ExpectedPeak::FromRun(PathBuf::from(peak)),
    };
    let Start::Fresh(fresh) = job.start else {
        return Err(input("--pilot with --restart: a pilot is a new pass"));
    };
    let d0 = cli.pilot_d0.ok_or_else(|| {
        input("--pilot needs --pilot-d0: the d0 of the fine zones it proposes, mm (e.g. 4)")
    })?;
    let pj = stage::PilotJob {
        fresh,
        options: job.options,
        expected_peak,
        fine_d0: d0,
        threshold: cli.pilot_threshold,
        pad: cli.pilot_pad,
    };
    let out =
        stage::pilot(&pj, &mut Terminal::new("ldpm-run", &cli.shared)).map_err(|e| match e {
            StageError::Pilot(m) => input(format!("--pilot: {m}")),
            e => map_err(e, cli.force_dt),
        })?;
    let p = &out.report;
    if cli.shared.json {
        let text =
            ldpm_formats::report::to_json_text(p).map_err(|e| CliError::Run(e.to_string()))?;
        println!("{text}");
        return Ok(());
    }
    println!(
        "{}: pilot on {} facets, elastic to {:.4e} N in {} steps: {} facets at or above {} of their strength (largest {:.2} at x = {:.1}, y = {:.1}, z = {:.1} mm; the first facet reaches its strength at {:.4e} N)",
        out.run.dir.display(),
        p.facets,
        p.load_reached_n,
        p.steps,
        p.facets_above,
        p.threshold,
        p.max_ratio,
        p.max_position[0],
        p.max_position[1],
        p.max_position[2],
        p.first_facet_at_strength_n,
    );
    println!("  {}", p.verdict);
    for z in &p.zones {
        let r = |v: Option<[f64; 2]>| v.map_or("whole".to_string(), |[a, b]| format!("[{a}, {b}]"));
        println!(
            "  {}: x {}, y {}, z {} mm ({} marked facets, largest ratio {:.2})",
            z.name,
            r(z.x),
            r(z.y),
            r(z.z),
            z.facets_above,
            z.max_ratio
        );
    }
    println!(
        "  proposal: {}",
        out.run
            .dir
            .join(ldpm_formats::report::pilot::ZONES)
            .display()
    );
    Ok(())
}

/// Parses, runs the stage, prints its report.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    cli.shared.start_threads()?;
    let job = job(&cli)?;
    if let Some(peak) = &cli.pilot {
        return pilot(&cli, job, peak);
    }
    let out: Outcome = stage::run(&job, &mut Terminal::new("ldpm-run", &cli.shared))
        .map_err(|e| map_err(e, cli.force_dt))?;
    let report = &out.report;
    if cli.shared.json
        && let Some(summary) = &report.summary
    {
        let text = ldpm_formats::report::to_json_text(&**summary)
            .map_err(|e| CliError::Run(e.to_string()))?;
        println!("{text}");
    } else {
        println!(
            "{}: {} steps to t = {:.4e} s ({}), dt {:.3e} s, peak {:.4e} N ({:.4} MPa) at {:.4e} mm, {:.1} s wall",
            out.dir.display(),
            report.steps,
            report.t,
            report.stop_reason,
            out.dt,
            report.peak.reaction,
            report.peak.stress,
            report.peak.displacement,
            report.wall_s
        );
    }
    Ok(())
}
