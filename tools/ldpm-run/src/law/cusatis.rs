//! The Cusatis LDPM facet law (`ldpm-reference.md` §8): fracture and cohesion in tension and
//! shear with exponential softening in effective stress, pore collapse, hardening and
//! densification in compression driven by the tet volumetric strain, nonlinear friction,
//! unloading with E_0 in effective stress down to zero stress in tension (the crack stays
//! open, w = ℓ(ε − σ/E)), elastic unloading in compression; the optional strain-rate effect
//! of §9.
//!
//! Per-facet material multipliers (from `tessellate --material-field`) scale E_0, σ_t, σ_s
//! and σ_c0 facet by facet.

use serde::{Deserialize, Serialize};

use super::lanes::{Lanes, MAX_WIDTH};
use super::{FacetInput, FacetLaw};

/// Whether a parameter of the law must be given, or the value the law takes when it is
/// not and where that value comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Need {
    /// The material must give it (the presets in `pipelines/configs/materials/` do).
    Required,
    /// The value used when it is absent, and its source.
    Default(f64, &'static str),
}

/// The valid values of a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Range {
    /// A finite number > 0.
    Positive,
    /// A finite number ≥ 0.
    NonNegative,
    /// A finite number ≥ 1 (κ_c0: ε_c1 = κ_c0 ε_c0 must not lie below ε_c0).
    AtLeastOne,
}

impl Range {
    /// Whether `v` lies in the range.
    pub fn holds(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::AtLeastOne => v >= 1.0,
            }
    }

    /// The range as a validation message says it.
    pub fn text(self) -> &'static str {
        match self {
            Range::Positive => "a positive number",
            Range::NonNegative => "a number ≥ 0",
            Range::AtLeastOne => "a number ≥ 1 (ε_c1 = κ_c0 ε_c0)",
        }
    }
}

/// One parameter of the law: its key in `[material]` (and field of [`CusatisParams`]), its
/// symbol, unit, whether it is required, its valid range and its meaning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Key in `[material]`.
    pub key: &'static str,
    /// Symbol (`ldpm-reference.md` §10.1).
    pub symbol: &'static str,
    /// Unit (`-` for a ratio).
    pub unit: &'static str,
    /// Required, or the default and its source.
    pub need: Need,
    /// Valid values.
    pub range: Range,
    /// Meaning.
    pub doc: &'static str,
}

/// Defines [`CusatisParams`] and [`CUSATIS_PARAMS`] from one list, so the struct, the
/// defaults, the validation and the docs table cannot disagree.
macro_rules! cusatis_params {
    ($( #[doc = $doc:literal] $field:ident: $symbol:literal, $unit:literal, $need:expr, $range:expr; )+) => {
        /// Parameters of the law (units MPa, mm; ratios dimensionless). Names follow
        /// `ldpm-reference.md` §10.1; every parameter but E_0, α and the rate effect's is
        /// defined in [`CUSATIS_PARAMS`].
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        pub struct CusatisParams {
            /// Normal modulus E_0, MPa.
            pub e0: f64,
            /// Shear–normal coupling α.
            pub alpha: f64,
            $(
                #[doc = $doc]
                pub $field: f64,
            )+
            /// Strain-rate effect on (§9).
            pub rate_effect: bool,
            /// Rate-effect velocity c_0, mm/s.
            pub rate_c0: f64,
            /// Rate-effect factor c_1.
            pub rate_c1: f64,
        }

        /// The parameters of the law with their units, defaults and ranges, in the order of
        /// `ldpm-reference.md` §10.1 (the docs table of `docs/ldpm-run.md` is made from it).
        pub const CUSATIS_PARAMS: &[ParamSpec] = &[
            $(
                ParamSpec {
                    key: stringify!($field),
                    symbol: $symbol,
                    unit: $unit,
                    need: $need,
                    range: $range,
                    doc: $doc,
                },
            )+
        ];

        impl CusatisParams {
            /// The parameters from a lookup by key (`None`: absent, the default applies),
            /// checked against their ranges; the error names the first bad key.
            pub fn resolve(
                e0: f64,
                alpha: f64,
                get: impl Fn(&str) -> Option<f64>,
                rate: (bool, f64, f64),
            ) -> Result<Self, ParamError> {
                let mut specs = CUSATIS_PARAMS.iter();
                Ok(Self {
                    e0,
                    alpha,
                    $(
                        $field: {
                            let spec = specs.next().expect("one spec per field");
                            spec.value(get(spec.key))?
                        },
                    )+
                    rate_effect: rate.0,
                    rate_c0: rate.1,
                    rate_c1: rate.2,
                })
            }
        }
    };
}

/// A parameter that is absent but required, or out of its range.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamError {
    /// A required parameter is absent.
    Missing(&'static str),
    /// A value out of its range.
    OutOfRange(&'static str, f64, Range),
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamError::Missing(k) => write!(
                f,
                "material.{k} is required by law = \"cusatis\" (see pipelines/configs/materials/)"
            ),
            ParamError::OutOfRange(k, v, r) => {
                write!(f, "material.{k} = {v}: must be {}", r.text())
            }
        }
    }
}

impl ParamSpec {
    /// The value the law uses for a given (or absent) value.
    pub fn value(&self, given: Option<f64>) -> Result<f64, ParamError> {
        let v = match (given, self.need) {
            (Some(v), _) => v,
            (None, Need::Default(d, _)) => d,
            (None, Need::Required) => return Err(ParamError::Missing(self.key)),
        };
        if self.range.holds(v) {
            Ok(v)
        } else {
            Err(ParamError::OutOfRange(self.key, v, self.range))
        }
    }
}

