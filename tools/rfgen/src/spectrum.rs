//! Spectral functions: p(k) = 1/k^a in two conventions.

use serde::{Deserialize, Serialize};

/// How the spectral function p(k) = 1/k^a enters the synthesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    /// Fourier amplitude |F(k)| = k^-a (power spectrum k^-2a). The seed's reading and the
    /// default: "the amplitude is defined by an arbitrarily chosen spectral function".
    #[default]
    Amplitude,
    /// Power spectrum |F(k)|² = k^-a (amplitude k^-a/2).
    Power,
}

impl Convention {
    /// Name used on the command line and in provenance.
    pub fn name(self) -> &'static str {
        match self {
            Convention::Amplitude => "amplitude",
            Convention::Power => "power",
        }
    }

    /// Exponent e of the amplitude |F| = k^-e for the spectral exponent a.
    pub fn amplitude_exponent(self, a: f64) -> f64 {
        match self {
            Convention::Amplitude => a,
            Convention::Power => 0.5 * a,
        }
    }

    /// Expected log-log slope of the power spectrum for exponent a.
    pub fn power_slope(self, a: f64) -> f64 {
        -2.0 * self.amplitude_exponent(a)
    }
}

impl std::str::FromStr for Convention {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "amplitude" => Ok(Convention::Amplitude),
            "power" => Ok(Convention::Power),
            _ => Err(format!("unknown convention '{s}': use amplitude or power")),
        }
    }
}
