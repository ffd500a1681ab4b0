//! The overlay picture (the seed's Figure 3): the binarised field with the fitted circles and
//! the nearest-neighbour links, to look at instead of read.
//!
//! Colours: background white; measured blobs mid grey; blobs removed for touching the
//! boundary light blue-grey; blobs removed as too small light orange; blobs without a circle
//! light red. Circles and their centres red, each centre's link to its nearest neighbour
//! blue. With periodic boundaries blobs winding around the torus are drawn like boundary
//! blobs, and circles and links are repeated at their periodic images (clipped). Fields are drawn with y up (row 0 at the bottom), images as stored (row 0 at top).

use std::path::Path;

use image::{Rgb, RgbImage};
use imageproc::drawing::{draw_filled_circle_mut, draw_hollow_circle_mut, draw_line_segment_mut};

use crate::MmedError;
use crate::input::Slice;
use crate::measure::{ComponentStatus, Measurement};

const BACKGROUND: Rgb<u8> = Rgb([255, 255, 255]);
const KEPT: Rgb<u8> = Rgb([150, 150, 150]);
const BOUNDARY: Rgb<u8> = Rgb([205, 215, 232]);
const SMALL: Rgb<u8> = Rgb([240, 205, 160]);
const FIT_FAILED: Rgb<u8> = Rgb([245, 170, 170]);
const CIRCLE: Rgb<u8> = Rgb([215, 25, 28]);
const LINK: Rgb<u8> = Rgb([20, 90, 210]);

/// The default magnification: the longer side becomes at least 800 px (at most 8×).
pub fn auto_scale(width: usize, height: usize) -> u32 {
    let side = width.max(height).max(1);
    (800usize.div_ceil(side)).clamp(1, 8) as u32
}

/// Renders the overlay as an RGB image, each pixel magnified `scale` times.
///
/// # Errors
/// [`MmedError::BadParameter`] for `scale` outside 1..=16 or an image beyond 16384 px.
pub fn render_overlay(slice: &Slice, m: &Measurement, scale: u32) -> Result<RgbImage, MmedError> {
    if !(1..=16).contains(&scale)
        || slice.width * scale as usize > 16384
        || slice.height * scale as usize > 16384
    {
        return Err(MmedError::BadParameter {
            name: "overlay_scale",
            value: scale.to_string(),
            why: "use 1..=16 with the overlay at most 16384 px on a side".into(),
        });
    }
    let (w, h) = (slice.width, slice.height);
    let s = scale as usize;
    let mut img = RgbImage::new((w * s) as u32, (h * s) as u32);
    let row_of = |j: usize| if slice.y_up { h - 1 - j } else { j };
    for j in 0..h {
        let r = row_of(j);
        for i in 0..w {
            let l = m.labels.labels[i + w * j];
            let c = if l == 0 {
                BACKGROUND
            } else {
                match m.status[l as usize - 1] {
                    ComponentStatus::Kept => KEPT,
                    ComponentStatus::Boundary | ComponentStatus::Wraps => BOUNDARY,
                    ComponentStatus::Small => SMALL,
                    ComponentStatus::FitFailed => FIT_FAILED,
                }
            };
            for dy in 0..s {
                for dx in 0..s {
                    img.put_pixel((i * s + dx) as u32, (r * s + dy) as u32, c);
                }
            }
        }
    }
    let sf = scale as f32;
    let to_px = |p: [f64; 2]| -> (f32, f32) {
        let y = if slice.y_up { h as f64 - p[1] } else { p[1] };
        (p[0] as f32 * sf, y as f32 * sf)
    };
    let thick = (scale as i32 / 2).max(1);
    let period = [w as f64, h as f64];
    // On the torus every circle is drawn at its images too, so blobs cut by the edge show
    // whole on both sides; off-image drawing is clipped.
    let images: &[[i32; 2]] = if m.labels.periodic {
        &[
            [0, 0],
            [-1, -1],
            [0, -1],
            [1, -1],
            [-1, 0],
            [1, 0],
            [-1, 1],
            [0, 1],
            [1, 1],
        ]
    } else {
        &[[0, 0]]
    };
    let at = |p: [f64; 2], s: [i32; 2]| {
        [
            p[0] + s[0] as f64 * period[0],
            p[1] + s[1] as f64 * period[1],
        ]
    };
    // links first, circles on top
    for &sh in images {
        for c in &m.circles {
            let a = to_px(at(c.circle.center, sh));
            let nb = m.circles[c.nn].circle.center;
            let b = to_px(at(nb, [sh[0] + c.nn_image[0], sh[1] + c.nn_image[1]]));
            for o in 0..thick {
                let off = o as f32 - (thick - 1) as f32 / 2.0;
                draw_line_segment_mut(&mut img, (a.0 + off, a.1), (b.0 + off, b.1), LINK);
                draw_line_segment_mut(&mut img, (a.0, a.1 + off), (b.0, b.1 + off), LINK);
            }
        }
    }
    for &sh in images {
        for c in &m.circles {
            let (x, y) = to_px(at(c.circle.center, sh));
            let (x, y) = (x.round() as i32, y.round() as i32);
            let r = (c.circle.radius as f32 * sf).round() as i32;
            if x + r < 0 || y + r < 0 || x - r > img.width() as i32 || y - r > img.height() as i32 {
                continue;
            }
            for o in 0..thick {
                if r - o > 0 {
                    draw_hollow_circle_mut(&mut img, (x, y), r - o, CIRCLE);
                }
            }
            draw_filled_circle_mut(&mut img, (x, y), thick, CIRCLE);
        }
    }
    Ok(img)
}

