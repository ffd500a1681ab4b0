//! Elastic uniaxial compression between frictionless plates: apparent E and ν.

mod common;

use ldpm_run::config::RunConfig;
use ldpm_run::law::elastic::Elastic;
use ldpm_run::run::Setup;
use ldpm_run::solver::{Solver, State};

pub const CONFIG: &str = r#"
[material]
E0 = 60000.0
alpha = 0.25

[time]
t_end = 4e-4

[damping]
mass = 0.0

[output]
curve_every = 200
no_vtk = true

[[plate]]
name = "bottom"
set = "z-"
axis = "z"
mode = "frictionless"

[[plate]]
name = "top"
set = "z+"
axis = "z"
mode = "frictionless"
velocity = -20.0
ramp = 2e-4
"#;

/// Runs a cube of edge `l` quasi-statically; returns (E_app, ν_app, nodes, facets).
fn measure(l: f64, d0: f64, seed: u64) -> (f64, f64, usize, usize) {
    measure_with(l, d0, seed, E0, ALPHA)
}

fn measure_with(l: f64, d0: f64, seed: u64, e0: f64, alpha: f64) -> (f64, f64, usize, usize) {
    let tess = common::box_tess([l, l, l], d0, seed);
    let law = Elastic::new(e0, alpha);
    // Keep the strain rate and the ramp (in transit times) the same for every size.
    let v = 20.0 * l / 40.0;
    let text = CONFIG
        .replace("velocity = -20.0", &format!("velocity = {:e}", -v))
        .replace("ramp = 2e-4", &format!("ramp = {:e}", 2e-4 * l / 40.0))
        .replace("t_end = 4e-4", &format!("t_end = {:e}", 4e-4 * l / 40.0));
    let su = Setup::new(
        &tess,
        None,
        RunConfig::from_toml(&text).unwrap(),
        &law,
        false,
    )
    .unwrap();
    let m = &su.model;
    let mut solver = Solver::new(m, &su.constraints, su.dt, 0.0);
    let mut s: State<()> = State::new(m, su.constraints.plates.len());
    solver.start(&mut s, m);
    let t_end = su.config.time.t_end;
    // Least-squares slope of stress against strain over the second half (after the ramp).
    let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    while s.t < t_end {
        solver.step(m, &law, &su.constraints, &mut s).unwrap();
        if s.t > 0.5 * t_end {
            let r = su.curve_row(&s);
            sx += r.strain;
            sy += r.stress;
            sxx += r.strain * r.strain;
            sxy += r.strain * r.stress;
            n += 1.0;
        }
    }
    let e_app = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    // Lateral strain from the mean displacements of the side faces.
    let mean = |label: &str, d: usize| {
        let set = &m.sets[label];
        set.iter().map(|&i| s.u[i as usize][d]).sum::<f64>() / set.len() as f64
    };
    let lat = 0.5 * ((mean("x+", 0) - mean("x-", 0)) + (mean("y+", 1) - mean("y-", 1))) / l;
    let ax = su.curve_row(&s).strain;
    (e_app, lat / ax, m.node_count(), m.facet_count())
}

const E0: f64 = 60000.0;
const ALPHA: f64 = 0.25;

fn e_theory() -> f64 {
    E0 * (2.0 + 3.0 * ALPHA) / (4.0 + ALPHA)
}

fn nu_theory() -> f64 {
    (1.0 - ALPHA) / (4.0 + ALPHA)
}

#[test]
#[ignore = "measurement for docs/VALIDATION.md; run with --ignored --nocapture"]
fn measure_apparent_elastic_constants() {
    eprintln!("theory: E = {:.0} MPa, nu = {:.4}", e_theory(), nu_theory());
    for (l, d0) in [(40.0, 5.0), (60.0, 5.0), (80.0, 5.0), (60.0, 4.0)] {
        for seed in [1, 2, 3] {
            let (e, nu, nodes, facets) = measure(l, d0, seed);
            eprintln!(
                "L {l} d0 {d0} seed {seed}: nodes {nodes} facets {facets}  E {e:.0} ({:+.1}%)  nu {nu:.4} ({:+.1}%)",
                100.0 * (e / e_theory() - 1.0),
                100.0 * (nu / nu_theory() - 1.0)
            );
        }
    }
}

#[test]
fn apparent_modulus_and_poisson_ratio_match_the_lattice_formulas() {
    // L/d0 = 16: measured -1.9 … -2.4 % (E) and -0.8 … +0.9 % (ν) over three seeds; the
    // boundary layer softens smaller specimens (docs/VALIDATION.md).
    let (e, nu, _, _) = measure(80.0, 5.0, 1);
    assert!(
        (e / e_theory() - 1.0).abs() < 0.05,
        "E_app {e:.0} vs {:.0}",
        e_theory()
    );
    assert!(
        (nu / nu_theory() - 1.0).abs() < 0.05,
        "nu_app {nu:.4} vs {:.4}",
        nu_theory()
    );
    // The surface layer makes a small specimen softer: E_app grows with L/d0.
    let (e_small, _, _, _) = measure(40.0, 5.0, 1);
    assert!(
        e_small < e,
        "E_app(L/d0 = 8) = {e_small:.0} should be below E_app(L/d0 = 16) = {e:.0}"
    );
}

#[test]
#[ignore = "measurement for docs/VALIDATION.md (seed material elastic slope)"]
fn measure_seed_material_elastic_slope() {
    for (name, e0, alpha) in [
        ("seed (E0 = 41000, α = 0.237)", 41000.0, 0.237),
        ("seed_macro (E0 = 64062.5, α = 0.237)", 64062.5, 0.237),
    ] {
        let th = e0 * (2.0 + 3.0 * alpha) / (4.0 + alpha);
        let nu_th = (1.0 - alpha) / (4.0 + alpha);
        for seed in [1, 2] {
            let (e, nu, _, _) = measure_with(80.0, 5.0, seed, e0, alpha);
            eprintln!(
                "{name} seed {seed}: E_app {e:.0} MPa (lattice formula {th:.0}), nu_app {nu:.4} ({nu_th:.4})"
            );
        }
    }
}
