//! Speed-against-accuracy studies (`mcstats-accuracy`, `make accuracy`): one knob varied per
//! study, the error of each setting against a reference (the finest setting, or an exact
//! value) charted against its cost, with the settings where the method fails marked.
//!
//! # Inputs
//!
//! A study spec (TOML, `pipelines/configs/accuracy/studies.toml`) and a folder of case
//! directories, one per setting and realization, each with a `case.json` written by
//! `pipelines/accuracy/case.sh` — `{"x": 0.5, "series": "cube", "realization": 1,
//! "exit": 0, "wall_s": 12.3, "message": "…"}` — and the JSON outputs of the tools the case
//! ran (`summary.json` of ldpm-run, `place.json`, `spectrum.json`, `mmed.json`, …).
//! Values are addressed as `FILE#/json/pointer` (`summary.json#/peak/stress_MPa`), or
//! `case#/wall_s` for the case record itself.
//!
//! # What is computed
//!
//! Cases are grouped by (series, x); a group holds its realizations. For every metric: the
//! mean and COV over the realizations of the group, and the error
//! `|mean − ref| / |ref|` where `ref` is the mean of the reference group of the same series
//! (`reference = "min"` or `"max"`: the smallest or largest x) or an exact value
//! (`exact = -2.0` or `exact = "spectrum.json#/expected_slope"`, then per case). A case whose
//! exit status is not 0 is a *failure* (its message is kept); a group with a failure has no
//! error, and is drawn as a cross at its cost on the top edge of the chart.
//!
//! # Outputs (in the output folder)
//!
//! Per study `NAME.csv`, `NAME.md` (a table) and `NAME.png`/`NAME.svg` (error against cost,
//! log–log; or, for `mode = "value"`, the metric against x), `accuracy.md` (all tables) and
//! `accuracy.json` (everything, written last). The same inputs give the same bytes.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use ldpm_formats::chart::{Chart, LegendPosition, Series};
use ldpm_formats::report::{CaseRecord, RunSummary, parse_json};

use crate::{McError, write_text};

/// The study spec file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The studies, in report order.
    pub study: Vec<StudySpec>,
}

/// How the reference of a metric is chosen.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Exact {
    /// A number.
    Number(f64),
    /// A value address (`FILE#/pointer`), read per case.
    Address(String),
}

/// One metric of a study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricSpec {
    /// Name in tables and legends (e.g. `F@P`).
    pub name: String,
    /// Where the value is: `FILE#/pointer`.
    pub value: String,
    /// Exact value (number or address); otherwise the study's reference group.
    #[serde(default)]
    pub exact: Option<Exact>,
    /// Whether the error of this metric is charted (default true). Metrics with `error =
    /// false` are only tabulated (e.g. a kinetic energy ratio).
    #[serde(default = "yes")]
    pub error: bool,
}

fn yes() -> bool {
    true
}

/// One study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// File-name stem and the sub-folder of the cases.
    pub name: String,
    /// Chart and section title.
    pub title: String,
    /// What x is (table header, axis label in value mode).
    pub x_label: String,
    /// Cost address (`summary.json#/timings/wall_to_peak_s`, `case#/wall_s`).
    pub cost: String,
    /// Cost axis label.
    #[serde(default = "default_cost_label")]
    pub cost_label: String,
    /// `min` or `max`: the reference group per series (the finest setting).
    #[serde(default)]
    pub reference: Option<String>,
    /// Compare every series with the reference group of this series (e.g. selective mass
    /// scaling against the unscaled run of the `uniform` series); default: each series with
    /// its own.
    #[serde(default)]
    pub reference_series: Option<String>,
    /// `error` (default): error against cost; `value`: the first metric against x.
    #[serde(default = "default_mode")]
    pub mode: String,
    /// Log scale for x in value mode.
    #[serde(default)]
    pub log_x: bool,
    /// The metrics.
    pub metrics: Vec<MetricSpec>,
    /// A sentence for the report on what the study shows and where the method fails.
    #[serde(default)]
    pub note: String,
}

fn default_cost_label() -> String {
    "wall time (s)".into()
}
fn default_mode() -> String {
    "error".into()
}

fn input(m: impl Into<String>) -> McError {
    McError::Input(m.into())
}

/// One case as read.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    /// Its directory.
    pub dir: String,
    /// The knob value.
    pub x: f64,
    /// The series.
    pub series: String,
    /// The realization.
    pub realization: i64,
    /// Exit status (0 = ran).
    pub exit: i64,
    /// Last stderr line when it failed.
    pub message: String,
    /// Cost.
    pub cost: f64,
    /// Metric values (NaN where a failed case has none).
    pub values: Vec<f64>,
    /// Exact reference per metric (NaN when none).
    pub exact: Vec<f64>,
}

