//! UnstructuredGrid (`.vtu`) meshes and `.pvd` time-series collections (tessellations and
//! solver snapshots).
//!
//! [`UnstructuredMesh`] is a general builder: points, cells of mixed types (vertices, lines,
//! triangles, tetrahedra) and named point/cell arrays of `f32`, `f64`, `i32` or `u8` with any
//! number of components (1 = scalar, 3 = vector). It is written through
//! [`super::write_xml`] (atomic; optional zlib) and reads in ParaView and meshio.
//!
//! ```
//! use ldpm_formats::vtk::{Compression, unstructured::{CellKind, UnstructuredMesh}};
//! let dir = tempfile::tempdir().unwrap();
//! let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
//! let mut m = UnstructuredMesh::new(&pts);
//! m.add_cells(CellKind::Tetra, &[[0u32, 1, 2, 3]]);
//! m.add_cells(CellKind::Triangle, &[[0u32, 1, 2]]);
//! m.point_scalars("mass", vec![1.0f64, 2.0, 3.0, 4.0]);
//! m.cell_scalars("id", vec![0i32, 1]);
//! m.write(&dir.path().join("m.vtu"), Compression::None).unwrap();
//! ```

use std::io::Write;
use std::path::Path;

use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataArray, DataSet, IOBuffer, Piece,
    UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

use super::{Compression, write_xml};
use crate::container::{Error, ErrorKind, write_atomic};

/// The cell types the writer supports (VTK linear cells).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellKind {
    /// One point (`VTK_VERTEX`).
    Vertex,
    /// Two points (`VTK_LINE`).
    Line,
    /// Three points (`VTK_TRIANGLE`).
    Triangle,
    /// Four points, positively oriented (`VTK_TETRA`).
    Tetra,
}

impl CellKind {
    /// Number of points of a cell of this kind.
    pub fn points(self) -> usize {
        match self {
            CellKind::Vertex => 1,
            CellKind::Line => 2,
            CellKind::Triangle => 3,
            CellKind::Tetra => 4,
        }
    }

    fn vtk(self) -> CellType {
        match self {
            CellKind::Vertex => CellType::Vertex,
            CellKind::Line => CellType::Line,
            CellKind::Triangle => CellType::Triangle,
            CellKind::Tetra => CellType::Tetra,
        }
    }
}

/// Values of a data array (flat, components interleaved).
#[derive(Debug, Clone, PartialEq)]
pub enum ArrayData {
    /// 32-bit floats.
    F32(Vec<f32>),
    /// 64-bit floats.
    F64(Vec<f64>),
    /// 32-bit integers.
    I32(Vec<i32>),
    /// Bytes (flags, kinds).
    U8(Vec<u8>),
}

impl ArrayData {
    /// Number of values (all components).
    pub fn len(&self) -> usize {
        match self {
            ArrayData::F32(v) => v.len(),
            ArrayData::F64(v) => v.len(),
            ArrayData::I32(v) => v.len(),
            ArrayData::U8(v) => v.len(),
        }
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn into_buffer(self) -> IOBuffer {
        match self {
            ArrayData::F32(v) => IOBuffer::F32(v),
            ArrayData::F64(v) => IOBuffer::F64(v),
            ArrayData::I32(v) => IOBuffer::I32(v),
            ArrayData::U8(v) => IOBuffer::U8(v),
        }
    }
}

impl From<Vec<f32>> for ArrayData {
    fn from(v: Vec<f32>) -> Self {
        ArrayData::F32(v)
    }
}
impl From<Vec<f64>> for ArrayData {
    fn from(v: Vec<f64>) -> Self {
        ArrayData::F64(v)
    }
}
impl From<Vec<i32>> for ArrayData {
    fn from(v: Vec<i32>) -> Self {
        ArrayData::I32(v)
    }
}
impl From<Vec<u8>> for ArrayData {
    fn from(v: Vec<u8>) -> Self {
        ArrayData::U8(v)
    }
}
impl From<Vec<[f64; 3]>> for ArrayData {
    fn from(v: Vec<[f64; 3]>) -> Self {
        ArrayData::F64(v.into_iter().flatten().collect())
    }
}
impl From<Vec<[f32; 3]>> for ArrayData {
    fn from(v: Vec<[f32; 3]>) -> Self {
        ArrayData::F32(v.into_iter().flatten().collect())
    }
}

/// A named data array attached to the points or the cells.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedArray {
    /// Array name shown in ParaView.
    pub name: String,
    /// Components per point/cell (1 scalar, 3 vector, …).
    pub components: u32,
    /// Values, `components` per entry.
    pub data: ArrayData,
}

