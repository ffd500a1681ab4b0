//! `*.particles`: the meso-structure written by `place` and read by `tessellate`.
//!
//! # Semantics (what a reader may rely on)
//!
//! * **Frame and units.** Positions in mm in the specimen frame: the bounding box starts at
//!   the origin (a cylinder of diameter D is centred at `(D/2, D/2)`, axis z).
//! * **Node order.** Surface nodes first (vertices, then edges, then faces), then the
//!   interior particles from the largest to the smallest (placement order).
//!   [`Particles::surface_count`] gives the split.
//! * **Diameters.** Surface nodes have diameter 0 here; the tessellation gives them the
//!   fictitious diameter of the reference (1.1·d_0, `ldpm-reference.md` §5.1, with d_0 =
//!   [`Grading::d0`]). Particles have their aggregate diameter, in `[d_0, d_a]` for a
//!   generated set.
//! * **Kinds.** `Vertex`: a specimen corner (on 3 faces); `Edge`: on a box edge or a
//!   cylinder rim (on 2 faces); `Face`: inside one face; `Interior`: a particle.
//! * **Faces.** One [`SurfaceFace`] per label (`x-` … `z+` for boxes; `z-`, `z+`, `side`
//!   for cylinders). Its `nodes` are all surface nodes on that face, its boundary included,
//!   so edge and vertex nodes appear in two or three faces. Its `triangles` are a Delaunay
//!   triangulation of those nodes in the face's 2D coordinates (the cylinder mantle
//!   unrolled), **counter-clockwise seen from outside** (the right-hand normal points out of
//!   the specimen). The triangles of all faces close the surface: every triangle edge is
//!   shared by exactly two triangles with opposite orientation.
//! * **Cylinders.** Rim and mantle nodes lie exactly on the circle (to rounding), so the
//!   closed triangulated hull is a polygonal approximation of the cylinder, slightly inside
//!   it (the caps' triangles cover 0.99953 and the mantle's 0.99983 of the true areas for
//!   a spacing of 4 mm on a 150 mm diameter).
//! * **Gaps.** `place` keeps a clear gap of at least `gap_factor·(r_1 + r_2)` between any
//!   two particles, the same gap to every surface node counted with a radius of 0.55·d_0 by
//!   default (half the fictitious diameter, so no particle reaches into a surface node's
//!   tessellation sphere), and a clear gap of at least `gap_factor·r` to the surface.
//!   `place import` reports, but does not enforce, these rules.
//! * **Intensity.** The value of the field given to `place` (`--field`) at each node
//!   (surface nodes included), whether it governed the placement (`scheme = "pggf"`) or was
//!   only recorded; 0 everywhere when no field was given.
//! * **Volumes.** `target_volume` is the simulated aggregate volume V·v_a·(1 − (d_0/d_a)^n);
//!   `placed_volume` the sum of the particle volumes (at most one particle of d_a below the
//!   target for a complete generated placement).

use serde::{Deserialize, Serialize};

use crate::Provenance;
use crate::container::{Artifact, decode_payload};
pub use crate::zoning::Zoning;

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
    /// Zones of finer particles (multi-resolution placement), `None` for a specimen at one
    /// `d_0`: where a zone and its transition lower `d_min`, surface nodes take the
    /// fictitious diameter of the local `d_min` instead of `grading.d0`.
    pub zoning: Option<Zoning>,
}

/// Version 1 of the layout: [`Particles`] before zones (read, never written).
#[derive(Deserialize)]
struct ParticlesV1 {
    specimen: Specimen,
    grading: Grading,
    aggregate_fraction: f64,
    target_volume: f64,
    placed_volume: f64,
    scheme: String,
    gap_factor: f64,
    positions: Vec<[f64; 3]>,
    diameters: Vec<f64>,
    kinds: Vec<NodeKind>,
    intensity: Vec<f32>,
    faces: Vec<SurfaceFace>,
}

impl From<ParticlesV1> for Particles {
    fn from(v: ParticlesV1) -> Self {
        Particles {
            specimen: v.specimen,
            grading: v.grading,
            aggregate_fraction: v.aggregate_fraction,
            target_volume: v.target_volume,
            placed_volume: v.placed_volume,
            scheme: v.scheme,
            gap_factor: v.gap_factor,
            positions: v.positions,
            diameters: v.diameters,
            kinds: v.kinds,
            intensity: v.intensity,
            faces: v.faces,
            zoning: None,
        }
    }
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
    /// 2: [`Particles::zoning`] added; version 1 files are read as unzoned.
    const VERSION: u32 = 2;
    const OLDER: &'static [u32] = &[1];

