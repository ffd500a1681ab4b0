//! The command line of `place` (binary only): clap arguments → configuration layers →
//! library calls → files and the summary on stdout.

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use ldpm_formats::cli::CliError;
use ldpm_formats::cli::Shared;
use ldpm_formats::field::Field;
use ldpm_formats::particles::{NodeKind, Particles};

use place::config::{self, ConfigLayer, Shape};
use place::mix::MixRoute;
use place::placement::{Sampler, Scheme};
use place::run::{self, FieldInput, Outcome};
use place::{PlaceError, output};

/// Particle placement for LDPM: mix design, Fuller grading, surface nodes, IRPP and PGGF.
///
/// Without a subcommand, generates a meso-structure: `place --config SPECIMEN.toml -o
/// OUT.particles`. Configuration comes from TOML files (`--config`, repeatable, merged in
/// order) and the options below, which override them. Units: mm, kg/m³ for the mix.
#[derive(Debug, Parser)]
#[command(
    name = "place",
    version,
    args_conflicts_with_subcommands = true,
    allow_negative_numbers = true
)]
pub struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
    #[command(flatten)]
    generate: GenerateArgs,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Build a .particles file from another generator's particle list (CSV: x, y, z, d[, kind]).
    Import(Box<ImportArgs>),
    /// Print a summary of a .particles file.
    Info {
        /// The .particles file.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Args)]
struct GenerateArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// Placement scheme: irpp (independent random) or pggf (governed by --field)
    /// [default: irpp].
    #[arg(long, value_enum)]
    scheme: Option<SchemeArg>,
    /// IRPP position sampler; both give the same distribution, voxel is faster near
    /// saturation [default: voxel].
    #[arg(long, value_enum)]
    sampler: Option<SamplerArg>,
    /// Consecutive failed positions after which a particle jams [default: 1000000].
    #[arg(long, value_name = "N")]
    max_attempts: Option<u64>,
    /// Keep a jammed (partial) placement and exit 0 with a warning, instead of exit 1.
    #[arg(long)]
    allow_partial: bool,
    /// Print the plan (mix, target volume, expected counts) and exit without placing.
    #[arg(long)]
    dry_run: bool,
}

#[derive(Debug, Args)]
struct ImportArgs {
    /// The particle list (CSV; columns x, y, z, d in mm, optional kind).
    #[arg(long, value_name = "FILE")]
    csv: PathBuf,
    /// Fail (exit 2) when the list breaks the gap rule, instead of reporting it.
    #[arg(long)]
    strict: bool,
    #[command(flatten)]
    common: CommonArgs,
}

