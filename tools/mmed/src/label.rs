//! Connected-component labelling of a binary mask with per-component statistics.
//!
//! [`label_components`]: run-based two-pass labelling with a union–find on provisional
//! labels (Rosenfeld–Pfaltz on runs instead of pixels). Final labels are numbered 1, 2, … in
//! the raster order of each component's first pixel, so they do not depend on anything but
//! the mask. The second pass accumulates area, centroid, bounding box and boundary contact
//! per run in closed form, so the default area fit needs no further pass over the image.
//!
//! [`label_components_periodic`]: the same on the torus (for periodic fields such as
//! rfgen's): neighbours wrap around the edges, and a flood fill assigns each pixel its
//! *lift* (the period offset at which it joins its component), so a blob cut by the image
//! edge is measured whole, with its centroid taken on the lift. A component that meets
//! itself at two different lifts winds around the torus (it percolates) and has no centre.

pub use ldpm_formats::report::mmed::Connectivity;

/// One connected component.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Its label in [`Labels::labels`] (1-based).
    pub label: u32,
    /// Pixel count.
    pub area: usize,
    /// Mean of the pixel centres `(i + ½, j + ½)`.
    pub centroid: [f64; 2],
    /// Bounding box `[i_min, j_min, i_max, j_max]` (inclusive pixel indices; on the torus
    /// the indices of the lift, which may lie outside `0..width` / `0..height`).
    pub bbox: [i64; 4],
    /// A pixel lies in the first or last row or column (always false on the torus).
    pub touches_border: bool,
    /// On the torus: the component winds around it (percolates) and has no centre.
    pub wraps: bool,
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
    /// Labelled on the torus ([`label_components_periodic`]).
    pub periodic: bool,
    /// On the torus: each pixel's lift in periods `[ox, oy]` (pixel `(i, j)` of its
    /// component sits at `(i + ox·width, j + oy·height)`); empty otherwise.
    pub lifts: Vec<[i8; 2]>,
}

