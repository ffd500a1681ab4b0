//! # mmed: correlation length of a random field by MMED
//!
//! The seed paper's own measure of a field's correlation length (its section 3 and
//! Figure 3): the **M**ean value of the **M**inimum **E**uclidean **D**istance between the
//! centres of circles fitted to the blobs of the binarised field. It reads `*.field`
//! artifacts written by `rfgen` (2D, or slices of 3D fields) and grayscale PNG images, and
//! writes a report (text or JSON), a circle table (CSV) and an overlay PNG.
//!
//! ## The pipeline ([`measure::measure_mmed`])
//!
//! 1. [`input`]: a 2D [`Slice`] of values from a field (or a slice of a 3D field) or an image.
//! 2. [`threshold`]: Otsu's threshold (on the 8-bit levels of an 8-bit image through
//!    imageproc's `otsu_level`, otherwise on a 256-bin histogram of the float values);
//!    `Phase` picks which side is foreground.
//! 3. [`label`]: connected components (4- or 8-connectivity) with their areas, centroids,
//!    bounding boxes and whether they touch the image boundary; components that touch the
//!    boundary or are smaller than `min_area` pixels are removed. For periodic fields the
//!    image can instead be treated as a torus ([`measure::Boundary::Periodic`]).
//! 4. [`fit`]: a circle per remaining component behind the [`fit::CircleFit`] trait: the
//!    centroid with the equivalent-area radius (default), or an algebraic least-squares
//!    circle (Kåsa or Taubin) on the outer boundary.
//! 5. [`nn`]: each centre's nearest other centre from a spade Delaunay triangulation (a
//!    nearest neighbour is always a Delaunay neighbour). The mean distance is the
//!    correlation length in pixels; divided by the side of the field (its largest lattice
//!    dimension) it is the relative autocorrelation length (RAL).
//!
//! [`overlay`] draws the binarised field with the circles and nearest-neighbour links (the
//! seed's Figure 3); [`sweep`] measures the RAL of `rfgen` fields over a list of spectral
//! exponents (the seed's Table 1).
//!
//! ## Coordinates
//!
//! Pixel `(i, j)` (column i, row j of the value array, i fastest) covers the square
//! `[i, i+1] × [j, j+1]`, so its centre is `(i + ½, j + ½)` and an image of `w × h` pixels
//! spans `[0, w] × [0, h]`. For fields this is the lattice convention of
//! [`ldpm_formats::field`] in units of the spacing h; for images row 0 is the top row.
//!
//! ## Example
//!
//! ```
//! use ldpm_formats::field::Field;
//! use mmed::{input::Slice, measure::{measure_mmed, MmedParams}, label::Connectivity};
//! // The seed's Figure 3a: cos·cos with wavelength 64 px on 512² pixels.
//! let lambda = 64.0;
//! let f = Field::from_fn([512, 512, 1], |i, j, _| {
//!     let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
//!     ((2.0 * std::f64::consts::PI * x / lambda).cos()
//!         * (2.0 * std::f64::consts::PI * y / lambda).cos()) as f32
//! });
//! let slice = Slice::from_field_2d(&f).unwrap();
//! let params = MmedParams { connectivity: Connectivity::Four, ..Default::default() };
//! let m = measure_mmed(&slice, &params).unwrap();
//! assert!((m.report.nn_px.mean - lambda / 2f64.sqrt()).abs() < 0.01 * lambda);
//! ```

#![warn(missing_docs)]

pub mod fit;
pub mod input;
pub mod label;
pub mod measure;
pub mod nn;
pub mod overlay;
pub mod stage;
pub mod surf;
pub mod sweep;
pub mod threshold;

pub use input::Slice;
pub use measure::{Measurement, MmedParams, MmedReport, measure_mmed};