/// The parameter table as a Markdown table (`docs/ldpm-run.md` holds it; a test keeps the two
/// equal).
pub fn params_markdown() -> String {
    let mut s = String::from(
        "| key | symbol | unit | default | valid | meaning |\n|---|---|---|---|---|---|\n",
    );
    for p in CUSATIS_PARAMS {
        let need = match p.need {
            Need::Required => "required".to_string(),
            Need::Default(v, src) => format!("{v} ({src})"),
        };
        s.push_str(&format!(
            "| `{}` | {} | {} | {need} | {} | {} |\n",
            p.key,
            p.symbol,
            p.unit,
            p.range.text(),
            p.doc.trim()
        ));
    }
    s
}

cusatis_params! {
    /// Tensile strength.
    sigma_t: "σ_t", "MPa", Need::Required, Range::Positive;
    /// Tensile characteristic length ℓ_t = 2E_0G_t/σ_t².
    lt: "ℓ_t", "mm", Need::Required, Range::Positive;
    /// Shear/tensile strength ratio σ_s/σ_t.
    r_st: "r_st", "-", Need::Required, Range::Positive;
    /// Softening exponent.
    nt: "n_t", "-", Need::Required, Range::NonNegative;
    /// Compressive yield stress.
    sigma_c0: "σ_c0", "MPa", Need::Required, Range::Positive;
    /// Initial hardening modulus ratio H_c0/E_0.
    hc0: "H_c0/E_0", "-", Need::Required, Range::NonNegative;
    /// Final hardening modulus ratio H_c1/E_0.
    hc1: "H_c1/E_0", "-", Need::Default(0.1, "H_c1/E_0 = 0.1: the post-2011 final hardening ratio of the open LDPM codes (ldpm-reference.md §10.2)"), Range::NonNegative;
    /// Transitional strain ratio.
    kc0: "κ_c0", "-", Need::Required, Range::AtLeastOne;
    /// Deviatoric strain threshold ratio.
    kc1: "κ_c1", "-", Need::Required, Range::NonNegative;
    /// Deviatoric damage parameter.
    kc2: "κ_c2", "-", Need::Required, Range::NonNegative;
    /// ε_V0/ε_c0 (κ_c3).
    kc3: "κ_c3", "-", Need::Default(0.1, "ε_V0/ε_c0 = 0.1, hard-coded in [VUEL]/[JAX] (ldpm-reference.md §10.1)"), Range::NonNegative;
    /// Initial internal friction.
    mu0: "μ_0", "-", Need::Required, Range::NonNegative;
    /// Asymptotic internal friction.
    muinf: "μ_∞", "-", Need::Default(0.0, "μ_∞ = 0, every calibrated set of Cusatis et al. 2011 Part II (ldpm-reference.md §10.2)"), Range::NonNegative;
    /// Transitional normal stress.
    sigma_n0: "σ_N0", "MPa", Need::Required, Range::Positive;
    /// Densification ratio E_d/E_0.
    ed: "E_d/E_0", "-", Need::Default(1.0, "E_d/E_0 = 1, Cusatis et al. 2011 Part II §3 (ldpm-reference.md §10.2)"), Range::Positive;
    /// Volumetric–deviatoric coupling.
    beta: "β", "-", Need::Default(0.0, "β = 0, the neutral value of the calibrated sets (ldpm-reference.md §10.2)"), Range::NonNegative;
    /// Tensile unloading parameter (0 = secant unloading to the origin).
    kt: "k_t", "-", Need::Default(0.0, "k_t = 0, the neutral value of the calibrated sets (ldpm-reference.md §10.2)"), Range::NonNegative;
    /// Shear softening modulus ratio r_s = H_s/E_0.
    rs: "r_s", "-", Need::Default(0.0, "r_s = 0, the neutral value of the calibrated sets (ldpm-reference.md §10.2)"), Range::NonNegative;
}

/// The snap-back guard factor χ of §8.3 (as in the reference codes).
pub const CHI: f64 = 0.99;
/// Volumetric strain above which a facet carries no stress (§8.6).
pub const EPS_V_FAIL: f64 = 0.2;

/// atan2(y, x) for y > 0 and x ≥ 0 (the facet direction ω of the law), to within a few ulp
/// of `f64::atan2` and about 5× cheaper: the ratio of the smaller to the larger argument is
/// reduced to |t| ≤ tan(π/12) (atan r = π/6 + atan((√3r − 1)/(r + √3)) above it, one
/// division either way), where atan t = t·P(t²) with P = 1 + s·Q(s) and Q the degree-6
/// least-squares fit on Chebyshev nodes (absolute error below 4e-16 on the interval; P(0) = 1,
/// so small angles are exact to rounding). `f64::atan2` was 21 % of the wall time of the seed
/// cube in the damaged regime (docs/BENCHMARK-RECORDS.md).
#[inline]
pub fn atan2_first_quadrant(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_6};
    const TAN_PI_12: f64 = 0.267_949_192_431_122_7;
    const SQRT3: f64 = 1.732_050_807_568_877_2;
    const C: [f64; 8] = [
        1.0,
        -0.333_333_333_332_099_25,
        0.199_999_999_564_524_83,
        -0.142_857_090_493_776_76,
        0.111_108_109_657_880_37,
        -0.090_816_483_904_726_87,
        0.075_335_420_819_020_41,
        -0.052_191_740_659_960_93,
    ];
    let (lo, hi, swap) = if y > x { (x, y, true) } else { (y, x, false) };
    let (t, base) = if lo > TAN_PI_12 * hi {
        ((SQRT3 * lo - hi) / (lo + SQRT3 * hi), FRAC_PI_6)
    } else {
        (lo / hi, 0.0)
    };
    // Estrin's scheme (shorter dependency chain than Horner's).
    let s = t * t;
    let s2 = s * s;
    let s4 = s2 * s2;
    let p = (C[0] + C[1] * s)
        + s2 * (C[2] + C[3] * s)
        + s4 * ((C[4] + C[5] * s) + s2 * (C[6] + C[7] * s));
    let a = base + t * p;
    if swap { FRAC_PI_2 - a } else { a }
}

