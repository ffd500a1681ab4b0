//! # ldpm-run: the explicit dynamic LDPM solver
//!
//! Stage 5 of ldpmkit. It reads a `*.tess` ([`ldpm_formats::tessellation::Tessellation`])
//! and a TOML run configuration ([`config::RunConfig`]) and writes a run directory:
//! `curve.csv`, `summary.json`, VTK snapshots with a `run.pvd` collection, and checkpoints.
//!
//! * [`model`]: the static model (geometry, lumped masses, connectivity), laid out for speed;
//! * [`law`]: facet constitutive laws behind one trait ([`law::FacetLaw`]);
//! * [`solver`]: state ([`solver::State`]) apart from the machinery ([`solver::Solver`]):
//!   strains → stresses → forces → central-difference update; stable time step;
//! * [`bc`]: fixed and prescribed DOFs, rigid plates and rollers;
//! * [`gauges`]: lab measurements (net deflection, CMOD, extensometers) read every curve row;
//! * [`stage`]: the stage shape: a [`stage::Job`] in, [`stage::run`], an [`stage::Outcome`]
//!   out (composing the config, restarts, the law, the run directory's inputs);
//! * [`run`]: the driver (outputs, end criteria, checkpoint/restart, summary);
//! * [`output`]: `curve.csv`, VTK snapshots, `run.pvd`;
//! * [`rundir`]: the record of a run's inputs a restart checks, and the run's own files.
//!
//! Equations: `ldpm-reference.md` §6 (kinematics), §7 (forces, stiffness), §11 (mass),
//! §12 (integration, stable step, damping). Units mm, N, MPa, s, t.

pub mod analysis;
pub mod bc;
pub mod config;
pub mod gauges;
pub mod law;
pub mod model;
pub mod output;
pub mod pilot;
pub mod run;
pub mod rundir;
pub mod solver;
pub mod stage;
