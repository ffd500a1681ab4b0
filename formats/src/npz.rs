//! NumPy `.npz` files of the artifacts (`ldpm-npz`): every array of a `.particles`, `.field`
//! or `.tess` under a stable name, and the scalar parts as a JSON string `meta`, so that
//!
//! ```python
//! import numpy as np, json
//! z = np.load("cube.tess.npz")            # no pickle: allow_pickle stays False
//! x, tets = z["node_positions"], z["tets"]
//! meta = json.loads(str(z["meta"]))        # specimen, d0, density, ...
//! ```
//!
//! reads them with NumPy alone. Arrays are little-endian, C order, with their natural shape
//! (`(n, 3)` for points, `(nz, ny, nx)` for a 3D field); indices are 0-based `uint32`. The
//! arrays of each artifact are listed by [`entries`]; `docs/ARCHITECTURE.md` has the table.
//!
//! The `.npy` layout (format 1.0: magic, a Python-literal header padded to 64 bytes, the raw
//! data) is a dozen lines, so it is written here; the archive is the `zip` crate's, stored or
//! deflated (`np.savez` / `np.savez_compressed`).

use std::io::{self, Write};
use std::path::Path;

use crate::container::{Error, write_atomic};
use crate::field::Field;
use crate::particles::Particles;
use crate::tessellation::Tessellation;

/// The data of one array.
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    /// `<f8`.
    F64(Vec<f64>),
    /// `<f4`.
    F32(Vec<f32>),
    /// `<u4`.
    U32(Vec<u32>),
    /// `|u1`.
    U8(Vec<u8>),
    /// A 0-d unicode string (`<U…`).
    Str(String),
}

/// One named array.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Name in the archive (`NAME.npy`).
    pub name: String,
    /// Shape (empty for a 0-d string).
    pub shape: Vec<usize>,
    /// Values, C order.
    pub data: Data,
}

impl Array {
    fn new(name: impl Into<String>, shape: Vec<usize>, data: Data) -> Self {
        Array {
            name: name.into(),
            shape,
            data,
        }
    }

    fn vec_f64(name: &str, v: &[f64]) -> Self {
        Self::new(name, vec![v.len()], Data::F64(v.to_vec()))
    }

    fn rows_f64<const N: usize>(name: &str, v: &[[f64; N]]) -> Self {
        let flat = v.iter().flatten().copied().collect();
        Self::new(name, vec![v.len(), N], Data::F64(flat))
    }

    fn rows_u32<const N: usize>(name: &str, v: &[[u32; N]]) -> Self {
        let flat = v.iter().flatten().copied().collect();
        Self::new(name, vec![v.len(), N], Data::U32(flat))
    }

    fn vec_u32(name: &str, v: &[u32]) -> Self {
        Self::new(name, vec![v.len()], Data::U32(v.to_vec()))
    }

    fn meta(v: &serde_json::Value) -> Self {
        Self::new("meta", Vec::new(), Data::Str(v.to_string()))
    }