/// Per-facet history.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CusatisHistory {
    /// Largest normal strain so far.
    pub eps_n_max: f64,
    /// Largest tangential strain so far.
    pub eps_t_max: f64,
    /// Work density ∫σ·dε, MPa.
    pub work: f64,
}

/// Per-facet multipliers of the law's properties (1 where no field is given).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Multipliers {
    /// On E_0 (and so E_T).
    pub e0: Option<Vec<f64>>,
    /// On σ_t.
    pub sigma_t: Option<Vec<f64>>,
    /// On σ_s.
    pub sigma_s: Option<Vec<f64>>,
    /// On σ_c0.
    pub sigma_c0: Option<Vec<f64>>,
}

/// The law: parameters plus optional per-facet multipliers (internal facet order), with the
/// constants the hot loop derives from them computed once (the fields are private so that
/// the two cannot drift apart; read them with [`Cusatis::params`] and [`Cusatis::multipliers`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Cusatis {
    p: CusatisParams,
    mult: Multipliers,
    /// The facet-local values when no multiplier is given (every facet shares them).
    base: Local,
    /// True when no multiplier is given.
    uniform: bool,
    /// Facets that stay elastic (internal order): the coarse regions of a zoned model.
    elastic: Option<Vec<bool>>,
    sqrt_a: f64,
    inv_a: f64,
}

/// Facet-local values of the parameters that multipliers can change, and their derived
/// constants.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Local {
    e0: f64,
    inv_e0: f64,
    et: f64,
    sigma_t: f64,
    sigma_s: f64,
    sigma_c0: f64,
    /// σ_t/σ_s (for edges shorter than χℓ_t).
    inv_r: f64,
}

#[inline]
fn pick(v: &Option<Vec<f64>>, f: usize) -> f64 {
    v.as_ref().map_or(1.0, |m| m[f])
}

impl Local {
    fn new(p: &CusatisParams, m_e0: f64, m_t: f64, m_s: f64, m_c0: f64) -> Self {
        let e0 = p.e0 * m_e0;
        let sigma_t = p.sigma_t * m_t;
        let sigma_s = p.r_st * p.sigma_t * m_s * m_t;
        Local {
            e0,
            inv_e0: 1.0 / e0,
            et: p.alpha * e0,
            sigma_t,
            sigma_s,
            sigma_c0: p.sigma_c0 * m_c0,
            inv_r: sigma_t / sigma_s,
        }
    }
}

impl Cusatis {
    /// A law without multipliers.
    pub fn new(p: CusatisParams) -> Self {
        Self::with_multipliers(p, Multipliers::default())
    }

    /// A law with per-facet multipliers (internal facet order).
    pub fn with_multipliers(p: CusatisParams, mult: Multipliers) -> Self {
        let uniform = mult.e0.is_none()
            && mult.sigma_t.is_none()
            && mult.sigma_s.is_none()
            && mult.sigma_c0.is_none();
        Self {
            base: Local::new(&p, 1.0, 1.0, 1.0, 1.0),
            uniform,
            elastic: None,
            sqrt_a: p.alpha.sqrt(),
            inv_a: 1.0 / p.alpha,
            p,
            mult,
        }
    }

    /// The law with the facets of `mask` (internal order, `true`: elastic) kept elastic:
    /// σ = σ_old + (E_0, E_T, E_T) Δε on them, the full law elsewhere.
    pub fn with_elastic_facets(mut self, mask: Vec<bool>) -> Self {
        self.elastic = Some(mask);
        self
    }

    /// The parameters.
    pub fn params(&self) -> &CusatisParams {
        &self.p
    }

    /// The per-facet multipliers.
    pub fn multipliers(&self) -> &Multipliers {
        &self.mult
    }

    #[inline(always)]
    fn local(&self, f: usize) -> Local {
        if self.uniform {
            self.base
        } else {
            Local::new(
                &self.p,
                pick(&self.mult.e0, f),
                pick(&self.mult.sigma_t, f),
                pick(&self.mult.sigma_s, f),
                pick(&self.mult.sigma_c0, f),
            )
        }
    }

    /// Tensile strength of an edge of length ℓ with the snap-back guard, and σ_t/σ_s for it:
    /// for ℓ ≥ χℓ_t the strength is lowered to σ_t√(χℓ_t/ℓ) so that the energy dissipated
    /// per unit area stays G_t = ℓ_t σ_t²/(2E_0) (with [`Self::tensile_softening_modulus`]).
    #[inline]
    fn tensile_strength(&self, l: &Local, length: f64) -> (f64, f64) {
        let lt = self.p.lt;
        if length < CHI * lt {
            (l.sigma_t, l.inv_r)
        } else {
            let st = l.sigma_t * (CHI * lt / length).sqrt();
            (st, st / l.sigma_s)
        }
    }

    /// The strength σ_0(ω) of the facet in the direction of the strains (ε_N, ε_T² = `et2`,
    /// effective ε = `eff`): with sin ω = ε_N/ε, cos ω = √α ε_T/ε, multiplied through by ε,
    /// σ_0 = 2σ_t ε / (ε_N + √(ε_N² + 4α² ε_T²/r²)) (no trigonometry, one root).
    #[inline(always)]
    fn strength_at(&self, l: &Local, length: f64, en: f64, et2: f64, eff: f64) -> f64 {
        let a = self.p.alpha;
        let (st, inv_r) = self.tensile_strength(l, length);
        2.0 * st * eff / (en + (en * en + 4.0 * a * a * inv_r * inv_r * et2).sqrt())
    }

