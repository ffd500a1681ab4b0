//! `*.tess`: the LDPM tessellation written by `tessellate` and read by `ldpm-run`.
//!
//! # Content
//!
//! * [`Nodes`]: the tet vertices = the nodes of the `.particles` file, in the same order
//!   (surface nodes first), with the diameters *used* by the tessellation (surface nodes
//!   carry the fictitious diameter 1.1·d_0, `ldpm-reference.md` §5.1).
//! * `tets`: the Delaunay tetrahedralization, every tet positively oriented
//!   (`det[x1 − x0, x2 − x0, x3 − x0] > 0`); `tet_neighbors[t][i]` is the tet across the
//!   face opposite vertex `i`, [`NO_NEIGHBOR`] on the specimen surface.
//! * [`Facets`] (struct of arrays): exactly 12 facets per tet, facet `f` belongs to tet
//!   `f / 12` and is facet `f % 12` of the fixed order of the reference (§5.3: facets 0,1 on
//!   local edge (0,1), 2,3 on (0,2), 4,5 on (0,3), 6,7 on (1,2), 8,9 on (1,3), 10,11 on
//!   (2,3), the first of each pair through the face opposite the lower remaining vertex).
//! * [`Cells`]: per node, the volume, mass, centroid offset and inertia of its polyhedral
//!   cell, assembled from the sub-tetrahedra (§11).
//! * [`BoundarySet`]s: surface nodes and surface triangles per face label, from `place`.
//! * [`MaterialField`]s: optional per-facet multipliers of material properties.
//!
//! Units: mm, mm², mm³, tonne (mass), t·mm² (inertia), t/mm³ (density).

use serde::{Deserialize, Serialize};

use crate::Provenance;
use crate::container::{Artifact, decode_payload};
use crate::particles::{NodeKind, Specimen};
use crate::zoning::{Region, Zoning};

/// Marks a tet face on the specimen surface in [`Tessellation::tet_neighbors`].
pub const NO_NEIGHBOR: u32 = u32::MAX;

/// Facets per tetrahedron.
pub const FACETS_PER_TET: usize = 12;

/// The tet vertices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nodes {
    /// Centres, mm.
    pub positions: Vec<[f64; 3]>,
    /// Diameters used by the tessellation, mm (surface nodes: the fictitious 1.1·d_0).
    pub diameters: Vec<f64>,
    /// Kinds (vertex / edge / face surface nodes, interior particles).
    pub kinds: Vec<NodeKind>,
}

/// The facets, struct of arrays, 12 per tet in tet order.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Facets {
    /// The two nodes `[I, J]` joined by the facet's edge, `I < J`.
    pub nodes: Vec<[u32; 2]>,
    /// The tet the facet belongs to.
    pub tet: Vec<u32>,
    /// Projected area A = |n_f · n| A_f onto the plane normal to the edge, mm².
    pub area: Vec<f64>,
    /// Centroid of the facet triangle, mm.
    pub centroid: Vec<[f64; 3]>,
    /// Unit edge direction n = (x_J − x_I) / ℓ.
    pub normal: Vec<[f64; 3]>,
    /// First unit tangent m ⟂ n (m = the coordinate axis least aligned with n, projected
    /// onto the plane ⟂ n and normalised; deterministic).
    pub tangent_m: Vec<[f64; 3]>,
    /// Second unit tangent l = n × m.
    pub tangent_l: Vec<[f64; 3]>,
    /// Edge length ℓ = |x_J − x_I|, mm.
    pub length: Vec<f64>,
    /// Volumes of the two sub-tetrahedra (x_I, facet) and (x_J, facet), mm³ (signed by the
    /// tet's orientation; negative only for an inverted, badly shaped facet).
    pub sub_volumes: Vec<[f64; 2]>,
}

impl Facets {
    /// Number of facets.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when there are no facets.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// The polyhedral cells (one per node), struct of arrays.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Cells {
    /// Cell volume, mm³.
    pub volume: Vec<f64>,
    /// Cell mass ρV, t.
    pub mass: Vec<f64>,
    /// Centroid of the cell minus the node position, mm (S / m, S the first moment).
    pub centroid_offset: Vec<[f64; 3]>,
    /// Inertia tensor of the cell about the node, t·mm²: `[Ixx, Iyy, Izz, Ixy, Iyz, Izx]`
    /// with `I = tr(Q)𝟙 − Q`, Q the second moment ∫ρ r rᵀ dV about the node (§11).
    pub inertia: Vec<[f64; 6]>,
}

