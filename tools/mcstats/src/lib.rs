//! # mcstats — Monte Carlo statistics of LDPM campaigns (stage 6 of ldpmkit)
//!
//! Reads run directories written by `ldpm-run` (`summary.json` and `curve.csv`), groups them
//! into configurations by the tags recorded in the summaries (`ldpm-run --tag KEY=VALUE`:
//! geometry, scheme, exponent `a`, gradient `direction`, …) and writes a statistics folder:
//!
//! - `table.csv`, `table.md`: per group n, mean, standard deviation and COV of F@P and D@P,
//!   and the same divided by those of the reference (IRPP) group of the same geometry — the
//!   seed's Table 3 and the data of its Figure 6; `runs.csv`: one row per run;
//! - charts (PNG and SVG, hermetic fonts; see [`charts`]): mean load–displacement curve with
//!   the min–max envelope per group (Figure 5), mean and COV against `a` and against the
//!   gradient direction with the IRPP level as a line (Figure 6), crack distance from
//!   mid-span per realization and its mean against `a` for beams (Figure 9);
//! - with subsampling ([`subsample`]): per subsample size k = 2 … n − 2, up to 700 distinct
//!   subsets, the 5 % fractile of the subsample means, the mean and the extreme Student-t
//!   95 % bounds of the mean and the χ² 95 % bounds of σ (§5.1, Figure 8);
//! - `stats.json`: everything above as data, written last (its presence marks a complete
//!   folder).
//!
//! ```no_run
//! use mcstats::{Params, analyze, input, write_outputs};
//! let dirs = input::discover(&["out/paper/runs".into()])?;
//! let runs = dirs.iter().map(|d| input::read_run(d, true)).collect::<Result<Vec<_>, _>>()?;
//! let analysis = analyze(runs, Params::default())?;
//! let written = write_outputs(&analysis, std::path::Path::new("out/paper/stats"))?;
//! println!("{} files", written.files.len());
//! # Ok::<(), mcstats::McError>(())
//! ```
//!
//! Library code never prints or exits; outputs are byte-identical for any thread count.

#![warn(missing_docs)]

use std::io::Write as _;
use std::path::{Path, PathBuf};

use ldpm_formats::chart::Chart;
use ldpm_formats::container::write_atomic;
use rayon::prelude::*;
use serde::Serialize;

pub mod accuracy;
pub mod charts;
pub mod curves;
pub mod group;
pub mod input;
pub mod report;
pub mod stats;
pub mod subsample;
pub mod sweep;

use curves::Envelope;
use group::{Group, GroupParams, GroupStats};
use input::Run;
use subsample::{Study, SubsampleParams};
use sweep::Family;

/// Errors of mcstats.
#[derive(Debug, thiserror::Error)]
pub enum McError {
    /// A parameter out of range (its [`Params`] name: `subsets`, `confidence`, …).
    #[error(transparent)]
    Param(#[from] ldpm_formats::stage::ParamError),
    /// A run has no gauge of the measure asked for.
    #[error(
        "{}: the run has no gauge '{gauge}' in peak.gauges (it has {known:?}); add a [[gauge]] named {gauge} to the run config or measure D another way",
        file.display()
    )]
    NoGauge {
        /// The run's summary.json.
        file: PathBuf,
        /// The gauge asked for.
        gauge: String,
        /// The gauges the run has.
        known: Vec<String>,
    },
    /// A run's curve.csv cannot be read.
    #[error("{}: cannot read ({problem}); rerun the run, or analyze without curves", file.display())]
    Curve {
        /// The curve file.
        file: PathBuf,
        /// Why.
        problem: String,
    },
    /// Bad input (a missing or malformed run, a group of one run): exit 2.
    #[error("{0}")]
    Input(String),
    /// An output could not be written: exit 1.
    #[error("{0}")]
    Output(String),
}