/// One (series, x) group.
#[derive(Debug, Clone, Serialize)]
pub struct GroupRow {
    /// The series.
    pub series: String,
    /// The knob value.
    pub x: f64,
    /// Realizations.
    pub n: usize,
    /// Failed realizations.
    pub failed: usize,
    /// A failure message.
    pub message: String,
    /// Mean cost.
    pub cost: f64,
    /// Per metric: mean.
    pub mean: Vec<f64>,
    /// Per metric: COV (sd / |mean|; 0 for one realization).
    pub cov: Vec<f64>,
    /// Per metric: relative error against the reference (NaN: failed or no reference).
    pub error: Vec<f64>,
    /// Whether this is the reference group.
    pub reference: bool,
}

/// A study's result.
#[derive(Debug, Clone, Serialize)]
pub struct StudyResult {
    /// Its name.
    pub name: String,
    /// Its title.
    pub title: String,
    /// Metric names.
    pub metrics: Vec<String>,
    /// The cases.
    pub cases: Vec<Case>,
    /// The groups, by series then x.
    pub groups: Vec<GroupRow>,
}

/// The parsed JSON files of one case directory, each read once.
type Files = BTreeMap<PathBuf, Value>;

/// Parses `text` as the report type `T` and returns it as JSON for the spec's pointers: a
/// file that is not a valid `T` (or of a newer format) is refused with its path and field.
fn typed<T: ldpm_formats::report::Report>(text: &str, path: &Path) -> Result<Value, McError> {
    let r: T = parse_json(text, path).map_err(|e| input(e.to_string()))?;
    let v = serde_json::to_value(&r).map_err(|e| input(format!("{}: {e}", path.display())))?;
    Ok(v)
}

/// Reads a case file once. The files the studies address are typed reports, known by name
/// (`case.json`, `summary.json`, `place.json`, `mmed.json`, `spectrum.json`, the names
/// `pipelines/configs/accuracy/studies.toml` gives them); any other file is read as plain
/// JSON.
fn read_json<'a>(path: &Path, cache: &'a mut Files) -> Result<&'a Value, McError> {
    use ldpm_formats::report::field::SpectrumReport;
    use ldpm_formats::report::mmed::MmedReportFile;
    use ldpm_formats::report::place::PlaceReport;
    if !cache.contains_key(path) {
        let text =
            std::fs::read_to_string(path).map_err(|e| input(format!("{}: {e}", path.display())))?;
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let v = match name {
            "case.json" => typed::<CaseRecord>(&text, path)?,
            "summary.json" => typed::<RunSummary>(&text, path)?,
            "place.json" => typed::<PlaceReport>(&text, path)?,
            "mmed.json" => typed::<MmedReportFile>(&text, path)?,
            "spectrum.json" => typed::<SpectrumReport>(&text, path)?,
            _ => serde_json::from_str(&text)
                .map_err(|e| input(format!("{}: not JSON: {e}", path.display())))?,
        };
        cache.insert(path.to_path_buf(), v);
    }
    Ok(&cache[path])
}

/// Reads `FILE#/pointer` in a case directory (`case#…` is `case.json`).
fn lookup(dir: &Path, address: &str, cache: &mut Files) -> Result<f64, McError> {
    let (file, pointer) = address.split_once('#').ok_or_else(|| {
        input(format!(
            "value address `{address}`: give FILE#/json/pointer (e.g. summary.json#/peak/stress_MPa)"
        ))
    })?;
    let file = if file == "case" { "case.json" } else { file };
    let path = dir.join(file);
    let v = read_json(&path, cache)?;
    v.pointer(pointer).and_then(Value::as_f64).ok_or_else(|| {
        input(format!(
            "{}: no number at {pointer} (from the study spec's `{address}`)",
            path.display()
        ))
    })
}

fn mean_cov(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, 0.0);
    }
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, var.sqrt() / m.abs())
}

