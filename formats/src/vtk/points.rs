//! PolyData point clouds (`.vtp`): particles with diameter, kind and intensity, to glyph in
//! ParaView. (Written by the `place` stage.)
//!
//! One `Verts` cell per node (so ParaView shows the points without a filter) and, after
//! them, one `Polys` triangle per surface triangle of every face.
//!
//! Point data: `diameter` (Float64, mm; 0 for surface nodes, as in the artifact),
//! `glyph_diameter` (Float64, mm; the diameter, or the fictitious 1.1·d_0 the tessellation
//! gives surface nodes, so that glyphs show them), `kind` (UInt8: 0 vertex, 1 edge, 2 face,
//! 3 interior) and `intensity` (Float32, the field value at the node, 0 without a field).
//! Cell data: `face` (Int32: −1 for the vertex cells, else the index of the triangle's face
//! in [`Particles::faces`]). To see the particles, apply ParaView's *Glyph* filter with a
//! sphere, scale array `glyph_diameter`, scale factor 1.
//!
//! meshio cannot read PolyData, so [`write_particles_vtk`] also writes the same content as an
//! UnstructuredGrid (`.vtu`: one `VERTEX` cell per node, then the `TRIANGLE`s), chosen by
//! the file extension.

use std::path::Path;

use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataArray, DataSet, Piece, PolyDataPiece,
    UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

use crate::container::Error;
use crate::particles::{NodeKind, Particles};
use crate::vtk::{Compression, write_xml};

/// Fictitious diameter of surface nodes in units of d_0 (`ldpm-reference.md` §5.1), used
/// for `glyph_diameter`.
pub const SURFACE_NODE_GLYPH_FACTOR: f64 = 1.1;

/// Points, triangle connectivity and attributes shared by both models.
struct Parts {
    points: Vec<f64>,
    triangles: Vec<u64>,
    data: Attributes,
}

fn parts(p: &Particles) -> Parts {
    let n = p.len();
    let points: Vec<f64> = p.positions.iter().flatten().copied().collect();
    let mut triangles = Vec::new();
    let mut face_id: Vec<i32> = vec![-1; n];
    for (fi, f) in p.faces.iter().enumerate() {
        for t in &f.triangles {
            triangles.extend(t.iter().map(|&i| i as u64));
            face_id.push(fi as i32);
        }
    }
    let glyph: Vec<f64> = p
        .diameters
        .iter()
        .zip(&p.kinds)
        .map(|(&d, k)| {
            if *k == NodeKind::Interior {
                d
            } else {
                SURFACE_NODE_GLYPH_FACTOR * p.grading.d0
            }
        })
        .collect();
    let kinds: Vec<u8> = p.kinds.iter().map(|&k| k as u8).collect();
    let data = Attributes {
        point: vec![
            Attribute::DataArray(DataArray::scalars("diameter", 1).with_data(p.diameters.clone())),
            Attribute::DataArray(DataArray::scalars("glyph_diameter", 1).with_data(glyph)),
            Attribute::DataArray(DataArray::scalars("kind", 1).with_data(kinds)),
            Attribute::DataArray(DataArray::scalars("intensity", 1).with_data(p.intensity.clone())),
        ],
        cell: vec![Attribute::DataArray(
            DataArray::scalars("face", 1).with_data(face_id),
        )],
    };
    Parts {
        points,
        triangles,
        data,
    }
}

fn vtk(data: DataSet) -> Vtk {
    Vtk {
        version: Version::new_xml(1, 0),
        title: String::from("ldpmkit particles"),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data,
    }
}

/// The PolyData model of a particle set (see the module documentation for the arrays).
pub fn particles_to_poly_data(p: &Particles) -> Vtk {
    let n = p.len() as u64;
    let Parts {
        points,
        triangles,
        data,
    } = parts(p);
    let ntri = triangles.len() as u64 / 3;
    let verts = VertexNumbers::XML {
        connectivity: (0..n).collect(),
        offsets: (1..=n).collect(),
    };
    let polys = (ntri > 0).then(|| VertexNumbers::XML {
        connectivity: triangles,
        offsets: (1..=ntri).map(|k| 3 * k).collect(),
    });
    vtk(DataSet::PolyData {
        meta: None,
        pieces: vec![Piece::Inline(Box::new(PolyDataPiece {
            points: points.into(),
            verts: Some(verts),
            lines: None,
            polys,
            strips: None,
            data,
        }))],
    })
}

