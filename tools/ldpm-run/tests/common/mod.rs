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