#[derive(Debug, Args)]
struct CommonArgs {
    /// TOML configuration file; repeat to merge several (later ones win), e.g. a specimen
    /// and a mix file from pipelines/configs/.
    #[arg(short, long, value_name = "FILE.toml")]
    config: Vec<PathBuf>,
    /// Output .particles file (required unless --dry-run).
    #[arg(short, long, value_name = "FILE.particles")]
    output: Option<PathBuf>,
    /// Also write the nodes (diameter, kind, intensity) and surface triangles as VTK: .vtp
    /// PolyData for ParaView, or .vtu UnstructuredGrid (also readable by meshio).
    #[arg(long, value_name = "FILE.vtp")]
    vtk: Option<PathBuf>,
    /// Also write the report as JSON.
    #[arg(long, value_name = "FILE.json")]
    report: Option<PathBuf>,
    /// Also draw the reached sieve curve over the Fuller target (.png or .svg).
    #[arg(long, value_name = "FILE.png")]
    sieve_plot: Option<PathBuf>,
    /// Field (.field, 3D) governing PGGF; with irpp or import its values are only recorded
    /// at the nodes. Its unit box maps onto [0, d]^3, d the specimen's largest dimension.
    #[arg(long, value_name = "FILE.field")]
    field: Option<PathBuf>,
    #[command(flatten)]
    shared: Shared,
    /// Run seed [default: 1, or placement.seed].
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// Specimen shape (replaces the [specimen] of the configs) [cube: --edge; prism: --lx
    /// --ly --lz; cylinder: --diameter --height, axis z].
    #[arg(long, value_enum)]
    shape: Option<ShapeArg>,
    /// Cube edge, mm.
    #[arg(long, value_name = "MM")]
    edge: Option<f64>,
    /// Prism length along x, mm.
    #[arg(long, value_name = "MM")]
    lx: Option<f64>,
    /// Prism length along y, mm.
    #[arg(long, value_name = "MM")]
    ly: Option<f64>,
    /// Prism length along z, mm.
    #[arg(long, value_name = "MM")]
    lz: Option<f64>,
    /// Cylinder diameter, mm.
    #[arg(long, value_name = "MM")]
    diameter: Option<f64>,
    /// Cylinder height (axis z), mm.
    #[arg(long, value_name = "MM")]
    height: Option<f64>,
    /// Minimum simulated aggregate size d0, mm [default: 4; import: the smallest particle].
    #[arg(long, value_name = "MM")]
    d0: Option<f64>,
    /// Maximum aggregate size da, mm [default: 18; import: the largest particle].
    #[arg(long, value_name = "MM")]
    da: Option<f64>,
    /// Fuller exponent n [default: 0.5].
    #[arg(long, value_name = "N")]
    fuller_n: Option<f64>,
    /// Route from the mix to the aggregate fraction v_a [default: absolute-volume].
    #[arg(long, value_enum)]
    mix_route: Option<RouteArg>,
    /// Cement content c, kg/m³ [default: 240].
    #[arg(long, value_name = "KG_M3")]
    cement: Option<f64>,
    /// Water–cement ratio w/c [default: 0.83].
    #[arg(long, value_name = "RATIO")]
    wc: Option<f64>,
    /// Aggregate–cement ratio a/c by mass [default: 8.83].
    #[arg(long, value_name = "RATIO")]
    ac: Option<f64>,
    /// Aggregate density, kg/m³ [default: 2700].
    #[arg(long, value_name = "KG_M3")]
    aggregate_density: Option<f64>,
    /// Air volume fraction [default: 0.03].
    #[arg(long, value_name = "FRACTION")]
    air: Option<f64>,
    /// Aggregate volume fraction v_a given directly (implies --mix-route direct).
    #[arg(long, value_name = "FRACTION")]
    aggregate_fraction: Option<f64>,
    /// Gap factor δ_s: clear gap between particles ≥ δ_s (r1 + r2) [default: 0.1].
    #[arg(long, value_name = "DELTA")]
    gap_factor: Option<f64>,
    /// Surface node spacing, in units of d0 [default: 1.0].
    #[arg(long, value_name = "FACTOR")]
    surface_spacing: Option<f64>,
    /// Diameter a surface node counts with in the gap rule, in units of d0 [default: 1.1].
    #[arg(long, value_name = "FACTOR")]
    surface_node_diameter: Option<f64>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SchemeArg {
    Irpp,
    Pggf,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SamplerArg {
    Voxel,
    Uniform,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ShapeArg {
    Cube,
    Prism,
    Cylinder,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum RouteArg {
    AbsoluteVolume,
    Ac,
    Direct,
}

fn lib_err(e: PlaceError) -> CliError {
    match e {
        PlaceError::Input(m) => CliError::Input(m),
        PlaceError::Jammed(j) => CliError::Run(j.to_string()),
        PlaceError::Output(m) => CliError::Run(m),
    }
}

/// Stderr logger honouring `-q`.
struct Log {
    quiet: bool,
}

impl Log {
    fn line(&self, s: &str) {
        if !self.quiet {
            eprintln!("place: {s}");
        }
    }
}

impl CommonArgs {
    /// The command-line layer (applied after the config files).
    fn layer(&self) -> ConfigLayer {
        let mut l = ConfigLayer::default();
        let s = &mut l.specimen;
        s.shape = self.shape.map(|v| match v {
            ShapeArg::Cube => Shape::Cube,
            ShapeArg::Prism => Shape::Prism,
            ShapeArg::Cylinder => Shape::Cylinder,
        });
        (s.edge, s.lx, s.ly, s.lz, s.diameter, s.height) = (
            self.edge,
            self.lx,
            self.ly,
            self.lz,
            self.diameter,
            self.height,
        );
        let g = &mut l.grading;
        (g.d0, g.da, g.fuller_n) = (self.d0, self.da, self.fuller_n);
        let m = &mut l.mix;
        m.route = self.mix_route.map(|r| match r {
            RouteArg::AbsoluteVolume => MixRoute::AbsoluteVolume,
            RouteArg::Ac => MixRoute::Ac,
            RouteArg::Direct => MixRoute::Direct,
        });
        if self.aggregate_fraction.is_some() && m.route.is_none() {
            m.route = Some(MixRoute::Direct);
        }
        (m.cement, m.water_cement, m.aggregate_cement) = (self.cement, self.wc, self.ac);
        (m.aggregate_density, m.air, m.aggregate_fraction) =
            (self.aggregate_density, self.air, self.aggregate_fraction);
        let p = &mut l.placement;
        (
            p.gap_factor,
            p.surface_spacing,
            p.surface_node_diameter,
            p.seed,
        ) = (
            self.gap_factor,
            self.surface_spacing,
            self.surface_node_diameter,
            self.seed,
        );
        l
    }

    fn file_layers(&self) -> Result<Vec<ConfigLayer>, CliError> {
        self.config
            .iter()
            .map(|p| config::load_layer(p).map_err(lib_err))
            .collect()
    }

    fn load_field(&self) -> Result<Option<FieldInput>, CliError> {
        let Some(p) = &self.field else {
            return Ok(None);
        };
        let loaded = ldpm_formats::load::<Field>(p)?;
        Ok(Some(FieldInput {
            field: loaded.value,
            path: p.display().to_string(),
            checksum: loaded.checksum,
        }))
    }
}

fn write_outputs(
    c: &CommonArgs,
    o: &Outcome,
    grading: &place::grading::Fuller,
    log: &Log,
) -> Result<(), CliError> {
    let out = c.output.as_ref().expect("checked before the run");
    output::write_particles(out, o).map_err(lib_err)?;
    log.line(&format!("wrote {}", out.display()));
    if let Some(p) = &c.vtk {
        output::write_vtp(p, o).map_err(lib_err)?;
        log.line(&format!("wrote {}", p.display()));
    }
    if let Some(p) = &c.report {
        output::write_report(p, &o.report).map_err(lib_err)?;
        log.line(&format!("wrote {}", p.display()));
    }
    if let Some(p) = &c.sieve_plot {
        output::write_sieve_plot(p, &o.report, grading).map_err(lib_err)?;
        log.line(&format!("wrote {}", p.display()));
    }
    for w in &o.report.warnings {
        log.line(&format!("warning: {w}"));
    }
    if c.shared.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&o.report).map_err(|e| CliError::Run(e.to_string()))?
        );
    } else {
        print!("{}", o.report.summary());
    }
    Ok(())
}

fn check_outputs(c: &CommonArgs) -> Result<(), CliError> {
    let Some(out) = &c.output else {
        return Err(CliError::Input(
            "no output: give -o FILE.particles (or --dry-run to only print the plan)".into(),
        ));
    };
    if let Some(p) = &c.sieve_plot {
        let ext = p
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("png" | "svg")) {
            return Err(CliError::Input(format!(
                "--sieve-plot {}: give a .png or .svg file name",
                p.display()
            )));
        }
    }
    for p in [
        Some(out),
        c.vtk.as_ref(),
        c.report.as_ref(),
        c.sieve_plot.as_ref(),
    ]
    .into_iter()
    .flatten()
    {
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            return Err(CliError::Input(format!(
                "{}: the folder {} does not exist; create it first",
                p.display(),
                dir.display()
            )));
        }
    }
    Ok(())
}