    /// Tensile softening modulus H_t of an edge of length ℓ: 2E_0/(ℓ_t/ℓ − 1), held at its
    /// value for ℓ = χℓ_t on longer edges (the snap-back guard of [`Self::tensile_strength`]).
    #[inline]
    fn tensile_softening_modulus(&self, e0: f64, length: f64) -> f64 {
        let lt = self.p.lt;
        if length < CHI * lt {
            2.0 * e0 / (lt / length - 1.0)
        } else {
            2.0 * e0 / (1.0 / CHI - 1.0)
        }
    }

    /// Strength locus σ_0(ω) (singularity-free form).
    pub fn sigma0(&self, sigma_t: f64, sigma_s: f64, omega: f64) -> f64 {
        let (s, c) = omega.sin_cos();
        let r = sigma_s / sigma_t;
        2.0 * sigma_t / (s + (s * s + 4.0 * self.p.alpha * c * c / (r * r)).sqrt())
    }

    /// The compressive boundary σ_bc(ε_DV, r_DV) > 0 of facet `facet` (§8.4).
    pub fn compressive_boundary(&self, facet: usize, eps_n: f64, eps_v: f64) -> f64 {
        self.boundary_c(&self.local(facet), eps_n, eps_v)
    }

    fn boundary_c(&self, l: &Local, eps_n: f64, eps_v: f64) -> f64 {
        let p = &self.p;
        let ec0 = l.sigma_c0 / l.e0;
        let ec1 = p.kc0 * ec0;
        let ev0 = p.kc3 * ec0;
        let ed = eps_n - eps_v;
        let edv = eps_v + p.beta * ed;
        let rdv = if eps_v <= 0.0 {
            -ed.abs() / (eps_v - ev0)
        } else {
            ed.abs() / ev0
        };
        let (hc0, hc1) = (p.hc0 * l.e0, p.hc1 * l.e0);
        let hc = (hc0 - hc1) / (1.0 + p.kc2 * (rdv - p.kc1).max(0.0)) + hc1;
        let sc1 = l.sigma_c0 + (ec1 - ec0) * hc;
        let x = -edv;
        if x <= ec0 {
            l.sigma_c0
        } else if x <= ec1 {
            l.sigma_c0 + (x - ec0) * hc
        } else {
            sc1 * ((x - ec1) * hc / sc1).exp()
        }
    }

    /// The shear boundary σ_bs(σ_N) for σ_N ≤ 0 with cohesion σ_s' (§8.5).
    pub fn shear_boundary(&self, sigma_s: f64, sigma_n: f64) -> f64 {
        let p = &self.p;
        sigma_s + (p.mu0 - p.muinf) * p.sigma_n0
            - p.muinf * sigma_n
            - (p.mu0 - p.muinf) * p.sigma_n0 * (sigma_n / p.sigma_n0).exp()
    }

    #[inline]
    fn rate_factor(&self, input: &FacetInput) -> f64 {
        if !self.p.rate_effect || input.dt <= 0.0 {
            return 1.0;
        }
        let a = self.p.alpha;
        let e = input.eps;
        let o = input.eps_old;
        let en = (e[0] * e[0] + a * (e[1] * e[1] + e[2] * e[2])).sqrt();
        let eo = (o[0] * o[0] + a * (o[1] * o[1] + o[2] * o[2])).sqrt();
        let x = input.length * (en - eo).abs() / (self.p.rate_c0 * input.dt);
        1.0 + self.p.rate_c1 * x.asinh()
    }

