//! The flags of `mmed` (clap declarations only; `cli.rs` translates them).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use ldpm_formats::cli::Shared;
use mmed::fit::FitMethod;
use mmed::input::{Axis, SliceSpec};
use mmed::label::Connectivity;
use mmed::measure::{Boundary, Detector};
use mmed::threshold::Phase;

/// Correlation length of a random field by MMED: the mean distance between the centres of
/// circles fitted to the blobs of the Otsu-binarised field and their nearest neighbours.
///
/// `mmed FILE` is short for `mmed measure FILE`.
#[derive(Debug, Parser)]
#[command(name = "mmed", version, args_conflicts_with_subcommands = true)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) cmd: Option<Cmd>,
    #[command(flatten)]
    pub(crate) measure: MeasureArgs,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Cmd {
    /// Measure a field (2D, or slices of a 3D field) or a grayscale PNG.
    Measure(MeasureArgs),
    /// Generate rfgen fields for a list of exponents a and tabulate RAL against a.
    Sweep(SweepArgs),
}

/// Options shared by `measure` and `sweep`.
#[derive(Debug, Args, Clone)]
pub(crate) struct MethodArgs {
    /// Foreground: values above (high) or at/below (low) the Otsu threshold.
    #[arg(long, default_value = "high", value_parser = parse::<Phase>)]
    pub(crate) phase: Phase,
    /// Pixel connectivity of the blobs: 4 (edge neighbours; keeps blobs that touch at a
    /// corner apart) or 8 (edge and corner neighbours).
    #[arg(long, default_value = "4", value_parser = parse::<Connectivity>)]
    pub(crate) connectivity: Connectivity,
    /// Image boundary: remove (the seed's method: drop blobs touching it) or periodic
    /// (periodic fields such as rfgen's: the image is a torus, minimum-image distances).
    #[arg(long, default_value = "remove", value_parser = parse::<Boundary>)]
    pub(crate) boundary: Boundary,
    /// Remove blobs smaller than this [pixels]; auto = the area of a square of 1/128 of the
    /// side (16 px at 512²), which removes digitisation specks and scales with resolution.
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "PX|auto")]
    pub(crate) min_area: Auto,
    /// Circle detector: components (one circle per remaining component, --fit) or surf
    /// (the seed's: SURF's Fast-Hessian blobs on the remaining foreground, radius 2.5σ − ½).
    #[arg(long, default_value = "components", value_parser = parse::<Detector>)]
    pub(crate) detector: Detector,
    /// Circle fit of the components detector: area (centroid + equivalent-area radius), lsq
    /// (= taubin, algebraic least squares on the outer boundary) or kasa.
    #[arg(long, default_value = "area", value_parser = parse::<FitMethod>)]
    pub(crate) fit: FitMethod,
    /// SURF octaves; auto = until the largest blob radius reaches a quarter of the image side.
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "N|auto")]
    pub(crate) surf_octaves: Auto,
    /// SURF layers per octave (3..=16; the inner ones are searched).
    #[arg(long, default_value_t = 4)]
    pub(crate) surf_scales: usize,
    /// SURF first filter side [px]: 9, 15, 21, … (3 × an odd lobe); auto = 3(1 + 2 round(n/512)),
    /// n the longer image side (9 up to 767 px, 15 at 1024), the same fraction of the image at
    /// every resolution.
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "PX|auto")]
    pub(crate) surf_initial: Auto,
    /// SURF sampling step of the first octave [px]; auto = max(1, round(n/512)).
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "PX|auto")]
    pub(crate) surf_sample: Auto,
    /// SURF response threshold on the area-normalised det of the 0/1 image [-] (resolution
    /// independent; a disk gives 1/12, a digitised rim's staircase at most 0.0094).
    #[arg(long, default_value_t = mmed::surf::DEFAULT_THRESHOLD)]
    pub(crate) surf_threshold: f64,
    /// SURF magnification of small images before detection [-]; auto = round(512/n) clamped
    /// to 1..=2, so the smallest detectable blob is the same fraction of the image from 256 px up.
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "N|auto")]
    pub(crate) surf_upsample: Auto,
    /// Bins of the Otsu histogram of float values [-] (8-bit PNGs use their 256 levels).
    #[arg(long, default_value_t = 256)]
    pub(crate) bins: usize,
    /// Specimen side d [mm]: also report the absolute length RAL × d.
    #[arg(long, value_name = "MM")]
    pub(crate) size: Option<f64>,
    #[command(flatten)]
    pub(crate) shared: Shared,
}

