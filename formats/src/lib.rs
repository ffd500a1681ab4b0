//! # ldpm-formats: the artifacts ldpmkit's tools exchange
//!
//! Every stage of the pipeline (`rfgen` → `mmed`/`place` → `tessellate` → `ldpm-run` →
//! `mcstats`) reads and writes files defined here, so that each stage can be swapped,
//! inspected or reused alone.
//!
//! * [`container`]: the one binary container every artifact uses: a fixed 48-byte header
//!   (magic, kind, format version, payload length, payload checksum) followed by a bincode 2
//!   payload. [`save`] writes atomically; [`load`] checks all five header fields before it
//!   decodes and fails with a typed [`Error`].
//! * [`Provenance`]: producer, version, full parameters (JSON), seed and input checksums,
//!   carried by every artifact.
//! * One module per artifact type: [`field`] (`*.field`), [`particles`] (`*.particles`),
//!   [`tessellation`] (`*.tess`); [`zoning`] the zones of a multi-resolution specimen
//!   (written by `place` into `*.particles`, read by `tessellate`).
//! * [`chart`]: line / marker / bar charts with error bars as PNG and SVG (plotters with an
//!   embedded font, hermetic), and atomic PNG writers for raw images.
//! * [`vtk`]: VTK XML writers for ParaView (`.vti` now; PolyData, UnstructuredGrid and `.pvd`
//!   collections are added beside it by later stages).
//!
//! Data is stored as plain arrays (`[f64; 3]`, `Vec<f32>`), never as linear-algebra types, so
//! the wire format survives a change of numerics backend.
//!
//! ```
//! use ldpm_formats::{field::Field, Provenance, save, load};
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("g.field");
//! let f = Field::from_fn([4, 3, 1], |i, _j, _k| i as f32);
//! save(&path, &Provenance::new("doc", "0", "{}", None), &f).unwrap();
//! let back = load::<Field>(&path).unwrap();
//! assert_eq!(back.value, f);
//! ```

pub mod chart;
pub mod cli;
pub mod construction;
pub mod container;
pub mod field;
pub mod npz;
pub mod particles;
pub mod provenance;
pub mod report;
pub mod seed;
pub mod stage;
pub mod tessellation;
pub mod vec3;
pub mod vtk;
pub mod zoning;

pub use container::{Artifact, Error, ErrorKind, Loaded, checksum_file, load, peek_header, save};
pub use provenance::{InputRef, Provenance};
