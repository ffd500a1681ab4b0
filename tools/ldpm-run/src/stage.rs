//! The stage: a [`Job`] (where the run comes from, where it goes, how it is run) in,
//! [`run`], an [`Outcome`] out; progress and warnings go to an [`Observer`].
//!
//! Everything between the command line and the step loop lives here: composing the config
//! (preset, overrides), reading a restart directory, loading the tessellation, choosing the
//! law and its post-processing, writing the run's inputs into its directory, and the
//! kinetic-energy check at the end. The CLI only translates flags into a [`Job`] and
//! [`StageError`]s into messages that name the flags.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ldpm_formats::report::Analysis;
use ldpm_formats::stage::{Event, Observer};
use ldpm_formats::tessellation::Tessellation;

use crate::config::{LawKind, OverrideError, RunConfig};
use crate::law::FacetLaw;
use crate::law::cusatis::{Cusatis, CusatisHistory};
use crate::law::elastic::Elastic;
use crate::run::{self, RunError, RunInputs, RunOptions, RunReport, Setup};
use crate::rundir;
use crate::solver::State;

/// Where a run comes from.
#[derive(Debug, Clone)]
pub enum Start {
    /// A new run.
    Fresh(Fresh),
    /// Continue the run whose checkpoint is in `dir`, under its recorded `config.toml`,
    /// tessellation and `tags.json` (checked against [`rundir::INPUTS`]).
    Restart {
        /// The run directory.
        dir: PathBuf,
        /// Tags of a run directory written before `tags.json` existed (ignored otherwise).
        legacy_tags: BTreeMap<String, String>,
        /// Continue under an edited `config.toml` (recorded in [`rundir::INPUTS`]).
        force_edited: bool,
    },
}

/// A new run's inputs.
#[derive(Debug, Clone)]
pub struct Fresh {
    /// The `.tess` to run.
    pub tess: PathBuf,
    /// The run configuration (TOML).
    pub config: PathBuf,
    /// A material preset merged under the config's `[material]` table.
    pub material: Option<PathBuf>,
    /// `KEY=VALUE` overrides applied in order after the preset (recorded in the run's
    /// `config.toml`, so a restart continues under them).
    pub overrides: Vec<String>,
    /// The run directory (created; the outputs of an earlier run in it are removed first,
    /// other files are left alone).
    pub dir: PathBuf,
    /// Tags for `mcstats` grouping (recorded in `tags.json` and `summary.json`).
    pub tags: BTreeMap<String, String>,
}

/// One run: where from and how.
#[derive(Debug, Clone)]
pub struct Job {
    /// New run or restart.
    pub start: Start,
    /// Options that are not physics (step forcing, checkpoints, the abort testing aid).
    pub options: RunOptions,
}

/// What a finished run returns.
#[derive(Debug)]
pub struct Outcome {
    /// The run directory.
    pub dir: PathBuf,
    /// The report (steps, peak, stop reason, the summary written to `summary.json`).
    pub report: RunReport,
    /// The time step used, s.
    pub dt: f64,
}

