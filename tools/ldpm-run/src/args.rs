//! The command-line flags of `ldpm-run` (the translation into a job is in `cli`).

use std::path::PathBuf;

use clap::Parser;
use ldpm_formats::cli::{Shared, key_value};
use ldpm_run::solver::Kernel;

/// Explicit dynamic LDPM solver: runs a tessellation under a TOML run configuration and
/// writes a run directory (curve.csv, summary.json, VTK snapshots + run.pvd, checkpoints).
#[derive(Parser, Debug)]
#[command(name = "ldpm-run", version, about)]
pub struct Cli {
    /// The `.tess` to run (not needed with --restart).
    pub tess: Option<PathBuf>,
    /// Run configuration (TOML; see pipelines/configs/runs/ and docs/ldpm-run.md).
    #[arg(short, long)]
    pub config: Option<PathBuf>,
    /// Run directory (created; the outputs of an earlier run in it — curve, summary, VTK,
    /// checkpoint, recorded inputs — are removed first, other files are left alone).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Material preset (TOML with a [material] table, e.g. pipelines/configs/materials/seed.toml);
    /// keys of the config's own [material] table override it.
    #[arg(short, long)]
    pub material: Option<PathBuf>,
    /// Continue the run whose checkpoint is in DIR, under the config.toml, tessellation and
    /// tags it recorded; refused if config.toml was edited since (checksums in inputs.json).
    #[arg(long, value_name = "DIR")]
    pub restart: Option<PathBuf>,
    /// With --restart: continue under an edited config.toml anyway (recorded in inputs.json).
    #[arg(long, requires = "restart")]
    pub force_edited: bool,
    /// Checkpoint every N steps, or every N minutes (`10m`) or seconds (`30s`) of wall time
    /// (a restart keeps the cadence of the run it continues unless given this).
    #[arg(long, value_name = "N|Nm|Ns")]
    pub checkpoint_every: Option<String>,
    /// Run a fixed `time.dt` even above the stable estimate (the run then stops itself with
    /// exit status 1 when it goes unstable).
    #[arg(long)]
    pub force_dt: bool,
    /// Override a config value: KEY=VALUE with KEY a dotted path (time.safety=0.5,
    /// loading.rate_scale=4, plate.1.velocity=-16 for the second [[plate]]); repeatable,
    /// applied in order after --material; recorded in the run's config.toml.
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Override `time.t_end`, s.
    #[arg(long)]
    pub t_end: Option<f64>,
    /// The facet kernel: `vector` (the fastest measured: the full law on four facets at a
    /// time on AVX2 where the CPU has it; the scalar kernel on a CPU without, and for the
    /// elastic law, which has no lanes),
    /// `scalar` (one facet at a time), `avx2` (the same as `vector`) or `avx512` (eight
    /// facets at a time on AVX-512; the widest the CPU has where it lacks it). All give the
    /// same numbers bit for bit; summary.json records which ran (docs/ldpm-run.md "Kernels").
    #[arg(long, value_name = "KERNEL", default_value = "vector", value_parser = clap::builder::PossibleValuesParser::new(Kernel::ALL.map(Kernel::name)))]
    pub kernel: String,
    /// Testing aid: exit abruptly after this step, as if killed.
    #[arg(long, hide = true)]
    pub abort_after: Option<u64>,
    /// Pilot: instead of a run, an elastic pass of this (coarse) model to the expected peak
    /// load, then the fine zones the stress map asks for: `pilot.json` and `zones.toml` (a
    /// `place` config layer) in the run directory (docs/ldpm-run.md "Pilot"). The load in N
    /// (the loading body's reaction), or a finished run's directory whose peak it is (e.g.
    /// the coarse model's own run). Needs --pilot-d0 and the Cusatis law's parameters.
    #[arg(long, value_name = "LOAD_N|RUN_DIR", conflicts_with = "restart")]
    pub pilot: Option<String>,
    /// With --pilot: d0 of the proposed fine zones, mm (below the model's d0).
    #[arg(long, value_name = "MM", requires = "pilot")]
    pub pilot_d0: Option<f64>,
    /// With --pilot: facets at or above this stress-to-strength ratio at the expected peak
    /// mark the fine zone (default: zones.strength_error, 1: the facets that would stop a
    /// zoned run).
    #[arg(long, value_name = "RATIO", requires = "pilot")]
    pub pilot_threshold: Option<f64>,
    /// With --pilot: margin of fine particles around the marked facets, mm (default 0: place's
    /// transition band of 2 d_a, where the full law runs too, is the margin).
    #[arg(long, value_name = "MM", requires = "pilot")]
    pub pilot_pad: Option<f64>,
    /// Tag the run for `mcstats` grouping: KEY=VALUE, repeatable (e.g. --tag geometry=cube
    /// --tag scheme=pggf-r --tag a=3.0 --tag realization=7); recorded in summary.json.
    #[arg(long, value_name = "KEY=VALUE", value_parser = key_value)]
    pub tag: Vec<(String, String)>,
    #[command(flatten)]
    pub shared: Shared,
}
