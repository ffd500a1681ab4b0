//! `*.particles`: the meso-structure written by `place` and read by `tessellate`.
//!
//! Node order: surface nodes first (vertices, then edges, then faces), then the interior
//! particles from the largest to the smallest (placement order). Surface nodes have
//! diameter 0 here; the tessellation gives them the fictitious diameter of the reference
//! (1.1·d_0, `ldpm-reference.md` §5.1).

use serde::{Deserialize, Serialize};

use crate::container::Artifact;

/// Specimen geometry. The bounding box starts at the origin; compression specimens load
/// along z, beams have x as the long axis (see DESIGN.md "Units and axes"). Lengths in mm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Specimen {
    /// Cube `[0, edge]^3`.
    Cube {
        /// Edge length, mm.
        edge: f64,
    },
    /// Rectangular prism `[0, lx] × [0, ly] × [0, lz]` (beams: x long, z height).
    Prism {
        /// Length along x, mm.
        lx: f64,
        /// Length along y, mm.
        ly: f64,
        /// Length along z, mm.
        lz: f64,
    },
    /// Circular cylinder with axis z, centred at `(D/2, D/2)`, from `z = 0` to `z = height`.
    Cylinder {
        /// Diameter, mm.
        diameter: f64,
        /// Height, mm.
        height: f64,
    },
}

impl Specimen {
    /// Extents of the bounding box `[lx, ly, lz]`, mm.
    pub fn bbox(&self) -> [f64; 3] {
        match *self {
            Specimen::Cube { edge } => [edge; 3],
            Specimen::Prism { lx, ly, lz } => [lx, ly, lz],
            Specimen::Cylinder { diameter, height } => [diameter, diameter, height],
        }
    }

    /// The largest bounding-box dimension d (fields are mapped onto `[0, d]^3`).
    pub fn largest_dimension(&self) -> f64 {
        self.bbox().into_iter().fold(0.0, f64::max)
    }
}

/// Kind of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum NodeKind {
    /// Surface node on a specimen vertex (corner).
    Vertex = 0,
    /// Surface node on a specimen edge (cylinder: on a rim).
    Edge = 1,
    /// Surface node inside a specimen face (cylinder: mantle or cap).
    Face = 2,
    /// Aggregate particle.
    Interior = 3,
}

/// A labelled face of the specimen surface with its nodes and their 2D triangulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceFace {
    /// Face label: `x-`, `x+`, `y-`, `y+`, `z-`, `z+`, or `side` (cylinder mantle).
    pub label: String,
    /// Indices (into the node arrays) of the nodes on this face, its boundary included.
    pub nodes: Vec<u32>,
    /// Triangles (node indices, counter-clockwise seen from outside) covering the face.
    pub triangles: Vec<[u32; 3]>,
}

/// Grading parameters (Fuller curve), mm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grading {
    /// Fuller exponent n_F (0.5 classical).
    pub fuller_n: f64,
    /// Minimum simulated aggregate size d_0, mm.
    pub d0: f64,
    /// Maximum aggregate size d_a, mm.
    pub da: f64,
}

/// The meso-structure: nodes (surface nodes and particles) of one specimen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Specimen geometry.
    pub specimen: Specimen,
    /// Grading used.
    pub grading: Grading,
    /// Aggregate volume fraction v_a used (of the specimen volume, all sizes).
    pub aggregate_fraction: f64,
    /// Target simulated aggregate volume V_a0, mm³.
    pub target_volume: f64,
    /// Placed simulated aggregate volume, mm³.
    pub placed_volume: f64,
    /// Placement scheme (`irpp`, `pggf`, `import`).
    pub scheme: String,
    /// Minimum-gap factor δ_s: clear gap ≥ δ_s·(r_1 + r_2).
    pub gap_factor: f64,
    /// Node centres, mm.
    pub positions: Vec<[f64; 3]>,
    /// Node diameters, mm (0 for surface nodes).
    pub diameters: Vec<f64>,
    /// Node kinds.
    pub kinds: Vec<NodeKind>,
    /// Field intensity at each node (PGGF; 0 where no field governed placement).
    pub intensity: Vec<f32>,
    /// Surface faces with their triangulations.
    pub faces: Vec<SurfaceFace>,
}

impl Particles {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Number of surface nodes (they come first).
    pub fn surface_count(&self) -> usize {
        self.kinds
            .iter()
            .take_while(|k| **k != NodeKind::Interior)
            .count()
    }
}

impl Artifact for Particles {
    const KIND: &'static str = "particles";
    const VERSION: u32 = 1;

    fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if self.diameters.len() != n || self.kinds.len() != n || self.intensity.len() != n {
            return Err(format!(
                "array lengths differ: {} positions, {} diameters, {} kinds, {} intensities",
                n,
                self.diameters.len(),
                self.kinds.len(),
                self.intensity.len()
            ));
        }
        let s = self.surface_count();
        if self.kinds[s..].iter().any(|k| *k != NodeKind::Interior) {
            return Err("surface nodes must come before interior particles".into());
        }
        if self.positions.iter().flatten().any(|x| !x.is_finite())
            || self.diameters.iter().any(|d| !d.is_finite() || *d < 0.0)
        {
            return Err("non-finite position or negative diameter".into());
        }
        for f in &self.faces {
            if f.nodes
                .iter()
                .chain(f.triangles.iter().flatten())
                .any(|&i| i as usize >= n)
            {
                return Err(format!(
                    "face {} refers to a node that does not exist",
                    f.label
                ));
            }
        }
        Ok(())
    }
}