/// Why a stage did not complete. Input errors name the file (and the key or override);
/// none names a command-line flag.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    /// A file could not be read, or its contents are not a valid run configuration.
    #[error("{file}: {problem}")]
    Config {
        /// The file (or `a + b` for a config merged with a preset).
        file: String,
        /// What is wrong.
        problem: String,
    },
    /// An override was refused.
    #[error("{0}")]
    Override(OverrideError),
    /// The run directory cannot be made where asked (checked before any work).
    #[error("{0}")]
    Output(String),
    /// The restart directory lacks a file, or a file in it is unreadable.
    #[error("{}: {file}: {problem}", dir.display())]
    Restart {
        /// The run directory.
        dir: PathBuf,
        /// The file in it.
        file: String,
        /// What is wrong.
        problem: String,
    },
    /// An input of a restart changed since the run started.
    #[error(
        "{}: {file} changed since the run started (checksum {found}, recorded {recorded} in {}); a restart continues the run under its recorded inputs: undo the edit, start a new run, or continue anyway with the edit recorded",
        dir.display(),
        rundir::INPUTS
    )]
    Edited {
        /// The run directory.
        dir: PathBuf,
        /// The file in it.
        file: String,
        /// Recorded checksum.
        recorded: String,
        /// Checksum now.
        found: String,
    },
    /// The tessellation changed since the checkpoint.
    #[error(
        "{}: {} changed since the checkpoint (checksum differs); restart needs the same tessellation",
        dir.display(),
        tess.display()
    )]
    TessChanged {
        /// The run directory.
        dir: PathBuf,
        /// The tessellation it records.
        tess: PathBuf,
    },
    /// The tessellation could not be loaded (the message names the file).
    #[error("{0}")]
    Tessellation(String),
    /// The checkpoint of a restart could not be loaded.
    #[error("{0}")]
    Checkpoint(RunError),
    /// The configuration cannot be set up on this tessellation (node sets, masses, time
    /// step): either may be at fault, so both are named.
    #[error("{config} on {}: {source}", tess.display())]
    Setup {
        /// The configuration's file.
        config: String,
        /// The tessellation.
        tess: PathBuf,
        /// What is wrong.
        source: RunError,
    },
    /// The run itself failed (unstable step, I/O, the abort testing aid).
    #[error("{0}")]
    Run(RunError),
    /// The run completed but was dynamic before its peak: kinetic energy above
    /// `end.kinetic_error` of the external work. The outputs are kept.
    #[error(
        "{}: kinetic energy reached {:.1} % of the external work before the peak (end.kinetic_error = {:.1} %): the response is dynamic, not quasi-static; lower the loading rate (outputs kept)",
        dir.display(),
        100.0 * ratio,
        100.0 * limit
    )]
    Dynamic {
        /// The run directory.
        dir: PathBuf,
        /// Kinetic energy over external work before the peak.
        ratio: f64,
        /// `end.kinetic_error`.
        limit: f64,
    },
    /// A pilot's inputs cannot make a pilot (the message names the value and the fix).
    #[error("{0}")]
    Pilot(String),
    /// A pilot's elastic pass ended before the load reached the expected peak.
    #[error(
        "{}: the pilot's elastic pass ended ({stop}) at {reached:.4e} N, below the expected peak load {expected:.4e} N; raise time.t_end or end.max_displacement (--set), or check the expected load (outputs kept)",
        dir.display()
    )]
    PilotShort {
        /// The run directory.
        dir: PathBuf,
        /// Why the pass stopped.
        stop: String,
        /// The largest load reached, N.
        reached: f64,
        /// The expected peak load, N.
        expected: f64,
    },
    /// A zoned run stopped: a facet held elastic reached `zones.strength_error` of the
    /// strength the full law would give it. The outputs are kept.
    #[error(
        "{}: the scene needs a larger fine zone: an elastic facet at x = {:.1}, y = {:.1}, z = {:.1} mm reached {:.2} of its strength at step {} (zones.strength_error = {}); widen the zone there or run that region with the full law (outputs kept)",
        dir.display(),
        position[0],
        position[1],
        position[2],
        ratio,
        step,
        limit
    )]
    Strength {
        /// The run directory.
        dir: PathBuf,
        /// The facet's centroid, mm.
        position: [f64; 3],
        /// Its stress-to-strength ratio.
        ratio: f64,
        /// The step.
        step: u64,
        /// `zones.strength_error`.
        limit: f64,
    },
}

impl StageError {
    /// Whether the error is the input's (exit status 2) rather than the run's (1).
    pub fn is_input(&self) -> bool {
        match self {
            StageError::Config { .. }
            | StageError::Output(_)
            | StageError::Override(_)
            | StageError::Restart { .. }
            | StageError::Edited { .. }
            | StageError::TessChanged { .. }
            | StageError::Tessellation(_)
            | StageError::Pilot(_)
            | StageError::Checkpoint(_) => true,
            StageError::Setup { source, .. } | StageError::Run(source) => {
                matches!(source, RunError::Input(_) | RunError::DtAboveStable { .. })
            }
            StageError::Dynamic { .. }
            | StageError::Strength { .. }
            | StageError::PilotShort { .. } => false,
        }
    }
}

/// A job's inputs once read: the config text as it will be recorded, and the rest.
struct Resolved {
    dir: PathBuf,
    tess: PathBuf,
    /// The tessellation as the summary names it (as first given).
    tess_given: String,
    text: String,
    name: String,
    tags: BTreeMap<String, String>,
    restart: bool,
    /// A new run's sources; a restart's record (if the run wrote one: a restart that got
    /// this far under a `config.toml` of another checksum was told to go on).
    sources: Option<rundir::Sources>,
    record: Option<rundir::InputsRecord>,
}

/// A file's record for [`rundir::Sources`].
fn file_record(path: &Path, text: &str) -> rundir::FileRecord {
    rundir::FileRecord {
        path: rundir::absolute(path),
        checksum: rundir::text_checksum(text),
    }
}