    fn decode_older(version: u32, payload: &[u8]) -> Result<(Provenance, Self, usize), String> {
        debug_assert_eq!(version, 1);
        let (p, v, used) = decode_payload::<ParticlesV1>(payload)?;
        Ok((p, v.into(), used))
    }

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
        if let Some(z) = &self.zoning {
            z.validate()?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Provenance, load, save};

    fn sample() -> Particles {
        Particles {
            specimen: Specimen::Cylinder {
                diameter: 20.0,
                height: 30.0,
            },
            grading: Grading {
                fuller_n: 0.5,
                d0: 2.0,
                da: 6.0,
            },
            aggregate_fraction: 0.69,
            target_volume: 1000.0,
            placed_volume: 990.0,
            scheme: "irpp".into(),
            gap_factor: 0.1,
            positions: vec![
                [20.0, 10.0, 0.0],
                [10.0, 20.0, 0.0],
                [0.0, 10.0, 0.0],
                [10.0, 10.0, 15.0],
            ],
            diameters: vec![0.0, 0.0, 0.0, 5.0],
            kinds: vec![
                NodeKind::Edge,
                NodeKind::Edge,
                NodeKind::Edge,
                NodeKind::Interior,
            ],
            intensity: vec![0.0, 0.1, 0.2, 0.3],
            faces: vec![SurfaceFace {
                label: "z-".into(),
                nodes: vec![0, 1, 2],
                triangles: vec![[0, 2, 1]],
            }],
            zoning: None,
        }
    }

    /// A version-1 file (the layout before zones) reads as an unzoned set.
    #[test]
    fn version_1_files_read_as_unzoned() {
        use crate::container::{from_bytes, rewrap, to_bytes};
        let p = sample();
        let prov = Provenance::new("t", "0", "{}", Some(3));
        let v2 = to_bytes(&prov, &p).unwrap();
        // version 1 is version 2 without the trailing `Option` tag of `zoning` (None: one 0)
        assert_eq!(*v2.last().unwrap(), 0);
        let v1 = rewrap(&v2, 1, 1);
        let back = from_bytes::<Particles>(std::path::Path::new("v1.particles"), &v1).unwrap();
        assert_eq!(back.value, p);
        assert_eq!(back.provenance, prov);
        // a version this build does not know is still refused
        let v9 = rewrap(&v2, 9, 1);
        assert!(from_bytes::<Particles>(std::path::Path::new("v9.particles"), &v9).is_err());
    }

    #[test]
    fn zoned_sets_round_trip_and_bad_zonings_are_refused() {
        use crate::zoning::Zone;
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("z.particles");
        let mut p = sample();
        p.zoning = Some(Zoning {
            d0_elsewhere: 2.0,
            transition: 3.0,
            zones: vec![Zone {
                name: "fine".into(),
                d0: 1.0,
                ranges: [None, None, Some([10.0, 20.0])],
            }],
        });
        save(&path, &Provenance::new("t", "0", "{}", None), &p).unwrap();
        assert_eq!(load::<Particles>(&path).unwrap().value, p);
        p.zoning.as_mut().unwrap().zones[0].d0 = 5.0;
        save(&path, &Provenance::new("t", "0", "{}", None), &p).unwrap();
        let e = load::<Particles>(&path).unwrap_err().to_string();
        assert!(e.contains("zone[0] 'fine'"), "{e}");
    }

    #[test]
    fn round_trip_and_validation() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("p.particles");
        let p = sample();
        save(&path, &Provenance::new("t", "0", "{}", Some(3)), &p).unwrap();
        let back = load::<Particles>(&path).unwrap();
        assert_eq!(back.value, p);
        assert_eq!(back.value.surface_count(), 3);
        let mut bad = sample();
        bad.kinds.swap(0, 3);
        assert!(bad.validate().unwrap_err().contains("before"));
        let mut bad = sample();
        bad.faces[0].triangles[0][1] = 9;
        assert!(bad.validate().unwrap_err().contains("does not exist"));
        let mut bad = sample();
        bad.intensity.pop();
        assert!(bad.validate().is_err());
    }
}