/// Aggregates one study from its case folder.
pub fn study(spec: &StudySpec, root: &Path) -> Result<StudyResult, McError> {
    if spec.metrics.is_empty() {
        return Err(input(format!("study {}: no [[study.metrics]]", spec.name)));
    }
    if let Some(r) = &spec.reference
        && r != "min"
        && r != "max"
    {
        return Err(input(format!(
            "study {}: reference = \"{r}\": use \"min\" or \"max\" (the finest setting), or give each metric an exact value",
            spec.name
        )));
    }
    if spec.mode != "error" && spec.mode != "value" {
        return Err(input(format!(
            "study {}: mode = \"{}\": use \"error\" or \"value\"",
            spec.name, spec.mode
        )));
    }
    let dir = root.join(&spec.name);
    let dirs = if dir.is_dir() {
        crate::input::dirs_with(&dir, "case.json")?
    } else {
        Vec::new()
    };
    if dirs.is_empty() {
        return Err(input(format!(
            "{}: no case directories (with case.json) for study {}; run `make accuracy` first",
            dir.display(),
            spec.name
        )));
    }
    let mut cases = Vec::new();
    for d in &dirs {
        let mut cache = Files::new();
        // read (and checked as a CaseRecord) once: `case#…` lookups use the same cache
        let case = d.join("case.json");
        let c: CaseRecord = serde_json::from_value(read_json(&case, &mut cache)?.clone())
            .map_err(|e| input(format!("{}: {e}", case.display())))?;
        let (x, exit, series, realization, message) =
            (c.x, c.exit, c.series, c.realization, c.message);
        let (cost, values, exact) = if exit == 0 {
            let cost = lookup(d, &spec.cost, &mut cache)?;
            let mut values = Vec::new();
            let mut exact = Vec::new();
            for m in &spec.metrics {
                values.push(lookup(d, &m.value, &mut cache)?);
                exact.push(match &m.exact {
                    None => f64::NAN,
                    Some(Exact::Number(v)) => *v,
                    Some(Exact::Address(a)) => lookup(d, a, &mut cache)?,
                });
            }
            (cost, values, exact)
        } else {
            let cost = lookup(d, "case#/wall_s", &mut cache)?;
            let n = spec.metrics.len();
            (cost, vec![f64::NAN; n], vec![f64::NAN; n])
        };
        cases.push(Case {
            dir: d.display().to_string(),
            x,
            series,
            realization,
            exit,
            message,
            cost,
            values,
            exact,
        });
    }
    cases.sort_by(|a, b| {
        a.series
            .cmp(&b.series)
            .then(a.x.total_cmp(&b.x))
            .then(a.realization.cmp(&b.realization))
    });

    // groups
    let nm = spec.metrics.len();
    let mut groups: Vec<GroupRow> = Vec::new();
    let mut members: Vec<Vec<usize>> = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        match groups.last() {
            Some(g) if g.series == c.series && g.x == c.x => members.last_mut().unwrap().push(i),
            _ => {
                groups.push(GroupRow {
                    series: c.series.clone(),
                    x: c.x,
                    n: 0,
                    failed: 0,
                    message: String::new(),
                    cost: 0.0,
                    mean: vec![],
                    cov: vec![],
                    error: vec![f64::NAN; nm],
                    reference: false,
                });
                members.push(vec![i]);
            }
        }
    }
    for (g, idx) in groups.iter_mut().zip(&members) {
        g.n = idx.len();
        let ok: Vec<&Case> = idx
            .iter()
            .map(|&i| &cases[i])
            .filter(|c| c.exit == 0)
            .collect();
        g.failed = g.n - ok.len();
        if let Some(c) = idx.iter().map(|&i| &cases[i]).find(|c| c.exit != 0) {
            g.message = format!("exit {}: {}", c.exit, c.message);
        }
        g.cost = idx.iter().map(|&i| cases[i].cost).sum::<f64>() / g.n as f64;
        for k in 0..nm {
            let v: Vec<f64> = ok.iter().map(|c| c.values[k]).collect();
            let (m, cv) = if g.failed > 0 {
                (f64::NAN, f64::NAN)
            } else {
                mean_cov(&v)
            };
            g.mean.push(m);
            g.cov.push(cv);
            if g.failed == 0 && spec.metrics[k].exact.is_some() {
                // per-case error against the exact value, averaged
                let e: Vec<f64> = ok
                    .iter()
                    .map(|c| ((c.values[k] - c.exact[k]) / c.exact[k]).abs())
                    .collect();
                g.error[k] = e.iter().sum::<f64>() / e.len() as f64;
            }
        }
    }
    if let Some(r) = &spec.reference {
        let mut series: Vec<String> = groups.iter().map(|g| g.series.clone()).collect();
        series.dedup();
        // the reference group of each series: smallest or largest x among its ran groups
        let ref_of = |s: &str, groups: &[GroupRow]| {
            let cand = groups.iter().filter(|g| g.series == s && g.failed == 0);
            let refx = if r == "min" {
                cand.map(|g| g.x).fold(f64::INFINITY, f64::min)
            } else {
                cand.map(|g| g.x).fold(f64::NEG_INFINITY, f64::max)
            };
            groups.iter().position(|g| g.series == s && g.x == refx)
        };
        if let Some(rs) = &spec.reference_series
            && !series.contains(rs)
        {
            return Err(input(format!(
                "study {}: reference_series = \"{rs}\" has no cases (series: {})",
                spec.name,
                series.join(", ")
            )));
        }
        for s in &series {
            let from = spec.reference_series.as_deref().unwrap_or(s);
            let Some(ri) = ref_of(from, &groups) else {
                continue;
            };
            let refm = groups[ri].mean.clone();
            groups[ri].reference = true;
            for (gi, g) in groups.iter_mut().enumerate() {
                if &g.series != s || g.failed > 0 || gi == ri {
                    continue;
                }
                for k in 0..nm {
                    if spec.metrics[k].exact.is_none() {
                        g.error[k] = ((g.mean[k] - refm[k]) / refm[k]).abs();
                    }
                }
            }
            if let Some(g) = groups.get_mut(ri) {
                for k in 0..nm {
                    if spec.metrics[k].exact.is_none() {
                        g.error[k] = 0.0;
                    }
                }
            }
        }
    }
    Ok(StudyResult {
        name: spec.name.clone(),
        title: spec.title.clone(),
        metrics: spec.metrics.iter().map(|m| m.name.clone()).collect(),
        cases,
        groups,
    })
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "–".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.fract() == 0.0 && v.abs() < 1e7 {
        format!("{v:.0}")
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// The markdown table of a study.
pub fn table_md(spec: &StudySpec, r: &StudyResult) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "### {}\n", r.title);
    if !spec.note.is_empty() {
        let _ = writeln!(s, "{}\n", spec.note);
    }
    let mut head = format!("| series | {} | n | {} |", spec.x_label, spec.cost_label);
    let mut rule = "|---|---|---|---|".to_string();
    for (m, ms) in r.metrics.iter().zip(&spec.metrics) {
        let _ = write!(head, " {m} mean | {m} COV |");
        rule.push_str("---|---|");
        if ms.error {
            let _ = write!(head, " {m} error |");
            rule.push_str("---|");
        }
    }
    head.push_str(" status |");
    rule.push_str("---|");
    let _ = writeln!(s, "{head}\n{rule}");
    for g in &r.groups {
        let mut row = format!(
            "| {} | {} | {} | {} |",
            g.series,
            fmt(g.x),
            g.n,
            fmt(g.cost)
        );
        for (k, ms) in spec.metrics.iter().enumerate() {
            let _ = write!(row, " {} | {} |", fmt(g.mean[k]), fmt(g.cov[k]));
            if ms.error {
                let e = if g.reference && ms.exact.is_none() {
                    "reference".to_string()
                } else {
                    fmt(g.error[k])
                };
                let _ = write!(row, " {e} |");
            }
        }
        let status = if g.failed > 0 {
            format!(
                "**failed** ({} of {}; {})",
                g.failed,
                g.n,
                g.message.replace('|', "/")
            )
        } else {
            "ok".into()
        };
        let _ = writeln!(row, " {status} |");
        s.push_str(&row);
    }
    s
}

