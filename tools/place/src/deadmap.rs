//! A fine voxel map of space no particle can take any more: a one-byte pre-test of the
//! overlap check.
//!
//! Late in a placement almost every random position conflicts (for the seed cube with
//! d_0 = 2 mm the last particles need thousands of draws each), and each draw costs a grid
//! query. A voxel is marked *dead* when it lies entirely inside the exclusion ball of one
//! placed sphere for the smallest radius of the whole size list, `r_min`:
//! every corner of the voxel is closer to the sphere's centre than `ρ_k + (1 + δ_s)·r_min`.
//! Particles are placed largest first and every later particle has `r ≥ r_min`, so any
//! position in a dead voxel would fail the full test: looking the voxel up first changes
//! nothing in the outcome of any test (the placement is bit-identical with and without the
//! map, which a test checks), it only skips the grid query. Most of the volume is dead late in
//! the placement (about 95 % for the seed cube), so most rejections cost one bit read. One
//! bit per voxel keeps the map small enough for the cache (0.3 MB for the seed cube).

/// Upper bound on the number of voxels (the voxel edge grows to respect it).
pub const MAX_VOXELS: usize = 1 << 26;

/// The dead-voxel map over the bounding box `[0, l]`.
///
/// Live voxels are counted per block of 512, 32 768 and 2 097 152 voxels, so that
/// [`DeadMap::sample_live`] draws a uniformly random live voxel in O(1) (a few dozen steps)
/// and marking a voxel dead costs O(1).
#[derive(Debug, Clone)]
pub struct DeadMap {
    size: f64,
    inv: f64,
    dims: [usize; 3],
    bits: Vec<u64>,
    /// live voxels per block of 2^9, 2^15 and 2^21 voxels
    l1: Vec<u32>,
    l2: Vec<u32>,
    l3: Vec<u32>,
    live: u64,
    reach_min: f64,
    /// Voxels marked dead so far.
    pub marked: u64,
}

const B1: usize = 9;
const B2: usize = 15;
const B3: usize = 21;

impl DeadMap {
    /// A map over `[0, extent]` for the smallest particle reach `reach_min = (1 + δ_s)·r_min`
    /// (mm), with voxel edge `reach_min / 2` (enlarged to keep at most [`MAX_VOXELS`]).
    pub fn new(extent: [f64; 3], reach_min: f64) -> Self {
        let min_size = (extent[0] * extent[1] * extent[2] / MAX_VOXELS as f64).cbrt();
        let size = (0.5 * reach_min).max(min_size).max(1e-9);
        let dims = extent.map(|e| ((e / size).ceil() as usize).max(1));
        let n = dims[0] * dims[1] * dims[2];
        let words = n.div_ceil(1 << B1) << (B1 - 6);
        let count = |shift: usize| -> Vec<u32> {
            (0..n.div_ceil(1 << shift))
                .map(|b| (n - (b << shift)).min(1 << shift) as u32)
                .collect()
        };
        let mut bits = vec![0u64; words];
        // padding voxels beyond n are dead from the start (never drawn)
        for b in n..words * 64 {
            bits[b >> 6] |= 1 << (b & 63);
        }
        Self {
            size,
            inv: 1.0 / size,
            dims,
            bits,
            l1: count(B1),
            l2: count(B2),
            l3: count(B3),
            live: n as u64,
            reach_min,
            marked: 0,
        }
    }

    /// Number of live voxels.
    pub fn live(&self) -> u64 {
        self.live
    }

    #[inline]
    fn mark(&mut self, b: usize) {
        let word = &mut self.bits[b >> 6];
        let mask = 1u64 << (b & 63);
        if *word & mask == 0 {
            *word |= mask;
            self.marked += 1;
            self.live -= 1;
            self.l1[b >> B1] -= 1;
            self.l2[b >> B2] -= 1;
            self.l3[b >> B3] -= 1;
        }
    }

