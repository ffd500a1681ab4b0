//! The three runs of the tool: [`generate`] (sizes → surface nodes → placement),
//! [`import_particles`] (a list from elsewhere, validated) and [`coarsen`] (a zoned set
//! derived from a fully fine one), all ending in [`Outcome`]: the `Particles` artifact, its
//! provenance and the report.

use std::time::Instant;

use ldpm_formats::Provenance;
use ldpm_formats::field::Field;
use ldpm_formats::particles::{Grading, NodeKind, Particles};
use ldpm_formats::vec3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::config::Resolved;
use crate::error::{JamInfo, PlaceError, input};
use crate::geometry::{self, Geometry};
use crate::grading::{self, Fuller, sphere_volume};
use crate::import::CsvData;
use crate::mix::MixReport;
use crate::placement::{self, AttemptStats, FieldMap, Rules, Scheme, Seat, Zoned};
use crate::report::{
    CoarsenReport, Counts, FaceSummary, FieldReport, GradingReport, Report, SurfaceReport, Timings,
    VolumeReport,
};
use crate::surface::{self, Surface};
use crate::verify;
use crate::zones;

/// The placement's rules from the config (the dead-voxel map on).
fn placement_rules(cfg: &Resolved) -> Rules {
    Rules {
        gap_factor: cfg.placement.gap_factor,
        surface_node_radius: cfg.surface_node_radius_mm(),
        max_attempts: cfg.placement.max_attempts,
        sampler: cfg.placement.sampler,
        dead_voxels: true,
    }
}

/// Random stream of the particle sizes.
pub const STREAM_SIZES: u64 = 1;
/// Random stream of the points used to average the field over the specimen (report only).
pub const STREAM_FIELD_MEAN: u64 = 3;

/// A field read from a file.
#[derive(Debug, Clone)]
pub struct FieldInput {
    /// The field.
    pub field: Field,
    /// The path as given.
    pub path: String,
    /// Its payload checksum.
    pub checksum: u64,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The meso-structure.
    pub particles: Particles,
    /// Its provenance.
    pub provenance: Provenance,
    /// The report.
    pub report: Report,
}

/// Sizes and target of a configuration, without placing anything (`--dry-run`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Plan {
    /// Specimen description.
    pub specimen: String,
    /// Specimen volume, mm³.
    pub specimen_volume: f64,
    /// Mix design, both routes.
    pub mix: MixReport,
    /// Target simulated aggregate volume, mm³.
    pub target_volume: f64,
    /// Target simulated aggregate fraction.
    pub target_fraction: f64,
    /// Expected number of particles (target volume over the mean particle volume).
    pub expected_particles: f64,
    /// Surface node spacing, mm.
    pub surface_spacing: f64,
    /// Expected number of surface nodes (about 0.7 per h² of surface).
    pub expected_surface_nodes: f64,
}

/// The plan of a configuration.
pub fn plan(cfg: &Resolved) -> Result<Plan, PlaceError> {
    let g = geometry::from_specimen(&cfg.specimen).map_err(input)?;
    let mix = cfg.mix.evaluate().map_err(input)?;
    let h = cfg.surface_spacing_mm();
    let (target, expected_particles, expected_surface_nodes) = match &cfg.zoning {
        None => {
            let target = g.volume() * mix.aggregate_fraction * cfg.grading.simulated_share();
            let area: f64 = (0..g.face_labels().len()).map(|f| g.face_area(f)).sum();
            (
                target,
                target / cfg.grading.mean_particle_volume(),
                0.7 * area / (h * h),
            )
        }
        Some(z) => {
            // the sizes' quadrature, and the surface itself (it takes milliseconds)
            let t = zones::DMinTable::new(g.as_ref(), z);
            let target = g.volume() * mix.aggregate_fraction * t.target_share(&cfg.grading);
            let sizes = zones::ZonedSizes::new(&t, &cfg.finest_grading());
            (
                target,
                target / sizes.mean_particle_volume(),
                generated_surface(cfg, g.as_ref()).len() as f64,
            )
        }
    };
    Ok(Plan {
        specimen: g.describe(),
        specimen_volume: g.volume(),
        target_volume: target,
        target_fraction: target / g.volume(),
        expected_particles,
        surface_spacing: h,
        expected_surface_nodes,
        mix,
    })
}

