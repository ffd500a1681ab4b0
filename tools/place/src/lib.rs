//! # place: the meso-structure of an LDPM specimen
//!
//! The second stage of ldpmkit (`rfgen` → **`place`** → `tessellate` → `ldpm-run` →
//! `mcstats`). From a mix design, a Fuller grading and a specimen geometry it draws the
//! aggregate sizes, puts nodes on the specimen surface and places the particles from the
//! largest to the smallest, either independently at random (IRPP) or governed by a field
//! (PGGF, the seed paper's §4.1). It writes a `*.particles` artifact
//! ([`ldpm_formats::particles::Particles`]) that `tessellate` reads, a `.vtp` point cloud, a
//! report and a sieve plot. `place import` builds the same artifact from another generator's
//! particle list.
//!
//! * [`mix`]: mix design → aggregate volume fraction, by the absolute-volume and the a/c
//!   routes (they disagree for the seed's mix; both are reported).
//! * [`grading`]: the Fuller curve, inverse-CDF size sampling, KS statistic, sieve curves.
//! * [`geometry`]: the [`geometry::Geometry`] trait and the cube/prism and cylinder shapes.
//! * [`surface`]: surface nodes on vertices, edges and faces; per-face triangulation (spade).
//! * [`placement`]: IRPP and PGGF on a uniform grid ([`grid`]) with an exact dead-voxel
//!   shortcut ([`deadmap`]); [`verify`] checks any set against the rules.
//! * [`config`]: TOML layers and overrides → [`config::Resolved`].
//! * [`run`]: [`run::generate`] and [`run::import_particles`] → [`run::Outcome`].
//! * [`report`], [`output`]: the report and the files.
//!
//! ## Example
//!
//! ```
//! use place::config::{parse_layer, resolve_layers};
//! let layer = parse_layer(
//!     "[specimen]\nshape = \"cube\"\nedge = 40.0\n[grading]\nd0 = 6.0\nda = 12.0\n",
//!     "example.toml",
//! ).unwrap();
//! let cfg = resolve_layers(&[layer]).unwrap();
//! let out = place::run::generate(&cfg, None, false, &mut |_, _| {}).unwrap();
//! let p = &out.particles;
//! assert_eq!(p.surface_count(), out.report.counts.surface);
//! assert_eq!(out.report.gaps.pair_violations, 0);
//! // the placed volume is within one largest particle of the target
//! assert!(out.report.volume.shortfall_in_largest_particles < 1.0);
//! ```
//!
//! ## Determinism
//!
//! Sizes, surface nodes (one stream per face) and positions come from `Pcg64Mcg` streams
//! derived from the run seed ([`ldpm_formats::seed::derive`]); parallel parts (face filling,
//! gap verification) reduce in a fixed order, so the artifact is byte-identical for any
//! thread count. The placement itself is sequential.

pub mod config;
pub mod deadmap;
pub mod error;
pub mod geometry;
pub mod grading;
pub mod grid;
pub mod import;
pub mod mix;
pub mod output;
pub mod placement;
pub mod report;
pub mod run;
pub mod stage;
pub mod surface;
pub mod verify;
pub mod zones;

pub use error::{JamInfo, PlaceError};
