//! Shared fixtures: small synthetic specimens tessellated with the tessellate library.

#![allow(dead_code)]

use ldpm_formats::tessellation::Tessellation;
use ldpm_run::config::RunConfig;
use ldpm_run::law::elastic::Elastic;
use ldpm_run::run::Setup;
use ldpm_run::solver::{Solver, State};
use tessellate::synthetic::{SyntheticSpec, box_particles};

/// A tessellated box `size` (mm) with particles d ∈ [d0, 2.5 d0], surface spacing ~1.5 d0.
pub fn box_tess(size: [f64; 3], d0: f64, seed: u64) -> Tessellation {
    let spec = SyntheticSpec {
        d0,
        da: 2.5 * d0,
        fraction: 0.35,
        spacing: 1.5 * d0,
        gap: 0.1,
        attempts: 2000,
        seed,
    };
    let p = box_particles(size, &spec);
    tessellate::tessellate(&p, &tessellate::Params::default(), &[])
        .unwrap()
        .tess
}

pub const ELASTIC_CONFIG: &str = r#"
[material]
E0 = 60000.0
alpha = 0.25

[time]
t_end = 1e-4

[output]
curve_every = 50
no_vtk = true
"#;

/// The seed cube's rigid steel platens (unilateral contact, μ_s = 0.13, μ_d = 0.015,
/// s_0 = 1.3 mm) as `[[plate]]` tables: the bottom one fixed, the top one moving down at
/// `velocity` mm/s after a ramp of `ramp` s.
pub fn steel_platens(velocity: f64, ramp: f64) -> String {
    let plate = |name: &str, set: &str, motion: &str| {
        format!(
            "[[plate]]\nname = \"{name}\"\nset = \"{set}\"\naxis = \"z\"\nmode = \"contact\"\n{motion}mu_s = 0.13\nmu_d = 0.015\ns0 = 1.3\n\n"
        )
    };
    plate("bottom", "z-", "")
        + &plate(
            "top",
            "z+",
            &format!("velocity = {:?}\nramp = {ramp:e}\n", -velocity.abs()),
        )
}

/// Rigid frictionless platens as `[[plate]]` tables: the bottom one fixed, the top one moving
/// down at `velocity` mm/s after a ramp of `ramp` s.
pub fn frictionless_platens(velocity: f64, ramp: f64) -> String {
    format!(
        "[[plate]]\nname = \"bottom\"\nset = \"z-\"\naxis = \"z\"\nmode = \"frictionless\"\n\n[[plate]]\nname = \"top\"\nset = \"z+\"\naxis = \"z\"\nmode = \"frictionless\"\nvelocity = {:?}\nramp = {ramp:e}\n",
        -velocity.abs()
    )
}

/// Rigid platens bonded to the faces as `[[plate]]` tables: the bottom one fixed, the top one
/// moving along z at `velocity` mm/s (signed: up pulls, down crushes) after a ramp of `ramp` s.
pub fn bonded_platens(velocity: f64, ramp: f64) -> String {
    format!(
        "[[plate]]\nname = \"bottom\"\nset = \"z-\"\naxis = \"z\"\nmode = \"bonded\"\n\n[[plate]]\nname = \"top\"\nset = \"z+\"\naxis = \"z\"\nmode = \"bonded\"\nvelocity = {velocity:?}\nramp = {ramp:e}\n"
    )
}

/// A prism `[lx, ly, lz]` (mm) placed by `place` (IRPP, the seed's mix and Fuller grading
/// with d0 and da, surface nodes at spacing d0) and tessellated: the meshes the pipeline runs.
pub fn placed_prism(size: [f64; 3], d0: f64, da: f64, seed: u64) -> Tessellation {
    let [lx, ly, lz] = size;
    let text = format!(
        "[specimen]\nshape = \"prism\"\nlx = {lx}\nly = {ly}\nlz = {lz}\n\n[grading]\nd0 = {d0}\nda = {da}\n\n[placement]\nseed = {seed}\n"
    );
    placed(&text)
}

/// A specimen placed by `place` from the config `text` and tessellated.
pub fn placed(text: &str) -> Tessellation {
    let layer = place::config::parse_layer(text, "test").unwrap();
    let cfg = place::config::resolve_layers(&[layer]).unwrap();
    let out = place::run::generate(&cfg, None, false, &mut |_, _| {}).unwrap();
    tessellate::tessellate(&out.particles, &tessellate::Params::default(), &[])
        .unwrap()
        .tess
}

