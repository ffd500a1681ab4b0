//! Zones of a multi-resolution specimen: where the particles may be finer than elsewhere.
//!
//! A specimen is modelled at its grading's `d_0` (here [`Zoning::d0_elsewhere`]) except in
//! a few declared zones, axis-aligned boxes or slabs with their own, smaller `d_0`. Between
//! a zone and the rest the smallest particle size rises linearly with the distance from the
//! zone over [`Zoning::transition`], so cell sizes change smoothly:
//!
//! ```text
//! d_min(x) = min( d0_elsewhere,  min_z [ d0_z + (d0_elsewhere − d0_z) · min(1, dist_z(x) / w) ] )
//! ```
//!
//! with `dist_z(x)` the Euclidean distance from `x` to zone `z`'s box (0 inside) and `w` the
//! transition width. A particle of diameter `d` may be centred at `x` only where
//! `d_min(x) ≤ d`; surface nodes get the spacing and the fictitious diameter of `d_min` at
//! their position. `place` writes the zoning into the `.particles` artifact, `tessellate`
//! reads it from there: this module is the one home of the rule for both.

use serde::{Deserialize, Serialize};

/// One zone: the points where every given coordinate range holds (an axis left out is
/// unbounded, so one range is a slab and three a box).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Zone {
    /// Name (in reports and errors).
    pub name: String,
    /// Smallest particle diameter inside the zone, mm.
    pub d0: f64,
    /// `[lo, hi]` along x, y, z in mm; `None` leaves the axis unbounded.
    pub ranges: [Option<[f64; 2]>; 3],
}

impl Zone {
    /// Euclidean distance from `x` to the zone (0 inside), mm.
    pub fn distance(&self, x: [f64; 3]) -> f64 {
        self.distance_to_box(x, x)
    }

    /// The smallest distance from any point of the box `[lo, hi]` to the zone, mm.
    pub fn distance_to_box(&self, lo: [f64; 3], hi: [f64; 3]) -> f64 {
        let mut s = 0.0;
        for (a, r) in self.ranges.iter().enumerate() {
            if let Some([zlo, zhi]) = *r {
                let d = (zlo - hi[a]).max(lo[a] - zhi).max(0.0);
                s += d * d;
            }
        }
        s.sqrt()
    }
}

/// Where a point lies with respect to the zones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// Inside zone `i` (the one with the smallest `d0` where zones overlap; the first of
    /// those on a tie).
    Zone(usize),
    /// Outside every zone, where `d_min` is still below `d0_elsewhere`.
    Transition,
    /// Where `d_min = d0_elsewhere`.
    Elsewhere,
}

/// The zones of a specimen and the transition between them and the rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Zoning {
    /// Smallest particle diameter outside every zone and its transition (the grading's
    /// `d_0`), mm.
    pub d0_elsewhere: f64,
    /// Width over which `d_min` rises from a zone's `d0` to `d0_elsewhere`, mm.
    pub transition: f64,
    /// The zones, each finer than `d0_elsewhere`.
    pub zones: Vec<Zone>,
}

impl Zoning {
    /// Checks the values; the message names the zone, the key and the fix.
    pub fn validate(&self) -> Result<(), String> {
        let base = self.d0_elsewhere;
        if !(base.is_finite() && base > 0.0) {
            return Err(format!(
                "the d0 outside the zones ({base} mm) must be a positive size"
            ));
        }
        if !(self.transition.is_finite() && self.transition > 0.0) {
            return Err(format!(
                "placement.zone_transition = {} mm must be a positive width (e.g. 2 d_a)",
                self.transition
            ));
        }
        if self.zones.is_empty() {
            return Err("a zoning needs at least one [[zone]]".into());
        }
        for (i, z) in self.zones.iter().enumerate() {
            let at = format!("zone[{i}] '{}'", z.name);
            if !(z.d0.is_finite() && z.d0 > 0.0 && z.d0 < base) {
                return Err(format!(
                    "{at}: d0 = {} mm must be a positive size below the grading's d0 = {base} mm (zones are finer than the rest; to coarsen most of a specimen, raise grading.d0 and declare its fine zones)",
                    z.d0
                ));
            }
            if z.ranges.iter().all(Option::is_none) {
                return Err(format!(
                    "{at}: give at least one of x, y, z as [lo, hi] in mm"
                ));
            }
            for (a, r) in z.ranges.iter().enumerate() {
                if let Some([lo, hi]) = *r
                    && !(lo.is_finite() && hi.is_finite() && lo < hi)
                {
                    return Err(format!(
                        "{at}: {} = [{lo}, {hi}] must be a finite range with lo < hi (mm)",
                        ["x", "y", "z"][a]
                    ));
                }
            }
        }
        Ok(())
    }

