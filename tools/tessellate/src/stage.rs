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

use ldpm_formats::report::tess::{GivenTets, LdpmPreExport, LdpmPreImport};

use crate::ldpm_pre;
use crate::{MaterialInput, MaterialSpec, Output, Params, TessReportFile, TessellateError};

const VERSION: &str = env!("CARGO_PKG_VERSION");

/// What [`Config::input`] is.
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// A `.particles` file, tessellated on its Delaunay tetrahedralization.
    Particles,
    /// A `.particles` file, tessellated on the tets of this file (rows `n0 n1 n2 n3`,
    /// 0-based; [`ldpm_pre::read_tets`]).
    ParticlesOnTets(PathBuf),
    /// An LDPM-preprocessor mesh (its directory or prefix; [`ldpm_pre`]), tessellated on its
    /// tets and compared with its facets.
    LdpmPre,
}

/// One tessellation: inputs, parameters and where the outputs go.
#[derive(Debug, Clone)]
pub struct Config {
    /// The input: a `.particles` file, or an LDPM-preprocessor mesh (see `kind`).
    pub input: PathBuf,
    /// What the input is.
    pub kind: Input,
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
    /// The LDPM-preprocessor mesh read and the comparison with its facets.
    pub ldpm_pre: Option<LdpmPreImport>,
    /// The given tet list.
    pub given_tets: Option<GivenTets>,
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
    /// An input (an LDPM-preprocessor mesh, a tet list) cannot be read; the message names
    /// the file.
    #[error("{0}")]
    Input(String),
    /// The report could not be encoded.
    #[error("report: {0}")]
    Report(String),
}