fn read(path: &Path) -> Result<String, StageError> {
    std::fs::read_to_string(path).map_err(|e| StageError::Config {
        file: path.display().to_string(),
        problem: e.to_string(),
    })
}

/// The config text of a new run: the config, the preset merged under its `[material]`,
/// then the overrides.
pub fn compose(fresh: &Fresh) -> Result<String, StageError> {
    compose_with_sources(fresh).map(|(text, _)| text)
}

/// [`compose`], and the record of the files it read (each read once).
fn compose_with_sources(fresh: &Fresh) -> Result<(String, rundir::Sources), StageError> {
    let config = read(&fresh.config)?;
    let mut sources = rundir::Sources {
        config: file_record(&fresh.config, &config),
        material: None,
        overrides: fresh.overrides.clone(),
    };
    let mut text = config;
    if let Some(m) = &fresh.material {
        let preset = read(m)?;
        sources.material = Some(file_record(m, &preset));
        text = crate::config::merge_material_preset(&text, &preset).map_err(|problem| {
            StageError::Config {
                file: format!("{} + {}", fresh.config.display(), m.display()),
                problem,
            }
        })?;
    }
    let text =
        crate::config::apply_overrides(&text, &fresh.overrides).map_err(|e| match e.set {
            Some(_) => StageError::Override(e),
            None => StageError::Config {
                file: fresh.config.display().to_string(),
                problem: e.problem,
            },
        })?;
    Ok((text, sources))
}

/// The input a new run's config error comes from: an override (the first that breaks a
/// config that is valid without them), the material preset (a key or value of its own
/// `[material]`), else the config file, with the line of its own text where it has one (the
/// composed text's lines are not the file's once a preset is merged).
fn blame(f: &Fresh, problem: String) -> StageError {
    let config = |problem| StageError::Config {
        file: f.config.display().to_string(),
        problem,
    };
    let without_line = |p: &str| match p.strip_prefix("line ") {
        Some(rest) => rest.split_once(": ").map_or(p, |(_, m)| m).to_string(),
        None => p.to_string(),
    };
    if !f.overrides.is_empty() {
        let bare = Fresh {
            overrides: Vec::new(),
            ..f.clone()
        };
        if let Ok(base) = compose(&bare)
            && RunConfig::from_toml(&base).is_ok()
        {
            for k in 1..=f.overrides.len() {
                let Ok(text) = crate::config::apply_overrides(&base, &f.overrides[..k]) else {
                    break;
                };
                if let Err(p) = RunConfig::from_toml(&text) {
                    return StageError::Override(OverrideError {
                        set: Some(f.overrides[k - 1].clone()),
                        problem: without_line(&p),
                    });
                }
            }
        }
    }
    if let Some(m) = &f.material
        && let Ok(text) = std::fs::read_to_string(m)
        && let Some(p) = crate::config::preset_problem(&text)
    {
        return StageError::Config {
            file: m.display().to_string(),
            problem: p,
        };
    }
    if f.material.is_some()
        && let Ok(text) = std::fs::read_to_string(&f.config)
        && let Err(own) = RunConfig::from_toml(&text)
        && without_line(&own) == without_line(&problem)
    {
        return config(own);
    }
    match &f.material {
        Some(m) => StageError::Config {
            file: format!("{} + {}", f.config.display(), m.display()),
            problem: without_line(&problem),
        },
        None => config(problem),
    }
}