    /// The `.npy` bytes.
    pub fn npy(&self) -> Vec<u8> {
        let (descr, body): (String, Vec<u8>) = match &self.data {
            Data::F64(v) => (
                "<f8".into(),
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            ),
            Data::F32(v) => (
                "<f4".into(),
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            ),
            Data::U32(v) => (
                "<u4".into(),
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            ),
            Data::U8(v) => ("|u1".into(), v.clone()),
            Data::Str(s) => {
                let n = s.chars().count().max(1);
                let mut b: Vec<u8> = s.chars().flat_map(|c| (c as u32).to_le_bytes()).collect();
                b.resize(4 * n, 0);
                (format!("<U{n}"), b)
            }
        };
        let shape = match self.shape.len() {
            0 => "()".to_string(),
            1 => format!("({},)", self.shape[0]),
            _ => format!(
                "({})",
                self.shape
                    .iter()
                    .map(|d| d.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        let mut header =
            format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        // magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64
        let total = 10 + header.len() + 1;
        header.extend(std::iter::repeat_n(' ', (64 - total % 64) % 64));
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + body.len());
        out.extend_from_slice(b"\x93NUMPY\x01\x00");
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(&body);
        out
    }
}

fn labelled(label: &str) -> String {
    label
        .chars()
        .map(|c| match c {
            '-' => 'm',
            '+' => 'p',
            c if c.is_ascii_alphanumeric() => c,
            _ => '_',
        })
        .collect()
}

/// The arrays of a particle set: `positions (n,3)`, `diameters (n)`, `kinds (n)` (0 vertex,
/// 1 edge, 2 face, 3 interior), `intensity (n)`, `face_<label>_nodes` and
/// `face_<label>_triangles (k,3)` per face (labels with `-`/`+` spelled `m`/`p`: `face_zm_nodes`
/// for `z-`), and `meta` (specimen, grading, volumes, scheme, face labels, zoning).
pub fn particles(p: &Particles) -> Vec<Array> {
    let mut a = vec![
        Array::rows_f64("positions", &p.positions),
        Array::vec_f64("diameters", &p.diameters),
        Array::new(
            "kinds",
            vec![p.kinds.len()],
            Data::U8(p.kinds.iter().map(|&k| k as u8).collect()),
        ),
        Array::new(
            "intensity",
            vec![p.intensity.len()],
            Data::F32(p.intensity.clone()),
        ),
    ];
    for f in &p.faces {
        let l = labelled(&f.label);
        a.push(Array::vec_u32(&format!("face_{l}_nodes"), &f.nodes));
        a.push(Array::rows_u32(
            &format!("face_{l}_triangles"),
            &f.triangles,
        ));
    }
    a.push(Array::meta(&serde_json::json!({
        "kind": "particles",
        "specimen": p.specimen,
        "grading": p.grading,
        "aggregate_fraction": p.aggregate_fraction,
        "target_volume": p.target_volume,
        "placed_volume": p.placed_volume,
        "scheme": p.scheme,
        "gap_factor": p.gap_factor,
        "faces": p.faces.iter().map(|f| &f.label).collect::<Vec<_>>(),
        "zoning": p.zoning,
    })));
    a
}

/// The arrays of a field: `values` of shape `(ny, nx)` in 2D or `(nz, ny, nx)` in 3D (x
/// fastest, as stored), and `meta` (dim, shape `[nx, ny, nz]`, statistics, generator).
pub fn field(f: &Field) -> Vec<Array> {
    let [nx, ny, nz] = f.shape;
    let shape = if f.dim == 2 {
        vec![ny, nx]
    } else {
        vec![nz, ny, nx]
    };
    vec![
        Array::new("values", shape, Data::F32(f.values.clone())),
        Array::meta(&serde_json::json!({
            "kind": "field",
            "dim": f.dim,
            "shape": f.shape,
            "stats": f.stats,
            "generator": f.generator,
        })),
    ]
}

/// The arrays of a tessellation: `node_positions (n,3)`, `node_diameters`, `node_kinds`;
/// `tets (t,4)`, `tet_neighbors (t,4)` (4294967295 where none); per facet `facet_nodes (f,2)`,
/// `facet_tet`, `facet_area` (projected), `facet_centroid`, `facet_normal`,
/// `facet_tangent_m`, `facet_tangent_l`, `facet_length`, `facet_sub_volumes (f,2)`; per cell
/// `cell_volume`, `cell_mass`, `cell_centroid_offset (n,3)`, `cell_inertia (n,6)` (xx, yy, zz,
/// xy, yz, zx); `boundary_<label>_nodes`, `boundary_<label>_triangles (k,3)`;
/// `material_<property>` (the facet multipliers); and `meta` (specimen, d0, density,
/// boundary labels, materials without their multipliers, zoning).
pub fn tessellation(t: &Tessellation) -> Vec<Array> {
    let f = &t.facets;
    let c = &t.cells;
    let mut a = vec![
        Array::rows_f64("node_positions", &t.nodes.positions),
        Array::vec_f64("node_diameters", &t.nodes.diameters),
        Array::new(
            "node_kinds",
            vec![t.nodes.kinds.len()],
            Data::U8(t.nodes.kinds.iter().map(|&k| k as u8).collect()),
        ),
        Array::rows_u32("tets", &t.tets),
        Array::rows_u32("tet_neighbors", &t.tet_neighbors),
        Array::rows_u32("facet_nodes", &f.nodes),
        Array::vec_u32("facet_tet", &f.tet),
        Array::vec_f64("facet_area", &f.area),
        Array::rows_f64("facet_centroid", &f.centroid),
        Array::rows_f64("facet_normal", &f.normal),
        Array::rows_f64("facet_tangent_m", &f.tangent_m),
        Array::rows_f64("facet_tangent_l", &f.tangent_l),
        Array::vec_f64("facet_length", &f.length),
        Array::rows_f64("facet_sub_volumes", &f.sub_volumes),
        Array::vec_f64("cell_volume", &c.volume),
        Array::vec_f64("cell_mass", &c.mass),
        Array::rows_f64("cell_centroid_offset", &c.centroid_offset),
        Array::rows_f64("cell_inertia", &c.inertia),
    ];
    for b in &t.boundary {
        let l = labelled(&b.label);
        a.push(Array::vec_u32(&format!("boundary_{l}_nodes"), &b.nodes));
        a.push(Array::rows_u32(
            &format!("boundary_{l}_triangles"),
            &b.triangles,
        ));
    }
    for m in &t.materials {
        a.push(Array::vec_f64(
            &format!("material_{}", labelled(&m.property)),
            &m.multipliers,
        ));
    }
    a.push(Array::meta(&serde_json::json!({
        "kind": "tessellation",
        "specimen": t.specimen,
        "d0": t.d0,
        "density": t.density,
        "boundary": t.boundary.iter().map(|b| &b.label).collect::<Vec<_>>(),
        "materials": t.materials.iter().map(|m| serde_json::json!({
            "property": m.property, "transform": m.transform, "mean": m.mean, "cov": m.cov,
            "field_checksum": format!("{:016x}", m.field_checksum),
        })).collect::<Vec<_>>(),
        "zoning": t.zoning,
    })));
    a
}

/// Writes the arrays as one `.npz` (written whole or not at all); `compress` deflates each
/// member (as `np.savez_compressed`), otherwise they are stored (as `np.savez`).
pub fn write(path: &Path, arrays: &[Array], compress: bool) -> Result<(), Error> {
    write_atomic(path, |w| {
        let method = if compress {
            zip::CompressionMethod::Deflated
        } else {
            zip::CompressionMethod::Stored
        };
        // a fixed timestamp: the same artifact gives the same bytes
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(method)
            .last_modified_time(zip::DateTime::default());
        let mut z = zip::ZipWriter::new(w);
        for a in arrays {
            let bytes = a.npy();
            let o = opts.large_file(bytes.len() as u64 >= u32::MAX as u64);
            z.start_file(format!("{}.npy", a.name), o)
                .map_err(io::Error::other)?;
            z.write_all(&bytes)?;
        }
        z.finish().map_err(io::Error::other)?;
        Ok(())
    })
}
