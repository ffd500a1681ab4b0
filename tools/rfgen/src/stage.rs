//! The stage: one job per command (`random`, `gradient`, `combine` write fields; `info`
//! and `spectrum` read them), each a validated description in and a report document out.
//! Progress goes to an [`Observer`]; nothing here prints or exits.

use std::path::{Path, PathBuf};
use std::time::Instant;

use ldpm_formats::field::{Field, Generator};
use ldpm_formats::report::field::{ArtifactInfo, FieldSummary, InputInfo, SpectrumReport};
use ldpm_formats::stage::{Event, Observer};
use ldpm_formats::{Provenance, load, save, vtk};
use serde_json::{Value, json};

use crate::analysis::{Shell, radial_power_spectrum, spectral_slope};
use crate::gradient::{GradientParams, gradient_field};
use crate::random::{FieldGenerator, RandomParams, realization_seed};
use crate::spectrum::Convention;

const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Where a field (or each realization) is written.
#[derive(Debug, Clone)]
pub struct Outputs {
    /// The `.field`. With several realizations, `{r}` in the name becomes the realization
    /// number, or `_rNNN` is added before the extension.
    pub field: PathBuf,
    /// The `.vti` beside it, same naming rule.
    pub vtk: Option<PathBuf>,
    /// The `.vti` in mm of the box `[0, d]³` the field governs (d: the largest dimension of
    /// the specimen it is placed into), instead of the unit box.
    pub vtk_domain_mm: Option<f64>,
}

/// Realizations of a Gaussian random field.
#[derive(Debug, Clone)]
pub struct RandomJob {
    /// Lattice shape (checked by [`crate::check_shape`]).
    pub shape: [usize; 3],
    /// Spectrum and marginal map.
    pub params: RandomParams,
    /// Run seed (realization r uses [`realization_seed`]).
    pub seed: u64,
    /// Realizations (≥ 1).
    pub realizations: u64,
    /// Where they go.
    pub out: Outputs,
}

/// A directional field.
#[derive(Debug, Clone)]
pub struct GradientJob {
    /// Lattice shape.
    pub shape: [usize; 3],
    /// Axis, sign, profile.
    pub params: GradientParams,
    /// Where it goes.
    pub out: Outputs,
}

/// A weighted sum of fields of one shape.
#[derive(Debug, Clone)]
pub struct CombineJob {
    /// The fields.
    pub inputs: Vec<PathBuf>,
    /// One weight per input (`None`: all 1).
    pub weights: Option<Vec<f64>>,
    /// Standardize the sum to mean 0, variance 1.
    pub standardize: bool,
    /// Where it goes.
    pub out: Outputs,
}

