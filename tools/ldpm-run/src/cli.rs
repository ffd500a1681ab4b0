//! Command line of `ldpm-run`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use ldpm_formats::cli::{CliError, Shared, input};
use ldpm_formats::report::Analysis;
use ldpm_run::config::{LawKind, RunConfig};
use ldpm_run::law::FacetLaw;
use ldpm_run::law::cusatis::{Cusatis, CusatisHistory};
use ldpm_run::law::elastic::Elastic;
use ldpm_run::run::{self, Progress, RunError, RunInputs, RunOptions, Setup};
use ldpm_run::solver::State;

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
    /// Material preset (TOML with a [material] table, e.g. pipelines/configs/materials/seed.toml);
    /// keys of the config's own [material] table override it.
    #[arg(short, long)]
    material: Option<PathBuf>,
    /// Continue the run whose checkpoint is in DIR.
    #[arg(long, value_name = "DIR")]
    restart: Option<PathBuf>,
    /// Checkpoint every N steps, or every N minutes (`10m`) or seconds (`30s`) of wall time
    /// (a restart keeps the cadence of the run it continues unless given this).
    #[arg(long, value_name = "N|Nm|Ns")]
    checkpoint_every: Option<String>,
    /// Run a fixed `time.dt` even above the stable estimate (the run then stops itself with
    /// exit status 1 when it goes unstable).
    #[arg(long)]
    force_dt: bool,
    /// Override a config value: KEY=VALUE with KEY a dotted path (time.safety=0.5,
    /// loading.rate_scale=4, plate.1.velocity=-16 for the second [[plate]]); repeatable,
    /// applied in order after --material; recorded in the run's config.toml.
    #[arg(long, value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Override `time.t_end`, s.
    #[arg(long)]
    t_end: Option<f64>,
    /// Testing aid: exit abruptly after this step, as if killed.
    #[arg(long, hide = true)]
    abort_after: Option<u64>,
    /// Tag the run for `mcstats` grouping: KEY=VALUE, repeatable (e.g. --tag geometry=cube
    /// --tag scheme=pggf-r --tag a=3.0 --tag realization=7); recorded in summary.json.
    #[arg(long, value_name = "KEY=VALUE")]
    tag: Vec<String>,
    #[command(flatten)]
    shared: Shared,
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

fn map_err(e: RunError) -> CliError {
    match e {
        RunError::Input(m) => CliError::Input(m),
        RunError::Failed(m) => CliError::Run(m),
        RunError::Aborted(step) => CliError::Run(format!(
            "stopped at step {step} by --abort-after (a testing aid: the run directory is left as a killed run leaves it)"
        )),
    }
}

