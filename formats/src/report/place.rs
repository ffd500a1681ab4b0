//! `place`'s report (`place --report`, `--json`): what was asked, what was reached, and how.
//! Written by `place`, read by `mcstats-accuracy` (and anyone else) through [`PlaceReport`].

use serde::{Deserialize, Serialize};

/// Node counts by kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Counts {
    /// Vertex (corner) nodes.
    pub vertex: usize,
    /// Edge (and rim) nodes.
    pub edge: usize,
    /// Face nodes.
    pub face: usize,
    /// Surface nodes in all.
    pub surface: usize,
    /// Aggregate particles.
    pub interior: usize,
    /// All nodes.
    pub total: usize,
}

/// One face of the surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaceSummary {
    /// Label.
    pub label: String,
    /// Nodes on the face (its boundary included).
    pub nodes: usize,
    /// Triangles.
    pub triangles: usize,
    /// Area of the triangles over the area of the face (1 for a flat face; a little below 1
    /// for the polygonal approximation of a curved one).
    pub area_ratio: f64,
}

/// The surface nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceReport {
    /// Surface node spacing h, mm.
    pub spacing: f64,
    /// Radius a surface node counts with in the gap rule, mm.
    pub node_radius: f64,
    /// Where the surface nodes came from (`generated` or `imported`).
    pub source: String,
    /// Faces.
    pub faces: Vec<FaceSummary>,
}

/// Grading and the check of the sampled sizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GradingReport {
    /// Fuller exponent.
    pub fuller_n: f64,
    /// d_0, mm.
    pub d0: f64,
    /// d_a, mm.
    pub da: f64,
    /// Share of the aggregate volume simulated, `1 − (d_0/d_a)^n`.
    pub simulated_share: f64,
    /// Expected particle volume, mm³.
    pub mean_particle_volume: f64,
    /// Kolmogorov–Smirnov statistic of the placed diameters against the Fuller number CDF.
    pub ks_statistic: f64,
    /// Its critical value at the 1 % level.
    pub ks_critical_1pct: f64,
}

/// Target and reached volumes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VolumeReport {
    /// Specimen volume, mm³.
    pub specimen: f64,
    /// Target simulated aggregate volume V_a0, mm³.
    pub target: f64,
    /// Placed aggregate volume, mm³.
    pub placed: f64,
    /// Target simulated aggregate fraction (of the specimen volume).
    pub target_fraction: f64,
    /// Reached simulated aggregate fraction.
    pub reached_fraction: f64,
    /// Shortfall in volumes of the largest possible particle (π d_a³/6); below 1 for a
    /// complete placement.
    pub shortfall_in_largest_particles: f64,
    /// Particles drawn.
    pub particles_planned: usize,
    /// Particles placed.
    pub particles_placed: usize,
}

/// The field at the nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldReport {
    /// Field file.
    pub path: String,
    /// Its payload checksum.
    pub checksum: u64,
    /// Lattice shape.
    pub shape: [usize; 3],
    /// Whether the field governed the placement (PGGF) or was only recorded (IRPP, import).
    pub governing: bool,
    /// Mean field value over the specimen (uniform sample of 20 000 points).
    pub mean_in_specimen: f64,
    /// Mean intensity at the particle centres.
    pub mean_at_particles: f64,
    /// Volume-weighted mean intensity at the particle centres.
    pub volume_weighted_mean_at_particles: f64,
    /// Pearson correlation of particle diameter and intensity.
    pub diameter_intensity_correlation: f64,
}

/// Wall-clock times of the stages, s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlaceTimings {
    /// Size sampling.
    pub sizes: f64,
    /// Surface nodes and triangulation.
    pub surface: f64,
    /// Placement (or import validation).
    pub placement: f64,
    /// Gap verification.
    pub verify: f64,
    /// Everything in the library call.
    pub total: f64,
}

impl PlaceTimings {
    /// The timings of a run that samples no sizes and places nothing (`import`, `coarsen`):
    /// the surface so far; verify and total are filled in at the end.
    pub fn surface_only(surface: f64) -> Self {
        Self {
            sizes: 0.0,
            surface,
            placement: 0.0,
            verify: 0.0,
            total: 0.0,
        }
    }
}

