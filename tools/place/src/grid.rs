//! A uniform grid of spheres for the overlap checks of the placement.
//!
//! Each sphere is stored with its *reach* ρ (for the gap rule ρ = (1 + δ_s)·r, so two
//! spheres conflict when `|x_1 − x_2| < ρ_1 + ρ_2`, i.e. when their clear gap is below
//! δ_s·(r_1 + r_2)) and is registered in every cell its reach box overlaps. A query visits
//! the cells of its own reach box only: two reach balls that intersect share a point, hence a
//! cell both boxes overlap. With the cell edge about the smallest reach diameter a query of
//! the smallest particle visits at most 8 cells, so one check costs O(1) and a placement of
//! N particles O(N) checks (plus the O(N log N) sort of the sizes).

/// Spheres registered in a uniform grid.
#[derive(Debug, Clone)]
pub struct SphereGrid {
    lo: [f64; 3],
    cell: f64,
    inv: f64,
    dims: [usize; 3],
    cells: Vec<Vec<Entry>>,
    centres: Vec<[f64; 3]>,
    reach: Vec<f64>,
}

/// A sphere as stored in a cell: centre and reach inline (no indirection on the hot path).
#[derive(Debug, Clone, Copy)]
struct Entry {
    c: [f64; 3],
    reach: f64,
    id: u32,
}

/// Upper bound on the number of cells (the cell edge grows to respect it).
pub const MAX_CELLS: usize = 1 << 21;

impl SphereGrid {
    /// A grid over the box `[−pad, extent + pad]` with cell edge about `cell` (mm), enlarged
    /// if needed so that the grid has at most [`MAX_CELLS`] cells.
    pub fn new(extent: [f64; 3], pad: f64, cell: f64) -> Self {
        let span = extent.map(|e| e + 2.0 * pad);
        let min_cell = (span[0] * span[1] * span[2] / MAX_CELLS as f64).cbrt();
        let cell = cell.max(min_cell).max(1e-9);
        let dims = span.map(|s| ((s / cell).ceil() as usize).max(1));
        Self {
            lo: [-pad; 3],
            cell,
            inv: 1.0 / cell,
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
            centres: Vec::new(),
            reach: Vec::new(),
        }
    }

    /// Cell edge, mm.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// True without spheres.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Centre of sphere `id`.
    pub fn centre(&self, id: u32) -> [f64; 3] {
        self.centres[id as usize]
    }

    /// Reach of sphere `id`.
    pub fn reach(&self, id: u32) -> f64 {
        self.reach[id as usize]
    }

    #[inline]
    fn range(&self, x: [f64; 3], reach: f64) -> [(usize, usize); 3] {
        let mut r = [(0, 0); 3];
        for a in 0..3 {
            // clamped to ≥ 0 first, so truncation is floor (and inlines, unlike f64::floor)
            let lo = ((x[a] - reach - self.lo[a]) * self.inv).max(0.0) as usize;
            let hi = ((x[a] + reach - self.lo[a]) * self.inv).max(0.0) as usize;
            let top = self.dims[a] - 1;
            r[a] = (lo.min(top), hi.min(top));
        }
        r
    }

    /// Registers a sphere with centre `x` and reach `reach`; returns its id (ids count up
    /// from 0 in insertion order).
    pub fn insert(&mut self, x: [f64; 3], reach: f64) -> u32 {
        let id = self.centres.len() as u32;
        self.centres.push(x);
        self.reach.push(reach);
        let [(i0, i1), (j0, j1), (k0, k1)] = self.range(x, reach);
        let e = Entry { c: x, reach, id };
        for k in k0..=k1 {
            for j in j0..=j1 {
                let row = self.dims[0] * (j + self.dims[1] * k);
                for i in i0..=i1 {
                    self.cells[row + i].push(e);
                }
            }
        }
        id
    }

