//! Inputs: a 2D grid of values from a `*.field` (2D, or a slice of a 3D field) or from a
//! grayscale PNG image.

use std::path::Path;

use ldpm_formats::field::Field;
use serde::Serialize;

use crate::MmedError;

/// A 2D grid of values to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct Slice {
    /// Columns (pixels along x).
    pub width: usize,
    /// Rows (pixels along y).
    pub height: usize,
    /// Values, row-major with x fastest: `values[i + width · j]`.
    pub values: Vec<f32>,
    /// The length, in pixels, the RAL is relative to: the largest lattice dimension of the
    /// source field (a slice of a 64 × 64 × 128 field has side 128), or the larger side of
    /// an image.
    pub side_px: usize,
    /// `Some` when the values are the levels of an 8-bit image (Otsu then runs on the
    /// levels through imageproc, exactly as on the image).
    pub levels_u8: Option<Vec<u8>>,
    /// Row 0 is the bottom (fields: y up) or the top (images) of the picture; only the
    /// overlay uses this.
    pub y_up: bool,
    /// Where the values came from (file, slice), for reports and error messages.
    pub source: String,
}

/// A field axis, for slicing 3D fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// x (index i).
    X,
    /// y (index j).
    Y,
    /// z (index k).
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// `"x"`, `"y"` or `"z"`.
    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.index()]
    }
}

impl std::str::FromStr for Axis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "x" => Ok(Axis::X),
            "y" => Ok(Axis::Y),
            "z" => Ok(Axis::Z),
            _ => Err(format!("unknown axis '{s}': use x, y or z")),
        }
    }
}

/// A slice position: an axis and a relative position in [0, 1] along it (`z:0.5`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SliceSpec {
    /// The axis normal to the slice.
    pub axis: Axis,
    /// Relative position along the axis, 0 = first lattice plane, 1 = last.
    pub pos: f64,
}

impl std::str::FromStr for SliceSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, p) = s
            .split_once(':')
            .ok_or_else(|| format!("slice '{s}' must be AXIS:POS, e.g. z:0.5"))?;
        let axis = a.parse()?;
        let pos: f64 = p
            .parse()
            .map_err(|_| format!("slice position '{p}' is not a number; give 0..1, e.g. z:0.5"))?;
        if !(0.0..=1.0).contains(&pos) {
            return Err(format!(
                "slice position {pos} is outside 0..1 (relative position along the axis)"
            ));
        }
        Ok(SliceSpec { axis, pos })
    }
}

impl SliceSpec {
    /// The lattice plane index for an axis of `n` samples: the sample whose centre is
    /// nearest the relative position (`0` → 0, `1` → n − 1, `0.5` → n/2 for even n).
    pub fn plane(&self, n: usize) -> usize {
        ((self.pos * n as f64).floor() as usize).min(n - 1)
    }
}

/// Pixels a field or image must have along each side to be measured.
pub const MIN_SIDE: usize = 4;

impl Slice {
    /// A 2D field as a slice (`y_up`, side = max(nx, ny)).
    ///
    /// # Errors
    /// [`MmedError::BadInput`] for a 3D field (use [`Slice::from_field_plane`]) or a field
    /// smaller than [`MIN_SIDE`] on a side.
    pub fn from_field_2d(field: &Field) -> Result<Self, MmedError> {
        Self::from_field_2d_named(field, "field")
    }

    fn from_field_2d_named(field: &Field, name: &str) -> Result<Self, MmedError> {
        if field.shape[2] != 1 {
            return Err(MmedError::BadInput(format!(
                "{name}: a 3D field ({:?}); measure one slice AXIS:POS (e.g. z:0.5) or every slice along an AXIS",
                field.shape
            )));
        }
        let [nx, ny, _] = field.shape;
        check_size(name, nx, ny)?;
        Ok(Slice {
            width: nx,
            height: ny,
            values: field.values.clone(),
            side_px: nx.max(ny),
            levels_u8: None,
            y_up: true,
            source: name.to_owned(),
        })
    }