/// The report of a `place` run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlaceReport {
    /// Producer.
    pub tool: String,
    /// Producer version.
    pub version: String,
    /// `generate` or `import`.
    pub command: String,
    /// Specimen description.
    pub specimen: String,
    /// Scheme (`irpp`, `pggf`, `import`).
    pub scheme: String,
    /// IRPP sampler (`voxel` or `uniform`; empty otherwise).
    pub sampler: String,
    /// Seed.
    pub seed: u64,
    /// Gap factor δ_s.
    pub gap_factor: f64,
    /// Mix design, both routes.
    pub mix: MixReport,
    /// Grading.
    pub grading: GradingReport,
    /// Node counts.
    pub counts: Counts,
    /// Surface nodes.
    pub surface: SurfaceReport,
    /// Volumes.
    pub volume: VolumeReport,
    /// Gaps and rule violations.
    pub gaps: GapReport,
    /// Attempts of the placement (zero for an import).
    pub attempts: AttemptStats,
    /// Field statistics, when a field was given.
    pub field: Option<FieldReport>,
    /// True when the placement jammed and the partial set was kept (`--allow-partial`).
    pub partial: bool,
    /// Where the placement jammed.
    pub jam: Option<JamInfo>,
    /// Warnings (also logged on stderr).
    pub warnings: Vec<String>,
    /// Reached sieve curve against the target.
    pub sieve: Vec<SievePoint>,
    /// A zoned specimen: each zone, then the transition and the rest (absent otherwise).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub zones: Vec<ZoneReport>,
    /// A set derived from a fully fine one by `place coarsen` (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coarsened: Option<CoarsenReport>,
    /// Stage timings, s (not part of the artifact; they vary between runs).
    pub timings: PlaceTimings,
}

/// What `place coarsen` kept of the fully fine set it was given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoarsenReport {
    /// The fine set's path.
    pub fine: String,
    /// Its interior particles.
    pub fine_particles: usize,
    /// Of them, kept.
    pub kept: usize,
    /// Dropped: smaller than `d_min` at their centres.
    pub below_d_min: usize,
    /// Closer to a kept (coarser) surface node than the gap rule allows.
    pub crowded: usize,
    /// Of them, seated again away from the surface (the rest dropped).
    pub moved: usize,
    /// Of them, dropped (no free position found).
    pub dropped: usize,
    /// Of the crowded, those in the finest region (where `d_min` is the finest d0: a
    /// surface node of the transition next to a zone crowds them); pushed inward within it,
    /// or dropped. The only particles of the fine zones that are not the fine set's own.
    pub in_finest_region: usize,
    /// Volume of the dropped particles, mm³.
    pub dropped_volume: f64,
    /// The fine set's surface nodes.
    pub fine_surface_nodes: usize,
    /// Of them, kept.
    pub surface_nodes: usize,
}

/// One region of a zoned specimen: a zone, the transition around the zones, or the rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ZoneReport {
    /// Zone name, `transition` or `elsewhere`.
    pub name: String,
    /// Smallest particle diameter there, mm (`None` in the transition, where it varies).
    pub d0: Option<f64>,
    /// Volume of the region inside the specimen, mm³ (grid quadrature).
    pub volume: f64,
    /// Particles centred in the region.
    pub particles: usize,
    /// Their volume over the region's volume.
    pub aggregate_fraction: f64,
    /// The simulated fraction the grading asks there, v_a (1 − (d0/d_a)^n) (`None` in the
    /// transition).
    pub target_fraction: Option<f64>,
    /// Kolmogorov–Smirnov statistic of the region's diameters against the Fuller curve of
    /// its d0 (`None` in the transition or with fewer than 2 particles).
    pub ks_statistic: Option<f64>,
    /// The 1 % critical value of that statistic.
    pub ks_critical_1pct: Option<f64>,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) => format!("{x:.digits$}"),
        None => "none within search".into(),
    }
}

