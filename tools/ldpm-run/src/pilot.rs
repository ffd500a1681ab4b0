//! A fine zone from the scene (`ldpm-run --pilot`): an elastic pass of a cheap (coarse) model
//! to the expected peak load, the map of each facet's stress over the strength the full
//! Cusatis law would give it, and the fine zones that map asks for.
//!
//! Every facet is held elastic and watched ([`crate::law::cusatis::Cusatis::with_elastic_facets`]
//! on all of them, the ratio of [`crate::law::FacetLaw::elastic_strength_ratio`]); the pass
//! runs the run config's loading until the load reaches the expected peak (`end.max_load`).
//! The facets at or above the threshold (default `zones.strength_error`, the ratio at which a
//! zoned run stops: the facets that would reach their strength) are grouped by [`propose`];
//! each group's box, clipped to the specimen, becomes a `[[zone]]` of the `place` config
//! layer [`PilotReport::zones_toml`] writes. The margin of 2 d_a around the marked facets is
//! `place`'s transition band (`placement.zone_transition`, default 2 d_a), where the full law
//! runs too (`[zones] elastic` defaults to `elsewhere`); `--pilot-pad` adds fine particles
//! around them on top of it. Where the boxes would cover more than [`MAX_SHARE`]
//! of the specimen the pilot proposes the fine model everywhere: specimens in compression
//! are stressed nearly uniformly and end there.

use ldpm_formats::report::pilot::{PilotReport, PilotZone};

/// Above this share of the specimen's bounding box the pilot proposes no zoning. With the
/// coarse d_0 three times the fine one a coarse region holds about an eighth of the facets
/// it would hold fine (the seed's adaptive beam: 412,740 facets against 838,404 with 40 %
/// of its length fine); at half the specimen fine a zoning saves under 1.8× in facets,
/// less than the goal of 2.5× and little against the risk of a too-small zone.
pub const MAX_SHARE: f64 = 0.5;

/// A facet's stress-to-strength ratio and centroid at the end of the pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacetRatio {
    /// Centroid in specimen coordinates, mm.
    pub position: [f64; 3],
    /// Stress over strength.
    pub ratio: f64,
}