/// Why a measurement could not be made. Every variant is a property of the input (exit
/// status 2 in the CLI) except [`MmedError::Io`] on writing.
#[derive(Debug, thiserror::Error)]
pub enum MmedError {
    /// All values are equal: Otsu's threshold is undefined.
    #[error(
        "{source_desc}: all values are equal ({value}); Otsu's threshold is undefined for a constant field"
    )]
    ConstantField {
        /// What was measured (file, slice).
        source_desc: String,
        /// The constant value.
        value: f64,
    },
    /// Fewer than two components survived the filters: no nearest-neighbour distance.
    #[error(
        "{source_desc}: only {kept} blob(s) left after the filters ({total} components, {boundary} touching the boundary or winding around the torus, {small} smaller than {min_area} px, {fit_failed} without a circle); MMED needs at least {needed}: lower min_area, use the other phase, boundary periodic for a periodic field, or a field with more blobs (smaller a or larger n)"
    )]
    TooFewBlobs {
        /// What was measured.
        source_desc: String,
        /// Components that survived.
        kept: usize,
        /// Components found.
        total: usize,
        /// Removed for touching the boundary (or, periodic, winding around the torus).
        boundary: usize,
        /// Removed as smaller than `min_area`.
        small: usize,
        /// The `min_area` used (pixels).
        min_area: usize,
        /// Removed because no circle could be fitted.
        fit_failed: usize,
        /// Circles needed (2, or 1 with periodic boundaries).
        needed: usize,
    },
    /// Fewer than two SURF blobs: no nearest-neighbour distance.
    #[error(
        "{source_desc}: SURF found {kept} blob(s) ({maxima} scale-space maxima above the response threshold {threshold}, {background} of them dark) on the {components} components left after the filters; MMED needs at least {needed}: lower surf_threshold or min_area, use the other phase, boundary periodic for a periodic field, or a field with more blobs (smaller a or larger n)"
    )]
    TooFewSurfBlobs {
        /// What was measured.
        source_desc: String,
        /// Blobs detected.
        kept: usize,
        /// Components the detector saw.
        components: usize,
        /// Scale-space maxima above the threshold.
        maxima: usize,
        /// Of those, dark blobs (dropped).
        background: usize,
        /// The response threshold.
        threshold: f64,
        /// Circles needed (2, or 1 with periodic boundaries).
        needed: usize,
    },
    /// An input image or field cannot be measured (wrong depth, wrong dimension, too small).
    #[error("{0}")]
    BadInput(String),
    /// A parameter is out of range.
    #[error("invalid {name} = {value}: {why}")]
    BadParameter {
        /// The parameter, as [`measure::MmedParams`], [`surf::SurfParams`] or
        /// [`sweep::SweepParams`] name it (`surf_scales` for `SurfParams::scales`).
        name: &'static str,
        /// Its value.
        value: String,
        /// The admissible range or the fix.
        why: String,
    },
    /// A 3D field measured without saying which slice.
    #[error(
        "{source_desc}: a 3D field {shape:?}; measure one slice AXIS:POS (e.g. z:0.5) or every slice along an AXIS"
    )]
    NeedsSlice {
        /// The input.
        source_desc: String,
        /// Its shape.
        shape: [usize; 3],
    },
    /// Slices asked of an image.
    #[error("{0}: slices apply to 3D fields, not to images")]
    SliceOfImage(String),
    /// An overlay or circle table asked of pooled slices.
    #[error("an overlay and a circle table need one slice, not every slice along an axis")]
    PooledOutputs,
    /// A chart file that is neither `.png` nor `.svg`.
    #[error("{}: the chart file must end in .png or .svg", .0.display())]
    ChartName(std::path::PathBuf),
    /// Reading or writing a file failed.
    #[error("{0}")]
    Io(String),
}

impl From<MmedError> for ldpm_formats::cli::CliError {
    fn from(e: MmedError) -> Self {
        match e {
            MmedError::Io(m) => ldpm_formats::cli::CliError::Run(m),
            other => ldpm_formats::cli::CliError::Input(other.to_string()),
        }
    }
}