    /// Crack opening (w_N, w_M, w_L), mm, of a facet in tension: ℓ(ε − σ/E) per component;
    /// zero for a closed facet (ε_N ≤ 0).
    /// The softened tensile boundary σ_bt for a facet past its strength: σ_0 (times the rate
    /// factor) decaying exponentially in the excess of the largest effective strain, with
    /// the softening modulus of the facet's direction ω (§8.3).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn softened(
        &self,
        l: &Local,
        length: f64,
        eps_n: f64,
        eps_t: f64,
        excess: f64,
        s0: f64,
        fr: f64,
    ) -> f64 {
        let p = &self.p;
        let ht = self.tensile_softening_modulus(l.e0, length);
        let omega = atan2_first_quadrant(eps_n, self.sqrt_a * eps_t);
        let hs_a = p.rs * l.e0 * self.inv_a;
        let x = 2.0 * omega / std::f64::consts::PI;
        let xn = if p.nt == 1.0 { x } else { x.powf(p.nt) };
        let h0 = hs_a + (ht - hs_a) * xn;
        fr * s0 * (-h0 * excess / s0).exp()
    }

    /// The cohesion σ_s' in compression softened by the largest strains (r_s > 0, §8.5).
    #[inline]
    fn shear_softened(&self, l: &Local, ss0: f64, eps_n_max: f64, eps_t_max: f64) -> f64 {
        let p = &self.p;
        let a = p.alpha;
        let eps_max = (eps_n_max * eps_n_max + a * eps_t_max * eps_t_max).sqrt();
        let x = eps_max / self.sqrt_a - ss0 / l.et;
        if x > 0.0 {
            ss0 * (-(p.rs * l.e0) * x / ss0).exp()
        } else {
            ss0
        }
    }

    /// The shear stresses (σ_M, σ_L) = (t_M, t_L) brought back to the friction boundary
    /// σ_bs(σ_N) where the trial shear of norm √tn2 lies beyond it (§8.5).
    #[inline]
    fn friction(&self, ss: f64, sn: f64, tm: f64, tl: f64, tn2: f64) -> [f64; 3] {
        let sbs = self.shear_boundary(ss, sn).max(0.0);
        let tn = tn2.sqrt();
        if tn > sbs {
            let k = sbs / tn;
            [sn, k * tm, k * tl]
        } else {
            [sn, tm, tl]
        }
    }

    pub fn crack_opening(
        &self,
        facet: usize,
        length: f64,
        eps: [f64; 3],
        sigma: [f64; 3],
    ) -> [f64; 3] {
        if eps[0] <= 0.0 {
            return [0.0; 3];
        }
        let l = self.local(facet);
        [
            length * (eps[0] - sigma[0] / l.e0),
            length * (eps[1] - sigma[1] / l.et),
            length * (eps[2] - sigma[2] / l.et),
        ]
    }

    /// Tensile damage ω ∈ [0, 1) of a facet: the loss of secant stiffness of its tensile
    /// boundary at the largest strains it has reached, ω = 1 − σ_bt(ε_max)/(E_0 ε_max), in
    /// the direction of (ε_N,max, ε_T,max) and without the rate effect; 0 while ε_max has not
    /// passed the strain at the facet's strength σ_0/E_0 (so ω > 0 is "cracked"), for a
    /// facet never in tension and for an elastic facet.
    pub fn tensile_damage(&self, facet: usize, length: f64, h: &CusatisHistory) -> f64 {
        if self.elastic.as_ref().is_some_and(|m| m[facet]) || h.eps_n_max <= 0.0 {
            return 0.0;
        }
        let l = self.local(facet);
        let (en, et) = (h.eps_n_max, h.eps_t_max);
        let et2 = et * et;
        let eff = (en * en + self.p.alpha * et2).sqrt();
        let s0 = self.strength_at(&l, length, en, et2, eff);
        let excess = eff - s0 * l.inv_e0;
        if excess <= 0.0 {
            return 0.0;
        }
        let sbt = self.softened(&l, length, en, et, excess, s0, 1.0);
        (1.0 - sbt / (l.e0 * eff)).clamp(0.0, 1.0)
    }

    /// Energy dissipated so far per unit volume: the work minus the energy recovered by
    /// elastic unloading, ½(σ_N²/E_N + (σ_M² + σ_L²)/E_T) (E_N = E_d beyond the compressive
    /// yield stress).
    pub fn dissipated_density(&self, facet: usize, h: &CusatisHistory, sigma: [f64; 3]) -> f64 {
        let l = self.local(facet);
        let en = if -sigma[0] > l.sigma_c0 {
            self.p.ed * l.e0
        } else {
            l.e0
        };
        h.work
            - 0.5 * (sigma[0] * sigma[0] / en + (sigma[1] * sigma[1] + sigma[2] * sigma[2]) / l.et)
    }
}