/// The zones the marked facets ask for in a specimen of bounding box `[0, extent]`: the
/// marked facets are grouped by the cells of side `cell` they fall in (cells that touch,
/// faces, edges or corners, are one group), each group's box of centroids is grown by `pad`
/// and to at least `cell` along each axis, clipped to the specimen, boxes that overlap are
/// merged (until none does), and the bounds are rounded outward to whole mm. An axis a zone spans whole is `None`. Zones are
/// named `pilot1`, … in order of their lower corner (x, then y, then z). Returns the zones
/// and their share of the bounding box's volume.
pub fn propose(
    marked: &[FacetRatio],
    extent: [f64; 3],
    cell: f64,
    pad: f64,
) -> (Vec<PilotZone>, f64) {
    if marked.is_empty() {
        return (Vec::new(), 0.0);
    }
    let cell = cell.max(1e-6);
    let n: [usize; 3] = std::array::from_fn(|a| ((extent[a] / cell).ceil() as usize).max(1));
    let cell_of = |p: [f64; 3]| -> [usize; 3] {
        std::array::from_fn(|a| ((p[a] / cell).floor().max(0.0) as usize).min(n[a] - 1))
    };
    let flat = |c: [usize; 3]| c[0] + n[0] * (c[1] + n[1] * c[2]);
    // the marked facets of each occupied cell
    let mut members: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (k, m) in marked.iter().enumerate() {
        members
            .entry(flat(cell_of(m.position)))
            .or_default()
            .push(k);
    }
    // groups of touching cells, by a flood fill in cell order (deterministic)
    let mut group_of: std::collections::BTreeMap<usize, usize> = Default::default();
    let mut boxes: Vec<Draft> = Vec::new();
    for &start in members.keys() {
        if group_of.contains_key(&start) {
            continue;
        }
        let g = boxes.len();
        let mut draft = Draft::empty();
        let mut stack = vec![start];
        group_of.insert(start, g);
        while let Some(c) = stack.pop() {
            for &k in &members[&c] {
                draft.add(&marked[k]);
            }
            let (cx, cy, cz) = (c % n[0], (c / n[0]) % n[1], c / (n[0] * n[1]));
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let q = [cx as i64 + dx, cy as i64 + dy, cz as i64 + dz];
                        if (0..3).any(|a| q[a] < 0 || q[a] >= n[a] as i64) {
                            continue;
                        }
                        let f = flat([q[0] as usize, q[1] as usize, q[2] as usize]);
                        if members.contains_key(&f) && !group_of.contains_key(&f) {
                            group_of.insert(f, g);
                            stack.push(f);
                        }
                    }
                }
            }
        }
        boxes.push(draft);
    }
    // grown, at least one cell wide (a box narrower than the largest particle holds no cell
    // of its own), clipped and rounded outward to whole mm (within the specimen)
    for b in &mut boxes {
        for a in 0..3 {
            let (mut lo, mut hi) = (b.lo[a] - pad, b.hi[a] + pad);
            if hi - lo < cell {
                let c = 0.5 * (lo + hi);
                (lo, hi) = (c - 0.5 * cell, c + 0.5 * cell);
            }
            b.lo[a] = lo.floor().max(0.0);
            b.hi[a] = hi.ceil().min(extent[a]);
        }
    }
    // merged until no two overlap (the union box of two overlapping ones)
    loop {
        let pair = (0..boxes.len()).find_map(|i| {
            (i + 1..boxes.len())
                .find(|&j| boxes[i].overlaps(&boxes[j]))
                .map(|j| (i, j))
        });
        let Some((i, j)) = pair else { break };
        let b = boxes.remove(j);
        boxes[i].merge(&b);
    }
    boxes.sort_by(|a, b| {
        (a.lo[0], a.lo[1], a.lo[2])
            .partial_cmp(&(b.lo[0], b.lo[1], b.lo[2]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let total: f64 = extent.iter().product();
    let share = boxes
        .iter()
        .map(|b| (0..3).map(|a| b.hi[a] - b.lo[a]).product::<f64>())
        .sum::<f64>()
        / total;
    let zones = boxes
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let range = |a: usize| {
                let whole = b.lo[a] <= 0.0 && b.hi[a] >= extent[a];
                (!whole).then_some([b.lo[a], b.hi[a]])
            };
            PilotZone {
                name: format!("pilot{}", i + 1),
                x: range(0),
                y: range(1),
                z: range(2),
                facets_above: b.count,
                max_ratio: b.max_ratio,
            }
        })
        .collect();
    (zones, share)
}

/// A zone being built: the box of its facets' centroids, their count and largest ratio.
struct Draft {
    lo: [f64; 3],
    hi: [f64; 3],
    count: usize,
    max_ratio: f64,
}

impl Draft {
    fn empty() -> Self {
        Self {
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
            count: 0,
            max_ratio: 0.0,
        }
    }

    fn add(&mut self, m: &FacetRatio) {
        for a in 0..3 {
            self.lo[a] = self.lo[a].min(m.position[a]);
            self.hi[a] = self.hi[a].max(m.position[a]);
        }
        self.count += 1;
        self.max_ratio = self.max_ratio.max(m.ratio);
    }

    /// Whether the two boxes share volume.
    fn overlaps(&self, o: &Draft) -> bool {
        (0..3).all(|a| self.lo[a] < o.hi[a] && o.lo[a] < self.hi[a])
    }

    fn merge(&mut self, o: &Draft) {
        for a in 0..3 {
            self.lo[a] = self.lo[a].min(o.lo[a]);
            self.hi[a] = self.hi[a].max(o.hi[a]);
        }
        self.count += o.count;
        self.max_ratio = self.max_ratio.max(o.max_ratio);
    }
}

/// The proposal's verdict and the zones it keeps: none where no facet is marked, and none
/// (the fine model everywhere) where the zones would span the specimen or cover more than
/// [`MAX_SHARE`] of it.
pub fn verdict(
    zones: Vec<PilotZone>,
    share: f64,
    facets_above: usize,
    threshold: f64,
    load: f64,
) -> (Vec<PilotZone>, String) {
    if facets_above == 0 {
        return (
            Vec::new(),
            format!(
                "no facet reaches {threshold} of its strength at {load:.4e} N: no fine zone is needed up to that load (is it the expected peak?)"
            ),
        );
    }
    let spans = zones
        .iter()
        .any(|z| z.x.is_none() && z.y.is_none() && z.z.is_none());
    if spans || share > MAX_SHARE {
        return (
            Vec::new(),
            format!(
                "the facets at or above {threshold} of their strength ask for {:.0} % of the specimen: model the whole specimen fine (a zoning saves little above {:.0} %)",
                100.0 * share,
                100.0 * MAX_SHARE
            ),
        );
    }
    let n = zones.len();
    (
        zones,
        format!(
            "{n} fine zone{} covering {:.1} % of the specimen",
            if n == 1 { "" } else { "s" },
            100.0 * share
        ),
    )
}

/// The elastic pass a proposal is made from.
#[derive(Debug, Clone)]
pub struct Pass<'a> {
    /// The tessellation (as given).
    pub tessellation: String,
    /// The expected peak load, N.
    pub expected_peak_n: f64,
    /// See [`PilotReport::expected_peak_from`].
    pub expected_peak_from: Option<String>,
    /// The load at the end of the pass, N.
    pub load_reached_n: f64,
    /// Steps of the pass.
    pub steps: u64,
    /// d_0 of the model, mm.
    pub model_d0_mm: f64,
    /// d_0 of the proposed zones, mm.
    pub fine_d0_mm: f64,
    /// Largest particle of the model, mm (the cell of [`propose`]).
    pub da_mm: f64,
    /// Ratio marking a facet.
    pub threshold: f64,
    /// Margin of fine particles around the marked facets, mm.
    pub pad_mm: f64,
    /// Every facet at the end of the pass.
    pub facets: &'a [FacetRatio],
    /// The specimen's bounding box `[0, extent]`, mm.
    pub extent: [f64; 3],
}