/// Why a job did not complete.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    /// A parameter out of range (`realizations`, `weights`, `k_range`).
    #[error(transparent)]
    Param(#[from] ldpm_formats::stage::ParamError),
    /// The generator refused its parameters or inputs.
    #[error(transparent)]
    Rfgen(#[from] crate::RfgenError),
    /// Fields of different shapes (the first input named).
    #[error("{source} (first input {}); combine fields of one shape", first.display())]
    Combine {
        /// The first input.
        first: PathBuf,
        /// What is wrong.
        source: crate::RfgenError,
    },
    /// A file could not be read or written.
    #[error(transparent)]
    File(#[from] ldpm_formats::Error),
    /// An output cannot be written where asked (checked before any work).
    #[error("{0}")]
    Output(String),
    /// An artifact `info` does not read (unknown kind or version).
    #[error("{}: {why}", file.display())]
    Unreadable {
        /// The file.
        file: PathBuf,
        /// Why.
        why: String,
    },
}

/// The output path of realization `r` of `count`.
pub fn realization_path(p: &Path, r: u64, count: u64) -> PathBuf {
    if count <= 1 {
        return p.to_path_buf();
    }
    let s = p.to_string_lossy();
    if s.contains("{r}") {
        return PathBuf::from(s.replace("{r}", &format!("{r:03}")));
    }
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match p.extension() {
        Some(e) => format!("{stem}_r{r:03}.{}", e.to_string_lossy()),
        None => format!("{stem}_r{r:03}"),
    };
    p.with_file_name(name)
}

/// Checks, before any work, that the field (and its `.vti`) can be written.
fn check_outputs(out: &Outputs) -> Result<(), StageError> {
    use ldpm_formats::container::check_output_kind;
    check_output_kind(&out.field, "a field", &["field"]).map_err(StageError::Output)?;
    if let Some(v) = &out.vtk {
        check_output_kind(v, "the VTK image of a field", &["vti"]).map_err(StageError::Output)?;
    }
    if let Some(d) = out.vtk_domain_mm
        && !(d.is_finite() && d > 0.0)
    {
        return Err(StageError::Output(format!(
            "the .vti's domain {d} mm: must be a positive number (the largest dimension of the specimen the field governs)"
        )));
    }
    for p in std::iter::once(&out.field).chain(&out.vtk) {
        ldpm_formats::container::check_file_output(&realization_path(p, 0, 1))
            .map_err(StageError::Output)?;
    }
    Ok(())
}

fn write_field(
    out: &Outputs,
    r: u64,
    count: u64,
    prov: &Provenance,
    field: &Field,
) -> Result<Value, StageError> {
    let path = realization_path(&out.field, r, count);
    let checksum = save(&path, prov, field)?;
    let vtk_path = out.vtk.as_ref().map(|v| realization_path(v, r, count));
    if let Some(v) = &vtk_path {
        vtk::write_field_vti(v, field, "value", out.vtk_domain_mm)?;
    }
    Ok(json!({
        "path": path,
        "vtk": vtk_path,
        "vtk_domain_mm": out.vtk_domain_mm,
        "checksum": ldpm_formats::container::checksum_hex(checksum),
        "shape": field.shape,
        "stats": { "min": field.stats.min, "max": field.stats.max,
                   "mean": field.stats.mean, "std": field.stats.std },
    }))
}

/// Generates and writes the realizations; returns the report (`files`: one entry each).
pub fn random(job: &RandomJob, observer: &mut dyn Observer) -> Result<Value, StageError> {
    check_outputs(&job.out)?;
    if job.realizations == 0 {
        let why = "must be at least 1";
        return Err(ldpm_formats::stage::ParamError::new("realizations", 0, why).into());
    }
    let (shape, p) = (job.shape, job.params);
    let mut generator = FieldGenerator::new(shape, p)?;
    let params_json = json!({
        "command": "random", "shape": shape, "a": p.a, "convention": p.convention.name(),
        "map": p.map.describe(), "seed": job.seed, "realizations": job.realizations,
    });
    let mut files = Vec::new();
    let t0 = Instant::now();
    let mut values = Vec::new();
    for r in 0..job.realizations {
        let seed = realization_seed(job.seed, r);
        generator.generate_into(seed, &mut values);
        let field = Field::new(
            shape,
            std::mem::take(&mut values),
            Generator::Random {
                a: p.a,
                convention: p.convention.name().into(),
                seed,
                realization: r,
                map: p.map.describe(),
            },
        );
        let prov = Provenance::new("rfgen", VERSION, &params_json.to_string(), Some(job.seed));
        let mut entry = write_field(&job.out, r, job.realizations, &prov, &field)?;
        entry["realization"] = json!(r);
        entry["seed"] = json!(seed);
        entry["timings_s"] = json!(generator.timings());
        files.push(entry);
        values = field.values;
        if job.realizations > 1 {
            observer.event(Event::Progress {
                fraction: (r + 1) as f64 / job.realizations as f64,
                status: &format!("{}/{} realizations", r + 1, job.realizations),
            });
        }
    }
    Ok(
        json!({ "command": "random", "params": params_json, "files": files,
               "wall_s": t0.elapsed().as_secs_f64() }),
    )
}

/// Writes the gradient field; returns the report.
pub fn gradient(job: &GradientJob) -> Result<Value, StageError> {
    check_outputs(&job.out)?;
    let field = gradient_field(job.shape, &job.params)?;
    let p = &job.params;
    let axis = ["x", "y", "z"][p.axis];
    let params_json = json!({
        "command": "gradient", "shape": job.shape, "axis": axis,
        "sign": if p.sign > 0 { "+" } else { "-" }, "profile": p.profile.describe(),
    });
    let prov = Provenance::new("rfgen", VERSION, &params_json.to_string(), None);
    let entry = write_field(&job.out, 0, 1, &prov, &field)?;
    Ok(json!({ "command": "gradient", "params": params_json, "files": [entry] }))
}

/// Writes the weighted sum; returns the report.
pub fn combine(job: &CombineJob) -> Result<Value, StageError> {
    check_outputs(&job.out)?;
    let loaded = job
        .inputs
        .iter()
        .map(load::<Field>)
        .collect::<Result<Vec<_>, _>>()?;
    let weights = job
        .weights
        .clone()
        .unwrap_or_else(|| vec![1.0; loaded.len()]);
    if weights.len() != loaded.len() {
        let why = format!(
            "{} weights for {} input fields; give one weight per input",
            weights.len(),
            loaded.len()
        );
        let list = weights.iter().map(f64::to_string).collect::<Vec<_>>();
        return Err(ldpm_formats::stage::ParamError::new("weights", list.join(","), why).into());
    }
    let fields: Vec<&Field> = loaded.iter().map(|l| &l.value).collect();
    let sums: Vec<u64> = loaded.iter().map(|l| l.checksum).collect();
    let field =
        crate::combine::combine(&fields, &weights, &sums, job.standardize).map_err(|source| {
            StageError::Combine {
                first: job.inputs[0].clone(),
                source,
            }
        })?;
    let params_json = json!({
        "command": "combine", "inputs": job.inputs, "weights": weights,
        "standardize": job.standardize,
    });
    let mut prov = Provenance::new("rfgen", VERSION, &params_json.to_string(), None);
    for (p, l) in job.inputs.iter().zip(&loaded) {
        prov = prov.with_input(&p.to_string_lossy(), "field", l.checksum);
    }
    let entry = write_field(&job.out, 0, 1, &prov, &field)?;
    Ok(json!({ "command": "combine", "params": params_json, "files": [entry] }))
}

/// The artifact kinds `info` reads, with the format version this build reads (`None`: the
/// kind's version belongs to its tool, e.g. ldpm-run's checkpoints).
fn known_kind(kind: &str) -> Option<Option<u32>> {
    use ldpm_formats::Artifact;
    use ldpm_formats::particles::Particles;
    use ldpm_formats::tessellation::Tessellation;
    match kind {
        k if k == Field::KIND => Some(Some(Field::VERSION)),
        k if k == Particles::KIND => Some(Some(Particles::VERSION)),
        k if k == Tessellation::KIND => Some(Some(Tessellation::VERSION)),
        "checkpoint" => Some(None),
        _ => None,
    }
}

/// Header, provenance and (for a field) statistics of any ldpmkit artifact.
pub fn info(file: &Path) -> Result<ArtifactInfo, StageError> {
    let header = ldpm_formats::container::peek_header(file)?;
    let unreadable = |why: String| StageError::Unreadable {
        file: file.to_path_buf(),
        why,
    };
    match known_kind(&header.kind) {
        None => {
            return Err(unreadable(format!(
                "unknown artifact kind '{}' (ldpmkit writes field, particles, tessellation and checkpoint files)",
                header.kind
            )));
        }
        Some(Some(v)) if v != header.version => {
            return Err(unreadable(format!(
                "{} format version {} (this build reads version {v}); use the ldpmkit that wrote it",
                header.kind, header.version
            )));
        }
        _ => {}
    }
    // every kind this crate can decode is decoded (one read of the file), so `info` vouches
    // for the payload and not only for the header; a checkpoint's state is ldpm-run's
    // type: header and provenance only
    let (header, prov, field) = match header.kind.as_str() {
        "field" => {
            let l = load::<Field>(file)?;
            let f = &l.value;
            let summary = FieldSummary {
                dim: f.dim,
                shape: f.shape,
                spacing: f.spacing(),
                stats: f.stats,
                generator: format!("{:?}", f.generator),
            };
            (header, l.provenance, Some(summary))
        }
        "particles" => {
            let l = load::<ldpm_formats::particles::Particles>(file)?;
            (header, l.provenance, None)
        }
        "tessellation" => {
            let l = load::<ldpm_formats::tessellation::Tessellation>(file)?;
            (header, l.provenance, None)
        }
        _ => {
            let (h, p) = ldpm_formats::container::load_provenance(file)?;
            (h, p, None)
        }
    };
    Ok(ArtifactInfo {
        path: file.display().to_string(),
        kind: header.kind,
        artifact_version: header.version,
        payload_bytes: header.payload_len,
        checksum: ldpm_formats::container::checksum_hex(header.checksum),
        producer: prov.producer,
        producer_version: prov.producer_version,
        seed: prov.seed,
        params: serde_json::from_str::<Value>(&prov.params_json)
            .unwrap_or(Value::String(prov.params_json.clone())),
        inputs: prov
            .inputs
            .iter()
            .map(|r| InputInfo {
                path: r.path.clone(),
                kind: r.kind.clone(),
                checksum: ldpm_formats::container::checksum_hex(r.checksum),
            })
            .collect(),
        field,
    })
}

/// The radially averaged power spectrum of a field and its log-log slope.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// The shells.
    pub shells: Vec<Shell>,
    /// Fit range, cycles per unit length.
    pub k_range: (f64, f64),
    /// The fitted slope (`None`: fewer than three shells in the range).
    pub slope: Option<f64>,
    /// The slope the generator's spectrum has (random fields only).
    pub expected: Option<f64>,
}

impl Spectrum {
    /// The report `rfgen spectrum --json` prints for the field at `path`.
    pub fn report(&self, path: &Path) -> SpectrumReport {
        SpectrumReport {
            path: path.display().to_string(),
            k_range: [self.k_range.0, self.k_range.1],
            slope: self.slope,
            expected_slope: self.expected,
            shells: self.shells.len(),
        }
    }
}

/// The spectrum of `file`, its slope fitted over `k_range` (default: 1 to the Nyquist
/// frequency of the shortest axis).
pub fn spectrum(file: &Path, k_range: Option<(f64, f64)>) -> Result<Spectrum, StageError> {
    let loaded = load::<Field>(file)?;
    let f = &loaded.value;
    let shells = radial_power_spectrum(f);
    let kmax = shells.last().map_or(1.0, |sh| sh.k.round());
    let (lo, hi) = match k_range {
        None => (1.0, kmax),
        Some((lo, hi)) if lo < hi && lo > 0.0 => (lo, hi),
        Some((lo, hi)) => {
            let why = "give LO,HI with 0 < LO < HI";
            let value = format!("{lo},{hi}");
            return Err(ldpm_formats::stage::ParamError::new("k_range", value, why).into());
        }
    };
    let slope = spectral_slope(&shells, lo, hi);
    let expected = match &f.generator {
        Generator::Random { a, convention, .. } => convention
            .parse::<Convention>()
            .ok()
            .map(|c| c.power_slope(*a)),
        _ => None,
    };
    Ok(Spectrum {
        shells,
        k_range: (lo, hi),
        slope,
        expected,
    })
}
