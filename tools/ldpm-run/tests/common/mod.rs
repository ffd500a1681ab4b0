//! Shared fixtures: small synthetic specimens tessellated with the tessellate library.

#![allow(dead_code)]

use ldpm_formats::tessellation::Tessellation;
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

/// A prism `[lx, ly, lz]` (mm) placed by `place` (IRPP, the seed's mix and Fuller grading
/// with d0 and da, surface nodes at spacing d0) and tessellated: the meshes the pipeline runs.
pub fn placed_prism(size: [f64; 3], d0: f64, da: f64, seed: u64) -> Tessellation {
    let [lx, ly, lz] = size;
    let text = format!(
        "[specimen]\nshape = \"prism\"\nlx = {lx}\nly = {ly}\nlz = {lz}\n\n[grading]\nd0 = {d0}\nda = {da}\n\n[placement]\nseed = {seed}\n"
    );
    let layer = place::config::parse_layer(&text, "test").unwrap();
    let cfg = place::config::resolve_layers(&[layer]).unwrap();
    let out = place::run::generate(&cfg, None, false, &mut |_, _| {}).unwrap();
    tessellate::tessellate(&out.particles, &tessellate::Params::default(), &[])
        .unwrap()
        .tess
}