impl Labels {
    /// Whether the (lifted) pixel `(x, y)` belongs to component `id`.
    #[inline]
    pub fn contains(&self, id: u32, x: i64, y: i64) -> bool {
        let (w, h) = (self.width as i64, self.height as i64);
        if self.periodic {
            let q = (x.rem_euclid(w) + w * y.rem_euclid(h)) as usize;
            self.labels[q] == id
                && self.lifts[q] == [x.div_euclid(w) as i8, y.div_euclid(h) as i8]
                && x.div_euclid(w).abs() < 128
                && y.div_euclid(h).abs() < 128
        } else {
            x >= 0 && y >= 0 && x < w && y < h && self.labels[(x + w * y) as usize] == id
        }
    }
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

/// A horizontal run of foreground pixels `[x0, x1)` in row `y`.
#[derive(Debug, Clone, Copy)]
struct Run {
    y: u32,
    x0: u32,
    x1: u32,
    label: u32,
}

/// Labels the non-zero pixels of `mask` (`width · height`, row-major).
///
/// Works on runs: each row is cut into runs of foreground pixels, a run is joined to the
/// runs of the previous row it overlaps (4-connectivity) or overlaps or touches at a corner
/// (8-connectivity), and the statistics are accumulated per run in closed form. The result
/// equals pixel-by-pixel labelling (tested against imageproc) at a fraction of the cost.
///
/// # Panics
/// If `mask.len() != width · height` or the image has more than 2³² − 2 runs.
pub fn label_components(mask: &[u8], width: usize, height: usize, conn: Connectivity) -> Labels {
    assert_eq!(mask.len(), width * height, "mask size");
    // 8-connectivity joins runs whose column ranges are within one pixel
    let reach = u32::from(conn == Connectivity::Eight);
    let mut runs: Vec<Run> = Vec::new();
    // parent[0] is unused; provisional labels start at 1
    let mut parent: Vec<u32> = vec![0];
    let mut prev = 0..0; // runs of the previous row
    for j in 0..height {
        let row = &mask[j * width..(j + 1) * width];
        let start = runs.len();
        let mut i = 0;
        let mut k = prev.start; // first previous-row run that can still overlap
        while i < width {
            if row[i] == 0 {
                i += 1;
                continue;
            }
            let x0 = i;
            while i < width && row[i] != 0 {
                i += 1;
            }
            let (x0, x1) = (x0 as u32, i as u32);
            // previous runs ending before x0 - reach can not touch this or later runs
            while k < prev.end && runs[k].x1 + reach <= x0 {
                k += 1;
            }
            let mut label = 0u32;
            let mut q = k;
            while q < prev.end && runs[q].x0 < x1 + reach {
                let l = runs[q].label;
                label = if label == 0 {
                    l
                } else {
                    union(&mut parent, label, l)
                };
                q += 1;
            }
            if label == 0 {
                label = parent.len() as u32;
                parent.push(label);
            }
            runs.push(Run {
                y: j as u32,
                x0,
                x1,
                label,
            });
        }
        prev = start..runs.len();
    }
    // Final labels in order of the roots, which is the raster order of first pixels.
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
        area: u64,
        sx2: u64, // twice the sum of x
        sy: u64,
        bbox: [i64; 4],
        border: bool,
    }
    let mut acc: Vec<Acc> = (0..count)
        .map(|_| Acc {
            area: 0,
            sx2: 0,
            sy: 0,
            bbox: [i64::MAX, i64::MAX, i64::MIN, i64::MIN],
            border: false,
        })
        .collect();
    // Every pixel is written once, in order: background gaps as 0, runs with their label.
    let mut lab: Vec<u32> = Vec::with_capacity(mask.len());
    let (w, h) = (width as u32, height as u32);
    for r in &runs {
        let f = final_of[r.label as usize];
        let base = r.y as usize * width;
        lab.resize(base + r.x0 as usize, 0);
        lab.resize(base + r.x1 as usize, f);
        let a = &mut acc[f as usize - 1];
        let len = (r.x1 - r.x0) as u64;
        a.area += len;
        // Σ x for x in x0..x1 = len (x0 + x1 − 1) / 2
        a.sx2 += len * (r.x0 as u64 + r.x1 as u64 - 1);
        a.sy += len * r.y as u64;
        a.bbox[0] = a.bbox[0].min(r.x0 as i64);
        a.bbox[1] = a.bbox[1].min(r.y as i64);
        a.bbox[2] = a.bbox[2].max(r.x1 as i64 - 1);
        a.bbox[3] = a.bbox[3].max(r.y as i64);
        a.border |= r.y == 0 || r.y + 1 == h || r.x0 == 0 || r.x1 == w;
    }
    lab.resize(mask.len(), 0);
    let components = acc
        .into_iter()
        .enumerate()
        .map(|(k, a)| Component {
            label: k as u32 + 1,
            area: a.area as usize,
            centroid: [
                a.sx2 as f64 / (2 * a.area) as f64 + 0.5,
                a.sy as f64 / a.area as f64 + 0.5,
            ],
            bbox: a.bbox,
            touches_border: a.border,
            wraps: false,
        })
        .collect();
    Labels {
        width,
        height,
        labels: lab,
        components,
        periodic: false,
        lifts: Vec::new(),
    }
}