impl Cusatis {
    /// [`Lanes::WIDTH`] facets at once: [`FacetLaw::stress`] lane by lane, bit for bit. Both
    /// branches (tension; compression and shear) are computed for the lanes that take them and
    /// selected without branches; the sub-branches that need a transcendental function
    /// (softening's exponential and power, the compressive boundary past σ_c0, friction,
    /// the rate effect, r_s > 0) run per lane, only in the lanes that take them, through
    /// the same functions as the scalar law (`lanes` says why the rest is exact).
    #[inline(always)]
    fn stress_lanes<V: Lanes>(
        &self,
        inp: &[FacetInput],
        h: &mut [CusatisHistory],
        out: &mut [[f64; 3]],
    ) {
        let p = &self.p;
        let a = p.alpha;
        // per-facet constants only where multipliers make them differ
        let locals: Option<[Local; MAX_WIDTH]> = (!self.uniform).then(|| {
            std::array::from_fn(|i| inp.get(i).map_or(self.base, |x| self.local(x.facet)))
        });
        let local = |i: usize| -> &Local { locals.as_ref().map_or(&self.base, |l| &l[i]) };
        let lane = |f: fn(&Local) -> f64| -> V {
            match &locals {
                None => V::splat(f(&self.base)),
                Some(l) => V::from_fn(|i| f(&l[i])),
            }
        };
        let get = |f: fn(&FacetInput) -> f64| V::from_fn(|i| f(&inp[i]));
        let (le0, linv_e0, let_) = (lane(|l| l.e0), lane(|l| l.inv_e0), lane(|l| l.et));
        let e0 = get(|x| x.eps[0]);
        let e1 = get(|x| x.eps[1]);
        let e2 = get(|x| x.eps[2]);
        let eo0 = get(|x| x.eps_old[0]);
        let eo1 = get(|x| x.eps_old[1]);
        let eo2 = get(|x| x.eps_old[2]);
        let so0 = get(|x| x.sigma_old[0]);
        let so1 = get(|x| x.sigma_old[1]);
        let so2 = get(|x| x.sigma_old[2]);
        let elastic = match &self.elastic {
            Some(mask) => V::mask_from_fn(|i| mask[inp[i].facet]),
            None => V::mask_from_fn(|_| false),
        };
        let hn_old = V::from_fn(|i| h[i].eps_n_max);
        let ht_old = V::from_fn(|i| h[i].eps_t_max);
        let zero = V::splat(0.0);

        let et2 = e1 * e1 + e2 * e2;
        let et_now = et2.sqrt();
        let hn = hn_old.max(e0);
        let ht = ht_old.max(et_now);
        let failed = get(|x| x.eps_v).gt(V::splat(EPS_V_FAIL));
        let live = V::and_not(V::and_not(V::all(), elastic), failed);
        let tension = e0.gt(zero);
        let fr = if p.rate_effect {
            V::from_fn(|i| self.rate_factor(&inp[i]))
        } else {
            V::splat(1.0)
        };

        let mut s_t = [zero; 3];
        if V::bits(V::and(live, tension)) != 0 {
            let length = get(|x| x.length);
            let eff = (e0 * e0 + V::splat(a) * et2).sqrt();
            let eff_old = (eo0 * eo0 + V::splat(a) * (eo1 * eo1 + eo2 * eo2)).sqrt();
            // tensile_strength, lane by lane
            let short = length.lt(V::splat(CHI * p.lt));
            let lst = lane(|l| l.sigma_t);
            let st_long = lst * (V::splat(CHI * p.lt) / length).sqrt();
            let st = V::select(short, lst, st_long);
            let inv_r = V::select(short, lane(|l| l.inv_r), st_long / lane(|l| l.sigma_s));
            let s0 = V::splat(2.0) * st * eff
                / (e0 + (e0 * e0 + V::splat(4.0 * a * a) * inv_r * inv_r * et2).sqrt());
            let eps0 = s0 * linv_e0;
            let eps_max = (hn * hn + V::splat(a) * ht * ht).sqrt();
            let excess = eps_max - fr * eps0;
            let mut sbt = fr * s0;
            let soft = V::bits(V::and(V::and(live, tension), excess.gt(zero)));
            if soft != 0 {
                let mut b = sbt.to_array();
                let (e0a, eta, exa, s0a, fra) = (
                    e0.to_array(),
                    et_now.to_array(),
                    excess.to_array(),
                    s0.to_array(),
                    fr.to_array(),
                );
                for i in 0..V::WIDTH {
                    if soft >> i & 1 == 1 {
                        b[i] = self.softened(
                            local(i),
                            inp[i].length,
                            e0a[i],
                            eta[i],
                            exa[i],
                            s0a[i],
                            fra[i],
                        );
                    }
                }
                sbt = V::from_array(b);
            }
            if p.kt > 0.0 {
                sbt = V::select(
                    eff.le(V::splat(p.kt) * (eps_max - sbt * linv_e0)),
                    zero,
                    sbt,
                );
            }
            let sn_old = so0.max(zero);
            let s_eff_old = (sn_old * sn_old + (so1 * so1 + so2 * so2) * self.inv_a).sqrt();
            let s_eff = (s_eff_old + le0 * (eff - eff_old)).max(zero).min(sbt);
            let k = s_eff / eff;
            s_t = [k * e0, V::splat(a) * k * e1, V::splat(a) * k * e2];
        }

        let mut s_c = [zero; 3];
        let compression = V::and_not(live, tension);
        if V::bits(compression) != 0 {
            let lsc0 = lane(|l| l.sigma_c0);
            let enc = V::select((zero - so0).le(lsc0), le0, V::splat(p.ed) * le0);
            let trial = (so0 + enc * (e0 - eo0)).min(zero);
            let mut sn = trial;
            let crushed = V::bits(V::and(compression, trial.lt(zero - lsc0)));
            if crushed != 0 {
                let (mut v, e0a) = (trial.to_array(), e0.to_array());
                for i in 0..V::WIDTH {
                    if crushed >> i & 1 == 1 {
                        v[i] = v[i].max(-self.boundary_c(local(i), e0a[i], inp[i].eps_v));
                    }
                }
                sn = V::from_array(v);
            }
            let ss0 = fr * lane(|l| l.sigma_s);
            let mut ss = ss0;
            if p.rs > 0.0 {
                let (s0a, hna, hta) = (ss0.to_array(), hn.to_array(), ht.to_array());
                ss = V::from_fn(|i| self.shear_softened(local(i), s0a[i], hna[i], hta[i]));
            }
            let tm = so1 + let_ * (e1 - eo1);
            let tl = so2 + let_ * (e2 - eo2);
            let tn2 = tm * tm + tl * tl;
            s_c = [sn, tm, tl];
            let sliding = V::bits(V::and(compression, tn2.gt(ss * ss)));
            if sliding != 0 {
                let (ssa, sna, tma, tla, tna) = (
                    ss.to_array(),
                    sn.to_array(),
                    tm.to_array(),
                    tl.to_array(),
                    tn2.to_array(),
                );
                let mut c = [sna, tma, tla];
                for i in 0..V::WIDTH {
                    if sliding >> i & 1 == 1 {
                        let r = self.friction(ssa[i], sna[i], tma[i], tla[i], tna[i]);
                        for (cc, v) in c.iter_mut().zip(r) {
                            cc[i] = v;
                        }
                    }
                }
                s_c = c.map(V::from_array);
            }
        }

        let s_el = [
            so0 + le0 * (e0 - eo0),
            so1 + let_ * (e1 - eo1),
            so2 + let_ * (e2 - eo2),
        ];
        let sigma: [V; 3] = std::array::from_fn(|c| {
            let law = V::select(failed, zero, V::select(tension, s_t[c], s_c[c]));
            V::select(elastic, s_el[c], law)
        });
        let dw = V::splat(0.5)
            * ((so0 + sigma[0]) * (e0 - eo0)
                + (so1 + sigma[1]) * (e1 - eo1)
                + (so2 + sigma[2]) * (e2 - eo2));
        let hn = V::select(elastic, hn_old, hn).to_array();
        let ht = V::select(elastic, ht_old, ht).to_array();
        let dw = dw.to_array();
        let sigma = sigma.map(V::to_array);
        for i in 0..V::WIDTH {
            h[i].eps_n_max = hn[i];
            h[i].eps_t_max = ht[i];
            h[i].work += dw[i];
            out[i] = [sigma[0][i], sigma[1][i], sigma[2][i]];
        }
    }
}

