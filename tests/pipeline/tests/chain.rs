//! The whole chain on a tiny seeded case: rfgen → place (PGGF-R) → tessellate → ldpm-run,
//! byte-identical for 1 and 2 threads, with every artifact's provenance pointing at its input.

use std::path::Path;
use std::process::Command;

use pipeline_tests::{SMALL_RUN, run_tool as run, small_cube_place, tool};

fn chain(dir: &Path, threads: &str) {
    let p = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mat = root.join("pipelines/configs/materials/seed.toml");
    std::fs::write(dir.join("run.toml"), SMALL_RUN).unwrap();
    run(
        "rfgen",
        &[
            "random",
            "--n",
            "32",
            "--a",
            "3",
            "--convention",
            "power",
            "--seed",
            "4",
            "-q",
            "--threads",
            threads,
            "-o",
            &p("f.field"),
        ],
    );
    let (field, particles) = (p("f.field"), p("c.particles"));
    run(
        "place",
        &small_cube_place(&field, &particles, &["--threads", threads]),
    );
    run(
        "tessellate",
        &[
            &p("c.particles"),
            "-o",
            &p("c.tess"),
            "-q",
            "--threads",
            threads,
        ],
    );
    run(
        "ldpm-run",
        &[
            &p("c.tess"),
            "--material",
            &mat.to_string_lossy(),
            "--config",
            &p("run.toml"),
            "-o",
            &p("run"),
            "-q",
            "--threads",
            threads,
        ],
    );
}

#[test]
fn chain_is_byte_identical_for_any_thread_count() {
    // Same folder for both runs: provenance records input paths.
    let a = tempfile::tempdir().unwrap();
    let files = ["f.field", "c.particles", "c.tess", "run/curve.csv"];
    chain(a.path(), "1");
    let first: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(a.path().join(f)).unwrap())
        .collect();
    chain(a.path(), "2");
    for (f, bytes) in files.iter().zip(&first) {
        let again = std::fs::read(a.path().join(f)).unwrap();
        assert!(again == *bytes, "{f} differs between 1 and 2 threads");
    }
    // Provenance links every stage to its input.
    let info = Command::new(tool("rfgen"))
        .args(["info", "--json", &a.path().join("c.tess").to_string_lossy()])
        .output()
        .unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(doc["kind"], "tessellation");
    assert_eq!(doc["inputs"][0]["kind"], "particles");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.path().join("run/summary.json")).unwrap())
            .unwrap();
    assert!(s["peak"]["force_N"].as_f64().unwrap() > 0.0);
    assert_eq!(s["law"], "cusatis");
}

#[test]
fn a_stage_given_the_wrong_artifact_fails_cleanly() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("f.field").to_string_lossy().into_owned();
    run("rfgen", &["random", "--n", "16", "-q", "-o", &f]);
    let out = d.path().join("x.tess");
    let o = Command::new(tool("tessellate"))
        .args([&f, "-o", &out.to_string_lossy()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("expected a 'particles' file, found a 'field' file"),
        "{err}"
    );
    assert!(!out.exists());
}
