//! Multi-resolution placement: sizes, surface nodes and the per-zone report of a zoned
//! specimen ([`ldpm_formats::zoning`] holds the rule `d_min(x)`).
//!
//! # Sizes
//!
//! Where `d_min(x) = d_0` everywhere, the simulated aggregate volume with diameters in
//! `[d, d + dd]` is `V v_a f(d) dd`, `f` the Fuller volume density (`F(d) = (d/d_a)^n`). With
//! zones a diameter `d` is simulated only in the part `A(d) = vol{x : d_min(x) ≤ d}` of the
//! specimen, so the volume density is `v_a A(d) f(d)`: the number distribution is the
//! Fuller one of the finest `d_0`, thinned by the acceptance `A(d)/V`. The target volume is
//! `v_a ∫ (1 − (d_min(x)/d_a)^n) dx`. Both integrals are taken on a regular grid of the
//! specimen ([`DMinTable`]).
//!
//! # Surface nodes
//!
//! The surface is built at the finest spacing and thinned greedily, in node order (vertices
//! first, then edges, then faces), keeping a node when no kept node is closer than
//! `s · min(d_min(p), d_min(q))` (`s` the surface spacing in units of d_0): the spacing
//! follows `d_min` on the surface and the faces are triangulated again on the kept nodes.

use rand::RngExt;
use rand_pcg::Pcg64Mcg;

use ldpm_formats::particles::SurfaceFace;
use ldpm_formats::zoning::Zoning;

use crate::geometry::Geometry;
use crate::grading::{Fuller, sphere_volume};
use crate::surface::{Surface, triangulate_face};

/// Most grid points of a [`DMinTable`].
const TABLE_POINTS: f64 = 4.0e6;

/// The values of `d_min` on a regular grid of the specimen (the points inside it), sorted:
/// the quadrature of [`DMinTable::fraction_at_most`] and [`DMinTable::target_share`].
#[derive(Debug, Clone)]
pub struct DMinTable {
    sorted: Vec<f64>,
    /// Volume of each region (zones in order, the transition, elsewhere), mm³.
    pub region_volumes: Vec<f64>,
}

impl DMinTable {
    /// Samples `d_min` at the centres of a grid of spacing `min(w/16, d0_finest/2)` (coarser
    /// if that would exceed 4 million points) over `geometry`.
    pub fn new(geometry: &dyn Geometry, zoning: &Zoning) -> Self {
        let b = geometry.bbox();
        let mut h = (zoning.transition / 16.0).min(0.5 * zoning.finest_d0());
        let vol = b[0] * b[1] * b[2];
        if vol / (h * h * h) > TABLE_POINTS {
            h = (vol / TABLE_POINTS).cbrt();
        }
        let n = b.map(|l| ((l / h).ceil() as usize).max(1));
        let mut sorted = Vec::with_capacity(n[0] * n[1] * n[2]);
        let mut counts = vec![0usize; zoning.region_count()];
        for k in 0..n[2] {
            let z = (k as f64 + 0.5) * b[2] / n[2] as f64;
            for j in 0..n[1] {
                let y = (j as f64 + 0.5) * b[1] / n[1] as f64;
                for i in 0..n[0] {
                    let x = [(i as f64 + 0.5) * b[0] / n[0] as f64, y, z];
                    if geometry.contains(x, 0.0) {
                        sorted.push(zoning.d_min(x));
                        counts[zoning.region_index(zoning.region(x))] += 1;
                    }
                }
            }
        }
        sorted.sort_by(f64::total_cmp);
        let per_point = geometry.volume() / sorted.len().max(1) as f64;
        Self {
            sorted,
            region_volumes: counts.iter().map(|&c| c as f64 * per_point).collect(),
        }
    }

    /// `A(d)/V`: the share of the specimen where a particle of diameter `d` may go.
    pub fn fraction_at_most(&self, d: f64) -> f64 {
        let k = self.sorted.partition_point(|&v| v <= d * (1.0 + 1e-12));
        k as f64 / self.sorted.len().max(1) as f64
    }