/// The surface nodes of a generated set: at the surface spacing, or, for a zoned specimen,
/// at the finest spacing thinned to the local one.
fn generated_surface(cfg: &Resolved, geom: &dyn Geometry) -> Surface {
    let seed = cfg.placement.seed;
    match &cfg.zoning {
        None => surface::build_surface(geom, cfg.surface_spacing_mm(), seed),
        Some(z) => {
            zones::thin_surface(
                surface::build_surface(geom, cfg.placement.surface_spacing * cfg.finest_d0(), seed),
                geom,
                z,
                cfg.placement.surface_spacing,
            )
            .0
        }
    }
}

fn check_field(field: &FieldInput) -> Result<(), PlaceError> {
    if field.field.dim != 3 {
        return Err(input(format!(
            "{}: the field is {}D; placement needs a 3D field (make one with rfgen --dim 3)",
            field.path, field.field.dim
        )));
    }
    Ok(())
}

/// Generates a meso-structure: sizes by inverse-CDF sampling, surface nodes, placement by
/// the configured scheme. A jam is an error ([`PlaceError::Jammed`]) unless
/// `allow_partial`, in which case the partial set is returned with a warning in the report.
/// `progress(placed, total)` is called now and then during the placement.
pub fn generate(
    cfg: &Resolved,
    field: Option<&FieldInput>,
    allow_partial: bool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Outcome, PlaceError> {
    let t0 = Instant::now();
    let geom = geometry::from_specimen(&cfg.specimen).map_err(input)?;
    let mix = cfg.mix.evaluate().map_err(input)?;
    if let Some(f) = field {
        check_field(f)?;
    }
    let scheme = cfg.placement.scheme;
    if scheme == Scheme::Pggf && field.is_none() {
        return Err(PlaceError::NoField);
    }
    let seed = cfg.placement.seed;
    let mut rng = Pcg64Mcg::seed_from_u64(ldpm_formats::seed::derive(seed, STREAM_SIZES));
    let table = cfg
        .zoning
        .as_ref()
        .map(|z| zones::DMinTable::new(geom.as_ref(), z));
    let (target, diameters) = match &table {
        None => {
            let target = geom.volume() * mix.aggregate_fraction * cfg.grading.simulated_share();
            (
                target,
                grading::sample_diameters(&cfg.grading, target, &mut rng),
            )
        }
        Some(t) => {
            let target = geom.volume() * mix.aggregate_fraction * t.target_share(&cfg.grading);
            let ds = zones::sample_diameters_thinned(
                &cfg.finest_grading(),
                target,
                |d| t.fraction_at_most(d),
                &mut rng,
            );
            (target, ds)
        }
    };
    let t_sizes = t0.elapsed().as_secs_f64();
    let surf = generated_surface(cfg, geom.as_ref());
    let surface_radii = cfg.surface_node_radii(&surf.positions);
    let zoned = cfg.zoning.as_ref().map(|z| Zoned {
        zoning: z,
        surface_radii: &surface_radii,
    });
    let t_surface = t0.elapsed().as_secs_f64() - t_sizes;
    let rules = placement_rules(cfg);
    let fmap = field.map(|f| FieldMap::new(&f.field, geom.bbox().into_iter().fold(0.0, f64::max)));
    let n = diameters.len();
    let mut prog = |k: usize| progress(k, n);
    let placed = match scheme {
        Scheme::Irpp => placement::place_irpp(
            geom.as_ref(),
            &surf.positions,
            &diameters,
            &rules,
            zoned,
            fmap,
            seed,
            &mut prog,
        ),
        Scheme::Pggf => placement::place_pggf(
            geom.as_ref(),
            &surf.positions,
            &diameters,
            &rules,
            zoned,
            fmap.expect("checked above"),
            seed,
            &mut prog,
        ),
    };
    let t_place = t0.elapsed().as_secs_f64() - t_sizes - t_surface;
    let mut warnings = Vec::new();
    let jam = placed.jam.map(|(i, attempts)| {
        let reached: f64 = diameters[..placed.positions.len()]
            .iter()
            .map(|&d| sphere_volume(d))
            .sum();
        JamInfo {
            placed: placed.positions.len(),
            total: n,
            diameter: diameters[i],
            attempts,
            fraction_reached: reached / geom.volume(),
            fraction_target: target / geom.volume(),
        }
    });
    if let Some(j) = &jam {
        if !allow_partial {
            return Err(PlaceError::Jammed(Box::new(j.clone())));
        }
        warnings.push(format!(
            "partial placement kept (partial placements allowed): {} of {} particles, aggregate fraction {:.4} of the target {:.4}",
            j.placed, j.total, j.fraction_reached, j.fraction_target
        ));
    }
    let ds = diameters[..placed.positions.len()].to_vec();
    let intensity = if placed.intensity.is_empty() {
        vec![0.0; ds.len()]
    } else {
        placed.intensity.clone()
    };
    assemble(Assembly {
        cfg,
        geometry: geom.as_ref(),
        mix,
        surface: surf,
        surface_source: "generated",
        positions: placed.positions,
        diameters: ds,
        particle_intensity: intensity,
        field,
        fmap,
        scheme: scheme.name(),
        command: "generate",
        attempts: placed.stats,
        planned: n,
        target,
        jam,
        warnings,
        timings: Timings {
            sizes: t_sizes,
            surface: t_surface,
            placement: t_place,
            verify: 0.0,
            total: 0.0,
        },
        t0,
        extra_params: None,
        surface_intensity: None,
        table,
    })
}

/// Builds a meso-structure from an imported list (see [`crate::import`]). Particles are
/// sorted largest first; surface nodes from the list are classified by the faces they lie
/// on (or generated when the list has none). Centres outside the specimen and surface nodes
/// off the surface are errors; gap-rule violations are reported, and are errors with
/// `strict`.
pub fn import_particles(
    cfg: &Resolved,
    data: &CsvData,
    csv_path: &str,
    field: Option<&FieldInput>,
    strict: bool,
) -> Result<Outcome, PlaceError> {
    let t0 = Instant::now();
    if cfg.zoning.is_some() {
        return Err(input(
            "place import does not take [[zone]] tables (an imported list brings its own sizes); remove them from the config",
        ));
    }
    let geom = geometry::from_specimen(&cfg.specimen).map_err(input)?;
    let mix = cfg.mix.evaluate().map_err(input)?;
    if let Some(f) = field {
        check_field(f)?;
    }
    let mut warnings = Vec::new();
    if !data.ignored_columns.is_empty() {
        warnings.push(format!(
            "{csv_path}: columns ignored: {}",
            data.ignored_columns.join(", ")
        ));
    }
    // particles, largest first (stable)
    let mut parts: Vec<(usize, [f64; 3], f64)> = data
        .rows
        .iter()
        .filter(|r| r.kind == Some(NodeKind::Interior))
        .map(|r| (r.line, r.x, r.d))
        .collect();
    let outside: Vec<usize> = parts
        .iter()
        .filter(|(_, x, _)| geom.signed_distance(*x) < 0.0)
        .map(|(l, _, _)| *l)
        .collect();
    if let Some(first) = outside.first() {
        return Err(input(format!(
            "{csv_path}: {} particle centres lie outside the {} (first on line {first}); the list must \
             use the specimen frame (bounding box from the origin, mm) — check --shape and the dimensions",
            outside.len(),
            geom.describe()
        )));
    }
    parts.sort_by(|a, b| b.2.total_cmp(&a.2));
    // surface nodes
    let tol = 1e-5 * geom.bbox().into_iter().fold(0.0, f64::max);
    let srows: Vec<_> = data
        .rows
        .iter()
        .filter(|r| r.kind != Some(NodeKind::Interior))
        .collect();
    let (surf, source) = if srows.is_empty() {
        (
            surface::build_surface(geom.as_ref(), cfg.surface_spacing_mm(), cfg.placement.seed),
            "generated",
        )
    } else {
        let mut classified: Vec<(NodeKind, [f64; 3], Vec<usize>)> = Vec::with_capacity(srows.len());
        let mut off = Vec::new();
        let mut relabelled = 0;
        for r in &srows {
            let faces = geom.faces_at(r.x, tol);
            let kind = match faces.len() {
                0 => {
                    off.push(r.line);
                    continue;
                }
                1 => NodeKind::Face,
                2 => NodeKind::Edge,
                _ => NodeKind::Vertex,
            };
            if r.kind.is_some_and(|k| k != kind) {
                relabelled += 1;
            }
            classified.push((kind, r.x, faces));
        }
        if let Some(first) = off.first() {
            return Err(input(format!(
                "{csv_path}: {} surface nodes are not on the surface of the {} within {tol:.1e} mm \
                 (first on line {first}); fix their coordinates or mark them interior",
                off.len(),
                geom.describe()
            )));
        }
        if relabelled > 0 {
            warnings.push(format!(
                "{relabelled} surface nodes were relabelled by the faces they lie on (vertex: 3+, edge: 2, face: 1)"
            ));
        }
        classified.sort_by_key(|(k, _, _)| *k as u8);
        let positions: Vec<[f64; 3]> = classified.iter().map(|c| c.1).collect();
        let kinds: Vec<NodeKind> = classified.iter().map(|c| c.0).collect();
        let faces = geom
            .face_labels()
            .iter()
            .enumerate()
            .map(|(fi, label)| {
                let ids: Vec<u32> = classified
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.2.contains(&fi))
                    .map(|(i, _)| i as u32)
                    .collect();
                ldpm_formats::particles::SurfaceFace {
                    label: label.to_string(),
                    triangles: surface::triangulate_face(geom.as_ref(), fi, &ids, &positions),
                    nodes: ids,
                }
            })
            .collect();
        (
            Surface {
                positions,
                kinds,
                faces,
            },
            "imported",
        )
    };
    let t_surface = t0.elapsed().as_secs_f64();
    let positions: Vec<[f64; 3]> = parts.iter().map(|p| p.1).collect();
    let diameters: Vec<f64> = parts.iter().map(|p| p.2).collect();
    let d_field = geom.bbox().into_iter().fold(0.0, f64::max);
    let fmap = field.map(|f| FieldMap::new(&f.field, d_field));
    let intensity = match fmap {
        Some(f) => positions.iter().map(|&x| f.at(x) as f32).collect(),
        None => vec![0.0; positions.len()],
    };
    let target = geom.volume() * mix.aggregate_fraction * cfg.grading.simulated_share();
    let below = diameters
        .iter()
        .filter(|&&d| d < cfg.grading.d0 * (1.0 - 1e-12))
        .count();
    let above = diameters
        .iter()
        .filter(|&&d| d > cfg.grading.da * (1.0 + 1e-12))
        .count();
    if below + above > 0 {
        warnings.push(format!(
            "{below} particles are smaller than d0 = {} mm and {above} larger than da = {} mm",
            cfg.grading.d0, cfg.grading.da
        ));
    }
    let n = positions.len();
    let out = assemble(Assembly {
        cfg,
        geometry: geom.as_ref(),
        mix,
        surface: surf,
        surface_source: source,
        positions,
        diameters,
        particle_intensity: intensity,
        field,
        fmap,
        scheme: "import",
        command: "import",
        attempts: AttemptStats::default(),
        planned: n,
        target,
        jam: None,
        warnings,
        timings: Timings::surface_only(t_surface),
        t0,
        extra_params: Some((csv_path.to_string(), "csv", data.checksum)),
        surface_intensity: None,
        table: None,
    })?;
    let g = &out.report.gaps;
    let violations = g.pair_violations + g.surface_node_violations + g.boundary_violations;
    if strict && violations > 0 {
        return Err(PlaceError::Strict(format!(
            "{csv_path}: {} pairs closer than the gap rule (δ_s = {}), {} particles too close to surface \
             nodes, {} too close to the boundary ({} overlapping pairs, {} crossing the boundary)",
            g.pair_violations,
            cfg.placement.gap_factor,
            g.surface_node_violations,
            g.boundary_violations,
            g.overlaps,
            g.crossing_boundary
        )));
    }
    Ok(out)
}