impl From<McError> for ldpm_formats::cli::CliError {
    /// Input errors exit with status 2, output errors with 1.
    fn from(e: McError) -> Self {
        match e {
            McError::Output(m) => Self::Run(m),
            other => Self::Input(other.to_string()),
        }
    }
}

/// Chart file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// PNG (800 × 560 px).
    Png,
    /// SVG.
    Svg,
}

impl Format {
    /// Chart formats from their names (`png`, `svg`; case and blanks ignored, duplicates
    /// dropped).
    pub fn parse_list(names: &[String]) -> Result<Vec<Format>, ldpm_formats::stage::ParamError> {
        let mut out = Vec::new();
        for f in names {
            match f.trim().to_ascii_lowercase().as_str() {
                "png" => out.push(Format::Png),
                "svg" => out.push(Format::Svg),
                "" => {}
                other => {
                    let why = "use png, svg or png,svg";
                    return Err(ldpm_formats::stage::ParamError::new("formats", other, why));
                }
            }
        }
        out.dedup();
        Ok(out)
    }

    fn ext(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// Everything that controls an analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Params {
    /// Grouping and normalization.
    pub group: GroupParams,
    /// Sweep keys for the Figure 6 and 9 charts (default `a`, `direction`).
    pub sweeps: Vec<String>,
    /// The subsampling analysis for every group with n ≥ 4 (`None`: off, the default).
    pub subsample: Option<SubsampleParams>,
    /// Read `curve.csv` and draw Figure 5 (default on).
    pub curves: bool,
    /// Grid points of the mean curves (default 300).
    pub grid: usize,
    /// Chart formats (default PNG and SVG).
    pub formats: Vec<Format>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            group: GroupParams::default(),
            sweeps: vec!["a".into(), "direction".into()],
            subsample: None,
            curves: true,
            grid: 300,
            formats: vec![Format::Png, Format::Svg],
        }
    }
}

impl Params {
    /// Checks every parameter; the error names the parameter.
    pub fn validate(&self) -> Result<(), ldpm_formats::stage::ParamError> {
        use ldpm_formats::stage::ParamError;
        if let Some(s) = &self.subsample {
            if s.max_subsets == 0 {
                return Err(ParamError::new(
                    "subsets",
                    0,
                    "give at least 1 (the seed used 700)",
                ));
            }
            if !(s.confidence > 0.0 && s.confidence < 1.0) {
                let why = "give a level between 0 and 1 (exclusive), e.g. 0.95";
                return Err(ParamError::new("confidence", s.confidence, why));
            }
            if !(0.0..=1.0).contains(&s.fractile) {
                let why = "give a probability between 0 and 1, e.g. 0.05";
                return Err(ParamError::new("fractile", s.fractile, why));
            }
        }
        if self.grid < 2 {
            return Err(ParamError::new("grid", self.grid, "give at least 2 points"));
        }
        let g = &self.group;
        if g.group_by.as_ref().is_some_and(|k| k.is_empty()) {
            return Err(ParamError::new(
                "group_by",
                "''",
                "give at least one tag name",
            ));
        }
        let lists = [
            ("group_by", g.group_by.as_deref().unwrap_or_default()),
            ("ignore", &g.ignore[..]),
            ("match_keys", &g.match_keys[..]),
            ("sweeps", &self.sweeps[..]),
        ];
        for (name, keys) in lists {
            if let Some(bad) = keys.iter().find(|k| k.contains('=') || k.trim().is_empty()) {
                return Err(ParamError::new(
                    name,
                    bad,
                    "give tag names only, e.g. geometry,scheme",
                ));
            }
        }
        Ok(())
    }
}

/// Tag names from a list as typed (`geometry, scheme,`): trimmed, blanks dropped.
pub fn tag_names(list: &[String]) -> Vec<String> {
    list.iter()
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .collect()
}