impl FacetLaw for Cusatis {
    type History = CusatisHistory;
    const USES_VOLUMETRIC_STRAIN: bool = true;
    const HAS_LANES: bool = true;

    fn name(&self) -> &'static str {
        "cusatis"
    }

    #[inline(always)]
    fn stress_block<V: Lanes>(
        &self,
        inputs: &[FacetInput],
        h: &mut [CusatisHistory],
        out: &mut [[f64; 3]],
    ) {
        let n = inputs.len() / V::WIDTH * V::WIDTH;
        for ((iv, hv), ov) in inputs[..n]
            .chunks_exact(V::WIDTH)
            .zip(h[..n].chunks_exact_mut(V::WIDTH))
            .zip(out[..n].chunks_exact_mut(V::WIDTH))
        {
            self.stress_lanes::<V>(iv, hv, ov);
        }
        let (inputs, h, out) = (&inputs[n..], &mut h[n..], &mut out[n..]);
        if V::Narrow::WIDTH < V::WIDTH {
            self.stress_block::<V::Narrow>(inputs, h, out);
        } else {
            for ((i, hk), o) in inputs.iter().zip(h).zip(out) {
                *o = self.stress(i, hk);
            }
        }
    }

    #[inline]
    fn stress(&self, input: &FacetInput, h: &mut CusatisHistory) -> [f64; 3] {
        let p = &self.p;
        let l = self.local(input.facet);
        let a = p.alpha;
        let e = input.eps;
        let eo = input.eps_old;
        let so = input.sigma_old;
        if let Some(mask) = &self.elastic
            && mask[input.facet]
        {
            let sigma = [
                so[0] + l.e0 * (e[0] - eo[0]),
                so[1] + l.et * (e[1] - eo[1]),
                so[2] + l.et * (e[2] - eo[2]),
            ];
            h.work += 0.5
                * ((so[0] + sigma[0]) * (e[0] - eo[0])
                    + (so[1] + sigma[1]) * (e[1] - eo[1])
                    + (so[2] + sigma[2]) * (e[2] - eo[2]));
            return sigma;
        }
        let et2 = e[1] * e[1] + e[2] * e[2];
        let et_now = et2.sqrt();
        h.eps_n_max = h.eps_n_max.max(e[0]);
        h.eps_t_max = h.eps_t_max.max(et_now);
        let sigma = if input.eps_v > EPS_V_FAIL {
            [0.0; 3]
        } else if e[0] > 0.0 {
            // Fracture and cohesion (§8.3). The hot path of the whole solver: written with as
            // few square roots and divisions as the law allows (docs/BENCHMARK-RECORDS.md).
            let fr = self.rate_factor(input);
            let eff = (e[0] * e[0] + a * et2).sqrt();
            let eff_old = (eo[0] * eo[0] + a * (eo[1] * eo[1] + eo[2] * eo[2])).sqrt();
            let s0 = self.strength_at(&l, input.length, e[0], et2, eff);
            let eps0 = s0 * l.inv_e0;
            let eps_max = (h.eps_n_max * h.eps_n_max + a * h.eps_t_max * h.eps_t_max).sqrt();
            let excess = eps_max - fr * eps0;
            let mut sbt = if excess > 0.0 {
                self.softened(&l, input.length, e[0], et_now, excess, s0, fr)
            } else {
                fr * s0
            };
            if p.kt > 0.0 && eff <= p.kt * (eps_max - sbt * l.inv_e0) {
                sbt = 0.0;
            }
            // A compressive σ_N of the previous step carries no tensile effective stress.
            let sn_old = so[0].max(0.0);
            let s_eff_old = (sn_old * sn_old + (so[1] * so[1] + so[2] * so[2]) * self.inv_a).sqrt();
            let s_eff = (s_eff_old + l.e0 * (eff - eff_old)).max(0.0).min(sbt);
            let k = s_eff / eff;
            [k * e[0], a * k * e[1], a * k * e[2]]
        } else {
            // Pore collapse, hardening, densification (§8.4). The boundary σ_bc is never
            // below σ_c0 (H_c ≥ 0), so it is only evaluated when the trial stress passes −σ_c0.
            let enc = if -so[0] <= l.sigma_c0 {
                l.e0
            } else {
                p.ed * l.e0
            };
            let trial = (so[0] + enc * (e[0] - eo[0])).min(0.0);
            let sn = if trial < -l.sigma_c0 {
                trial.max(-self.boundary_c(&l, e[0], input.eps_v))
            } else {
                trial
            };
            // Cohesion + friction (§8.5), with the new σ_N. σ_bs(σ_N) ≥ σ_s' for σ_N ≤ 0,
            // so the boundary is only evaluated when the trial shear exceeds the cohesion.
            let fr = self.rate_factor(input);
            let ss0 = fr * l.sigma_s;
            let ss = if p.rs > 0.0 {
                self.shear_softened(&l, ss0, h.eps_n_max, h.eps_t_max)
            } else {
                ss0
            };
            let tm = so[1] + l.et * (e[1] - eo[1]);
            let tl = so[2] + l.et * (e[2] - eo[2]);
            let tn2 = tm * tm + tl * tl;
            if tn2 <= ss * ss {
                [sn, tm, tl]
            } else {
                self.friction(ss, sn, tm, tl, tn2)
            }
        };
        h.work += 0.5
            * ((so[0] + sigma[0]) * (e[0] - eo[0])
                + (so[1] + sigma[1]) * (e[1] - eo[1])
                + (so[2] + sigma[2]) * (e[2] - eo[2]));
        sigma
    }

    fn max_stiffness(&self, facet: usize) -> (f64, f64) {
        let l = self.local(facet);
        (l.e0 * self.p.ed.max(1.0), l.et)
    }

    fn watches_strength(&self) -> bool {
        self.elastic.is_some()
    }

    /// Tension and shear (σ_N ≥ 0): σ_0(ω) in the direction of the elastic strain, in closed
    /// form (σ_N + √(σ_N² + 4 σ_T²/r²)) / (2σ_t), 1 on the boundary, σ_N/σ_t in pure tension
    /// and σ_T/σ_s in pure shear. Compression (σ_N < 0): the larger of σ_T over the frictional
    /// boundary σ_bs(σ_N) and −σ_N/σ_c0. Rate effects are left out (the static strength).
    fn elastic_strength_ratio(&self, facet: usize, sigma: [f64; 3], length: f64) -> Option<f64> {
        if !self.elastic.as_ref().is_some_and(|m| m[facet]) {
            return None;
        }
        let l = self.local(facet);
        let st2 = sigma[1] * sigma[1] + sigma[2] * sigma[2];
        Some(if sigma[0] >= 0.0 {
            let (st, inv_r) = self.tensile_strength(&l, length);
            (sigma[0] + (sigma[0] * sigma[0] + 4.0 * st2 * inv_r * inv_r).sqrt()) / (2.0 * st)
        } else {
            let sbs = self
                .shear_boundary(l.sigma_s, sigma[0])
                .max(f64::MIN_POSITIVE);
            (st2.sqrt() / sbs).max(-sigma[0] / l.sigma_c0)
        })
    }
}

