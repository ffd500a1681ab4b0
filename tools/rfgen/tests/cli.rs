//! The `rfgen` binary: outputs, determinism across thread counts, and clean failures.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rfgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rfgen"))
        .args(args)
        .output()
        .unwrap()
}

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).to_string_lossy().into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn random_field_bytes_do_not_depend_on_threads() {
    let d = tempfile::tempdir().unwrap();
    for t in ["1", "2"] {
        let o = rfgen(&[
            "random",
            "--n",
            "64",
            "--a",
            "2",
            "--seed",
            "5",
            "--threads",
            t,
            "-q",
            "-o",
            &p(d.path(), &format!("t{t}.field")),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let a = std::fs::read(d.path().join("t1.field")).unwrap();
    let b = std::fs::read(d.path().join("t2.field")).unwrap();
    assert_eq!(a, b);
    let o = rfgen(&[
        "random",
        "--n",
        "64",
        "--a",
        "2",
        "--seed",
        "6",
        "-q",
        "-o",
        &p(d.path(), "s6.field"),
    ]);
    assert!(o.status.success());
    assert_ne!(a, std::fs::read(d.path().join("s6.field")).unwrap());
}

#[test]
fn realizations_get_one_file_each_and_vti_has_true_extent() {
    let d = tempfile::tempdir().unwrap();
    let o = rfgen(&[
        "random",
        "--dim",
        "2",
        "--shape",
        "40,24",
        "--realizations",
        "3",
        "--json",
        "-o",
        &p(d.path(), "f.field"),
        "--vtk",
        &p(d.path(), "f_{r}.vti"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["files"].as_array().unwrap().len(), 3);
    for r in 0..3 {
        assert!(d.path().join(format!("f_r{r:03}.field")).exists());
        let vti = std::fs::read_to_string(d.path().join(format!("f_{r:03}.vti"))).unwrap();
        assert!(vti.contains(r#"WholeExtent="0 39 0 23 0 0""#));
    }
    let seeds: Vec<u64> = doc["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["seed"].as_u64().unwrap())
        .collect();
    assert!(seeds[0] != seeds[1] && seeds[1] != seeds[2]);
}

#[test]
fn a_vti_with_a_domain_overlays_its_specimen_in_mm() {
    let d = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "random", "--n", "32", "--json", "-o", "f.field", "--vtk", "f.vti",
        ];
        args.extend_from_slice(extra);
        Command::new(env!("CARGO_BIN_EXE_rfgen"))
            .current_dir(d.path())
            .args(&args)
            .output()
            .unwrap()
    };
    // the seed cube: 150 mm, 32 samples a side → cells of 150/32 mm, the first centre at half
    let o = run(&["--domain", "150"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let vti = std::fs::read_to_string(d.path().join("f.vti")).unwrap();
    assert!(
        vti.contains(r#"Spacing="4.6875 4.6875 4.6875""#),
        "{}",
        &vti[..300]
    );
    assert!(
        vti.contains(r#"Origin="2.34375 2.34375 2.34375""#),
        "{}",
        &vti[..300]
    );
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["files"][0]["vtk_domain_mm"].as_f64(), Some(150.0));
    let field = std::fs::read(d.path().join("f.field")).unwrap();
    // without it, the unit box; the field itself is the same
    let o = run(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let vti = std::fs::read_to_string(d.path().join("f.vti")).unwrap();
    assert!(
        vti.contains(r#"Spacing="0.03125 0.03125 0.03125""#),
        "{}",
        &vti[..300]
    );
    assert_eq!(std::fs::read(d.path().join("f.field")).unwrap(), field);
    // refusals: not positive; without --vtk
    let o = run(&["--domain", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("domain"), "{}", stderr(&o));
    let o = Command::new(env!("CARGO_BIN_EXE_rfgen"))
        .current_dir(d.path())
        .args(["random", "--n", "8", "-o", "g.field", "--domain", "100"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--vtk"), "{}", stderr(&o));
}

#[test]
fn gradient_combine_and_info() {
    let d = tempfile::tempdir().unwrap();
    let g = p(d.path(), "g.field");
    let r = p(d.path(), "r.field");
    let c = p(d.path(), "c.field");
    assert!(
        rfgen(&[
            "gradient", "--n", "16", "--axis", "z", "--sign", "-", "-o", &g
        ])
        .status
        .success()
    );
    assert!(rfgen(&["random", "--n", "16", "-o", &r]).status.success());
    let o = rfgen(&["combine", &r, &g, "--weights", "0.3,-1.5", "-o", &c]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = rfgen(&["info", &c, "--json"]);
    assert!(o.status.success());
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["kind"], "field");
    assert_eq!(doc["producer"], "rfgen");
    assert_eq!(doc["inputs"].as_array().unwrap().len(), 2);
    assert_eq!(doc["field"]["shape"], serde_json::json!([16, 16, 16]));
    // The z gradient with sign - decreases along z.
    let f = ldpm_formats::load::<ldpm_formats::field::Field>(&g)
        .unwrap()
        .value;
    assert!(f.get(3, 4, 0) > f.get(3, 4, 15));
}

/// `info` refuses what it cannot vouch for: an unknown kind, a newer version, trailing bytes
/// and a payload length near 2^64 (which wrapped a sum and panicked before), each with exit
/// status 2 and one line naming the file.
#[test]
fn info_refuses_unknown_kinds_versions_and_lengths() {
    let d = tempfile::tempdir().unwrap();
    let good = p(d.path(), "good.field");
    assert!(
        rfgen(&["random", "--dim", "2", "--n", "16", "-o", &good])
            .status
            .success()
    );
    let bytes = std::fs::read(&good).unwrap();
    // patch the header, recompute nothing: kind and version are outside the checksum
    let mut kind = bytes.clone();
    kind[8..13].copy_from_slice(b"fiele");
    let mut version = bytes.clone();
    version[24..28].copy_from_slice(&99u32.to_le_bytes());
    let mut trailing = bytes.clone();
    trailing.extend_from_slice(b"junk");
    let mut huge = bytes.clone();
    huge[32..40].copy_from_slice(&(u64::MAX - 20).to_le_bytes());
    for (name, b, needle) in [
        ("kind.field", kind, "unknown artifact kind 'fiele'"),
        ("version.field", version, "format version 99"),
        ("trailing.field", trailing, "4 trailing bytes"),
        ("huge.field", huge, "larger than any file"),
    ] {
        let path = d.path().join(name);
        std::fs::write(&path, b).unwrap();
        let o = rfgen(&["info", &path.to_string_lossy()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(e.contains(name) && e.contains(needle), "{name}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{name}: {e}");
    }
}

/// A field whose shape product wraps to its value count (checksum valid) is an input error
/// for every reader, not a panic or an absurd allocation.
#[test]
fn a_wrapping_shape_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let mut f = ldpm_formats::field::Field::from_fn([128, 128, 1], |_, _, _| 1.0);
    f.dim = 2;
    f.shape = [(1 << 57) + 128, (1 << 57) + 128, 1];
    let prov = ldpm_formats::Provenance::new("test", "0", "{}", None);
    let bytes = ldpm_formats::container::to_bytes(&prov, &f).unwrap();
    let path = d.path().join("wrap.field");
    std::fs::write(&path, bytes).unwrap();
    let file = path.to_string_lossy().into_owned();
    let out = p(d.path(), "o.field");
    for args in [
        vec!["spectrum", file.as_str()],
        vec!["combine", file.as_str(), file.as_str(), "-o", out.as_str()],
        vec!["info", file.as_str()],
    ] {
        let o = rfgen(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.contains("wrap.field") && e.contains("lattice points"),
            "{args:?}: {e}"
        );
        assert_eq!(e.trim().lines().count(), 1, "{args:?}: {e}");
    }
    assert!(!d.path().join("o.field").exists());
}

/// Each corruption gives its own one-line message, exit status 2, and no output file.
#[test]
fn bad_inputs_fail_cleanly() {
    let d = tempfile::tempdir().unwrap();
    let good = p(d.path(), "good.field");
    assert!(
        rfgen(&["random", "--dim", "2", "--n", "32", "-o", &good])
            .status
            .success()
    );
    let bytes = std::fs::read(&good).unwrap();
    let write = |name: &str, b: &[u8]| {
        let path = d.path().join(name);
        std::fs::write(&path, b).unwrap();
        path.to_string_lossy().into_owned()
    };
    let mut flipped = bytes.clone();
    let mid = bytes.len() / 2;
    flipped[mid] ^= 0x10;
    let mut future = bytes.clone();
    future[24..28].copy_from_slice(&99u32.to_le_bytes());
    let mut wrong_kind = bytes.clone();
    wrong_kind[8..24].copy_from_slice(b"particles\0\0\0\0\0\0\0");
    let cases = [
        (
            write("trunc.field", &bytes[..bytes.len() - 10]),
            "truncated",
        ),
        (write("flip.field", &flipped), "checksum"),
        (write("future.field", &future), "format version 99"),
        (
            write("kind.field", &wrong_kind),
            "expected a 'field' file, found a 'particles' file",
        ),
        (
            write("text.field", b"x,y,z\n1,2,3\n"),
            "not an ldpmkit artifact",
        ),
        (p(d.path(), "missing.field"), "No such file"),
    ];
    for (input, needle) in cases {
        let out: PathBuf = d.path().join("out.field");
        let o = rfgen(&["combine", &input, &good, "-o", &out.to_string_lossy()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{input}: {err}");
        assert!(err.contains(needle), "{input}: {err}");
        assert!(err.contains(&input), "message names the file: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(!err.contains("panicked"));
        assert!(!out.exists(), "no output left behind for {input}");
    }
    // Leftover temporary files: none.
    let tmp = std::fs::read_dir(d.path()).unwrap().filter(|e| {
        e.as_ref()
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".tmp")
    });
    assert_eq!(tmp.count(), 0);
}

#[test]
fn bad_parameters_exit_2_with_the_option_named() {
    let d = tempfile::tempdir().unwrap();
    let out = p(d.path(), "x.field");
    for (args, needle) in [
        (vec!["random", "--a", "-1", "-o", &out], "a = -1"),
        (
            vec!["random", "--map", "lognormal:0:1", "-o", &out],
            "--map",
        ),
        (vec!["random", "--shape", "0,4", "-o", &out], "--shape"),
        (
            vec!["random", "--convention", "energy", "-o", &out],
            "convention",
        ),
        (
            vec!["gradient", "--dim", "2", "--axis", "z", "-o", &out],
            "axis",
        ),
        (
            vec![
                "gradient",
                "--axis",
                "x",
                "--profile",
                "power:-2",
                "-o",
                &out,
            ],
            "--profile",
        ),
    ] {
        let o = rfgen(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!Path::new(&out).exists());
    }
}

#[test]
fn spectrum_reports_the_expected_slope() {
    let d = tempfile::tempdir().unwrap();
    let f = p(d.path(), "s.field");
    let csv = p(d.path(), "s.csv");
    assert!(
        rfgen(&[
            "random", "--dim", "2", "--n", "256", "--a", "2", "-q", "-o", &f
        ])
        .status
        .success()
    );
    let o = rfgen(&["spectrum", &f, "--json", "--csv", &csv]);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let slope = doc["slope"].as_f64().unwrap();
    assert_eq!(doc["expected_slope"].as_f64(), Some(-4.0));
    assert!((slope + 4.0).abs() < 0.1, "{slope}");
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows, 1 + 128);
    let o = rfgen(&["spectrum", &f, "--k-range", "5,5.2"]);
    assert_eq!(o.status.code(), Some(2));
}
