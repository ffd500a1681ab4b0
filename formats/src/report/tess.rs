//! `tessellate`'s quality report (`tessellate --report`, `--json`): sizes, volumes, facet
//! and tet quality, materials and timings of one tessellation. Written by `tessellate`
//! inside a [`TessReportFile`], read through the same types.

use serde::{Deserialize, Serialize};

/// The file `tessellate --report` writes: the quality report with its paths and the write
/// times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TessReportFile {
    /// The particles read.
    pub input: String,
    /// The `.tess` written.
    pub output: String,
    /// The `.vtu` written, if any.
    pub vtk: Option<String>,
    /// The quality report.
    pub report: TessReport,
    /// Seconds to write the `.tess`.
    pub write_s: f64,
    /// Seconds to write the `.vtu`.
    pub vtk_s: f64,
    /// Seconds of the whole process.
    pub process_s: f64,
    /// The LDPM-preprocessor mesh it was built from (`tessellate import --ldpm-pre`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ldpm_pre: Option<LdpmPreImport>,
    /// The tet list it was built on (`tessellate --tets`), instead of a Delaunay
    /// tetrahedralization.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub given_tets: Option<GivenTets>,
}

/// A tessellation built on a given tet list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GivenTets {
    /// The file of tets.
    pub file: String,
    /// Tets in it.
    pub tets: usize,
    /// Tets given negatively oriented, whose last two vertices were swapped.
    pub reoriented: usize,
}

/// What `tessellate import --ldpm-pre` read, and how the facets it built compare with the
/// file's own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LdpmPreImport {
    /// The mesh's prefix (`dir/LDPMgeo000`).
    pub prefix: String,
    /// Files read.
    pub files: Vec<String>,
    /// The fictitious diameter of the surface nodes used, mm.
    pub surface_diameter_mm: f64,
    /// Where it came from: `--d0` or `facet vertices` (inferred, see `inferred_mm`).
    pub surface_diameter_from: String,
    /// The diameter the facet vertices imply and the largest deviation of one edge's
    /// estimate from it, mm (when the files have facets and facet vertices).
    pub inferred_mm: Option<[f64; 2]>,
    /// The comparison with `<geo>-data-facets.dat` (when the file is there).
    pub check: Option<LdpmPreCheck>,
}

/// What `tessellate export --ldpm-pre` wrote (its `--json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LdpmPreExport {
    /// The files, in the order written.
    pub files: Vec<String>,
    /// Nodes.
    pub nodes: usize,
    /// Surface nodes (written with d = 0).
    pub surface_nodes: usize,
    /// Tets.
    pub tets: usize,
    /// Facets.
    pub facets: usize,
    /// Material-field properties of the `.tess` that the 19-column facet file cannot hold.
    pub not_written: Vec<String>,
}

impl super::Report for LdpmPreExport {
    const VERSION: u32 = 1;
}

/// The largest differences between ldpmkit's facets and a file's, per facet.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LdpmPreDiffs {
    /// |n − p| of the unit normals (n from I to J; the file's p turned to match).
    pub normal: f64,
    /// Distance between the centroids, mm.
    pub centroid_mm: f64,
    /// Relative difference of the projected areas.
    pub area_rel: f64,
    /// Relative difference of the sub-volumes (the facet's two sub-tets).
    pub sub_volume_rel: f64,
}

/// The comparison of a tessellation with the facets of an LDPM-preprocessor file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LdpmPreCheck {
    /// Facets compared.
    pub facets: usize,
    /// Tets whose face or tet point ldpmkit pulled inside (thin surface tets); the generator
    /// leaves them where the construction puts them, so their facets differ.
    pub repaired_tets: usize,
    /// Over all facets.
    pub all: LdpmPreDiffs,
    /// Over the facets of the other tets.
    pub regular: LdpmPreDiffs,
}

impl super::Report for TessReportFile {
    const VERSION: u32 = 1;
}

/// Tets removed by [`remove_face_tets`].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FaceTets {
    /// Tets removed.
    pub removed: usize,
    /// Their volume, mm³.
    pub volume: f64,
    /// The longest edge among them, mm.
    pub longest_edge: f64,
}

/// Distribution of the number of facets per node.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PerNode {
    /// Fewest.
    pub min: usize,
    /// Mean.
    pub mean: f64,
    /// Most.
    pub max: usize,
}

/// Wall-clock seconds of each stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TessTimings {
    /// Delaunay tetrahedralization.
    pub delaunay: f64,
    /// Optional exact Delaunay check.
    pub check: f64,
    /// Construction points, facets and cells.
    pub facets: f64,
    /// Material fields.
    pub materials: f64,
    /// Everything in [`tessellate`].
    pub total: f64,
}