impl PlaceReport {
    /// A human summary (a few lines, for stdout).
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let m = &self.mix;
        let v = &self.volume;
        let c = &self.counts;
        let g = &self.gaps;
        s += &format!(
            "place {}: {} ({}{}), seed {}\n",
            self.command,
            self.specimen,
            self.scheme,
            if self.sampler.is_empty() {
                String::new()
            } else {
                format!(", {} sampler", self.sampler)
            },
            self.seed
        );
        s += &format!(
            "  mix: v_a = {:.4} by {} (absolute volume {:.4}; a/c route {:.4}, whose volumes sum to {:.3})\n",
            m.aggregate_fraction,
            m.route,
            m.absolute_volume_fraction,
            m.ac_fraction,
            m.ac_volume_sum
        );
        s += &format!(
            "  grading: Fuller n = {}, d0 = {} mm{}, da = {} mm, simulated share {:.4}; sizes KS D = {:.4} (1% critical {:.4})\n",
            self.grading.fuller_n,
            self.grading.d0,
            if self.zones.is_empty() {
                ""
            } else {
                " outside the zones"
            },
            self.grading.da,
            self.grading.simulated_share,
            self.grading.ks_statistic,
            self.grading.ks_critical_1pct
        );
        for z in &self.zones {
            let d0 =
                z.d0.map_or("graded".to_string(), |d| format!("d0 = {d} mm"));
            let target = z
                .target_fraction
                .map_or(String::new(), |t| format!(" (target {t:.4})"));
            let ks = match (z.ks_statistic, z.ks_critical_1pct) {
                (Some(k), Some(c)) => format!("; KS D = {k:.4} (1% critical {c:.4})"),
                _ => String::new(),
            };
            s += &format!(
                "  zone {}: {d0}, {:.4e} mm³, {} particles, aggregate fraction {:.4}{target}{ks}\n",
                z.name, z.volume, z.particles, z.aggregate_fraction
            );
        }
        let spacing = if self.zones.is_empty() {
            format!("surface spacing {} mm", self.surface.spacing)
        } else {
            format!(
                "surface spacing {} mm outside the zones, finer in them",
                self.surface.spacing
            )
        };
        s += &format!(
            "  nodes: {} vertex, {} edge, {} face, {} particles ({} in all); {spacing}\n",
            c.vertex, c.edge, c.face, c.interior, c.total
        );
        s += &format!(
            "  volume: target {:.6e} mm³ ({:.4} of the specimen), placed {:.6e} mm³ ({:.4}); shortfall {:.3} largest-particle volumes\n",
            v.target,
            v.target_fraction,
            v.placed,
            v.reached_fraction,
            v.shortfall_in_largest_particles
        );
        s += &format!(
            "  gaps: smallest clear gap {} mm, smallest gap/(r1+r2) {} (rule ≥ {}); to surface nodes {}, to the boundary {}; {} pair, {} surface-node, {} boundary violations\n",
            opt(g.min_gap, 4),
            opt(g.min_ratio, 4),
            self.gap_factor,
            opt(g.min_surface_node_ratio, 4),
            opt(g.min_boundary_ratio, 4),
            g.pair_violations,
            g.surface_node_violations,
            g.boundary_violations
        );
        if self.command == "generate" {
            let a = &self.attempts;
            s += &format!(
                "  attempts: {} ({} boundary, {} particle, {} surface node, {} dead voxel rejections), at most {} for one particle\n",
                a.total,
                a.rejected_boundary,
                a.rejected_particle,
                a.rejected_surface_node,
                a.rejected_dead_voxel,
                a.max_for_one_particle
            );
        }
        if let Some(c) = &self.coarsened {
            s += &format!(
                "  coarsened from {}: {} of {} particles kept ({} below d_min dropped; {} crowded by coarser surface nodes, {} of them in the finest region: {} moved, {} dropped, {:.4e} mm³), {} of {} surface nodes\n",
                c.fine,
                c.kept,
                c.fine_particles,
                c.below_d_min,
                c.crowded,
                c.in_finest_region,
                c.moved,
                c.dropped,
                c.dropped_volume,
                c.surface_nodes,
                c.fine_surface_nodes
            );
        }
        if let Some(f) = &self.field {
            s += &format!(
                "  field {}: mean {:.4} in the specimen, {:.4} at particles ({:.4} volume-weighted), corr(d, intensity) = {:.4}\n",
                f.path,
                f.mean_in_specimen,
                f.mean_at_particles,
                f.volume_weighted_mean_at_particles,
                f.diameter_intensity_correlation
            );
        }
        let t = &self.timings;
        s += &format!(
            "  time: {:.3} s (sizes {:.3}, surface {:.3}, placement {:.3}, verify {:.3})\n",
            t.total, t.sizes, t.surface, t.placement, t.verify
        );
        for w in &self.warnings {
            s += &format!("  warning: {w}\n");
        }
        s
    }
}

impl super::Report for PlaceReport {
    const VERSION: u32 = 1;
}

/// Where and how a placement jammed.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JamInfo {
    /// Particles placed before the jam.
    pub placed: usize,
    /// Particles that were to be placed.
    pub total: usize,
    /// Diameter of the particle that could not be placed, mm.
    pub diameter: f64,
    /// Consecutive attempts spent on it (the budget `max_attempts`).
    pub attempts: u64,
    /// Simulated aggregate volume fraction reached (of the specimen volume).
    pub fraction_reached: f64,
    /// Target simulated aggregate volume fraction.
    pub fraction_target: f64,
}