/// Parses and runs.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    cli.shared.start_threads()?;
    let (checkpoint_steps, checkpoint_wall) = match &cli.checkpoint_every {
        Some(s) => parse_every(s)?,
        None => (None, None),
    };
    let options = RunOptions {
        force_dt: cli.force_dt,
        checkpoint_steps,
        checkpoint_wall,
        abort_after: cli.abort_after,
        progress: !cli.shared.quiet && std::io::stderr().is_terminal(),
    };
    let (dir, tess_path, config_text, restart) = match &cli.restart {
        Some(dir) => {
            if !cli.set.is_empty() {
                return Err(input(
                    "--set with --restart: a restart continues the recorded config.toml unchanged",
                ));
            }
            let text = std::fs::read_to_string(dir.join("config.toml"))
                .map_err(|e| input(format!("--restart {}: config.toml: {e}", dir.display())))?;
            let tess = std::fs::read_to_string(dir.join("tessellation.path")).map_err(|e| {
                input(format!(
                    "--restart {}: tessellation.path: {e}",
                    dir.display()
                ))
            })?;
            (dir.clone(), PathBuf::from(tess.trim_end()), text, true)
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
            let mut text = std::fs::read_to_string(&cfg)
                .map_err(|e| input(format!("{}: {e}", cfg.display())))?;
            if let Some(m) = &cli.material {
                let preset = std::fs::read_to_string(m)
                    .map_err(|e| input(format!("{}: {e}", m.display())))?;
                text = ldpm_run::config::merge_material_preset(&text, &preset)
                    .map_err(|e| input(format!("{} + {}: {e}", cfg.display(), m.display())))?;
            }
            let mut sets = cli.set.clone();
            if let Some(t) = cli.t_end {
                // Into the recorded text, so a restart continues to the same end.
                sets.push(format!("time.t_end={t:e}"));
            }
            let text = ldpm_run::config::apply_overrides(&text, &sets)
                .map_err(|e| input(format!("{}: {e}", cfg.display())))?;
            (out, tess, text, false)
        }
    };
    let cfg_name = match (&cli.restart, &cli.config) {
        (Some(d), _) => d.join("config.toml").display().to_string(),
        (None, Some(c)) => c.display().to_string(),
        _ => "config".into(),
    };
    if restart && cli.t_end.is_some() {
        return Err(input(
            "--t-end with --restart: a restart continues the recorded config.toml unchanged",
        ));
    }
    let config =
        RunConfig::from_toml(&config_text).map_err(|e| input(format!("{cfg_name}: {e}")))?;
    let (mut tess, checksum) = run::load_tessellation(&tess_path).map_err(map_err)?;
    let mut tags = std::collections::BTreeMap::new();
    for t in &cli.tag {
        let (k, v) = t
            .split_once('=')
            .filter(|(k, _)| !k.is_empty())
            .ok_or_else(|| input(format!("--tag {t}: give KEY=VALUE")))?;
        tags.insert(k.to_string(), v.to_string());
    }
    // A restart keeps the tags recorded at the start of the run (run directories written
    // before tags.json existed take them from --tag).
    let tags_file = dir.join("tags.json");
    if restart && tags_file.exists() {
        if !cli.tag.is_empty() {
            return Err(input(format!(
                "--tag with --restart: a restart keeps the tags recorded in {}",
                tags_file.display()
            )));
        }
        let text = std::fs::read_to_string(&tags_file)
            .map_err(|e| input(format!("{}: {e}", tags_file.display())))?;
        tags = serde_json::from_str(&text).map_err(|e| {
            input(format!(
                "{}: {e}; it holds the run's tags as {{\"KEY\": \"VALUE\"}}",
                tags_file.display()
            ))
        })?;
    }

    let ctx = Ctx {
        tags,
        cli: &cli,
        options: &options,
        dir: &dir,
        tess_path: &tess_path,
        checksum,
        config_text: &config_text,
        cfg_name: &cfg_name,
        restart,
    };
    match config.material.law {
        LawKind::Elastic => {
            let law = Elastic::new(config.material.e0, config.material.alpha);
            let (setup, law) = build(&ctx, tess, config, |_| law)?;
            let none = |_: &State<()>| Vec::new();
            let null = |_: &State<()>| None;
            drive(&ctx, &setup, &law, &none, &null, None)
        }
        LawKind::Cusatis => {
            let params = config
                .material
                .cusatis()
                .map_err(|e| input(format!("{cfg_name}: {e}")))?;
            let beam = config.analysis.beam_crack;
            let bbox = tess.specimen.bbox();
            let d0 = tess.d0;
            let mut unused = Vec::new();
            let materials = std::mem::take(&mut tess.materials);
            let (setup, law) = build(&ctx, tess, config, |model| {
                let (law, u) = Cusatis::with_fields(params, &materials, model);
                unused = u;
                law
            })?;
            let model = &setup.model;
            let arrays =
                |s: &State<CusatisHistory>| ldpm_run::analysis::cusatis_arrays(model, &law, s);
            let post = |s: &State<CusatisHistory>| {
                let w = ldpm_run::analysis::crack_openings(model, &law, s);
                let wmax = w.iter().copied().fold(0.0, f64::max);
                Some(Analysis {
                    dissipated_energy_nmm: ldpm_run::analysis::dissipated_energy(model, &law, s),
                    max_crack_opening_mm: wmax,
                    unused_material_fields: unused.clone(),
                    beam_crack: beam.then(|| {
                        ldpm_run::analysis::beam_crack(model, &w, bbox[2], bbox[0], d0.max(1.0))
                    }),
                })
            };
            let dissipation =
                |s: &State<CusatisHistory>| ldpm_run::analysis::facet_dissipation(model, &law, s);
            drive(&ctx, &setup, &law, &arrays, &post, Some(&dissipation))
        }
    }
}

/// Builds the setup (model, constraints, time step) and the law, then drops the
/// tessellation: a run keeps only the model.
fn build<L: FacetLaw>(
    ctx: &Ctx<'_>,
    tess: ldpm_formats::tessellation::Tessellation,
    config: RunConfig,
    make_law: impl FnOnce(&ldpm_run::model::Model) -> L,
) -> Result<(Setup, L), CliError> {
    let vertices = (!config.output.no_vtk).then(|| ldpm_run::model::facet_vertices(&tess));
    let r = Setup::with_law(
        &tess,
        vertices.as_deref(),
        config,
        make_law,
        ctx.options.force_dt,
    )
    .map_err(|e| match e {
        RunError::Input(m) => input(format!("{}: {m}", ctx.cfg_name)),
        other => map_err(other),
    });
    drop(vertices);
    drop(tess);
    r
}