    /// The smallest diameter a particle centred at `x` may have, mm.
    pub fn d_min(&self, x: [f64; 3]) -> f64 {
        let base = self.d0_elsewhere;
        let mut d = base;
        for z in &self.zones {
            let t = (z.distance(x) / self.transition).min(1.0);
            d = d.min(z.d0 + (base - z.d0) * t);
        }
        d
    }

    /// A lower bound of [`Zoning::d_min`] over the box `[lo, hi]` (exact for a box that
    /// meets a zone or lies in one transition).
    pub fn d_min_over_box(&self, lo: [f64; 3], hi: [f64; 3]) -> f64 {
        let base = self.d0_elsewhere;
        let mut d = base;
        for z in &self.zones {
            let t = (z.distance_to_box(lo, hi) / self.transition).min(1.0);
            d = d.min(z.d0 + (base - z.d0) * t);
        }
        d
    }

    /// The number of regions: the zones, the transition, elsewhere.
    pub fn region_count(&self) -> usize {
        self.zones.len() + 2
    }

    /// Every region in [`Zoning::region_index`] order.
    pub fn regions(&self) -> impl Iterator<Item = Region> + use<> {
        (0..self.zones.len())
            .map(Region::Zone)
            .chain([Region::Transition, Region::Elsewhere])
    }

    /// The smallest particle size of `r`, mm (`None` in the transition, where it varies).
    pub fn region_d0(&self, r: Region) -> Option<f64> {
        match r {
            Region::Zone(i) => Some(self.zones[i].d0),
            Region::Transition => None,
            Region::Elsewhere => Some(self.d0_elsewhere),
        }
    }

    /// The index of `r` among the regions: zones in order, then the transition, then
    /// elsewhere (the order of reports and per-region tables).
    pub fn region_index(&self, r: Region) -> usize {
        match r {
            Region::Zone(i) => i,
            Region::Transition => self.zones.len(),
            Region::Elsewhere => self.zones.len() + 1,
        }
    }

    /// The name of `r`: the zone's, `transition` or `elsewhere` (as configs name regions).
    pub fn region_name(&self, r: Region) -> &str {
        match r {
            Region::Zone(i) => &self.zones[i].name,
            Region::Transition => "transition",
            Region::Elsewhere => "elsewhere",
        }
    }

    /// The smallest `d0` of all zones, mm.
    pub fn finest_d0(&self) -> f64 {
        self.zones
            .iter()
            .map(|z| z.d0)
            .fold(self.d0_elsewhere, f64::min)
    }

    /// Where `x` lies: in a zone, in a transition, or elsewhere.
    pub fn region(&self, x: [f64; 3]) -> Region {
        let mut best: Option<(usize, f64)> = None;
        for (i, z) in self.zones.iter().enumerate() {
            if z.distance(x) == 0.0 && best.is_none_or(|(_, d0)| z.d0 < d0) {
                best = Some((i, z.d0));
            }
        }
        match best {
            Some((i, _)) => Region::Zone(i),
            None if self.d_min(x) < self.d0_elsewhere => Region::Transition,
            None => Region::Elsewhere,
        }
    }

