//! The experiment around the solver, checked on cases with known answers: rollers and the
//! net mid-span deflection of an elastic beam against Timoshenko beam theory with the
//! lattice's own E and ν; CMOD under rigid motion, affine strain and pure compression; an
//! extensometer against the platen strain of frictionless platens.

mod common;

use ldpm_formats::tessellation::Tessellation;
use ldpm_run::config::RunConfig;
use ldpm_run::law::elastic::Elastic;
use ldpm_run::run::Setup;
use ldpm_run::solver::State;

const E0: f64 = 60000.0;

fn gauge(su: &Setup, s: &State<()>, name: &str) -> f64 {
    su.gauges
        .iter()
        .find(|g| g.name == name)
        .unwrap()
        .value(&s.u)
}

/// Uniaxial compression along z of an elastic prism between frictionless plates, the top
/// one displaced by `strain` × height over a ramp and held (damped); gauges: axial strain
/// over the middle third on the faces x±, lateral strain across x at mid-height, and a CMOD
/// clip gauge of 40 % of the length along x on the bottom face.
fn compression(tess: &Tessellation, size: [f64; 3], alpha: f64, strain: f64) -> (Setup, State<()>) {
    let [lx, ly, lz] = size;
    let d = strain * lz;
    let config = format!(
        r#"
[time]
t_end = 1.0

[damping]
mass = 2.0e4

[[plate]]
name = "bottom"
set = "z-"
axis = "z"
mode = "frictionless"

[[constraint]]
set = "z+"
dofs = ["uz"]
type = "displacement"
value = {v:e}
ramp = 2e-4

[[gauge]]
name = "axial"
direction = [0.0, 0.0, -1.0]
at = [[0.0, {yc}, {z2}], [{lx}, {yc}, {z2}]]
from = [[0.0, {yc}, {z1}], [{lx}, {yc}, {z1}]]
length = {gl}
radius = 7.0

[[gauge]]
name = "axial_y"
direction = [0.0, 0.0, -1.0]
at = [[{xc}, 0.0, {z2}], [{xc}, {ly}, {z2}]]
from = [[{xc}, 0.0, {z1}], [{xc}, {ly}, {z1}]]
length = {gl}
radius = 7.0

[[gauge]]
name = "lateral"
direction = [1.0, 0.0, 0.0]
at = [[{lx}, {yc}, {zc}]]
from = [[0.0, {yc}, {zc}]]
length = {lx}
radius = 7.0

[[gauge]]
name = "cmod"
direction = [1.0, 0.0, 0.0]
at = [[{xb}, {yc}, 0.0]]
from = [[{xa}, {yc}, 0.0]]
along = "y"
radius = 3.0
"#,
        v = -d,
        yc = ly / 2.0,
        xc = lx / 2.0,
        zc = lz / 2.0,
        z1 = lz / 3.0,
        z2 = 2.0 * lz / 3.0,
        gl = lz / 3.0,
        xa = 0.3 * lx,
        xb = 0.7 * lx,
    );
    let probe = common::settle(tess, &config, E0, alpha, 0).0;
    // Ramp, then hold for as long again (the axial period is ~4 H/c ≈ 5e-5 s).
    let steps = (6e-4 / probe.dt) as u64;
    common::settle(tess, &config, E0, alpha, steps)
}

#[test]
fn extensometer_reads_the_platen_strain_of_frictionless_platens() {
    // The demo cube's mesh (50 mm, d0 = 4, da = 10, placed and tessellated as the pipeline
    // does); extensometers over the middle third on the faces x± and y±, averaged.
    let strain = 1e-4;
    let size = [50.0; 3];
    let tess = common::placed_prism(size, 4.0, 10.0, 1);
    let (su, s) = compression(&tess, size, 0.25, strain);
    let axial = 0.5 * (gauge(&su, &s, "axial") + gauge(&su, &s, "axial_y"));
    let platen = strain;
    let rel = (axial - platen) / platen;
    eprintln!(
        "frictionless 50 mm cube: gauge strain {axial:.6e} (x± {:.6e}, y± {:.6e}), platen strain {platen:.6e}, rel {rel:+.4}",
        gauge(&su, &s, "axial"),
        gauge(&su, &s, "axial_y")
    );
    // Measured +2.8 % here; −0.7 and +0.3 % on two other seeds, +2.3 % on the seed cube
    // (docs/VALIDATION.md): the middle third of a heterogeneous cube strains by ±2–3 % apart
    // from its mean. The continuum's 2 % is not met by every realization; this bound guards
    // the measurement against regressions.
    assert!(
        rel.abs() < 0.035,
        "gauge {axial:e} vs platen {platen:e}: {rel:+}"
    );
}