/// The quality report of a tessellation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TessReport {
    /// Nodes (tet vertices).
    pub nodes: usize,
    /// Surface nodes among them.
    pub surface_nodes: usize,
    /// Tets.
    pub tets: usize,
    /// Facets (12 per tet).
    pub facets: usize,
    /// Tet edges.
    pub edges: usize,
    /// Faces on the convex hull.
    pub hull_faces: usize,
    /// Volume of the specimen geometry (analytic), mm³.
    pub specimen_volume: f64,
    /// Volume of the convex hull of the nodes (sum of tet volumes), mm³.
    pub hull_volume: f64,
    /// Sum of the cell volumes, mm³.
    pub cell_volume: f64,
    /// (cell volume − specimen volume) / specimen volume.
    pub cell_vs_specimen: f64,
    /// (cell volume − hull volume) / hull volume.
    pub cell_vs_hull: f64,
    /// Sum of the cell masses, t.
    pub total_mass: f64,
    /// Facets per node.
    pub facets_per_node: PerNode,
    /// Facet quality (shortest edge, smallest facet, inverted facets).
    pub facet_quality: FacetQuality,
    /// Smallest tet shape quality 6√2 V / ℓ_rms³ (1 for a regular tet).
    pub min_tet_quality: f64,
    /// Tets with shape quality below 0.1 (slivers).
    pub slivers: usize,
    /// The tets removed because their four nodes lie on one (curved) face.
    pub face_tets: FaceTets,
    /// Volume of the kept tets, mm³ (the hull less the removed tets).
    pub mesh_volume: f64,
    /// (cell volume − mesh volume) / mesh volume.
    pub cell_vs_mesh: f64,
    /// Volume enclosed by the surface triangulation of `place` (divergence theorem), mm³;
    /// 0 when the particles carry no triangles.
    pub surface_mesh_volume: f64,
    /// Slivers whose four nodes are all surface nodes (on a curved face they are thin by
    /// construction, about h²/8R thick).
    pub surface_slivers: usize,
    /// Delaunay counters.
    pub delaunay: DelaunayStats,
    /// Result of the exact Delaunay check, when asked for.
    pub check: Option<CheckReport>,
    /// Statistics of each material field's multipliers.
    pub materials: Vec<(String, MaterialStats)>,
    /// Stage timings, s.
    pub timings: TessTimings,
}

impl TessReport {
    /// The report as `tessellate` prints it for the `.tess` at `out`.
    pub fn summary(&self, out: &std::path::Path) -> String {
        let r = self;
        format!(
            "{}: {} nodes ({} surface), {} tets, {} facets, {} edges\n\
             volume: cells {:.6e} mm³, specimen {:.6e} (rel {:+.2e}), kept tets {:.6e} (rel {:+.2e}); \
             {} tets on one face removed ({:.3e} mm³, longest edge {:.1} mm)\n\
             mass {:.6e} t; facets per node {}..{} (mean {:.1}); shortest edge {:.4} mm; \
             smallest facet {:.3e} mm²\n\
             quality: inverted facets {}, negative sub-volumes {}; construction points pulled inside \
             {} tet, {} face; slivers {} ({} between surface nodes only, min quality {:.3})\n\
             time: delaunay {:.3} s, facets {:.3} s, total {:.3} s",
            out.display(),
            r.nodes,
            r.surface_nodes,
            r.tets,
            r.facets,
            r.edges,
            r.cell_volume,
            r.specimen_volume,
            r.cell_vs_specimen,
            r.mesh_volume,
            r.cell_vs_mesh,
            r.face_tets.removed,
            r.face_tets.volume,
            r.face_tets.longest_edge,
            r.total_mass,
            r.facets_per_node.min,
            r.facets_per_node.max,
            r.facets_per_node.mean,
            r.facet_quality.min_length,
            r.facet_quality.min_area,
            r.facet_quality.inverted,
            r.facet_quality.negative_sub_volumes,
            r.facet_quality.repaired_tet_points,
            r.facet_quality.repaired_face_points,
            r.slivers,
            r.surface_slivers,
            r.min_tet_quality,
            r.timings.delaunay,
            r.timings.facets,
            r.timings.total,
        )
    }
}

/// Quality counters of the facets.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FacetQuality {
    /// Facets whose true normal makes an angle ≥ 90° with the edge (badly shaped).
    pub inverted: usize,
    /// Sub-tets with a negative volume.
    pub negative_sub_volumes: usize,
    /// Tets whose tet point was pulled inside ([`REPAIR_MARGIN`]).
    pub repaired_tet_points: usize,
    /// Face points pulled inside their face, counted once per tet that uses them.
    pub repaired_face_points: usize,
    /// Smallest projected area, mm².
    pub min_area: f64,
    /// Smallest true area, mm².
    pub min_true_area: f64,
    /// Shortest edge, mm.
    pub min_length: f64,
}

/// Counters of one construction.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DelaunayStats {
    /// Points inserted.
    pub points: usize,
    /// Finite tets in the result.
    pub tets: usize,
    /// Faces on the convex hull.
    pub hull_faces: usize,
    /// Tets visited by the point-location walks.
    pub walk_steps: u64,
    /// Tets destroyed by cavities (all insertions).
    pub conflict_tets: u64,
    /// In-sphere tests decided by the symbolic perturbation (exactly cospherical points).
    pub sos_decisions: u64,
}

/// What [`check`] found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CheckReport {
    /// Tets checked.
    pub tets: usize,
    /// Interior faces checked with the exact (perturbed) empty-sphere test.
    pub interior_faces: usize,
    /// Hull faces.
    pub hull_faces: usize,
    /// Edges.
    pub edges: usize,
    /// Vertices used by some tet.
    pub vertices: usize,
}

/// Statistics of the multipliers of one property (fixed-order sums).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MaterialStats {
    /// Mean multiplier.
    pub mean: f64,
    /// Coefficient of variation of the multipliers.
    pub cov: f64,
    /// Smallest multiplier.
    pub min: f64,
    /// Largest multiplier.
    pub max: f64,
    /// Factor applied to the deviations by `rescale` (1 when no shrinking was needed).
    pub shrink: f64,
}
