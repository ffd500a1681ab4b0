//! # rfgen: random and gradient fields for ldpmkit
//!
//! The first stage of the ldpmkit pipeline. It writes `*.field` artifacts
//! ([`ldpm_formats::field::Field`]) that govern particle placement (`place --scheme pggf`),
//! material property fields on facets (`tessellate --material-field`), and whose correlation
//! length `mmed` measures.
//!
//! * [`random`]: Gaussian random fields by FFT spectral synthesis, as the seed paper
//!   describes: the DFT of seeded Gaussian white noise, times an amplitude given by the
//!   spectral function p(k) = 1/k^a, then the inverse DFT; the DC term is removed and the
//!   result standardized to zero mean and unit variance. Optional marginal maps.
//! * [`gradient`]: directional fields in [0, 1] for the casting-direction effect (PGGF-G).
//! * [`combine`]: weighted sums of fields of equal shape.
//! * [`analysis`]: the radially averaged power spectrum and its log-log slope (the check of
//!   the synthesis, also used by the accuracy studies).
//!
//! ## Usage
//!
//! ```
//! use rfgen::random::{FieldGenerator, RandomParams};
//! let mut generator = FieldGenerator::new([64, 64, 1], RandomParams { a: 3.0, ..Default::default() }).unwrap();
//! let field = generator.generate(42, 0);          // plans and buffers are reused
//! assert!((field.stats.mean).abs() < 1e-6 && (field.stats.std - 1.0).abs() < 1e-5);
//! ```
//!
//! ## Conventions
//!
//! * **Spectrum convention.** [`spectrum::Convention::Amplitude`] (default, the seed's reading
//!   of "amplitude defined by the spectral function"): the Fourier amplitude is |k|^-a, so the
//!   power spectrum falls as |k|^-2a. [`spectrum::Convention::Power`]: the power spectrum is
//!   |k|^-a (amplitude |k|^-a/2).
//! * **Wavenumbers** are in cycles per unit length of the field's box; the lattice is
//!   isotropic with spacing h = 1/max(nx, ny, nz) (see [`ldpm_formats::field`]), so a
//!   non-cubic lattice is a sub-box of the unit box with the same spectrum.
//! * **Normalization.** rustfft does not normalize; rfgen does not need to, since the output
//!   is standardized. The DC term is set to zero, so the field is periodic with zero mean.
//! * **Determinism.** Noise is drawn in fixed blocks of the lattice, each from its own
//!   `Pcg64Mcg` stream seeded by [`ldpm_formats::seed::derive`]; every FFT line is computed
//!   independently and reductions run in a fixed order. Output bytes are identical for any
//!   thread count.
//!
//! ## Performance
//!
//! Real-to-complex FFTs in f32 (realfft along x, rustfft along y and z), rayon over lines,
//! one complex half-spectrum buffer: peak memory about 2.1× the output array.

pub mod analysis;
pub mod combine;
mod fft;
pub mod gradient;
pub mod random;
pub mod spectrum;
pub mod stage;

pub use fft::RealFft3;

/// Errors of the field generators (all are input errors).
#[derive(Debug, thiserror::Error)]
pub enum RfgenError {
    /// A lattice dimension is zero, or too large, or a 2D lattice has nz ≠ 1.
    #[error("invalid lattice shape {shape:?}: {why}")]
    InvalidShape {
        /// The shape asked for.
        shape: [usize; 3],
        /// Why it is invalid.
        why: String,
    },
    /// A parameter is out of its admissible range.
    #[error("invalid parameter {name} = {value}: {why}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value, as given.
        value: String,
        /// The admissible range or the fix.
        why: String,
    },
    /// Fields to combine do not share one shape.
    #[error("fields differ in shape: {0:?} vs {1:?}")]
    ShapeMismatch([usize; 3], [usize; 3]),
}

/// Validates a lattice shape (`nz = 1` means 2D).
pub fn check_shape(shape: [usize; 3]) -> Result<(), RfgenError> {
    let bad = |why: &str| {
        Err(RfgenError::InvalidShape {
            shape,
            why: why.to_owned(),
        })
    };
    if shape.contains(&0) {
        return bad("every extent must be at least 1");
    }
    if shape[0] < 2 || shape[1] < 2 {
        return bad("nx and ny must be at least 2");
    }
    if shape[2] == 2 {
        return bad("nz must be 1 (2D) or at least 3");
    }
    let n: u128 = shape.iter().map(|&s| s as u128).product();
    if n > (1u128 << 31) {
        return bad("more than 2^31 lattice points");
    }
    Ok(())
}
