//! Weighted sums of fields of equal shape.

use ldpm_formats::field::{Field, Generator};
use rayon::prelude::*;

use crate::RfgenError;
use crate::random::standardize;

/// Σ w_i f_i, optionally standardized to mean 0 / variance 1. `checksums` are the inputs'
/// payload checksums, recorded in the generator parameters.
pub fn combine(
    fields: &[&Field],
    weights: &[f64],
    checksums: &[u64],
    standardized: bool,
) -> Result<Field, RfgenError> {
    if fields.is_empty() || fields.len() != weights.len() {
        return Err(RfgenError::InvalidParameter {
            name: "weights",
            value: format!("{} weights for {} fields", weights.len(), fields.len()),
            why: "give one weight per input field".into(),
        });
    }
    if let Some(w) = weights.iter().find(|w| !w.is_finite()) {
        return Err(RfgenError::InvalidParameter {
            name: "weights",
            value: w.to_string(),
            why: "weights must be finite numbers".into(),
        });
    }
    let shape = fields[0].shape;
    if let Some(f) = fields.iter().find(|f| f.shape != shape) {
        return Err(RfgenError::ShapeMismatch(shape, f.shape));
    }
    let mut out = vec![0f32; fields[0].len()];
    out.par_iter_mut().enumerate().for_each(|(i, v)| {
        let mut acc = 0.0f64;
        for (f, w) in fields.iter().zip(weights) {
            acc += w * f.values[i] as f64;
        }
        *v = acc as f32;
    });
    if standardized {
        standardize(&mut out);
    }
    Ok(Field::new(
        shape,
        out,
        Generator::Combine {
            weights: weights.to_vec(),
            inputs: checksums.to_vec(),
        },
    ))
}