fn resolve(start: &Start) -> Result<Resolved, StageError> {
    match start {
        Start::Fresh(f) => {
            // before any work: a run directory under a file fails only after the setup
            ldpm_formats::container::check_dir_output(&f.dir).map_err(StageError::Output)?;
            let (text, sources) = compose_with_sources(f)?;
            Ok(Resolved {
                dir: f.dir.clone(),
                tess: f.tess.clone(),
                tess_given: f.tess.to_string_lossy().into_owned(),
                text,
                name: f.config.display().to_string(),
                tags: f.tags.clone(),
                restart: false,
                sources: Some(sources),
                record: None,
            })
        }
        Start::Restart {
            dir,
            legacy_tags,
            force_edited,
        } => {
            let file = |name: &str| {
                std::fs::read_to_string(dir.join(name)).map_err(|e| StageError::Restart {
                    dir: dir.clone(),
                    file: name.into(),
                    problem: e.to_string(),
                })
            };
            for (name, what) in [
                (run::CHECKPOINT, "the state to continue from"),
                (
                    "curve.csv.part",
                    "the curve so far, which the restart continues",
                ),
            ] {
                if !dir.join(name).is_file() {
                    let done = dir.join("curve.csv").is_file();
                    return Err(StageError::Restart {
                        dir: dir.clone(),
                        file: name.into(),
                        problem: if done {
                            "missing: the run is complete (curve.csv); nothing to restart".into()
                        } else {
                            format!("missing ({what}); start the run again")
                        },
                    });
                }
            }
            // a curve begun by a build with other columns cannot be continued (checked here,
            // before any work; its first line only: the curve can be long)
            let columns = crate::config::CURVE_COLUMNS.join(",");
            let mut first = String::new();
            std::fs::File::open(dir.join("curve.csv.part"))
                .and_then(|f| {
                    std::io::BufRead::read_line(&mut std::io::BufReader::new(f), &mut first)
                })
                .map_err(|e| StageError::Restart {
                    dir: dir.clone(),
                    file: "curve.csv.part".into(),
                    problem: e.to_string(),
                })?;
            let first = first.trim_end_matches(['\n', '\r']);
            if !(first == columns || first.starts_with(&format!("{columns},"))) {
                return Err(StageError::Restart {
                    dir: dir.clone(),
                    file: "curve.csv.part".into(),
                    problem: format!(
                        "its columns begin '{}', not this ldpm-run's '{columns}' (the run was started by another version); finish it with that version, or start it again",
                        first.chars().take(200).collect::<String>()
                    ),
                });
            }
            let text = file("config.toml")?;
            let record: Option<rundir::InputsRecord> = if dir.join(rundir::INPUTS).exists() {
                let r: rundir::InputsRecord = serde_json::from_str(&file(rundir::INPUTS)?)
                    .map_err(|e| StageError::Restart {
                        dir: dir.clone(),
                        file: rundir::INPUTS.into(),
                        problem: format!(
                            "{e}; it is the record of the run's inputs its start wrote"
                        ),
                    })?;
                if r.format_version > rundir::INPUTS_VERSION {
                    return Err(StageError::Restart {
                        dir: dir.clone(),
                        file: rundir::INPUTS.into(),
                        problem: format!(
                            "format_version {} is newer than this ldpm-run reads ({}); restart with the version that started the run",
                            r.format_version,
                            rundir::INPUTS_VERSION
                        ),
                    });
                }
                Some(r)
            } else {
                None
            };
            let (tess, tess_given) = match &record {
                Some(r) => {
                    let found = rundir::text_checksum(&text);
                    if found != r.config_checksum && !force_edited {
                        return Err(StageError::Edited {
                            dir: dir.clone(),
                            file: "config.toml".into(),
                            recorded: r.config_checksum.clone(),
                            found,
                        });
                    }
                    let t = rundir::find_tessellation(dir, &r.tessellation).map_err(|problem| {
                        StageError::Restart {
                            dir: dir.clone(),
                            file: rundir::INPUTS.into(),
                            problem,
                        }
                    })?;
                    (t, r.tessellation.given.clone())
                }
                None => {
                    let given = file("tessellation.path")?.trim_end().to_string();
                    (rundir::legacy_tessellation(dir, &given), given)
                }
            };
            let tags = if dir.join(TAGS).exists() {
                serde_json::from_str(&file(TAGS)?).map_err(|e| StageError::Restart {
                    dir: dir.clone(),
                    file: TAGS.into(),
                    problem: format!("{e}; it holds the run's tags as {{\"KEY\": \"VALUE\"}}"),
                })?
            } else {
                legacy_tags.clone()
            };
            Ok(Resolved {
                dir: dir.clone(),
                tess,
                tess_given,
                text,
                name: dir.join("config.toml").display().to_string(),
                tags,
                restart: true,
                sources: None,
                record,
            })
        }
    }
}

/// The run's tags, recorded at its start.
pub const TAGS: &str = "tags.json";

/// Runs a job to its end: reads and validates its inputs, runs or continues the
/// simulation, writes the run directory, and checks that the run stayed quasi-static.
pub fn run(job: &Job, observer: &mut dyn Observer) -> Result<Outcome, StageError> {
    execute(job, None, observer)
}

/// A pilot (`ldpm-run --pilot`, [`crate::pilot`]): an elastic pass of a (coarse) model to the
/// expected peak load under a run config's loading, and the fine zones it asks for.
#[derive(Debug, Clone)]
pub struct PilotJob {
    /// The pass's inputs (the run config's loading; `end.max_load` and
    /// `end.post_peak_fraction = 0` are added to its overrides).
    pub fresh: Fresh,
    /// Options that are not physics.
    pub options: RunOptions,
    /// The expected peak load.
    pub expected_peak: ExpectedPeak,
    /// d_0 of the proposed fine zones, mm (below the model's).
    pub fine_d0: f64,
    /// Ratio marking a facet (default: the config's `zones.strength_error`).
    pub threshold: Option<f64>,
    /// Margin of fine particles around the marked facets, mm (default 0: `place`'s
    /// transition band is the margin, see [`crate::pilot`]).
    pub pad: Option<f64>,
}