#[test]
fn cmod_is_zero_under_pure_compression() {
    // α = 1: the lattice's Poisson ratio (1 − α)/(4 + α) vanishes, so a uniaxially
    // compressed prism neither opens nor closes a clip gauge across the load, up to the
    // cell-to-cell scatter of a 20 mm gauge on a 50 mm cube (measured 2.0 % of ε·g).
    let strain = 1e-4;
    let size = [50.0; 3];
    let tess = common::placed_prism(size, 4.0, 10.0, 1);
    let (su, s) = compression(&tess, size, 1.0, strain);
    let cmod = gauge(&su, &s, "cmod");
    let scale = strain * 0.4 * 50.0;
    eprintln!("α = 1 cube: CMOD {cmod:.3e} mm, ε·g = {scale:.3e} mm");
    assert!(cmod.abs() < 0.05 * scale, "CMOD {cmod:e} vs ε·g {scale:e}");
    // And with α = 0.25 it opens by the lattice's lateral strain over the gauge.
    let (su, s) = compression(&tess, size, 0.25, strain);
    let (cmod, lateral) = (gauge(&su, &s, "cmod"), gauge(&su, &s, "lateral"));
    let g = 0.4 * 50.0;
    eprintln!(
        "α = 0.25 cube: CMOD {cmod:.3e} mm, lateral strain × g {:.3e} mm",
        lateral * g
    );
    assert!(
        cmod > 0.0,
        "a compressed block expands across the load: {cmod:e}"
    );
    assert!(
        (cmod - lateral * g).abs() < 0.25 * lateral * g,
        "CMOD {cmod:e} vs lateral strain × gauge {:e}",
        lateral * g
    );
}