fn generate(a: GenerateArgs) -> Result<(), CliError> {
    let c = &a.common;
    c.shared.start_threads()?;
    let log = Log {
        quiet: c.shared.quiet,
    };
    let mut layers = c.file_layers()?;
    let mut cli = c.layer();
    cli.placement.scheme = a.scheme.map(|s| match s {
        SchemeArg::Irpp => Scheme::Irpp,
        SchemeArg::Pggf => Scheme::Pggf,
    });
    cli.placement.sampler = a.sampler.map(|s| match s {
        SamplerArg::Voxel => Sampler::Voxel,
        SamplerArg::Uniform => Sampler::Uniform,
    });
    cli.placement.max_attempts = a.max_attempts;
    layers.push(cli);
    let cfg = config::resolve_layers(&layers).map_err(lib_err)?;
    if a.dry_run {
        let plan = run::plan(&cfg).map_err(lib_err)?;
        let text = if c.shared.json {
            serde_json::to_string_pretty(&plan).map_err(|e| CliError::Run(e.to_string()))?
        } else {
            format!(
                "plan: {} ({:.6e} mm³); v_a = {:.4} by {} (absolute volume {:.4}, a/c {:.4}); target {:.6e} mm³ ({:.4}); about {:.0} particles and {:.0} surface nodes at spacing {} mm",
                plan.specimen,
                plan.specimen_volume,
                plan.mix.aggregate_fraction,
                plan.mix.route,
                plan.mix.absolute_volume_fraction,
                plan.mix.ac_fraction,
                plan.target_volume,
                plan.target_fraction,
                plan.expected_particles,
                plan.expected_surface_nodes,
                plan.surface_spacing
            )
        };
        println!("{text}");
        return Ok(());
    }
    check_outputs(c)?;
    let field = c.load_field()?;
    let bar = if c.shared.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(0);
        if let Ok(style) =
            ProgressStyle::with_template("place {bar:40} {pos}/{len} particles {elapsed}")
        {
            b.set_style(style);
        }
        b
    };
    let outcome = run::generate(&cfg, field.as_ref(), a.allow_partial, &mut |k, n| {
        bar.set_length(n as u64);
        bar.set_position(k as u64);
    });
    bar.finish_and_clear();
    let outcome = outcome.map_err(lib_err)?;
    write_outputs(c, &outcome, &cfg.grading, &log)
}

