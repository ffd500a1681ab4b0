//! Reports that cross a stage boundary: one serde struct per JSON report, used by the tool
//! that writes it and by every tool that reads it.
//!
//! A report is written through [`write_json`], which orders every object's keys
//! alphabetically (through `serde_json::Value`), so the bytes do not depend on the order of
//! the struct's fields. It is read through [`read_json`], which names the file and the
//! field of any problem on one line (`runs/r1/summary.json: missing field 'peak.force_N'`).
//!
//! Fields a reader cannot do without are required; fields that only describe the run are
//! `#[serde(default)]` (a missing number reads as NaN), so reports of earlier versions and
//! hand-made test fixtures that carry only what a reader needs remain readable.

pub mod field;
pub mod mmed;
pub mod pilot;
pub mod place;
pub mod tess;

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use std::io::Write as _;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::particles::Specimen;

fn nan() -> f64 {
    f64::NAN
}

/// JSON has no NaN: serde_json writes a non-finite number as `null`, so a report reads
/// `null` back as NaN.
fn f64_or_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn map_f64_or_null<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<String, f64>, D::Error> {
    let m = BTreeMap::<String, Option<f64>>::deserialize(d)?;
    Ok(m.into_iter()
        .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
        .collect())
}

/// A report that could not be read: the file, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadError {
    /// The file as given.
    pub file: String,
    /// What is wrong, naming the field (dotted path) where there is one.
    pub problem: ReadProblem,
}

/// What is wrong with a report.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReadProblem {
    /// The file could not be read.
    Io(String),
    /// The text is not JSON (often: the producer was interrupted while writing).
    Syntax(String),
    /// A required field is absent (dotted path).
    Missing(String),
    /// A field holds the wrong type or value (dotted path, serde's message).
    Invalid(String, String),
    /// The report is of a newer format version than this reader knows.
    Version { found: u32, known: u32 },
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let file = &self.file;
        match &self.problem {
            ReadProblem::Io(e) => write!(f, "{file}: {e}"),
            ReadProblem::Syntax(e) => write!(
                f,
                "{file}: not valid JSON ({e}); the run may have been interrupted: rerun it"
            ),
            ReadProblem::Missing(p) => write!(f, "{file}: missing field '{p}'"),
            ReadProblem::Invalid(p, e) => write!(f, "{file}: field '{p}' {}", plain(e)),
            ReadProblem::Version { found, known } => write!(
                f,
                "{file}: format_version {found} is newer than this tool reads ({known}); use a newer ldpmkit"
            ),
        }
    }
}

impl std::error::Error for ReadError {}

/// serde's "invalid type: string \"big\", expected f64" as a user reads it: "must be a
/// number, found string \"big\"".
fn plain(msg: &str) -> String {
    let Some(rest) = msg.strip_prefix("invalid type: ") else {
        return format!(": {msg}");
    };
    let Some((found, expected)) = rest.rsplit_once(", expected ") else {
        return format!(": {msg}");
    };
    let expected = match expected {
        "f64" | "f32" => "a number",
        "u64" | "u32" | "usize" => "a non-negative integer",
        "i64" | "i32" => "an integer",
        "a boolean" => "true or false",
        other => other,
    };
    format!("must be {expected}, found {found}")
}

/// A JSON report that crosses a stage boundary.
pub trait Report: Serialize + DeserializeOwned {
    /// The format version this build writes, and the newest it reads. A report without a
    /// `format_version` key was written before versioning and reads as version 1.
    const VERSION: u32;
}

#[derive(Deserialize)]
struct Versioned {
    #[serde(default)]
    format_version: Option<u32>,
}

/// Refuses a report of a newer format version than `T`'s (`None`: written before
/// versioning, read as version 1). For readers that address a report's JSON directly.
pub fn check_version<T: Report>(found: Option<u32>, file: &Path) -> Result<(), ReadError> {
    match found {
        Some(found) if found > T::VERSION => Err(ReadError {
            file: file.display().to_string(),
            problem: ReadProblem::Version {
                found,
                known: T::VERSION,
            },
        }),
        _ => Ok(()),
    }
}

