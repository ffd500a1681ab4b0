//! The flags of `rfgen` (clap declarations only; `cli.rs` translates them).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use ldpm_formats::cli::{CliError, Shared, input};
use rfgen::spectrum::Convention;

/// Random and gradient fields for ldpmkit (stage 1 of the pipeline).
///
/// Fields live on an isotropic lattice over the unit box (spacing 1/max(n)); `place` and
/// `tessellate` map the unit box onto [0, d]^3, d the specimen's largest dimension.
#[derive(Parser, Debug)]
#[command(name = "rfgen", version, about, long_about = None)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// Gaussian random field by FFT spectral synthesis: DFT of seeded white noise × |k|^-a,
    /// inverse DFT, DC removed, standardized to mean 0 and variance 1.
    Random(RandomArgs),
    /// Directional field in [0, 1] along one axis (PGGF-G casting direction).
    Gradient(GradientArgs),
    /// Weighted sum of fields of equal shape.
    Combine(CombineArgs),
    /// Header, provenance and statistics of any ldpmkit artifact (fields, particle sets and
    /// tessellations are decoded and checked whole; checkpoints: header and provenance).
    Info(InfoArgs),
    /// Radially averaged power spectrum of a field and its log-log slope.
    Spectrum(SpectrumArgs),
}

#[derive(Args, Debug)]
pub(crate) struct Lattice {
    /// Dimension of the field: 2 or 3.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub(crate) dim: u8,
    /// Lattice points per side (cubic lattice n^dim). Ignored when --shape is given.
    #[arg(long, default_value_t = 128)]
    pub(crate) n: usize,
    /// Lattice shape NX,NY[,NZ] (any sizes; spacing is 1/max). Sets the dimension.
    #[arg(long, value_delimiter = ',')]
    pub(crate) shape: Option<Vec<usize>>,
}

impl Lattice {
    pub(crate) fn shape(&self) -> Result<[usize; 3], CliError> {
        let s = match &self.shape {
            Some(v) if v.len() == 2 => [v[0], v[1], 1],
            Some(v) if v.len() == 3 => [v[0], v[1], v[2]],
            Some(v) => {
                return Err(input(format!(
                    "--shape: {} values given; give NX,NY (2D) or NX,NY,NZ (3D)",
                    v.len()
                )));
            }
            None if self.dim == 2 => [self.n, self.n, 1],
            None => [self.n; 3],
        };
        rfgen::check_shape(s).map_err(|e| input(format!("--shape/--n: {e}")))?;
        Ok(s)
    }
}

#[derive(Args, Debug)]
pub(crate) struct Common {
    /// Output field file (`.field`). With --realizations R > 1, `{r}` in the name is replaced
    /// by the realization number, or `_rNNN` is added before the extension.
    #[arg(short, long)]
    pub(crate) output: PathBuf,
    /// Also write the field as VTK ImageData (`.vti`), same naming rule as --output.
    #[arg(long)]
    pub(crate) vtk: Option<PathBuf>,
    /// With --vtk: write the `.vti` in mm of the specimen the field will govern, MM being
    /// its largest dimension (place maps a field onto [0, MM]³), so that it overlays the
    /// specimen's particles and runs in ParaView; default: the unit box. The `.field` is
    /// unchanged.
    #[arg(long, value_name = "MM", requires = "vtk")]
    pub(crate) domain: Option<f64>,
    #[command(flatten)]
    pub(crate) shared: Shared,
}

#[derive(Args, Debug)]
pub(crate) struct RandomArgs {
    #[command(flatten)]
    pub(crate) lattice: Lattice,
    /// Spectral exponent a of p(k) = 1/k^a (≥ 0; larger a = longer correlation).
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    pub(crate) a: f64,
    /// amplitude: Fourier amplitude |k|^-a, power spectrum |k|^-2a (the seed's reading);
    /// power: power spectrum |k|^-a (amplitude |k|^-a/2).
    #[arg(long, default_value = "amplitude")]
    pub(crate) convention: Convention,
    /// Marginal map after standardization: gaussian | uniform | lognormal:MEAN:COV |
    /// truncated:MIN:MAX (standard normal truncated to [MIN, MAX]).
    #[arg(long, default_value = "gaussian")]
    pub(crate) map: String,
    #[command(flatten)]
    pub(crate) seed: ldpm_formats::cli::Seed,
    /// Number of realizations (one file each; plans and buffers are reused); realization r
    /// draws its noise from splitmix64(seed ^ splitmix64(r)).
    #[arg(long, default_value_t = 1)]
    pub(crate) realizations: u64,
    #[command(flatten)]
    pub(crate) common: Common,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum Axis {
    X,
    Y,
    Z,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum Sign {
    #[value(name = "+")]
    Plus,
    #[value(name = "-")]
    Minus,
}

#[derive(Args, Debug)]
pub(crate) struct GradientArgs {
    #[command(flatten)]
    pub(crate) lattice: Lattice,
    /// Axis of the gradient.
    #[arg(long)]
    pub(crate) axis: Axis,
    /// + increases along the axis (0 → 1), - decreases (1 → 0).
    #[arg(long, default_value = "+", allow_hyphen_values = true)]
    pub(crate) sign: Sign,
    /// Profile along the axis: linear | power:P (value t^P, t the relative position).
    #[arg(long, default_value = "linear")]
    pub(crate) profile: String,
    #[command(flatten)]
    pub(crate) common: Common,
}

#[derive(Args, Debug)]
pub(crate) struct CombineArgs {
    /// Input fields (same shape).
    #[arg(required = true)]
    pub(crate) inputs: Vec<PathBuf>,
    /// Weights, one per input, comma separated (default: all 1).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub(crate) weights: Option<Vec<f64>>,
    /// Standardize the sum to mean 0 and variance 1.
    #[arg(long)]
    pub(crate) standardize: bool,
    #[command(flatten)]
    pub(crate) common: Common,
}

#[derive(Args, Debug)]
pub(crate) struct InfoArgs {
    /// Any ldpmkit artifact.
    pub(crate) file: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Args, Debug)]
pub(crate) struct SpectrumArgs {
    /// A `.field` file.
    pub(crate) file: PathBuf,
    /// Fit range of the slope, in cycles per unit length (default: 1 to the Nyquist
    /// frequency of the shortest axis).
    #[arg(long, value_delimiter = ',', num_args = 1)]
    pub(crate) k_range: Option<Vec<f64>>,
    /// Write the shells (k, power, modes) as CSV.
    #[arg(long)]
    pub(crate) csv: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
}