    /// The mean over the specimen of the simulated share `1 − (d_min/d_a)^n`.
    pub fn target_share(&self, grading: &Fuller) -> f64 {
        let s: f64 = self
            .sorted
            .iter()
            .map(|&d| 1.0 - (d / grading.da).powf(grading.n))
            .sum();
        s / self.sorted.len().max(1) as f64
    }
}

/// The number distribution of a zoned specimen's diameters: the Fuller density of `finest`
/// thinned by `A(d)/V`, by trapezoidal quadrature on 2,000 log-spaced sizes.
#[derive(Debug, Clone)]
pub struct ZonedSizes {
    ds: Vec<f64>,
    /// Cumulative number density (unnormalised) at each size.
    cum: Vec<f64>,
    /// ∫ v(d) n(d) dd over the whole range (unnormalised).
    volume: f64,
}

impl ZonedSizes {
    /// The quadrature of `table`'s acceptance on the Fuller curve `finest`.
    pub fn new(table: &DMinTable, finest: &Fuller) -> Self {
        const N: usize = 2000;
        let (d0, da, q) = (finest.d0, finest.da, finest.q());
        let ds: Vec<f64> = (0..N)
            .map(|k| d0 * (da / d0).powf(k as f64 / (N - 1) as f64))
            .collect();
        let w: Vec<f64> = ds
            .iter()
            .map(|&d| table.fraction_at_most(d) * d.powf(-(q + 1.0)))
            .collect();
        let mut cum = vec![0.0; N];
        let mut volume = 0.0;
        for k in 1..N {
            let dd = ds[k] - ds[k - 1];
            cum[k] = cum[k - 1] + 0.5 * (w[k] + w[k - 1]) * dd;
            volume +=
                0.5 * (sphere_volume(ds[k]) * w[k] + sphere_volume(ds[k - 1]) * w[k - 1]) * dd;
        }
        Self { ds, cum, volume }
    }

    /// The number CDF (linear between the quadrature sizes), for the KS test of the set.
    pub fn cdf(&self, d: f64) -> f64 {
        let (ds, cum) = (&self.ds, &self.cum);
        let n = ds.len();
        if d <= ds[0] {
            return 0.0;
        }
        if d >= ds[n - 1] {
            return 1.0;
        }
        let k = ds.partition_point(|&x| x <= d).clamp(1, n - 1);
        let t = (d - ds[k - 1]) / (ds[k] - ds[k - 1]);
        (cum[k - 1] + t * (cum[k] - cum[k - 1])) / self.total()
    }

    /// The mean particle volume, mm³.
    pub fn mean_particle_volume(&self) -> f64 {
        self.volume / self.total()
    }

    fn total(&self) -> f64 {
        self.cum[self.cum.len() - 1].max(f64::MIN_POSITIVE)
    }
}

/// Draws diameters from `finest` (the Fuller curve of the finest d0), each kept with
/// probability `accept(d)`, until the kept volume reaches `target`; then drops the last one
/// kept, as [`crate::grading::sample_diameters`] does. Largest first.
pub fn sample_diameters_thinned(
    finest: &Fuller,
    target: f64,
    accept: impl Fn(f64) -> f64,
    rng: &mut Pcg64Mcg,
) -> Vec<f64> {
    let mut ds = Vec::new();
    let mut sum = 0.0;
    while sum < target {
        let d = finest.inverse_cdf(rng.random::<f64>());
        if rng.random::<f64>() < accept(d) {
            sum += sphere_volume(d);
            ds.push(d);
        }
    }
    if sum > target {
        ds.pop();
    }
    ds.sort_by(|a, b| b.total_cmp(a));
    ds
}