    /// The bounding box, within `[lo, hi]`, of the points where a particle of diameter `d`
    /// may be centred (`d_min ≤ d`): `[lo, hi]` itself for `d ≥ d0_elsewhere`, otherwise the
    /// union of the zones with `d0 ≤ d`, each grown by the distance at which `d_min`
    /// reaches `d`. `None` where no point qualifies.
    pub fn allowed_box(&self, d: f64, lo: [f64; 3], hi: [f64; 3]) -> Option<([f64; 3], [f64; 3])> {
        let base = self.d0_elsewhere;
        if d >= base {
            return Some((lo, hi));
        }
        let mut out: Option<([f64; 3], [f64; 3])> = None;
        for z in self.zones.iter().filter(|z| z.d0 <= d) {
            let grow = self.transition * (d - z.d0) / (base - z.d0);
            let mut zl = lo;
            let mut zh = hi;
            for (a, r) in z.ranges.iter().enumerate() {
                if let Some([rlo, rhi]) = *r {
                    zl[a] = (rlo - grow).max(lo[a]);
                    zh[a] = (rhi + grow).min(hi[a]);
                }
            }
            if (0..3).any(|a| zl[a] > zh[a]) {
                continue;
            }
            out = Some(match out {
                None => (zl, zh),
                Some((ol, oh)) => (
                    [ol[0].min(zl[0]), ol[1].min(zl[1]), ol[2].min(zl[2])],
                    [oh[0].max(zh[0]), oh[1].max(zh[1]), oh[2].max(zh[2])],
                ),
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn beam() -> Zoning {
        Zoning {
            d0_elsewhere: 12.0,
            transition: 36.0,
            zones: vec![Zone {
                name: "fine".into(),
                d0: 4.0,
                ranges: [Some([125.0, 275.0]), None, None],
            }],
        }
    }

    #[test]
    fn d_min_is_the_zone_d0_inside_and_rises_linearly_across_the_transition() {
        let z = beam();
        assert_eq!(z.d_min([200.0, 50.0, 50.0]), 4.0);
        assert_eq!(z.d_min([125.0, 0.0, 0.0]), 4.0);
        assert!((z.d_min([125.0 - 18.0, 0.0, 0.0]) - 8.0).abs() < 1e-12);
        assert!((z.d_min([275.0 + 9.0, 0.0, 100.0]) - 6.0).abs() < 1e-12);
        assert_eq!(z.d_min([275.0 + 36.0, 0.0, 0.0]), 12.0);
        assert_eq!(z.d_min([0.0, 0.0, 0.0]), 12.0);
        assert_eq!(z.region([200.0, 1.0, 1.0]), Region::Zone(0));
        assert_eq!(z.region([100.0, 1.0, 1.0]), Region::Transition);
        assert_eq!(z.region([10.0, 1.0, 1.0]), Region::Elsewhere);
    }

    #[test]
    fn the_box_bound_never_exceeds_d_min_inside_the_box() {
        let z = Zoning {
            d0_elsewhere: 10.0,
            transition: 20.0,
            zones: vec![
                Zone {
                    name: "a".into(),
                    d0: 4.0,
                    ranges: [Some([40.0, 60.0]), Some([40.0, 60.0]), None],
                },
                Zone {
                    name: "b".into(),
                    d0: 6.0,
                    ranges: [None, None, Some([0.0, 10.0])],
                },
            ],
        };
        let mut s = 12345u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 100.0
        };
        for _ in 0..2000 {
            let lo = [u(), u(), u()];
            let hi = [lo[0] + 5.0, lo[1] + 5.0, lo[2] + 5.0];
            let b = z.d_min_over_box(lo, hi);
            for _ in 0..8 {
                let p = [lo[0] + u() / 20.0, lo[1] + u() / 20.0, lo[2] + u() / 20.0];
                assert!(b <= z.d_min(p) + 1e-12);
            }
        }
    }

    #[test]
    fn the_allowed_box_holds_every_admissible_point() {
        let z = beam();
        let (lo, hi) = ([0.0; 3], [400.0, 100.0, 100.0]);
        for d in [4.0, 5.0, 8.0, 11.9, 12.0, 15.0] {
            let (al, ah) = z.allowed_box(d, lo, hi).unwrap();
            for k in 0..=4000 {
                let x = [k as f64 * 0.1, 50.0, 50.0];
                if z.d_min(x) <= d {
                    assert!(x[0] >= al[0] && x[0] <= ah[0], "d = {d}, x = {x:?}");
                }
            }
        }
        assert_eq!(z.allowed_box(3.0, lo, hi), None);
    }

    #[test]
    fn validation_names_the_zone_and_the_key() {
        let mut z = beam();
        z.zones[0].d0 = 12.0;
        assert!(
            z.validate()
                .unwrap_err()
                .contains("zone[0] 'fine': d0 = 12")
        );
        let mut z = beam();
        z.zones[0].ranges = [None; 3];
        assert!(
            z.validate()
                .unwrap_err()
                .contains("at least one of x, y, z")
        );
        let mut z = beam();
        z.zones[0].ranges[1] = Some([5.0, 5.0]);
        assert!(z.validate().unwrap_err().contains("y = [5, 5]"));
        let mut z = beam();
        z.transition = 0.0;
        assert!(z.validate().unwrap_err().contains("zone_transition"));
        assert!(beam().validate().is_ok());
    }
}
