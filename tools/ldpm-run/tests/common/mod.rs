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