/// Where a pilot's expected peak load comes from.
#[derive(Debug, Clone)]
pub enum ExpectedPeak {
    /// A load, N (the loading body's reaction).
    Load(f64),
    /// The peak of a finished run (its `summary.json`), e.g. the coarse model's own run
    /// with the full law.
    FromRun(PathBuf),
}

/// What a pilot returns: the pass (its run directory holds `pilot.json` and `zones.toml`
/// beside the run's own files) and the report.
#[derive(Debug)]
pub struct PilotOutcome {
    /// The elastic pass.
    pub run: Outcome,
    /// The proposal.
    pub report: ldpm_formats::report::pilot::PilotReport,
}

/// A pilot's part in [`execute`]: the fine d_0 to check against the model's before any work,
/// and what the pass hands back (the ratio and centroid of every facet at its end, the
/// model's extent, d_0 and d_a, the config's `zones.strength_error`).
#[derive(Default)]
struct PilotCapture {
    fine_d0: f64,
    facets: std::sync::Mutex<Vec<crate::pilot::FacetRatio>>,
    extent: [f64; 3],
    d0: f64,
    da: f64,
    strength_error: f64,
}

/// Runs a [`PilotJob`]: the elastic pass, then the proposal written into its run directory.
pub fn pilot(job: &PilotJob, observer: &mut dyn Observer) -> Result<PilotOutcome, StageError> {
    use ldpm_formats::report::pilot::{REPORT, ZONES};
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let (expected_peak, source) = match &job.expected_peak {
        ExpectedPeak::Load(f) => (*f, None),
        ExpectedPeak::FromRun(dir) => {
            let file = dir.join("summary.json");
            let s: ldpm_formats::report::RunSummary = ldpm_formats::report::read_json(&file)
                .map_err(|e| {
                    StageError::Pilot(format!(
                        "{e} (the expected peak is read from a finished run's summary.json)"
                    ))
                })?;
            (s.peak.force_n, Some(file.display().to_string()))
        }
    };
    if !positive(expected_peak) {
        return Err(StageError::Pilot(format!(
            "the expected peak load {expected_peak} N{} must be a positive load (the loading body's reaction at the peak, in N)",
            source
                .as_ref()
                .map_or(String::new(), |f| format!(" (peak.force_N of {f})"))
        )));
    }
    if !positive(job.fine_d0) {
        return Err(StageError::Pilot(format!(
            "the fine zones' d0 {} mm must be a positive size",
            job.fine_d0
        )));
    }
    if let Some(t) = job.threshold.filter(|&t| !positive(t)) {
        return Err(StageError::Pilot(format!(
            "the threshold {t} must be a positive stress-to-strength ratio (e.g. 0.8)"
        )));
    }
    if let Some(p) = job.pad.filter(|&p| !(p.is_finite() && p >= 0.0)) {
        return Err(StageError::Pilot(format!(
            "the margin {p} mm must be a size ≥ 0"
        )));
    }
    let mut fresh = job.fresh.clone();
    fresh
        .overrides
        .push(format!("end.max_load={expected_peak:e}"));
    fresh.overrides.push("end.post_peak_fraction=0".into());
    let pass = Job {
        start: Start::Fresh(fresh),
        options: job.options.clone(),
    };
    let mut capture = PilotCapture {
        fine_d0: job.fine_d0,
        ..Default::default()
    };
    let run = execute(&pass, Some(&mut capture), observer)?;
    let report = &run.report;
    if report.stop_reason != "max_load" {
        return Err(StageError::PilotShort {
            dir: run.dir.clone(),
            stop: report.stop_reason.clone(),
            reached: report.peak.reaction,
            expected: expected_peak,
        });
    }
    let facets = std::mem::take(&mut *capture.facets.lock().expect("pilot capture"));
    let proposal = crate::pilot::report(crate::pilot::Pass {
        tessellation: job.fresh.tess.to_string_lossy().into_owned(),
        expected_peak_n: expected_peak,
        expected_peak_from: source,
        load_reached_n: report.peak.reaction,
        steps: report.steps,
        model_d0_mm: capture.d0,
        fine_d0_mm: job.fine_d0,
        da_mm: capture.da,
        threshold: job.threshold.unwrap_or(capture.strength_error),
        pad_mm: job.pad.unwrap_or(0.0),
        facets: &facets,
        extent: capture.extent,
    });
    let io = |e: ldpm_formats::Error| StageError::Run(e.into());
    ldpm_formats::report::write_json(&run.dir.join(REPORT), &proposal).map_err(io)?;
    let text = proposal.zones_toml();
    ldpm_formats::container::write_atomic(&run.dir.join(ZONES), |w| {
        std::io::Write::write_all(w, text.as_bytes())
    })
    .map_err(io)?;
    Ok(PilotOutcome {
        run,
        report: proposal,
    })
}

