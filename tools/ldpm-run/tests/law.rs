//! The Cusatis facet law on prescribed strain paths (ldpm-reference.md §8, §14): analytic
//! peaks, fracture energy, hardening, friction boundary, unloading.

use ldpm_run::law::FacetInput;
use ldpm_run::law::FacetLaw;
use ldpm_run::law::cusatis::{Cusatis, CusatisHistory, CusatisParams};

/// The seed's Table 2 strengths with the [P2] §3 compression/friction set.
fn params() -> CusatisParams {
    CusatisParams {
        e0: 60000.0,
        alpha: 0.25,
        sigma_t: 2.54,
        lt: 200.0,
        r_st: 1.85,
        nt: 1.0,
        sigma_c0: 150.0,
        hc0: 0.4,
        hc1: 0.1,
        kc0: 2.0,
        kc1: 1.0,
        kc2: 5.0,
        kc3: 0.1,
        mu0: 0.2,
        muinf: 0.0,
        sigma_n0: 600.0,
        ed: 1.0,
        beta: 0.0,
        kt: 0.0,
        rs: 0.0,
        rate_effect: false,
        rate_c0: 1.0,
        rate_c1: 0.0,
    }
}

/// Drives one facet along a path of (strain, volumetric strain); returns the stresses and
/// the work per unit area ℓ∫σ·dε.
struct Facet {
    law: Cusatis,
    h: CusatisHistory,
    eps: [f64; 3],
    sigma: [f64; 3],
    length: f64,
    work_area: f64,
}

impl Facet {
    fn new(p: CusatisParams, length: f64) -> Self {
        Self {
            law: Cusatis::new(p),
            h: CusatisHistory::default(),
            eps: [0.0; 3],
            sigma: [0.0; 3],
            length,
            work_area: 0.0,
        }
    }

    fn to(&mut self, eps: [f64; 3], eps_v: f64) -> [f64; 3] {
        let inp = FacetInput {
            facet: 0,
            eps,
            eps_old: self.eps,
            sigma_old: self.sigma,
            eps_v,
            length: self.length,
            dt: 1e-7,
        };
        let s = self.law.stress(&inp, &mut self.h);
        for k in 0..3 {
            self.work_area += self.length * 0.5 * (s[k] + self.sigma[k]) * (eps[k] - self.eps[k]);
        }
        self.eps = eps;
        self.sigma = s;
        s
    }

    /// Linear path to `target` in `n` increments; returns the largest |component k| seen.
    fn path(
        &mut self,
        target: [f64; 3],
        eps_v: impl Fn([f64; 3]) -> f64,
        n: usize,
        k: usize,
    ) -> f64 {
        let start = self.eps;
        let mut peak: f64 = 0.0;
        for i in 1..=n {
            let t = i as f64 / n as f64;
            let e = [0, 1, 2].map(|c| start[c] + t * (target[c] - start[c]));
            let s = self.to(e, eps_v(e));
            peak = peak.max(s[k].abs());
        }
        peak
    }
}

fn g_t(p: &CusatisParams) -> f64 {
    p.lt * p.sigma_t * p.sigma_t / (2.0 * p.e0)
}

#[test]
fn monotonic_tension_peaks_at_sigma_t_and_dissipates_g_t() {
    let p = params();
    for length in [3.0, 8.0, 15.0] {
        let mut f = Facet::new(p, length);
        let peak = f.path([0.02, 0.0, 0.0], |_| 0.0, 200_000, 0);
        assert!(
            (peak / p.sigma_t - 1.0).abs() < 1e-3,
            "ℓ = {length}: peak {peak}"
        );
        assert!(
            f.sigma[0] < 1e-6 * p.sigma_t,
            "fully softened: {}",
            f.sigma[0]
        );
        // ℓσ_t²(1/(2E_0) + 1/H_t) = G_t
        let ht = 2.0 * p.e0 / (p.lt / length - 1.0);
        let want = length * p.sigma_t * p.sigma_t * (0.5 / p.e0 + 1.0 / ht);
        assert!((want / g_t(&p) - 1.0).abs() < 1e-12);
        assert!(
            (f.work_area / want - 1.0).abs() < 5e-3,
            "ℓ = {length}: {} vs {want}",
            f.work_area
        );
        let d = f.law.dissipated_density(0, &f.h, f.sigma) * length;
        assert!((d / want - 1.0).abs() < 5e-3, "dissipated {d} vs {want}");
    }
}