/// Runs an elastic case (modulus `e0`) for `steps` steps with the damping of `config`;
/// returns the setup and the final state.
pub fn settle(
    tess: &Tessellation,
    config: &str,
    e0: f64,
    alpha: f64,
    steps: u64,
) -> (Setup, State<()>) {
    let text = format!("[material]\nE0 = {e0}\nalpha = {alpha}\n\n{config}");
    let cfg = RunConfig::from_toml(&text).unwrap();
    let law = Elastic::new(e0, alpha);
    let su = Setup::new(tess, None, cfg, &law, false).unwrap();
    let mut solver = Solver::new(&su.model, &su.constraints, su.dt, su.config.damping.mass);
    let mut s = State::for_constraints(&su.model, &su.constraints);
    solver.start(&mut s, &su.model);
    for _ in 0..steps {
        solver
            .step(&su.model, &law, &su.constraints, &mut s)
            .unwrap();
    }
    (su, s)
}

/// The lattice's Young's modulus and Poisson ratio, from the beam's own tessellation
/// compressed along its length between frictionless plates: E = σ/ε over the whole length
/// (200 mm: the end layers weigh little), ν from the lateral strains across y and z at three
/// sections.
/// `radius` is the gauges' search radius (about twice the surface spacing).
pub fn lattice_elastic_constants(
    tess: &Tessellation,
    e0: f64,
    alpha: f64,
    size: [f64; 3],
    radius: f64,
) -> (f64, f64) {
    let [lx, ly, lz] = size;
    let strain = 1e-4;
    let mut gauges = String::new();
    for (k, x) in [0.3 * lx, 0.5 * lx, 0.7 * lx].into_iter().enumerate() {
        gauges += &format!(
            "[[gauge]]\nname = \"ly{k}\"\ndirection = [0.0, 1.0, 0.0]\nat = [[{x}, {ly}, {zc}]]\nfrom = [[{x}, 0.0, {zc}]]\nlength = {ly}\nradius = {radius}\n\n[[gauge]]\nname = \"lz{k}\"\ndirection = [0.0, 0.0, 1.0]\nat = [[{x}, {yc}, {lz}]]\nfrom = [[{x}, {yc}, 0.0]]\nlength = {lz}\nradius = {radius}\n\n",
            yc = ly / 2.0,
            zc = lz / 2.0
        );
    }
    let config = format!(
        r#"
[time]
t_end = 1.0

[damping]
mass = 2.0e4

[[plate]]
name = "left"
set = "x-"
axis = "x"
mode = "frictionless"

[[constraint]]
set = "x+"
dofs = ["ux"]
type = "displacement"
value = {v:e}
ramp = 4e-4

{gauges}"#,
        v = -strain * lx
    );
    let probe = settle(tess, &config, e0, alpha, 0).0;
    let steps = (8e-4 / probe.dt) as u64;
    let (su, s) = settle(tess, &config, e0, alpha, steps);
    let sigma = s.plates[0].reaction[0] / (ly * lz);
    let lateral: f64 = su.gauges.iter().map(|g| g.value(&s.u)).sum::<f64>() / 6.0;
    (sigma / strain, lateral / strain)
}

/// The seed material preset (pipelines/configs/materials/seed.toml), as a path and as text.
pub const SEED_MATERIAL_PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../pipelines/configs/materials/seed.toml"
);
pub const SEED_MATERIAL: &str = include_str!("../../../../pipelines/configs/materials/seed.toml");

/// The Cusatis parameters of the seed material preset.
pub fn seed_params() -> ldpm_run::law::cusatis::CusatisParams {
    let text = ldpm_run::config::merge_material_preset(ELASTIC_CONFIG, SEED_MATERIAL).unwrap();
    RunConfig::from_toml(&text)
        .unwrap()
        .material
        .cusatis()
        .unwrap()
}

/// Writes `tess` as `dir/name` (a test provenance); returns the path as text.
pub fn save_tess(dir: &std::path::Path, name: &str, tess: &Tessellation) -> String {
    let p = dir.join(name);
    ldpm_formats::save(
        &p,
        &ldpm_formats::Provenance::new("test", "0", "{}", None),
        tess,
    )
    .unwrap();
    p.to_string_lossy().into_owned()
}

/// Runs the `ldpm-run` binary.
pub fn ldpm_run(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_ldpm-run"))
        .args(args)
        .output()
        .unwrap()
}

/// A process's stderr as text.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