fn execute(
    job: &Job,
    mut pilot: Option<&mut PilotCapture>,
    observer: &mut dyn Observer,
) -> Result<Outcome, StageError> {
    let r = resolve(&job.start)?;
    let config = RunConfig::from_toml(&r.text).map_err(|problem| match &job.start {
        Start::Fresh(f) => blame(f, problem),
        Start::Restart { .. } => StageError::Config {
            file: r.name.clone(),
            problem,
        },
    })?;
    if pilot.is_some() && config.material.law == LawKind::Elastic {
        return Err(StageError::Pilot(format!(
            "{}: material.law = \"elastic\": the pilot compares each facet's elastic stress with the strength of the Cusatis law; give law = \"cusatis\" with its strength parameters (the pass holds every facet elastic itself)",
            r.name
        )));
    }
    let (mut tess, checksum) = run::load_tessellation(&r.tess).map_err(|e| match e {
        RunError::Input(m) => StageError::Tessellation(m),
        other => StageError::Run(other),
    })?;
    let ctx = Ctx {
        job,
        r: &r,
        checksum,
    };
    // checked against the tessellation for either law (with `elastic` every facet is)
    let elastic = elastic_regions(&tess, &config.zones).map_err(|problem| StageError::Config {
        file: r.name.clone(),
        problem,
    })?;
    if let Some(p) = pilot.as_deref_mut() {
        if p.fine_d0 >= tess.d0 {
            return Err(StageError::Pilot(format!(
                "the fine zones' d0 {} mm must be below the model's d0 = {} mm (the pilot runs a coarse model and proposes where it must be finer)",
                p.fine_d0, tess.d0
            )));
        }
        p.extent = tess.specimen.bbox();
        p.d0 = tess.d0;
        p.strength_error = config.zones.strength_error();
    }
    match config.material.law {
        LawKind::Elastic => {
            let law = Elastic::new(config.material.e0, config.material.alpha);
            let (setup, law) = build(&ctx, tess, config, |_| law)?;
            let none = |_: &State<()>| Vec::new();
            let null = |_: &State<()>| None;
            drive(&ctx, &setup, &law, &none, &null, None, true, observer)
        }
        LawKind::Cusatis => {
            let params = config
                .material
                .cusatis()
                .map_err(|problem| StageError::Config {
                    file: r.name.clone(),
                    problem,
                })?;
            let beam = config.analysis.beam_crack;
            let bbox = tess.specimen.bbox();
            let d0 = tess.d0;
            let mut unused = Vec::new();
            let materials = std::mem::take(&mut tess.materials);
            let all_elastic = pilot.is_some();
            let (setup, law) = build(&ctx, tess, config, |model| {
                let (law, u) = Cusatis::with_fields(params, &materials, model);
                unused = u;
                match &elastic {
                    // a pilot holds every facet elastic and watches them all
                    _ if all_elastic => law.with_elastic_facets(vec![true; model.facet_count()]),
                    Some(mask) => law.with_elastic_facets(
                        model.file_facet.iter().map(|&f| mask[f as usize]).collect(),
                    ),
                    None => law,
                }
            })?;
            let model = &setup.model;
            if let Some(p) = pilot.as_deref_mut() {
                p.da = setup.largest_particle;
            }
            let pilot = pilot.as_deref();
            // every facet is watched in a pilot
            let ratio = |s: &State<CusatisHistory>, k| {
                run::strength_ratio(model, &law, &s.sigma, k).unwrap_or(0.0)
            };
            let arrays = |s: &State<CusatisHistory>| {
                let mut a = crate::analysis::cusatis_arrays(model, &law, s);
                if pilot.is_some() {
                    let r = (0..model.facet_count()).map(|k| ratio(s, k) as f32);
                    a.push(("strength_ratio".into(), 1, r.collect()));
                }
                a
            };
            let post = |s: &State<CusatisHistory>| {
                if let Some(p) = pilot {
                    *p.facets.lock().expect("pilot capture") = (0..model.facet_count())
                        .map(|k| crate::pilot::FacetRatio {
                            position: model.facet_centroid(k),
                            ratio: ratio(s, k),
                        })
                        .collect();
                }
                let w = crate::analysis::crack_openings(model, &law, s);
                let wmax = w.iter().copied().fold(0.0, f64::max);
                Some(Analysis {
                    dissipated_energy_nmm: crate::analysis::dissipated_energy(model, &law, s),
                    max_crack_opening_mm: wmax,
                    unused_material_fields: unused.clone(),
                    beam_crack: beam.then(|| {
                        crate::analysis::beam_crack(model, &w, bbox[2], bbox[0], d0.max(1.0))
                    }),
                })
            };
            let dissipation =
                |s: &State<CusatisHistory>| crate::analysis::facet_dissipation(model, &law, s);
            drive(
                &ctx,
                &setup,
                &law,
                &arrays,
                &post,
                Some(&dissipation),
                pilot.is_none(),
                observer,
            )
        }
    }
}

