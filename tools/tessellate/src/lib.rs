//! # tessellate: robust 3D Delaunay and the LDPM 12-facet tessellation
//!
//! The pipeline stage between `place` and `ldpm-run`: it reads a `*.particles` artifact
//! ([`Particles`]) and writes a `*.tess` artifact ([`Tessellation`]), optionally a VTK
//! UnstructuredGrid for ParaView and a quality report.
//!
//! * [`delaunay`]: a pure-Rust Bowyer–Watson tetrahedralization in BRIO/Hilbert order
//!   ([`sort`]) on exact predicates with symbolic perturbation ([`predicates`]): LDPM's
//!   coplanar and cocircular surface nodes give a valid triangulation, every tet strictly
//!   positively oriented, with a neighbour array.
//! * [`ldpm`]: edge, face and tet points, the 12 facets per tet in the reference's fixed
//!   order, per-facet geometry and per-cell volume, mass and inertia
//!   (`ldpm-reference.md` §5, §11).
//! * [`material`]: per-facet property multipliers from a `*.field`, with a transform that
//!   makes inadmissible (non-positive) values impossible.
//! * [`vtk`]: the `.vtu` of tets, facets and surface triangles.
//! * [`synthetic`]: seeded LDPM-like inputs for tests and benchmarks.
//! * [`stage`]: the stage shape: a [`stage::Config`] in, [`stage::run`], [`stage::write`].
//!
//! ```
//! use tessellate::{Params, tessellate, synthetic};
//! let p = synthetic::box_particles([40.0, 40.0, 40.0], &synthetic::SyntheticSpec::default());
//! let out = tessellate(&p, &Params::default(), &[]).unwrap();
//! assert_eq!(out.tess.facets.len(), 12 * out.tess.tets.len());
//! let v: f64 = out.tess.cells.volume.iter().sum();
//! assert!((v - 64_000.0).abs() < 1e-6);
//! ```

pub mod delaunay;
pub mod ldpm;
pub mod ldpm_pre;
pub mod material;
pub mod predicates;
pub mod sort;
pub mod stage;
pub mod synthetic;
pub mod vtk;

use std::time::Instant;

use ldpm_formats::field::Field;
use ldpm_formats::particles::{NodeKind, Particles, Specimen};
use ldpm_formats::tessellation::{BoundarySet, MaterialField, NO_NEIGHBOR, Nodes, Tessellation};

pub use delaunay::{CheckReport, DelaunayError, DelaunayStats};
pub use ldpm::FacetQuality;
pub use ldpm_formats::report::tess::{
    FaceTets, PerNode, TessReport as Report, TessReportFile, TessTimings as Timings,
};
pub use material::{MaterialSpec, MaterialStats, Transform};