impl Cells {
    /// The lumped (diagonal) 6-DOF mass of node `i`: `[m, m, m, Ixx, Iyy, Izz]` (§11).
    pub fn lumped_mass(&self, i: usize) -> [f64; 6] {
        let m = self.mass[i];
        let j = self.inertia[i];
        [m, m, m, j[0], j[1], j[2]]
    }

    /// The consistent rigid-body 6×6 mass of node `i` about the node, DOFs (u, θ):
    /// `[[m𝟙, −[S]×], [[S]×, I]]` with `S = m · centroid_offset` (§11).
    pub fn mass_matrix(&self, i: usize) -> [[f64; 6]; 6] {
        let m = self.mass[i];
        let c = self.centroid_offset[i];
        let s = [m * c[0], m * c[1], m * c[2]];
        let sx = [[0.0, -s[2], s[1]], [s[2], 0.0, -s[0]], [-s[1], s[0], 0.0]];
        let j = self.inertia[i];
        let inertia = [[j[0], j[3], j[5]], [j[3], j[1], j[4]], [j[5], j[4], j[2]]];
        let mut out = [[0.0; 6]; 6];
        for a in 0..3 {
            out[a][a] = m;
            for b in 0..3 {
                out[a][3 + b] = -sx[a][b];
                out[3 + a][b] = sx[a][b];
                out[3 + a][3 + b] = inertia[a][b];
            }
        }
        out
    }
}

/// Surface nodes and triangles of one labelled specimen face.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundarySet {
    /// `x-`, `x+`, `y-`, `y+`, `z-`, `z+` or `side`.
    pub label: String,
    /// Node indices on the face (its rim included).
    pub nodes: Vec<u32>,
    /// Surface triangles (node indices, counter-clockwise seen from outside).
    pub triangles: Vec<[u32; 3]>,
}

/// Per-facet multipliers of one material property, derived from a field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaterialField {
    /// Property name as given to `--property` (e.g. `tensile_strength`).
    pub property: String,
    /// The transform that made the values admissible: `lognormal`, `truncated`, `rescale`.
    pub transform: String,
    /// Target mean M of the property (its unit is the property's).
    pub mean: f64,
    /// Target coefficient of variation C.
    pub cov: f64,
    /// Payload checksum of the `.field` the values were sampled from.
    pub field_checksum: u64,
    /// Multiplier per facet (value = mean × multiplier); always finite and > 0.
    pub multipliers: Vec<f64>,
}

/// The LDPM tessellation of one specimen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tessellation {
    /// Specimen geometry (from the particles file).
    pub specimen: Specimen,
    /// Minimum aggregate size d_0 used for the fictitious surface diameter, mm.
    pub d0: f64,
    /// Density ρ used for the masses, t/mm³.
    pub density: f64,
    /// The nodes.
    pub nodes: Nodes,
    /// Tets (node indices), positively oriented.
    pub tets: Vec<[u32; 4]>,
    /// Tet neighbours opposite each vertex, [`NO_NEIGHBOR`] on the surface.
    pub tet_neighbors: Vec<[u32; 4]>,
    /// The 12 facets of every tet.
    pub facets: Facets,
    /// One cell per node.
    pub cells: Cells,
    /// Boundary sets by face label.
    pub boundary: Vec<BoundarySet>,
    /// Optional material property fields on the facets.
    pub materials: Vec<MaterialField>,
    /// The zones of a multi-resolution specimen (from the particles file), `None` otherwise:
    /// [`Tessellation::facet_regions`] places each facet in a zone, the transition or the rest.
    pub zoning: Option<Zoning>,
}

/// Version 1 of the layout: [`Tessellation`] before zones (read, never written).
#[derive(Deserialize)]
struct TessellationV1 {
    specimen: Specimen,
    d0: f64,
    density: f64,
    nodes: Nodes,
    tets: Vec<[u32; 4]>,
    tet_neighbors: Vec<[u32; 4]>,
    facets: Facets,
    cells: Cells,
    boundary: Vec<BoundarySet>,
    materials: Vec<MaterialField>,
}

impl Tessellation {
    /// The region of every facet's centroid (`None` for an unzoned tessellation).
    pub fn facet_regions(&self) -> Option<Vec<Region>> {
        let z = self.zoning.as_ref()?;
        Some(self.facets.centroid.iter().map(|&c| z.region(c)).collect())
    }

    /// The multipliers of `property`, if present.
    pub fn material(&self, property: &str) -> Option<&MaterialField> {
        self.materials.iter().find(|m| m.property == property)
    }

