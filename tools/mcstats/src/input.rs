//! Reading run directories written by `ldpm-run`: `summary.json` (through the typed
//! `ldpm_formats::report::RunSummary` its writer uses, so a bad file gives a one-line error
//! naming the file and the field) and
//! `curve.csv` (columns found by name in the header).
//!
//! F@P and D@P follow the seed: for compression (cube, cylinder, a prism under compression)
//! F@P is the nominal stress at peak in MPa and D@P the nominal strain at peak; for bending
//! (the beam) F@P is the peak force in kN and D@P the load-point displacement at peak in mm.
//! The test type comes from the tag `test=compression|bending` when present, else a prism is
//! a beam when it is tagged `geometry=beam` or has lx = 4·ly (the seed's 400 × 100 × 100 mm
//! beam), and everything else is compression.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ldpm_formats::particles::Specimen;
use ldpm_formats::report::{ReadProblem, RunSummary, parse_json};
use serde::Serialize;

use crate::McError;

/// The loading of a specimen, which decides what F@P and D@P mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Test {
    /// Uniaxial compression between platens: F@P = stress [MPa], D@P = strain [-].
    Compression,
    /// Three-point bending: F@P = force [kN], D@P = load-point displacement [mm].
    Bending,
}

impl Test {
    /// Unit of F@P.
    pub fn f_unit(self) -> &'static str {
        match self {
            Test::Compression => "MPa",
            Test::Bending => "kN",
        }
    }

    /// Unit of D@P.
    pub fn d_unit(self) -> &'static str {
        match self {
            Test::Compression => "-",
            Test::Bending => "mm",
        }
    }

    /// Axis label of F (load–displacement charts).
    pub fn f_label(self) -> &'static str {
        match self {
            Test::Compression => "nominal stress [MPa]",
            Test::Bending => "force [kN]",
        }
    }

    /// Axis label of D.
    pub fn d_label(self) -> &'static str {
        match self {
            Test::Compression => "nominal strain [-]",
            Test::Bending => "load-point displacement [mm]",
        }
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Test::Compression => "compression",
            Test::Bending => "bending",
        }
    }
}

/// The peak of a run as `ldpm-run` reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Reaction at peak, N.
    pub force_n: f64,
    /// Loading displacement at peak, mm.
    pub displacement_mm: f64,
    /// Nominal stress at peak, MPa.
    pub stress_mpa: f64,
    /// Nominal strain at peak.
    pub strain: f64,
    /// Time of the peak, s.
    pub time_s: f64,
    /// Step of the peak.
    pub step: u64,
}

/// The beam crack analysis of `ldpm-run` (`analysis.beam_crack`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crack {
    /// Whether a crack was found at the bottom face.
    pub found: bool,
    /// Its position along the beam, mm (when found).
    pub x_mm: Option<f64>,
    /// Its distance from mid-span, mm (when found).
    pub distance_mm: Option<f64>,
    /// Largest crack opening at the bottom, mm (when found).
    pub max_opening_mm: Option<f64>,
}

/// A load–displacement curve in the units of F and D (stress–strain for compression,
/// kN–mm for bending).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Curve {
    /// D values (strain or mm), in the order of the file.
    pub d: Vec<f64>,
    /// F values (MPa or kN).
    pub f: Vec<f64>,
}

/// One run directory.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The run directory.
    pub dir: PathBuf,
    /// Tags from `summary.json`, plus `geometry` derived from the specimen when absent.
    pub tags: BTreeMap<String, String>,
    /// Test type.
    pub test: Test,
    /// The specimen of the run.
    pub specimen: Specimen,
    /// Peak values.
    pub peak: Peak,
    /// F@P in MPa (compression) or kN (bending).
    pub fp: f64,
    /// D@P (strain, or mm for bending).
    pub dp: f64,
    /// Why the run stopped (`post_peak`, `t_end`, …).
    pub stop_reason: String,
    /// Steps run.
    pub steps: u64,
    /// Nodes, facets, tets of the model.
    pub model: [u64; 3],
    /// Wall time, s.
    pub wall_s: f64,
    /// Wall time per step, s.
    pub per_step_s: f64,
    /// ns per facet and step.
    pub ns_per_facet_step: f64,
    /// Final external work, N·mm (`energy_Nmm.external`, NaN when absent).
    pub external_work_nmm: f64,
    /// Whether the kinetic-energy monitor warned before the peak.
    pub kinetic_warning: bool,
    /// Largest kinetic energy / external work before the peak (NaN when absent).
    pub kinetic_ratio: f64,
    /// The beam crack analysis, when the summary has one.
    pub crack: Option<Crack>,
    /// The load–displacement curve (when read).
    pub curve: Option<Curve>,
    /// The gauge D@P and the curves' D come from (`mcstats --measure`), when not the
    /// default (loading displacement or platen strain).
    pub measure: Option<String>,
}

