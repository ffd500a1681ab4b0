//! The `tessellate` binary end to end: outputs, thread-count independence, material fields,
//! and clean failures on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ldpm_formats::field::Field;
use ldpm_formats::particles::Particles;
use ldpm_formats::tessellation::Tessellation;
use ldpm_formats::{Provenance, load, save};
use tessellate::synthetic::{SyntheticSpec, box_particles};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tessellate"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

/// Runs with -q so stderr holds only the error line.
fn run_q(args: &[&str]) -> Output {
    bin().args(args).arg("-q").output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write_particles(dir: &Path, p: &Particles) -> PathBuf {
    let path = dir.join("in.particles");
    save(&path, &Provenance::new("test", "0", "{}", Some(1)), p).unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn writes_artifact_vtk_and_report() {
    let d = tempfile::tempdir().unwrap();
    let input = write_particles(
        d.path(),
        &box_particles([50.0; 3], &SyntheticSpec::default()),
    );
    let out = d.path().join("t.tess");
    let vtu = d.path().join("t.vtu");
    let rep = d.path().join("report.json");
    let o = run(&[
        s(&input),
        "-o",
        s(&out),
        "--vtk",
        s(&vtu),
        "--report",
        s(&rep),
        "--json",
        "-q",
        "--check",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "-q: {}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &doc["report"];
    assert!(r["cell_vs_specimen"].as_f64().unwrap().abs() < 1e-9);
    assert!(r["check"]["interior_faces"].as_u64().unwrap() > 0);
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(file["report"]["tets"], r["tets"]);

    let t = load::<Tessellation>(&out).unwrap();
    assert_eq!(t.provenance.producer, "tessellate");
    assert_eq!(t.provenance.inputs[0].kind, "particles");
    assert_eq!(t.value.tets.len() as u64, r["tets"].as_u64().unwrap());

    // the .vtu declares the expected cells and arrays (the VTK library and meshio read it in
    // tests/pipeline/tests/readers.rs)
    let bytes = std::fs::read(&vtu).unwrap();
    let end = bytes
        .windows(13)
        .position(|w| w == b"<AppendedData")
        .unwrap();
    let xml = String::from_utf8_lossy(&bytes[..end]).into_owned();
    let nb: usize = t.value.boundary.iter().map(|b| b.triangles.len()).sum();
    let cells = format!(r#"NumberOfCells="{}""#, 13 * t.value.tets.len() + nb);
    assert!(
        xml.contains(&cells),
        "{cells} in {}",
        &xml[..400.min(xml.len())]
    );
    assert!(xml.contains(r#"compressor="vtkZLibDataCompressor""#));
    let cell_data = &xml[xml.find("<CellData>").unwrap()..xml.find("</CellData>").unwrap()];
    for want in ["kind", "area", "length", "normal", "face"] {
        assert!(
            cell_data.contains(&format!(r#"Name="{want}""#)),
            "{want} in {cell_data}"
        );
    }
    assert!(cell_data.contains(r#"type="Float64" Name="area""#));

    // plain-text summary without --json
    let o = run(&[s(&input), "-o", s(&out), "-q"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("tets") && text.contains("volume"), "{text}");
}

#[test]
fn thread_count_does_not_change_the_bytes() {
    let d = tempfile::tempdir().unwrap();
    let input = write_particles(
        d.path(),
        &box_particles([60.0; 3], &SyntheticSpec::default()),
    );
    let a = d.path().join("a.tess");
    let b = d.path().join("b.tess");
    for (f, th) in [(&a, "1"), (&b, "2")] {
        let o = run(&[s(&input), "-o", s(f), "--threads", th, "-q"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // same inputs, same parameters: the files differ only if the computation does
    let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ba.len(), bb.len());
    assert!(ba == bb, "1 and 2 threads gave different files");
}

fn gaussian_field(n: usize) -> Field {
    // a smooth deterministic "random-looking" field with mean ~0, std ~1
    Field::from_fn([n, n, n], |i, j, k| {
        let (x, y, z) = (i as f32, j as f32, k as f32);
        (0.7 * x).sin() * 1.2 + (0.45 * y + 0.3 * z).cos() - (0.2 * z).sin() * 0.8
    })
}

#[test]
fn material_fields_give_positive_multipliers() {
    let d = tempfile::tempdir().unwrap();
    let input = write_particles(
        d.path(),
        &box_particles([40.0; 3], &SyntheticSpec::default()),
    );
    let fpath = d.path().join("g.field");
    save(
        &fpath,
        &Provenance::new("test", "0", "{}", None),
        &gaussian_field(16),
    )
    .unwrap();
    let out = d.path().join("m.tess");
    let o = run(&[
        s(&input),
        "-o",
        s(&out),
        "-q",
        "--material-field",
        s(&fpath),
        "--property",
        "tensile_strength",
        "--mean",
        "2.54",
        "--cov",
        "0.8",
        "--transform",
        "rescale",
        "--material-field",
        s(&fpath),
        "--property",
        "modulus",
        "--mean",
        "41000",
        "--cov",
        "0.3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = load::<Tessellation>(&out).unwrap().value;
    assert_eq!(t.materials.len(), 2);
    let ts = t.material("tensile_strength").unwrap();
    assert_eq!(ts.transform, "rescale");
    assert!(ts.multipliers.iter().all(|&m| m >= 0.05 - 1e-12));
    let e = t.material("modulus").unwrap();
    assert_eq!(e.transform, "rescale", "one --transform applies to all");
    assert!(e.multipliers.iter().all(|&m| m > 0.0));
    assert_eq!(ts.multipliers.len(), t.facets.len());

    // inconsistent counts and bad values are input errors naming the option
    let o = run(&[
        s(&input),
        "-o",
        s(&out),
        "--material-field",
        s(&fpath),
        "--mean",
        "1",
        "--cov",
        "0.1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--property"), "{}", stderr(&o));
    let o = run(&[
        s(&input),
        "-o",
        s(&out),
        "--material-field",
        s(&fpath),
        "--property",
        "x",
        "--mean",
        "-3",
        "--cov",
        "0.1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--mean"), "{}", stderr(&o));
}

#[test]
fn bad_inputs_fail_cleanly() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("never.tess");
    let one_line = |o: &Output| {
        let e = stderr(o);
        assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
        assert!(e.starts_with("tessellate: "), "{e}");
        e
    };

    // missing file
    let o = run_q(&["/nonexistent/x.particles", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    one_line(&o);

    // wrong artifact kind
    let fpath = d.path().join("g.field");
    save(
        &fpath,
        &Provenance::new("test", "0", "{}", None),
        &gaussian_field(4),
    )
    .unwrap();
    let o = run_q(&[s(&fpath), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(one_line(&o).contains("wrong artifact kind"));

    // corrupted payload and truncated file
    let input = write_particles(
        d.path(),
        &box_particles([30.0; 3], &SyntheticSpec::default()),
    );
    let mut bytes = std::fs::read(&input).unwrap();
    let k = bytes.len() - 10;
    bytes[k] ^= 0xff;
    let bad = d.path().join("bad.particles");
    std::fs::write(&bad, &bytes).unwrap();
    let o = run_q(&[s(&bad), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(one_line(&o).contains("corrupt"));
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&bad, &bytes).unwrap();
    let o = run_q(&[s(&bad), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(one_line(&o).contains("truncated"));

    // text file
    std::fs::write(&bad, "hello").unwrap();
    let o = run_q(&[s(&bad), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    one_line(&o);

    // all nodes coplanar: no tetrahedralization
    let mut p = box_particles([30.0; 3], &SyntheticSpec::default());
    let keep: Vec<usize> = (0..p.len()).filter(|&i| p.positions[i][2] == 0.0).collect();
    p.positions = keep.iter().map(|&i| p.positions[i]).collect();
    p.diameters = keep.iter().map(|&i| p.diameters[i]).collect();
    p.kinds = keep.iter().map(|&i| p.kinds[i]).collect();
    p.intensity = vec![0.0; keep.len()];
    p.faces.clear();
    let flat = write_particles(d.path(), &p);
    let o = run_q(&[s(&flat), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(one_line(&o).contains("coplanar"), "{}", stderr(&o));

    // bad parameter
    let input = write_particles(
        d.path(),
        &box_particles([30.0; 3], &SyntheticSpec::default()),
    );
    let o = run_q(&[s(&input), "-o", s(&out), "--density", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(one_line(&o).contains("--density"));

    // nothing was written under the output name, and no temporary file is left
    assert!(!out.exists());
    let leftovers: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}