    /// Draws a point uniformly in the union of the live voxels (`None` when none is live).
    pub fn sample_live(&self, rng: &mut rand_pcg::Pcg64Mcg) -> Option<[f64; 3]> {
        use rand::RngExt;
        if self.live == 0 {
            return None;
        }
        let mut u = rng.random_range(0..self.live) as u32;
        let mut pick = |counts: &[u32], from: usize, to: usize| -> usize {
            for (i, &c) in counts[from..to.min(counts.len())].iter().enumerate() {
                if u < c {
                    return from + i;
                }
                u -= c;
            }
            unreachable!("live counts are consistent")
        };
        let b3 = pick(&self.l3, 0, self.l3.len());
        let b2 = pick(&self.l2, b3 << (B3 - B2), (b3 + 1) << (B3 - B2));
        let b1 = pick(&self.l1, b2 << (B2 - B1), (b2 + 1) << (B2 - B1));
        let mut w = b1 << (B1 - 6);
        loop {
            let free = !self.bits[w];
            let c = free.count_ones();
            if u < c {
                break;
            }
            u -= c;
            w += 1;
        }
        let mut free = !self.bits[w];
        for _ in 0..u {
            free &= free - 1;
        }
        let n = (w << 6) + free.trailing_zeros() as usize;
        let (i, rest) = (n % self.dims[0], n / self.dims[0]);
        let (j, k) = (rest % self.dims[1], rest / self.dims[1]);
        Some([
            (i as f64 + rng.random::<f64>()) * self.size,
            (j as f64 + rng.random::<f64>()) * self.size,
            (k as f64 + rng.random::<f64>()) * self.size,
        ])
    }

    /// Marks dead every voxel that lies entirely within the boundary margin `reach_min` of
    /// `geometry` (or outside it): a voxel whose centre `c` has `sd(c) + half_diagonal <
    /// reach_min`, found row by row from [`crate::geometry::Geometry::row_interval`].
    pub fn mark_outside(&mut self, geometry: &dyn crate::geometry::Geometry) {
        let s = self.size;
        let half_diag = 0.5 * s * 3f64.sqrt();
        let m = self.reach_min - half_diag;
        let nx = self.dims[0];
        for k in 0..self.dims[2] {
            let z = (k as f64 + 0.5) * s;
            for j in 0..self.dims[1] {
                let y = (j as f64 + 0.5) * s;
                let row = nx * (j + self.dims[1] * k);
                match geometry.row_interval(y, z, m) {
                    None => self.mark_run(row, row + nx - 1),
                    Some((a, b)) => {
                        // voxel i is kept when its centre (i + ½) s lies in [a, b]
                        let first = ((a / s - 0.5).ceil().max(0.0) as usize).min(nx);
                        let last = (b / s - 0.5).floor();
                        if last < 0.0 || first >= nx || (last as usize) < first {
                            self.mark_run(row, row + nx - 1);
                            continue;
                        }
                        let last = (last as usize).min(nx - 1);
                        if first > 0 {
                            self.mark_run(row, row + first - 1);
                        }
                        if last + 1 < nx {
                            self.mark_run(row + last + 1, row + nx - 1);
                        }
                    }
                }
            }
        }
    }

    /// Marks the voxel holding `x` dead if it lies entirely within the boundary margin
    /// `reach_min` of `geometry` (no point of it can take the smallest particle).
    pub fn mark_if_in_margin(&mut self, x: [f64; 3], geometry: &dyn crate::geometry::Geometry) {
        if x[0] < 0.0 || x[1] < 0.0 || x[2] < 0.0 {
            return;
        }
        let ijk = [0, 1, 2].map(|a| (x[a] * self.inv) as usize);
        if (0..3).any(|a| ijk[a] >= self.dims[a]) {
            return;
        }
        let c = ijk.map(|i| (i as f64 + 0.5) * self.size);
        let half_diag = 0.5 * self.size * 3f64.sqrt();
        if geometry.signed_distance(c) + half_diag < self.reach_min {
            self.mark(ijk[0] + self.dims[0] * (ijk[1] + self.dims[1] * ijk[2]));
        }
    }

