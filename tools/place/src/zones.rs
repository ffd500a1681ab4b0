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
use ldpm_formats::zoning::{Region, Zoning};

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
        let nz = zoning.zones.len();
        let mut counts = vec![0usize; nz + 2];
        for k in 0..n[2] {
            let z = (k as f64 + 0.5) * b[2] / n[2] as f64;
            for j in 0..n[1] {
                let y = (j as f64 + 0.5) * b[1] / n[1] as f64;
                for i in 0..n[0] {
                    let x = [(i as f64 + 0.5) * b[0] / n[0] as f64, y, z];
                    if geometry.contains(x, 0.0) {
                        sorted.push(zoning.d_min(x));
                        counts[match zoning.region(x) {
                            Region::Zone(i) => i,
                            Region::Transition => nz,
                            Region::Elsewhere => nz + 1,
                        }] += 1;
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

/// The number CDF of the diameters of a zoned specimen: the Fuller density of `finest`
/// thinned by `A(d)/V` (trapezoidal quadrature on 2,000 log-spaced sizes, then linear
/// interpolation), for the KS test of the whole set.
pub fn zoned_cdf(table: &DMinTable, finest: &Fuller) -> impl Fn(f64) -> f64 + use<> {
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
    for k in 1..N {
        cum[k] = cum[k - 1] + 0.5 * (w[k] + w[k - 1]) * (ds[k] - ds[k - 1]);
    }
    let total = cum[N - 1].max(f64::MIN_POSITIVE);
    move |d: f64| {
        if d <= ds[0] {
            return 0.0;
        }
        if d >= ds[N - 1] {
            return 1.0;
        }
        let k = ds.partition_point(|&x| x <= d).clamp(1, N - 1);
        let t = (d - ds[k - 1]) / (ds[k] - ds[k - 1]);
        (cum[k - 1] + t * (cum[k] - cum[k - 1])) / total
    }
}

/// The mean particle volume of a zoned specimen's size distribution (the Fuller number
/// density of `finest` thinned by `A(d)/V`; the quadrature of [`zoned_cdf`]), mm³.
pub fn mean_particle_volume(table: &DMinTable, finest: &Fuller) -> f64 {
    const N: usize = 2000;
    let (d0, da, q) = (finest.d0, finest.da, finest.q());
    let (mut num, mut den) = (0.0, 0.0);
    let mut prev: Option<(f64, f64, f64)> = None;
    for k in 0..N {
        let d = d0 * (da / d0).powf(k as f64 / (N - 1) as f64);
        let w = table.fraction_at_most(d) * d.powf(-(q + 1.0));
        let v = sphere_volume(d) * w;
        if let Some((dp, wp, vp)) = prev {
            den += 0.5 * (w + wp) * (d - dp);
            num += 0.5 * (v + vp) * (d - dp);
        }
        prev = Some((d, w, v));
    }
    num / den.max(f64::MIN_POSITIVE)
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
/// `spacing` is the surface spacing in units of d0. Face triangulations are rebuilt.
pub fn thin_surface(
    surface: Surface,
    geometry: &dyn Geometry,
    zoning: &Zoning,
    spacing: f64,
) -> Surface {
    let cell = spacing * zoning.d0_elsewhere;
    let b = geometry.bbox();
    let dims = b.map(|l| ((l / cell).ceil() as i64).max(1) + 1);
    let key = |p: [f64; 3]| {
        let c = [0, 1, 2].map(|a| ((p[a] / cell).floor() as i64).clamp(0, dims[a] - 1));
        c[0] + dims[0] * (c[1] + dims[1] * c[2])
    };
    let mut buckets: std::collections::HashMap<i64, Vec<usize>> = Default::default();
    let mut kept: Vec<usize> = Vec::new();
    for (i, &p) in surface.positions.iter().enumerate() {
        let dp = zoning.d_min(p);
        let c = [0, 1, 2].map(|a| ((p[a] / cell).floor() as i64).clamp(0, dims[a] - 1));
        let mut clear = true;
        'search: for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let q = [c[0] + dx, c[1] + dy, c[2] + dz];
                    if (0..3).any(|a| q[a] < 0 || q[a] >= dims[a]) {
                        continue;
                    }
                    let k = q[0] + dims[0] * (q[1] + dims[1] * q[2]);
                    for &j in buckets.get(&k).into_iter().flatten() {
                        let pj = surface.positions[j];
                        let r = spacing * dp.min(zoning.d_min(pj));
                        let d2: f64 = (0..3).map(|a| (p[a] - pj[a]).powi(2)).sum();
                        // vertices are always kept (the corners of the specimen)
                        if d2 < r * r * (1.0 - 1e-9)
                            && surface.kinds[i] != ldpm_formats::particles::NodeKind::Vertex
                        {
                            clear = false;
                            break 'search;
                        }
                    }
                }
            }
        }
        if clear {
            buckets.entry(key(p)).or_default().push(i);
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
    Surface {
        positions,
        kinds,
        faces,
    }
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
    let n = zoning.zones.len();
    let mut per: Vec<Vec<f64>> = vec![Vec::new(); n + 2];
    for (&x, &d) in positions.iter().zip(diameters) {
        per[match zoning.region(x) {
            Region::Zone(i) => i,
            Region::Transition => n,
            Region::Elsewhere => n + 1,
        }]
        .push(d);
    }
    per.into_iter()
        .enumerate()
        .map(|(k, ds)| {
            let (name, d0) = match k {
                k if k < n => (zoning.zones[k].name.clone(), Some(zoning.zones[k].d0)),
                k if k == n => ("transition".to_string(), None),
                _ => ("elsewhere".to_string(), Some(zoning.d0_elsewhere)),
            };
            let volume = table.region_volumes[k];
            let placed: f64 = ds.iter().map(|&d| sphere_volume(d)).sum();
            let fuller = d0.and_then(|d0| Fuller::new(grading.n, d0, grading.da).ok());
            let ks = fuller
                .filter(|_| ds.len() >= 2)
                .map(|f| crate::grading::ks_statistic(&ds, |d| f.cdf(d)));
            ldpm_formats::report::place::ZoneReport {
                name,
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