/// An unstructured mesh under construction.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UnstructuredMesh {
    /// Point coordinates.
    pub points: Vec<[f64; 3]>,
    /// Concatenated point indices of all cells.
    pub connectivity: Vec<u64>,
    /// End offset of each cell in `connectivity`.
    pub offsets: Vec<u64>,
    /// Type of each cell.
    pub kinds: Vec<CellKind>,
    /// Arrays with one entry per point.
    pub point_data: Vec<NamedArray>,
    /// Arrays with one entry per cell.
    pub cell_data: Vec<NamedArray>,
    /// Title written into the file.
    pub title: String,
}

impl UnstructuredMesh {
    /// A mesh with these points and no cells.
    pub fn new(points: &[[f64; 3]]) -> Self {
        Self {
            points: points.to_vec(),
            title: "ldpmkit".into(),
            ..Self::default()
        }
    }

    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.kinds.len()
    }

    /// Appends one cell.
    ///
    /// # Panics
    /// When `ids.len()` does not match the kind.
    pub fn push_cell(&mut self, kind: CellKind, ids: &[u32]) {
        assert_eq!(
            ids.len(),
            kind.points(),
            "{kind:?} needs {} points",
            kind.points()
        );
        self.connectivity.extend(ids.iter().map(|&i| u64::from(i)));
        self.offsets.push(self.connectivity.len() as u64);
        self.kinds.push(kind);
    }

    /// Appends cells of one kind.
    ///
    /// # Panics
    /// When `N` does not match the kind.
    pub fn add_cells<const N: usize>(&mut self, kind: CellKind, cells: &[[u32; N]]) {
        assert_eq!(N, kind.points(), "{kind:?} needs {} points", kind.points());
        self.connectivity.reserve(N * cells.len());
        self.offsets.reserve(cells.len());
        self.kinds.reserve(cells.len());
        for c in cells {
            self.push_cell(kind, c);
        }
    }

    /// Adds a point array with `components` values per point.
    pub fn point_array(&mut self, name: &str, components: u32, data: impl Into<ArrayData>) {
        self.point_data.push(NamedArray {
            name: name.into(),
            components,
            data: data.into(),
        });
    }

    /// Adds a cell array with `components` values per cell.
    pub fn cell_array(&mut self, name: &str, components: u32, data: impl Into<ArrayData>) {
        self.cell_data.push(NamedArray {
            name: name.into(),
            components,
            data: data.into(),
        });
    }

    /// Adds a scalar point array.
    pub fn point_scalars(&mut self, name: &str, data: impl Into<ArrayData>) {
        self.point_array(name, 1, data);
    }

    /// Adds a 3-vector point array (`Vec<[f64; 3]>`, `Vec<[f32; 3]>` or flat).
    pub fn point_vectors(&mut self, name: &str, data: impl Into<ArrayData>) {
        self.point_array(name, 3, data);
    }

    /// Adds a scalar cell array.
    pub fn cell_scalars(&mut self, name: &str, data: impl Into<ArrayData>) {
        self.cell_array(name, 1, data);
    }

    /// Adds a 3-vector cell array.
    pub fn cell_vectors(&mut self, name: &str, data: impl Into<ArrayData>) {
        self.cell_array(name, 3, data);
    }

    /// Checks that every index and array length agrees with the points and cells.
    pub fn check(&self) -> Result<(), String> {
        let np = self.points.len() as u64;
        if let Some(i) = self.connectivity.iter().find(|&&i| i >= np) {
            return Err(format!("a cell refers to point {i} of {np}"));
        }
        for (what, arrays, n) in [
            ("point", &self.point_data, self.points.len()),
            ("cell", &self.cell_data, self.kinds.len()),
        ] {
            for a in arrays {
                if a.components == 0 || a.data.len() != n * a.components as usize {
                    return Err(format!(
                        "{what} array '{}' has {} values, expected {} × {}",
                        a.name,
                        a.data.len(),
                        n,
                        a.components
                    ));
                }
            }
        }
        Ok(())
    }

    fn attribute(a: NamedArray) -> Attribute {
        let da = if a.components == 3 {
            DataArray::vectors(a.name)
        } else {
            DataArray::scalars(a.name, a.components)
        };
        Attribute::DataArray(da.with_data(a.data.into_buffer()))
    }

    /// The vtkio model of the mesh.
    ///
    /// # Errors
    /// When [`Self::check`] fails.
    pub fn into_vtk(self) -> Result<Vtk, String> {
        self.check()?;
        let points: Vec<f64> = self.points.iter().flatten().copied().collect();
        let piece = UnstructuredGridPiece {
            points: IOBuffer::F64(points),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: self.connectivity,
                    offsets: self.offsets,
                },
                types: self.kinds.iter().map(|k| k.vtk()).collect(),
            },
            data: Attributes {
                point: self.point_data.into_iter().map(Self::attribute).collect(),
                cell: self.cell_data.into_iter().map(Self::attribute).collect(),
            },
        };
        Ok(Vtk {
            version: Version::new_xml(1, 0),
            title: self.title,
            byte_order: ByteOrder::LittleEndian,
            file_path: None,
            data: DataSet::UnstructuredGrid {
                meta: None,
                pieces: vec![Piece::Inline(Box::new(piece))],
            },
        })
    }

    /// Writes the mesh as `.vtu` to `path`, atomically.
    ///
    /// # Errors
    /// [`ErrorKind::Encode`] when the mesh is inconsistent, [`ErrorKind::Io`] on a failed write.
    pub fn write(self, path: &Path, compression: Compression) -> Result<(), Error> {
        let vtk = self.into_vtk().map_err(|e| Error {
            path: path.to_path_buf(),
            kind: ErrorKind::Encode(e),
        })?;
        write_xml(path, vtk, compression)
    }
}