/// Parses a report from `text` (`file` names it in errors).
pub fn parse_json<T: Report>(text: &str, file: &Path) -> Result<T, ReadError> {
    let err = |problem| ReadError {
        file: file.display().to_string(),
        problem,
    };
    // The version first: a newer report is refused as such, not by its first unknown field.
    if let Ok(v) = serde_json::from_str::<Versioned>(text) {
        check_version::<T>(v.format_version, file)?;
    }
    let mut de = serde_json::Deserializer::from_str(text);
    let value: Result<T, _> = serde_path_to_error::deserialize(&mut de);
    let value = value.map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if !inner.is_data() {
            return err(ReadProblem::Syntax(inner.to_string()));
        }
        let msg = strip_position(&inner.to_string());
        // serde names a missing field in its message, the path stops at its parent
        match msg
            .strip_prefix("missing field `")
            .and_then(|m| m.strip_suffix('`'))
        {
            Some(name) if path == "." => err(ReadProblem::Missing(name.to_string())),
            Some(name) => err(ReadProblem::Missing(format!("{path}.{name}"))),
            None => err(ReadProblem::Invalid(path, msg)),
        }
    })?;
    de.end()
        .map_err(|e| err(ReadProblem::Syntax(e.to_string())))?;
    Ok(value)
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// Reads a report from a file.
pub fn read_json<T: Report>(path: &Path) -> Result<T, ReadError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReadError {
        file: path.display().to_string(),
        problem: ReadProblem::Io(e.to_string()),
    })?;
    parse_json(&text, path)
}

/// The text of a report: pretty JSON with its `format_version`, every object's keys in
/// alphabetical order.
pub fn to_json_text<T: Report>(report: &T) -> Result<String, serde_json::Error> {
    let mut v = serde_json::to_value(report)?;
    if let serde_json::Value::Object(m) = &mut v {
        m.insert("format_version".into(), T::VERSION.into());
    }
    serde_json::to_string_pretty(&v)
}

/// Writes a report atomically (a temporary file renamed into place).
pub fn write_json<T: Report>(path: &Path, report: &T) -> Result<(), crate::Error> {
    crate::container::write_atomic(path, |w| {
        let text = to_json_text(report).map_err(std::io::Error::other)?;
        w.write_all(text.as_bytes())
    })
}

/// `summary.json` of `ldpm-run`: what the run was, its peak, its measures and its checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Producer (`ldpm-run`).
    #[serde(default)]
    pub tool: String,
    /// Producer version.
    #[serde(default)]
    pub version: String,
    /// The tessellation the run read.
    #[serde(default)]
    pub tessellation: TessRef,
    /// The facet law (`cusatis`, `elastic`).
    #[serde(default)]
    pub law: String,
    /// `--tag KEY=VALUE` of the run.
    pub tags: BTreeMap<String, String>,
    /// The specimen of the tessellation.
    pub specimen: Specimen,
    /// The resolved run configuration (ldpm-run's `RunConfig`, as written).
    #[serde(default)]
    pub config: serde_json::Value,
    /// Model size.
    pub model: ModelSize,
    /// The time step and its stability estimates.
    #[serde(default)]
    pub time_step: TimeStep,
    /// Nominal section and length along the loading axis.
    #[serde(default)]
    pub nominal: Nominal,
    /// The speed/accuracy knobs in force.
    #[serde(default)]
    pub knobs: Knobs,
    /// Steps run.
    pub steps: u64,
    /// Time reached, s.
    #[serde(default = "nan")]
    #[serde(deserialize_with = "f64_or_null")]
    pub t_end_s: f64,
    /// Why the run stopped (`post_peak`, `max_displacement`, `t_end`, …).
    pub stop_reason: String,
    /// The peak of the load.
    pub peak: RunPeak,
    /// The gauges (measures beside the loading displacement).
    #[serde(default)]
    pub gauges: Vec<GaugeInfo>,
    /// The rollers (beam supports), in config order.
    #[serde(default)]
    pub rollers: Vec<RollerInfo>,
    /// Secant stiffness at the peak over the secant at 40 % of it, per measure.
    #[serde(default)]
    pub linearity: Option<Linearity>,
    /// Energy dissipated before the peak, by region.
    #[serde(default)]
    pub prepeak_dissipation: Option<PrepeakDissipation>,
    /// Every parameter that came from a default rather than from the user's files.
    #[serde(default)]
    pub assumptions: serde_json::Value,
    /// The kinetic-energy check before the peak.
    pub kinetic_energy_check: KineticCheck,
    /// A zoned run: the largest stress-to-strength ratio of the facets held elastic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elastic_strength_check: Option<StrengthCheck>,
    /// Step of the snapshot written at the peak.
    #[serde(default)]
    pub peak_snapshot_step: Option<u64>,
    /// The law's post-processing (none for the elastic law).
    #[serde(default)]
    pub analysis: Option<Analysis>,
    /// Final energies, N·mm.
    #[serde(rename = "energy_Nmm")]
    pub energy: Energy,
    /// Wall-clock timings (excluded from comparisons of outputs).
    pub timings: Timings,
}