    /// Lattice plane `plane` normal to `axis` of a 3D field. The slice's columns and rows
    /// are the remaining axes in order (z-slice: x, y; y-slice: x, z; x-slice: y, z); its
    /// side is the field's largest dimension.
    pub fn from_field_plane(
        field: &Field,
        axis: Axis,
        plane: usize,
        name: &str,
    ) -> Result<Self, MmedError> {
        let [nx, ny, nz] = field.shape;
        let n_axis = field.shape[axis.index()];
        if plane >= n_axis {
            return Err(MmedError::BadInput(format!(
                "{name}: plane {plane} outside 0..{n_axis} along {}",
                axis.name()
            )));
        }
        let (w, h) = match axis {
            Axis::X => (ny, nz),
            Axis::Y => (nx, nz),
            Axis::Z => (nx, ny),
        };
        let source = format!("{name} [{}={plane}]", axis.name());
        check_size(&source, w, h)?;
        let mut values = Vec::with_capacity(w * h);
        match axis {
            Axis::Z => {
                values.extend_from_slice(&field.values[nx * ny * plane..nx * ny * (plane + 1)])
            }
            Axis::Y => {
                for k in 0..nz {
                    let row = field.index(0, plane, k);
                    values.extend_from_slice(&field.values[row..row + nx]);
                }
            }
            Axis::X => {
                for k in 0..nz {
                    for j in 0..ny {
                        values.push(field.get(plane, j, k));
                    }
                }
            }
        }
        Ok(Slice {
            width: w,
            height: h,
            values,
            side_px: nx.max(ny).max(nz),
            levels_u8: None,
            y_up: true,
            source,
        })
    }

    /// A 2D field, or the slice `spec` of a 3D field (`spec` is ignored for 2D fields only
    /// when `None`).
    ///
    /// # Errors
    /// A 3D field without `spec`, or a 2D field with one.
    pub fn from_field(
        field: &Field,
        spec: Option<SliceSpec>,
        name: &str,
    ) -> Result<Self, MmedError> {
        match (field.dim, spec) {
            (2, None) => Self::from_field_2d_named(field, name),
            (2, Some(_)) => Err(MmedError::BadInput(format!(
                "{name}: slices apply to 3D fields; this field is 2D ({:?}), measure it whole",
                field.shape
            ))),
            (_, None) => Self::from_field_2d_named(field, name),
            (_, Some(s)) => {
                let plane = s.plane(field.shape[s.axis.index()]);
                Self::from_field_plane(field, s.axis, plane, name)
            }
        }
    }

    /// Every lattice plane of a 3D field along `axis`.
    pub fn all_planes(field: &Field, axis: Axis, name: &str) -> Result<Vec<Self>, MmedError> {
        if field.dim != 3 {
            return Err(MmedError::BadInput(format!(
                "{name}: slices apply to 3D fields; this field is 2D ({:?})",
                field.shape
            )));
        }
        (0..field.shape[axis.index()])
            .map(|p| Self::from_field_plane(field, axis, p, name))
            .collect()
    }

    /// Reads a `*.field` artifact.
    pub fn load_field(path: &Path) -> Result<ldpm_formats::Loaded<Field>, MmedError> {
        ldpm_formats::load::<Field>(path).map_err(|e| MmedError::BadInput(e.to_string()))
    }

    /// Reads an 8- or 16-bit grayscale PNG.
    ///
    /// # Errors
    /// [`MmedError::BadInput`] for unreadable files and for any other colour type or depth
    /// (RGB, alpha, palette, 1/2/4-bit), with the fix in the message.
    pub fn load_png(path: &Path) -> Result<Self, MmedError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| MmedError::BadInput(format!("{name}: {e}")))?;
        Self::decode_png(&bytes, &name)
    }

    /// Decodes an 8- or 16-bit grayscale PNG from memory (`name` for messages).
    pub fn decode_png(bytes: &[u8], name: &str) -> Result<Self, MmedError> {
        use image::ImageDecoder;
        let bad = |m: String| MmedError::BadInput(format!("{name}: {m}"));
        let dec = image::codecs::png::PngDecoder::new(std::io::Cursor::new(bytes))
            .map_err(|e| bad(format!("not a readable PNG ({e})")))?;
        let color = dec.original_color_type();
        let (w, h) = dec.dimensions();
        let (w, h) = (w as usize, h as usize);
        let mut slice = Slice {
            width: w,
            height: h,
            values: Vec::new(),
            side_px: w.max(h),
            levels_u8: None,
            y_up: false,
            source: name.to_owned(),
        };
        match color {
            image::ExtendedColorType::L8 => {
                check_size(name, w, h)?;
                let img = image::DynamicImage::from_decoder(dec)
                    .map_err(|e| bad(format!("PNG decoding failed ({e})")))?
                    .into_luma8();
                let levels = img.into_raw();
                slice.values = levels.iter().map(|&v| v as f32).collect();
                slice.levels_u8 = Some(levels);
            }
            image::ExtendedColorType::L16 => {
                check_size(name, w, h)?;
                let img = image::DynamicImage::from_decoder(dec)
                    .map_err(|e| bad(format!("PNG decoding failed ({e})")))?
                    .into_luma16();
                slice.values = img.into_raw().iter().map(|&v| v as f32).collect();
            }
            other => {
                return Err(bad(format!(
                    "a {other:?} PNG; mmed reads 8- or 16-bit grayscale PNGs without alpha (convert it, e.g. `magick in.png -colorspace Gray -depth 16 out.png`)"
                )));
            }
        }
        Ok(slice)
    }

    /// The value at pixel `(i, j)`.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f32 {
        self.values[i + self.width * j]
    }
}