/// The reference configuration from `KEY=VALUE` (`none` or nothing: no reference).
pub fn parse_reference(
    r: &str,
) -> Result<Option<(String, String)>, ldpm_formats::stage::ParamError> {
    match r.trim() {
        "none" | "" => Ok(None),
        r => r
            .split_once('=')
            .filter(|(k, v)| !k.trim().is_empty() && !v.trim().is_empty())
            .map(|(k, v)| Some((k.trim().to_owned(), v.trim().to_owned())))
            .ok_or_else(|| {
                let why = "give KEY=VALUE (e.g. scheme=irpp) or none";
                ldpm_formats::stage::ParamError::new("reference", r, why)
            }),
    }
}

/// One analysis: the runs, the parameters and where the folder goes.
#[derive(Debug, Clone)]
pub struct Config {
    /// Run directories, or folders searched for them.
    pub inputs: Vec<PathBuf>,
    /// The statistics folder.
    pub output: PathBuf,
    /// The analysis.
    pub params: Params,
    /// The gauge D@P and the curves' D come from (`None`: the load-point measure).
    pub measure: Option<String>,
}

/// What [`run`] made: the analysis and the files written.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The analysis.
    pub analysis: Analysis,
    /// The files written.
    pub written: Written,
}

/// The stage: finds and reads the runs, analyzes them and writes the statistics folder.
pub fn run(
    cfg: &Config,
    observer: &mut dyn ldpm_formats::stage::Observer,
) -> Result<Outcome, McError> {
    use ldpm_formats::stage::Event;
    cfg.params.validate()?;
    ldpm_formats::container::check_dir_output(&cfg.output).map_err(McError::Input)?;
    let dirs = input::discover(&cfg.inputs)?;
    observer.event(Event::Info(&format!(
        "reading {} run directories",
        dirs.len()
    )));
    let runs = read_runs(&dirs, cfg.params.curves, cfg.measure.as_deref())?;
    if let Some((k, v)) = &cfg.params.group.reference
        && !runs.iter().any(|r| r.tags.get(k) == Some(v))
    {
        observer.event(Event::Warning(&format!(
            "no run is tagged {k}={v}: no group has a reference, so nothing is normalized"
        )));
    }
    let analysis = analyze(runs, cfg.params.clone())?;
    observer.event(Event::Info(&format!(
        "{} runs in {} groups, {} sweep families",
        analysis.runs.len(),
        analysis.groups.len(),
        analysis.families.len()
    )));
    let written = write_outputs(&analysis, &cfg.output)?;
    for (f, why) in &written.skipped {
        observer.event(Event::Warning(&format!("chart {f} skipped: {why}")));
    }
    let charts = written
        .files
        .iter()
        .filter(|f| f.ends_with(".png") || f.ends_with(".svg"))
        .count();
    observer.event(Event::Info(&format!(
        "wrote {} files ({charts} charts) to {}",
        written.files.len(),
        cfg.output.display()
    )));
    Ok(Outcome { analysis, written })
}

/// The result of an analysis (all of it; [`write_outputs`] turns it into files).
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The parameters.
    pub params: Params,
    /// The runs, in input order (sorted by path).
    pub runs: Vec<Run>,
    /// The grouping keys, in table order.
    pub keys: Vec<String>,
    /// The groups.
    pub groups: Vec<Group>,
    /// Statistics per group.
    pub stats: Vec<GroupStats>,
    /// Mean curve and envelope per group (`None`: no curves or no common range).
    pub envelopes: Vec<Option<Envelope>>,
    /// Subsampling studies per group (`[F@P, D@P]`; `None`: not requested or n < 4).
    pub subsampling: Vec<Option<Vec<Study>>>,
    /// Sweep families.
    pub families: Vec<Family>,
}

impl Analysis {
    /// The name of the reference configuration for headers (`IRPP` for `scheme=irpp`).
    pub fn reference_name(&self) -> String {
        self.params
            .group
            .reference
            .as_ref()
            .map_or_else(|| "reference".to_owned(), |(_, v)| v.to_uppercase())
    }
}

