//! An output that cannot be written where asked (its folder is a regular file, or missing)
//! is an input error of every tool, found before any work: exit status 2, one line naming
//! the path, nothing written. (Before: exit 1 after the work for tessellate, ldpm-run,
//! mmed --overlay and mcstats -o.)

use std::path::Path;
use std::process::Command;

use pipeline_tests::{SMALL_RUN, run_tool as run, seed_material, small_cube_place, tool};

fn refused(name: &str, args: &[&str], path: &str) {
    let o = Command::new(tool(name)).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
    assert!(err.contains(path), "{name}: {err}");
    assert!(
        err.contains("is a file, not a folder") || err.contains("does not exist"),
        "{name}: {err}"
    );
}

#[test]
fn outputs_under_a_file_or_a_missing_folder_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    std::fs::write(dir.path().join("file"), b"x").unwrap();
    let (field, f2, particles, tess) = (p("f.field"), p("g.field"), p("c.particles"), p("c.tess"));
    run(
        "rfgen",
        &["random", "--n", "32", "--seed", "4", "-q", "-o", &field],
    );
    run(
        "rfgen",
        &[
            "random",
            "--dim",
            "2",
            "--n",
            "256",
            "--convention",
            "power",
            "-q",
            "-o",
            &f2,
        ],
    );
    run("place", &small_cube_place(&field, &particles, &[]));
    run("tessellate", &[&particles, "-o", &tess, "-q"]);
    std::fs::write(dir.path().join("run.toml"), SMALL_RUN).unwrap();
    let mat = seed_material();
    for bad in [p("file/out"), p("missing/out")] {
        let (f, j, png) = (
            format!("{bad}.field"),
            format!("{bad}.json"),
            format!("{bad}.png"),
        );
        refused("rfgen", &["random", "--n", "16", "-q", "-o", &f], &f);
        refused(
            "rfgen",
            &["gradient", "--n", "16", "--axis", "z", "-q", "-o", &f],
            &f,
        );
        refused("mmed", &[&f2, "-q", "--overlay", &png], &png);
        refused("mmed", &[&f2, "-q", "-o", &j], &j);
        let out = format!("{bad}.particles");
        refused("place", &small_cube_place(&field, &out, &[]), &out);
        let out = format!("{bad}.tess");
        refused("tessellate", &[&particles, "-o", &out, "-q"], &out);
        refused(
            "tessellate",
            &[&particles, "-o", &p("t.tess"), "--report", &j, "-q"],
            &j,
        );
        if bad.contains("file") {
            // a run or statistics folder is made with its parents: only a file in the way
            // stops it
            let run_dir = format!("{bad}/run");
            refused(
                "ldpm-run",
                &[
                    &tess,
                    "--material",
                    &mat,
                    "--config",
                    &p("run.toml"),
                    "-o",
                    &run_dir,
                    "-q",
                ],
                &run_dir,
            );
            refused("mcstats", &[&p("nowhere"), "-o", &run_dir, "-q"], &run_dir);
        }
    }
    assert!(
        !dir.path().join("t.tess").exists(),
        "tessellate wrote before refusing"
    );
}

/// One-line exit-2 refusal naming `path` and containing `why`, with nothing written at
/// `written`.
fn refused_because(name: &str, args: &[&str], path: &str, why: &str, written: &Path) {
    let o = Command::new(tool(name)).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
    assert!(err.contains(path) && err.contains(why), "{name}: {err}");
    assert!(!written.exists(), "{name} wrote {}", written.display());
}

#[test]
fn outputs_named_as_another_format_and_2d_material_fields_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    // was: a .field written under a PNG name, exit 0
    refused_because(
        "rfgen",
        &["random", "--n", "16", "-q", "-o", &p("x.png")],
        &p("x.png"),
        "name it",
        &dir.path().join("x.png"),
    );
    refused_because(
        "rfgen",
        &[
            "random",
            "--n",
            "16",
            "-q",
            "-o",
            &p("x.field"),
            "--vtk",
            &p("x.vtu"),
        ],
        &p("x.vtu"),
        ".vti",
        &dir.path().join("x.field"),
    );
    let (field, f2, particles) = (p("f.field"), p("g.field"), p("c.particles"));
    run(
        "rfgen",
        &["random", "--n", "32", "--seed", "4", "-q", "-o", &field],
    );
    run(
        "rfgen",
        &["random", "--dim", "2", "--n", "64", "-q", "-o", &f2],
    );
    run("place", &small_cube_place(&field, &particles, &[]));
    refused_because(
        "tessellate",
        &[&particles, "-o", &p("c.png"), "-q"],
        &p("c.png"),
        ".tess",
        &dir.path().join("c.png"),
    );
    // was: accepted by tessellate although place refuses it
    refused_because(
        "tessellate",
        &[
            &particles,
            "-o",
            &p("c.tess"),
            "-q",
            "--material-field",
            &f2,
            "--property",
            "tensile_strength",
            "--mean",
            "2.54",
            "--cov",
            "0.1",
        ],
        &f2,
        "2D",
        &dir.path().join("c.tess"),
    );
}