impl Report for RunSummary {
    const VERSION: u32 = 1;
}

/// The tessellation a run read.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TessRef {
    /// The path as given.
    pub path: String,
    /// Its payload checksum, 16 hex digits.
    pub checksum: String,
}

/// Model size of a run.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelSize {
    /// Nodes.
    pub nodes: u64,
    /// Facets.
    pub facets: u64,
    /// Tetrahedra.
    pub tets: u64,
    /// Constrained degrees of freedom.
    #[serde(default)]
    pub constrained_dofs: u64,
    /// Degree-of-freedom definitions a later constraint overrode.
    #[serde(default)]
    pub overridden_dof_definitions: u64,
}

/// The time step of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TimeStep {
    /// Step used, s.
    #[serde(deserialize_with = "f64_or_null")]
    pub dt_s: f64,
    /// Gershgorin bound of the stable step, s.
    #[serde(deserialize_with = "f64_or_null")]
    pub stable_gershgorin_s: f64,
    /// Power-iteration estimate of the stable step, s.
    #[serde(deserialize_with = "f64_or_null")]
    pub stable_power_iteration_s: f64,
    /// Safety factor applied.
    #[serde(deserialize_with = "f64_or_null")]
    pub safety: f64,
}

impl Default for TimeStep {
    fn default() -> Self {
        Self {
            dt_s: f64::NAN,
            stable_gershgorin_s: f64::NAN,
            stable_power_iteration_s: f64::NAN,
            safety: f64::NAN,
        }
    }
}

/// Nominal section and length along the loading axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Nominal {
    /// Area normal to the loading axis, mm².
    #[serde(deserialize_with = "f64_or_null")]
    pub area_mm2: f64,
    /// Length along the loading axis, mm.
    #[serde(deserialize_with = "f64_or_null")]
    pub length_mm: f64,
}

impl Default for Nominal {
    fn default() -> Self {
        Self {
            area_mm2: f64::NAN,
            length_mm: f64::NAN,
        }
    }
}

/// The speed/accuracy knobs of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Knobs {
    /// Safety factor on the stable step.
    #[serde(deserialize_with = "f64_or_null")]
    pub safety: f64,
    /// Stable-step estimate (`gershgorin`, `power`).
    pub estimate: String,
    /// Mass scaling factor.
    #[serde(deserialize_with = "f64_or_null")]
    pub mass_scaling: f64,
    /// Target step of selective mass scaling, s (0: none).
    #[serde(deserialize_with = "f64_or_null")]
    pub target_dt_s: f64,
    /// Mass added by scaling, fraction of the physical mass.
    #[serde(deserialize_with = "f64_or_null")]
    pub added_mass_fraction: f64,
    /// Loading-rate factor.
    #[serde(deserialize_with = "f64_or_null")]
    pub rate_scale: f64,
    /// Steps between curve rows.
    pub curve_every: u64,
}