#[test]
fn tensile_damage_is_the_secant_loss_on_the_boundary_and_keeps_its_history() {
    // the snapshots' `damage`: 0 up to the strength, then 1 − σ/(E_0 ε) on the softening
    // branch of monotonic tension, towards 1; it does not heal when the facet unloads
    let p = params();
    let mut f = Facet::new(p, 8.0);
    let eps_t = p.sigma_t / p.e0;
    let mut last = 0.0;
    for i in 1..=4000 {
        let e = 40.0 * eps_t * i as f64 / 4000.0;
        let s = f.to([e, 0.0, 0.0], 0.0);
        let w = f.law.tensile_damage(0, f.length, &f.h);
        if e < 0.999 * eps_t {
            assert_eq!(w, 0.0, "ε = {e}: damage {w} before the strength");
        } else if e > 1.01 * eps_t {
            let secant = 1.0 - s[0] / (p.e0 * e);
            assert!((w - secant).abs() < 1e-9, "ε = {e}: {w} against {secant}");
        }
        assert!(w >= last && w < 1.0, "ε = {e}: {w} after {last}");
        last = w;
    }
    assert!(last > 0.99, "fully softened: {last}");
    let before = f.law.tensile_damage(0, f.length, &f.h);
    f.path([0.5 * eps_t, 0.0, 0.0], |_| 0.0, 100, 0);
    assert_eq!(f.law.tensile_damage(0, f.length, &f.h), before);
    // a facet only ever compressed is undamaged
    let mut c = Facet::new(p, 8.0);
    c.path([-5.0 * eps_t, 0.0, 0.0], |_| 0.0, 100, 0);
    assert_eq!(c.law.tensile_damage(0, c.length, &c.h), 0.0);
}

#[test]
fn edges_longer_than_lt_keep_g_t() {
    // Snap-back guard: for ℓ ≥ χℓ_t the strength is lowered so the dissipated energy stays G_t.
    let p = params();
    for length in [250.0, 400.0] {
        let mut f = Facet::new(p, length);
        let peak = f.path([0.02, 0.0, 0.0], |_| 0.0, 400_000, 0);
        assert!(peak < p.sigma_t, "lowered strength {peak}");
        assert!(
            (f.work_area / g_t(&p) - 1.0).abs() < 1e-2,
            "ℓ = {length}: {} vs {}",
            f.work_area,
            g_t(&p)
        );
    }
}

#[test]
fn cyclic_tension_unloads_with_e0_to_zero_stress_and_reloads_to_the_boundary() {
    // §8.3: σ_eff = min(max(σ_eff,old + E_0 Δε, 0), σ_bt): unloading and reloading with the
    // elastic slope E_0 in effective stress, clamped at zero; σ_bt only changes with ε_max.
    let p = params();
    let mut f = Facet::new(p, 5.0);
    f.path([3e-4, 0.0, 0.0], |_| 0.0, 3000, 0); // past the peak (ε_0 ≈ 4.2e-5)
    let (e1, s1) = (f.eps[0], f.sigma[0]);
    assert!(s1 > 0.0 && s1 < p.sigma_t);
    // Partial unloading: slope E_0.
    let de = 0.5 * s1 / p.e0;
    for i in 1..=10 {
        let e = e1 - de * i as f64 / 10.0;
        let s = f.to([e, 0.0, 0.0], 0.0);
        assert!(
            (s[0] - (s1 - p.e0 * (e1 - e))).abs() < 1e-9,
            "unloading at {e}: {s:?}"
        );
    }
    // Reloading back to e1 returns to s1 (no further damage) …
    f.path([e1, 0.0, 0.0], |_| 0.0, 10, 0);
    assert!((f.sigma[0] - s1).abs() < 1e-9, "{} vs {s1}", f.sigma[0]);
    // … full unloading reaches zero stress with the crack still open …
    f.path([0.5 * e1, 0.0, 0.0], |_| 0.0, 100, 0);
    assert_eq!(f.sigma[0], 0.0);
    let w = f.law.crack_opening(0, 5.0, f.eps, f.sigma);
    assert!((w[0] - 5.0 * 0.5 * e1).abs() < 1e-12, "crack opening {w:?}");
    // … and beyond e1 the boundary continues to soften.
    f.path([2.0 * e1, 0.0, 0.0], |_| 0.0, 2000, 0);
    assert!(f.sigma[0] < s1 && f.sigma[0] > 0.0);
}

