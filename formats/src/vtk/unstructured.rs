//! UnstructuredGrid (`.vtu`) meshes and `.pvd` time-series collections (tessellations and
//! solver snapshots).
//!
//! [`UnstructuredMesh`] is a general builder: points, cells of mixed types (vertices, lines,
//! triangles, tetrahedra) and named point/cell arrays of `f32`, `f64`, `i32` or `u8` with any
//! number of components (1 = scalar, 3 = vector). [`UnstructuredMesh::write`] writes it as VTK
//! XML with appended binary data (atomic; optional zlib), which ParaView, the VTK library and
//! meshio read.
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

use super::Compression;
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

    /// The VTK cell type number.
    fn vtk_id(self) -> u8 {
        match self {
            CellKind::Vertex => 1,
            CellKind::Line => 3,
            CellKind::Triangle => 5,
            CellKind::Tetra => 10,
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

    /// Writes the mesh as `.vtu` to `path`, atomically: VTK XML with the arrays appended as
    /// raw binary after the XML (no base64), each array zlib-compressed in blocks
    /// (`vtkZLibDataCompressor`, 64-bit headers) with [`Compression::Zlib`], or stored raw
    /// with [`Compression::None`]. The blocks are compressed in parallel and in a fixed
    /// order, so the bytes do not depend on the thread count. Every array carries
    /// `RangeMin`/`RangeMax` as VTK's own writers set them: the value range of a scalar,
    /// the range of the magnitude of a vector.
    ///
    /// # Errors
    /// [`ErrorKind::Encode`] when the mesh is inconsistent, [`ErrorKind::Io`] on a failed write.
    pub fn write(self, path: &Path, compression: Compression) -> Result<(), Error> {
        self.check().map_err(|e| Error {
            path: path.to_path_buf(),
            kind: ErrorKind::Encode(e),
        })?;
        let level = match compression {
            Compression::None => None,
            Compression::Zlib(l) => Some(l.clamp(1, 9)),
        };
        let np = self.points.len();
        let nc = self.kinds.len();
        let types: Vec<u8> = self.kinds.iter().map(|k| k.vtk_id()).collect();
        // the appended bytes of every array, in the order of the XML
        let mut blobs: Vec<Vec<u8>> = Vec::new();
        let mut offset = 0usize;
        let mut array = |name: &str, comps: u32, data: Values<'_>| {
            let (ty, bytes, range) = data.encode(comps);
            let blob = appended(&bytes, level);
            let mut a = format!(
                r#"<DataArray type="{ty}" Name="{}" NumberOfComponents="{comps}" format="appended" offset="{offset}""#,
                xml_escape(name)
            );
            if let Some((lo, hi)) = range {
                a += &format!(r#" RangeMin="{lo:e}" RangeMax="{hi:e}""#);
            }
            a += "/>";
            offset += blob.len();
            blobs.push(blob);
            a
        };
        let mut xml = String::new();
        xml += "<?xml version=\"1.0\"?>\n";
        xml += r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64""#;
        if level.is_some() {
            xml += r#" compressor="vtkZLibDataCompressor""#;
        }
        xml += ">\n";
        xml += &format!(
            "  <!-- {} -->\n",
            xml_escape(&self.title).replace("--", "- -")
        );
        xml += "  <UnstructuredGrid>\n";
        xml += &format!(r#"    <Piece NumberOfPoints="{np}" NumberOfCells="{nc}">"#);
        xml += "\n";
        for (tag, arrays) in [
            ("PointData", &self.point_data),
            ("CellData", &self.cell_data),
        ] {
            xml += &format!("      <{tag}>\n");
            for a in arrays {
                xml += &format!(
                    "        {}\n",
                    array(&a.name, a.components, Values::of(&a.data))
                );
            }
            xml += &format!("      </{tag}>\n");
        }
        xml += "      <Points>\n";
        xml += &format!(
            "        {}\n",
            array("Points", 3, Values::F64(self.points.as_flattened()))
        );
        xml += "      </Points>\n      <Cells>\n";
        xml += &format!(
            "        {}\n",
            array("connectivity", 1, Values::Ids(&self.connectivity))
        );
        xml += &format!(
            "        {}\n",
            array("offsets", 1, Values::Ids(&self.offsets))
        );
        xml += &format!("        {}\n", array("types", 1, Values::U8(&types)));
        xml += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n";
        xml += "  <AppendedData encoding=\"raw\">\n   _";
        write_atomic(path, |w| {
            w.write_all(xml.as_bytes())?;
            for b in &blobs {
                w.write_all(b)?;
            }
            w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
        })
    }
}

/// The values of one array, borrowed, for [`UnstructuredMesh::write`].
enum Values<'a> {
    F32(&'a [f32]),
    F64(&'a [f64]),
    I32(&'a [i32]),
    /// Point indices and offsets, written as `Int64` (they are below 2⁶³).
    Ids(&'a [u64]),
    U8(&'a [u8]),
}

impl<'a> Values<'a> {
    fn of(d: &'a ArrayData) -> Self {
        match d {
            ArrayData::F32(v) => Values::F32(v),
            ArrayData::F64(v) => Values::F64(v),
            ArrayData::I32(v) => Values::I32(v),
            ArrayData::U8(v) => Values::U8(v),
        }
    }

    /// The VTK type name, the little-endian bytes and the range VTK writes (of the values
    /// for one component, of the magnitudes for several; `None` when empty or not finite).
    fn encode(&self, comps: u32) -> (&'static str, Vec<u8>, Option<(f64, f64)>) {
        fn range(v: impl Iterator<Item = f64>, comps: usize) -> Option<(f64, f64)> {
            let mut v = v.peekable();
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            while v.peek().is_some() {
                let m = if comps == 1 {
                    v.next().unwrap_or(f64::NAN)
                } else {
                    v.by_ref().take(comps).map(|x| x * x).sum::<f64>().sqrt()
                };
                if m.is_finite() {
                    lo = lo.min(m);
                    hi = hi.max(m);
                }
            }
            (lo <= hi).then_some((lo, hi))
        }
        let c = comps as usize;
        match self {
            Values::F32(v) => (
                "Float32",
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                range(v.iter().map(|&x| x as f64), c),
            ),
            Values::F64(v) => (
                "Float64",
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                range(v.iter().copied(), c),
            ),
            Values::I32(v) => (
                "Int32",
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                range(v.iter().map(|&x| x as f64), c),
            ),
            Values::Ids(v) => (
                "Int64",
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
                range(v.iter().map(|&x| x as f64), c),
            ),
            Values::U8(v) => ("UInt8", v.to_vec(), range(v.iter().map(|&x| x as f64), c)),
        }
    }
}

/// Uncompressed bytes per zlib block (VTK's reader takes any size from the header).
const BLOCK: usize = 1 << 18;

/// An array's bytes as VTK appends them: a 64-bit byte count then the bytes; or, with a
/// zlib level, the `vtkZLibDataCompressor` header (blocks, block size, last block's size,
/// each block's compressed size; 64-bit) then the blocks, compressed in parallel.
fn appended(bytes: &[u8], level: Option<u32>) -> Vec<u8> {
    use rayon::prelude::*;
    let Some(level) = level else {
        let mut out = Vec::with_capacity(8 + bytes.len());
        out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        out.extend_from_slice(bytes);
        return out;
    };
    let blocks: Vec<Vec<u8>> = bytes
        .par_chunks(BLOCK)
        .map(|b| {
            let mut z = flate2::write::ZlibEncoder::new(
                Vec::with_capacity(b.len() / 2 + 64),
                flate2::Compression::new(level),
            );
            z.write_all(b).expect("writing to memory");
            z.finish().expect("writing to memory")
        })
        .collect();
    let n = blocks.len();
    // a full last block is written as its size (VTK reads 0 and BLOCK alike; meshio and
    // other readers take it literally)
    let last = match bytes.len() % BLOCK {
        0 if n > 0 => BLOCK,
        r => r,
    };
    let mut out = Vec::with_capacity(8 * (3 + n) + blocks.iter().map(Vec::len).sum::<usize>());
    for h in [n as u64, BLOCK as u64, last as u64] {
        out.extend_from_slice(&h.to_le_bytes());
    }
    for b in &blocks {
        out.extend_from_slice(&(b.len() as u64).to_le_bytes());
    }
    for b in &blocks {
        out.extend_from_slice(b);
    }
    out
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

    /// One decoded array: name, VTK type, components, bytes, the range attributes written.
    type Decoded = (String, String, u32, Vec<u8>, Option<(f64, f64)>);

    /// Decodes every array of a `.vtu` this writer made.
    fn decode(path: &Path) -> Vec<Decoded> {
        use std::io::Read;
        let bytes = std::fs::read(path).unwrap();
        let app = bytes
            .windows(13)
            .position(|w| w == b"<AppendedData")
            .unwrap();
        let us = app + bytes[app..].iter().position(|&b| b == b'_').unwrap() + 1;
        let xml = String::from_utf8_lossy(&bytes[..us]).into_owned();
        let zlib = xml.contains("vtkZLibDataCompressor");
        assert!(xml.contains(r#"header_type="UInt64""#));
        let attr = |tag: &str, key: &str| -> Option<String> {
            let k = format!(r#" {key}=""#);
            let i = tag.find(&k)? + k.len();
            Some(tag[i..i + tag[i..].find('"')?].to_string())
        };
        let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap()) as usize;
        xml.split("<DataArray")
            .skip(1)
            .map(|tag| {
                let off = us + attr(tag, "offset").unwrap().parse::<usize>().unwrap();
                let data = if zlib {
                    let nb = u64_at(off);
                    let sizes: Vec<usize> = (0..nb).map(|k| u64_at(off + 24 + 8 * k)).collect();
                    let mut p = off + 24 + 8 * nb;
                    let mut out = Vec::new();
                    for s in sizes {
                        flate2::read::ZlibDecoder::new(&bytes[p..p + s])
                            .read_to_end(&mut out)
                            .unwrap();
                        p += s;
                    }
                    out
                } else {
                    let n = u64_at(off);
                    bytes[off + 8..off + 8 + n].to_vec()
                };
                let range = attr(tag, "RangeMin")
                    .zip(attr(tag, "RangeMax"))
                    .map(|(a, b)| (a.parse().unwrap(), b.parse().unwrap()));
                (
                    attr(tag, "Name").unwrap(),
                    attr(tag, "type").unwrap(),
                    attr(tag, "NumberOfComponents").unwrap().parse().unwrap(),
                    data,
                    range,
                )
            })
            .collect()
    }

    fn f64s(b: &[u8]) -> Vec<f64> {
        b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    fn i64s(b: &[u8]) -> Vec<i64> {
        b.chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    #[test]
    fn mixed_cells_round_trip_raw_and_compressed() {
        let d = tempfile::tempdir().unwrap();
        for (name, comp) in [
            ("a.vtu", Compression::None),
            ("b.vtu", Compression::Zlib(1)),
        ] {
            let p = d.path().join(name);
            sample().write(&p, comp).unwrap();
            let arrays = decode(&p);
            let get = |n: &str| arrays.iter().find(|a| a.0 == n).unwrap().clone();
            let text = String::from_utf8_lossy(&std::fs::read(&p).unwrap()).into_owned();
            assert!(text.contains(r#"NumberOfPoints="5" NumberOfCells="4""#));
            assert_eq!(get("types").3, vec![10, 10, 5, 3]);
            assert_eq!(
                i64s(&get("connectivity").3),
                vec![0, 1, 2, 3, 1, 2, 3, 4, 0, 1, 2, 0, 4]
            );
            assert_eq!(i64s(&get("offsets").3), vec![4, 8, 11, 13]);
            let mass = get("mass");
            assert_eq!((mass.1.as_str(), mass.2), ("Float64", 1));
            assert_eq!(f64s(&mass.3), vec![1.0, 2.0, 3.0, 4.0, 5.0]);
            assert_eq!(mass.4, Some((1.0, 5.0)));
            let pts = get("Points");
            assert_eq!(f64s(&pts.3)[12..15], [1.0, 1.0, 1.0]);
            // a vector's range is the range of its magnitude, as VTK writes it
            assert_eq!(pts.4, Some((0.0, 3f64.sqrt())));
            assert_eq!(get("u").4, Some((0.5, 0.5)));
            assert_eq!(get("kind").3, vec![0, 0, 1, 2]);
        }
    }

    #[test]
    fn large_arrays_span_several_blocks_and_do_not_depend_on_threads() {
        let d = tempfile::tempdir().unwrap();
        let n = 3 * BLOCK / 8 + 17; // three full blocks of f64 and a partial one
        let pts: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, 0.5 * i as f64, 1.0]).collect();
        let mesh = || {
            let mut m = UnstructuredMesh::new(&pts);
            m.point_scalars("x", (0..n).map(|i| (i as f64).sin()).collect::<Vec<f64>>());
            m
        };
        let write = |threads: usize, name: &str| {
            let p = d.path().join(name);
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| mesh().write(&p, Compression::Zlib(1)).unwrap());
            std::fs::read(&p).unwrap()
        };
        let (one, two) = (write(1, "1.vtu"), write(2, "2.vtu"));
        assert_eq!(one, two);
        let arrays = decode(&d.path().join("2.vtu"));
        let x = arrays.iter().find(|a| a.0 == "x").unwrap();
        let want: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        assert_eq!(f64s(&x.3), want);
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