#[test]
fn gauges_read_rigid_motion_as_zero_and_affine_strain_exactly() {
    let tess = common::box_tess([60.0, 20.0, 20.0], 4.0, 5);
    let config = r#"
[material]
E0 = 60000.0
alpha = 0.25

[[gauge]]
name = "cmod"
direction = [1.0, 0.0, 0.0]
at = [[40.0, 10.0, 0.0]]
from = [[20.0, 10.0, 0.0]]
along = "y"
radius = 7.0

[[gauge]]
name = "deflection"
direction = [0.0, 0.0, -1.0]
at = [[30.0, 0.0, 10.0], [30.0, 20.0, 10.0]]
from = [[5.0, 0.0, 10.0], [55.0, 20.0, 10.0]]
radius = 7.0
"#;
    let cfg = RunConfig::from_toml(config).unwrap();
    let law = Elastic::new(E0, 0.25);
    let su = Setup::new(&tess, None, cfg, &law, false).unwrap();
    let m = &su.model;
    let read = |u: &[[f64; 6]]| (su.gauges[0].value(u), su.gauges[1].value(u));
    // A rigid rotation θ about a skew axis through a point, plus a translation.
    let th = [2e-4, -3e-4, 1e-4];
    let o = [13.0, 7.0, 3.0];
    let rigid: Vec<[f64; 6]> = m
        .positions
        .iter()
        .map(|x| {
            let r = [x[0] - o[0], x[1] - o[1], x[2] - o[2]];
            [
                0.01 + th[1] * r[2] - th[2] * r[1],
                -0.02 + th[2] * r[0] - th[0] * r[2],
                0.03 + th[0] * r[1] - th[1] * r[0],
                th[0],
                th[1],
                th[2],
            ]
        })
        .collect();
    let (c, d) = read(&rigid);
    assert!(
        c.abs() < 1e-12 && d.abs() < 1e-12,
        "rigid motion: CMOD {c:e}, deflection {d:e}"
    );
    // Uniform stretch ε along x (cells do not rotate): the clip gauge reads ε × 20 mm.
    let eps = 3e-4;
    let affine: Vec<[f64; 6]> = m
        .positions
        .iter()
        .map(|x| [eps * x[0], 0.0, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let (c, _) = read(&affine);
    assert!(
        (c - eps * 20.0).abs() < 1e-6 * eps * 20.0,
        "affine: CMOD {c:e} vs {:e}",
        eps * 20.0
    );
    // A parabolic deflection w(x) = k x (60 − x) (θ_y = −w'): the yoke reads w(30) minus
    // the mean of w(5) and w(55).
    let k = 1e-6;
    let bent: Vec<[f64; 6]> = m
        .positions
        .iter()
        .map(|x| {
            let w = k * x[0] * (60.0 - x[0]);
            let slope = k * (60.0 - 2.0 * x[0]);
            // u_x = −(z − 10) w', u_z = −w, θ_y = −w' (plane sections stay plane)
            [-(x[2] - 10.0) * slope, 0.0, -w, 0.0, -slope, 0.0]
        })
        .collect();
    let (_, d) = read(&bent);
    let want = k * (30.0 * 30.0 - 5.0 * 55.0);
    // The affine fit at each point reproduces w to second order in the node–point distance
    // (≤ 5 mm): |Δ| ≤ k·r² = 2.5e-5 mm, against a reading of 6.25e-4 mm.
    assert!(
        (d - want).abs() < 2.5e-5,
        "bent: deflection {d:e} vs {want:e}"
    );
}

#[test]
fn elastic_beam_net_deflection_follows_timoshenko_theory() {
    let alpha = 0.25;
    // A 280 × 40 × 40 mm beam (placed and tessellated as the pipeline does: d0 = 4, da = 10)
    // on Ø10 mm rollers over a 240 mm span (L/d_0 = 60, L/h = 6, where beam theory holds to
    // about 1 %), loaded by a prescribed displacement of the top-face nodes of an 8 mm strip
    // at mid-span and held (damped) until static.
    let (lx, b, h, span): (f64, f64, f64, f64) = (280.0, 40.0, 40.0, 240.0);
    let (xl, xr, xm) = (20.0, 260.0, 140.0);
    let tess = common::placed_prism([lx, b, h], 4.0, 10.0, 1);
    let (e, nu) = common::lattice_elastic_constants(&tess, E0, alpha, [lx, b, h], 8.0);
    let config = format!(
        r#"
[time]
t_end = 1.0

[damping]
mass = 3.0e4

[[roller]]
name = "left"
center = [{xl}, {yc}, -5.0]
radius = 5.0
support = "pinned"

[[roller]]
name = "right"
center = [{xr}, {yc}, -5.0]
radius = 5.0

[[constraint]]
set = "z+"
within = [[{x0}, -1.0, {z0}], [{x1}, {b1}, {z1}]]
dofs = ["uz"]
type = "displacement"
value = -0.01
ramp = {ramp:e}

[[gauge]]
name = "net"
direction = [0.0, 0.0, -1.0]
at = [[{xm}, 0.0, {zc}], [{xm}, {b}, {zc}]]
from = [[{xl}, 0.0, {zc}], [{xl}, {b}, {zc}], [{xr}, 0.0, {zc}], [{xr}, {b}, {zc}]]
radius = 8.0
"#,
        yc = b / 2.0,
        zc = h / 2.0,
        x0 = xm - 4.0,
        x1 = xm + 4.0,
        b1 = b + 1.0,
        z0 = h - 1.0,
        z1 = h + 1.0,
        ramp = 6e-4 * (span / 160.0).powi(2),
    );
    let probe = common::settle(&tess, &config, E0, alpha, 0).0;
    let steps = (1.2e-3 * (span / 160.0).powi(2) / probe.dt) as u64;
    let (su, s) = common::settle(&tess, &config, E0, alpha, steps);
    let f = s.plates[0].reaction[2] + s.plates[1].reaction[2];
    let net = gauge(&su, &s, "net");
    let i = b * h.powi(3) / 12.0;
    let g = e / (2.0 * (1.0 + nu));
    let kappa = 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu);
    let bending = f * span.powi(3) / (48.0 * e * i);
    let shear = f * span / (4.0 * kappa * g * b * h);
    let theory = bending + shear;
    let rel = (net - theory) / theory;
    eprintln!(
        "lattice E = {e:.0} MPa, ν = {nu:.4}; beam F = {f:.1} N, net deflection {net:.4e} mm, Timoshenko {theory:.4e} mm (bending {bending:.3e}, shear {shear:.3e}), rel {rel:+.4}; KE {:.2e} of W_ext {:.2e}",
        s.energy.kinetic, s.energy.external
    );
    assert!(f > 0.0);
    assert!(
        rel.abs() < 0.03,
        "net deflection {net:e} vs Timoshenko {theory:e}: {rel:+}"
    );
}