/// Columns `mcstats` needs from `curve.csv`.
pub const CURVE_COLUMNS: [&str; 4] = ["displacement_mm", "reaction_N", "stress_MPa", "strain"];

/// Parses the text of a `summary.json` (`file` names it in errors).
pub fn parse_summary(text: &str, dir: &Path, file: &Path) -> Result<Run, McError> {
    parse_summary_measure(text, dir, file, None)
}

/// [`parse_summary`] with D@P from the gauge `measure` (`peak.gauges`) when given.
pub fn parse_summary_measure(
    text: &str,
    dir: &Path,
    file: &Path,
    measure: Option<&str>,
) -> Result<Run, McError> {
    let v: RunSummary = parse_json(text, file).map_err(|e| {
        if let ReadProblem::Invalid(path, _) = &e.problem
            && let Some(tag) = path.strip_prefix("tags.")
        {
            return McError::Input(format!(
                "{}: tag '{tag}' must be a string; tags are the KEY=VALUE strings a run was tagged with",
                file.display()
            ));
        }
        let hint = match e.problem {
            ReadProblem::Missing(_) | ReadProblem::Invalid(..) => {
                "; the run directory must be a finished ldpm-run run (rerun it, or leave it out of the inputs)"
            }
            _ => "",
        };
        McError::Input(format!("{e}{hint}"))
    })?;
    let bad = |what: &str, x: f64| {
        McError::Input(format!(
            "{}: field '{what}' is not finite ({x})",
            file.display()
        ))
    };
    let finite = |what: &str, x: f64| {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(bad(what, x))
        }
    };
    let mut tags = v.tags;
    let p = &v.peak;
    let peak = Peak {
        force_n: finite("peak.force_N", p.force_n)?,
        displacement_mm: finite("peak.displacement_mm", p.displacement_mm)?,
        stress_mpa: finite("peak.stress_MPa", p.stress_mpa)?,
        strain: finite("peak.strain", p.strain)?,
        time_s: finite("peak.time_s", p.time_s)?,
        step: p.step,
    };
    let specimen = v.specimen;
    let test = match tags.get("test").map(String::as_str) {
        Some("compression") => Test::Compression,
        Some("bending") => Test::Bending,
        Some(other) => {
            return Err(McError::Input(format!(
                "{}: tag test={other}: use test=compression or test=bending",
                file.display()
            )));
        }
        None => {
            let tagged_beam = tags.get("geometry").is_some_and(|g| g == "beam");
            match specimen {
                // the seed's 400 × 100 × 100 mm beam is a prism with lx = 4 ly
                Specimen::Prism { lx, ly, .. }
                    if tagged_beam || (lx - 4.0 * ly).abs() <= 1e-6 * lx.abs() =>
                {
                    Test::Bending
                }
                _ => Test::Compression,
            }
        }
    };
    if !tags.contains_key("geometry") {
        let g = match (&specimen, test) {
            (Specimen::Prism { .. }, Test::Bending) => "beam",
            (Specimen::Prism { .. }, _) => "prism",
            (Specimen::Cube { .. }, _) => "cube",
            (Specimen::Cylinder { .. }, _) => "cylinder",
        };
        tags.insert("geometry".to_owned(), g.to_owned());
    }
    let (fp, dp) = match test {
        Test::Compression => (peak.stress_mpa, peak.strain),
        Test::Bending => (peak.force_n / 1000.0, peak.displacement_mm),
    };
    let dp = match measure {
        None => dp,
        Some(m) => {
            let known: Vec<&str> = p.gauges.keys().map(String::as_str).collect();
            p.gauges
                .get(m)
                .copied()
                .filter(|x| x.is_finite())
                .ok_or_else(|| McError::NoGauge {
                    file: file.to_path_buf(),
                    gauge: m.to_string(),
                    known: known.iter().map(|k| k.to_string()).collect(),
                })?
        }
    };
    let model = [v.model.nodes, v.model.facets, v.model.tets];
    let t = &v.timings;
    let wall_s = finite("timings.wall_s", t.wall_s)?;
    let per_step_s = finite("timings.per_step_s", t.per_step_s)?;
    let ns_per_facet_step = finite("timings.ns_per_facet_step", t.ns_per_facet_step)?;
    let external_work_nmm = v.energy.external;
    let kinetic_warning = v.kinetic_energy_check.warning;
    let kinetic_ratio = v
        .kinetic_energy_check
        .max_ratio_to_external_work_before_peak;
    let crack = match v.analysis.and_then(|a| a.beam_crack) {
        None => None,
        Some(c) if c.found => {
            let need = |what: &str, x: Option<f64>| {
                x.filter(|x| x.is_finite()).ok_or_else(|| {
                    McError::Input(format!(
                        "{}: field 'analysis.beam_crack.{what}' must be a finite number when a crack was found",
                        file.display()
                    ))
                })
            };
            Some(Crack {
                found: true,
                x_mm: Some(need("x_mm", c.x_mm)?),
                distance_mm: Some(need(
                    "distance_from_midspan_mm",
                    c.distance_from_midspan_mm,
                )?),
                max_opening_mm: Some(need("max_bottom_opening_mm", c.max_bottom_opening_mm)?),
            })
        }
        Some(_) => Some(Crack {
            found: false,
            x_mm: None,
            distance_mm: None,
            max_opening_mm: None,
        }),
    };
    let stop_reason = v.stop_reason;
    let steps = v.steps;
    Ok(Run {
        dir: dir.to_path_buf(),
        tags,
        test,
        specimen,
        peak,
        fp,
        dp,
        stop_reason,
        steps,
        model,
        wall_s,
        per_step_s,
        ns_per_facet_step,
        external_work_nmm,
        kinetic_warning,
        kinetic_ratio,
        crack,
        curve: None,
        measure: measure.map(str::to_owned),
    })
}