impl Default for Knobs {
    fn default() -> Self {
        Self {
            safety: f64::NAN,
            estimate: String::new(),
            mass_scaling: f64::NAN,
            target_dt_s: f64::NAN,
            added_mass_fraction: f64::NAN,
            rate_scale: f64::NAN,
            curve_every: 0,
        }
    }
}

/// The peak of a run's load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunPeak {
    /// Reaction of the loading body, N.
    #[serde(rename = "force_N")]
    #[serde(deserialize_with = "f64_or_null")]
    pub force_n: f64,
    /// Loading displacement, mm.
    #[serde(deserialize_with = "f64_or_null")]
    pub displacement_mm: f64,
    /// Nominal stress, MPa.
    #[serde(rename = "stress_MPa")]
    #[serde(deserialize_with = "f64_or_null")]
    pub stress_mpa: f64,
    /// Nominal strain.
    #[serde(deserialize_with = "f64_or_null")]
    pub strain: f64,
    /// Time, s.
    #[serde(deserialize_with = "f64_or_null")]
    pub time_s: f64,
    /// Step.
    pub step: u64,
    /// Each gauge's reading at the peak, by gauge name.
    #[serde(default)]
    #[serde(deserialize_with = "map_f64_or_null")]
    pub gauges: BTreeMap<String, f64>,
}

/// One gauge of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaugeInfo {
    /// Name (the `curve.csv` column).
    pub name: String,
    /// Unit (`-` for a strain gauge, `mm` for a displacement).
    pub unit: String,
    /// Direction of the measured component.
    pub direction: [f64; 3],
    /// Gauge length, mm (0 for a displacement).
    #[serde(deserialize_with = "f64_or_null")]
    pub length_mm: f64,
    /// Nodes of each `at` anchor.
    pub nodes_at: Vec<u64>,
    /// Nodes of each `from` anchor.
    pub nodes_from: Vec<u64>,
    /// How far each anchor's fit reads from its point, mm (empty in summaries written
    /// before it was recorded).
    #[serde(default)]
    pub fit_offset_mm: Vec<f64>,
}

/// One roller of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RollerInfo {
    /// Name.
    pub name: String,
    /// Radius, mm.
    #[serde(deserialize_with = "f64_or_null")]
    pub radius_mm: f64,
    /// `pinned`, `free` or `load`.
    pub support: String,
    /// Surface nodes that can touch it.
    pub candidate_nodes: u64,
    /// How far it was moved to touch the specimen, mm.
    #[serde(deserialize_with = "f64_or_null")]
    pub seated_by_mm: f64,
}

/// Secant stiffness at the peak over the secant at 40 % of the peak load, per measure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Linearity {
    /// The load at the 40 % point, N.
    #[serde(rename = "load_at_40pct_N")]
    #[serde(deserialize_with = "f64_or_null")]
    pub load_at_40pct_n: f64,
    /// Per measure (`displacement_mm`, then each gauge).
    #[serde(flatten)]
    pub measures: BTreeMap<String, MeasureLinearity>,
}

/// The linearity of one measure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasureLinearity {
    /// The measure at 40 % of the peak load.
    #[serde(deserialize_with = "f64_or_null")]
    pub at_40pct: f64,
    /// The measure at the peak.
    #[serde(deserialize_with = "f64_or_null")]
    pub at_peak: f64,
    /// The ratio of the secants (1: linear to the peak); absent when a measure is 0.
    pub secant_at_peak_over_secant_at_40pct: Option<f64>,
}