#[derive(Debug, Args, Clone)]
pub(crate) struct MeasureArgs {
    /// Input: a `.field` (2D, or 3D with --slice/--slices) or an 8/16-bit grayscale PNG.
    #[arg(value_name = "INPUT")]
    pub(crate) input: Option<PathBuf>,
    /// 3D fields: measure one slice, AXIS:POS with POS the relative position 0..1 (z:0.5).
    #[arg(long, value_parser = parse::<SliceSpec>, conflicts_with = "slices")]
    pub(crate) slice: Option<SliceSpec>,
    /// 3D fields: measure every slice normal to AXIS (x, y, z); distances are pooled and
    /// each slice is also reported.
    #[arg(long, value_parser = parse::<Axis>, value_name = "AXIS")]
    pub(crate) slices: Option<Axis>,
    /// Write the overlay PNG (binarised field, circles, nearest-neighbour links).
    #[arg(long, value_name = "PNG")]
    pub(crate) overlay: Option<PathBuf>,
    /// Overlay magnification [-] (0 = auto: the longer side at least 800 px).
    #[arg(long, default_value_t = 0)]
    pub(crate) overlay_scale: u32,
    /// Write the circles as CSV (x, y, r [px], area [px], nearest neighbour, distance [px]).
    #[arg(long, value_name = "CSV")]
    pub(crate) circles: Option<PathBuf>,
    /// Write the JSON report to this file.
    #[arg(short, long, value_name = "JSON")]
    pub(crate) output: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) method: MethodArgs,
}

#[derive(Debug, Args)]
pub(crate) struct SweepArgs {
    /// Spectral exponents a of p(k) = 1/k^a [-], comma separated.
    #[arg(
        long = "a",
        value_delimiter = ',',
        default_value = "1.0,1.5,2.0,2.5,3.0,3.5"
    )]
    pub(crate) exponents: Vec<f64>,
    /// Realizations per exponent; realization r uses rfgen's realization seed (seed, r) for
    /// every a.
    #[arg(short = 'R', long, default_value_t = 8)]
    pub(crate) realizations: usize,
    /// Lattice points per side [-].
    #[arg(long, default_value_t = 512)]
    pub(crate) n: usize,
    /// Field dimension: 2 (n × n) or 3 (n × n × n, measured on --slice or --slices).
    #[arg(long, default_value_t = 2)]
    pub(crate) dim: u8,
    /// 3D: the slice measured, AXIS:POS.
    #[arg(long, value_parser = parse::<SliceSpec>, default_value = "z:0.5", conflicts_with = "slices")]
    pub(crate) slice: SliceSpec,
    /// 3D: measure and pool every slice normal to AXIS.
    #[arg(long, value_parser = parse::<Axis>, value_name = "AXIS")]
    pub(crate) slices: Option<Axis>,
    /// rfgen spectrum convention: amplitude (|F(k)| = k^-a) or power (|F(k)|² = k^-a).
    #[arg(long, default_value = "amplitude", value_parser = parse::<rfgen::spectrum::Convention>)]
    pub(crate) convention: rfgen::spectrum::Convention,
    #[command(flatten)]
    pub(crate) seed: ldpm_formats::cli::Seed,
    /// Write the chart of RAL against a (.png or .svg; repeat for both).
    #[arg(long, value_name = "PNG|SVG")]
    pub(crate) chart: Vec<PathBuf>,
    /// Write the table as CSV.
    #[arg(long, value_name = "CSV")]
    pub(crate) csv: Option<PathBuf>,
    /// Write the JSON report to this file.
    #[arg(short, long, value_name = "JSON")]
    pub(crate) output: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) method: MethodArgs,
}

pub(crate) fn parse<T: std::str::FromStr<Err = String>>(s: &str) -> Result<T, String> {
    s.parse()
}

/// A count, or `None` for automatic (`auto`): `--min-area` and the `--surf-*` counts.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Auto(pub(crate) Option<usize>);

pub(crate) fn parse_auto(s: &str) -> Result<Auto, String> {
    if s == "auto" {
        return Ok(Auto(None));
    }
    s.parse::<usize>()
        .map(|v| Auto(Some(v)))
        .map_err(|_| format!("'{s}' is not a count; give an integer >= 0 or auto"))
}