/// Derives a zoned set from a fully fine one (`place coarsen`): the interior particles
/// smaller than `d_min` at their centres are dropped, the surface is thinned as a zoned
/// placement thins its own (zones::thin_surface), and everything else is kept as it was,
/// so the fine zone holds the fine set's own particles and the two models differ only
/// where the zones coarsen them (a paired comparison). A zoned placement draws the finest
/// grading thinned by where each size may go and places it largest first; the fine set's
/// particles that pass the `d_min` rule are a sample of the same distribution.
///
/// The particles a kept surface node crowds (placed against the fine surface, whose nodes
/// count with the fine d_0's fictitious diameter) are seated again or dropped
/// ([`placement::reseat`]), and counted in the report.
/// Refused (input errors): a config without zones, a fine set that is zoned already, or one
/// of another specimen, grading or gap factor, or whose d_0 is not the zones' finest.
pub fn coarsen(
    cfg: &Resolved,
    fine: &Particles,
    fine_path: &str,
    fine_checksum: u64,
) -> Result<Outcome, PlaceError> {
    let t0 = Instant::now();
    let Some(zoning) = &cfg.zoning else {
        return Err(input(
            "place coarsen needs [[zone]] tables in the config (the regions that stay fine), e.g. \
             pipelines/configs/specimens/beam100x100x400_adaptive.toml",
        ));
    };
    if fine.zoning.is_some() {
        return Err(input(format!(
            "{fine_path}: the set is zoned already; coarsen a set placed at one d0 (without [[zone]] tables)"
        )));
    }
    let geom = geometry::from_specimen(&cfg.specimen).map_err(input)?;
    if fine.specimen != geom.specimen() {
        return Err(input(format!(
            "{fine_path}: the set is of another specimen than the config's {}; give the specimen config it was placed with",
            geom.describe()
        )));
    }
    let d0 = zoning.finest_d0();
    let g = &cfg.grading;
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    if !same(fine.grading.d0, d0) {
        return Err(input(format!(
            "{fine_path}: grading.d0 = {} mm, but the zones' finest d0 is {d0} mm; place the fine set at d0 = {d0} (or set the zone's d0 to {})",
            fine.grading.d0, fine.grading.d0
        )));
    }
    if !same(fine.grading.da, g.da) || !same(fine.grading.fuller_n, g.n) {
        return Err(input(format!(
            "{fine_path}: grading (da = {} mm, fuller_n = {}) differs from the config's (grading.da = {}, grading.fuller_n = {}); use the grading the set was placed with",
            fine.grading.da, fine.grading.fuller_n, g.da, g.n
        )));
    }
    if !same(fine.gap_factor, cfg.placement.gap_factor) {
        return Err(input(format!(
            "{fine_path}: gap factor {} differs from the config's placement.gap_factor = {}; use the one the set was placed with",
            fine.gap_factor, cfg.placement.gap_factor
        )));
    }
    let mix = cfg.mix.evaluate().map_err(input)?;
    let ns = fine.surface_count();
    let fine_surface = Surface {
        positions: fine.positions[..ns].to_vec(),
        kinds: fine.kinds[..ns].to_vec(),
        faces: fine.faces.clone(),
    };
    let (surf, kept_nodes) = zones::thin_surface(
        fine_surface,
        geom.as_ref(),
        zoning,
        cfg.placement.surface_spacing,
    );
    let surface_intensity: Vec<f32> = kept_nodes.iter().map(|&i| fine.intensity[i]).collect();
    let t_surface = t0.elapsed().as_secs_f64();
    // the d_min rule, then the gap rule to the kept surface
    let interior = ns..fine.len();
    let passes: Vec<usize> = interior
        .clone()
        .filter(|&i| fine.diameters[i] >= zoning.d_min(fine.positions[i]) * (1.0 - 1e-12))
        .collect();
    let radii = cfg.surface_node_radii(&surf.positions);
    let seats = placement::reseat(
        geom.as_ref(),
        &surf.positions,
        &passes
            .iter()
            .map(|&i| (fine.positions[i], fine.diameters[i]))
            .collect::<Vec<_>>(),
        &placement_rules(cfg),
        Zoned {
            zoning,
            surface_radii: &radii,
        },
        g.da,
        cfg.placement.seed,
    );
    // (fine index, position) of every particle kept; `passes` is largest first, as every
    // placement writes its particles, and the seats keep its order
    let kept: Vec<(usize, [f64; 3])> = passes
        .iter()
        .zip(&seats)
        .filter_map(|(&i, s)| match *s {
            Seat::Kept => Some((i, fine.positions[i])),
            Seat::Moved(y) => Some((i, y)),
            Seat::Dropped => None,
        })
        .collect();
    let count = |f: fn(&Seat) -> bool| seats.iter().filter(|s| f(s)).count();
    let crowded: Vec<usize> = passes
        .iter()
        .zip(&seats)
        .filter(|(_, s)| !matches!(s, Seat::Kept))
        .map(|(&i, _)| i)
        .collect();
    let dropped_volume: f64 = passes
        .iter()
        .zip(&seats)
        .filter(|(_, s)| matches!(s, Seat::Dropped))
        .map(|(&i, _)| sphere_volume(fine.diameters[i]))
        .sum::<f64>()
        + 0.0; // an empty sum is −0
    let summary = CoarsenReport {
        fine: fine_path.to_string(),
        fine_particles: interior.len(),
        kept: kept.len(),
        below_d_min: interior.len() - passes.len(),
        crowded: crowded.len(),
        moved: count(|s| matches!(s, Seat::Moved(_))),
        dropped: count(|s| matches!(s, Seat::Dropped)),
        in_finest_region: crowded
            .iter()
            .filter(|&&i| zoning.d_min(fine.positions[i]) <= d0 * (1.0 + 1e-9))
            .count(),
        dropped_volume,
        fine_surface_nodes: ns,
        surface_nodes: surf.len(),
    };
    let table = zones::DMinTable::new(geom.as_ref(), zoning);
    let target = geom.volume() * mix.aggregate_fraction * table.target_share(g);
    let mut warnings = Vec::new();
    if summary.dropped > 0 {
        warnings.push(format!(
            "{} particles ({:.4e} mm³) dropped: a coarser surface node crowds them and no free position was found for them",
            summary.dropped, dropped_volume
        ));
    }
    let scheme = match fine.scheme.as_str() {
        "irpp" => "irpp",
        "pggf" => "pggf",
        _ => "import",
    };
    let mut out = assemble(Assembly {
        cfg,
        geometry: geom.as_ref(),
        mix,
        surface: surf,
        surface_source: "coarsened",
        positions: kept.iter().map(|k| k.1).collect(),
        diameters: kept.iter().map(|k| fine.diameters[k.0]).collect(),
        particle_intensity: kept.iter().map(|k| fine.intensity[k.0]).collect(),
        field: None,
        fmap: None,
        scheme,
        command: "coarsen",
        attempts: AttemptStats::default(),
        planned: summary.kept,
        target,
        jam: None,
        warnings,
        timings: Timings::surface_only(t_surface),
        t0,
        extra_params: Some((fine_path.to_string(), "fine", fine_checksum)),
        surface_intensity: Some(surface_intensity),
        table: Some(table),
    })?;
    out.report.coarsened = Some(summary);
    Ok(out)
}

