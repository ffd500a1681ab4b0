//! Command line of `tessellate`: parse (clap) → validate into library parameters → run →
//! write the artifact, the VTK file and the report.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, ValueEnum};
use ldpm_formats::cli::{CliError, Shared, input};
use ldpm_formats::container::write_atomic;
use ldpm_formats::field::Field;
use ldpm_formats::particles::Particles;
use ldpm_formats::{Provenance, load, save};
use serde_json::json;
use tessellate::{MaterialInput, MaterialSpec, Params, Report, Transform};

const VERSION: &str = env!("CARGO_PKG_VERSION");

/// LDPM tessellation of a particle set (stage 3 of ldpmkit).
///
/// Reads a `.particles` file (from `place`), builds the robust Delaunay tetrahedralization
/// of all nodes (exact predicates with symbolic perturbation) and the LDPM 12-facet
/// tessellation with cell masses and inertias, and writes a `.tess` file for `ldpm-run`.
/// Units: mm, t/mm³. The output does not depend on --threads.
#[derive(Parser, Debug)]
#[command(name = "tessellate", version)]
struct Cli {
    /// Input particles file (`.particles`, written by `place`).
    input: PathBuf,
    /// Output tessellation file (`.tess`).
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the mesh as VTK UnstructuredGrid (`.vtu`): tets, facet triangles and
    /// surface triangles, told apart by the cell array `kind`.
    #[arg(long)]
    vtk: Option<PathBuf>,
    /// Write the quality report as JSON to this file.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Density ρ in t/mm³ (2.4e-9 = 2400 kg/m³).
    #[arg(long, default_value = "2.4e-9")]
    density: f64,
    /// d_0 in mm for the fictitious surface-node diameter [default: the particles' d_0].
    #[arg(long)]
    d0: Option<f64>,
    /// Fictitious surface-node diameter as a multiple of d_0 (reference §5.1).
    #[arg(long, default_value_t = 1.1)]
    surface_factor: f64,
    /// Material field (`.field`) sampled at the facet centroids; repeat the option (with
    /// --property/--mean/--cov) for several properties.
    #[arg(long = "material-field", value_name = "FIELD")]
    material_field: Vec<PathBuf>,
    /// Name of the property each --material-field describes (e.g. tensile_strength).
    #[arg(long)]
    property: Vec<String>,
    /// Target mean of each property (in the property's own unit, e.g. MPa).
    #[arg(long, allow_negative_numbers = true)]
    mean: Vec<f64>,
    /// Target coefficient of variation of each property (dimensionless, ≥ 0).
    #[arg(long, allow_negative_numbers = true)]
    cov: Vec<f64>,
    /// Transform to admissible (positive) values; one for all properties or one each
    /// [default: lognormal].
    #[arg(long, value_enum)]
    transform: Vec<TransformArg>,
    /// Smallest admissible value as a fraction of the mean (truncated, rescale).
    #[arg(long, default_value_t = 0.05)]
    floor: f64,
    /// Verify the Delaunay property exactly on every interior face (adds ~30 % time).
    #[arg(long)]
    check: bool,
    /// Keep the tets whose four nodes lie on one face (on a cylinder: thin lenses between the
    /// mantle's triangulation and the convex hull, up to the height long). Removed by default.
    #[arg(long)]
    keep_face_tets: bool,
    #[command(flatten)]
    shared: Shared,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum TransformArg {
    /// X = M exp(σz − σ²/2), σ² = ln(1 + C²): exact mean and CoV, always positive.
    Lognormal,
    /// Normal N(M, (CM)²) truncated below at floor·M (quantile mapping).
    Truncated,
    /// X = M(1 + Cz), deviations shrunk if needed so that X ≥ floor·M.
    Rescale,
}

impl From<TransformArg> for Transform {
    fn from(t: TransformArg) -> Self {
        match t {
            TransformArg::Lognormal => Transform::Lognormal,
            TransformArg::Truncated => Transform::Truncated,
            TransformArg::Rescale => Transform::Rescale,
        }
    }
}

fn material_specs(cli: &Cli) -> Result<Vec<MaterialSpec>, CliError> {
    let n = cli.material_field.len();
    if n == 0 {
        if !(cli.property.is_empty() && cli.mean.is_empty() && cli.cov.is_empty()) {
            return Err(input(
                "--property/--mean/--cov need a --material-field FILE.field to sample",
            ));
        }
        return Ok(Vec::new());
    }
    for (what, len) in [
        ("--property", cli.property.len()),
        ("--mean", cli.mean.len()),
        ("--cov", cli.cov.len()),
    ] {
        if len != n {
            return Err(input(format!(
                "{n} --material-field given but {len} {what}; give one {what} per field"
            )));
        }
    }
    if !(cli.transform.len() <= 1 || cli.transform.len() == n) {
        return Err(input(format!(
            "{} --transform for {n} fields; give one for all or one per field",
            cli.transform.len()
        )));
    }
    Ok((0..n)
        .map(|k| MaterialSpec {
            property: cli.property[k].clone(),
            mean: cli.mean[k],
            cov: cli.cov[k],
            transform: cli
                .transform
                .get(k)
                .or(cli.transform.first())
                .copied()
                .map(Transform::from)
                .unwrap_or(Transform::Lognormal),
            floor: cli.floor,
        })
        .collect())
}

fn log(quiet: bool, msg: &str) {
    if !quiet {
        eprintln!("tessellate: {msg}");
    }
}

fn path_str(p: &Path) -> String {
    p.display().to_string()
}

fn summary_text(r: &Report, out: &Path) -> String {
    format!(
        "{}: {} nodes ({} surface), {} tets, {} facets, {} edges\n\
         volume: cells {:.6e} mm³, specimen {:.6e} (rel {:+.2e}), kept tets {:.6e} (rel {:+.2e}); \
         {} tets on one face removed ({:.3e} mm³, longest edge {:.1} mm)\n\
         mass {:.6e} t; facets per node {}..{} (mean {:.1}); shortest edge {:.4} mm; \
         smallest facet {:.3e} mm²\n\
         quality: inverted facets {}, negative sub-volumes {}; construction points pulled inside \
         {} tet, {} face; slivers {} ({} between surface nodes only, min quality {:.3})\n\
         time: delaunay {:.3} s, facets {:.3} s, total {:.3} s",
        out.display(),
        r.nodes,
        r.surface_nodes,
        r.tets,
        r.facets,
        r.edges,
        r.cell_volume,
        r.specimen_volume,
        r.cell_vs_specimen,
        r.mesh_volume,
        r.cell_vs_mesh,
        r.face_tets.removed,
        r.face_tets.volume,
        r.face_tets.longest_edge,
        r.total_mass,
        r.facets_per_node.min,
        r.facets_per_node.max,
        r.facets_per_node.mean,
        r.facet_quality.min_length,
        r.facet_quality.min_area,
        r.facet_quality.inverted,
        r.facet_quality.negative_sub_volumes,
        r.facet_quality.repaired_tet_points,
        r.facet_quality.repaired_face_points,
        r.slivers,
        r.surface_slivers,
        r.min_tet_quality,
        r.timings.delaunay,
        r.timings.facets,
        r.timings.total,
    )
}

/// Runs the command line.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    let t0 = Instant::now();
    cli.shared.start_threads()?;
    let specs = material_specs(&cli)?;
    let params = Params {
        density: cli.density,
        d0: cli.d0,
        surface_factor: cli.surface_factor,
        check: cli.check,
        keep_face_tets: cli.keep_face_tets,
    };