    /// Voxel edge, mm.
    pub fn voxel_size(&self) -> f64 {
        self.size
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// True for an empty map (never).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when the voxel holding `x` is dead (false outside the map).
    #[inline]
    pub fn is_dead(&self, x: [f64; 3]) -> bool {
        if x[0] < 0.0 || x[1] < 0.0 || x[2] < 0.0 {
            return false;
        }
        // truncation is floor for non-negative values (and inlines, unlike f64::floor)
        let (i, j, k) = (
            (x[0] * self.inv) as usize,
            (x[1] * self.inv) as usize,
            (x[2] * self.inv) as usize,
        );
        if i >= self.dims[0] || j >= self.dims[1] || k >= self.dims[2] {
            return false;
        }
        let n = i + self.dims[0] * (j + self.dims[1] * k);
        (self.bits[n >> 6] >> (n & 63)) & 1 == 1
    }

    /// Marks the voxels that lie entirely within `reach + reach_min` of `c` (the exclusion
    /// ball of a sphere of reach `reach` for the smallest particle) as dead.
    pub fn mark_ball(&mut self, c: [f64; 3], reach: f64) {
        let big = reach + self.reach_min;
        let big2 = big * big;
        let mut range = [(0usize, 0usize); 3];
        for a in 0..3 {
            if c[a] + big < 0.0 {
                return;
            }
            let lo = ((c[a] - big) * self.inv).max(0.0) as usize;
            let hi = (((c[a] + big) * self.inv).max(0.0) as usize).min(self.dims[a] - 1);
            if lo > hi {
                return;
            }
            range[a] = (lo, hi);
        }
        // squared distance from c to the farther end of voxel i along axis a
        let size = self.size;
        let far2 = |a: usize, i: usize| {
            let d = (c[a] - (i as f64 + 0.5) * size).abs() + 0.5 * size;
            d * d
        };
        let nx = self.dims[0];
        for k in range[2].0..=range[2].1 {
            let fz = far2(2, k);
            if fz >= big2 {
                continue;
            }
            for j in range[1].0..=range[1].1 {
                let rem = big2 - fz - far2(1, j);
                if rem <= 0.0 {
                    continue;
                }
                // voxels i with far2(0, i) < rem form one run around c[0]: estimate its ends,
                // then settle them with the exact test
                let ok = |i: usize| far2(0, i) < rem;
                let t = rem.sqrt() - 0.5 * size;
                if t <= 0.0 && !ok(((c[0] * self.inv).max(0.0) as usize).min(nx - 1)) {
                    continue;
                }
                let mut lo = (((c[0] - t) * self.inv - 0.5).ceil().max(0.0) as usize).min(nx - 1);
                let mut hi = (((c[0] + t) * self.inv - 0.5).floor().max(0.0) as usize).min(nx - 1);
                while lo > 0 && ok(lo - 1) {
                    lo -= 1;
                }
                while hi + 1 < nx && ok(hi + 1) {
                    hi += 1;
                }
                while lo <= hi && !ok(lo) {
                    lo += 1;
                }
                while hi >= lo && !ok(hi) {
                    if hi == 0 {
                        break;
                    }
                    hi -= 1;
                }
                if lo > hi || !ok(lo) {
                    continue;
                }
                let row = nx * (j + self.dims[1] * k);
                self.mark_run(row + lo, row + hi);
            }
        }
    }

    /// Marks voxels `first..=last` (flat indices) dead, a word at a time.
    fn mark_run(&mut self, first: usize, last: usize) {
        let mut b = first;
        while b <= last {
            let w = b >> 6;
            let start = b & 63;
            let end = if (last >> 6) == w { last & 63 } else { 63 };
            let width = end - start + 1;
            let mask = if width == 64 {
                u64::MAX
            } else {
                ((1u64 << width) - 1) << start
            };
            let new = (mask & !self.bits[w]).count_ones();
            if new > 0 {
                self.bits[w] |= mask;
                self.marked += new as u64;
                self.live -= new as u64;
                self.l1[b >> B1] -= new;
                self.l2[b >> B2] -= new;
                self.l3[b >> B3] -= new;
            }
            b = (w + 1) << 6;
        }
    }

    /// Fraction of the voxels marked dead.
    pub fn dead_fraction(&self) -> f64 {
        self.marked as f64 / self.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn dead_voxels_lie_inside_the_exclusion_ball() {
        let mut m = DeadMap::new([20.0; 3], 1.0);
        m.mark_ball([10.0, 10.0, 10.0], 3.0);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let (mut dead, mut inside) = (0, 0);
        for _ in 0..200_000 {
            let x = [0, 1, 2].map(|_| 20.0 * rng.random::<f64>());
            let d = ((x[0] - 10.0).powi(2) + (x[1] - 10.0).powi(2) + (x[2] - 10.0).powi(2)).sqrt();
            if m.is_dead(x) {
                dead += 1;
                assert!(d < 4.0, "dead point at distance {d}");
            }
            if d < 4.0 {
                inside += 1;
            }
        }
        // most of the ball is marked (voxel edge 0.5 against radius 4)
        assert!(dead as f64 > 0.6 * inside as f64, "{dead} of {inside}");
        assert!(!m.is_dead([-1.0, 5.0, 5.0]));
        assert!(!m.is_dead([5.0, 25.0, 5.0]));
        assert!(m.is_dead([10.0; 3]));
    }

    #[test]
    fn run_marking_equals_voxel_by_voxel_marking() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(8);
        for _ in 0..50 {
            let mut m = DeadMap::new([13.0, 9.0, 11.0], 0.4 + rng.random::<f64>());
            let c = [0, 1, 2].map(|_| -3.0 + 19.0 * rng.random::<f64>());
            let reach = 4.0 * rng.random::<f64>();
            m.mark_ball(c, reach);
            let big = reach + m.reach_min;
            let s = m.voxel_size();
            let mut want = 0;
            for k in 0..m.dims[2] {
                for j in 0..m.dims[1] {
                    for i in 0..m.dims[0] {
                        let ijk = [i, j, k];
                        let far2: f64 = (0..3)
                            .map(|a| {
                                let lo = ijk[a] as f64 * s;
                                let d = (c[a] - lo).abs().max((c[a] - lo - s).abs());
                                d * d
                            })
                            .sum();
                        let inside = far2 < big * big;
                        let mid = ijk.map(|v| (v as f64 + 0.5) * s);
                        assert_eq!(
                            m.is_dead(mid),
                            inside,
                            "voxel {ijk:?} of ball {c:?} r {big}"
                        );
                        want += usize::from(inside);
                    }
                }
            }
            assert_eq!(m.marked, want as u64);
            assert_eq!(m.live() + m.marked, m.len() as u64);
        }
    }

    #[test]
    fn outside_marking_equals_the_voxel_test() {
        use crate::geometry::{BoxSpecimen, CylinderSpecimen, Geometry};
        let shapes: [Box<dyn Geometry>; 2] = [
            Box::new(CylinderSpecimen { r: 10.0, h: 14.0 }),
            Box::new(BoxSpecimen {
                l: [12.0, 9.0, 10.0],
                cube: false,
            }),
        ];
        for g in &shapes {
            let mut m = DeadMap::new(g.bbox(), 1.3);
            m.mark_outside(g.as_ref());
            let s = m.voxel_size();
            let hd = 0.5 * s * 3f64.sqrt();
            let mut want = 0;
            for k in 0..m.dims[2] {
                for j in 0..m.dims[1] {
                    for i in 0..m.dims[0] {
                        let c = [i, j, k].map(|v| (v as f64 + 0.5) * s);
                        let dead = g.signed_distance(c) + hd < 1.3;
                        assert_eq!(m.is_dead(c), dead, "{c:?}");
                        want += usize::from(dead);
                    }
                }
            }
            assert_eq!(m.marked, want as u64);
            assert!(want > 0);
        }
    }

    #[test]
    fn live_sampling_is_uniform_over_live_voxels() {
        let mut m = DeadMap::new([30.0, 20.0, 10.0], 1.0);
        let n = m.len() as u64;
        assert_eq!(m.live(), n);
        m.mark_ball([15.0, 10.0, 5.0], 4.0);
        m.mark_ball([3.0, 3.0, 3.0], 2.0);
        assert_eq!(m.live() + m.marked, n);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2);
        let draws = 200_000;
        let mut left = 0;
        for _ in 0..draws {
            let x = m.sample_live(&mut rng).unwrap();
            assert!(!m.is_dead(x), "drew a dead voxel at {x:?}");
            if x[0] < 15.0 {
                left += 1;
            }
        }
        // the left half holds the small ball's dead voxels, so fewer live voxels
        let live_left = (0..20_000)
            .map(|_| [0, 1, 2].map(|a| [30.0, 20.0, 10.0][a] * rng.random::<f64>()))
            .filter(|x| !m.is_dead(*x))
            .fold((0, 0), |(l, t), x| (l + usize::from(x[0] < 15.0), t + 1));
        let want = live_left.0 as f64 / live_left.1 as f64;
        let got = left as f64 / draws as f64;
        assert!((got - want).abs() < 0.01, "{got} vs {want}");
        let mut all = DeadMap::new([3.0; 3], 1.0);
        all.mark_ball([1.5; 3], 10.0);
        assert_eq!(all.live(), 0);
        assert!(all.sample_live(&mut rng).is_none());
    }
}
