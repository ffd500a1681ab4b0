//! Readers that are not ours (issue 20): NumPy reads every artifact through `ldpm-npz`, and
//! an LDPM-preprocessor export the way jax-ldpm reads it (`numpy.genfromtxt`, meshio).
//!
//! The tests need python3 (`$LDPMKIT_PYTHON`, else `python3`) with NumPy, meshio and the VTK
//! wheel. Where they are missing a test says so on stderr and skips, so `make test` needs
//! only Rust; with `LDPMKIT_REQUIRE_READERS=1` (set by `.ci/run` once it has installed them
//! into a venv of its own) a skip is a failure.

use std::path::Path;
use std::process::Command;

use ldpm_formats::field::Field;
use ldpm_formats::load;
use ldpm_formats::particles::Particles;
use ldpm_formats::tessellation::Tessellation;
use pipeline_tests::{run_tool as run, small_cube_place};

/// The Python to run: `$LDPMKIT_PYTHON`, else `python3`.
fn python3() -> String {
    std::env::var("LDPMKIT_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// True when python3 imports every module; otherwise says why and skips (or fails where
/// the readers are required).
fn python_has(modules: &[&str], test: &str) -> bool {
    let probe = modules
        .iter()
        .map(|m| format!("import {m}"))
        .collect::<Vec<_>>()
        .join("; ");
    let ok = Command::new(python3())
        .args(["-c", &probe])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        let reason = format!("python3 with {} is not installed here", modules.join(", "));
        if std::env::var("LDPMKIT_REQUIRE_READERS").is_ok_and(|v| v == "1") {
            panic!("{test} was skipped although LDPMKIT_REQUIRE_READERS=1: {reason}");
        }
        eprintln!("SKIPPED {test}: {reason}");
    }
    ok
}

/// Runs a python script with arguments; returns its stdout parsed as JSON.
fn python(script: &str, args: &[&str]) -> serde_json::Value {
    let o = Command::new(python3())
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

/// A field, a particle set and its tessellation of the small seeded cube, in `dir`.
fn artifacts(dir: &Path) -> (String, String, String) {
    let p = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let (field, particles, tess) = (p("a.field"), p("c.particles"), p("c.tess"));
    run(
        "rfgen",
        &["random", "--n", "32", "--seed", "4", "-q", "-o", &field],
    );
    run("place", &small_cube_place(&field, &particles, &[]));
    run("tessellate", &[&particles, "-o", &tess, "-q"]);
    (field, particles, tess)
}

const NPZ_SUMMARY: &str = r#"
import json, sys
import numpy as np
out = {}
for path in sys.argv[1:]:
    z = np.load(path)  # allow_pickle=False: every member is a plain array
    out[path] = {
        "meta": json.loads(str(z["meta"])),
        "arrays": {k: {"shape": list(z[k].shape), "dtype": z[k].dtype.str,
                       "sum": float(z[k].astype(np.float64).sum())}
                   for k in z.files if k != "meta"},
    }
print(json.dumps(out))
"#;

#[test]
fn numpy_reads_every_artifact_as_npz() {
    if !python_has(&["numpy"], "numpy_reads_every_artifact_as_npz") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let (field, particles, tess) = artifacts(d.path());
    let npz = |a: &str, extra: &[&str]| {
        let out = format!("{a}.npz");
        let mut args = vec![a, "-o", &out];
        args.extend_from_slice(extra);
        run("ldpm-npz", &args);
        out
    };
    let (fz, pz, tz) = (
        npz(&field, &[]),
        npz(&particles, &["--compress"]),
        npz(&tess, &[]),
    );
    let r = python(NPZ_SUMMARY, &[&fz, &pz, &tz]);
    let arr = |f: &str, k: &str| r[f]["arrays"][k].clone();
    let shape = |f: &str, k: &str| -> Vec<usize> {
        serde_json::from_value(arr(f, k)["shape"].clone()).unwrap()
    };
    let sum = |f: &str, k: &str| arr(f, k)["sum"].as_f64().unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0);

    let fv = load::<Field>(&field).unwrap().value;
    assert_eq!(
        shape(&fz, "values"),
        vec![fv.shape[2], fv.shape[1], fv.shape[0]]
    );
    assert_eq!(arr(&fz, "values")["dtype"], "<f4");
    let s: f64 = fv.values.iter().map(|&x| x as f64).sum();
    assert!(close(sum(&fz, "values"), s));
    assert_eq!(r[&fz]["meta"]["kind"], "field");

    let pv = load::<Particles>(&particles).unwrap().value;
    assert_eq!(shape(&pz, "positions"), vec![pv.len(), 3]);
    assert!(close(sum(&pz, "diameters"), pv.diameters.iter().sum()));
    let kinds: f64 = pv.kinds.iter().map(|&k| k as u8 as f64).sum();
    assert!(close(sum(&pz, "kinds"), kinds));
    for f in &pv.faces {
        let l = f.label.replace('-', "m").replace('+', "p");
        assert_eq!(
            shape(&pz, &format!("face_{l}_triangles")),
            vec![f.triangles.len(), 3]
        );
    }
    assert_eq!(r[&pz]["meta"]["scheme"], pv.scheme.as_str());

    let tv = load::<Tessellation>(&tess).unwrap().value;
    assert_eq!(shape(&tz, "tets"), vec![tv.tets.len(), 4]);
    assert_eq!(arr(&tz, "tets")["dtype"], "<u4");
    assert_eq!(shape(&tz, "facet_centroid"), vec![tv.facets.len(), 3]);
    assert!(close(sum(&tz, "cell_volume"), tv.cells.volume.iter().sum()));
    assert!(close(sum(&tz, "facet_area"), tv.facets.area.iter().sum()));
    let tets: f64 = tv.tets.iter().flatten().map(|&i| i as f64).sum();
    assert!(close(sum(&tz, "tets"), tets));
    assert_eq!(r[&tz]["meta"]["d0"].as_f64().unwrap(), tv.d0);
    assert_eq!(
        r[&tz]["meta"]["boundary"].as_array().unwrap().len(),
        tv.boundary.len()
    );
    // the same artifact gives the same archive, byte for byte
    let again = format!("{tess}.again.npz");
    run("ldpm-npz", &[&tess, "-o", &again]);
    assert_eq!(std::fs::read(&tz).unwrap(), std::fs::read(&again).unwrap());
}

#[test]
fn an_ldpm_pre_export_reads_as_jax_ldpm_reads_it() {
    if !python_has(
        &["numpy", "meshio"],
        "an_ldpm_pre_export_reads_as_jax_ldpm_reads_it",
    ) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let (_, _, tess) = artifacts(d.path());
    let prefix = d.path().join("LDPMgeo000").to_string_lossy().into_owned();
    run(
        "tessellate",
        &["export", &tess, "--ldpm-pre", &prefix, "-q"],
    );
    // jax-ldpm's examples: facets and vertices through numpy.genfromtxt, the mesh through
    // meshio; the vertex rows of facet (t, k) are columns 1–3 of its facet row
    let r = python(
        r#"
import json, sys
import numpy as np, meshio
p = sys.argv[1]
fd = np.genfromtxt(p + "-data-facets.dat", dtype=float)
fv = np.genfromtxt(p + "-data-facetsVertices.dat", dtype=float)
m = meshio.read(p + "-para-mesh.000.vtk")
tets = m.cells_dict["tetra"]
c = fv[fd[:, 1:4].astype(int)].mean(axis=1)
print(json.dumps({
    "facets": list(fd.shape), "vertices": list(fv.shape), "points": list(m.points.shape),
    "tets": tets.tolist(), "tet_column": bool((fd[:, 0] == np.arange(len(fd)) // 12).all()),
    "centroid_from_vertices": float(np.abs(c - fd[:, 6:9]).max()),
    "unit_p": float(np.abs(np.linalg.norm(fd[:, 9:12], axis=1) - 1).max()),
    "p_dot_q": float(np.abs((fd[:, 9:12] * fd[:, 12:15]).sum(axis=1)).max()),
}))
"#,
        &[&prefix],
    );
    let tv = load::<Tessellation>(&tess).unwrap().value;
    let (nt, nf) = (tv.tets.len(), tv.facets.len());
    assert_eq!(r["facets"], serde_json::json!([nf, 19]));
    assert_eq!(r["vertices"], serde_json::json!([3 * nf, 3]));
    assert_eq!(
        r["points"],
        serde_json::json!([tv.nodes.positions.len(), 3])
    );
    let tets: Vec<[u32; 4]> = serde_json::from_value(r["tets"].clone()).unwrap();
    assert_eq!(tets, tv.tets, "meshio's tetra cells are the .tess tets");
    assert!(nt > 0 && r["tet_column"] == true);
    assert!(r["centroid_from_vertices"].as_f64().unwrap() < 1e-9);
    assert!(r["unit_p"].as_f64().unwrap() < 1e-12);
    assert!(r["p_dot_q"].as_f64().unwrap() < 1e-12);
}

/// Reads every VTK file with the VTK library (the XML reader of each kind) and, for the
/// `.vtu`, with meshio; prints per file the points, the cells and each array's components,
/// first value and VTK's own range of it (of the magnitude for vectors).
const VTK_SUMMARY: &str = r#"
import json, sys
import meshio
# the XML readers alone: no rendering libraries (libGL, X11) needed
from vtkmodules.vtkIOXML import (vtkXMLImageDataReader, vtkXMLPolyDataReader,
                                 vtkXMLUnstructuredGridReader)
from vtkmodules.util.numpy_support import vtk_to_numpy
out = {}
for path in sys.argv[1:]:
    r = {"vti": vtkXMLImageDataReader, "vtp": vtkXMLPolyDataReader,
         "vtu": vtkXMLUnstructuredGridReader}[path.rsplit(".", 1)[1]]()
    r.SetFileName(path)
    r.Update()
    d = r.GetOutput()
    arrays = {}
    for part, data in (("point", d.GetPointData()), ("cell", d.GetCellData())):
        for k in range(data.GetNumberOfArrays()):
            a = data.GetArray(k)
            v = vtk_to_numpy(a)
            arrays[part + ":" + a.GetName()] = {
                "components": a.GetNumberOfComponents(), "tuples": a.GetNumberOfTuples(),
                "range": list(a.GetRange(-1)), "first": float(v.reshape(len(v), -1)[0][0]),
                "type": a.GetDataTypeAsString()}
    f = {"points": d.GetNumberOfPoints(), "cells": d.GetNumberOfCells(), "arrays": arrays,
         "errors": r.GetErrorCode()}
    if path.endswith(".vtu"):
        m = meshio.read(path)
        f["meshio_points"] = len(m.points)
        f["meshio_cells"] = sum(len(c.data) for c in m.cells)
        f["meshio_cell_data"] = sorted(m.cell_data)
        f["meshio_point_data"] = sorted(m.point_data)
    out[path] = f
print(json.dumps(out))
"#;

#[test]
fn every_vtk_file_reads_in_vtk_and_meshio() {
    if !python_has(
        &["vtkmodules.vtkIOXML", "meshio", "numpy"],
        "every_vtk_file_reads_in_vtk_and_meshio",
    ) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let p = |n: &str| d.path().join(n).to_string_lossy().into_owned();
    let (field, particles, tess) = (p("a.field"), p("c.particles"), p("c.tess"));
    let (vti, vtp, vtu) = (p("a.vti"), p("c.vtp"), p("c.vtu"));
    run(
        "rfgen",
        &[
            "random", "--n", "32", "--seed", "4", "-q", "-o", &field, "--vtk", &vti, "--domain",
            "32",
        ],
    );
    let mut place = small_cube_place(&field, &particles, &[]);
    place.extend(["--vtk", vtp.as_str()]);
    run("place", &place);
    // place also writes its particles as an UnstructuredGrid of vertices and face triangles
    let (particles_vtu_set, particles_vtu) = (p("c2.particles"), p("c2.vtu"));
    let mut place = small_cube_place(&field, &particles_vtu_set, &[]);
    place.extend(["--vtk", particles_vtu.as_str()]);
    run("place", &place);
    run(
        "tessellate",
        &[&particles, "-o", &tess, "--vtk", &vtu, "-q"],
    );
    let cfg = p("run.toml");
    std::fs::write(
        &cfg,
        pipeline_tests::SMALL_RUN.replace("no_vtk = true", "vtk_every = 50"),
    )
    .unwrap();
    let out = p("run");
    run(
        "ldpm-run",
        &[
            &tess,
            "--material",
            &pipeline_tests::seed_material(),
            "--config",
            &cfg,
            "-o",
            &out,
            "-q",
        ],
    );
    let mut snaps: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".vtu"))
        .collect();
    snaps.sort();
    let last_facets = snaps
        .iter()
        .rfind(|f| f.contains("facets_"))
        .unwrap()
        .clone();
    let last_nodes = snaps
        .iter()
        .rfind(|f| f.contains("nodes_"))
        .unwrap()
        .clone();
    assert!(snaps.len() >= 4, "{snaps:?}");
    let mut files = vec![vti.clone(), vtp.clone(), particles_vtu.clone(), vtu.clone()];
    files.extend(snaps.iter().cloned());
    let args: Vec<&str> = files.iter().map(String::as_str).collect();
    let r = python(VTK_SUMMARY, &args);
    let tv = load::<Tessellation>(&tess).unwrap().value;
    let (n, nt, nf) = (tv.nodes.positions.len(), tv.tets.len(), tv.facets.len());
    for f in &files {
        assert_eq!(r[f]["errors"], 0, "{f}: the VTK reader reported an error");
        assert!(r[f]["points"].as_u64().unwrap() > 0, "{f}");
    }
    let pv = load::<Particles>(&particles).unwrap().value;
    assert_eq!(r[&vtp]["points"].as_u64().unwrap() as usize, pv.len());
    assert_eq!(
        r[&particles_vtu]["meshio_points"],
        r[&particles_vtu]["points"]
    );
    // the field overlays its 32 mm specimen
    assert_eq!(r[&vti]["points"], 32 * 32 * 32);
    // the tessellation: tets, facets and surface triangles on nodes and construction points
    let nb: usize = tv.boundary.iter().map(|b| b.triangles.len()).sum();
    assert_eq!(r[&vtu]["cells"].as_u64().unwrap() as usize, nt + nf + nb);
    assert_eq!(r[&vtu]["meshio_cells"], r[&vtu]["cells"]);
    assert_eq!(r[&vtu]["arrays"]["cell:area"]["type"], "double");
    // the facet snapshot: one triangle per facet, damage and ids, warpable
    let fa = &r[&last_facets];
    assert_eq!(fa["cells"].as_u64().unwrap() as usize, nf);
    assert_eq!(fa["meshio_cells"].as_u64().unwrap() as usize, nf);
    for a in [
        "cell:damage",
        "cell:cracked",
        "cell:crack_opening_mm",
        "cell:tet_id",
        "cell:node_IJ",
        "cell:facet_id",
        "point:displacement_mm",
    ] {
        assert!(fa["arrays"].get(a).is_some(), "{last_facets}: no {a}");
    }
    assert_eq!(fa["arrays"]["cell:node_IJ"]["components"], 2);
    let tet_range = &fa["arrays"]["cell:tet_id"]["range"];
    assert_eq!(tet_range[1].as_f64().unwrap() as usize, nt - 1);
    // the node snapshot: diameters (the .tess's) and ids
    let no = &r[&last_nodes];
    assert_eq!(no["points"].as_u64().unwrap() as usize, n);
    let dmax = tv.nodes.diameters.iter().copied().fold(0.0, f64::max);
    let dr = &no["arrays"]["point:diameter_mm"]["range"];
    assert!((dr[1].as_f64().unwrap() - dmax).abs() < 1e-12 * dmax);
    assert_eq!(no["arrays"]["point:node_id"]["range"][1], (n - 1) as f64);
    // the range metadata as VTK computes it (the magnitude for vectors) equals ours
    let ours = ranges_in(&last_nodes);
    for (name, (lo, hi)) in ours {
        let vr = &no["arrays"][format!("point:{name}")]["range"];
        let (vlo, vhi) = (vr[0].as_f64().unwrap(), vr[1].as_f64().unwrap());
        let tol = 1e-6 * vhi.abs().max(1e-30);
        assert!(
            (vlo - lo).abs() <= tol && (vhi - hi).abs() <= tol,
            "{name}: written {lo}..{hi}, VTK {vlo}..{vhi}"
        );
    }
}

/// The `RangeMin`/`RangeMax` our writer put on each point array of a `.vtu`.
fn ranges_in(path: &str) -> Vec<(String, (f64, f64))> {
    let bytes = std::fs::read(path).unwrap();
    let end = bytes
        .windows(14)
        .position(|w| w == b"<AppendedData ")
        .unwrap();
    let xml = String::from_utf8_lossy(&bytes[..end]).into_owned();
    let point = &xml[xml.find("<PointData>").unwrap()..xml.find("</PointData>").unwrap()];
    let attr = |tag: &str, key: &str| -> Option<String> {
        let k = format!(r#"{key}=""#);
        let i = tag.find(&k)? + k.len();
        Some(tag[i..i + tag[i..].find('"')?].to_string())
    };
    point
        .split("<DataArray")
        .skip(1)
        .filter_map(|tag| {
            let name = attr(tag, "Name")?;
            let lo = attr(tag, "RangeMin")?.parse().ok()?;
            let hi = attr(tag, "RangeMax")?.parse().ok()?;
            Some((name, (lo, hi)))
        })
        .collect()
}
