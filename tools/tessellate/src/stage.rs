//! The stage: a [`Config`] in, [`run`] (read the particles and the material fields,
//! tessellate), an [`Outcome`] out, [`write`] (the `.tess`, the VTK file, the report).

use std::path::PathBuf;
use std::time::Instant;

use ldpm_formats::container::write_atomic;
use ldpm_formats::field::Field;
use ldpm_formats::particles::Particles;
use ldpm_formats::stage::{Event, Observer};
use ldpm_formats::{Provenance, load, save};
use serde_json::json;

use crate::{MaterialInput, MaterialSpec, Output, Params, TessReportFile, TessellateError};

const VERSION: &str = env!("CARGO_PKG_VERSION");

/// One tessellation: inputs, parameters and where the outputs go.
#[derive(Debug, Clone)]
pub struct Config {
    /// The `.particles` to tessellate.
    pub input: PathBuf,
    /// The `.tess` to write.
    pub output: PathBuf,
    /// The `.vtu` of tets, facets and surface triangles, if wanted.
    pub vtk: Option<PathBuf>,
    /// The JSON report, if wanted.
    pub report: Option<PathBuf>,
    /// The construction's parameters.
    pub params: Params,
    /// Material properties and the `.field` each is sampled from.
    pub materials: Vec<(MaterialSpec, PathBuf)>,
}

/// A tessellation made, not yet written.
#[derive(Debug)]
pub struct Outcome {
    /// The tessellation, its construction points and its quality report.
    pub output: Output,
    /// The provenance the `.tess` carries.
    pub provenance: Provenance,
    started: Instant,
}

/// Why the stage did not complete.
#[derive(Debug, thiserror::Error)]
pub enum StageError {
    /// An input file is missing or invalid (the message names it).
    #[error(transparent)]
    File(#[from] ldpm_formats::Error),
    /// The construction refused its input or failed; `input` is the particles file.
    #[error("{}: {source}", input.display())]
    Tessellate {
        /// The particles file.
        input: PathBuf,
        /// What went wrong.
        source: TessellateError,
    },
    /// An output cannot be written where asked (checked before any work).
    #[error("{0}")]
    Output(String),
    /// A material field is not a 3D field.
    #[error(
        "{}: the field is {dim}D; material fields are sampled at facet centroids in 3D (make one with rfgen --dim 3)",
        path.display()
    )]
    FieldDim {
        /// The field's file.
        path: PathBuf,
        /// Its dimension.
        dim: usize,
    },
    /// The report could not be encoded.
    #[error("report: {0}")]
    Report(String),
}

/// Reads the inputs and tessellates.
pub fn run(cfg: &Config, observer: &mut dyn Observer) -> Result<Outcome, StageError> {
    let started = Instant::now();
    use ldpm_formats::container::check_output_kind;
    check_output_kind(&cfg.output, "a tessellation", &["tess"]).map_err(StageError::Output)?;
    if let Some(v) = &cfg.vtk {
        check_output_kind(v, "the VTK of a tessellation", &["vtu"]).map_err(StageError::Output)?;
    }
    if let Some(r) = &cfg.report {
        check_output_kind(r, "the report", &["json"]).map_err(StageError::Output)?;
    }
    for p in [Some(&cfg.output), cfg.vtk.as_ref(), cfg.report.as_ref()]
        .into_iter()
        .flatten()
    {
        ldpm_formats::container::check_file_output(p).map_err(StageError::Output)?;
    }
    let path_str = |p: &std::path::Path| p.display().to_string();
    let particles = load::<Particles>(&cfg.input)?;
    let mut prov = Provenance::new("tessellate", VERSION, "", None).with_input(
        &path_str(&cfg.input),
        "particles",
        particles.checksum,
    );
    let mut materials = Vec::new();
    for (spec, path) in &cfg.materials {
        let f = load::<Field>(path)?;
        if f.value.dim != 3 {
            return Err(StageError::FieldDim {
                path: path.clone(),
                dim: f.value.dim as usize,
            });
        }
        prov = prov.with_input(&path_str(path), "field", f.checksum);
        materials.push(MaterialInput {
            spec: spec.clone(),
            field: f.value,
            checksum: f.checksum,
        });
    }
    prov.params_json = json!({
        "params": cfg.params,
        "materials": materials.iter().map(|m| json!({
            "spec": m.spec, "field_checksum": m.checksum
        })).collect::<Vec<_>>(),
    })
    .to_string();
    observer.event(Event::Info(&format!(
        "{}: {} nodes ({} surface)",
        cfg.input.display(),
        particles.value.len(),
        particles.value.surface_count()
    )));
    let output =
        crate::tessellate(&particles.value, &cfg.params, &materials).map_err(|source| {
            StageError::Tessellate {
                input: cfg.input.clone(),
                source,
            }
        })?;
    Ok(Outcome {
        output,
        provenance: prov,
        started,
    })
}

/// Writes the `.tess`, the VTK file and the report; returns the report file (the quality
/// report with the paths and the write times), as `--json` prints it.
pub fn write(
    cfg: &Config,
    out: &Outcome,
    observer: &mut dyn Observer,
) -> Result<TessReportFile, StageError> {
    let path_str = |p: &std::path::Path| p.display().to_string();
    let t = Instant::now();
    save(&cfg.output, &out.provenance, &out.output.tess)?;
    let t_save = t.elapsed().as_secs_f64();
    let mut t_vtk = 0.0;
    if let Some(v) = &cfg.vtk {
        let t = Instant::now();
        crate::vtk::write_vtu(v, &out.output.tess, &out.output.points)?;
        t_vtk = t.elapsed().as_secs_f64();
    }
    let process_s = out.started.elapsed().as_secs_f64();
    let doc = TessReportFile {
        input: path_str(&cfg.input),
        output: path_str(&cfg.output),
        vtk: cfg.vtk.as_deref().map(path_str),
        report: out.output.report.clone(),
        write_s: t_save,
        vtk_s: t_vtk,
        process_s,
    };
    if let Some(r) = &cfg.report {
        let text = ldpm_formats::report::to_json_text(&doc)
            .map_err(|e| StageError::Report(e.to_string()))?;
        write_atomic(r, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())?;
            w.write_all(b"\n")
        })?;
    }
    observer.event(Event::Info(&format!(
        "wrote {} in {:.3} s (write {:.3} s, vtk {:.3} s)",
        cfg.output.display(),
        process_s,
        t_save,
        t_vtk
    )));
    Ok(doc)
}