/// Removes the tets whose four nodes all lie on one face of the specimen.
///
/// On a planar face four nodes are coplanar, so no such tet exists (the tets are strictly
/// positive). On a curved face (the cylinder mantle) the convex hull of the nodes bulges
/// past the face's own triangulation: the Delaunay tetrahedralization fills the lens
/// between them with thin tets of four mantle nodes, about h²/8R thick but up to the
/// specimen's height long (a sphere can graze the mantle along a generator). They are not
/// material: the reference generator (TetGen with the surface mesh preserved, §4) has no
/// volume outside the surface triangulation, and their facets would join surface nodes
/// 300 mm apart. Removing them leaves a closed mesh whose boundary triangles join surface
/// nodes of one face. The neighbour array is renumbered (removed neighbours become
/// [`NO_NEIGHBOR`]); the order of the kept tets is unchanged.
pub fn remove_face_tets(
    positions: &[[f64; 3]],
    faces: &[ldpm_formats::particles::SurfaceFace],
    dt: &mut delaunay::Delaunay,
) -> FaceTets {
    // face membership of every node, a bit per face (the faces beyond 64 are ignored: no
    // specimen has them)
    let mut member = vec![0u64; positions.len()];
    for (k, f) in faces.iter().enumerate().take(64) {
        for &i in &f.nodes {
            if let Some(m) = member.get_mut(i as usize) {
                *m |= 1 << k;
            }
        }
    }
    let on_one_face = |v: &[u32; 4]| v.iter().fold(u64::MAX, |a, &i| a & member[i as usize]) != 0;
    let mut out = FaceTets::default();
    let mut new_index = vec![NO_NEIGHBOR; dt.tets.len()];
    let mut kept = 0u32;
    for (t, v) in dt.tets.iter().enumerate() {
        if on_one_face(v) {
            let x = v.map(|i| positions[i as usize]);
            out.removed += 1;
            out.volume += predicates::det6(&x[0], &x[1], &x[2], &x[3]) / 6.0;
            for (a, b) in ldpm::EDGES {
                let l = (0..3)
                    .map(|k| (x[a][k] - x[b][k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                out.longest_edge = out.longest_edge.max(l);
            }
        } else {
            new_index[t] = kept;
            kept += 1;
        }
    }
    if out.removed == 0 {
        return out;
    }
    let mut tets = Vec::with_capacity(kept as usize);
    let mut neighbors = Vec::with_capacity(kept as usize);
    for (t, v) in dt.tets.iter().enumerate() {
        if new_index[t] != NO_NEIGHBOR {
            tets.push(*v);
            neighbors.push(dt.neighbors[t].map(|n| {
                if n == NO_NEIGHBOR {
                    NO_NEIGHBOR
                } else {
                    new_index[n as usize]
                }
            }));
        }
    }
    let hull_faces = neighbors
        .iter()
        .flatten()
        .filter(|&&n| n == NO_NEIGHBOR)
        .count();
    dt.tets = tets;
    dt.neighbors = neighbors;
    dt.stats.tets = dt.tets.len();
    dt.stats.hull_faces = hull_faces;
    out
}

/// Volume enclosed by the faces' triangles (counter-clockwise seen from outside), by the
/// divergence theorem; 0 when there are none.
pub fn surface_mesh_volume(
    positions: &[[f64; 3]],
    faces: &[ldpm_formats::particles::SurfaceFace],
) -> f64 {
    let origin = [0.0; 3];
    let mut v = 0.0;
    for f in faces {
        for t in &f.triangles {
            let [a, b, c] = t.map(|i| &positions[i as usize]);
            v += predicates::det6(&origin, a, b, c);
        }
    }
    v / 6.0
}

/// The first node no tet uses, if any.
pub(crate) fn unused_node(n: usize, tets: &[[u32; 4]]) -> Option<usize> {
    let mut used = vec![false; n];
    for v in tets {
        for &i in v {
            used[i as usize] = true;
        }
    }
    used.iter().position(|u| !u)
}

/// Parameters of a tessellation run.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    /// Density ρ, t/mm³. Default 2.4e-9 (2400 kg/m³).
    pub density: f64,
    /// d_0 for the fictitious surface diameter, mm. Default: the particles' grading d_0, or for a
    /// zoned set (`Particles::zoning`) the local d_0 at each surface node.
    pub d0: Option<f64>,
    /// Fictitious surface-node diameter as a multiple of d_0. Default 1.1 (§5.1).
    pub surface_factor: f64,
    /// Verify the Delaunay property on every interior face after construction. Default
    /// false.
    pub check: bool,
    /// Keep the tets whose four nodes all lie on one face of the specimen (only possible on
    /// a curved face: the cylinder mantle). Default false: they are removed
    /// ([`remove_face_tets`]).
    #[serde(default)]
    pub keep_face_tets: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 2.4e-9,
            d0: None,
            surface_factor: 1.1,
            check: false,
            keep_face_tets: false,
        }
    }
}

/// A material field to evaluate on the facets.
#[derive(Debug, Clone)]
pub struct MaterialInput {
    /// What to compute.
    pub spec: MaterialSpec,
    /// The field.
    pub field: Field,
    /// Payload checksum of the field file (recorded in the artifact).
    pub checksum: u64,
}

/// Why a tessellation could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TessellateError {
    /// A parameter of [`Params`] or a [`MaterialSpec`] is out of range.
    #[error(transparent)]
    Param(#[from] ldpm_formats::stage::ParamError),
    /// Neither the parameters nor the particles' grading give a positive d_0.
    #[error("d_0 = {0} mm is not positive; give d_0 or fix the particles' grading")]
    NoD0(f64),
    /// Removing the tets on one face left a node in no tet.
    #[error(
        "node {node} belongs to no tet after removing the {removed} tets on one face; the surface nodes are too sparse for the particles (regenerate with place, or keep the face tets)"
    )]
    Orphan {
        /// The node.
        node: usize,
        /// Tets removed.
        removed: usize,
    },
    /// The input is unusable (exit status 2).
    #[error("{0}")]
    Input(String),
    /// The construction failed (exit status 1; a bug).
    #[error("{0}")]
    Internal(String),
}

/// A finished tessellation.
#[derive(Debug, Clone)]
pub struct Output {
    /// The artifact.
    pub tess: Tessellation,
    /// The construction points of every tet (for VTK output).
    pub points: Vec<ldpm::TetPoints>,
    /// The quality report.
    pub report: Report,
}