/// Energy dissipated before the peak, by region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrepeakDissipation {
    /// Step of the split.
    pub step: u64,
    /// Reaction then, N.
    #[serde(rename = "reaction_N")]
    #[serde(deserialize_with = "f64_or_null")]
    pub reaction_n: f64,
    /// Contact zone size, mm.
    #[serde(deserialize_with = "f64_or_null")]
    pub contact_zone_mm: f64,
    /// Mid-span band half-width, mm.
    #[serde(deserialize_with = "f64_or_null")]
    pub midspan_band_mm: f64,
    /// Sum over the regions, N·mm.
    #[serde(rename = "total_Nmm")]
    #[serde(deserialize_with = "f64_or_null")]
    pub total_nmm: f64,
    /// Sum of the negative facet energies, N·mm (bounds how far each share is from exact;
    /// NaN in summaries written before it was recorded).
    #[serde(rename = "negative_Nmm")]
    #[serde(default = "nan", deserialize_with = "f64_or_null")]
    pub negative_nmm: f64,
    /// Facets with a negative energy (0 in summaries written before it was recorded).
    #[serde(default)]
    pub negative_facets: u64,
    /// Energy per region, N·mm.
    #[serde(rename = "regions_Nmm")]
    #[serde(deserialize_with = "map_f64_or_null")]
    pub regions_nmm: BTreeMap<String, f64>,
}

/// The strength check of a zoned run's elastic facets (ldpm-run `[zones]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrengthCheck {
    /// Largest stress over the full law's strength on an elastic facet, over the run's curve rows.
    pub max_ratio: f64,
    /// That facet's centroid, mm.
    pub position_mm: [f64; 3],
    /// That facet (file order).
    pub facet: u32,
    /// The step.
    pub step: u64,
    /// `zones.strength_warning`.
    pub warning_limit: f64,
    /// `zones.strength_error`.
    pub error_limit: f64,
}

/// The kinetic-energy check of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct KineticCheck {
    /// Largest kinetic energy over external work from half the peak load to the peak.
    #[serde(deserialize_with = "f64_or_null")]
    pub max_ratio_to_external_work_before_peak: f64,
    /// The warning limit.
    #[serde(deserialize_with = "f64_or_null")]
    pub limit: f64,
    /// Whether the ratio passed the limit.
    pub warning: bool,
}

impl Default for KineticCheck {
    fn default() -> Self {
        Self {
            max_ratio_to_external_work_before_peak: f64::NAN,
            limit: f64::NAN,
            warning: false,
        }
    }
}

/// The Cusatis law's post-processing of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Analysis {
    /// Energy dissipated by the facets, N·mm.
    #[serde(rename = "dissipated_energy_Nmm")]
    #[serde(deserialize_with = "f64_or_null")]
    pub dissipated_energy_nmm: f64,
    /// Largest crack opening, mm.
    #[serde(deserialize_with = "f64_or_null")]
    pub max_crack_opening_mm: f64,
    /// Material fields of the tessellation the law did not use.
    pub unused_material_fields: Vec<String>,
    /// The beam's crack at the bottom face (`analysis.beam_crack`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beam_crack: Option<BeamCrack>,
}

impl Default for Analysis {
    fn default() -> Self {
        Self {
            dissipated_energy_nmm: f64::NAN,
            max_crack_opening_mm: f64::NAN,
            unused_material_fields: Vec::new(),
            beam_crack: None,
        }
    }
}

/// Where a beam cracked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeamCrack {
    /// Whether an opening was found at the bottom face.
    pub found: bool,
    /// Position along the beam, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_mm: Option<f64>,
    /// Distance from mid-span, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distance_from_midspan_mm: Option<f64>,
    /// Largest opening at the bottom, mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_bottom_opening_mm: Option<f64>,
}

