//! Facet constitutive laws: local strain → stress, with per-facet history.
//!
//! A law is stateless machinery with its parameters; the per-facet history lives in the
//! solver state, one `History` value per facet (struct-of-arrays with the strains and
//! stresses).

pub mod cusatis;
pub mod elastic;
pub mod lanes;

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Input of a facet update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetInput {
    /// Facet index (internal order): laws with per-facet multipliers look them up.
    pub facet: usize,
    /// New strains (ε_N, ε_M, ε_L).
    pub eps: [f64; 3],
    /// Previous strains.
    pub eps_old: [f64; 3],
    /// Previous stresses (σ_N, σ_M, σ_L), MPa.
    pub sigma_old: [f64; 3],
    /// Volumetric strain of the facet's tet, (V − V₀)/(3V₀) (0 when the law does not ask).
    pub eps_v: f64,
    /// Edge length ℓ, mm.
    pub length: f64,
    /// Time step, s (for rate effects).
    pub dt: f64,
}

/// A facet constitutive law.
pub trait FacetLaw: Sync {
    /// Per-facet history variables.
    type History: Copy + Default + Send + Sync + Serialize + DeserializeOwned + std::fmt::Debug;
    /// Whether the law needs the tet volumetric strain.
    const USES_VOLUMETRIC_STRAIN: bool;
    /// Whether [`FacetLaw::stress_block`] evaluates facets on lanes (else it is the scalar
    /// law facet by facet, and the solver's vector kernel runs the scalar one).
    const HAS_LANES: bool = false;
    /// Law name (for outputs).
    fn name(&self) -> &'static str;
    /// New stresses for the new strains, updating the history.
    fn stress(&self, input: &FacetInput, history: &mut Self::History) -> [f64; 3];
    /// New stresses of a run of facets, `inputs[i]` → `out[i]`, updating `history[i]`: the
    /// same numbers as [`FacetLaw::stress`] facet by facet (a law may evaluate several
    /// facets at once on the lanes `V`, [`lanes`]). The solver's vector kernel calls it once
    /// per tet.
    #[inline(always)]
    fn stress_block<V: lanes::Lanes>(
        &self,
        inputs: &[FacetInput],
        history: &mut [Self::History],
        out: &mut [[f64; 3]],
    ) {
        for ((i, h), o) in inputs.iter().zip(history).zip(out) {
            *o = self.stress(i, h);
        }
    }

    /// The largest normal and tangential stiffness the law can show on facet `facet`
    /// (MPa), for the stable time step.
    fn max_stiffness(&self, facet: usize) -> (f64, f64);
    /// Energy dissipated so far by the facet per unit volume (MPa = mJ/mm³), if tracked.
    fn dissipated(&self, _history: &Self::History) -> f64 {
        0.0
    }
    /// Whether some facets are held elastic and their stress is to be checked against the
    /// strength the full law would give them ([`FacetLaw::elastic_strength_ratio`]).
    fn watches_strength(&self) -> bool {
        false
    }
    /// For a facet held elastic: its stress `sigma` over the strength of the full law in the
    /// same direction (1 = on the boundary); `None` for a facet that runs the full law.
    fn elastic_strength_ratio(&self, _facet: usize, _sigma: [f64; 3], _length: f64) -> Option<f64> {
        None
    }
}

/// [`FacetLaw::stress_block`] of one run of facets on the lanes of `isa`
/// ([`lanes::dispatch_on`]): the solver's vector kernel calls it once per tet, from a pass
/// compiled for the baseline (the strains and forces around the law are slower compiled for
/// AVX2, docs/BENCHMARK-RECORDS.md).
#[inline]
pub fn stress_block_on<L: FacetLaw>(
    isa: lanes::Isa,
    law: &L,
    inputs: &[FacetInput],
    history: &mut [L::History],
    out: &mut [[f64; 3]],
) {
    struct Block<'a, L: FacetLaw> {
        law: &'a L,
        inputs: &'a [FacetInput],
        history: &'a mut [L::History],
        out: &'a mut [[f64; 3]],
    }
    impl<L: FacetLaw> lanes::LaneFn for Block<'_, L> {
        type Output = ();
        #[inline(always)]
        fn call<V: lanes::Lanes>(self) {
            self.law
                .stress_block::<V>(self.inputs, self.history, self.out);
        }
    }
    lanes::dispatch_on(
        isa,
        Block {
            law,
            inputs,
            history,
            out,
        },
    )
}

/// Stresses of many facets through [`FacetLaw::stress_block`], a tet's 12 at a time, on the
/// lanes of `isa` ([`stress_block_on`]; the portable [`lanes::F4`] for the baseline, or where
/// this CPU lacks `isa`'s and has no wider): the law as the solver's vector kernel runs it,
/// for tests and benchmarks of the law alone.
pub fn stress_blocks<L: FacetLaw>(
    law: &L,
    inputs: &[FacetInput],
    history: &mut [L::History],
    out: &mut [[f64; 3]],
    isa: lanes::Isa,
) {
    let n = ldpm_formats::tessellation::FACETS_PER_TET;
    let groups = inputs.chunks(n).zip(history.chunks_mut(n));
    for ((i, h), o) in groups.zip(out.chunks_mut(n)) {
        stress_block_on(isa, law, std::hint::black_box(i), h, o);
    }
}
