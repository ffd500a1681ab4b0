//! UnstructuredGrid (`.vtu`) meshes and `.pvd` time-series collections (tessellations and
//! solver snapshots).