/// Final energies of a run, N·mm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Energy {
    /// Kinetic energy.
    #[serde(deserialize_with = "f64_or_null")]
    pub kinetic: f64,
    /// Internal (facet) work.
    #[serde(deserialize_with = "f64_or_null")]
    pub internal: f64,
    /// External work.
    #[serde(deserialize_with = "f64_or_null")]
    pub external: f64,
    /// Work of the damping.
    #[serde(deserialize_with = "f64_or_null")]
    pub damping: f64,
    /// Frictional dissipation at the contacts.
    #[serde(deserialize_with = "f64_or_null")]
    pub friction: f64,
    /// Balance error at the end, relative.
    #[serde(deserialize_with = "f64_or_null")]
    pub balance_error_final: f64,
    /// Largest balance error, relative to the final external work.
    #[serde(deserialize_with = "f64_or_null")]
    pub balance_error_max: f64,
    /// How the balance error is defined.
    pub balance_error_definition: String,
}

impl Default for Energy {
    fn default() -> Self {
        Self {
            kinetic: f64::NAN,
            internal: f64::NAN,
            external: f64::NAN,
            damping: f64::NAN,
            friction: f64::NAN,
            balance_error_final: f64::NAN,
            balance_error_max: f64::NAN,
            balance_error_definition: String::new(),
        }
    }
}

/// Wall-clock timings of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Wall time, s.
    #[serde(deserialize_with = "f64_or_null")]
    pub wall_s: f64,
    /// Wall time per step, s.
    #[serde(deserialize_with = "f64_or_null")]
    pub per_step_s: f64,
    /// Wall time to the peak, s.
    #[serde(default = "nan")]
    #[serde(deserialize_with = "f64_or_null")]
    pub wall_to_peak_s: f64,
    /// ns per facet and step.
    #[serde(deserialize_with = "f64_or_null")]
    pub ns_per_facet_step: f64,
    /// Threads.
    #[serde(default)]
    pub threads: u64,
    /// The facet kernel that ran and its instruction set (`vector/avx2` or `scalar/baseline`;
    /// empty in summaries written before there was a choice).
    #[serde(default)]
    pub kernel: String,
}

/// `case.json` of a speed/accuracy case (`pipelines/accuracy/case.sh` writes it last,
/// atomically; `mcstats-accuracy` reads it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseRecord {
    /// The knob's setting.
    pub x: f64,
    /// The series (e.g. the specimen).
    #[serde(default)]
    pub series: String,
    /// The realization.
    #[serde(default)]
    pub realization: i64,
    /// The exit status of the case's command (0: the case ran).
    pub exit: i64,
    /// Wall time of the case, s.
    pub wall_s: f64,
    /// The command's last error line when it failed.
    #[serde(default)]
    pub message: String,
}