fn check_size(name: &str, w: usize, h: usize) -> Result<(), MmedError> {
    if w < MIN_SIDE || h < MIN_SIDE {
        return Err(MmedError::BadInput(format!(
            "{name}: {w} × {h} pixels is too small to measure; give at least {MIN_SIDE} × {MIN_SIDE}"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slice_specs_parse_and_map_to_planes() {
        let s: SliceSpec = "z:0.5".parse().unwrap();
        assert_eq!((s.axis, s.pos), (Axis::Z, 0.5));
        assert_eq!(s.plane(64), 32);
        assert_eq!("X:0".parse::<SliceSpec>().unwrap().plane(10), 0);
        assert_eq!("y:1".parse::<SliceSpec>().unwrap().plane(10), 9);
        assert!("z".parse::<SliceSpec>().is_err());
        assert!("w:0.5".parse::<SliceSpec>().is_err());
        assert!("z:1.5".parse::<SliceSpec>().is_err());
        assert!("z:abc".parse::<SliceSpec>().is_err());
    }

    #[test]
    fn planes_of_a_3d_field_have_the_right_values() {
        let f = Field::from_fn([5, 6, 7], |i, j, k| (100 * i + 10 * j + k) as f32);
        let z = Slice::from_field_plane(&f, Axis::Z, 3, "f").unwrap();
        assert_eq!((z.width, z.height, z.side_px), (5, 6, 7));
        assert_eq!(z.get(2, 4), 243.0);
        let y = Slice::from_field_plane(&f, Axis::Y, 1, "f").unwrap();
        assert_eq!((y.width, y.height), (5, 7));
        assert_eq!(y.get(4, 6), 416.0);
        let x = Slice::from_field_plane(&f, Axis::X, 2, "f").unwrap();
        assert_eq!((x.width, x.height), (6, 7));
        assert_eq!(x.get(5, 6), 256.0);
        assert_eq!(Slice::all_planes(&f, Axis::Y, "f").unwrap().len(), 6);
        assert!(Slice::from_field_2d(&f).is_err());
        assert!(Slice::from_field_plane(&f, Axis::X, 5, "f").is_err());
        let g = Field::from_fn([8, 8, 1], |i, _, _| i as f32);
        assert!(Slice::from_field(&g, Some("z:0.5".parse().unwrap()), "g").is_err());
        assert!(Slice::all_planes(&g, Axis::Z, "g").is_err());
        let tiny = Field::from_fn([3, 8, 1], |i, _, _| i as f32);
        assert!(Slice::from_field_2d(&tiny).is_err());
    }

    fn png(color: image::ExtendedColorType, w: u32, h: u32, data: &[u8]) -> Vec<u8> {
        use image::ImageEncoder;
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new(&mut out)
            .write_image(data, w, h, color)
            .unwrap();
        out
    }

    #[test]
    fn png_depths_are_read_or_rejected() {
        let data: Vec<u8> = (0..64).map(|i| (i * 4) as u8).collect();
        let s =
            Slice::decode_png(&png(image::ExtendedColorType::L8, 8, 8, &data), "a.png").unwrap();
        assert_eq!((s.width, s.height, s.y_up), (8, 8, false));
        assert_eq!(s.get(3, 1), 44.0);
        assert_eq!(s.levels_u8.as_deref(), Some(&data[..]));

        let v16: Vec<u16> = (0..64).map(|i| i * 1000).collect();
        let bytes: Vec<u8> = v16.iter().flat_map(|v| v.to_ne_bytes()).collect();
        let s =
            Slice::decode_png(&png(image::ExtendedColorType::L16, 8, 8, &bytes), "b.png").unwrap();
        assert_eq!(s.get(5, 2), 21000.0);
        assert!(s.levels_u8.is_none());

        let rgb = vec![0u8; 8 * 8 * 3];
        let e = Slice::decode_png(&png(image::ExtendedColorType::Rgb8, 8, 8, &rgb), "c.png")
            .unwrap_err()
            .to_string();
        assert!(e.contains("c.png") && e.contains("grayscale"), "{e}");
        let la = vec![0u8; 8 * 8 * 2];
        assert!(
            Slice::decode_png(&png(image::ExtendedColorType::La8, 8, 8, &la), "d.png").is_err()
        );
        assert!(Slice::decode_png(b"not a png", "e.png").is_err());
    }
}