/// Thins a surface built at the finest spacing so that its spacing follows `d_min`:
/// `spacing` is the surface spacing in units of d0. Face triangulations are rebuilt. Returns
/// the thinned surface and the indices (into `surface`, ascending) of the nodes it kept.
pub fn thin_surface(
    surface: Surface,
    geometry: &dyn Geometry,
    zoning: &Zoning,
    spacing: f64,
) -> (Surface, Vec<usize>) {
    let cell = spacing * zoning.d0_elsewhere;
    let b = geometry.bbox();
    let dims = b.map(|l| ((l / cell).ceil() as i64).max(1) + 1);
    let key = |c: [i64; 3]| c[0] + dims[0] * (c[1] + dims[1] * c[2]);
    let mut buckets: std::collections::HashMap<i64, Vec<usize>> = Default::default();
    let mut kept: Vec<usize> = Vec::new();
    for (i, &p) in surface.positions.iter().enumerate() {
        let dp = zoning.d_min(p);
        let c = [0, 1, 2].map(|a| ((p[a] / cell).floor() as i64).clamp(0, dims[a] - 1));
        // a node too close to a kept one (closer than the spacing of the finer of the two)
        let crowded = |j: usize| {
            let pj = surface.positions[j];
            let r = spacing * dp.min(zoning.d_min(pj));
            (0..3).map(|a| (p[a] - pj[a]).powi(2)).sum::<f64>() < r * r * (1.0 - 1e-9)
        };
        let neighbours = (-1..=1)
            .flat_map(|dz| {
                (-1..=1)
                    .flat_map(move |dy| (-1..=1).map(move |dx| [c[0] + dx, c[1] + dy, c[2] + dz]))
            })
            .filter(|q| (0..3).all(|a| (0..dims[a]).contains(&q[a])));
        // vertices are always kept (the corners of the specimen)
        let keep = surface.kinds[i] == ldpm_formats::particles::NodeKind::Vertex
            || !neighbours
                .flat_map(|q| buckets.get(&key(q)).into_iter().flatten())
                .any(|&j| crowded(j));
        if keep {
            buckets.entry(key(c)).or_default().push(i);
            kept.push(i);
        }
    }
    let mut new_id = vec![u32::MAX; surface.positions.len()];
    for (k, &i) in kept.iter().enumerate() {
        new_id[i] = k as u32;
    }
    let positions: Vec<[f64; 3]> = kept.iter().map(|&i| surface.positions[i]).collect();
    let kinds = kept.iter().map(|&i| surface.kinds[i]).collect();
    let faces = surface
        .faces
        .iter()
        .enumerate()
        .map(|(fi, f)| {
            let nodes: Vec<u32> = f
                .nodes
                .iter()
                .filter(|&&i| new_id[i as usize] != u32::MAX)
                .map(|&i| new_id[i as usize])
                .collect();
            SurfaceFace {
                label: f.label.clone(),
                triangles: triangulate_face(geometry, fi, &nodes, &positions),
                nodes,
            }
        })
        .collect();
    (
        Surface {
            positions,
            kinds,
            faces,
        },
        kept,
    )
}

/// The report of each region: zones in order, the transition, the rest.
pub fn region_reports(
    zoning: &Zoning,
    table: &DMinTable,
    grading: &Fuller,
    aggregate_fraction: f64,
    positions: &[[f64; 3]],
    diameters: &[f64],
) -> Vec<ldpm_formats::report::place::ZoneReport> {
    let mut per: Vec<Vec<f64>> = vec![Vec::new(); zoning.region_count()];
    for (&x, &d) in positions.iter().zip(diameters) {
        per[zoning.region_index(zoning.region(x))].push(d);
    }
    zoning
        .regions()
        .zip(per)
        .zip(&table.region_volumes)
        .map(|((r, ds), &volume)| {
            let d0 = zoning.region_d0(r);
            let placed: f64 = ds.iter().map(|&d| sphere_volume(d)).sum();
            let fuller = d0.and_then(|d0| Fuller::new(grading.n, d0, grading.da).ok());
            let ks = fuller
                .filter(|_| ds.len() >= 2)
                .map(|f| crate::grading::ks_statistic(&ds, |d| f.cdf(d)));
            ldpm_formats::report::place::ZoneReport {
                name: zoning.region_name(r).to_string(),
                d0,
                volume,
                particles: ds.len(),
                aggregate_fraction: if volume > 0.0 { placed / volume } else { 0.0 },
                target_fraction: fuller.map(|f| aggregate_fraction * f.simulated_share()),
                ks_statistic: ks,
                ks_critical_1pct: ks.map(|_| crate::grading::ks_critical_1pct(ds.len())),
            }
        })
        .collect()
}