struct Ctx<'a> {
    job: &'a Job,
    r: &'a Resolved,
    checksum: u64,
}

/// Builds the setup (model, constraints, time step) and the law; the tessellation is freed
/// once the model is built ([`Setup::with_law`]): a run keeps only the model.
fn build<L: FacetLaw>(
    ctx: &Ctx<'_>,
    tess: Tessellation,
    config: RunConfig,
    make_law: impl FnOnce(&crate::model::Model) -> L,
) -> Result<(Setup, L), StageError> {
    Setup::with_law(tess, config, make_law, ctx.job.options.force_dt).map_err(|source| {
        StageError::Setup {
            config: ctx.r.name.clone(),
            tess: ctx.r.tess.clone(),
            source,
        }
    })
}

type Arrays<'a, H> = &'a (dyn Fn(&State<H>) -> crate::output::ExtraFacetArrays + Sync);
type Post<'a, H> = &'a (dyn Fn(&State<H>) -> Option<Analysis> + Sync);
type Dissipation<'a, H> = Option<crate::run::FacetEnergies<'a, H>>;

/// Which facets (file order) of a zoned tessellation run elastic under `[zones]` (default:
/// those `elsewhere`); `None` for an unzoned tessellation or when every region runs the full
/// law. The message names the key and the fix.
fn elastic_regions(
    tess: &ldpm_formats::tessellation::Tessellation,
    zones: &crate::config::ZonesConfig,
) -> Result<Option<Vec<bool>>, String> {
    let (Some(zoning), Some(regions)) = (&tess.zoning, tess.facet_regions()) else {
        return match &zones.elastic {
            Some(_) => Err(
                "zones.elastic is set but the tessellation has no zones (place [[zone]]); remove [zones]"
                    .into(),
            ),
            None => Ok(None),
        };
    };
    let default = vec!["elsewhere".to_string()];
    let names = zones.elastic.as_ref().unwrap_or(&default);
    let known: Vec<&str> = zoning.regions().map(|r| zoning.region_name(r)).collect();
    if let Some(bad) = names.iter().find(|n| !known.contains(&n.as_str())) {
        return Err(format!(
            "zones.elastic: '{bad}' is not a region of the tessellation (its regions: {})",
            known.join(", ")
        ));
    }
    if names.is_empty() {
        return Ok(None);
    }
    // one lookup per region, not per facet
    let elastic: Vec<bool> = zoning
        .regions()
        .map(|r| names.iter().any(|n| n == zoning.region_name(r)))
        .collect();
    Ok(Some(
        regions
            .iter()
            .map(|&r| elastic[zoning.region_index(r)])
            .collect(),
    ))
}

