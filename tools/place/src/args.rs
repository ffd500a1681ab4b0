//! The flags of `place` (clap declarations, and the config layer they make; `cli.rs` runs
//! them).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use ldpm_formats::cli::Shared;
use place::config::{ConfigLayer, Shape};
use place::mix::MixRoute;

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
    pub(crate) cmd: Option<Cmd>,
    #[command(flatten)]
    pub(crate) generate: GenerateArgs,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Cmd {
    /// Build a .particles file from another generator's particle list (CSV: x, y, z, d[, kind]).
    Import(Box<ImportArgs>),
    /// Derive a zoned (multi-resolution) set from a fully fine one: the config's [[zone]]
    /// tables, the fine set's own particles (those below the local d0 dropped, the surface
    /// thinned), so the fine zone of the result is the fine set's and the two models pair.
    Coarsen(Box<CoarsenArgs>),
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
pub(crate) struct GenerateArgs {
    #[command(flatten)]
    pub(crate) common: CommonArgs,
    /// Placement scheme: irpp (independent random) or pggf (governed by --field)
    /// [default: irpp].
    #[arg(long, value_enum)]
    pub(crate) scheme: Option<SchemeArg>,
    /// IRPP position sampler; both give the same distribution, voxel is faster near
    /// saturation [default: voxel].
    #[arg(long, value_enum)]
    pub(crate) sampler: Option<SamplerArg>,
    /// Consecutive failed positions after which a particle jams [default: 1000000].
    #[arg(long, value_name = "N")]
    pub(crate) max_attempts: Option<u64>,
    /// Keep a jammed (partial) placement and exit 0 with a warning, instead of exit 1.
    #[arg(long)]
    pub(crate) allow_partial: bool,
    /// Print the plan (mix, target volume, expected counts) and exit without placing.
    #[arg(long)]
    pub(crate) dry_run: bool,
}

#[derive(Debug, Args)]
pub(crate) struct ImportArgs {
    /// The particle list (CSV; columns x, y, z, d in mm, optional kind).
    #[arg(long, value_name = "FILE")]
    pub(crate) csv: PathBuf,
    /// Fail (exit 2) when the list breaks the gap rule, instead of reporting it.
    #[arg(long)]
    pub(crate) strict: bool,
    #[command(flatten)]
    pub(crate) common: CommonArgs,
}

#[derive(Debug, Args)]
pub(crate) struct CoarsenArgs {
    /// The fully fine .particles (placed at the zones' finest d0, same specimen, grading and
    /// gap factor as the config).
    pub(crate) fine: PathBuf,
    #[command(flatten)]
    pub(crate) common: CommonArgs,
}

#[derive(Debug, Args)]
pub(crate) struct CommonArgs {
    /// TOML configuration file; repeat to merge several (later ones win), e.g. a specimen
    /// and a mix file from pipelines/configs/.
    #[arg(short, long, value_name = "FILE.toml")]
    pub(crate) config: Vec<PathBuf>,
    /// Output .particles file (required unless --dry-run).
    #[arg(short, long, value_name = "FILE.particles")]
    pub(crate) output: Option<PathBuf>,
    /// Also write the nodes (diameter, kind, intensity) and surface triangles as VTK: .vtp
    /// PolyData for ParaView, or .vtu UnstructuredGrid (also readable by meshio).
    #[arg(long, value_name = "FILE.vtp")]
    pub(crate) vtk: Option<PathBuf>,
    /// Also write the report as JSON.
    #[arg(long, value_name = "FILE.json")]
    pub(crate) report: Option<PathBuf>,
    /// Also draw the reached sieve curve over the Fuller target (.png or .svg).
    #[arg(long, value_name = "FILE.png")]
    pub(crate) sieve_plot: Option<PathBuf>,
    /// Field (.field, 3D) governing PGGF; with irpp or import its values are only recorded
    /// at the nodes. Its unit box maps onto [0, d]^3, d the specimen's largest dimension.
    #[arg(long, value_name = "FILE.field")]
    pub(crate) field: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) shared: Shared,
    #[command(flatten)]
    pub(crate) seed: ldpm_formats::cli::Seed,
    /// Specimen shape (replaces the [specimen] of the configs) [cube: --edge; prism: --lx
    /// --ly --lz; cylinder: --diameter --height, axis z].
    #[arg(long, value_enum)]
    pub(crate) shape: Option<ShapeArg>,
    /// Cube edge, mm.
    #[arg(long, value_name = "MM")]
    pub(crate) edge: Option<f64>,
    /// Prism length along x, mm.
    #[arg(long, value_name = "MM")]
    pub(crate) lx: Option<f64>,
    /// Prism length along y, mm.
    #[arg(long, value_name = "MM")]
    pub(crate) ly: Option<f64>,
    /// Prism length along z, mm.
    #[arg(long, value_name = "MM")]
    pub(crate) lz: Option<f64>,
    /// Cylinder diameter, mm.
    #[arg(long, value_name = "MM")]
    pub(crate) diameter: Option<f64>,
    /// Cylinder height (axis z), mm.
    #[arg(long, value_name = "MM")]
    pub(crate) height: Option<f64>,
    /// Minimum simulated aggregate size d0, mm [default: 4; import: the smallest particle].
    #[arg(long, value_name = "MM")]
    d0: Option<f64>,
    /// Maximum aggregate size da, mm [default: 18; import: the largest particle].
    #[arg(long, value_name = "MM")]
    pub(crate) da: Option<f64>,
    /// Fuller exponent n [default: 0.5].
    #[arg(long, value_name = "N")]
    pub(crate) fuller_n: Option<f64>,
    /// Route from the mix to the aggregate fraction v_a [default: absolute-volume].
    #[arg(long, value_enum)]
    pub(crate) mix_route: Option<RouteArg>,
    /// Cement content c, kg/m³ [default: 240].
    #[arg(long, value_name = "KG_M3")]
    pub(crate) cement: Option<f64>,
    /// Water–cement ratio w/c [default: 0.83].
    #[arg(long, value_name = "RATIO")]
    pub(crate) wc: Option<f64>,
    /// Aggregate–cement ratio a/c by mass [default: 8.83].
    #[arg(long, value_name = "RATIO")]
    pub(crate) ac: Option<f64>,
    /// Aggregate density, kg/m³ [default: 2700].
    #[arg(long, value_name = "KG_M3")]
    pub(crate) aggregate_density: Option<f64>,
    /// Air volume fraction [default: 0.03].
    #[arg(long, value_name = "FRACTION")]
    pub(crate) air: Option<f64>,
    /// Aggregate volume fraction v_a given directly (implies --mix-route direct).
    #[arg(long, value_name = "FRACTION")]
    pub(crate) aggregate_fraction: Option<f64>,
    /// Gap factor δ_s: clear gap between particles ≥ δ_s (r1 + r2) [default: 0.1].
    #[arg(long, value_name = "DELTA")]
    pub(crate) gap_factor: Option<f64>,
    /// Surface node spacing, in units of d0 [default: 1.0].
    #[arg(long, value_name = "FACTOR")]
    pub(crate) surface_spacing: Option<f64>,
    /// Diameter a surface node counts with in the gap rule, in units of d0 [default: 1.1].
    #[arg(long, value_name = "FACTOR")]
    pub(crate) surface_node_diameter: Option<f64>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum SchemeArg {
    Irpp,
    Pggf,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum SamplerArg {
    Voxel,
    Uniform,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum ShapeArg {
    Cube,
    Prism,
    Cylinder,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum RouteArg {
    AbsoluteVolume,
    Ac,
    Direct,
}

impl CommonArgs {
    /// The command-line layer (applied after the config files).
    pub(crate) fn layer(&self) -> ConfigLayer {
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
            self.seed.seed,
        );
        l
    }
}

/// The flag that sets config key `key` (`grading.d0` → `--d0`): by the house rule from
/// the key's name, except where the flag is named otherwise.
pub(crate) fn flag_of_key(key: &str) -> String {
    let name = key.rsplit('.').next().unwrap_or(key);
    match name {
        "water_cement" => "--wc".into(),
        "aggregate_cement" => "--ac".into(),
        "route" => "--mix-route".into(),
        n => ldpm_formats::cli::flag_of(n),
    }
}
