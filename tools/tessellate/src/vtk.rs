//! The `.vtu` of a tessellation: one UnstructuredGrid with three kinds of cells, told
//! apart by the cell array `kind` (threshold on it in ParaView):
//!
//! * `kind = 0`: the tets (on the node points);
//! * `kind = 1`: the facet triangles (on the 11 construction points of their tet: six edge
//!   points, four face points, the tet point), with `area`
//!   (projected), `length`, `normal` (n, I → J), `sub_volume` (V_I + V_J) and one array per
//!   material property (`mult_<property>`);
//! * `kind = 2`: the surface triangles of the boundary sets, with `face` = the index of the
//!   set in the artifact (`x-`, `x+`, … in file order; −1 elsewhere).
//!
//! Point arrays: `mass`, `cell_volume`, `diameter`, `node_kind` (0 vertex, 1 edge, 2 face,
//! 3 interior; 255 for construction points). Cell arrays that do not apply to a kind hold 0
//! (−1 for indices, 1 for multipliers). Geometry (points, areas, lengths, volumes, normals,
//! masses, diameters) is `f64`, the values of the `.tess`; the file is zlib-compressed.

use std::path::Path;

use ldpm_formats::Error;
use ldpm_formats::tessellation::Tessellation;
use ldpm_formats::vtk::Compression;
use ldpm_formats::vtk::unstructured::{CellKind, UnstructuredMesh};

use crate::ldpm::{FACETS, TetPoints, facet_is_tfe};
use crate::predicates::det6;

/// The mesh model of a tessellation (see the module docs for its arrays).
pub fn mesh(tess: &Tessellation, points: &[TetPoints]) -> UnstructuredMesh {
    let n = tess.nodes.positions.len();
    let nt = tess.tets.len();
    let nf = tess.facets.len();
    let nb: usize = tess.boundary.iter().map(|b| b.triangles.len()).sum();
    let mut pts = tess.nodes.positions.clone();
    pts.reserve(11 * nt);
    for p in points {
        pts.extend_from_slice(&p.e);
        pts.extend_from_slice(&p.f);
        pts.push(p.t);
    }
    let mut m = UnstructuredMesh::new(&pts);
    m.title = "ldpmkit tessellation".into();
    m.add_cells(CellKind::Tetra, &tess.tets);
    let mut facet_cells: Vec<[u32; 3]> = Vec::with_capacity(nf);
    for (t, v) in tess.tets.iter().enumerate() {
        let base = (n + 11 * t) as u32;
        for (fi, &(e, k)) in FACETS.iter().enumerate() {
            let (tp, fp, ep) = (base + 10, base + 6 + k as u32, base + e as u32);
            facet_cells.push(if facet_is_tfe(*v, fi) {
                [tp, fp, ep]
            } else {
                [tp, ep, fp]
            });
        }
    }
    m.add_cells(CellKind::Triangle, &facet_cells);
    let mut face = Vec::with_capacity(nt + nf + nb);
    face.resize(nt + nf, -1i32);
    for (k, b) in tess.boundary.iter().enumerate() {
        m.add_cells(CellKind::Triangle, &b.triangles);
        face.extend(std::iter::repeat_n(k as i32, b.triangles.len()));
    }
    let total = nt + nf + nb;

    let mut kind = vec![0u8; nt];
    kind.resize(nt + nf, 1);
    kind.resize(total, 2);
    let mut tet = Vec::with_capacity(total);
    tet.extend(0..nt as i32);
    tet.extend(tess.facets.tet.iter().map(|&t| t as i32));
    tet.resize(total, -1);
    let pad = |mut v: Vec<f64>, fill: f64| {
        v.resize(total, fill);
        v
    };
    let mut volume = Vec::with_capacity(total);
    for v in &tess.tets {
        let x = v.map(|i| tess.nodes.positions[i as usize]);
        volume.push(det6(&x[0], &x[1], &x[2], &x[3]) / 6.0);
    }
    let mut area = vec![0.0; nt];
    area.extend(&tess.facets.area);
    let mut length = vec![0.0; nt];
    length.extend(&tess.facets.length);
    let mut sub_volume = vec![0.0; nt];
    sub_volume.extend(tess.facets.sub_volumes.iter().map(|v| v[0] + v[1]));
    let mut normal = vec![[0.0f64; 3]; nt];
    normal.extend(tess.facets.normal.iter().copied());
    normal.resize(total, [0.0; 3]);

    m.cell_scalars("kind", kind);
    m.cell_scalars("tet", tet);
    m.cell_scalars("face", face);
    m.cell_scalars("tet_volume", pad(volume, 0.0));
    m.cell_scalars("area", pad(area, 0.0));
    m.cell_scalars("length", pad(length, 0.0));
    m.cell_scalars("sub_volume", pad(sub_volume, 0.0));
    m.cell_vectors("normal", normal);
    for mat in &tess.materials {
        let mut v = vec![1.0; nt];
        v.extend(&mat.multipliers);
        m.cell_scalars(&format!("mult_{}", mat.property), pad(v, 1.0));
    }

    let np = pts.len();
    let extend = |v: &[f64], fill: f64| {
        let mut out = v.to_vec();
        out.resize(np, fill);
        out
    };
    m.point_scalars("mass", extend(&tess.cells.mass, 0.0));
    m.point_scalars("cell_volume", extend(&tess.cells.volume, 0.0));
    m.point_scalars("diameter", extend(&tess.nodes.diameters, 0.0));
    let mut nk: Vec<u8> = tess.nodes.kinds.iter().map(|k| *k as u8).collect();
    nk.resize(np, 255);
    m.point_scalars("node_kind", nk);
    m
}

/// Writes the tessellation's `.vtu` (appended binary, zlib level 1 in parallel blocks).
pub fn write_vtu(path: &Path, tess: &Tessellation, points: &[TetPoints]) -> Result<(), Error> {
    mesh(tess, points).write(path, Compression::Zlib(1))
}
