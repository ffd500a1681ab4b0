//! Cross-tool tests of ldpmkit live in `tests/`; this library locates the binaries and holds
//! the small seeded case several of them chain.

use std::path::PathBuf;

/// Path of a tool binary built in the same profile as the tests.
pub fn tool(name: &str) -> PathBuf {
    // tests run from target/<profile>/deps/; the binaries sit in target/<profile>/
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target profile directory");
    let p = dir.join(name);
    assert!(
        p.exists(),
        "{} is not built; run `cargo build --release --workspace` first",
        p.display()
    );
    p
}

/// The shipped seed material preset (`pipelines/configs/materials/seed.toml`), as a path.
pub fn seed_material() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../pipelines/configs/materials/seed.toml")
        .to_string_lossy()
        .into_owned()
}

/// Runs a tool binary with `args` and panics with its stderr unless it succeeds.
pub fn run_tool(name: &str, args: &[&str]) {
    let o = std::process::Command::new(tool(name))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{name}: cannot start ({e})"));
    assert!(
        o.status.success(),
        "{name} {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The run configuration of the small case: a 32 mm cube between two contact platens with
/// the cube's friction, loaded for 60 µs (about 150 steps: quasi-static at this size, and above the 100 steps ldpm-run demands to its end).
pub const SMALL_RUN: &str = r#"
[time]
t_end = 6e-5

[output]
curve_every = 20
no_vtk = true

[[plate]]
name = "bottom"
set = "z-"
axis = "z"
mode = "contact"
mu_s = 0.13
mu_d = 0.015
s0 = 1.3

[[plate]]
name = "top"
set = "z+"
axis = "z"
mode = "contact"
velocity = -100.0
ramp = 1e-5
mu_s = 0.13
mu_d = 0.015
s0 = 1.3
"#;

/// `place` arguments of the small case: a 32 mm PGGF cube governed by `field`, seed 4,
/// written to `out`; `extra` is appended (`--threads`, `--report`).
pub fn small_cube_place<'a>(field: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "--shape",
        "cube",
        "--edge",
        "32",
        "--d0",
        "4",
        "--da",
        "8",
        "--aggregate-fraction",
        "0.5",
        "--scheme",
        "pggf",
        "--field",
        field,
        "--seed",
        "4",
        "-q",
        "-o",
        out,
    ];
    a.extend_from_slice(extra);
    a
}
