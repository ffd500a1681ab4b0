//! Command line of `tessellate`: parse (clap) → validate into library parameters → run →
//! write the artifact, the VTK file and the report.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use ldpm_formats::cli::{CliError, Shared, Terminal, flag_of, input};
use tessellate::stage::{self, Config, Input, StageError};
use tessellate::{MaterialSpec, Params, TessellateError, Transform};

/// LDPM tessellation of a particle set (stage 3 of ldpmkit).
///
/// Reads a `.particles` file (from `place`), builds the robust Delaunay tetrahedralization
/// of all nodes (exact predicates with symbolic perturbation), or takes a given tet list
/// (--tets), and the LDPM 12-facet tessellation with cell masses and inertias, and writes a
/// `.tess` file for `ldpm-run`. `tessellate import` reads a mesh of the LDPM preprocessor
/// (Chrono Workbench, as Chrono::LDPM and jax-ldpm use), `tessellate export` writes one.
/// Units: mm, t/mm³. The output does not depend on --threads.
#[derive(Parser, Debug)]
#[command(
    name = "tessellate",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Input particles file (`.particles`, written by `place`).
    #[arg(required = true)]
    input: Option<PathBuf>,
    /// Tessellate on the tets of this file instead of the Delaunay tetrahedralization: rows
    /// `n0 n1 n2 n3` of 0-based node indices of the particles file (`//` and `#` lines are
    /// comments; an LDPM-preprocessor `*-data-tets.dat` is such a file). Negatively
    /// oriented tets are reoriented; a degenerate tet, a face of three tets or a node in no
    /// tet is refused.
    #[arg(long, value_name = "FILE")]
    tets: Option<PathBuf>,
    #[command(flatten)]
    build: BuildArgs,
    #[command(flatten)]
    shared: Shared,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Builds a `.tess` from an LDPM-preprocessor mesh (`<geo>-data-nodes.dat`, `-tets.dat`,
    /// `-particles.dat`; `-facets.dat` and `-facetsVertices.dat` if present), on its tets with
    /// ldpmkit's facet construction, and reports the largest difference to the file's own
    /// facets (normal, centroid, projected area, sub-volume) in the report.
    Import {
        /// The mesh: its directory (holding one `<geo>-data-nodes.dat`) or its prefix
        /// (`dir/LDPMgeo000`).
        #[arg(long = "ldpm-pre", value_name = "DIR_OR_PREFIX")]
        ldpm_pre: PathBuf,
        #[command(flatten)]
        build: Box<BuildArgs>,
        #[command(flatten)]
        shared: Shared,
    },
    /// Writes a `.tess` as LDPM-preprocessor files `PREFIX-data-{nodes,tets,particles,facets,
    /// facetsVertices}.dat` and `PREFIX-para-mesh.000.vtk`, which Chrono::LDPM and jax-ldpm
    /// read (facets and facet vertices without a header, as jax-ldpm needs).
    Export {
        /// The tessellation (`.tess`).
        input: PathBuf,
        /// The prefix of the files (`dir/LDPMgeo000`); the directory must exist.
        #[arg(long = "ldpm-pre", value_name = "PREFIX")]
        ldpm_pre: PathBuf,
        #[command(flatten)]
        shared: Shared,
    },
}

/// The options of a tessellation (the default command and `import`).
#[derive(Args, Debug)]
struct BuildArgs {
    /// Output tessellation file (`.tess`).
    #[arg(short, long, required = true)]
    output: Option<PathBuf>,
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
    /// d_0 in mm for the fictitious surface-node diameter [default: the particles' d_0;
    /// import: inferred from the facet vertices].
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
    /// Verify the Delaunay property exactly on every interior face (adds ~30 % time; not
    /// with a given tet list).
    #[arg(long)]
    check: bool,
    /// Keep the tets whose four nodes lie on one face (on a cylinder: thin lenses between the
    /// mantle's triangulation and the convex hull, up to the height long). Removed by default
    /// (a given tet list is always kept whole).
    #[arg(long)]
    keep_face_tets: bool,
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

fn material_specs(cli: &BuildArgs) -> Result<Vec<MaterialSpec>, CliError> {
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
        StageError::Output(m) | StageError::Input(m) => input(m),
        e @ StageError::FieldDim { .. } => input(e.to_string()),
    }
}

/// Runs the command line.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    match cli.command {
        None => {
            let input = cli.input.expect("clap requires the input");
            let kind = match cli.tets {
                Some(t) => Input::ParticlesOnTets(t),
                None => Input::Particles,
            };
            build(input, kind, cli.build, &cli.shared)
        }
        Some(Command::Import {
            ldpm_pre,
            build: b,
            shared,
        }) => build(ldpm_pre, Input::LdpmPre, *b, &shared),
        Some(Command::Export {
            input: tess,
            ldpm_pre,
            shared,
        }) => export(&tess, &ldpm_pre, &shared),
    }
}

fn build(input: PathBuf, kind: Input, b: BuildArgs, shared: &Shared) -> Result<(), CliError> {
    shared.start_threads()?;
    let cfg = Config {
        materials: material_specs(&b)?
            .into_iter()
            .zip(b.material_field.iter().cloned())
            .collect(),
        params: Params {
            density: b.density,
            d0: b.d0,
            surface_factor: b.surface_factor,
            check: b.check,
            keep_face_tets: b.keep_face_tets,
        },
        input,
        kind,
        output: b.output.expect("clap requires --output"),
        vtk: b.vtk,
        report: b.report,
    };
    let mut term = Terminal::new("tessellate", shared);
    let out = stage::run(&cfg, &mut term).map_err(map_err)?;
    let doc = stage::write(&cfg, &out, &mut term).map_err(map_err)?;
    if shared.json {
        let text =
            ldpm_formats::report::to_json_text(&doc).map_err(|e| CliError::Run(e.to_string()))?;
        println!("{text}");
    } else {
        println!("{}", out.output.report.summary(&cfg.output));
        if let Some(imp) = &out.ldpm_pre {
            println!("{}", stage::import_summary(imp));
        }
    }
    Ok(())
}

fn export(
    tess: &std::path::Path,
    prefix: &std::path::Path,
    shared: &Shared,
) -> Result<(), CliError> {
    shared.start_threads()?;
    let mut term = Terminal::new("tessellate", shared);
    let done = stage::export(tess, prefix, &mut term).map_err(|e| match e {
        StageError::Output(m) => input(format!("--ldpm-pre {m}")),
        e => map_err(e),
    })?;
    if shared.json {
        let text =
            ldpm_formats::report::to_json_text(&done).map_err(|e| CliError::Run(e.to_string()))?;
        println!("{text}");
    } else {
        println!(
            "{}: {} nodes ({} surface, d = 0), {} tets, {} facets -> {} files {}-*",
            tess.display(),
            done.nodes,
            done.surface_nodes,
            done.tets,
            done.facets,
            done.files.len(),
            prefix.display()
        );
    }
    Ok(())
}