/// Parses the text of a `curve.csv` into a curve in the units of `test`.
pub fn parse_curve(text: &str, test: Test, file: &Path) -> Result<Curve, McError> {
    parse_curve_measure(text, test, file, None)
}

/// [`parse_curve`] with D from the column `measure` (a gauge of the run) when given.
pub fn parse_curve_measure(
    text: &str,
    test: Test,
    file: &Path,
    measure: Option<&str>,
) -> Result<Curve, McError> {
    let mut columns = CURVE_COLUMNS;
    if let Some(m) = measure {
        // D is read from the gauge's column in place of the default one.
        match test {
            Test::Compression => columns[3] = m,
            Test::Bending => columns[0] = m,
        }
    }
    let mut lines = text.lines().enumerate();
    let header = loop {
        match lines.next() {
            Some((_, l)) if l.trim().is_empty() => continue,
            Some((_, l)) => break l,
            None => {
                return Err(McError::Input(format!(
                    "{}: empty file; rerun the run",
                    file.display()
                )));
            }
        }
    };
    // ldpm-run ends every row with a newline: a file without one was cut mid-row (a killed
    // run, a full disk), and its last row may parse as a number it never wrote
    if !text.ends_with('\n') {
        return Err(McError::Input(format!(
            "{}: the last line is cut (no newline at its end); rerun the run",
            file.display()
        )));
    }
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut idx = [0usize; 4];
    for (j, name) in columns.iter().enumerate() {
        idx[j] = cols.iter().position(|c| c == name).ok_or_else(|| {
            McError::Input(format!(
                "{}: missing column '{name}' in the header (found: {header}); it must be an ldpm-run curve.csv",
                file.display()
            ))
        })?;
    }
    let mut c = Curve::default();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != cols.len() {
            return Err(McError::Input(format!(
                "{}: line {}: {} cells under a header of {}; rerun the run",
                file.display(),
                i + 1,
                cells.len(),
                cols.len()
            )));
        }
        let mut val = [0.0f64; 4];
        for (j, &k) in idx.iter().enumerate() {
            let cell = cells.get(k).map(|s| s.trim()).ok_or_else(|| {
                McError::Input(format!(
                    "{}: line {}: {} cells, column '{}' is missing",
                    file.display(),
                    i + 1,
                    cells.len(),
                    columns[j]
                ))
            })?;
            val[j] = cell
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    McError::Input(format!(
                        "{}: line {}: '{cell}' in column '{}' is not a finite number",
                        file.display(),
                        i + 1,
                        columns[j]
                    ))
                })?;
        }
        let [disp, reaction, stress, strain] = val;
        match test {
            Test::Compression => {
                c.d.push(strain);
                c.f.push(stress);
            }
            Test::Bending => {
                c.d.push(disp);
                c.f.push(reaction / 1000.0);
            }
        }
    }
    if c.d.is_empty() {
        return Err(McError::Input(format!(
            "{}: no data rows; rerun the run",
            file.display()
        )));
    }
    Ok(c)
}