/// Assembles the report of a pass (see [`PilotReport`]'s fields).
pub fn report(p: Pass<'_>) -> PilotReport {
    let marked: Vec<FacetRatio> = p
        .facets
        .iter()
        .filter(|f| f.ratio >= p.threshold)
        .copied()
        .collect();
    let (max_ratio, max_position) = p.facets.iter().fold((0.0, [f64::NAN; 3]), |a, f| {
        if f.ratio > a.0 {
            (f.ratio, f.position)
        } else {
            a
        }
    });
    let (zones, share) = propose(&marked, p.extent, p.da_mm, p.pad_mm);
    let (zones, verdict) = verdict(zones, share, marked.len(), p.threshold, p.expected_peak_n);
    PilotReport {
        tessellation: p.tessellation,
        expected_peak_n: p.expected_peak_n,
        expected_peak_from: p.expected_peak_from,
        load_reached_n: p.load_reached_n,
        steps: p.steps,
        facets: p.facets.len(),
        model_d0_mm: p.model_d0_mm,
        fine_d0_mm: p.fine_d0_mm,
        da_mm: p.da_mm,
        threshold: p.threshold,
        pad_mm: p.pad_mm,
        facets_above: marked.len(),
        max_ratio,
        max_position,
        first_facet_at_strength_n: if max_ratio > 0.0 {
            p.load_reached_n / max_ratio
        } else {
            f64::INFINITY
        },
        // the boxes are clipped to the specimen and do not overlap: at most 1
        fine_share: share,
        max_share: MAX_SHARE,
        zones,
        verdict,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(x: f64, y: f64, z: f64) -> FacetRatio {
        FacetRatio {
            position: [x, y, z],
            ratio: 1.0,
        }
    }

    #[test]
    fn touching_cells_make_one_zone_and_distant_ones_two() {
        // a beam 400 × 100 × 100: a band at mid-span bottom and a spot at one support
        let mut marked: Vec<FacetRatio> = (0..20)
            .map(|i| m(180.0 + 2.0 * i as f64, 50.0, 5.0))
            .collect();
        marked.push(m(50.0, 30.0, 2.0));
        let (zones, share) = propose(&marked, [400.0, 100.0, 100.0], 36.0, 36.0);
        assert_eq!(zones.len(), 2, "{zones:?}");
        assert_eq!(zones[0].name, "pilot1");
        assert_eq!(zones[0].x, Some([14.0, 86.0]));
        assert_eq!(zones[0].y, Some([0.0, 66.0]));
        assert_eq!(zones[0].z, Some([0.0, 38.0]));
        assert_eq!(zones[0].facets_above, 1);
        assert_eq!(zones[1].x, Some([144.0, 254.0]));
        assert_eq!(zones[1].y, Some([14.0, 86.0]));
        assert_eq!(zones[1].facets_above, 20);
        let v = |z: &PilotZone| {
            [z.x, z.y, z.z]
                .iter()
                .map(|r| r.map_or(100.0, |[a, b]| b - a))
                .product::<f64>()
        };
        let expect = (v(&zones[0]) + v(&zones[1])) / (400.0 * 100.0 * 100.0);
        assert!((share - expect).abs() < 1e-12);
    }

    #[test]
    fn overlapping_boxes_merge_and_whole_axes_are_left_out() {
        // three groups in cells that do not touch, whose padded boxes overlap in a chain;
        // the merged box spans y and z
        let marked = vec![
            m(107.0, 1.0, 1.0),
            m(107.0, 99.0, 99.0),
            m(145.0, 50.0, 50.0),
        ];
        let (zones, _) = propose(&marked, [400.0, 100.0, 100.0], 36.0, 36.0);
        assert_eq!(zones.len(), 1, "{zones:?}");
        assert_eq!(zones[0].x, Some([71.0, 181.0]));
        assert_eq!((zones[0].y, zones[0].z), (None, None));
        assert_eq!(zones[0].facets_above, 3);
    }

    #[test]
    fn the_verdict_refuses_zones_that_cover_most_of_the_specimen() {
        // spans x and y, z from 4 to 146 mm: 95 % of a 150 mm cube
        let marked: Vec<FacetRatio> = (0..72)
            .map(|k| {
                m(
                    10.0 + 25.0 * (k % 6) as f64,
                    10.0 + 25.0 * (k / 6 % 6) as f64,
                    [40.0, 110.0][k / 36],
                )
            })
            .collect();
        let (zones, share) = propose(&marked, [150.0; 3], 36.0, 36.0);
        assert_eq!(zones.len(), 1, "{zones:?}");
        assert_eq!(
            (zones[0].x, zones[0].y, zones[0].z),
            (None, None, Some([4.0, 146.0]))
        );
        assert!((share - 142.0 / 150.0).abs() < 1e-12, "{share}");
        let (kept, v) = verdict(zones, share, marked.len(), 0.8, 1e5);
        assert!(kept.is_empty());
        assert!(v.contains("model the whole specimen fine"), "{v}");
        let (kept, v) = verdict(Vec::new(), 0.0, 0, 0.8, 1e5);
        assert!(
            kept.is_empty() && v.contains("no fine zone is needed"),
            "{v}"
        );
    }
}