/// Escapes the five XML special characters.
fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// Writes a ParaView collection (`.pvd`) listing `(time, file)` datasets, atomically. File
/// names are written as given (make them relative to the `.pvd`'s folder).
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> Result<(), Error> {
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
        )?;
        writeln!(w, "  <Collection>")?;
        for (t, file) in entries {
            writeln!(
                w,
                r#"    <DataSet timestep="{t:e}" group="" part="0" file="{}"/>"#,
                xml_escape(file)
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> UnstructuredMesh {
        let pts = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
        ];
        let mut m = UnstructuredMesh::new(&pts);
        m.add_cells(CellKind::Tetra, &[[0u32, 1, 2, 3], [1, 2, 3, 4]]);
        m.add_cells(CellKind::Triangle, &[[0u32, 1, 2]]);
        m.push_cell(CellKind::Line, &[0, 4]);
        m.point_scalars("mass", vec![1.0f64, 2.0, 3.0, 4.0, 5.0]);
        m.point_vectors("u", vec![[0.5f32, 0.0, 0.0]; 5]);
        m.cell_scalars("kind", vec![0u8, 0, 1, 2]);
        m.cell_vectors("n", vec![[0.0f64, 0.0, 1.0]; 4]);
        m
    }

    #[test]
    fn mixed_cells_round_trip_through_vtkio() {
        let d = tempfile::tempdir().unwrap();
        for (name, comp) in [
            ("a.vtu", Compression::None),
            ("b.vtu", Compression::Zlib(1)),
        ] {
            let p = d.path().join(name);
            sample().write(&p, comp).unwrap();
            let back = Vtk::import(&p).unwrap();
            let DataSet::UnstructuredGrid { pieces, .. } = back.data else {
                panic!("not an unstructured grid")
            };
            let Piece::Inline(piece) = &pieces[0] else {
                panic!("not inline")
            };
            assert_eq!(piece.num_points(), 5);
            assert_eq!(
                piece.cells.types,
                vec![
                    CellType::Tetra,
                    CellType::Tetra,
                    CellType::Triangle,
                    CellType::Line
                ]
            );
            let (conn, offs) = piece.cells.cell_verts.clone().into_xml();
            assert_eq!(conn, vec![0, 1, 2, 3, 1, 2, 3, 4, 0, 1, 2, 0, 4]);
            assert_eq!(offs, vec![4, 8, 11, 13]);
            assert_eq!(piece.data.point.len(), 2);
            assert_eq!(piece.data.cell.len(), 2);
            let Attribute::DataArray(mass) = &piece.data.point[0] else {
                panic!()
            };
            assert_eq!(mass.name, "mass");
            let v: Vec<f64> = mass.data.clone().into_vec().unwrap();
            assert_eq!(v, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
        }
    }

    #[test]
    fn inconsistent_meshes_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let mut m = sample();
        m.cell_scalars("short", vec![1.0f64]);
        let p = d.path().join("bad.vtu");
        let e = m.write(&p, Compression::None).unwrap_err();
        assert!(e.to_string().contains("short"), "{e}");
        assert!(!p.exists());
        let mut m = sample();
        m.push_cell(CellKind::Vertex, &[9]);
        assert!(m.check().unwrap_err().contains("point 9"));
    }

    #[test]
    fn pvd_lists_the_datasets() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("run.pvd");
        write_pvd(&p, &[(0.0, "s0.vtu".into()), (1.5e-3, "s&1.vtu".into())]).unwrap();
        let t = std::fs::read_to_string(&p).unwrap();
        assert!(t.contains(r#"type="Collection""#));
        assert!(t.contains(r#"timestep="1.5e-3""#), "{t}");
        assert!(t.contains(r#"file="s&amp;1.vtu""#));
        assert_eq!(t.matches("<DataSet").count(), 2);
    }
}