/// Reads one run directory: `summary.json`, and `curve.csv` when `with_curve`.
pub fn read_run(dir: &Path, with_curve: bool) -> Result<Run, McError> {
    read_run_measure(dir, with_curve, None)
}

/// [`read_run`] with D@P and the curve's D from the gauge `measure` (`summary.json`
/// `peak.gauges`, the `curve.csv` column of that name) when given.
pub fn read_run_measure(
    dir: &Path,
    with_curve: bool,
    measure: Option<&str>,
) -> Result<Run, McError> {
    let file = dir.join("summary.json");
    let text = std::fs::read_to_string(&file).map_err(|e| {
        McError::Input(format!(
            "{}: cannot read ({e}); give finished ldpm-run run directories",
            file.display()
        ))
    })?;
    let mut run = parse_summary_measure(&text, dir, &file, measure)?;
    if with_curve {
        let cf = dir.join("curve.csv");
        let text = std::fs::read_to_string(&cf).map_err(|e| McError::Curve {
            file: cf.clone(),
            problem: e.to_string(),
        })?;
        run.curve = Some(parse_curve_measure(&text, run.test, &cf, measure)?);
    }
    Ok(run)
}

/// Expands the inputs into run directories: a directory holding `summary.json` is a run;
/// any other directory is searched recursively (in sorted order) for runs, leaving out the
/// pilots' elastic passes found there (`ldpm-run --pilot`: a `pilot.json` beside the
/// summary; they are no realizations of a campaign, and a pilot given by name is read).
/// Returns the runs sorted by path, without duplicates.
///
/// # Errors
/// An input that does not exist, is not a directory, or holds no run at all.
pub fn discover(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, McError> {
    let mut out = Vec::new();
    for p in inputs {
        if !p.is_dir() {
            return Err(McError::Input(format!(
                "{}: not a directory; give run directories (with summary.json) or folders holding them",
                p.display()
            )));
        }
        let mut found = Vec::new();
        walk(p, "summary.json", &mut found, 0)?;
        found.retain(|d| d == p || !d.join(ldpm_formats::report::pilot::REPORT).is_file());
        if found.is_empty() {
            return Err(McError::Input(format!(
                "{}: no summary.json in it or below it; is the campaign finished? (ldpm-run writes summary.json when a run ends)",
                p.display()
            )));
        }
        out.append(&mut found);
    }
    out.sort();
    out.dedup();
    Ok(out)
}

/// The directories at or below `root` that hold a file named `marker` (a directory that
/// holds it is not searched further), sorted by path; empty when none.
///
/// # Errors
/// A directory that cannot be listed.
pub fn dirs_with(root: &Path, marker: &str) -> Result<Vec<PathBuf>, McError> {
    let mut out = Vec::new();
    walk(root, marker, &mut out, 0)?;
    out.sort();
    out.dedup();
    Ok(out)
}

fn walk(dir: &Path, marker: &str, out: &mut Vec<PathBuf>, depth: usize) -> Result<(), McError> {
    if dir.join(marker).is_file() {
        out.push(dir.to_path_buf());
        return Ok(());
    }
    if depth > 16 {
        return Ok(());
    }
    let rd = std::fs::read_dir(dir)
        .map_err(|e| McError::Input(format!("{}: cannot list ({e})", dir.display())))?;
    let mut subs: Vec<PathBuf> = rd
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    subs.sort();
    for s in subs {
        walk(&s, marker, out, depth + 1)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn summary(tags: &str, specimen: &str, force: f64) -> String {
        format!(
            r#"{{"tags": {tags}, "specimen": {specimen},
              "peak": {{"force_N": {force}, "displacement_mm": 0.5, "stress_MPa": 30.0,
                        "strain": 0.002, "time_s": 0.01, "step": 100}},
              "stop_reason": "post_peak", "steps": 200,
              "model": {{"nodes": 10, "facets": 120, "tets": 10}},
              "timings": {{"wall_s": 1.0, "per_step_s": 0.005, "ns_per_facet_step": 40.0}},
              "energy_Nmm": {{"external": 5.0}},
              "kinetic_energy_check": {{"warning": false, "max_ratio_to_external_work_before_peak": 0.01}},
              "analysis": {{"beam_crack": {{"found": true, "x_mm": 210.0, "distance_from_midspan_mm": 10.0, "max_bottom_opening_mm": 0.1}}}}
            }}"#
        )
    }

    #[test]
    fn a_folder_of_runs_leaves_out_the_pilots_in_it() {
        let dir = tempfile::tempdir().unwrap();
        let text = summary(
            r#"{"geometry":"beam"}"#,
            r#"{"Prism":{"lx":400.0,"ly":100.0,"lz":100.0}}"#,
            1.0,
        );
        for name in ["run", "pilot"] {
            std::fs::create_dir(dir.path().join(name)).unwrap();
            std::fs::write(dir.path().join(name).join("summary.json"), &text).unwrap();
        }
        std::fs::write(dir.path().join("pilot").join("pilot.json"), "{}").unwrap();
        let found = discover(&[dir.path().to_path_buf()]).unwrap();
        assert_eq!(found, vec![dir.path().join("run")]);
        // named, a pilot is read
        let named = discover(&[dir.path().join("pilot")]).unwrap();
        assert_eq!(named, vec![dir.path().join("pilot")]);
    }

    #[test]
    fn compression_and_bending_quantities() {
        let p = Path::new("r/summary.json");
        let r = parse_summary(
            &summary(
                r#"{"geometry":"cube"}"#,
                r#"{"Cube":{"edge":150.0}}"#,
                1000.0,
            ),
            Path::new("r"),
            p,
        )
        .unwrap();
        assert_eq!(r.test, Test::Compression);
        assert_eq!((r.fp, r.dp), (30.0, 0.002));
        // a 400 × 100 × 100 prism is a beam, even untagged; geometry is derived
        let r = parse_summary(
            &summary(
                "{}",
                r#"{"Prism":{"lx":400.0,"ly":100.0,"lz":100.0}}"#,
                12345.0,
            ),
            Path::new("r"),
            p,
        )
        .unwrap();
        assert_eq!(r.test, Test::Bending);
        assert_eq!(r.tags["geometry"], "beam");
        assert!((r.fp - 12.345).abs() < 1e-12);
        assert_eq!(r.dp, 0.5);
        assert_eq!(r.crack.unwrap().distance_mm, Some(10.0));
        // a tag overrides the shape rule
        let r = parse_summary(
            &summary(
                r#"{"test":"compression"}"#,
                r#"{"Prism":{"lx":400.0,"ly":100.0,"lz":100.0}}"#,
                1.0,
            ),
            Path::new("r"),
            p,
        )
        .unwrap();
        assert_eq!(r.test, Test::Compression);
        assert_eq!(r.tags["geometry"], "prism");
        let r = parse_summary(
            &summary(
                r#"{"geometry":"beam"}"#,
                r#"{"Prism":{"lx":300.0,"ly":100.0,"lz":100.0}}"#,
                1.0,
            ),
            Path::new("r"),
            p,
        )
        .unwrap();
        assert_eq!(r.test, Test::Bending);
        let r = parse_summary(
            &summary(
                "{}",
                r#"{"Cylinder":{"diameter":150.0,"height":300.0}}"#,
                1.0,
            ),
            Path::new("r"),
            p,
        )
        .unwrap();
        assert_eq!(
            (r.test, r.tags["geometry"].as_str()),
            (Test::Compression, "cylinder")
        );
    }

    #[test]
    fn missing_fields_name_the_file_and_the_field() {
        let p = Path::new("runs/x/summary.json");
        let full = summary("{}", r#"{"Cube":{"edge":150.0}}"#, 1.0);
        for (cut, name) in [
            ("\"force_N\": 1,", "peak.force_N"),
            ("\"steps\": 200,", "steps"),
            ("\"stop_reason\": \"post_peak\",", "stop_reason"),
            (", \"ns_per_facet_step\": 40.0", "timings.ns_per_facet_step"),
        ] {
            let text = full.replace(cut, "");
            assert_ne!(text, full, "{cut}");
            let e = parse_summary(&text, Path::new("runs/x"), p)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("runs/x/summary.json") && e.contains(&format!("'{name}'")),
                "{e}"
            );
            assert!(!e.contains('\n'));
        }
        let e = parse_summary(&full.replace("\"tags\": {},", ""), Path::new("x"), p).unwrap_err();
        assert!(e.to_string().contains("'tags'"));
        let e = parse_summary(
            &full.replace("\"force_N\": 1", "\"force_N\": \"big\""),
            Path::new("x"),
            p,
        )
        .unwrap_err();
        assert!(e.to_string().contains("must be a number"), "{e}");
        let e = parse_summary("{\"tags\": ", Path::new("x"), p).unwrap_err();
        assert!(e.to_string().contains("not valid JSON"));
        let e = parse_summary(
            &full.replace("\"tags\": {}", "\"tags\": {\"a\": 3}"),
            Path::new("x"),
            p,
        )
        .unwrap_err();
        assert!(e.to_string().contains("tag 'a' must be a string"), "{e}");
    }

    #[test]
    fn curves_by_column_name_and_units() {
        let text = "step,time_s,displacement_mm,reaction_N,stress_MPa,strain,kinetic_Nmm\n0,0,0,0,0,0,0\n10,1e-3,0.1,2000,2.5,1e-3,0\n";
        let f = Path::new("c.csv");
        let c = parse_curve(text, Test::Bending, f).unwrap();
        assert_eq!(c.d, vec![0.0, 0.1]);
        assert_eq!(c.f, vec![0.0, 2.0]);
        let c = parse_curve(text, Test::Compression, f).unwrap();
        assert_eq!(c.d, vec![0.0, 1e-3]);
        assert_eq!(c.f, vec![0.0, 2.5]);
        let e = parse_curve("step,strain\n1,2\n", Test::Compression, f).unwrap_err();
        assert!(
            e.to_string().contains("missing column 'displacement_mm'"),
            "{e}"
        );
        let e = parse_curve(&text.replace("2000", "x"), Test::Compression, f).unwrap_err();
        assert!(
            e.to_string().contains("line 3") && e.to_string().contains("reaction_N"),
            "{e}"
        );
        let e = parse_curve(
            "displacement_mm,reaction_N,stress_MPa,strain\n",
            Test::Compression,
            f,
        )
        .unwrap_err();
        assert!(e.to_string().contains("no data rows"));
    }

    #[test]
    fn measure_takes_d_from_a_gauge() {
        let dir = tempfile::tempdir().unwrap();
        let text = summary(
            r#"{"geometry": "beam"}"#,
            r#"{"Prism": {"lx": 400.0, "ly": 100.0, "lz": 100.0}}"#,
            12000.0,
        )
        .replace(
            r#""displacement_mm": 0.5,"#,
            r#""displacement_mm": 0.5, "gauges": {"deflection_mm": 0.125},"#,
        );
        std::fs::write(dir.path().join("summary.json"), text).unwrap();
        std::fs::write(
            dir.path().join("curve.csv"),
            "step,time_s,displacement_mm,reaction_N,stress_MPa,strain,deflection_mm\n0,0,0,0,0,0,0\n10,1e-3,0.5,12000,1.2,1e-3,0.125\n",
        )
        .unwrap();
        let plain = read_run(dir.path(), true).unwrap();
        assert_eq!(plain.dp, 0.5);
        assert_eq!(plain.curve.as_ref().unwrap().d, vec![0.0, 0.5]);
        assert_eq!(plain.measure, None);
        let r = read_run_measure(dir.path(), true, Some("deflection_mm")).unwrap();
        assert_eq!(r.dp, 0.125);
        assert_eq!(r.curve.as_ref().unwrap().d, vec![0.0, 0.125]);
        assert_eq!(r.curve.as_ref().unwrap().f, vec![0.0, 12.0]);
        assert_eq!(r.measure.as_deref(), Some("deflection_mm"));
        let e = read_run_measure(dir.path(), false, Some("cmod_mm"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("summary.json") && e.contains("cmod_mm") && e.contains("deflection_mm"),
            "{e}"
        );
    }
}
