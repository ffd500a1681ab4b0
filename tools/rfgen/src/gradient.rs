//! Directional (gradient) fields for the casting-direction effect (PGGF-G).

use ldpm_formats::field::{Field, Generator};
use ldpm_formats::stage::ParamError;
use serde::{Deserialize, Serialize};

use crate::{RfgenError, check_shape};

/// Profile of a gradient field along its axis, t ∈ (0, 1) the relative position.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// v = t (default).
    #[default]
    Linear,
    /// v = t^p, p > 0 (p < 1 concave, p > 1 convex).
    Power(f64),
}

impl Profile {
    /// Parses `linear` or `power:P`.
    pub fn parse(s: &str) -> Result<Self, ParamError> {
        let bad = |why: &str| ParamError::new("profile", s, why);
        match s.split_once(':') {
            None if s == "linear" => Ok(Profile::Linear),
            Some(("power", p)) => match p.parse::<f64>() {
                Ok(p) if p.is_finite() && p > 0.0 => Ok(Profile::Power(p)),
                _ => Err(bad("the exponent P must be a number > 0")),
            },
            _ => Err(bad("use linear or power:P")),
        }
    }

    /// Text form.
    pub fn describe(&self) -> String {
        match self {
            Profile::Linear => "linear".into(),
            Profile::Power(p) => format!("power:{p}"),
        }
    }

    fn eval(&self, t: f64) -> f64 {
        match *self {
            Profile::Linear => t,
            Profile::Power(p) => t.powf(p),
        }
    }
}

/// Parameters of a gradient field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GradientParams {
    /// Axis: 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// +1: increasing along the axis; −1: decreasing.
    pub sign: i8,
    /// Profile along the axis.
    pub profile: Profile,
}

/// A gradient field: value `profile(t)` with t = (i + ½)/n the relative cell-centre position
/// along the axis (or 1 − t for sign −), constant across the axis. Values lie in [0, 1].
pub fn gradient_field(shape: [usize; 3], p: &GradientParams) -> Result<Field, RfgenError> {
    check_shape(shape)?;
    let dim = if shape[2] == 1 { 2 } else { 3 };
    if p.axis >= dim {
        return Err(RfgenError::InvalidParameter {
            name: "axis",
            value: ["x", "y", "z"][p.axis.min(2)].into(),
            why: format!("a {dim}D field has no such axis; use x or y"),
        });
    }
    if p.sign != 1 && p.sign != -1 {
        return Err(RfgenError::InvalidParameter {
            name: "sign",
            value: p.sign.to_string(),
            why: "use + or -".into(),
        });
    }
    let n = shape[p.axis] as f64;
    let mut f = Field::from_fn(shape, |i, j, k| {
        let idx = [i, j, k][p.axis] as f64;
        let t = (idx + 0.5) / n;
        let t = if p.sign > 0 { t } else { 1.0 - t };
        p.profile.eval(t) as f32
    });
    f.generator = Generator::Gradient {
        axis: p.axis as u8,
        sign: p.sign,
        profile: p.profile.describe(),
    };
    Ok(f)
}