fn import(a: ImportArgs) -> Result<(), CliError> {
    let c = &a.common;
    c.shared.start_threads()?;
    let log = Log {
        quiet: c.shared.quiet,
    };
    check_outputs(c)?;
    let csv_name = a.csv.display().to_string();
    let text = std::fs::read_to_string(&a.csv).map_err(|e| {
        CliError::Input(format!(
            "{csv_name}: cannot read the particle list: {e}; check --csv"
        ))
    })?;
    let data = place::import::parse_csv(&text, &csv_name).map_err(lib_err)?;
    let mut layers = c.file_layers()?;
    let set = layers
        .iter()
        .chain(std::iter::once(&c.layer()))
        .fold(ConfigLayer::default(), |acc, l| acc.merged(l));
    // the grading defaults to the range of the list
    if set.grading.d0.is_none() || set.grading.da.is_none() {
        let (lo, hi) = data.diameter_range().expect("parse_csv demands a particle");
        let mut g = ConfigLayer::default();
        if set.grading.da.is_none() {
            g.grading.da = Some(hi);
        }
        if set.grading.d0.is_none() {
            g.grading.d0 = Some(if lo < hi { lo } else { hi * (1.0 - 1e-6) });
        }
        layers.push(g);
    }
    layers.push(c.layer());
    let cfg = config::resolve_layers(&layers).map_err(lib_err)?;
    let field = c.load_field()?;
    let outcome =
        run::import_particles(&cfg, &data, &csv_name, field.as_ref(), a.strict).map_err(lib_err)?;
    write_outputs(c, &outcome, &cfg.grading, &log)
}