    /// The boundary set of face `label`, if present.
    pub fn boundary_set(&self, label: &str) -> Option<&BoundarySet> {
        self.boundary.iter().find(|b| b.label == label)
    }
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl Artifact for Tessellation {
    const KIND: &'static str = "tessellation";
    /// 2: [`Tessellation::zoning`] added; version 1 files are read as unzoned.
    const VERSION: u32 = 2;
    const OLDER: &'static [u32] = &[1];

    fn decode_older(_version: u32, payload: &[u8]) -> Result<(Provenance, Self, usize), String> {
        let (p, v, used) = decode_payload::<TessellationV1>(payload)?;
        let t = Tessellation {
            specimen: v.specimen,
            d0: v.d0,
            density: v.density,
            nodes: v.nodes,
            tets: v.tets,
            tet_neighbors: v.tet_neighbors,
            facets: v.facets,
            cells: v.cells,
            boundary: v.boundary,
            materials: v.materials,
            zoning: None,
        };
        Ok((p, t, used))
    }

    fn validate(&self) -> Result<(), String> {
        let n = self.nodes.positions.len();
        if self.nodes.diameters.len() != n || self.nodes.kinds.len() != n {
            return Err(format!(
                "node arrays differ: {n} positions, {} diameters, {} kinds",
                self.nodes.diameters.len(),
                self.nodes.kinds.len()
            ));
        }
        if !(self.density.is_finite() && self.density > 0.0 && self.d0.is_finite()) {
            return Err("density or d0 is not a positive number".into());
        }
        let nt = self.tets.len();
        if self.tet_neighbors.len() != nt {
            return Err(format!(
                "{nt} tets but {} neighbour rows",
                self.tet_neighbors.len()
            ));
        }
        if self.tets.iter().flatten().any(|&v| v as usize >= n) {
            return Err("a tet refers to a node that does not exist".into());
        }
        if self
            .tet_neighbors
            .iter()
            .flatten()
            .any(|&t| t != NO_NEIGHBOR && t as usize >= nt)
        {
            return Err("a tet neighbour does not exist".into());
        }
        let f = &self.facets;
        let nf = nt * FACETS_PER_TET;
        let lens = [
            f.nodes.len(),
            f.tet.len(),
            f.area.len(),
            f.centroid.len(),
            f.normal.len(),
            f.tangent_m.len(),
            f.tangent_l.len(),
            f.length.len(),
            f.sub_volumes.len(),
        ];
        if lens.iter().any(|&l| l != nf) {
            return Err(format!(
                "facet arrays have lengths {lens:?}, expected 12 × {nt} tets = {nf}"
            ));
        }
        for (k, (ij, &t)) in f.nodes.iter().zip(&f.tet).enumerate() {
            if ij[0] >= ij[1] || ij[1] as usize >= n {
                return Err(format!("facet {k} has nodes {ij:?} (need I < J < {n})"));
            }
            if t as usize != k / FACETS_PER_TET {
                return Err(format!("facet {k} claims tet {t}, expected {}", k / 12));
            }
            let q = &self.tets[t as usize];
            if !(q.contains(&ij[0]) && q.contains(&ij[1])) {
                return Err(format!(
                    "facet {k} has nodes {ij:?}, which are not both vertices of its tet {t} {q:?}"
                ));
            }
        }
        if f.area.iter().chain(&f.length).any(|x| !x.is_finite())
            || !f.centroid.iter().chain(&f.normal).all(finite3)
            || !f.tangent_m.iter().chain(&f.tangent_l).all(finite3)
            || f.sub_volumes.iter().flatten().any(|x| !x.is_finite())
        {
            return Err("a facet quantity is not finite".into());
        }
        let c = &self.cells;
        if c.volume.len() != n
            || c.mass.len() != n
            || c.centroid_offset.len() != n
            || c.inertia.len() != n
        {
            return Err(format!("cell arrays do not have one entry per node ({n})"));
        }
        for b in &self.boundary {
            if b.nodes
                .iter()
                .chain(b.triangles.iter().flatten())
                .any(|&i| i as usize >= n)
            {
                return Err(format!("boundary set {} refers to a missing node", b.label));
            }
        }
        for m in &self.materials {
            if m.multipliers.len() != nf {
                return Err(format!(
                    "material '{}' has {} multipliers for {nf} facets",
                    m.property,
                    m.multipliers.len()
                ));
            }
            if m.multipliers.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(format!(
                    "material '{}' has a non-positive or non-finite multiplier",
                    m.property
                ));
            }
        }
        if let Some(z) = &self.zoning {
            z.validate()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Provenance, load, save};

    fn one_tet() -> Tessellation {
        let nf = FACETS_PER_TET;
        let facets = Facets {
            nodes: vec![[0, 1]; nf],
            tet: vec![0; nf],
            area: vec![0.5; nf],
            centroid: vec![[0.1, 0.2, 0.3]; nf],
            normal: vec![[1.0, 0.0, 0.0]; nf],
            tangent_m: vec![[0.0, 1.0, 0.0]; nf],
            tangent_l: vec![[0.0, 0.0, 1.0]; nf],
            length: vec![1.0; nf],
            sub_volumes: vec![[0.01, 0.02]; nf],
        };
        Tessellation {
            specimen: Specimen::Cube { edge: 1.0 },
            d0: 0.2,
            density: 2.4e-9,
            nodes: Nodes {
                positions: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                diameters: vec![0.22; 4],
                kinds: vec![NodeKind::Vertex; 4],
            },
            tets: vec![[0, 1, 2, 3]],
            tet_neighbors: vec![[NO_NEIGHBOR; 4]],
            facets,
            cells: Cells {
                volume: vec![1.0 / 24.0; 4],
                mass: vec![1e-10; 4],
                centroid_offset: vec![[0.01, 0.02, 0.03]; 4],
                inertia: vec![[1.0, 2.0, 3.0, 0.1, 0.2, 0.3]; 4],
            },
            boundary: vec![BoundarySet {
                label: "z-".into(),
                nodes: vec![0, 1, 2],
                triangles: vec![[0, 2, 1]],
            }],
            materials: vec![MaterialField {
                property: "tensile_strength".into(),
                transform: "lognormal".into(),
                mean: 2.54,
                cov: 0.2,
                field_checksum: 7,
                multipliers: vec![1.1; nf],
            }],
            zoning: None,
        }
    }

    /// A version-1 file (the layout before zones) reads as an unzoned tessellation.
    #[test]
    fn version_1_files_read_as_unzoned() {
        use crate::container::{from_bytes, rewrap, to_bytes};
        let t = one_tet();
        let prov = crate::Provenance::new("t", "0", "{}", None);
        let v2 = to_bytes(&prov, &t).unwrap();
        assert_eq!(*v2.last().unwrap(), 0, "zoning None is one trailing 0");
        let v1 = rewrap(&v2, 1, 1);
        let back = from_bytes::<Tessellation>(std::path::Path::new("v1.tess"), &v1).unwrap();
        assert_eq!(back.value, t);
        assert_eq!(back.value.facet_regions(), None);
    }

    #[test]
    fn round_trip() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("t.tess");
        let t = one_tet();
        t.validate().unwrap();
        save(&p, &Provenance::new("test", "0", "{}", None), &t).unwrap();
        let back = load::<Tessellation>(&p).unwrap().value;
        assert_eq!(back, t);
        assert_eq!(back.material("tensile_strength").unwrap().mean, 2.54);
        assert_eq!(back.boundary_set("z-").unwrap().triangles, vec![[0, 2, 1]]);
    }