/// xxh3 of a text file's bytes (for the provenance of inputs that are not artifacts).
fn raw_checksum(p: &std::path::Path) -> Result<u64, StageError> {
    let bytes = std::fs::read(p).map_err(|e| StageError::Input(format!("{}: {e}", p.display())))?;
    Ok(ldpm_formats::container::checksum(&bytes))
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
    let failed = |source| StageError::Tessellate {
        input: cfg.input.clone(),
        source,
    };
    let mut params = cfg.params.clone();
    // the particles, the given tets (their report and tetrahedralization) and, for an
    // LDPM-preprocessor mesh, its report and what its facets are compared against
    let (particles, mut prov, given, mut import) = match &cfg.kind {
        Input::LdpmPre => {
            let files = ldpm_pre::Files::locate(&cfg.input).map_err(StageError::Input)?;
            let mesh = ldpm_pre::read(&files).map_err(StageError::Input)?;
            let mut prov = Provenance::new("tessellate", VERSION, "", None);
            for f in &mesh.read {
                prov = prov.with_input(&path_str(f), "ldpm-pre", raw_checksum(f)?);
            }
            let (from, d) = mesh
                .surface_diameter(params.d0, params.surface_factor)
                .map_err(StageError::Input)?;
            params.d0 = Some(if d > 0.0 {
                d / params.surface_factor
            } else {
                params.d0.unwrap_or(mesh.particles.grading.d0)
            });
            let report = LdpmPreImport {
                prefix: path_str(&files.prefix),
                files: mesh.read.iter().map(|p| path_str(p)).collect(),
                surface_diameter_mm: d,
                surface_diameter_from: from.into(),
                inferred_mm: mesh.surface_diameter.map(|(d, s)| [d, s]),
                check: None,
            };
            let given = GivenTets {
                file: path_str(&files.file("data-tets.dat")),
                tets: mesh.tets.len(),
                reoriented: mesh.reoriented,
            };
            let ldpm_pre::Mesh {
                particles,
                tets,
                dt,
                facets,
                ..
            } = mesh;
            (
                particles,
                prov,
                Some((given, dt)),
                Some((report, tets, facets)),
            )
        }
        kind => {
            let particles = load::<Particles>(&cfg.input)?;
            let mut prov = Provenance::new("tessellate", VERSION, "", None).with_input(
                &path_str(&cfg.input),
                "particles",
                particles.checksum,
            );
            let given = match kind {
                Input::ParticlesOnTets(p) => {
                    let x = &particles.value.positions;
                    let tets = ldpm_pre::read_tets(p, x.len()).map_err(StageError::Input)?;
                    let (dt, reoriented) =
                        ldpm_pre::given_tets(x, &tets, p).map_err(StageError::Input)?;
                    prov = prov.with_input(&path_str(p), "tets", raw_checksum(p)?);
                    let report = GivenTets {
                        file: path_str(p),
                        tets: tets.len(),
                        reoriented,
                    };
                    Some((report, dt))
                }
                _ => None,
            };
            (particles.value, prov, given, None)
        }
    };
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
        "params": params,
        "materials": materials.iter().map(|m| json!({
            "spec": m.spec, "field_checksum": m.checksum
        })).collect::<Vec<_>>(),
    })
    .to_string();
    observer.event(Event::Info(&format!(
        "{}: {} nodes ({} surface)",
        cfg.input.display(),
        particles.len(),
        particles.surface_count()
    )));
    let (output, given_tets) = match given {
        None => (
            crate::tessellate(&particles, &params, &materials).map_err(failed)?,
            None,
        ),
        Some((report, dt)) => (
            crate::tessellate_on(&particles, dt, &params, &materials).map_err(failed)?,
            Some(report),
        ),
    };
    if let Some((report, tets, Some(facets))) = import.as_mut() {
        let repaired: Vec<bool> = output.points.iter().map(|p| p.repaired != 0).collect();
        report.check = Some(ldpm_pre::compare(&output.tess, &repaired, tets, facets));
    }
    Ok(Outcome {
        output,
        provenance: prov,
        ldpm_pre: import.map(|(report, ..)| report),
        given_tets,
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
        ldpm_pre: out.ldpm_pre.clone(),
        given_tets: out.given_tets.clone(),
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

/// Writes the `.tess` at `tess` as LDPM-preprocessor files under `prefix`
/// ([`ldpm_pre::export`]); warns about what the files cannot hold (material fields).
pub fn export(
    tess: &std::path::Path,
    prefix: &std::path::Path,
    observer: &mut dyn Observer,
) -> Result<LdpmPreExport, StageError> {
    if prefix.file_name().is_none() || prefix.is_dir() {
        return Err(StageError::Output(format!(
            "{}: a prefix for the file names (dir/LDPMgeo000) is needed, not a directory",
            prefix.display()
        )));
    }
    let files = ldpm_pre::Files {
        prefix: prefix.to_path_buf(),
    };
    for suffix in ldpm_pre::EXPORTED {
        ldpm_formats::container::check_file_output(&files.file(suffix))
            .map_err(StageError::Output)?;
    }
    let t = ldpm_formats::load::<ldpm_formats::tessellation::Tessellation>(tess)?;
    let done = ldpm_pre::export(&t.value, prefix)?;
    if !done.not_written.is_empty() {
        observer.event(Event::Warning(&format!(
            "{}: the material fields {} are not written (the 19-column facet file has no place for them)",
            tess.display(),
            done.not_written.join(", ")
        )));
    }
    observer.event(Event::Info(&format!(
        "wrote {} files {}-*",
        done.files.len(),
        prefix.display()
    )));
    Ok(done)
}

/// The text summary of an import: what was read and the largest differences to the file's
/// facets.
pub fn import_summary(imp: &LdpmPreImport) -> String {
    let mut s = format!(
        "ldpm-pre {}: {} files; surface-node diameter {:.6} mm ({})",
        imp.prefix,
        imp.files.len(),
        imp.surface_diameter_mm,
        imp.surface_diameter_from
    );
    if let Some(c) = &imp.check {
        let d = |m: &ldpm_formats::report::tess::LdpmPreDiffs| {
            format!(
                "normal {:.2e}, centroid {:.2e} mm, area {:.2e}, sub-volume {:.2e} (relative)",
                m.normal, m.centroid_mm, m.area_rel, m.sub_volume_rel
            )
        };
        s += &format!(
            "\nagainst the file's {} facets, largest difference: {}; without the {} tets ldpmkit repaired: {}",
            c.facets,
            d(&c.all),
            c.repaired_tets,
            d(&c.regular)
        );
    }
    s
}