    /// A registered sphere whose reach ball intersects the ball of centre `x` and radius
    /// `reach`, i.e. `|x − c| < reach + ρ_c`, if any. The cell holding `x` is searched
    /// first (the likeliest to hold a conflict), then the other cells in index order.
    #[inline]
    pub fn first_conflict(&self, x: [f64; 3], reach: f64) -> Option<u32> {
        let hit = |cell: &[Entry]| {
            for e in cell {
                let s = reach + e.reach;
                let d2 =
                    (x[0] - e.c[0]).powi(2) + (x[1] - e.c[1]).powi(2) + (x[2] - e.c[2]).powi(2);
                if d2 < s * s {
                    return Some(e.id);
                }
            }
            None
        };
        let own = self.cell_index(x);
        if let Some(id) = hit(&self.cells[own]) {
            return Some(id);
        }
        let [(i0, i1), (j0, j1), (k0, k1)] = self.range(x, reach);
        for k in k0..=k1 {
            for j in j0..=j1 {
                let row = self.dims[0] * (j + self.dims[1] * k);
                for i in i0..=i1 {
                    if row + i != own
                        && let Some(id) = hit(&self.cells[row + i])
                    {
                        return Some(id);
                    }
                }
            }
        }
        None
    }

    /// Index of the cell holding `x` (clamped to the grid).
    #[inline]
    fn cell_index(&self, x: [f64; 3]) -> usize {
        let mut c = [0usize; 3];
        for a in 0..3 {
            c[a] = (((x[a] - self.lo[a]) * self.inv).max(0.0) as usize).min(self.dims[a] - 1);
        }
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// The first sphere (in cell order) whose reach ball intersects the ball `(x, reach)`
    /// and for which `pred(id)` holds.
    #[inline]
    pub fn find_near(
        &self,
        x: [f64; 3],
        reach: f64,
        mut pred: impl FnMut(u32) -> bool,
    ) -> Option<u32> {
        let [(i0, i1), (j0, j1), (k0, k1)] = self.range(x, reach);
        for k in k0..=k1 {
            for j in j0..=j1 {
                let row = self.dims[0] * (j + self.dims[1] * k);
                for i in i0..=i1 {
                    for e in &self.cells[row + i] {
                        let s = reach + e.reach;
                        let d2 = (x[0] - e.c[0]).powi(2)
                            + (x[1] - e.c[1]).powi(2)
                            + (x[2] - e.c[2]).powi(2);
                        if d2 < s * s && pred(e.id) {
                            return Some(e.id);
                        }
                    }
                }
            }
        }
        None
    }

    /// Calls `f(id)` for every sphere whose reach ball intersects the ball `(x, reach)`;
    /// an id can be reported more than once (once per shared cell).
    pub fn for_each_near(&self, x: [f64; 3], reach: f64, mut f: impl FnMut(u32)) {
        let [(i0, i1), (j0, j1), (k0, k1)] = self.range(x, reach);
        for k in k0..=k1 {
            for j in j0..=j1 {
                let row = self.dims[0] * (j + self.dims[1] * k);
                for i in i0..=i1 {
                    for e in &self.cells[row + i] {
                        let s = reach + e.reach;
                        let d2 = (x[0] - e.c[0]).powi(2)
                            + (x[1] - e.c[1]).powi(2)
                            + (x[2] - e.c[2]).powi(2);
                        if d2 < s * s {
                            f(e.id);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn grid_matches_brute_force() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        let mut g = SphereGrid::new([50.0; 3], 5.0, 2.0);
        let mut all = Vec::new();
        for _ in 0..400 {
            let x = [0, 1, 2].map(|_| 50.0 * rng.random::<f64>());
            let r = 0.5 + 6.0 * rng.random::<f64>();
            g.insert(x, r);
            all.push((x, r));
        }
        for _ in 0..2000 {
            let x = [0, 1, 2].map(|_| -3.0 + 56.0 * rng.random::<f64>());
            let r = 0.2 + 5.0 * rng.random::<f64>();
            let brute = all.iter().any(|(c, rc)| {
                let d =
                    ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt();
                d < r + rc
            });
            assert_eq!(g.first_conflict(x, r).is_some(), brute);
            let mut near = Vec::new();
            g.for_each_near(x, r, |id| near.push(id));
            near.sort();
            near.dedup();
            let want: Vec<u32> = all
                .iter()
                .enumerate()
                .filter(|(_, (c, rc))| {
                    ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2))
                        < (r + rc).powi(2)
                })
                .map(|(i, _)| i as u32)
                .collect();
            assert_eq!(near, want);
        }
    }

    #[test]
    fn cell_count_is_capped() {
        let g = SphereGrid::new([1000.0; 3], 0.0, 0.01);
        assert!(g.dims.iter().product::<usize>() <= 2 * MAX_CELLS);
        assert!(g.cell() > 0.01);
    }
}