/// Reads the run directories (in parallel; order kept); D@P and the curves' D from the
/// gauge `measure` when given (`mcstats --measure`).
///
/// # Errors
/// The first unreadable or malformed run, in input order; a run without that gauge.
pub fn read_runs(
    dirs: &[PathBuf],
    with_curves: bool,
    measure: Option<&str>,
) -> Result<Vec<Run>, McError> {
    dirs.par_iter()
        .map(|d| input::read_run_measure(d, with_curves, measure))
        .collect::<Vec<_>>()
        .into_iter()
        .collect()
}

/// Groups the runs and computes every statistic.
///
/// # Errors
/// No runs, a group of one run, mixed test types in a group, an ambiguous reference, or bad
/// parameters.
pub fn analyze(runs: Vec<Run>, params: Params) -> Result<Analysis, McError> {
    if runs.is_empty() {
        return Err(McError::Input("no runs given".into()));
    }
    params.validate()?;
    let (keys, groups) = group::group_runs(&runs, &params.group)?;
    let stats = group::group_stats(&runs, &groups);
    let envelopes: Vec<Option<Envelope>> = groups
        .par_iter()
        .map(|g| {
            let cs: Vec<&input::Curve> = g
                .runs
                .iter()
                .filter_map(|&i| runs[i].curve.as_ref())
                .collect();
            if cs.len() == g.runs.len() {
                curves::envelope(&cs, params.grid)
            } else {
                None
            }
        })
        .collect();
    let subsampling: Vec<Option<Vec<Study>>> = groups
        .iter()
        .map(|g| {
            let p = params.subsample.as_ref()?;
            if g.runs.len() < 4 {
                return None;
            }
            let t = g.test;
            let fp: Vec<f64> = g.runs.iter().map(|&i| runs[i].fp).collect();
            let dp: Vec<f64> = g.runs.iter().map(|&i| runs[i].dp).collect();
            Some(subsample::analyze(
                &g.label,
                &[("F@P", t.f_unit()), ("D@P", t.d_unit())],
                &[fp, dp],
                p,
            ))
        })
        .collect();
    let families = sweep::families(&keys, &groups, &params.sweeps);
    Ok(Analysis {
        params,
        runs,
        keys,
        groups,
        stats,
        envelopes,
        subsampling,
        families,
    })
}

/// Every chart of an analysis as `(file stem, chart)`, in a fixed order.
pub fn all_charts(a: &Analysis) -> Vec<(String, Chart)> {
    let mut out = Vec::new();
    for (i, g) in a.groups.iter().enumerate() {
        if let Some(c) = charts::fig5(a, i) {
            out.push((format!("fig5_{}", g.slug), c));
        }
    }
    // a family of one group has no trend to show
    let trends: Vec<&Family> = a.families.iter().filter(|f| f.members.len() >= 2).collect();
    for f in &trends {
        for (suffix, c) in charts::fig6(a, f) {
            out.push((format!("fig6_{}_{suffix}", f.slug), c));
        }
    }
    if let Some(p) = &a.params.subsample {
        for (i, g) in a.groups.iter().enumerate() {
            if let Some(st) = &a.subsampling[i] {
                for (s, q) in st.iter().zip(["fp", "dp"]) {
                    let t = group::title_of(&a.keys, &g.tags);
                    for (suffix, c) in charts::fig8(&t, s, q, p.fractile, p.confidence) {
                        out.push((format!("fig8_{}_{suffix}", g.slug), c));
                    }
                }
            }
        }
    }
    for f in &trends {
        for (suffix, c) in charts::fig9(a, f) {
            out.push((format!("fig9_{}_{suffix}", f.slug), c));
        }
    }
    out
}