#[test]
fn pure_shear_peaks_at_sigma_s() {
    let p = params();
    let ss = p.r_st * p.sigma_t;
    // Compression branch (ε_N = 0): cohesion σ_s, perfectly plastic with r_s = 0.
    let mut f = Facet::new(p, 5.0);
    let peak = f.path([0.0, 1e-3, 0.0], |_| 0.0, 20_000, 1);
    assert!((peak / ss - 1.0).abs() < 1e-3, "peak {peak} vs σ_s {ss}");
    assert!((f.sigma[1] / ss - 1.0).abs() < 1e-3);
    // Tension branch (ε_N → 0⁺, ω → 0): σ_0(0) = σ_s/√α in effective stress, σ_T = σ_s.
    let mut g = Facet::new(p, 5.0);
    let peak = g.path([1e-12, 1e-3, 0.0], |_| 0.0, 20_000, 1);
    assert!((peak / ss - 1.0).abs() < 2e-3, "peak {peak} vs σ_s {ss}");
    // With r_s = 0 the softening modulus H_0(ω = 0) = H_s/α is zero: shear is plastic …
    assert!((g.sigma[1] / ss - 1.0).abs() < 2e-3);
    // … and with r_s > 0 it softens.
    let mut q = p;
    q.rs = 0.5;
    let mut h = Facet::new(q, 5.0);
    h.path([1e-12, 1e-3, 0.0], |_| 0.0, 20_000, 1);
    assert!(h.sigma[1] < 0.8 * ss, "r_s = 0.5 softens: {}", h.sigma[1]);
}

#[test]
fn tension_with_shear_follows_the_strength_locus() {
    let p = params();
    for omega_deg in [15.0f64, 45.0, 75.0] {
        let w = omega_deg.to_radians();
        // proportional path with tan ω = ε_N / (√α ε_T)
        let (en, et) = (w.sin(), w.cos() / p.alpha.sqrt());
        let mut f = Facet::new(p, 5.0);
        let mut peak: f64 = 0.0;
        for i in 1..=40_000 {
            let t = 3e-4 * i as f64 / 40_000.0;
            let s = f.to([en * t, et * t, 0.0], 0.0);
            peak = peak.max((s[0] * s[0] + (s[1] * s[1] + s[2] * s[2]) / p.alpha).sqrt());
        }
        let s0 = f.law.sigma0(p.sigma_t, p.r_st * p.sigma_t, w);
        assert!(
            (peak / s0 - 1.0).abs() < 2e-3,
            "ω = {omega_deg}°: peak {peak} vs σ_0 {s0}"
        );
    }
}

