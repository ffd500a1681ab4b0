//! VTK XML writers (through vtkio), for ParaView and meshio.
//!
//! Fields are written as ImageData (`.vti`, this file); particles as PolyData points
//! ([`points`], `.vtp`); tessellations and solver snapshots as UnstructuredGrid
//! ([`unstructured`], `.vtu`) with `.pvd` collections. All writes are atomic.
//!
//! Extents are always given as inclusive ranges: vtkio 0.7.0-rc2 writes `Extent::Dims(n)` as
//! `0..=n`, one point too many per axis.

pub mod points;
pub mod unstructured;

use std::io;
use std::path::Path;

use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataArray, DataSet, Extent, ImageDataPiece, Piece, Version,
    Vtk,
};

use crate::container::{Error, ErrorKind, write_atomic};
use crate::field::Field;

/// Compression of the XML data arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Raw base64 (fastest to write).
    #[default]
    None,
    /// zlib at the given level (1 fast … 9 small).
    Zlib(u32),
}

/// Writes a vtkio model as VTK XML to `path`, atomically.
pub fn write_xml(path: &Path, vtk: Vtk, compression: Compression) -> Result<(), Error> {
    let file = match compression {
        Compression::None => vtk.try_into_xml_format(vtkio::xml::Compressor::None, 0),
        Compression::Zlib(level) => {
            vtk.try_into_xml_format(vtkio::xml::Compressor::ZLib, level.clamp(1, 9))
        }
    }
    .map_err(|e| Error {
        path: path.to_path_buf(),
        kind: ErrorKind::Encode(e.to_string()),
    })?;
    write_atomic(path, |w| {
        file.write(w).map_err(|e| io::Error::other(e.to_string()))
    })
}

/// The ImageData model of a field: point data `name` (f32) at the lattice sample positions,
/// origin at the first cell centre, spacing `h`: in unit-box coordinates, or with
/// `edge_mm = Some(d)` in mm of the box `[0, d]³` that `place` maps the field onto (d the
/// specimen's largest dimension), so that the image overlays its specimen.
pub fn field_to_image_data(field: &Field, name: &str, edge_mm: Option<f64>) -> Vtk {
    let [nx, ny, nz] = field.shape.map(|n| n as i32);
    let h = (field.spacing() * edge_mm.unwrap_or(1.0)) as f32;
    let origin = [0.5 * h, 0.5 * h, if field.dim == 2 { 0.0 } else { 0.5 * h }];
    let extent = Extent::Ranges([0..=nx - 1, 0..=ny - 1, 0..=nz - 1]);
    let attrs = Attributes {
        point: vec![Attribute::DataArray(
            DataArray::scalars(name, 1).with_data(field.values.clone()),
        )],
        cell: Vec::new(),
    };
    Vtk {
        version: Version::new_xml(1, 0),
        title: String::from("ldpmkit field"),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::ImageData {
            extent: extent.clone(),
            origin,
            spacing: [h, h, h],
            meta: None,
            pieces: vec![Piece::Inline(Box::new(ImageDataPiece {
                extent,
                data: attrs,
            }))],
        },
    }
}

/// Writes a field as `.vti` (zlib level 1), in unit-box coordinates or, with `edge_mm`, in
/// mm of the specimen it governs ([`field_to_image_data`]).
pub fn write_field_vti(
    path: &Path,
    field: &Field,
    name: &str,
    edge_mm: Option<f64>,
) -> Result<(), Error> {
    write_xml(
        path,
        field_to_image_data(field, name, edge_mm),
        Compression::Zlib(1),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vti_has_true_extent_and_reads_back() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("f.vti");
        let f = Field::from_fn([5, 4, 3], |i, j, k| (i + 10 * j + 100 * k) as f32);
        write_field_vti(&p, &f, "value", None).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            text.contains(r#"WholeExtent="0 4 0 3 0 2""#),
            "{}",
            &text[..400.min(text.len())]
        );
        let back = Vtk::import(&p).unwrap();
        let DataSet::ImageData { pieces, .. } = back.data else {
            panic!("not image data")
        };
        let Piece::Inline(piece) = &pieces[0] else {
            panic!("not inline")
        };
        let Attribute::DataArray(arr) = &piece.data.point[0] else {
            panic!("no array")
        };
        let vals: Vec<f32> = arr.data.clone().into_vec().unwrap();
        assert_eq!(vals, f.values);
    }

    #[test]
    fn a_vti_with_a_domain_is_in_mm_of_its_specimen() {
        let d = tempfile::tempdir().unwrap();
        let f = Field::from_fn([5, 4, 3], |i, j, k| (i + 10 * j + 100 * k) as f32);
        let read = |edge: Option<f64>| {
            let p = d.path().join("f.vti");
            write_field_vti(&p, &f, "value", edge).unwrap();
            let DataSet::ImageData {
                origin, spacing, ..
            } = Vtk::import(&p).unwrap().data
            else {
                panic!("not image data")
            };
            (origin, spacing)
        };
        let h = f.spacing() as f32;
        let (o1, s1) = read(None);
        assert_eq!((o1, s1), ([0.5 * h; 3], [h; 3]));
        // a 150 mm cube: the samples at the centres of cells of 150 h mm
        let (o, s) = read(Some(150.0));
        let hm = (f.spacing() * 150.0) as f32;
        assert_eq!((o, s), ([0.5 * hm; 3], [hm; 3]));
        assert!((hm - 30.0).abs() < 1e-4, "{hm}");
    }
}
