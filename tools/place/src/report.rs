//! The run report: what was asked, what was reached, and how (JSON with `--json` or
//! `--report`, a text summary otherwise).

use serde::{Deserialize, Serialize};

use crate::error::JamInfo;
use crate::grading::SievePoint;
use crate::mix::MixReport;
use crate::placement::AttemptStats;
use crate::verify::GapReport;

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
pub struct Timings {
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

/// The report of a `place` run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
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
    /// Stage timings, s (not part of the artifact; they vary between runs).
    pub timings: Timings,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) => format!("{x:.digits$}"),
        None => "none within search".into(),
    }
}

impl Report {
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
            "  grading: Fuller n = {}, d0 = {} mm, da = {} mm, simulated share {:.4}; sizes KS D = {:.4} (1% critical {:.4})\n",
            self.grading.fuller_n,
            self.grading.d0,
            self.grading.da,
            self.grading.simulated_share,
            self.grading.ks_statistic,
            self.grading.ks_critical_1pct
        );
        s += &format!(
            "  nodes: {} vertex, {} edge, {} face, {} particles ({} in all); surface spacing {} mm\n",
            c.vertex, c.edge, c.face, c.interior, c.total, self.surface.spacing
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