/// The CSV of a study (one row per group).
pub fn table_csv(r: &StudyResult) -> String {
    let mut s = String::from("series,x,n,failed,cost");
    for m in &r.metrics {
        let _ = write!(s, ",{m}_mean,{m}_cov,{m}_error");
    }
    s.push_str(",reference\n");
    for g in &r.groups {
        let _ = write!(s, "{},{},{},{},{}", g.series, g.x, g.n, g.failed, g.cost);
        for k in 0..r.metrics.len() {
            let _ = write!(s, ",{},{},{}", g.mean[k], g.cov[k], g.error[k]);
        }
        let _ = writeln!(s, ",{}", g.reference);
    }
    s
}

/// The chart of a study.
pub fn chart(spec: &StudySpec, r: &StudyResult) -> Chart {
    let mut series: Vec<String> = r.groups.iter().map(|g| g.series.clone()).collect();
    series.dedup();
    let label = |s: &str, m: &str| {
        if s.is_empty() {
            m.to_string()
        } else {
            format!("{s}: {m}")
        }
    };
    if spec.mode == "value" {
        let mut c = Chart::new(&r.title)
            .x_label(&spec.x_label)
            .y_label(&format!("{} (mean ± sd)", r.metrics[0]))
            .legend(LegendPosition::LowerRight);
        if spec.log_x {
            c = c.log_x();
        }
        for s in &series {
            let gs: Vec<&GroupRow> = r
                .groups
                .iter()
                .filter(|g| &g.series == s && g.failed == 0)
                .collect();
            let xs = gs.iter().map(|g| g.x).collect();
            let ys = gs.iter().map(|g| g.mean[0]).collect();
            let err = gs.iter().map(|g| g.cov[0] * g.mean[0].abs()).collect();
            c = c.series(Series::line_markers(&label(s, &r.metrics[0]), xs, ys).with_y_err(err));
        }
        return c;
    }
    // error against cost; the reference groups (error 0) are not drawn on the log axis
    let floor: f64 = 1e-6;
    let mut top = floor;
    for g in &r.groups {
        for e in &g.error {
            if e.is_finite() {
                top = top.max(*e);
            }
        }
    }
    let top = (top * 3.0).max(1e-3);
    // whole decades on the cost axis, so that it carries labels
    let (lo, hi) = r
        .groups
        .iter()
        .map(|g| g.cost)
        .filter(|c| c.is_finite() && *c > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), c| (a.min(c), b.max(c)));
    let (lo, hi) = if lo.is_finite() && hi > 0.0 {
        (
            10f64.powf(lo.log10().floor()),
            10f64.powf((hi.log10() + 1e-9).ceil()),
        )
    } else {
        (1e-3, 1.0)
    };
    let mut c = Chart::new(&r.title)
        .x_label(&spec.cost_label)
        .y_label("relative error (against the reference)")
        .log_x()
        .log_y()
        .x_range(lo, hi)
        .y_range(floor, top)
        .legend(LegendPosition::UpperRight);
    for s in &series {
        for (k, ms) in spec.metrics.iter().enumerate() {
            if !ms.error {
                continue;
            }
            let gs: Vec<&GroupRow> = r
                .groups
                .iter()
                .filter(|g| &g.series == s && g.failed == 0 && g.error[k].is_finite())
                .filter(|g| !g.reference)
                .collect();
            if gs.is_empty() {
                continue;
            }
            let xs = gs.iter().map(|g| g.cost).collect();
            let ys = gs.iter().map(|g| g.error[k].max(floor)).collect();
            c = c.series(Series::line_markers(&label(s, &ms.name), xs, ys));
        }
    }
    let failed: Vec<&GroupRow> = r.groups.iter().filter(|g| g.failed > 0).collect();
    if !failed.is_empty() {
        let xs = failed.iter().map(|g| g.cost.max(1e-6)).collect();
        let ys = failed.iter().map(|_| top / 1.5).collect();
        c = c.series(
            Series::markers("method failed (run stopped itself)", xs, ys)
                .with_color([213, 0, 0])
                .with_marker_size(7),
        );
    }
    c
}

