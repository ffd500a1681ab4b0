//! `tessellate`: robust 3D Delaunay tetrahedralization and the LDPM 12-facet tessellation.
pub mod delaunay;
pub mod predicates;
pub mod sort;