/// Labels the non-zero pixels of `mask` on the torus: neighbours wrap around the image
/// edges. Labels are numbered in the raster order of each component's first pixel.
///
/// # Panics
/// If `mask.len() != width · height`.
pub fn label_components_periodic(
    mask: &[u8],
    width: usize,
    height: usize,
    conn: Connectivity,
) -> Labels {
    assert_eq!(mask.len(), width * height, "mask size");
    let (w, h) = (width as i64, height as i64);
    let mut lab = vec![0u32; mask.len()];
    let mut lifts = vec![[0i8; 2]; mask.len()];
    let steps: &[(i64, i64)] = match conn {
        Connectivity::Four => &[(1, 0), (-1, 0), (0, 1), (0, -1)],
        Connectivity::Eight => &[
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (-1, 1),
            (1, -1),
            (-1, -1),
        ],
    };
    let mut components = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    for start in 0..mask.len() {
        if mask[start] == 0 || lab[start] != 0 {
            continue;
        }
        let id = components.len() as u32 + 1;
        lab[start] = id;
        stack.push(start);
        let (mut area, mut sx, mut sy) = (0usize, 0i64, 0i64);
        let mut bbox = [i64::MAX, i64::MAX, i64::MIN, i64::MIN];
        let mut wraps = false;
        while let Some(p) = stack.pop() {
            let [ox, oy] = lifts[p];
            let x = (p % width) as i64 + ox as i64 * w;
            let y = (p / width) as i64 + oy as i64 * h;
            area += 1;
            sx += x;
            sy += y;
            bbox = [
                bbox[0].min(x),
                bbox[1].min(y),
                bbox[2].max(x),
                bbox[3].max(y),
            ];
            for &(dx, dy) in steps {
                let (x2, y2) = (x + dx, y + dy);
                let q = (x2.rem_euclid(w) + w * y2.rem_euclid(h)) as usize;
                if mask[q] == 0 {
                    continue;
                }
                let (lx, ly) = (x2.div_euclid(w), y2.div_euclid(h));
                if lab[q] == 0 {
                    if lx.abs() > 100 || ly.abs() > 100 {
                        wraps = true; // cannot be stored; such a component is not a blob
                        continue;
                    }
                    lab[q] = id;
                    lifts[q] = [lx as i8, ly as i8];
                    stack.push(q);
                } else if lifts[q] != [lx as i8, ly as i8] {
                    wraps = true;
                }
            }
        }
        let cx = (sx as f64 / area as f64 + 0.5).rem_euclid(width as f64);
        let cy = (sy as f64 / area as f64 + 0.5).rem_euclid(height as f64);
        components.push(Component {
            label: id,
            area,
            centroid: [cx, cy],
            bbox,
            touches_border: false,
            wraps,
        });
    }
    Labels {
        width,
        height,
        labels: lab,
        components,
        periodic: true,
        lifts,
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
        assert!(!c.wraps && !l8.periodic && l8.lifts.is_empty());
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

    /// On the torus, a blob cut by the edges is one component with the centroid of its
    /// lift; a band around the torus wraps.
    #[test]
    fn periodic_labelling_joins_across_edges() {
        let (w, h) = (10, 8);
        let mut m = vec![0u8; w * h];
        // a 4×4 square centred on the corner (0, 0): pixels x ∈ {8, 9, 0, 1}, y ∈ {6, 7, 0, 1}
        for y in [6, 7, 0, 1] {
            for x in [8, 9, 0, 1] {
                m[x + w * y] = 1;
            }
        }
        // an interior blob
        m[4 + w * 4] = 1;
        m[5 + w * 4] = 1;
        let plain = label_components(&m, w, h, Connectivity::Four);
        assert_eq!(plain.components.len(), 5);
        let l = label_components_periodic(&m, w, h, Connectivity::Four);
        assert_eq!(l.components.len(), 2);
        let c = &l.components[0];
        assert_eq!(c.area, 16);
        assert!(!c.wraps);
        // centre at the corner (0, 0) ≡ (10, 8)
        let d = |a: f64, p: f64| a.min(p - a);
        assert!(
            d(c.centroid[0], 10.0) < 1e-12 && d(c.centroid[1], 8.0) < 1e-12,
            "{:?}",
            c.centroid
        );
        assert_eq!(c.bbox[2] - c.bbox[0], 3);
        assert_eq!(l.components[1].centroid, [5.0, 4.5]);
        // membership through lifts
        let (x0, y0) = (c.bbox[0], c.bbox[1]);
        assert!(l.contains(1, x0, y0) && l.contains(1, x0 + 3, y0 + 3));
        assert!(
            !l.contains(1, x0 + 10, y0),
            "another lift of the same pixel"
        );
        // a full row wraps around the torus
        let mut band = vec![0u8; w * h];
        for x in 0..w {
            band[x + w * 3] = 1;
        }
        let b = label_components_periodic(&band, w, h, Connectivity::Eight);
        assert_eq!(b.components.len(), 1);
        assert!(b.components[0].wraps);
        // a diagonal line wraps in 8- but is not connected in 4-connectivity
        let mut diag = vec![0u8; 64];
        for k in 0..8 {
            diag[k + 8 * k] = 1;
        }
        let d8 = label_components_periodic(&diag, 8, 8, Connectivity::Eight);
        assert_eq!(d8.components.len(), 1);
        assert!(d8.components[0].wraps);
        assert_eq!(
            label_components_periodic(&diag, 8, 8, Connectivity::Four)
                .components
                .len(),
            8
        );
    }
}