impl JamInfo {
    /// What jammed, then `fix` (what the user can change, in the caller's words).
    pub fn describe(&self, fix: &str) -> String {
        format!(
            "placement jammed: placed {} of {} particles (aggregate volume fraction {:.4} of the \
             target {:.4}); a particle of d = {:.3} mm found no free position in {} attempts; {fix}",
            self.placed,
            self.total,
            self.fraction_reached,
            self.fraction_target,
            self.diameter,
            self.attempts
        )
    }
}

impl std::fmt::Display for JamInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(
            "lower the aggregate fraction, raise d0, raise placement.max_attempts, or allow a \
             partial placement to keep the partial set",
        ))
    }
}

/// One point of a sieve curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SievePoint {
    /// Sieve size, mm.
    pub size: f64,
    /// Target volume fraction passing (Fuller, all aggregate).
    pub target: f64,
    /// Reached volume fraction passing: the lumped fine share `F(d_0)` plus the placed
    /// particles up to `size`, scaled to the simulated share.
    pub reached: f64,
}

/// Both routes evaluated, and the one used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MixReport {
    /// Route used.
    pub route: String,
    /// `v_a` used for the placement.
    pub aggregate_fraction: f64,
    /// `v_a` by the absolute-volume route.
    pub absolute_volume_fraction: f64,
    /// `v_a` by the a/c route.
    pub ac_fraction: f64,
    /// Volume of cement + water + air + a/c aggregate per unit volume (1 if consistent).
    pub ac_volume_sum: f64,
    /// Cement volume fraction c/ρ_c.
    pub cement_volume: f64,
    /// Water volume fraction w/ρ_w.
    pub water_volume: f64,
    /// Aggregate mass per m³ of concrete by the a/c route, kg/m³.
    pub ac_aggregate_mass: f64,
    /// a/c implied by the absolute-volume route with ρ_agg.
    pub implied_aggregate_cement: f64,
}

/// What the placement tried.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AttemptStats {
    /// Positions tested.
    pub total: u64,
    /// Positions rejected by the boundary rule.
    pub rejected_boundary: u64,
    /// Positions rejected by the grid test for a placed particle.
    pub rejected_particle: u64,
    /// Positions rejected by the grid test for a surface node.
    pub rejected_surface_node: u64,
    /// Positions rejected by the dead-voxel pre-test (for a particle or a surface node).
    pub rejected_dead_voxel: u64,
    /// Most positions one particle needed.
    pub max_for_one_particle: u64,
    /// PGGF: random positions generated (the initial N_0 plus one per discard).
    pub candidates_generated: u64,
    /// IRPP: positions drawn from the live voxels (the `voxel` sampler).
    pub drawn_from_live_voxels: u64,
    /// Fraction of the dead-voxel map marked at the end.
    pub dead_voxel_fraction: f64,
    /// Positions rejected because the particle is finer than the zoning's `d_min` there
    /// (present only for a zoned specimen).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rejected_zone: u64,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

/// Smallest gaps and rule violations of a particle set.
///
/// Gap *ratios* are the clear gap divided by the sum of the radii (particles: `r_1 + r_2`;
/// surface nodes: `r + r_s`; boundary: `r`), the quantity the gap factor δ_s bounds from
/// below. Pairs are searched up to a ratio of `search_ratio`; when no pair is closer the
/// minima are reported as `None`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GapReport {
    /// Smallest clear gap between two particles, mm.
    pub min_gap: Option<f64>,
    /// The pair (particle indices, 0 = first particle) with the smallest gap ratio.
    pub min_ratio_pair: Option<(usize, usize)>,
    /// Smallest gap ratio between two particles.
    pub min_ratio: Option<f64>,
    /// Pairs whose gap ratio is below δ_s.
    pub pair_violations: usize,
    /// Pairs that overlap (negative clear gap).
    pub overlaps: usize,
    /// Smallest clear gap to a surface node's sphere (radius r_s) over `r + r_s`.
    pub min_surface_node_ratio: Option<f64>,
    /// Particles closer to a surface node than the gap rule allows.
    pub surface_node_violations: usize,
    /// Smallest clear gap to the boundary over `r` (−1 or less: centre outside).
    pub min_boundary_ratio: Option<f64>,
    /// Particles closer to the boundary than `(1 + δ_s)·r`.
    pub boundary_violations: usize,
    /// Particles whose sphere crosses the boundary.
    pub crossing_boundary: usize,
    /// Particles whose centre lies outside the specimen.
    pub centres_outside: usize,
    /// The gap ratio up to which pairs were searched.
    pub search_ratio: f64,
}