pub(crate) fn write_text(
    dir: &Path,
    name: &str,
    text: &str,
    files: &mut Vec<String>,
) -> Result<(), McError> {
    let p = dir.join(name);
    write_atomic(&p, |w| w.write_all(text.as_bytes()))
        .map_err(|e| McError::Output(format!("{}: cannot write ({e})", p.display())))?;
    files.push(name.to_owned());
    Ok(())
}

/// Writes the statistics folder (created if needed): tables, CSVs, charts, and `stats.json`
/// last. Returns the names of the files written (relative to `dir`) and the charts skipped.
///
/// # Errors
/// A file that cannot be written (output error).
pub fn write_outputs(a: &Analysis, dir: &Path) -> Result<Written, McError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        McError::Output(format!("{}: cannot create the folder ({e})", dir.display()))
    })?;
    let mut files = Vec::new();
    write_text(dir, "table.csv", &report::table_csv(a), &mut files)?;
    write_text(dir, "table.md", &report::table_md(a), &mut files)?;
    write_text(dir, "runs.csv", &report::runs_csv(a), &mut files)?;
    for (i, g) in a.groups.iter().enumerate() {
        if let Some(e) = &a.envelopes[i] {
            write_text(
                dir,
                &format!("curve_{}.csv", g.slug),
                &report::envelope_csv(e, g.test),
                &mut files,
            )?;
        }
        if let Some(s) = &a.subsampling[i] {
            write_text(
                dir,
                &format!("subsample_{}.csv", g.slug),
                &report::subsample_csv(s),
                &mut files,
            )?;
        }
    }
    let charts = all_charts(a);
    let jobs: Vec<(String, &Chart, Format)> = charts
        .iter()
        .flat_map(|(stem, c)| {
            a.params
                .formats
                .iter()
                .map(move |&f| (format!("{stem}.{}", f.ext()), c, f))
        })
        .collect();
    use ldpm_formats::chart::ChartError;
    // Ok(Err((file, reason))): a chart the data cannot draw (e.g. a COV of a zero mean)
    type Saved = Result<Result<String, (String, String)>, McError>;
    let results: Vec<Saved> = jobs
        .par_iter()
        .map(|(name, c, _)| {
            let p = dir.join(name);
            match c.save(&p) {
                Ok(()) => Ok(Ok(name.clone())),
                Err(ChartError::Io(io)) => Err(McError::Output(format!(
                    "{}: cannot write ({io})",
                    p.display()
                ))),
                Err(
                    e @ (ChartError::NonFinite { .. }
                    | ChartError::Empty
                    | ChartError::NonPositiveOnLogAxis { .. }),
                ) => Ok(Err((name.clone(), e.to_string()))),
                Err(e) => Err(McError::Output(format!("{}: {e}", p.display()))),
            }
        })
        .collect();
    let mut skipped = Vec::new();
    for r in results {
        match r? {
            Ok(f) => files.push(f),
            Err(s) => skipped.push(s),
        }
    }
    let mut doc_files = files.clone();
    doc_files.push("stats.json".to_owned());
    let mut doc = report::stats_json(a, &doc_files);
    doc["skipped_charts"] = serde_json::json!(
        skipped
            .iter()
            .map(|(f, why)| serde_json::json!({"file": f, "reason": why}))
            .collect::<Vec<_>>()
    );
    let text = serde_json::to_string_pretty(&doc)
        .map_err(|e| McError::Output(format!("stats.json: {e}")))?;
    let stats_json = format!("{text}\n");
    write_text(dir, "stats.json", &stats_json, &mut files)?;
    Ok(Written {
        files,
        skipped,
        stats_json,
    })
}

/// What [`write_outputs`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// Files written, relative to the folder, `stats.json` last.
    pub files: Vec<String>,
    /// Charts left out because their data cannot be drawn (a NaN, e.g. the COV of a zero
    /// mean), with the reason; also listed in `stats.json` under `skipped_charts`.
    pub skipped: Vec<(String, String)>,
    /// The text of `stats.json`.
    pub stats_json: String,
}