#[test]
fn compression_yields_at_sigma_c0_and_follows_the_hardening_branch() {
    let p = params();
    let ec0 = p.sigma_c0 / p.e0;
    // Without volumetric strain (ε_V = 0, β = 0): ε_DV = 0, so the boundary stays σ_c0.
    let mut f = Facet::new(p, 5.0);
    f.path([-3.0 * ec0, 0.0, 0.0], |_| 0.0, 3000, 0);
    assert!((f.sigma[0] + p.sigma_c0).abs() < 1e-9, "{:?}", f.sigma);
    // Hydrostatic (ε_V = ε_N, r_DV = 0, H_c = H_c0): yield at σ_c0, then the linear branch.
    let mut g = Facet::new(p, 5.0);
    let mut seen_elastic = false;
    for i in 1..=4000 {
        let e = -1.8 * ec0 * i as f64 / 4000.0;
        let s = g.to([e, 0.0, 0.0], e)[0];
        let x = -e;
        let bound = if x <= ec0 {
            p.sigma_c0
        } else {
            p.sigma_c0 + (x - ec0) * p.hc0 * p.e0
        };
        if x < ec0 {
            // elastic until the yield stress
            assert!((s + p.e0 * x).abs() < 1e-6 * p.sigma_c0 || -s <= p.sigma_c0 + 1e-9);
            seen_elastic = true;
        } else {
            assert!(
                (-s - bound).abs() < 1e-6 * p.sigma_c0,
                "at -ε = {x}: {s} vs {bound}"
            );
        }
    }
    assert!(seen_elastic);
    // Exponential branch past ε_c1 = κ_c0 ε_c0.
    let e = -2.5 * ec0;
    let s = g.to([e, 0.0, 0.0], e)[0];
    let ec1 = p.kc0 * ec0;
    let hc = p.hc0 * p.e0;
    let sc1 = p.sigma_c0 + (ec1 - ec0) * hc;
    let want = sc1 * ((2.5 * ec0 - ec1) * hc / sc1).exp();
    assert!((-s / want - 1.0).abs() < 1e-9, "{s} vs {want}");
}

#[test]
fn compression_unloads_elastically() {
    let p = params();
    let ec0 = p.sigma_c0 / p.e0;
    let mut f = Facet::new(p, 5.0);
    f.path([-2.0 * ec0, 0.0, 0.0], |_| 0.0, 2000, 0);
    let (e1, s1) = (f.eps[0], f.sigma[0]);
    let s = f.to([e1 + 0.5 * ec0, 0.0, 0.0], 0.0)[0];
    assert!(
        (s - (s1 + p.e0 * 0.5 * ec0)).abs() < 1e-9,
        "elastic unloading: {s}"
    );
    // Unloading further (still ε_N ≤ 0) ends at zero stress, never tension.
    let s = f.to([e1 + 1.9 * ec0, 0.0, 0.0], 0.0)[0];
    assert!(f.eps[0] < 0.0);
    assert_eq!(s, 0.0, "no tension in the compression branch: {s}");
}

#[test]
fn shear_under_compression_never_exceeds_the_friction_boundary() {
    let p = params();
    for sn_target in [-5.0f64, -30.0, -100.0] {
        let mut f = Facet::new(p, 5.0);
        let en = sn_target / p.e0;
        f.path([en, 0.0, 0.0], |_| 0.0, 100, 0);
        let sn = f.sigma[0];
        assert!((sn - sn_target).abs() < 1e-9);
        let bound = f.law.shear_boundary(p.r_st * p.sigma_t, sn);
        // Monotonic shear, then cyclic.
        let mut worst: f64 = 0.0;
        for (target, n) in [(2e-3, 4000), (-2e-3, 8000), (2e-3, 8000)] {
            for i in 1..=n {
                let t = f.eps[1] + (target - f.eps[1]) / (n - i + 1) as f64;
                let s = f.to([en, t, 0.0], 0.0);
                worst = worst.max(s[1].abs() / bound);
            }
        }
        assert!(
            worst <= 1.0 + 1e-12,
            "σ_N = {sn}: |σ_T|/σ_bs reached {worst}"
        );
        assert!(worst > 0.999, "the boundary is reached: {worst}");
        // Friction grows with pressure: σ_bs(σ_N) = σ_s + μ_0 |σ_N| approximately for small |σ_N|.
        assert!(bound > p.r_st * p.sigma_t);
    }
    // Cyclic shear unloads with E_T.
    let mut f = Facet::new(p, 5.0);
    f.path([-1e-4, 2e-3, 0.0], |_| 0.0, 4000, 1);
    let s1 = f.sigma[1];
    let s = f.to([-1e-4, 2e-3 - 1e-5, 0.0], 0.0)[1];
    assert!((s - (s1 - p.alpha * p.e0 * 1e-5)).abs() < 1e-9);
}

