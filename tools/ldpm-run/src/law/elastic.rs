//! The elastic facet law: σ_N = E_N ε_N, σ_M = E_T ε_M, σ_L = E_T ε_L, E_N = E_0,
//! E_T = α E_0 (`ldpm-reference.md` §8.1).

use super::{FacetInput, FacetLaw};

/// Linear elastic facets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elastic {
    /// Normal modulus E_0, MPa.
    pub e_n: f64,
    /// Tangential modulus α E_0, MPa.
    pub e_t: f64,
}

impl Elastic {
    /// From E_0 and α.
    pub fn new(e0: f64, alpha: f64) -> Self {
        Self {
            e_n: e0,
            e_t: alpha * e0,
        }
    }
}

impl FacetLaw for Elastic {
    type History = ();
    const USES_VOLUMETRIC_STRAIN: bool = false;

    fn name(&self) -> &'static str {
        "elastic"
    }

    #[inline]
    fn stress(&self, input: &FacetInput, _h: &mut ()) -> [f64; 3] {
        let e = input.eps;
        [self.e_n * e[0], self.e_t * e[1], self.e_t * e[2]]
    }

    fn max_stiffness(&self, _facet: usize) -> (f64, f64) {
        (self.e_n, self.e_t)
    }
}
