//! Connected-component labelling of a binary mask with per-component statistics.
//!
//! Two raster passes with a union–find on provisional labels (the classic
//! Rosenfeld–Pfaltz scheme with the decision tree of Wu, Otoo and Suzuki for
//! 8-connectivity). Final labels are numbered 1, 2, … in the raster order of each
//! component's first pixel, so they do not depend on anything but the mask. The second pass
//! accumulates area, centroid, bounding box and boundary contact, so the default area fit
//! needs no further pass over the image.

use serde::Serialize;

/// Pixel connectivity of the foreground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum Connectivity {
    /// Edge neighbours only (N, S, E, W).
    #[serde(rename = "4")]
    Four,
    /// Edge and corner neighbours (default).
    #[default]
    #[serde(rename = "8")]
    Eight,
}

impl std::str::FromStr for Connectivity {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "4" => Ok(Connectivity::Four),
            "8" => Ok(Connectivity::Eight),
            _ => Err(format!("connectivity must be 4 or 8, not '{s}'")),
        }
    }
}

/// One connected component.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Its label in [`Labels::labels`] (1-based).
    pub label: u32,
    /// Pixel count.
    pub area: usize,
    /// Mean of the pixel centres `(i + ½, j + ½)`.
    pub centroid: [f64; 2],
    /// Bounding box `[i_min, j_min, i_max, j_max]` (inclusive pixel indices).
    pub bbox: [usize; 4],
    /// A pixel lies in the first or last row or column.
    pub touches_border: bool,
}

/// A labelled image.
#[derive(Debug, Clone, PartialEq)]
pub struct Labels {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// 0 for background, else the component label; row-major, x fastest.
    pub labels: Vec<u32>,
    /// Components, `components[l - 1]` has label `l`.
    pub components: Vec<Component>,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = p;
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) -> u32 {
    let ra = find(parent, a);
    let rb = find(parent, b);
    // the smaller label is the root, so roots appear in raster order
    let (r, o) = if ra < rb { (ra, rb) } else { (rb, ra) };
    parent[o as usize] = r;
    r
}