/// The same content as an UnstructuredGrid (`VERTEX` cells, then `TRIANGLE`s), for readers
/// without PolyData support such as meshio.
pub fn particles_to_unstructured(p: &Particles) -> Vtk {
    let n = p.len() as u64;
    let Parts {
        points,
        triangles,
        data,
    } = parts(p);
    let ntri = triangles.len() as u64 / 3;
    let mut connectivity: Vec<u64> = (0..n).collect();
    connectivity.extend(triangles);
    let offsets: Vec<u64> = (1..=n).chain((1..=ntri).map(|k| n + 3 * k)).collect();
    let mut types = vec![CellType::Vertex; n as usize];
    types.resize((n + ntri) as usize, CellType::Triangle);
    vtk(DataSet::UnstructuredGrid {
        meta: None,
        pieces: vec![Piece::Inline(Box::new(UnstructuredGridPiece {
            points: points.into(),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity,
                    offsets,
                },
                types,
            },
            data,
        }))],
    })
}

/// Writes a particle set as `.vtp` (PolyData) or `.vtu` (UnstructuredGrid), chosen by the
/// extension (`.vtp` when it is neither), zlib level 1, atomically.
pub fn write_particles_vtk(path: &Path, p: &Particles) -> Result<(), Error> {
    let vtu = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("vtu"));
    let model = if vtu {
        particles_to_unstructured(p)
    } else {
        particles_to_poly_data(p)
    };
    write_xml(path, model, Compression::Zlib(1))
}

/// Writes a particle set as `.vtp` (zlib level 1), atomically.
pub fn write_particles_vtp(path: &Path, p: &Particles) -> Result<(), Error> {
    write_xml(path, particles_to_poly_data(p), Compression::Zlib(1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Grading, Specimen, SurfaceFace};

    fn tiny() -> Particles {
        Particles {
            specimen: Specimen::Cube { edge: 10.0 },
            grading: Grading {
                fuller_n: 0.5,
                d0: 2.0,
                da: 4.0,
            },
            aggregate_fraction: 0.7,
            target_volume: 100.0,
            placed_volume: 50.0,
            scheme: "irpp".into(),
            gap_factor: 0.1,
            positions: vec![
                [0.0, 0.0, 0.0],
                [10.0, 0.0, 0.0],
                [0.0, 10.0, 0.0],
                [5.0, 5.0, 5.0],
            ],
            diameters: vec![0.0, 0.0, 0.0, 3.0],
            kinds: vec![
                NodeKind::Vertex,
                NodeKind::Vertex,
                NodeKind::Vertex,
                NodeKind::Interior,
            ],
            intensity: vec![0.5, 0.25, 0.0, 1.5],
            faces: vec![SurfaceFace {
                label: "z-".into(),
                nodes: vec![0, 1, 2],
                triangles: vec![[0, 2, 1]],
            }],
            zoning: None,
        }
    }

    #[test]
    fn vtu_variant_has_vertex_and_triangle_cells() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("p.vtu");
        write_particles_vtk(&path, &tiny()).unwrap();
        let back = Vtk::import(&path).unwrap();
        let DataSet::UnstructuredGrid { pieces, .. } = back.data else {
            panic!("not an unstructured grid")
        };
        let Piece::Inline(piece) = &pieces[0] else {
            panic!("not inline")
        };
        assert_eq!(
            piece.cells.types,
            [
                CellType::Vertex,
                CellType::Vertex,
                CellType::Vertex,
                CellType::Vertex,
                CellType::Triangle
            ]
        );
        assert_eq!(piece.data.point.len(), 4);
    }

    #[test]
    fn vtp_reads_back_with_all_arrays() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("p.vtp");
        let p = tiny();
        write_particles_vtp(&path, &p).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.contains("PolyData") && text.contains("NumberOfPoints=\"4\""),
            "{}",
            &text[..300]
        );
        assert!(text.contains("NumberOfVerts=\"4\"") && text.contains("NumberOfPolys=\"1\""));
        let back = Vtk::import(&path).unwrap();
        let DataSet::PolyData { pieces, .. } = back.data else {
            panic!("not poly data")
        };
        let Piece::Inline(piece) = &pieces[0] else {
            panic!("not inline")
        };
        let pts: Vec<f64> = piece.points.clone().into_vec().unwrap();
        assert_eq!(
            pts,
            p.positions.iter().flatten().copied().collect::<Vec<_>>()
        );
        let names: Vec<&str> = piece
            .data
            .point
            .iter()
            .map(|a| match a {
                Attribute::DataArray(d) => d.name.as_str(),
                Attribute::Field { name, .. } => name.as_str(),
            })
            .collect();
        assert_eq!(names, ["diameter", "glyph_diameter", "kind", "intensity"]);
        let Attribute::DataArray(g) = &piece.data.point[1] else {
            panic!()
        };
        let g: Vec<f64> = g.data.clone().into_vec().unwrap();
        let s = SURFACE_NODE_GLYPH_FACTOR * 2.0;
        assert_eq!(g, [s, s, s, 3.0]);
        let Attribute::DataArray(f) = &piece.data.cell[0] else {
            panic!()
        };
        let f: Vec<i32> = f.data.clone().into_vec().unwrap();
        assert_eq!(f, [-1, -1, -1, -1, 0]);
    }
}
