//! A placed cylinder (curved mantle, irregular surface nodes from `place`). The Delaunay
//! tetrahedralization fills the lens between the mantle's triangulation and the convex hull
//! with thin tets of four mantle nodes (up to the height long); `tessellate` removes them
//! by default, and with `--keep-face-tets` it pulls their construction points inside so
//! that no facet is inverted either way (docs/tessellate.md, "Curved faces").

use pipeline_tests::run_tool as run;

fn report(path: &str) -> serde_json::Value {
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    json["report"].clone()
}

#[test]
fn placed_cylinder_has_no_inverted_facets() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    run(
        "place",
        &[
            "--shape",
            "cylinder",
            "--diameter",
            "60",
            "--height",
            "120",
            "--d0",
            "4",
            "--da",
            "8",
            "--seed",
            "3",
            "-q",
            "-o",
            &p("c.particles"),
        ],
    );

    // default: the tets on the mantle alone are removed
    run(
        "tessellate",
        &[
            &p("c.particles"),
            "-o",
            &p("c.tess"),
            "--report",
            &p("r.json"),
            "-q",
        ],
    );
    let r = report(&p("r.json"));
    let q = &r["facet_quality"];
    let removed = &r["face_tets"];
    // the hard case is present: long thin lenses along the mantle
    assert!(removed["removed"].as_u64().unwrap() > 100, "{r}");
    assert!(removed["longest_edge"].as_f64().unwrap() > 30.0, "{r}");
    assert_eq!(q["inverted"].as_u64().unwrap(), 0, "{r}");
    assert_eq!(q["negative_sub_volumes"].as_u64().unwrap(), 0, "{r}");
    assert_eq!(r["surface_slivers"].as_u64().unwrap(), 0, "{r}");
    // the cells tile the kept tets, and those fill the surface triangulation of `place`
    assert!(r["cell_vs_mesh"].as_f64().unwrap().abs() < 1e-9, "{r}");
    let mesh = r["mesh_volume"].as_f64().unwrap();
    let surf = r["surface_mesh_volume"].as_f64().unwrap();
    assert!(((mesh - surf) / surf).abs() < 1e-4, "{mesh} vs {surf}");
    assert!(mesh < r["hull_volume"].as_f64().unwrap());

    // kept: the thin tets' construction points are pulled inside, still nothing inverted
    run(
        "tessellate",
        &[
            &p("c.particles"),
            "-o",
            &p("k.tess"),
            "--keep-face-tets",
            "--report",
            &p("k.json"),
            "-q",
        ],
    );
    let k = report(&p("k.json"));
    let q = &k["facet_quality"];
    assert_eq!(k["face_tets"]["removed"].as_u64().unwrap(), 0, "{k}");
    assert!(k["surface_slivers"].as_u64().unwrap() > 100, "{k}");
    assert!(q["repaired_tet_points"].as_u64().unwrap() > 0, "{k}");
    assert_eq!(q["inverted"].as_u64().unwrap(), 0, "{k}");
    assert_eq!(q["negative_sub_volumes"].as_u64().unwrap(), 0, "{k}");
    assert!(k["cell_vs_hull"].as_f64().unwrap().abs() < 1e-9, "{k}");
}