/// Renders and writes the overlay PNG atomically.
pub fn write_overlay(
    path: &Path,
    slice: &Slice,
    m: &Measurement,
    scale: u32,
) -> Result<(), MmedError> {
    let img = render_overlay(slice, m, scale)?;
    let (w, h) = img.dimensions();
    ldpm_formats::chart::write_png_rgb(path, w, h, img.as_raw()).map_err(|e| match e {
        ldpm_formats::chart::ChartError::Io(e) => MmedError::Io(e.to_string()),
        other => MmedError::BadInput(other.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::{Boundary, MmedParams, measure_mmed};

    /// Two square blobs and one cut by the border, drawn at scale 2 with y up.
    fn setup() -> (Slice, Measurement) {
        let (w, h) = (40, 30);
        let mut values = vec![0.0f32; w * h];
        for (x0, y0) in [(5, 5), (25, 8), (36, 20)] {
            for j in y0..(y0 + 6).min(h) {
                for i in x0..(x0 + 6).min(w) {
                    values[i + w * j] = 1.0;
                }
            }
        }
        let s = Slice {
            width: w,
            height: h,
            values,
            side_px: w,
            levels_u8: None,
            y_up: true,
            source: "t".into(),
        };
        let m = measure_mmed(&s, &MmedParams::default()).unwrap();
        (s, m)
    }

    #[test]
    fn colours_mark_kept_and_removed_blobs_circles_and_links() {
        let (s, m) = setup();
        assert_eq!(m.circles.len(), 2);
        let img = render_overlay(&s, &m, 2).unwrap();
        assert_eq!(img.dimensions(), (80, 60));
        // kept blob pixel (6, 6) → image row (30 − 1 − 6) · 2, y up
        assert_eq!(*img.get_pixel(12, (30 - 1 - 6) * 2), KEPT);
        // the blob cut by the right border
        assert_eq!(*img.get_pixel(39 * 2, (30 - 1 - 22) * 2), BOUNDARY);
        assert_eq!(*img.get_pixel(0, 0), BACKGROUND);
        let count = |c: Rgb<u8>| img.pixels().filter(|p| **p == c).count();
        assert!(count(CIRCLE) > 50, "circles drawn");
        assert!(count(LINK) > 20, "links drawn");
        // periodic overlay of the same picture draws too
        let mp = measure_mmed(
            &s,
            &MmedParams {
                boundary: Boundary::Periodic,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(mp.circles.len(), 3);
        assert!(render_overlay(&s, &mp, 1).is_ok());
        assert!(render_overlay(&s, &m, 0).is_err());
        assert_eq!(auto_scale(256, 256), 4);
        assert_eq!(auto_scale(1024, 512), 1);
    }

    #[test]
    fn written_png_reads_back() {
        let (s, m) = setup();
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("o.png");
        write_overlay(&p, &s, &m, 3).unwrap();
        let back = image::open(&p).unwrap().to_rgb8();
        assert_eq!(back, render_overlay(&s, &m, 3).unwrap());
        assert!(matches!(
            write_overlay(&d.path().join("no/o.png"), &s, &m, 1),
            Err(MmedError::Io(_))
        ));
    }
}