#[derive(Debug, serde::Serialize)]
struct Info {
    file: String,
    producer: String,
    producer_version: String,
    seed: Option<u64>,
    inputs: Vec<String>,
    specimen: ldpm_formats::particles::Specimen,
    scheme: String,
    grading: ldpm_formats::particles::Grading,
    gap_factor: f64,
    aggregate_fraction: f64,
    target_volume: f64,
    placed_volume: f64,
    vertex: usize,
    edge: usize,
    face: usize,
    interior: usize,
    faces: Vec<(String, usize, usize)>,
    largest_diameter: f64,
    smallest_diameter: f64,
}

fn info(file: &Path, json: bool) -> Result<(), CliError> {
    let l = ldpm_formats::load::<Particles>(file)?;
    let p = &l.value;
    let count = |k: NodeKind| p.kinds.iter().filter(|&&x| x == k).count();
    let s = p.surface_count();
    let i = Info {
        file: file.display().to_string(),
        producer: l.provenance.producer.clone(),
        producer_version: l.provenance.producer_version.clone(),
        seed: l.provenance.seed,
        inputs: l
            .provenance
            .inputs
            .iter()
            .map(|r| format!("{} ({}, {:016x})", r.path, r.kind, r.checksum))
            .collect(),
        specimen: p.specimen.clone(),
        scheme: p.scheme.clone(),
        grading: p.grading.clone(),
        gap_factor: p.gap_factor,
        aggregate_fraction: p.aggregate_fraction,
        target_volume: p.target_volume,
        placed_volume: p.placed_volume,
        vertex: count(NodeKind::Vertex),
        edge: count(NodeKind::Edge),
        face: count(NodeKind::Face),
        interior: count(NodeKind::Interior),
        faces: p
            .faces
            .iter()
            .map(|f| (f.label.clone(), f.nodes.len(), f.triangles.len()))
            .collect(),
        largest_diameter: p.diameters.get(s).copied().unwrap_or(0.0),
        smallest_diameter: p.diameters.last().copied().unwrap_or(0.0),
    };
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&i).map_err(|e| CliError::Run(e.to_string()))?
        );
    } else {
        let spec = place::geometry::from_specimen(&i.specimen)
            .map(|g| g.describe())
            .unwrap_or_else(|_| format!("{:?}", i.specimen));
        let seed = i.seed.map_or("none".to_string(), |s| s.to_string());
        println!(
            "{}: {spec}, scheme {}, by {} {} (seed {seed})",
            i.file, i.scheme, i.producer, i.producer_version
        );
        println!(
            "  nodes: {} vertex, {} edge, {} face, {} particles (d {} … {} mm)",
            i.vertex, i.edge, i.face, i.interior, i.largest_diameter, i.smallest_diameter
        );
        println!(
            "  grading: Fuller n = {}, d0 = {} mm, da = {} mm; v_a = {:.4}; placed {:.6e} of {:.6e} mm³; gap factor {}",
            i.grading.fuller_n,
            i.grading.d0,
            i.grading.da,
            i.aggregate_fraction,
            i.placed_volume,
            i.target_volume,
            i.gap_factor
        );
        for (label, n, t) in &i.faces {
            println!("  face {label}: {n} nodes, {t} triangles");
        }
        for r in &i.inputs {
            println!("  input: {r}");
        }
    }
    Ok(())
}

/// Parses the command line and runs the tool.
pub fn run() -> Result<(), CliError> {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // one line: clap's first line without its "error: " prefix
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("bad arguments");
            let first = first.strip_prefix("error: ").unwrap_or(first);
            return Err(CliError::Input(format!("{first}; see place --help")));
        }
    };
    match cli.cmd {
        Some(Cmd::Import(a)) => import(*a),
        Some(Cmd::Info { file, json }) => info(&file, json),
        None => generate(cli.generate),
    }
}