/// Analytic volume of a specimen, mm³.
pub fn specimen_volume(s: &Specimen) -> f64 {
    match *s {
        Specimen::Cube { edge } => edge * edge * edge,
        Specimen::Prism { lx, ly, lz } => lx * ly * lz,
        Specimen::Cylinder { diameter, height } => {
            std::f64::consts::PI * 0.25 * diameter * diameter * height
        }
    }
}

fn secs(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

/// Tessellates a particle set.
///
/// # Errors
/// [`TessellateError::Input`] for invalid parameters or a point set without a
/// tetrahedralization (fewer than 4 nodes, duplicates, all coplanar);
/// [`TessellateError::Internal`] if a consistency check fails.
pub fn tessellate(
    particles: &Particles,
    params: &Params,
    materials: &[MaterialInput],
) -> Result<Output, TessellateError> {
    build(particles, None, params, materials)
}

/// Tessellates a particle set on a given tetrahedralization instead of its Delaunay one (a
/// mesh from another generator, [`ldpm_pre::given_tets`]): no tets are removed, and
/// [`Params::check`] (of the Delaunay property) is refused.
///
/// # Errors
/// As [`tessellate`].
pub fn tessellate_on(
    particles: &Particles,
    tets: delaunay::Delaunay,
    params: &Params,
    materials: &[MaterialInput],
) -> Result<Output, TessellateError> {
    if params.check {
        return Err(TessellateError::Input(
            "the Delaunay check applies to tessellate's own tetrahedralization, not to a given tet list; leave out the check".into(),
        ));
    }
    build(particles, Some(tets), params, materials)
}

fn build(
    particles: &Particles,
    given: Option<delaunay::Delaunay>,
    params: &Params,
    materials: &[MaterialInput],
) -> Result<Output, TessellateError> {
    let t_all = Instant::now();
    let input = |m: String| TessellateError::Input(m);
    let param = ldpm_formats::stage::ParamError::new;
    if !(params.density.is_finite() && params.density > 0.0) {
        let why = "must be a positive number (t/mm³, e.g. 2.4e-9)";
        return Err(param("density", params.density, why).into());
    }
    if !(params.surface_factor.is_finite() && params.surface_factor > 0.0) {
        return Err(param("surface_factor", params.surface_factor, "must be positive").into());
    }
    let d0 = params.d0.unwrap_or(particles.grading.d0);
    if !(d0.is_finite() && d0 > 0.0) {
        return Err(TessellateError::NoD0(d0));
    }
    for m in materials {
        material::check_spec(&m.spec)?;
    }
    // A zoned set (place `[[zone]]`): a surface node takes the fictitious diameter of its
    // local d0, unless --d0 fixes one for all.
    let zoning = particles.zoning.as_ref().filter(|_| params.d0.is_none());
    let surface_d = params.surface_factor * d0;
    let diameters: Vec<f64> = particles
        .diameters
        .iter()
        .zip(&particles.kinds)
        .zip(&particles.positions)
        .map(|((&d, k), &x)| {
            if *k == NodeKind::Interior {
                d
            } else if let Some(z) = zoning {
                params.surface_factor * z.d_min(x)
            } else {
                surface_d
            }
        })
        .collect();
    let radii: Vec<f64> = diameters.iter().map(|d| 0.5 * d).collect();
    let pos = &particles.positions;

    let t = Instant::now();
    let is_given = given.is_some();
    let mut dt = match given {
        Some(dt) => dt,
        None => delaunay::tetrahedralize(pos).map_err(|e| match e {
            DelaunayError::Internal(m) => TessellateError::Internal(m),
            e => input(format!(
                "the nodes have no tetrahedralization: {e}; regenerate the particles (place) so that the nodes span a volume without duplicates"
            )),
        })?,
    };
    let mut timings = Timings {
        delaunay: secs(t),
        ..Default::default()
    };
    let t = Instant::now();
    let check = if params.check {
        Some(delaunay::check(pos, &dt).map_err(TessellateError::Internal)?)
    } else {
        None
    };
    timings.check = secs(t);
    let face_tets = if params.keep_face_tets || is_given {
        FaceTets::default()
    } else {
        remove_face_tets(pos, &particles.faces, &mut dt)
    };
    // every node is a vertex of the Delaunay tetrahedralization; only a removal can orphan one
    if face_tets.removed > 0
        && let Some(i) = unused_node(pos.len(), &dt.tets)
    {
        return Err(TessellateError::Orphan {
            node: i,
            removed: face_tets.removed,
        });
    }

    let t = Instant::now();
    let built = ldpm::build(pos, &radii, &dt.tets, params.density);
    timings.facets = secs(t);

    let t = Instant::now();
    let d = particles.specimen.largest_dimension();
    let has_size = d.is_finite() && d > 0.0;
    if !materials.is_empty() && !has_size {
        return Err(input(format!(
            "the specimen's largest dimension is {d} mm; a material field needs a positive size"
        )));
    }
    let mut mats = Vec::new();
    let mut mat_stats = Vec::new();
    for m in materials {
        let (values, stats) = material::multipliers(&m.field, &built.facets.centroid, d, &m.spec)
            .map_err(|e| match e {
            material::MaterialError::Param(p) => TessellateError::Param(p),
            other => input(other.to_string()),
        })?;
        mat_stats.push((m.spec.property.clone(), stats));
        mats.push(MaterialField {
            property: m.spec.property.clone(),
            transform: m.spec.transform.name().into(),
            mean: m.spec.mean,
            cov: m.spec.cov,
            field_checksum: m.checksum,
            multipliers: values,
        });
    }
    timings.materials = secs(t);

    let boundary: Vec<BoundarySet> = particles
        .faces
        .iter()
        .map(|f| BoundarySet {
            label: f.label.clone(),
            nodes: f.nodes.clone(),
            triangles: f.triangles.clone(),
        })
        .collect();

    // Report.
    let n = pos.len();
    let nt = dt.tets.len();
    let cell_volume: f64 = built.cells.volume.iter().sum();
    let specimen_volume = specimen_volume(&particles.specimen);
    let mut per_node = vec![0usize; n];
    for ij in &built.facets.nodes {
        per_node[ij[0] as usize] += 1;
        per_node[ij[1] as usize] += 1;
    }
    let (mut min_q, mut slivers, mut surface_slivers) = (f64::INFINITY, 0, 0);
    let mut det_sum = 0.0;
    for v in &dt.tets {
        let x = v.map(|i| pos[i as usize]);
        let det = predicates::det6(&x[0], &x[1], &x[2], &x[3]);
        det_sum += det;
        let vol = det / 6.0;
        let mut l2 = 0.0;
        for (a, b) in ldpm::EDGES {
            l2 += (0..3).map(|k| (x[a][k] - x[b][k]).powi(2)).sum::<f64>();
        }
        let lrms = (l2 / 6.0).sqrt();
        let q = 6.0 * std::f64::consts::SQRT_2 * vol / (lrms * lrms * lrms);
        min_q = min_q.min(q);
        if q < 0.1 {
            slivers += 1;
            if v.iter()
                .all(|&i| particles.kinds[i as usize] != NodeKind::Interior)
            {
                surface_slivers += 1;
            }
        }
    }
    // the kept tets (summed as delaunay::total_volume does) and the hull they came from
    let mesh_volume = det_sum / 6.0;
    let hull_volume = mesh_volume + face_tets.volume;
    let faces = (4 * nt + dt.stats.hull_faces) / 2;
    let report = Report {
        nodes: n,
        surface_nodes: particles.surface_count(),
        tets: nt,
        facets: built.facets.len(),
        edges: (n + faces) - nt - 1,
        hull_faces: dt.stats.hull_faces,
        specimen_volume,
        hull_volume,
        cell_volume,
        cell_vs_specimen: (cell_volume - specimen_volume) / specimen_volume,
        cell_vs_hull: (cell_volume - hull_volume) / hull_volume,
        mesh_volume,
        cell_vs_mesh: (cell_volume - mesh_volume) / mesh_volume,
        face_tets,
        surface_mesh_volume: surface_mesh_volume(pos, &particles.faces),
        total_mass: built.cells.mass.iter().sum(),
        facets_per_node: PerNode {
            min: per_node.iter().copied().min().unwrap_or(0),
            mean: per_node.iter().sum::<usize>() as f64 / n.max(1) as f64,
            max: per_node.iter().copied().max().unwrap_or(0),
        },
        facet_quality: built.quality,
        min_tet_quality: min_q,
        slivers,
        surface_slivers,
        delaunay: dt.stats,
        check,
        materials: mat_stats,
        timings,
    };

    let tess = Tessellation {
        specimen: particles.specimen.clone(),
        d0,
        density: params.density,
        nodes: Nodes {
            positions: pos.clone(),
            diameters,
            kinds: particles.kinds.clone(),
        },
        tets: dt.tets,
        tet_neighbors: dt.neighbors,
        facets: built.facets,
        cells: built.cells,
        boundary,
        materials: mats,
        zoning: particles.zoning.clone(),
    };
    debug_assert!(
        tess.tet_neighbors
            .iter()
            .flatten()
            .all(|&t| t == NO_NEIGHBOR || (t as usize) < nt)
    );
    let mut out = Output {
        tess,
        points: built.points,
        report,
    };
    out.report.timings.total = secs(t_all);
    Ok(out)
}