/// Runs all studies of a spec over `root` and writes the outputs to `out`.
///
/// # Errors
/// A bad spec or case (input), a file that cannot be written (output).
pub fn run(spec: &Spec, root: &Path, out: &Path) -> Result<Vec<StudyResult>, McError> {
    std::fs::create_dir_all(out).map_err(|e| {
        McError::Output(format!("{}: cannot create the folder ({e})", out.display()))
    })?;
    let mut files = Vec::new();
    let mut results = Vec::new();
    let mut all = String::from("# Speed against accuracy: generated tables\n\n");
    for st in &spec.study {
        let r = study(st, root)?;
        let md = table_md(st, &r);
        write_text(out, &format!("{}.md", st.name), &md, &mut files)?;
        write_text(out, &format!("{}.csv", st.name), &table_csv(&r), &mut files)?;
        let c = chart(st, &r);
        for ext in ["png", "svg"] {
            let p = out.join(format!("{}.{ext}", st.name));
            c.save(&p)
                .map_err(|e| McError::Output(format!("{}: {e}", p.display())))?;
        }
        let _ = writeln!(all, "{md}\n![{}]({}.png)\n", r.title, st.name);
        results.push(r);
    }
    write_text(out, "accuracy.md", &all, &mut files)?;
    let json =
        serde_json::to_string_pretty(&results).map_err(|e| McError::Output(e.to_string()))?;
    write_text(out, "accuracy.json", &(json + "\n"), &mut files)?;
    Ok(results)
}