    #[test]
    fn validation_catches_inconsistencies() {
        let mut t = one_tet();
        t.facets.area.pop();
        assert!(t.validate().unwrap_err().contains("facet arrays"));
        let mut t = one_tet();
        t.facets.nodes[3] = [2, 1];
        assert!(t.validate().unwrap_err().contains("I < J"));
        let mut t = one_tet();
        t.materials[0].multipliers[5] = -0.1;
        assert!(t.validate().unwrap_err().contains("non-positive"));
        let mut t = one_tet();
        t.tets[0][2] = 9;
        assert!(t.validate().is_err());
        let mut t = one_tet();
        t.cells.mass.push(1.0);
        assert!(t.validate().is_err());
    }

    #[test]
    fn mass_matrices() {
        let t = one_tet();
        assert_eq!(t.cells.lumped_mass(0), [1e-10, 1e-10, 1e-10, 1.0, 2.0, 3.0]);
        let m = t.cells.mass_matrix(0);
        // symmetric, with the coupling block −[S]× in the upper right
        for a in 0..6 {
            for b in 0..6 {
                assert_eq!(m[a][b], m[b][a], "{a} {b}");
            }
        }
        // S = m c = [1e-12, 2e-12, 3e-12]; M[0][4] = −[S]×[0][1] = S_z
        assert!((m[0][4] - 3e-12).abs() < 1e-26);
        assert!((m[1][3] + 3e-12).abs() < 1e-26);
        assert_eq!(m[3][4], 0.1);
        assert_eq!(m[5][5], 3.0);
    }
}