fn drive<L: FacetLaw>(
    ctx: &Ctx<'_>,
    setup: &Setup,
    law: &L,
    arrays: Arrays<'_, L::History>,
    post: Post<'_, L::History>,
    dissipation: Dissipation<'_, L::History>,
    check_strength: bool,
    observer: &mut dyn Observer,
) -> Result<Outcome, StageError> {
    let r = ctx.r;
    let dir = r.dir.as_path();
    let io =
        |e: std::io::Error| StageError::Run(RunError::Failed(format!("{}: {e}", dir.display())));
    let write = |name: &str, text: &str| {
        ldpm_formats::container::write_atomic(&dir.join(name), |w| {
            std::io::Write::write_all(w, text.as_bytes())
        })
        .map_err(|e| StageError::Run(e.into()))
    };
    let resume = if r.restart {
        let ck = run::load_checkpoint::<L::History>(dir).map_err(StageError::Checkpoint)?;
        if ck.tess_checksum != ctx.checksum {
            return Err(StageError::TessChanged {
                dir: dir.to_path_buf(),
                tess: r.tess.clone(),
            });
        }
        let found = rundir::text_checksum(&r.text);
        if let Some(record) = r.record.as_ref().filter(|rec| rec.config_checksum != found) {
            let mut record = record.clone();
            record.forced_edits.push(rundir::ForcedEdit {
                file: "config.toml".into(),
                recorded: std::mem::replace(&mut record.config_checksum, found.clone()),
                found,
                at_step: ck.state.step,
            });
            write(rundir::INPUTS, &json(&record)?)?;
            observer.event(Event::Warning(&format!(
                "{}: continuing under an edited config.toml from step {} (recorded in {})",
                dir.display(),
                ck.state.step,
                rundir::INPUTS
            )));
        }
        Some(ck)
    } else {
        None
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    if !r.restart {
        let cleared = rundir::clear_outputs(dir).map_err(io)?;
        if cleared > 0 {
            observer.event(Event::Info(&format!(
                "{}: removed {cleared} outputs of an earlier run",
                dir.display()
            )));
        }
        write("config.toml", &r.text)?;
        write(TAGS, &json(&r.tags)?)?;
        let absolute = rundir::absolute(&r.tess);
        let relative = rundir::relative(&rundir::absolute(dir), &absolute);
        write("tessellation.path", &format!("{}\n", absolute.display()))?;
        let record = rundir::InputsRecord {
            format_version: rundir::INPUTS_VERSION,
            config_checksum: rundir::text_checksum(&r.text),
            tessellation: rundir::TessRecord {
                given: r.tess_given.clone(),
                absolute,
                relative_to_run_dir: relative,
                checksum: ldpm_formats::container::checksum_hex(ctx.checksum),
            },
            sources: r.sources.clone().unwrap_or_default(),
            forced_edits: Vec::new(),
        };
        write(rundir::INPUTS, &json(&record)?)?;
    }
    let tess_str = r.tess_given.clone();
    let inputs = RunInputs {
        setup,
        law,
        dir,
        tess: (&tess_str, ctx.checksum),
        config_toml: &r.text,
        options: &ctx.job.options,
        extra_arrays: arrays,
        analysis: post,
        dissipation,
        assumptions: setup.config.assumptions(&r.text),
        tags: r.tags.clone(),
        strength_stop: check_strength,
    };
    let report = run::run(&inputs, resume, observer).map_err(StageError::Run)?;
    let zones = &setup.config.zones;
    if let Some(w) = report
        .monitor
        .elastic_strength
        .as_ref()
        .filter(|_| check_strength)
    {
        if w.max_ratio >= zones.strength_error() {
            return Err(StageError::Strength {
                dir: dir.to_path_buf(),
                position: w.position,
                ratio: w.max_ratio,
                step: w.step,
                limit: zones.strength_error(),
            });
        }
        if w.max_ratio >= zones.strength_warning() {
            observer.event(Event::Warning(&format!(
                "an elastic facet at x = {:.1}, y = {:.1}, z = {:.1} mm reached {:.2} of its strength at step {} (zones.strength_warning = {}); the fine zone may be too small",
                w.position[0],
                w.position[1],
                w.position[2],
                w.max_ratio,
                w.step,
                zones.strength_warning()
            )));
        }
    }
    let ke = report.monitor.kinetic_ratio_prepeak;
    let end = &setup.config.end;
    if end.kinetic_error > 0.0 && ke > end.kinetic_error {
        return Err(StageError::Dynamic {
            dir: dir.to_path_buf(),
            ratio: ke,
            limit: end.kinetic_error,
        });
    }
    if ke > end.kinetic_warning {
        observer.event(Event::Warning(&format!(
            "kinetic energy reached {:.1} % of the external work before the peak (limit {:.1} %); lower the loading rate or check the result",
            100.0 * ke,
            100.0 * end.kinetic_warning
        )));
    }
    Ok(Outcome {
        dir: dir.to_path_buf(),
        report,
        dt: setup.dt,
    })
}

/// Pretty JSON of a record the run writes into its directory.
fn json<T: serde::Serialize>(v: &T) -> Result<String, StageError> {
    serde_json::to_string_pretty(v).map_err(|e| StageError::Run(RunError::Failed(e.to_string())))
}