/// Labels the non-zero pixels of `mask` (`width · height`, row-major).
///
/// # Panics
/// If `mask.len() != width · height` or the image has more than 2³² − 2 components.
pub fn label_components(mask: &[u8], width: usize, height: usize, conn: Connectivity) -> Labels {
    assert_eq!(mask.len(), width * height, "mask size");
    let mut lab = vec![0u32; mask.len()];
    // parent[0] is the background; provisional labels start at 1
    let mut parent: Vec<u32> = vec![0];
    let new_label = |parent: &mut Vec<u32>| {
        let l = parent.len() as u32;
        parent.push(l);
        l
    };
    for j in 0..height {
        let row = j * width;
        for i in 0..width {
            let p = row + i;
            if mask[p] == 0 {
                continue;
            }
            let w = if i > 0 { lab[p - 1] } else { 0 };
            let l = if j == 0 {
                if w != 0 { w } else { new_label(&mut parent) }
            } else {
                let n = lab[p - width];
                match conn {
                    Connectivity::Four => match (w != 0, n != 0) {
                        (false, false) => new_label(&mut parent),
                        (true, false) => w,
                        (false, true) => n,
                        (true, true) => {
                            if w != n {
                                union(&mut parent, w, n);
                            }
                            n
                        }
                    },
                    Connectivity::Eight => {
                        if n != 0 {
                            // W, NW and NE are all neighbours of N: already in its component
                            n
                        } else {
                            let ne = if i + 1 < width { lab[p - width + 1] } else { 0 };
                            let nw = if i > 0 { lab[p - width - 1] } else { 0 };
                            let left = if w != 0 { w } else { nw };
                            match (ne != 0, left != 0) {
                                (false, false) => new_label(&mut parent),
                                (true, false) => ne,
                                (false, true) => left,
                                (true, true) => {
                                    if ne != left {
                                        union(&mut parent, ne, left);
                                    }
                                    ne
                                }
                            }
                        }
                    }
                }
            };
            lab[p] = l;
        }
    }
    // Resolve provisional labels to final ones in order of the roots (= raster order).
    let mut final_of = vec![0u32; parent.len()];
    let mut count = 0u32;
    for l in 1..parent.len() as u32 {
        let r = find(&mut parent, l);
        if r == l {
            count += 1;
            final_of[l as usize] = count;
        } else {
            final_of[l as usize] = final_of[r as usize];
        }
    }
    struct Acc {
        area: usize,
        sx: u64,
        sy: u64,
        bbox: [usize; 4],
        border: bool,
    }
    let mut acc: Vec<Acc> = (0..count)
        .map(|_| Acc {
            area: 0,
            sx: 0,
            sy: 0,
            bbox: [usize::MAX, usize::MAX, 0, 0],
            border: false,
        })
        .collect();
    for j in 0..height {
        let row = j * width;
        let edge_row = j == 0 || j + 1 == height;
        for i in 0..width {
            let p = row + i;
            let l = lab[p];
            if l == 0 {
                continue;
            }
            let f = final_of[l as usize];
            lab[p] = f;
            let a = &mut acc[f as usize - 1];
            a.area += 1;
            a.sx += i as u64;
            a.sy += j as u64;
            a.bbox[0] = a.bbox[0].min(i);
            a.bbox[1] = a.bbox[1].min(j);
            a.bbox[2] = a.bbox[2].max(i);
            a.bbox[3] = a.bbox[3].max(j);
            a.border |= edge_row || i == 0 || i + 1 == width;
        }
    }
    let components = acc
        .into_iter()
        .enumerate()
        .map(|(k, a)| Component {
            label: k as u32 + 1,
            area: a.area,
            centroid: [
                a.sx as f64 / a.area as f64 + 0.5,
                a.sy as f64 / a.area as f64 + 0.5,
            ],
            bbox: a.bbox,
            touches_border: a.border,
        })
        .collect();
    Labels {
        width,
        height,
        labels: lab,
        components,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn small_patterns() {
        #[rustfmt::skip]
        let m = [
            1, 0, 0, 1,
            0, 1, 0, 1,
            0, 0, 0, 0,
            1, 1, 0, 1,
        ];
        let l4 = label_components(&m, 4, 4, Connectivity::Four);
        assert_eq!(l4.components.len(), 5);
        let l8 = label_components(&m, 4, 4, Connectivity::Eight);
        assert_eq!(l8.components.len(), 4);
        // raster order numbering; the diagonal pair is one component in 8-connectivity
        assert_eq!(l8.labels[0], 1);
        assert_eq!(l8.labels[5], 1);
        assert_eq!(l8.labels[3], 2);
        let c = &l8.components[0];
        assert_eq!((c.area, c.bbox, c.touches_border), (2, [0, 0, 1, 1], true));
        assert_eq!(c.centroid, [1.0, 1.0]);
        // a U shape that merges late (needs the union)
        #[rustfmt::skip]
        let u = [
            1, 0, 1,
            1, 0, 1,
            1, 1, 1,
        ];
        for conn in [Connectivity::Four, Connectivity::Eight] {
            let l = label_components(&u, 3, 3, conn);
            assert_eq!(l.components.len(), 1);
            assert_eq!(l.components[0].area, 7);
        }
        let none = label_components(&[0; 9], 3, 3, Connectivity::Eight);
        assert!(none.components.is_empty());
    }

    #[test]
    fn interior_component_does_not_touch_border() {
        let mut m = vec![0u8; 36];
        for (i, j) in [(2, 2), (3, 2), (2, 3)] {
            m[i + 6 * j] = 1;
        }
        let l = label_components(&m, 6, 6, Connectivity::Four);
        assert_eq!(l.components.len(), 1);
        assert!(!l.components[0].touches_border);
        assert_eq!(l.components[0].bbox, [2, 2, 3, 3]);
    }

    /// The partition must equal imageproc's labelling (up to label names).
    #[test]
    fn agrees_with_imageproc_on_random_masks() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
        for case in 0..30 {
            let (w, h) = (37 + case, 23 + 2 * case);
            let p = 0.3 + 0.02 * case as f64;
            let m: Vec<u8> = (0..w * h)
                .map(|_| u8::from(rng.random::<f64>() < p))
                .collect();
            let img = image::GrayImage::from_raw(w as u32, h as u32, m.clone()).unwrap();
            for (conn, ic) in [
                (
                    Connectivity::Four,
                    imageproc::region_labelling::Connectivity::Four,
                ),
                (
                    Connectivity::Eight,
                    imageproc::region_labelling::Connectivity::Eight,
                ),
            ] {
                let ours = label_components(&m, w, h, conn);
                let theirs =
                    imageproc::region_labelling::connected_components(&img, ic, image::Luma([0u8]));
                let theirs: Vec<u32> = theirs.pixels().map(|p| p[0]).collect();
                let n_theirs = theirs.iter().copied().max().unwrap_or(0) as usize;
                assert_eq!(ours.components.len(), n_theirs, "case {case} {conn:?}");
                // same partition: a bijection between label sets
                let mut map = vec![0u32; n_theirs + 1];
                for (&a, &b) in ours.labels.iter().zip(&theirs) {
                    assert_eq!(a == 0, b == 0);
                    if b != 0 {
                        if map[b as usize] == 0 {
                            map[b as usize] = a;
                        }
                        assert_eq!(map[b as usize], a, "case {case} {conn:?}");
                    }
                }
                let area: usize = ours.components.iter().map(|c| c.area).sum();
                assert_eq!(area, m.iter().filter(|&&v| v == 1).count());
            }
        }
    }
}