impl Report for CaseRecord {
    const VERSION: u32 = 1;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> RunSummary {
        let text = r#"{
            "tags": {"geometry": "cube", "realization": "1"},
            "specimen": {"Cube": {"edge": 150.0}},
            "model": {"nodes": 10, "facets": 120, "tets": 10},
            "steps": 200, "stop_reason": "post_peak",
            "peak": {"force_N": 1000.0, "displacement_mm": 0.5, "stress_MPa": 30.0,
                     "strain": 0.002, "time_s": 0.01, "step": 100, "gauges": {"cmod_mm": 0.01}},
            "kinetic_energy_check": {"warning": false},
            "energy_Nmm": {"external": 5.0},
            "timings": {"wall_s": 1.0, "per_step_s": 0.005, "ns_per_facet_step": 40.0}
        }"#;
        parse_json(text, Path::new("r/summary.json")).unwrap()
    }

    #[test]
    fn a_summary_round_trips_with_sorted_keys_and_its_version() {
        let s = sample();
        assert_eq!(s.peak.gauges["cmod_mm"], 0.01);
        assert!(s.energy.internal.is_nan(), "an absent number reads as NaN");
        assert!(s.analysis.is_none());
        let text = to_json_text(&s).unwrap();
        assert!(text.contains("\"format_version\": 1"), "{text}");
        let keys: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("  \"") && !l.starts_with("   "))
            .map(|l| l.trim().split('"').nth(1).unwrap())
            .collect();
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        assert_eq!(keys, sorted, "top-level keys in alphabetical order");
        let back: RunSummary = parse_json(&text, Path::new("x")).unwrap();
        // NaN != NaN: compare the texts
        assert_eq!(to_json_text(&back).unwrap(), text);
    }

    #[test]
    fn a_summary_written_before_the_negative_energies_were_recorded_reads() {
        // summary.json of 2026-12-17 morning runs: prepeak_dissipation without
        // negative_Nmm / negative_facets (the sensitivity example refused them)
        let mut v = serde_json::to_value(sample()).unwrap();
        v["prepeak_dissipation"] = serde_json::json!({
            "step": 10, "reaction_N": 1.0, "contact_zone_mm": 36.0, "midspan_band_mm": 20.0,
            "total_Nmm": 3.0, "regions_Nmm": {"midspan": 2.0, "rest": 1.0}
        });
        let s: RunSummary = parse_json(&v.to_string(), Path::new("old/summary.json")).unwrap();
        let p = s.prepeak_dissipation.unwrap();
        assert!(p.negative_nmm.is_nan());
        assert_eq!((p.negative_facets, p.total_nmm), (0, 3.0));
    }

    #[test]
    fn problems_name_the_file_and_the_field() {
        let text = to_json_text(&sample()).unwrap();
        let file = Path::new("runs/r1/summary.json");
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["peak"].as_object_mut().unwrap().remove("force_N");
        let e = parse_json::<RunSummary>(&v.to_string(), file).unwrap_err();
        assert_eq!(e.problem, ReadProblem::Missing("peak.force_N".into()));
        assert_eq!(
            e.to_string(),
            "runs/r1/summary.json: missing field 'peak.force_N'"
        );
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v.as_object_mut().unwrap().remove("steps");
        let e = parse_json::<RunSummary>(&v.to_string(), file).unwrap_err();
        assert_eq!(e.problem, ReadProblem::Missing("steps".into()));
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["peak"]["step"] = "many".into();
        let e = parse_json::<RunSummary>(&v.to_string(), file).unwrap_err();
        match &e.problem {
            ReadProblem::Invalid(p, m) => {
                assert_eq!(p, "peak.step");
                assert!(m.contains("invalid type"), "{m}");
                assert!(
                    e.to_string()
                        .contains("must be a non-negative integer, found string"),
                    "{e}"
                );
                assert!(!m.contains(" at line "), "no position in: {m}");
            }
            other => panic!("{other:?}"),
        }
        let e = parse_json::<RunSummary>(&text[..text.len() / 2], file).unwrap_err();
        assert!(matches!(e.problem, ReadProblem::Syntax(_)), "{e}");
        assert!(e.to_string().contains("not valid JSON"), "{e}");
        let e = parse_json::<RunSummary>(&format!("{text} x"), file).unwrap_err();
        assert!(
            matches!(e.problem, ReadProblem::Syntax(_)),
            "trailing text: {e}"
        );
    }

    #[test]
    fn a_newer_version_is_refused_and_an_unversioned_report_reads() {
        let text = to_json_text(&sample()).unwrap();
        let newer = text.replace("\"format_version\": 1", "\"format_version\": 2");
        let e = parse_json::<RunSummary>(&newer, Path::new("s.json")).unwrap_err();
        assert_eq!(e.problem, ReadProblem::Version { found: 2, known: 1 });
        assert!(e.to_string().starts_with("s.json: format_version 2"), "{e}");
        let old = text.replace("  \"format_version\": 1,\n", "");
        assert!(!old.contains("format_version"));
        parse_json::<RunSummary>(&old, Path::new("s.json")).unwrap();
    }

    #[test]
    fn write_json_is_atomic_and_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("summary.json");
        write_json(&p, &sample()).unwrap();
        let back: RunSummary = read_json(&p).unwrap();
        assert_eq!(back.steps, 200);
        let e = read_json::<RunSummary>(&dir.path().join("none.json")).unwrap_err();
        assert!(matches!(e.problem, ReadProblem::Io(_)), "{e}");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "no temporary file left");
    }
}