/// Drives the facet through `cycles` sinusoids of ε_N about `mean` (with fixed shear strains)
/// in `n` increments each; returns the dissipated density at the end.
fn cycle(mean: f64, amp: f64, shear: f64, n: usize, cycles: usize) -> f64 {
    let mut f = Facet::new(params(), 5.0);
    for c in 0..cycles {
        for i in 0..n {
            let ph = 2.0 * std::f64::consts::PI * (c * n + i) as f64 / n as f64;
            let e = [mean + amp * ph.sin(), shear, 0.3 * shear];
            f.to(e, e[0] / 3.0);
        }
    }
    f.law.dissipated_density(0, &f.h, f.sigma)
}

#[test]
fn elastic_cycles_on_one_side_of_zero_dissipate_nothing() {
    // Far below the strengths (σ ≈ 0.1–0.6 MPa), on either side of ε_N = 0, coarse or fine.
    let e0 = params().e0;
    for (mean, amp, n) in [
        (2e-5, 1e-5, 4usize),
        (2e-5, 1e-5, 40),
        (-2e-5, 1e-5, 4),
        (-2e-5, 1e-5, 40),
    ] {
        let d = cycle(mean, amp, 3e-6, n, 1000);
        assert!(
            d.abs() < 1e-12 * e0 * amp * amp,
            "mean {mean}, n {n}: dissipated {d:e}"
        );
    }
}

/// The published law (ldpm-reference.md §8.3, as in the reference codes) takes the tensile
/// branch's effective strain increment from the norm of the stored strains, which still holds
/// the compressive ε_N of the step before: an elastic facet whose ε_N changes sign
/// is not exactly conservative. The energy it books per crossing is of either sign and far
/// below E_0 Δε² (Δε the step's strain increment); summed over a vibrating specimen it is
/// what `prepeak_dissipation.negative_Nmm` reports. This pins the size of the effect (and
/// fails if a change of the law removes or enlarges it; update docs/VALIDATION.md then).
#[test]
fn elastic_cycles_across_zero_normal_strain_book_a_small_energy_of_either_sign() {
    let e0 = params().e0;
    let (amp, cycles) = (1e-5, 1000);
    let mut signs = (0, 0);
    for (shear, n) in [(1e-6, 4usize), (0.0, 4), (3e-6, 4), (1e-6, 40)] {
        let d = cycle(0.1 * amp, amp, shear, n, cycles);
        let step = 2.0 * std::f64::consts::PI * amp / n as f64;
        let per_crossing = d / (2 * cycles) as f64;
        println!(
            "shear {shear:e}, n {n}: {per_crossing:+.3e} per crossing, E0 Δε² = {:.3e}",
            e0 * step * step
        );
        assert!(
            per_crossing.abs() < 0.05 * e0 * step * step,
            "shear {shear}, n {n}: {d:e}"
        );
        assert!(
            d.abs() > 1e-9 * e0 * amp * amp,
            "shear {shear}, n {n}: the crossing hysteresis is gone ({d:e})"
        );
        if d > 0.0 { signs.0 += 1 } else { signs.1 += 1 }
    }
    assert!(
        signs.0 > 0 && signs.1 > 0,
        "both signs expected, got {signs:?}"
    );
}

/// The docs table of the law's parameters is the one the code defines (`DOCS_UPDATE=1`
/// rewrites it in docs/ldpm-run.md).
#[test]
fn the_parameter_table_in_the_docs_is_the_code_s() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/ldpm-run.md");
    let doc = std::fs::read_to_string(&path).unwrap();
    let (open, close) = (
        "<!-- cusatis-params: generated, do not edit by hand -->\n",
        "<!-- /cusatis-params -->",
    );
    let a = doc.find(open).expect("opening marker") + open.len();
    let b = doc.find(close).expect("closing marker");
    let table = ldpm_run::law::cusatis::params_markdown();
    if std::env::var_os("DOCS_UPDATE").is_some() {
        std::fs::write(&path, format!("{}{table}{}", &doc[..a], &doc[b..])).unwrap();
        return;
    }
    assert_eq!(
        &doc[a..b],
        table,
        "docs/ldpm-run.md's parameter table differs from CUSATIS_PARAMS: DOCS_UPDATE=1 cargo test --release -p ldpm-run --test law"
    );
}

