//! Command line of `ldpm-run`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use ldpm_formats::cli::{CliError, input, set_threads};
use ldpm_run::config::RunConfig;
use ldpm_run::law::elastic::Elastic;
use ldpm_run::run::{self, Progress, RunError, RunInputs, RunOptions, Setup};

/// Explicit dynamic LDPM solver: runs a tessellation under a TOML run configuration and
/// writes a run directory (curve.csv, summary.json, VTK snapshots + run.pvd, checkpoints).
#[derive(Parser, Debug)]
#[command(name = "ldpm-run", version, about)]
struct Cli {
    /// The `.tess` to run (not needed with --restart).
    tess: Option<PathBuf>,
    /// Run configuration (TOML; see pipelines/configs/runs/ and docs/ldpm-run.md).
    #[arg(short, long)]
    config: Option<PathBuf>,
    /// Run directory (created; existing outputs in it are replaced).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Continue the run whose checkpoint is in DIR.
    #[arg(long, value_name = "DIR")]
    restart: Option<PathBuf>,
    /// Checkpoint every N steps, or every N minutes (`10m`) or seconds (`30s`) of wall time.
    #[arg(long, value_name = "N|Nm|Ns")]
    checkpoint_every: Option<String>,
    /// Run a fixed `time.dt` even above the stable estimate (the run then stops itself with
    /// exit status 1 when it goes unstable).
    #[arg(long)]
    force_dt: bool,
    /// Override `time.t_end`, s.
    #[arg(long)]
    t_end: Option<f64>,
    /// Testing aid: exit abruptly after this step, as if killed.
    #[arg(long, hide = true)]
    abort_after: Option<u64>,
    /// Print the summary JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
    /// Worker threads (0 = all cores). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

struct Bar(ProgressBar);

impl Progress for Bar {
    fn update(&mut self, fraction: f64, step: u64) {
        self.0.set_position((fraction * 1000.0) as u64);
        self.0.set_message(format!("step {step}"));
    }
}

fn parse_every(s: &str) -> Result<(Option<u64>, Option<Duration>), CliError> {
    let bad = || {
        input(format!(
            "--checkpoint-every {s}: give N steps, Nm minutes or Ns seconds"
        ))
    };
    if let Some(m) = s.strip_suffix('m') {
        let v: f64 = m.parse().map_err(|_| bad())?;
        return Ok((None, Some(Duration::from_secs_f64(v * 60.0))));
    }
    if let Some(m) = s.strip_suffix('s') {
        let v: f64 = m.parse().map_err(|_| bad())?;
        return Ok((None, Some(Duration::from_secs_f64(v))));
    }
    let n: u64 = s.parse().map_err(|_| bad())?;
    if n == 0 {
        return Err(bad());
    }
    Ok((Some(n), None))
}

fn map_err(e: RunError) -> CliError {
    match e {
        RunError::Input(m) => CliError::Input(m),
        RunError::Failed(m) => CliError::Run(m),
    }
}

/// Parses and runs.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    set_threads(cli.threads)?;
    let (checkpoint_steps, checkpoint_wall) = match &cli.checkpoint_every {
        Some(s) => parse_every(s)?,
        None => (None, None),
    };
    let options = RunOptions {
        force_dt: cli.force_dt,
        checkpoint_steps,
        checkpoint_wall,
        abort_after: cli.abort_after,
        progress: !cli.quiet && std::io::stderr().is_terminal(),
    };
    let (dir, tess_path, config_text, resume) = match &cli.restart {
        Some(dir) => {
            let ck = run::load_checkpoint::<()>(dir).map_err(map_err)?;
            (
                dir.clone(),
                PathBuf::from(&ck.tess_path),
                ck.config_toml.clone(),
                Some(ck),
            )
        }
        None => {
            let tess = cli
                .tess
                .clone()
                .ok_or_else(|| input("give the .tess to run (or --restart DIR)"))?;
            let cfg = cli
                .config
                .clone()
                .ok_or_else(|| input("--config: give the run configuration (TOML)"))?;
            let out = cli
                .output
                .clone()
                .ok_or_else(|| input("-o/--output: give the run directory"))?;
            let text = std::fs::read_to_string(&cfg)
                .map_err(|e| input(format!("{}: {e}", cfg.display())))?;
            (out, tess, text, None)
        }
    };
    let cfg_name = cli
        .config
        .as_deref()
        .unwrap_or(Path::new("config.toml"))
        .display()
        .to_string();
    let mut config =
        RunConfig::from_toml(&config_text).map_err(|e| input(format!("{cfg_name}: {e}")))?;
    if let Some(t) = cli.t_end {
        config.time.t_end = t;
        config
            .validate()
            .map_err(|e| input(format!("--t-end: {e}")))?;
    }
    let (tess, checksum) = run::load_tessellation(&tess_path).map_err(map_err)?;
    if let Some(ck) = &resume
        && ck.tess_checksum != checksum
    {
        return Err(input(format!(
            "--restart {}: {} changed since the checkpoint (checksum differs); restart needs the same tessellation",
            dir.display(),
            tess_path.display()
        )));
    }
    let law = Elastic::new(config.material.e0, config.material.alpha);
    let vertices = (!config.output.no_vtk).then(|| ldpm_run::model::facet_vertices(&tess));
    let setup = Setup::new(&tess, vertices.as_deref(), config, &law, options.force_dt).map_err(
        |e| match e {
            RunError::Input(m) => input(format!("{}: {m}", cfg_name)),
            other => map_err(other),
        },
    )?;
    std::fs::create_dir_all(&dir).map_err(|e| CliError::Run(format!("{}: {e}", dir.display())))?;
    if resume.is_none() {
        ldpm_formats::container::write_atomic(&dir.join("config.toml"), |w| {
            std::io::Write::write_all(w, config_text.as_bytes())
        })?;
    }
    let tess_str = tess_path.to_string_lossy().into_owned();
    let extra = |_: &ldpm_run::solver::State<()>| Vec::new();
    let inputs = RunInputs {
        setup: &setup,
        law: &law,
        dir: &dir,
        tess: (&tess_str, checksum),
        config_toml: &config_text,
        options: &options,
        extra_arrays: &extra,
    };
    let report = if options.progress {
        let pb = ProgressBar::new(1000);
        if let Ok(st) = ProgressStyle::with_template("{bar:40} {percent}% {msg} ETA {eta}") {
            pb.set_style(st);
        }
        let mut bar = Bar(pb);
        let r = run::run(&inputs, resume, &mut bar);
        bar.0.finish_and_clear();
        r
    } else {
        run::run(&inputs, resume, &mut ())
    }
    .map_err(map_err)?;
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
    if cli.json {
        println!("{summary}");
    } else {
        println!(
            "{}: {} steps to t = {:.4e} s ({}), dt {:.3e} s, peak {:.4e} N at {:.4e} mm, {:.1} s wall",
            dir.display(),
            report.steps,
            report.t,
            report.stop_reason,
            setup.dt,
            report.peak.reaction,
            report.peak.displacement,
            report.wall_s
        );
    }
    Ok(())
}