    let particles = load::<Particles>(&cli.input)?;
    let mut prov = Provenance::new("tessellate", VERSION, "", None).with_input(
        &path_str(&cli.input),
        "particles",
        particles.checksum,
    );
    let mut materials = Vec::new();
    for (spec, path) in specs.into_iter().zip(&cli.material_field) {
        let f = load::<Field>(path)?;
        prov = prov.with_input(&path_str(path), "field", f.checksum);
        materials.push(MaterialInput {
            spec,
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
    log(
        cli.shared.quiet,
        &format!(
            "{}: {} nodes ({} surface)",
            cli.input.display(),
            particles.value.len(),
            particles.value.surface_count()
        ),
    );

    let out =
        tessellate::tessellate(&particles.value, &params, &materials).map_err(|e| match e {
            tessellate::TessellateError::Input(m) => input(format!("{}: {m}", cli.input.display())),
            tessellate::TessellateError::Internal(m) => CliError::Run(m),
        })?;
    let report = out.report;

    let t = Instant::now();
    save(&cli.output, &prov, &out.tess)?;
    let t_save = t.elapsed().as_secs_f64();
    let mut t_vtk = 0.0;
    if let Some(v) = &cli.vtk {
        let t = Instant::now();
        tessellate::vtk::write_vtu(v, &out.tess, &out.points)?;
        t_vtk = t.elapsed().as_secs_f64();
    }
    let process_s = t0.elapsed().as_secs_f64();
    let doc = json!({
        "input": path_str(&cli.input),
        "output": path_str(&cli.output),
        "vtk": cli.vtk.as_deref().map(path_str),
        "report": report,
        "write_s": t_save,
        "vtk_s": t_vtk,
        "process_s": process_s,
    });
    if let Some(r) = &cli.report {
        let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError::Run(e.to_string()))?;
        write_atomic(r, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())?;
            w.write_all(b"\n")
        })?;
    }
    if cli.shared.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| CliError::Run(e.to_string()))?
        );
    } else {
        println!("{}", summary_text(&report, &cli.output));
    }
    log(
        cli.shared.quiet,
        &format!(
            "wrote {} in {:.3} s (write {:.3} s, vtk {:.3} s)",
            cli.output.display(),
            process_s,
            t_save,
            t_vtk
        ),
    );
    Ok(())
}
