//! Command line of `tessellate`: parse (clap) → validate into library parameters → run →
//! write the artifact, the VTK file and the report.

use std::path::PathBuf;

use clap::{Parser, ValueEnum};
use ldpm_formats::cli::{CliError, Shared, Terminal, flag_of, input};
use tessellate::stage::{self, Config, StageError};
use tessellate::{MaterialSpec, Params, TessellateError, Transform};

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

/// The library's errors with the flags the parameters came from.
fn map_err(e: StageError) -> CliError {
    match e {
        StageError::File(f) => f.into(),
        StageError::Tessellate {
            input: file,
            source,
        } => {
            let m = match source {
                TessellateError::Param(p) => p.with_flag(&flag_of(p.name)),
                TessellateError::NoD0(d0) => {
                    format!(
                        "d_0 = {d0} mm is not positive; give --d0 or fix the particles' grading"
                    )
                }
                TessellateError::Orphan { .. } => {
                    format!("{source}").replace("keep the face tets", "pass --keep-face-tets")
                }
                TessellateError::Internal(m) => return CliError::Run(m),
                other => other.to_string(),
            };
            input(format!("{}: {m}", file.display()))
        }
        StageError::Report(m) => CliError::Run(m),
        StageError::Output(m) => input(m),
        e @ StageError::FieldDim { .. } => input(e.to_string()),
    }
}

/// Runs the command line.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    cli.shared.start_threads()?;
    let cfg = Config {
        materials: material_specs(&cli)?
            .into_iter()
            .zip(cli.material_field.iter().cloned())
            .collect(),
        params: Params {
            density: cli.density,
            d0: cli.d0,
            surface_factor: cli.surface_factor,
            check: cli.check,
            keep_face_tets: cli.keep_face_tets,
        },
        input: cli.input,
        output: cli.output,
        vtk: cli.vtk,
        report: cli.report,
    };
    let mut term = Terminal::new("tessellate", &cli.shared);
    let out = stage::run(&cfg, &mut term).map_err(map_err)?;
    let doc = stage::write(&cfg, &out, &mut term).map_err(map_err)?;
    if cli.shared.json {
        let text =
            ldpm_formats::report::to_json_text(&doc).map_err(|e| CliError::Run(e.to_string()))?;
        println!("{text}");
    } else {
        println!("{}", out.output.report.summary(&cfg.output));
    }
    Ok(())
}
