//! `tessellate import/export --ldpm-pre` and `tessellate --tets`: a mesh of the LDPM
//! preprocessor read and compared with its own facets, a `.tess` written in that layout and
//! read back, a given tet list, and clean refusals.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ldpm_formats::particles::NodeKind;
use ldpm_formats::tessellation::Tessellation;
use ldpm_formats::{Provenance, load, save};
use tessellate::synthetic::{SyntheticSpec, box_particles};

const TET_FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ldpm-pre-tet");

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessellate"))
        .args(args)
        .arg("-q")
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// A tessellated 40 mm synthetic box (surface nodes and particles).
fn box_tess(dir: &Path) -> PathBuf {
    let p = box_particles([40.0; 3], &SyntheticSpec::default());
    let input = dir.join("box.particles");
    save(&input, &Provenance::new("test", "0", "{}", Some(1)), &p).unwrap();
    let out = dir.join("box.tess");
    let o = run(&[s(&input), "-o", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / x.abs().max(y.abs()).max(1e-300))
        .fold(0.0, f64::max)
}

fn flat3(v: &[[f64; 3]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

/// The largest differences the import reports against the file's facets.
fn check_maxima(report: &serde_json::Value) -> [f64; 4] {
    let c = &report["ldpm_pre"]["check"]["all"];
    ["normal", "centroid_mm", "area_rel", "sub_volume_rel"].map(|k| c[k].as_f64().unwrap())
}

#[test]
fn imports_the_committed_single_tet_in_the_generators_layout() {
    // Workbench `//` headers of 18/19/20 lines, the old `#` particles header, CRLF, values at
    // the generator's %.10g
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("tet.tess");
    let r = json(&run(&[
        "import",
        "--ldpm-pre",
        TET_FIXTURE,
        "-o",
        s(&out),
        "--json",
    ]));
    let m = check_maxima(&r);
    assert!(m.iter().all(|&x| x < 1e-8), "differences {m:?}");
    assert_eq!(r["ldpm_pre"]["check"]["facets"], 12);
    assert_eq!(r["ldpm_pre"]["surface_diameter_from"], "no surface nodes");
    let t = load::<Tessellation>(&out).unwrap().value;
    assert_eq!(t.tets.len(), 1);
    assert_eq!(t.nodes.diameters, vec![0.6, 0.9, 1.0, 1.2]);
    // the prefix works as well as the directory
    let prefix = format!("{TET_FIXTURE}/LDPMgeo000");
    let r2 = json(&run(&[
        "import",
        "--ldpm-pre",
        &prefix,
        "-o",
        s(&out),
        "--json",
    ]));
    assert_eq!(r2["ldpm_pre"]["check"], r["ldpm_pre"]["check"]);
}

#[test]
fn export_then_import_gives_the_same_tessellation() {
    let d = tempfile::tempdir().unwrap();
    let a_path = box_tess(d.path());
    std::fs::create_dir(d.path().join("pre")).unwrap();
    let prefix = d.path().join("pre/LDPMgeo000");
    let o = run(&["export", s(&a_path), "--ldpm-pre", s(&prefix)]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "data-nodes.dat",
        "data-tets.dat",
        "data-particles.dat",
        "data-facets.dat",
        "data-facetsVertices.dat",
        "para-mesh.000.vtk",
    ] {
        assert!(
            d.path().join(format!("pre/LDPMgeo000-{f}")).is_file(),
            "{f}"
        );
    }
    // jax-ldpm reads the facets and vertices with numpy.genfromtxt: no `//` line in them
    let facets = std::fs::read_to_string(d.path().join("pre/LDPMgeo000-data-facets.dat")).unwrap();
    assert!(!facets.contains("//"));
    let b_path = d.path().join("back.tess");
    let r = json(&run(&[
        "import",
        "--ldpm-pre",
        s(&d.path().join("pre")),
        "-o",
        s(&b_path),
        "--json",
    ]));
    assert_eq!(r["ldpm_pre"]["surface_diameter_from"], "facet vertices");
    let m = check_maxima(&r);
    assert!(
        m.iter().all(|&x| x < 1e-12),
        "differences to the exported facets {m:?}"
    );
    let a = load::<Tessellation>(&a_path).unwrap().value;
    let b = load::<Tessellation>(&b_path).unwrap().value;
    // nodes, kinds and tets bit for bit
    assert_eq!(a.nodes.positions, b.nodes.positions);
    assert_eq!(a.nodes.kinds, b.nodes.kinds);
    assert_eq!(a.tets, b.tets);
    assert_eq!(a.tet_neighbors, b.tet_neighbors);
    assert_eq!(a.specimen, b.specimen);
    // the surface diameter is inferred from printed points: equal to rounding
    assert!(max_rel(&a.nodes.diameters, &b.nodes.diameters) < 1e-12);
    assert!((a.d0 - b.d0).abs() < 1e-12 * a.d0);
    let (fa, fb) = (&a.facets, &b.facets);
    assert_eq!(fa.nodes, fb.nodes);
    for (what, x, y) in [
        ("area", fa.area.clone(), fb.area.clone()),
        ("length", fa.length.clone(), fb.length.clone()),
        ("centroid", flat3(&fa.centroid), flat3(&fb.centroid)),
        ("normal", flat3(&fa.normal), flat3(&fb.normal)),
        (
            "sub_volumes",
            fa.sub_volumes.iter().flatten().copied().collect(),
            fb.sub_volumes.iter().flatten().copied().collect(),
        ),
        (
            "cell volume",
            a.cells.volume.clone(),
            b.cells.volume.clone(),
        ),
        ("cell mass", a.cells.mass.clone(), b.cells.mass.clone()),
    ] {
        let e = max_rel(&x, &y);
        assert!(e < 1e-12, "{what}: {e:e}");
    }
    // the boundary sets: the same faces with the same nodes and as many triangles
    assert_eq!(a.boundary.len(), b.boundary.len());
    for (x, y) in a.boundary.iter().zip(&b.boundary) {
        assert_eq!(x.label, y.label);
        let (mut nx, mut ny) = (x.nodes.clone(), y.nodes.clone());
        nx.sort_unstable();
        ny.sort_unstable();
        assert_eq!(nx, ny, "face {}", x.label);
        assert_eq!(x.triangles.len(), y.triangles.len(), "face {}", x.label);
    }
    assert!(b.nodes.kinds.contains(&NodeKind::Vertex));
}

#[test]
fn a_given_tet_list_reproduces_the_delaunay_tessellation() {
    let d = tempfile::tempdir().unwrap();
    let a_path = box_tess(d.path());
    let a = load::<Tessellation>(&a_path).unwrap().value;
    let tets = d.path().join("tets.dat");
    let mut text = String::from("// n0 n1 n2 n3\n# the Delaunay tets of box.tess\n");
    for t in &a.tets {
        text += &format!("{} {} {} {}\r\n", t[0], t[1], t[2], t[3]);
    }
    let b_path = d.path().join("given.tess");
    // tessellates box.particles on the tets of `text`: the report and the .tess
    let on = |text: String| {
        std::fs::write(&tets, text).unwrap();
        let r = json(&run(&[
            s(&d.path().join("box.particles")),
            "--tets",
            s(&tets),
            "-o",
            s(&b_path),
            "--json",
        ]));
        (r, load::<Tessellation>(&b_path).unwrap().value)
    };
    let (r, b) = on(text);
    assert_eq!(r["given_tets"]["reoriented"], 0);
    assert!(a == b, "the tessellation on the given tets differs");

    // a reversed tet is reoriented, and gives the same facets
    let mut text = String::new();
    for (k, t) in a.tets.iter().enumerate() {
        let t = if k == 0 { [t[1], t[0], t[2], t[3]] } else { *t };
        text += &format!("{} {} {} {}\n", t[0], t[1], t[2], t[3]);
    }
    let (r, c) = on(text);
    assert_eq!(r["given_tets"]["reoriented"], 1);
    assert!(max_rel(&a.cells.volume, &c.cells.volume) < 1e-12);
}

#[test]
fn bad_meshes_and_tet_lists_fail_cleanly() {
    let d = tempfile::tempdir().unwrap();
    let a_path = box_tess(d.path());
    let particles = d.path().join("box.particles");
    let out = d.path().join("o.tess");
    let fails = |args: &[&str], needles: &[&str]| {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        for n in needles {
            assert!(e.contains(n), "{args:?}: {e} lacks {n}");
        }
        assert!(!out.exists(), "{args:?} left an output");
    };
    // a directory without a mesh
    let empty = d.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    fails(
        &["import", "--ldpm-pre", s(&empty), "-o", s(&out)],
        &["empty", "-data-nodes.dat"],
    );
    // a copy of the fixture, broken one file at a time
    let copy = d.path().join("mesh");
    std::fs::create_dir(&copy).unwrap();
    let reset = || {
        for e in std::fs::read_dir(TET_FIXTURE).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), copy.join(e.file_name())).unwrap();
        }
    };
    let file = |f: &str| copy.join(format!("LDPMgeo000-{f}"));
    reset();
    std::fs::remove_file(file("data-particles.dat")).unwrap();
    fails(
        &["import", "--ldpm-pre", s(&copy), "-o", s(&out)],
        &["LDPMgeo000-data-particles.dat", "not found"],
    );
    reset();
    let f = std::fs::read_to_string(file("data-facets.dat")).unwrap();
    std::fs::write(
        file("data-facets.dat"),
        f.replacen("0 3 4 5", "0 3 4 x5", 1),
    )
    .unwrap();
    fails(
        &["import", "--ldpm-pre", s(&copy), "-o", s(&out)],
        &["LDPMgeo000-data-facets.dat:22", "`x5`"],
    );
    reset();
    let f = std::fs::read_to_string(file("data-facets.dat")).unwrap();
    let cut: Vec<&str> = f.lines().take(25).collect();
    std::fs::write(file("data-facets.dat"), cut.join("\n")).unwrap();
    fails(
        &["import", "--ldpm-pre", s(&copy), "-o", s(&out)],
        &["LDPMgeo000-data-facets.dat", "facets for 1 tets"],
    );
    reset();
    let f = std::fs::read_to_string(file("data-tets.dat")).unwrap();
    std::fs::write(file("data-tets.dat"), f.replace("0 1 3 2", "0 1 3 7")).unwrap();
    fails(
        &["import", "--ldpm-pre", s(&copy), "-o", s(&out)],
        &["LDPMgeo000-data-tets.dat", "node 7"],
    );

    // tet lists
    let a = load::<Tessellation>(&a_path).unwrap().value;
    let tets = d.path().join("tets.dat");
    let list = |ts: &[[u32; 4]]| {
        let text: String = ts
            .iter()
            .map(|t| format!("{} {} {} {}\n", t[0], t[1], t[2], t[3]))
            .collect();
        std::fs::write(&tets, text).unwrap();
    };
    let args = [s(&particles), "--tets", s(&tets), "-o", s(&out)];
    // a node in no tet
    list(&a.tets[1..]);
    let orphan = a.tets[0]
        .iter()
        .find(|&&i| !a.tets[1..].iter().any(|t| t.contains(&i)));
    if orphan.is_some() {
        fails(&args, &["tets.dat", "in no tet"]);
    }
    // a face of three tets: one tet twice
    let mut twice = a.tets.clone();
    twice.push(a.tets[0]);
    list(&twice);
    fails(&args, &["tets.dat", "three or more tets"]);
    // a flat tet
    let mut flat = a.tets.clone();
    flat[3] = [flat[3][0], flat[3][1], flat[3][1], flat[3][2]];
    list(&flat);
    fails(&args, &["tets.dat", "tet 3", "zero volume"]);
    // an index past the nodes
    let mut far = a.tets.clone();
    far[0][0] = a.nodes.positions.len() as u32;
    list(&far);
    fails(&args, &["tets.dat", "not an index"]);
    // the Delaunay check does not apply to given tets
    list(&a.tets);
    fails(
        &[s(&particles), "--tets", s(&tets), "-o", s(&out), "--check"],
        &["Delaunay check"],
    );
    // export where no directory is
    fails(
        &[
            "export",
            s(&a_path),
            "--ldpm-pre",
            s(&d.path().join("nowhere/LDPMgeo000")),
        ],
        &["--ldpm-pre", "does not exist"],
    );
}