struct Ctx<'a> {
    tags: std::collections::BTreeMap<String, String>,
    cli: &'a Cli,
    options: &'a RunOptions,
    dir: &'a Path,
    tess_path: &'a Path,
    checksum: u64,
    config_text: &'a str,
    cfg_name: &'a str,
    restart: bool,
}

type Arrays<'a, H> = &'a (dyn Fn(&State<H>) -> ldpm_run::output::ExtraFacetArrays + Sync);
type Post<'a, H> = &'a (dyn Fn(&State<H>) -> Option<Analysis> + Sync);
type Dissipation<'a, H> = Option<ldpm_run::run::FacetEnergies<'a, H>>;

fn drive<L: FacetLaw>(
    ctx: &Ctx<'_>,
    setup: &Setup,
    law: &L,
    arrays: Arrays<'_, L::History>,
    post: Post<'_, L::History>,
    dissipation: Dissipation<'_, L::History>,
) -> Result<(), CliError> {
    let resume = if ctx.restart {
        let ck = run::load_checkpoint::<L::History>(ctx.dir).map_err(map_err)?;
        if ck.tess_checksum != ctx.checksum {
            return Err(input(format!(
                "--restart {}: {} changed since the checkpoint (checksum differs); restart needs the same tessellation",
                ctx.dir.display(),
                ctx.tess_path.display()
            )));
        }
        Some(ck)
    } else {
        None
    };
    let dir = ctx.dir;
    std::fs::create_dir_all(dir).map_err(|e| CliError::Run(format!("{}: {e}", dir.display())))?;
    if !ctx.restart {
        let write = |name: &str, text: &str| {
            ldpm_formats::container::write_atomic(&dir.join(name), |w| {
                std::io::Write::write_all(w, text.as_bytes())
            })
        };
        write("config.toml", ctx.config_text)?;
        let tags =
            serde_json::to_string_pretty(&ctx.tags).map_err(|e| CliError::Run(e.to_string()))?;
        write("tags.json", &tags)?;
        write(
            "tessellation.path",
            &format!("{}\n", ctx.tess_path.display()),
        )?;
    }
    let tess_str = ctx.tess_path.to_string_lossy().into_owned();
    let inputs = RunInputs {
        setup,
        law,
        dir,
        tess: (&tess_str, ctx.checksum),
        config_toml: ctx.config_text,
        options: ctx.options,
        extra_arrays: arrays,
        analysis: post,
        dissipation,
        assumptions: setup.config.assumptions(ctx.config_text),
        tags: ctx.tags.clone(),
    };
    let report = if ctx.options.progress {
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
    let ke = report.monitor.kinetic_ratio_prepeak;
    let ke_error = setup.config.end.kinetic_error;
    if ke_error > 0.0 && ke > ke_error {
        return Err(CliError::Run(format!(
            "{}: kinetic energy reached {:.1} % of the external work before the peak (end.kinetic_error = {:.1} %): the response is dynamic, not quasi-static; lower the loading rate (outputs kept)",
            dir.display(),
            100.0 * ke,
            100.0 * ke_error
        )));
    }
    if ke > setup.config.end.kinetic_warning && !ctx.cli.shared.quiet {
        eprintln!(
            "ldpm-run: warning: kinetic energy reached {:.1} % of the external work before the peak (limit {:.1} %); lower the loading rate or check the result",
            100.0 * ke,
            100.0 * setup.config.end.kinetic_warning
        );
    }
    if ctx.cli.shared.json
        && let Some(summary) = &report.summary
    {
        let text = ldpm_formats::report::to_json_text(&**summary)
            .map_err(|e| CliError::Run(e.to_string()))?;
        println!("{text}");
    } else {
        println!(
            "{}: {} steps to t = {:.4e} s ({}), dt {:.3e} s, peak {:.4e} N ({:.4} MPa) at {:.4e} mm, {:.1} s wall",
            dir.display(),
            report.steps,
            report.t,
            report.stop_reason,
            setup.dt,
            report.peak.reaction,
            report.peak.stress,
            report.peak.displacement,
            report.wall_s
        );
    }
    Ok(())
}