/// Every parameter of the table resolves from a lookup, defaults apply only to optional
/// ones, and each range is enforced with a message naming the key.
#[test]
fn the_parameter_table_drives_defaults_and_validation() {
    use ldpm_run::law::cusatis::{CUSATIS_PARAMS, Need, ParamError};
    let full = params();
    let get_full = |k: &str| {
        let v = serde_json::to_value(full).unwrap();
        v[k].as_f64()
    };
    let p = CusatisParams::resolve(full.e0, full.alpha, get_full, (false, 1.0, 0.0)).unwrap();
    assert_eq!(p, full);
    assert_eq!(CUSATIS_PARAMS.len(), 18);
    for spec in CUSATIS_PARAMS {
        let without = |k: &str| if k == spec.key { None } else { get_full(k) };
        let r = CusatisParams::resolve(full.e0, full.alpha, without, (false, 1.0, 0.0));
        match spec.need {
            Need::Required => assert_eq!(r.unwrap_err(), ParamError::Missing(spec.key)),
            Need::Default(d, _) => {
                let v = serde_json::to_value(r.unwrap()).unwrap();
                assert_eq!(v[spec.key].as_f64(), Some(d), "{}", spec.key);
            }
        }
        let bad = |k: &str| {
            if k == spec.key {
                Some(-1.0)
            } else {
                get_full(k)
            }
        };
        let e = CusatisParams::resolve(full.e0, full.alpha, bad, (false, 1.0, 0.0)).unwrap_err();
        assert!(
            e.to_string()
                .starts_with(&format!("material.{} = -1: must be", spec.key)),
            "{e}"
        );
    }
}

/// The strength check of a zoned run's elastic facets (`elastic_strength_ratio`) reads 1
/// exactly where the full law reaches its strength: at the largest effective stress of a
/// proportional strain path in tension and shear (ω = π/2, π/4, π/8 and pure shear), and at
/// the onset of compressive yield. The path's stress at that peak, fed to the check of a
/// facet held elastic, gives 1 within the path's resolution.
#[test]
fn the_elastic_strength_ratio_is_one_on_the_full_laws_boundary() {
    let p = params();
    let masked = Cusatis::new(p).with_elastic_facets(vec![true]);
    let length = 8.0;
    let a = p.alpha;
    for omega in [
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_4,
        std::f64::consts::FRAC_PI_8,
        0.0,
    ] {
        // strain direction: tan ω = ε_N / (√α ε_T)
        let (en, et) = (omega.sin(), omega.cos() / a.sqrt());
        let scale = 4e-4 / (en * en + a * et * et).sqrt();
        let mut f = Facet::new(p, length);
        let (mut best, mut at) = (0.0f64, [0.0; 3]);
        for i in 1..=20_000 {
            let t = scale * i as f64 / 20_000.0;
            let s = f.to([en * t, et * t, 0.0], 0.0);
            let eff = (s[0].max(0.0).powi(2) + (s[1] * s[1] + s[2] * s[2]) / a).sqrt();
            if eff > best {
                best = eff;
                at = s;
            }
        }
        let r = masked.elastic_strength_ratio(0, at, length).unwrap();
        assert!(
            (r - 1.0).abs() < 2e-3,
            "ω = {omega}: ratio {r} at the full law's peak {at:?}"
        );
        // below the peak on the same ray the ratio scales with the stress
        let half = masked
            .elastic_strength_ratio(0, at.map(|x| 0.5 * x), length)
            .unwrap();
        assert!(
            (half - 0.5 * r).abs() < 1e-12 * r.max(1.0) + 1e-12,
            "ω = {omega}: {half}"
        );
    }
    // compression: σ_N = −σ_c0 is the cap, whatever the (small) shear
    let r = masked
        .elastic_strength_ratio(0, [-p.sigma_c0, 0.1, 0.0], length)
        .unwrap();
    assert!((r - 1.0).abs() < 1e-12, "{r}");
    // a facet that runs the full law is not checked
    assert_eq!(
        Cusatis::new(p).elastic_strength_ratio(0, [1.0, 0.0, 0.0], length),
        None
    );
}