/// The property names a `.tess` material field may carry, and what they scale.
pub const PROPERTY_NAMES: &str = "E0|modulus|elastic_modulus (E_0), sigma_t|tensile_strength (σ_t and, with it, σ_s), sigma_s|shear_strength (σ_s), sigma_c0|compressive_yield|compressive_strength (σ_c0)";

impl Cusatis {
    /// The law with the per-facet multipliers of the tessellation's material fields (in the
    /// model's internal facet order). Returns the names of fields the law does not use.
    pub fn with_fields(
        p: CusatisParams,
        materials: &[ldpm_formats::tessellation::MaterialField],
        model: &crate::model::Model,
    ) -> (Self, Vec<String>) {
        let mut mult = Multipliers::default();
        let mut unused = Vec::new();
        for m in materials {
            let v: Vec<f64> = model
                .file_facet
                .iter()
                .map(|&f| m.multipliers[f as usize])
                .collect();
            match m.property.as_str() {
                "E0" | "modulus" | "elastic_modulus" => mult.e0 = Some(v),
                "sigma_t" | "tensile_strength" => mult.sigma_t = Some(v),
                "sigma_s" | "shear_strength" => mult.sigma_s = Some(v),
                "sigma_c0" | "compressive_yield" | "compressive_strength" => {
                    mult.sigma_c0 = Some(v)
                }
                other => unused.push(other.to_string()),
            }
        }
        (Self::with_multipliers(p, mult), unused)
    }
}

#[cfg(test)]
mod tests {
    use super::atan2_first_quadrant;

    /// Within 4 ulp of π/2 of `f64::atan2` over the whole first quadrant, exact at the
    /// axes, π/4 on the diagonal, and monotonic in the angle.
    #[test]
    fn fast_atan2_matches_std_over_the_first_quadrant() {
        let ulp = f64::EPSILON * std::f64::consts::FRAC_PI_2;
        let mut worst = 0.0f64;
        let mut prev = -1.0;
        let n = 200_000;
        for k in 0..=n {
            // Angles from 0 to π/2 (y > 0 except k = 0, handled below).
            let w = std::f64::consts::FRAC_PI_2 * k as f64 / n as f64;
            let (y, x) = (w.sin() * 3.7, w.cos() * 3.7);
            if y <= 0.0 {
                continue;
            }
            let a = atan2_first_quadrant(y, x);
            worst = worst.max((a - y.atan2(x)).abs());
            assert!(a >= prev, "not monotonic at k = {k}: {a} < {prev}");
            prev = a;
        }
        assert!(
            worst <= 4.0 * ulp,
            "worst error {worst:e} (4 ulp = {:e})",
            4.0 * ulp
        );
        // Scale-free, the axes and the diagonal.
        assert_eq!(atan2_first_quadrant(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert!((atan2_first_quadrant(2.0, 2.0) - std::f64::consts::FRAC_PI_4).abs() <= ulp);
        assert_eq!(atan2_first_quadrant(1e-300, 1.0), 1e-300);
        assert_eq!(
            atan2_first_quadrant(1.0, 1e-300),
            std::f64::consts::FRAC_PI_2
        );
        assert_eq!(
            atan2_first_quadrant(3e-7, 5e-3),
            atan2_first_quadrant(3e-1, 5e3)
        );
        // Random ratios over many decades.
        let mut z = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..100_000 {
            z = ldpm_formats::seed::splitmix64(z);
            let y = 10f64.powf((z >> 11) as f64 / (1u64 << 53) as f64 * 16.0 - 8.0);
            z = ldpm_formats::seed::splitmix64(z);
            let x = 10f64.powf((z >> 11) as f64 / (1u64 << 53) as f64 * 16.0 - 8.0);
            let d = (atan2_first_quadrant(y, x) - y.atan2(x)).abs();
            assert!(d <= 4.0 * ulp, "y = {y:e}, x = {x:e}: error {d:e}");
        }
    }
}