/// Everything [`assemble`] needs.
struct Assembly<'a> {
    cfg: &'a Resolved,
    geometry: &'a dyn Geometry,
    mix: MixReport,
    surface: Surface,
    surface_source: &'static str,
    positions: Vec<[f64; 3]>,
    diameters: Vec<f64>,
    particle_intensity: Vec<f32>,
    field: Option<&'a FieldInput>,
    fmap: Option<FieldMap<'a>>,
    scheme: &'static str,
    command: &'static str,
    attempts: AttemptStats,
    planned: usize,
    target: f64,
    jam: Option<JamInfo>,
    warnings: Vec<String>,
    timings: Timings,
    t0: Instant,
    /// The input file besides the config: (path, role, checksum), role `csv` or `fine`.
    extra_params: Option<(String, &'static str, u64)>,
    /// Surface-node intensities to keep (a coarsened set's own); `None`: from the field.
    surface_intensity: Option<Vec<f32>>,
    /// The `d_min` quadrature of a zoned specimen (built once, for the sizes and the report).
    table: Option<zones::DMinTable>,
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    if a.len() < 2 {
        return 0.0;
    }
    let ma = a.iter().sum::<f64>() / n;
    let mb = b.iter().sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa == 0.0 || sbb == 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

fn assemble(a: Assembly<'_>) -> Result<Outcome, PlaceError> {
    let cfg = a.cfg;
    let geom = a.geometry;
    let volume = geom.volume();
    let t_verify = Instant::now();
    let gaps = verify::check_gaps(
        geom,
        &a.surface.positions,
        &cfg.surface_node_radii(&a.surface.positions),
        &a.positions,
        &a.diameters,
        cfg.placement.gap_factor,
    );
    let verify_s = t_verify.elapsed().as_secs_f64();
    let mut warnings = a.warnings;
    if gaps.pair_violations + gaps.surface_node_violations + gaps.boundary_violations > 0 {
        warnings.push(format!(
            "gap rule violated: {} pairs, {} particles near surface nodes, {} near the boundary \
             ({} overlapping pairs, {} crossing the boundary)",
            gaps.pair_violations,
            gaps.surface_node_violations,
            gaps.boundary_violations,
            gaps.overlaps,
            gaps.crossing_boundary
        ));
    }
    let placed: f64 = a.diameters.iter().map(|&d| sphere_volume(d)).sum();
    let ns = a.surface.len();
    let count = |k: NodeKind| a.surface.kinds.iter().filter(|&&x| x == k).count();
    let counts = Counts {
        vertex: count(NodeKind::Vertex),
        edge: count(NodeKind::Edge),
        face: count(NodeKind::Face),
        surface: ns,
        interior: a.positions.len(),
        total: ns + a.positions.len(),
    };
    let faces = a
        .surface
        .faces
        .iter()
        .enumerate()
        .map(|(fi, f)| {
            let area: f64 = f
                .triangles
                .iter()
                .map(|t| {
                    let [p, q, r] = t.map(|i| a.surface.positions[i as usize]);
                    let n = vec3::cross(vec3::sub(q, p), vec3::sub(r, p));
                    0.5 * vec3::dot(n, n).sqrt()
                })
                .sum();
            FaceSummary {
                label: f.label.clone(),
                nodes: f.nodes.len(),
                triangles: f.triangles.len(),
                area_ratio: area / geom.face_area(fi),
            }
        })
        .collect::<Vec<_>>();
    for f in &faces {
        if (f.area_ratio - 1.0).abs() > 0.02 {
            warnings.push(format!(
                "the triangles of face {} cover {:.3} of its area; the surface is not closed there",
                f.label, f.area_ratio
            ));
        }
    }
    let surface_intensity: Vec<f32> = match (a.surface_intensity, a.fmap) {
        (Some(kept), _) => kept,
        (None, Some(f)) => a
            .surface
            .positions
            .iter()
            .map(|&x| f.at(x) as f32)
            .collect(),
        (None, None) => vec![0.0; ns],
    };
    let field_report = match (a.field, a.fmap) {
        (Some(fi), Some(fm)) => {
            let mut rng = Pcg64Mcg::seed_from_u64(ldpm_formats::seed::derive(
                cfg.placement.seed,
                STREAM_FIELD_MEAN,
            ));
            let (lo, hi) = geom.sampling_box(0.0);
            let (mut sum, mut k) = (0.0, 0usize);
            while k < 20_000 {
                let x = [0, 1, 2].map(|i| lo[i] + (hi[i] - lo[i]) * rng.random::<f64>());
                if geom.contains(x, 0.0) {
                    sum += fm.at(x);
                    k += 1;
                }
            }
            let ints: Vec<f64> = a.particle_intensity.iter().map(|&v| v as f64).collect();
            let vols: Vec<f64> = a.diameters.iter().map(|&d| sphere_volume(d)).collect();
            let np = ints.len().max(1) as f64;
            Some(FieldReport {
                path: fi.path.clone(),
                checksum: fi.checksum,
                shape: fi.field.shape,
                governing: a.scheme == "pggf",
                mean_in_specimen: sum / 20_000.0,
                mean_at_particles: ints.iter().sum::<f64>() / np,
                volume_weighted_mean_at_particles: ints
                    .iter()
                    .zip(&vols)
                    .map(|(i, v)| i * v)
                    .sum::<f64>()
                    / vols.iter().sum::<f64>().max(f64::MIN_POSITIVE),
                diameter_intensity_correlation: pearson(&a.diameters, &ints),
            })
        }
        _ => None,
    };
    let fuller: &Fuller = &cfg.grading;
    // a zoned set against its own size distribution (the Fuller curve of the finest d0,
    // thinned where the zones do not reach), otherwise against the grading's
    let ks = match &a.table {
        None => grading::ks_statistic(&a.diameters, |d| fuller.cdf(d)),
        Some(t) => {
            let sizes = zones::ZonedSizes::new(t, &cfg.finest_grading());
            grading::ks_statistic(&a.diameters, |d| sizes.cdf(d))
        }
    };
    let largest = sphere_volume(fuller.da);
    let report = Report {
        tool: "place".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        command: a.command.into(),
        specimen: geom.describe(),
        scheme: a.scheme.into(),
        sampler: if a.scheme == "irpp" {
            cfg.placement.sampler.name().into()
        } else {
            String::new()
        },
        seed: cfg.placement.seed,
        gap_factor: cfg.placement.gap_factor,
        mix: a.mix.clone(),
        grading: GradingReport {
            fuller_n: fuller.n,
            d0: fuller.d0,
            da: fuller.da,
            simulated_share: fuller.simulated_share(),
            mean_particle_volume: fuller.mean_particle_volume(),
            ks_statistic: ks,
            ks_critical_1pct: grading::ks_critical_1pct(a.diameters.len().max(1)),
        },
        counts,
        surface: SurfaceReport {
            spacing: cfg.surface_spacing_mm(),
            node_radius: cfg.surface_node_radius_mm(),
            source: a.surface_source.into(),
            faces,
        },
        volume: VolumeReport {
            specimen: volume,
            target: a.target,
            placed,
            target_fraction: a.target / volume,
            reached_fraction: placed / volume,
            shortfall_in_largest_particles: (a.target - placed) / largest,
            particles_planned: a.planned,
            particles_placed: a.positions.len(),
        },
        gaps,
        attempts: a.attempts,
        field: field_report,
        partial: a.jam.is_some(),
        jam: a.jam,
        warnings,
        sieve: grading::sieve_curve(fuller, &a.diameters, 25),
        coarsened: None,
        zones: match (&cfg.zoning, &a.table) {
            (Some(z), Some(t)) => zones::region_reports(
                z,
                t,
                fuller,
                a.mix.aggregate_fraction,
                &a.positions,
                &a.diameters,
            ),
            _ => Vec::new(),
        },
        timings: Timings {
            verify: verify_s,
            total: a.t0.elapsed().as_secs_f64(),
            ..a.timings
        },
    };
    let mut positions = a.surface.positions;
    let mut diameters = vec![0.0; ns];
    let mut kinds = a.surface.kinds;
    let mut intensity = surface_intensity;
    positions.extend_from_slice(&a.positions);
    diameters.extend_from_slice(&a.diameters);
    kinds.resize(ns + a.positions.len(), NodeKind::Interior);
    intensity.extend_from_slice(&a.particle_intensity);
    let particles = Particles {
        specimen: geom.specimen(),
        grading: Grading {
            fuller_n: fuller.n,
            d0: fuller.d0,
            da: fuller.da,
        },
        aggregate_fraction: a.mix.aggregate_fraction,
        target_volume: a.target,
        placed_volume: placed,
        scheme: a.scheme.into(),
        gap_factor: cfg.placement.gap_factor,
        positions,
        diameters,
        kinds,
        intensity,
        faces: a.surface.faces,
        zoning: cfg.zoning.clone(),
    };
    let mut params = serde_json::json!({
        "config": cfg,
        "csv": a.extra_params.as_ref().filter(|e| e.1 == "csv").map(|e| &e.0),
    });
    if let Some((p, "fine", _)) = &a.extra_params {
        params["fine"] = serde_json::Value::from(p.as_str());
    }
    let mut provenance = Provenance::new(
        "place",
        env!("CARGO_PKG_VERSION"),
        &params.to_string(),
        Some(cfg.placement.seed),
    );
    if let Some(f) = a.field {
        provenance = provenance.with_input(&f.path, "field", f.checksum);
    }
    if let Some((p, role, sum)) = &a.extra_params {
        provenance = provenance.with_input(p, role, *sum);
    }
    Ok(Outcome {
        particles,
        provenance,
        report,
    })
}
