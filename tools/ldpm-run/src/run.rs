//! The run driver: set up → (start | restart) → step loop with outputs, end criteria and
//! checkpoints → summary. Reads as the named stages of a run.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ldpm_formats::container::Artifact;
use ldpm_formats::particles::Specimen;
use ldpm_formats::report::{
    Analysis, Energy, GaugeInfo, KineticCheck, Knobs, Linearity, MeasureLinearity, ModelSize,
    Nominal, PrepeakDissipation, RollerInfo, RunPeak, RunSummary, StrengthCheck, TessRef, TimeStep,
    Timings,
};
use ldpm_formats::stage::{Event, Observer};
use ldpm_formats::tessellation::Tessellation;
use ldpm_formats::{Provenance, load, save};
use serde::{Deserialize, Serialize};

use crate::bc::Constraints;
use crate::config::{Dt, RunConfig};
use crate::gauges::GaugeDef;
use crate::law::FacetLaw;
use crate::model::Model;
use crate::output::{CurveRow, CurveWriter, ExtraFacetArrays, Snapshots, curve_header};
use crate::solver::{Kernel, Solver, StableStep, State, StepError};

/// Errors of a run: bad input (exit 2) or a run that could not complete (exit 1).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad input: config, tessellation, node sets, restart directory.
    #[error("{0}")]
    Input(String),
    /// The run failed (unstable step, I/O).
    #[error("{0}")]
    Failed(String),
    /// The run stopped where `RunOptions::abort_after` asked, leaving its directory as a
    /// killed process would (checkpoint and partial curve, no summary).
    #[error("stopped at step {0} as RunOptions::abort_after asked")]
    Aborted(u64),
    /// A fixed `time.dt` above the stable estimate, without `RunOptions::force_dt`.
    #[error(
        "time.dt = {dt:.4e} s is above the stable estimate {stable:.4e} s; use dt = \"auto\" or a smaller dt"
    )]
    DtAboveStable {
        /// The configured step, s.
        dt: f64,
        /// The stable estimate, s.
        stable: f64,
    },
    /// The step went unstable.
    #[error(transparent)]
    Unstable(#[from] StepError),
}

impl From<ldpm_formats::Error> for RunError {
    fn from(e: ldpm_formats::Error) -> Self {
        RunError::Failed(e.to_string())
    }
}

fn io_fail(what: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |e| RunError::Failed(format!("{}: {e}", what.display()))
}

/// Options of a run that are not part of the physics configuration.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Accept a fixed `dt` above the stable estimate.
    pub force_dt: bool,
    /// Checkpoint every this many steps.
    pub checkpoint_steps: Option<u64>,
    /// Checkpoint every this much wall time.
    pub checkpoint_wall: Option<Duration>,
    /// Testing aid: exit the process abruptly right after this step (simulates a kill).
    pub abort_after: Option<u64>,
    /// How the facet pass is evaluated (the same numbers either way).
    pub kernel: Kernel,
}

/// Everything fixed for the whole run.
#[derive(Debug)]
pub struct Setup {
    /// The model.
    pub model: Model,
    /// Resolved constraints.
    pub constraints: Constraints,
    /// The configuration.
    pub config: RunConfig,
    /// Stable-step estimates.
    pub stable: StableStep,
    /// Time step used, s.
    pub dt: f64,
    /// Loading plate index.
    pub loading: Option<usize>,
    /// Nominal area normal to the loading axis, mm².
    pub area: f64,
    /// Specimen length along the loading axis, mm.
    pub height: f64,
    /// The specimen.
    pub specimen: Specimen,
    /// Mass added by mass scaling, as a fraction of the physical mass.
    pub added_mass: f64,
    /// The gauges, resolved.
    pub gauges: Vec<GaugeDef>,
    /// Diameter of the largest particle, mm (d_a: the default contact zone is 2 d_a).
    pub largest_particle: f64,
}

/// Fewest steps a run may take to its nearest end (`time.t_end`, or `end.max_displacement` at
/// the fastest prescribed motion). Below this the run cannot resolve its own loading (one
/// step of 0.9 s went 72 mm past a 3 mm limit to "a peak" of 1.9e6 MPa), and no criterion
/// that reads the response (peak, kinetic energy) means anything.
pub const MIN_STEPS: f64 = 100.0;

/// Refuses a time step that leaves fewer than [`MIN_STEPS`] steps to the run's end (not
/// checked when the step is forced: `RunOptions::force_dt`).
fn check_resolution(
    config: &RunConfig,
    constraints: &Constraints,
    dt: f64,
) -> Result<(), RunError> {
    let t = &config.time;
    let cause = if t.target_dt > 0.0 {
        format!("time.target_dt = {:e} s", t.target_dt)
    } else if t.mass_scaling > 1.0 {
        format!("time.mass_scaling = {}", t.mass_scaling)
    } else {
        "time.safety (or a fixed time.dt)".into()
    };
    let ends = Ends::of(config, constraints, dt);
    if ends.by_time < MIN_STEPS {
        return Err(RunError::Input(format!(
            "dt = {dt:.4e} s leaves {:.1} steps to time.t_end = {:e} s (at least {MIN_STEPS} are needed to resolve the loading); lower {cause} or raise time.t_end",
            ends.by_time, t.t_end
        )));
    }
    if let Some(by_disp) = ends.by_displacement
        && by_disp < MIN_STEPS
    {
        return Err(RunError::Input(format!(
            "dt = {dt:.4e} s at {:e} mm/s leaves {by_disp:.1} steps to end.max_displacement = {} mm (at least {MIN_STEPS} are needed to resolve the loading); lower {cause} or the loading rate",
            ends.speed, config.end.max_displacement
        )));
    }
    Ok(())
}

/// The steps to the ends a run knows before it starts.
struct Ends {
    /// To `time.t_end`.
    by_time: f64,
    /// To `end.max_displacement` at the fastest prescribed motion (if both are set).
    by_displacement: Option<f64>,
    /// The fastest prescribed motion, mm/s (already scaled by `loading.rate_scale`).
    speed: f64,
}

impl Ends {
    fn of(config: &RunConfig, constraints: &Constraints, dt: f64) -> Self {
        let speed = constraints
            .plates
            .iter()
            .map(|p| p.motion.top_speed())
            .chain(constraints.dofs.iter().map(|d| d.motion.top_speed()))
            .fold(0.0, f64::max);
        let max_disp = config.end.max_displacement;
        Self {
            by_time: config.time.t_end / dt,
            by_displacement: (max_disp > 0.0 && speed > 0.0).then(|| max_disp / (speed * dt)),
            speed,
        }
    }
}

impl Setup {
    /// The steps to the nearest end known before the run (`time.t_end`,
    /// `end.max_displacement` at the fastest motion, `time.max_steps`) and its name; the
    /// post-peak criterion may end the run sooner.
    pub fn expected_steps(&self) -> (f64, &'static str) {
        let c = &self.config;
        let ends = Ends::of(c, &self.constraints, self.dt);
        let mut best = (ends.by_time, "time.t_end");
        if let Some(n) = ends.by_displacement
            && n < best.0
        {
            best = (n, "end.max_displacement");
        }
        if c.time.max_steps > 0 && (c.time.max_steps as f64) < best.0 {
            best = (c.time.max_steps as f64, "time.max_steps");
        }
        best
    }

    /// How the time step was chosen, for the start-up line.
    pub fn dt_origin(&self) -> String {
        let t = &self.config.time;
        let mut s = match t.dt {
            Dt::Fixed(_) => "fixed time.dt".to_string(),
            Dt::Auto(_) => {
                let (name, v) = match t.estimate {
                    crate::config::Estimate::Gershgorin => ("Gershgorin", self.stable.gershgorin),
                    crate::config::Estimate::Power => {
                        ("power-iteration", self.stable.power_iteration)
                    }
                };
                format!("safety {} × the {name} estimate {v:.3e} s", t.safety)
            }
        };
        if t.mass_scaling > 1.0 {
            s.push_str(&format!(", mass ×{}", t.mass_scaling));
        }
        if t.target_dt > 0.0 {
            s.push_str(&format!(
                ", selective mass scaling to {:.3e} s (+{:.2} % mass)",
                t.target_dt,
                100.0 * self.added_mass
            ));
        }
        s
    }
}

/// How far a run under `c` is toward its nearest end, 0 … 1: the largest of the fractions of
/// `time.t_end`, `end.max_displacement`, `end.max_load` and `time.max_steps` reached, and,
/// past the peak, of the drop to `end.post_peak_fraction` of it.
pub fn progress_of(
    c: &RunConfig,
    t: f64,
    step: u64,
    displacement: f64,
    load: f64,
    peak: f64,
) -> f64 {
    let mut f = t / c.time.t_end;
    if c.end.max_displacement > 0.0 {
        f = f.max(displacement / c.end.max_displacement);
    }
    if c.end.max_load > 0.0 {
        f = f.max(load / c.end.max_load);
    }
    if c.time.max_steps > 0 {
        f = f.max(step as f64 / c.time.max_steps as f64);
    }
    let pf = c.end.post_peak_fraction;
    if pf > 0.0 && peak > 0.0 && load < peak {
        f = f.max((peak - load) / ((1.0 - pf) * peak));
    }
    f.clamp(0.0, 1.0)
}

fn largest_particle(tess: &Tessellation) -> f64 {
    tess.nodes.diameters.iter().copied().fold(0.0, f64::max)
}

/// Nominal cross-section and length of a specimen along an axis.
pub fn nominal_section(spec: &Specimen, axis: usize) -> (f64, f64) {
    let b = spec.bbox();
    let h = b[axis];
    let area = match spec {
        Specimen::Cylinder { diameter, .. } if axis == 2 => {
            std::f64::consts::PI * diameter * diameter / 4.0
        }
        _ => b[(axis + 1) % 3] * b[(axis + 2) % 3],
    };
    (area, h)
}

impl Setup {
    /// Builds the model, resolves boundary conditions and chooses the time step.
    pub fn new<L: FacetLaw>(
        tess: &Tessellation,
        facet_vertices: Option<&[[[f64; 3]; 3]]>,
        config: RunConfig,
        law: &L,
        force_dt: bool,
    ) -> Result<Self, RunError> {
        Self::from_model(
            Model::new(tess, facet_vertices),
            &tess.specimen,
            largest_particle(tess),
            config,
            law,
            force_dt,
        )
    }

    /// As [`new`](Self::new), with a law made from the model (for laws whose per-facet data
    /// follow the model's internal facet order, e.g. material multipliers), taking the
    /// tessellation and freeing it as soon as the model holds what the run reads: before the
    /// stable-step estimate, whose scratch would otherwise stack on it (the process's peak
    /// memory, docs/BENCHMARK-RECORDS.md "Peak memory"). The facet triangles for VTK output
    /// are recomputed from it unless `output.no_vtk`.
    pub fn with_law<L: FacetLaw>(
        tess: Tessellation,
        config: RunConfig,
        make_law: impl FnOnce(&Model) -> L,
        force_dt: bool,
    ) -> Result<(Self, L), RunError> {
        let vertices = (!config.output.no_vtk).then(|| crate::model::facet_vertices(&tess));
        let model = Model::new(&tess, vertices.as_deref());
        let (specimen, largest) = (tess.specimen.clone(), largest_particle(&tess));
        drop(vertices);
        drop(tess);
        let law = make_law(&model);
        let setup = Self::from_model(model, &specimen, largest, config, &law, force_dt)?;
        Ok((setup, law))
    }

    /// Resolves boundary conditions on a built model and chooses the time step
    /// (`largest_particle`: d_a of the tessellation, mm).
    pub fn from_model<L: FacetLaw>(
        mut model: Model,
        specimen: &Specimen,
        largest_particle: f64,
        config: RunConfig,
        law: &L,
        force_dt: bool,
    ) -> Result<Self, RunError> {
        if let Some(i) = model.mass.iter().position(|m| !(m[0] > 0.0)) {
            return Err(RunError::Input(format!(
                "node {} has no mass (cell volume 0); re-run tessellate",
                model.file_node[i]
            )));
        }
        let mut constraints = Constraints::new(&model, &config).map_err(RunError::Input)?;
        let gauges = crate::gauges::resolve(&model, &config).map_err(RunError::Input)?;
        let rs = config.loading.rate_scale;
        if rs != 1.0 {
            use crate::bc::Motion;
            let scale = |m: &mut Motion| match m {
                Motion::Velocity { v, ramp } => {
                    *v *= rs;
                    *ramp /= rs;
                }
                Motion::Displacement { ramp, .. } => *ramp /= rs,
                Motion::Fixed => {}
            };
            constraints
                .dofs
                .iter_mut()
                .for_each(|d| scale(&mut d.motion));
            constraints
                .plates
                .iter_mut()
                .for_each(|p| scale(&mut p.motion));
        }
        let rows = crate::solver::gershgorin_rows(&model, law);
        let added_mass = crate::solver::scale_masses(
            &mut model,
            &rows,
            config.time.mass_scaling,
            config.time.target_dt,
        );
        let stable = crate::solver::stable_step_with_rows(&model, law, &rows);
        drop(rows);
        let estimate = match config.time.estimate {
            crate::config::Estimate::Gershgorin => stable.gershgorin,
            crate::config::Estimate::Power => stable.power_iteration.min(stable.gershgorin * 10.0),
        };
        let dt_safe = config.time.safety * estimate;
        let dt = match config.time.dt {
            Dt::Auto(_) => dt_safe,
            Dt::Fixed(dt) => {
                if dt > stable.gershgorin.max(estimate) && !force_dt {
                    return Err(RunError::DtAboveStable {
                        dt,
                        stable: stable.gershgorin,
                    });
                }
                dt
            }
        };
        if !force_dt {
            check_resolution(&config, &constraints, dt)?;
        }
        let loading = config.loading_plate();
        let axis = loading.map_or(2, |k| constraints.plates[k].axis);
        let (area, height) = nominal_section(specimen, axis);
        Ok(Self {
            model,
            constraints,
            config,
            stable,
            dt,
            loading,
            area,
            height,
            specimen: specimen.clone(),
            added_mass,
            gauges,
            largest_particle,
        })
    }

    /// The curve row of a state.
    pub fn curve_row<H>(&self, s: &State<H>) -> CurveRow {
        let (disp, reaction) = match self.loading {
            Some(k) => {
                let def = &self.constraints.plates[k];
                let p = &s.plates[k];
                let sign = if def.motion.velocity(f64::INFINITY) < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                (sign * p.displacement, sign * p.reaction[def.axis])
            }
            None => (0.0, 0.0),
        };
        CurveRow {
            step: s.step,
            t: s.t,
            displacement: disp,
            reaction,
            stress: reaction / self.area,
            strain: disp / self.height,
            gauges: self.gauges.iter().map(|g| g.value(&s.u)).collect(),
            dissipated: 0.0,
        }
    }

    /// The `curve.csv` header of this run.
    pub fn curve_header(&self) -> String {
        curve_header(self.gauges.iter().map(|g| g.name.as_str()))
    }
}

/// The peak of the load–displacement curve (tracked at every step).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// Largest reaction, N.
    pub reaction: f64,
    /// Displacement at it, mm.
    pub displacement: f64,
    /// Nominal stress at it, MPa.
    pub stress: f64,
    /// Nominal strain at it.
    pub strain: f64,
    /// Time at it, s.
    pub t: f64,
    /// Step at it.
    pub step: u64,
    /// Gauge readings at it (config order).
    pub gauges: Vec<f64>,
}

/// Energy dissipated up to the peak, split into regions: the contact zone of each plate and
/// roller (within `contact_zone` of where it bears on the specimen), the mid-span band of a
/// beam, and the rest. Tells a pre-peak nonlinearity of bending from local crushing.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DissipationSplit {
    /// Step it was taken at (the first step 0.1 % below the peak, or the last step).
    pub step: u64,
    /// Load at that step, N.
    pub reaction: f64,
    /// (region, dissipated energy N·mm), regions in order.
    pub regions: Vec<(String, f64)>,
    /// Radius of the contact zones, mm.
    pub contact_zone_mm: f64,
    /// Half-width of the mid-span band, mm (0: none).
    pub midspan_band_mm: f64,
    /// Sum of the facets whose dissipated energy is negative, N·mm (≤ 0; included in the
    /// regions). The Cusatis law is not exactly conservative when ε_N changes sign
    /// (docs/VALIDATION.md), so vibrating elastic facets carry small energies of
    /// either sign; this bounds how far each region's share is from exact.
    pub negative_nmm: f64,
    /// How many facets that is.
    pub negative_facets: u64,
}

/// A checkpoint: the state and the output bookkeeping, enough to continue bit-identically.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "H: Serialize + serde::de::DeserializeOwned")]
pub struct Checkpoint<H> {
    /// Checksum of the `.tess` run on.
    pub tess_checksum: u64,
    /// Path of the `.tess` as given.
    pub tess_path: String,
    /// The config text.
    pub config_toml: String,
    /// Law name.
    pub law: String,
    /// Time step.
    pub dt: f64,
    /// Stable estimates.
    pub stable: [f64; 2],
    /// The state.
    pub state: State<H>,
    /// Bytes of `curve.csv.part` at the checkpoint.
    pub curve_bytes: u64,
    /// Snapshots written.
    pub snapshots: Snapshots,
    /// Peak so far.
    pub peak: Peak,
    /// Largest |W_ext − (E_kin + W_int + W_damp + D_fric)| so far, N·mm.
    pub max_balance_error: f64,
    /// Wall time spent before the checkpoint, s.
    pub wall_s: f64,
    /// Monitors (kinetic energy ratio, peak snapshot).
    pub monitor: Monitor,
    /// The checkpoint cadence of the run (steps, wall seconds), which a restart keeps
    /// unless it is given another.
    pub cadence: (Option<u64>, Option<f64>),
}

/// A point of the rising branch.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RisingPoint {
    /// Load, N.
    pub reaction: f64,
    /// E_kin/W_ext.
    pub kinetic_ratio: f64,
    /// The loading displacement, then the gauge readings.
    pub measures: Vec<f64>,
}

/// Run monitors carried across checkpoints.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Monitor {
    /// Largest E_kin/W_ext on the rising branch from half the peak load to the peak.
    pub kinetic_ratio_prepeak: f64,
    /// The rising branch, one entry per 1 % rise of the load.
    pub rising: Vec<RisingPoint>,
    /// The peak has risen since the last peak snapshot.
    pub peak_dirty: bool,
    /// Step of the snapshot taken just past the peak.
    pub peak_snapshot_step: Option<u64>,
    /// Set once the load fell below the post-peak fraction.
    pub post_peak_reached: bool,
    /// Wall time from the start of the run to the step of the peak, s (a cost figure).
    pub peak_wall_s: f64,
    /// Energy dissipated before the peak by region (laws that dissipate).
    pub prepeak_dissipation: Option<DissipationSplit>,
    /// A zoned run: the largest stress-to-strength ratio an elastic facet reached.
    pub elastic_strength: Option<StrengthWatch>,
}

/// The largest stress-to-strength ratio of the facets held elastic (a zoned run), checked
/// at every curve row: where it was, and when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrengthWatch {
    /// The ratio (1: the full law's strength).
    pub max_ratio: f64,
    /// The facet (file order).
    pub facet: u32,
    /// Its centroid, mm.
    pub position: [f64; 3],
    /// The step.
    pub step: u64,
}

impl<H: Serialize + serde::de::DeserializeOwned> Artifact for Checkpoint<H> {
    const KIND: &'static str = "checkpoint";
    /// 5: `Monitor::elastic_strength`.
    const VERSION: u32 = 5;
}

/// Facet `k`'s stress over the strength the full law would give it, if `law` holds it elastic
/// ([`FacetLaw::elastic_strength_ratio`] with the facet's length).
pub fn strength_ratio<L: FacetLaw>(
    model: &Model,
    law: &L,
    sigma: &[[f64; 3]],
    k: usize,
) -> Option<f64> {
    law.elastic_strength_ratio(k, sigma[k], model.facet_geom[k].length)
}

/// The largest stress-to-strength ratio over the facets `law` holds elastic, and the facet
/// (internal order; ties go to the lowest index, so the answer does not depend on threads).
fn elastic_strength<L: FacetLaw>(
    model: &Model,
    law: &L,
    sigma: &[[f64; 3]],
) -> Option<(f64, usize)> {
    use rayon::prelude::*;
    (0..sigma.len())
        .into_par_iter()
        .filter_map(|k| strength_ratio(model, law, sigma, k).map(|r| (r, k)))
        .reduce_with(|a, b| {
            if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
                b
            } else {
                a
            }
        })
}

/// What a finished run reports.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// Steps.
    pub steps: u64,
    /// Final time, s.
    pub t: f64,
    /// Why it stopped.
    pub stop_reason: String,
    /// Peak.
    pub peak: Peak,
    /// Wall time of the step loop, s.
    pub wall_s: f64,
    /// Monitors.
    pub monitor: Monitor,
    /// What `summary.json` holds (set when the run has written it).
    pub summary: Option<Box<RunSummary>>,
}

/// Per-facet energies of a state (N·mm, internal order).
pub type FacetEnergies<'a, H> = &'a (dyn Fn(&State<H>) -> Vec<f64> + Sync);

/// Inputs of one run.
pub struct RunInputs<'a, L: FacetLaw> {
    /// The setup.
    pub setup: &'a Setup,
    /// The law.
    pub law: &'a L,
    /// Run directory.
    pub dir: &'a Path,
    /// Tess path as given and its checksum.
    pub tess: (&'a str, u64),
    /// Config text (copied into checkpoints).
    pub config_toml: &'a str,
    /// Options.
    pub options: &'a RunOptions,
    /// Extra per-facet arrays for snapshots.
    pub extra_arrays: &'a (dyn Fn(&State<L::History>) -> ExtraFacetArrays + Sync),
    /// Law- or specimen-specific results added to `summary.json` under `analysis`.
    pub analysis: &'a (dyn Fn(&State<L::History>) -> Option<Analysis> + Sync),
    /// Energy dissipated in every facet so far (N·mm, internal order), for laws that
    /// dissipate: the pre-peak dissipation split and `curve.csv`'s `dissipated_Nmm`.
    pub dissipation: Option<FacetEnergies<'a, L::History>>,
    /// Parameters taken from defaults and declared assumptions (`summary.json` `assumptions`).
    pub assumptions: serde_json::Value,
    /// User tags (`--tag KEY=VALUE`), written to `summary.json` under `tags`.
    pub tags: std::collections::BTreeMap<String, String>,
    /// Stop when a watched elastic facet reaches `zones.strength_error` (false for a pilot,
    /// whose facets are all held elastic on purpose and expected to pass their strength).
    pub strength_stop: bool,
}

impl<L: FacetLaw> std::fmt::Debug for RunInputs<'_, L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunInputs").field("dir", &self.dir).finish()
    }
}

/// Checkpoint file name in a run directory.
pub const CHECKPOINT: &str = "checkpoint.ckpt";

/// Runs (or continues, with `resume`) a simulation; writes curve, snapshots, checkpoints.
pub fn run<L: FacetLaw>(
    inp: &RunInputs<'_, L>,
    resume: Option<Checkpoint<L::History>>,
    observer: &mut dyn Observer,
) -> Result<RunReport, RunError> {
    let setup = inp.setup;
    let model = &setup.model;
    let cfg = &setup.config;
    let dir = inp.dir;
    let mut solver = Solver::new(model, &setup.constraints, setup.dt, cfg.damping.mass);
    solver.dt_stable = setup.stable.gershgorin;
    solver.kernel = inp.options.kernel;
    // A restart without a cadence of its own keeps the one of the run it continues.
    let own = (
        inp.options.checkpoint_steps,
        inp.options.checkpoint_wall.map(|d| d.as_secs_f64()),
    );
    let cadence = match &resume {
        Some(c) if own == (None, None) => c.cadence,
        _ => own,
    };
    let checkpoint_wall = cadence.1.map(Duration::from_secs_f64);
    let (mut s, mut curve, mut snaps, mut peak, mut max_err, wall0, mut mon) = match resume {
        Some(c) => {
            let curve = CurveWriter::open(dir, Some(c.curve_bytes), &setup.curve_header())
                .map_err(io_fail(dir))?;
            (
                c.state,
                curve,
                c.snapshots,
                c.peak,
                c.max_balance_error,
                c.wall_s,
                c.monitor,
            )
        }
        None => {
            let mut s = State::for_constraints(model, &setup.constraints);
            solver.start(&mut s, model);
            let mut curve =
                CurveWriter::open(dir, None, &setup.curve_header()).map_err(io_fail(dir))?;
            curve.row(&setup.curve_row(&s), &s).map_err(io_fail(dir))?;
            let mut snaps = Snapshots::default();
            if !cfg.output.no_vtk {
                snaps.write(dir, model, &s, (inp.extra_arrays)(&s))?;
            }
            (
                s,
                curve,
                snaps,
                Peak::default(),
                0.0,
                0.0,
                Monitor::default(),
            )
        }
    };
    let t_start = Instant::now();
    let step0 = s.step;
    let (expected, by) = setup.expected_steps();
    let every = match cadence {
        (Some(n), _) => format!("checkpoints every {n} steps"),
        (_, Some(w)) => format!("checkpoints every {w:.0} s"),
        _ => "no checkpoints".into(),
    };
    let post = if cfg.end.post_peak_fraction > 0.0 {
        format!(
            ", or sooner at {:.0} % of the peak past it",
            100.0 * cfg.end.post_peak_fraction
        )
    } else {
        String::new()
    };
    observer.event(Event::Info(&format!(
        "{}: {} nodes, {} facets; dt {:.4e} s ({}); about {:.0} steps to {by}{post}; {every}{}",
        dir.display(),
        model.node_count(),
        model.facet_count(),
        setup.dt,
        setup.dt_origin(),
        expected,
        if step0 > 0 {
            format!("; restarting at step {step0}")
        } else {
            String::new()
        }
    )));
    let mut last_ckpt = Instant::now();
    let t_end = cfg.time.t_end;
    let max_disp = cfg.end.max_displacement;
    let max_load = cfg.end.max_load;
    let stop_reason;
    loop {
        if s.t >= t_end * (1.0 - 1e-12) {
            stop_reason = "t_end".to_string();
            break;
        }
        if cfg.time.max_steps > 0 && s.step >= cfg.time.max_steps {
            stop_reason = "max_steps".to_string();
            break;
        }
        solver.step(model, inp.law, &setup.constraints, &mut s)?;
        let row = setup.curve_row(&s);
        max_err = max_err.max(s.energy.discrepancy().abs());
        if row.reaction > peak.reaction {
            peak = Peak {
                reaction: row.reaction,
                displacement: row.displacement,
                stress: row.stress,
                strain: row.strain,
                t: row.t,
                step: row.step,
                gauges: row.gauges.clone(),
            };
            mon.peak_dirty = true;
            mon.peak_wall_s = wall0 + t_start.elapsed().as_secs_f64();
            if s.energy.external > 0.0
                && mon
                    .rising
                    .last()
                    .is_none_or(|p| row.reaction > 1.01 * p.reaction)
            {
                let mut measures = vec![row.displacement];
                measures.extend_from_slice(&row.gauges);
                mon.rising.push(RisingPoint {
                    reaction: row.reaction,
                    kinetic_ratio: s.energy.kinetic / s.energy.external,
                    measures,
                });
            }
        } else if mon.peak_dirty && row.reaction < (1.0 - 1e-3) * peak.reaction {
            // Just past the peak (0.1 % below it): the peak snapshot and the dissipation split.
            mon.peak_dirty = false;
            if let Some(f) = inp.dissipation {
                mon.prepeak_dissipation = Some(crate::analysis::dissipation_split(
                    setup,
                    &f(&s),
                    s.step,
                    row.reaction,
                ));
            }
            if !cfg.output.no_vtk {
                snaps.write(dir, model, &s, (inp.extra_arrays)(&s))?;
                mon.peak_snapshot_step = Some(s.step);
            }
        }
        // A drop after a dynamic peak is the start-up transient ringing, not the specimen's
        // softening: the post-peak stop is armed by a peak at which the kinetic energy was at
        // most `end.kinetic_error` of the external work (read at the last rising point, within
        // 1 % of the peak load; none before the loads have done work; a run that stays
        // dynamic fails the kinetic check instead).
        let frac = cfg.end.post_peak_fraction;
        let ke_limit = cfg.end.kinetic_error;
        let post_peak = frac > 0.0
            && peak.reaction > 0.0
            && s.step > peak.step
            && row.reaction < frac * peak.reaction
            && (ke_limit <= 0.0
                || mon
                    .rising
                    .last()
                    .is_some_and(|p| p.kinetic_ratio <= ke_limit));
        if post_peak {
            mon.post_peak_reached = true;
        }
        let load_reached = max_load > 0.0 && row.reaction >= max_load;
        let reached = (max_disp > 0.0 && row.displacement >= max_disp) || load_reached || post_peak;
        let last = reached
            || s.t >= t_end * (1.0 - 1e-12)
            || (cfg.time.max_steps > 0 && s.step >= cfg.time.max_steps);
        let mut strength_reached = false;
        if s.step % cfg.output.curve_every == 0 || last {
            let row = CurveRow {
                dissipated: dissipated_total(inp, &s),
                ..row.clone()
            };
            curve.row(&row, &s).map_err(io_fail(dir))?;
            if inp.law.watches_strength()
                && let Some((ratio, k)) = elastic_strength(model, inp.law, &s.sigma)
                && mon
                    .elastic_strength
                    .as_ref()
                    .is_none_or(|w| ratio > w.max_ratio)
            {
                mon.elastic_strength = Some(StrengthWatch {
                    max_ratio: ratio,
                    facet: model.file_facet[k],
                    position: model.facet_centroid(k),
                    step: s.step,
                });
                strength_reached = inp.strength_stop && ratio >= cfg.zones.strength_error();
            }
        }
        if !cfg.output.no_vtk && cfg.output.vtk_every > 0 && s.step % cfg.output.vtk_every == 0 {
            snaps.write(dir, model, &s, (inp.extra_arrays)(&s))?;
        }
        if s.step % 256 == 0 {
            let rate = (s.step - step0) as f64 / t_start.elapsed().as_secs_f64().max(1e-9);
            let fraction = progress_of(
                cfg,
                s.t,
                s.step,
                row.displacement,
                row.reaction,
                peak.reaction,
            );
            let stage = if peak.reaction > 0.0 && row.reaction < peak.reaction {
                format!(
                    ", past the peak at {:.0} % of it",
                    100.0 * row.reaction / peak.reaction
                )
            } else {
                String::new()
            };
            observer.event(Event::Progress {
                fraction,
                status: &format!("step {} ({rate:.0} steps/s{stage})", s.step),
            });
        }
        let due_steps = cadence.0.is_some_and(|n| n > 0 && s.step % n == 0);
        let due_wall = checkpoint_wall.is_some_and(|d| last_ckpt.elapsed() >= d);
        if (due_steps || due_wall) && !last {
            let ck = Checkpoint {
                tess_checksum: inp.tess.1,
                tess_path: inp.tess.0.to_string(),
                config_toml: inp.config_toml.to_string(),
                law: inp.law.name().to_string(),
                dt: solver.dt,
                stable: [setup.stable.gershgorin, setup.stable.power_iteration],
                state: s.clone(),
                curve_bytes: curve.flush().map_err(io_fail(dir))?,
                snapshots: snaps.clone(),
                peak: peak.clone(),
                max_balance_error: max_err,
                wall_s: wall0 + t_start.elapsed().as_secs_f64(),
                monitor: mon.clone(),
                cadence,
            };
            save(
                dir.join(CHECKPOINT),
                &Provenance::new("ldpm-run", env!("CARGO_PKG_VERSION"), "{}", None),
                &ck,
            )?;
            last_ckpt = Instant::now();
        }
        if inp.options.abort_after == Some(s.step) {
            // Testing aid: stop like a killed process (no summary, no cleanup).
            return Err(RunError::Aborted(s.step));
        }
        if strength_reached {
            // the model no longer holds: an elastic facet reached its strength
            stop_reason = "elastic_strength".to_string();
            break;
        }
        if reached {
            stop_reason = if post_peak {
                "post_peak".to_string()
            } else if load_reached {
                "max_load".to_string()
            } else {
                "max_displacement".to_string()
            };
            break;
        }
    }
    if mon.peak_dirty
        && let Some(f) = inp.dissipation
    {
        // The run ended at or before 0.1 % below its peak: split what it dissipated so far.
        let row = setup.curve_row(&s);
        mon.prepeak_dissipation = Some(crate::analysis::dissipation_split(
            setup,
            &f(&s),
            s.step,
            row.reaction,
        ));
    }
    if !cfg.output.no_vtk && snaps.entries.last().map(|e| e.1) != Some(s.step) {
        snaps.write(dir, model, &s, (inp.extra_arrays)(&s))?;
    }
    curve.finish().map_err(io_fail(dir))?;
    let _ = std::fs::remove_file(dir.join(CHECKPOINT));
    let wall = wall0 + t_start.elapsed().as_secs_f64();
    // Kinetic energy check: from half the peak load up to the peak (the start-up transient,
    // when almost no work has been done, would dominate otherwise).
    mon.kinetic_ratio_prepeak = mon
        .rising
        .iter()
        .filter(|p| p.reaction >= 0.5 * peak.reaction)
        .map(|p| p.kinetic_ratio)
        .fold(0.0, f64::max);
    let mut report = RunReport {
        steps: s.step,
        t: s.t,
        stop_reason,
        peak,
        wall_s: wall,
        monitor: mon,
        summary: None,
    };
    let summary = summarize(inp, &s, &report, max_err)?;
    ldpm_formats::report::write_json(&inp.dir.join("summary.json"), &summary)
        .map_err(|e| RunError::Failed(e.to_string()))?;
    report.summary = Some(Box::new(summary));
    if !setup.gauges.is_empty() {
        let name = setup.loading.map_or("no loading body", |k| {
            setup.constraints.plates[k].name.as_str()
        });
        crate::output::curve_chart(dir, &setup.gauges, name).map_err(RunError::Failed)?;
    }
    if let Some(d) = &report.monitor.prepeak_dissipation {
        crate::output::dissipation_chart(dir, d).map_err(RunError::Failed)?;
    }
    Ok(report)
}

/// How linear the rising branch is, per measure: the secant stiffness at the peak over the
/// secant at 40 % of the peak load (1 = linear up to the peak; the loading displacement
/// first, then the gauges).
fn linearity(setup: &Setup, r: &RunReport) -> Option<Linearity> {
    let mon = &r.monitor;
    let target = 0.4 * r.peak.reaction;
    let p40 = mon.rising.iter().find(|p| p.reaction >= target)?;
    let (at40, load40) = (&p40.measures, p40.reaction);
    let mut peak = vec![r.peak.displacement];
    peak.extend_from_slice(&r.peak.gauges);
    let names =
        std::iter::once("displacement_mm").chain(setup.gauges.iter().map(|g| g.name.as_str()));
    let measures = names
        .zip(&peak)
        .zip(at40)
        .map(|((name, &dp), &d40)| {
            let ratio = if d40 != 0.0 && dp != 0.0 {
                (r.peak.reaction / dp) / (load40 / d40)
            } else {
                f64::NAN
            };
            let m = MeasureLinearity {
                at_40pct: d40,
                at_peak: dp,
                secant_at_peak_over_secant_at_40pct: ratio.is_finite().then_some(ratio),
            };
            (name.to_string(), m)
        })
        .collect();
    Some(Linearity {
        load_at_40pct_n: load40,
        measures,
    })
}

/// The serde name of a unit enum (`Estimate::Power` → `power`).
fn serde_name<T: Serialize>(x: &T) -> String {
    match serde_json::to_value(x) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(e) => e.to_string(),
    }
}

fn summarize<L: FacetLaw>(
    inp: &RunInputs<'_, L>,
    s: &State<L::History>,
    r: &RunReport,
    max_err: f64,
) -> Result<RunSummary, RunError> {
    let setup = inp.setup;
    let m = &setup.model;
    let cfg = &setup.config;
    let per_step = if r.steps > 0 {
        r.wall_s / r.steps as f64
    } else {
        0.0
    };
    let fail = |e: serde_json::Error| RunError::Failed(e.to_string());
    let summary = RunSummary {
        tool: "ldpm-run".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        tessellation: TessRef {
            path: inp.tess.0.to_string(),
            checksum: ldpm_formats::container::checksum_hex(inp.tess.1),
        },
        law: inp.law.name().into(),
        tags: inp.tags.clone(),
        specimen: setup.specimen.clone(),
        config: serde_json::to_value(cfg).map_err(fail)?,
        model: ModelSize {
            nodes: m.node_count() as u64,
            facets: m.facet_count() as u64,
            tets: m.tets.len() as u64,
            constrained_dofs: setup.constraints.dofs.len() as u64,
            overridden_dof_definitions: setup.constraints.overridden as u64,
        },
        time_step: TimeStep {
            dt_s: setup.dt,
            stable_gershgorin_s: setup.stable.gershgorin,
            stable_power_iteration_s: setup.stable.power_iteration,
            safety: cfg.time.safety,
        },
        nominal: Nominal {
            area_mm2: setup.area,
            length_mm: setup.height,
        },
        knobs: Knobs {
            safety: cfg.time.safety,
            estimate: serde_name(&cfg.time.estimate),
            mass_scaling: cfg.time.mass_scaling,
            target_dt_s: cfg.time.target_dt,
            added_mass_fraction: setup.added_mass,
            rate_scale: cfg.loading.rate_scale,
            curve_every: cfg.output.curve_every,
        },
        steps: r.steps,
        t_end_s: r.t,
        stop_reason: r.stop_reason.clone(),
        peak: RunPeak {
            force_n: r.peak.reaction,
            displacement_mm: r.peak.displacement,
            stress_mpa: r.peak.stress,
            strain: r.peak.strain,
            time_s: r.peak.t,
            step: r.peak.step,
            gauges: setup
                .gauges
                .iter()
                .zip(&r.peak.gauges)
                .map(|(g, &v)| (g.name.clone(), v))
                .collect(),
        },
        gauges: setup
            .gauges
            .iter()
            .map(|g| GaugeInfo {
                name: g.name.clone(),
                unit: g.unit().into(),
                direction: g.direction,
                length_mm: g.length,
                nodes_at: g.at.iter().map(|a| a.nodes.len() as u64).collect(),
                nodes_from: g.from.iter().map(|a| a.nodes.len() as u64).collect(),
                fit_offset_mm: g
                    .at
                    .iter()
                    .chain(&g.from)
                    .map(|a| crate::gauges::fit_offset(a, m))
                    .collect(),
            })
            .collect(),
        // Rollers follow the plates in `constraints.plates` (config order).
        rollers: cfg
            .rollers
            .iter()
            .zip(&setup.constraints.plates[cfg.plates.len()..])
            .zip(&setup.constraints.roller_seating)
            .map(|((ro, def), &sh)| RollerInfo {
                name: ro.name.clone(),
                radius_mm: ro.radius,
                support: serde_name(&ro.support),
                candidate_nodes: def.nodes.len() as u64,
                seated_by_mm: sh,
            })
            .collect(),
        linearity: linearity(setup, r),
        prepeak_dissipation: r.monitor.prepeak_dissipation.as_ref().map(|d| {
            PrepeakDissipation {
                step: d.step,
                reaction_n: d.reaction,
                contact_zone_mm: d.contact_zone_mm,
                midspan_band_mm: d.midspan_band_mm,
                total_nmm: d.regions.iter().map(|x| x.1).sum::<f64>(),
                negative_nmm: d.negative_nmm,
                negative_facets: d.negative_facets,
                regions_nmm: d.regions.iter().cloned().collect(),
            }
        }),
        assumptions: inp.assumptions.clone(),
        kinetic_energy_check: KineticCheck {
            max_ratio_to_external_work_before_peak: r.monitor.kinetic_ratio_prepeak,
            limit: cfg.end.kinetic_warning,
            warning: r.monitor.kinetic_ratio_prepeak > cfg.end.kinetic_warning,
        },
        elastic_strength_check: r.monitor.elastic_strength.as_ref().map(|w| StrengthCheck {
            max_ratio: w.max_ratio,
            position_mm: w.position,
            facet: w.facet,
            step: w.step,
            warning_limit: cfg.zones.strength_warning(),
            error_limit: cfg.zones.strength_error(),
        }),
        peak_snapshot_step: r.monitor.peak_snapshot_step,
        analysis: (inp.analysis)(s),
        energy: Energy {
            kinetic: s.energy.kinetic,
            internal: s.energy.internal,
            external: s.energy.external,
            damping: s.energy.damping,
            friction: s.energy.friction,
            balance_error_final: s.energy.balance_error(),
            balance_error_max: max_err / s.energy.external.abs().max(1e-30),
            balance_error_definition: "largest |W_ext - (E_kin + W_int + W_damp + D_fric)| over the run divided by the final W_ext".into(),
        },
        timings: Timings {
            wall_s: r.wall_s,
            per_step_s: per_step,
            wall_to_peak_s: r.monitor.peak_wall_s,
            ns_per_facet_step: per_step * 1e9 / m.facet_count().max(1) as f64,
            threads: rayon::current_num_threads() as u64,
            kernel: inp.options.kernel.on_this_cpu::<L>().into(),
        },
    };
    Ok(summary)
}

/// The energy the facets have dissipated, N·mm (summed in facet order: the same for any
/// thread count); 0 for a law that does not dissipate.
fn dissipated_total<L: FacetLaw>(inp: &RunInputs<'_, L>, s: &State<L::History>) -> f64 {
    inp.dissipation.map_or(0.0, |f| f(s).iter().sum())
}

/// Loads a tessellation for a run, as an input error when it cannot be read.
pub fn load_tessellation(path: &Path) -> Result<(Tessellation, u64), RunError> {
    let l = load::<Tessellation>(path).map_err(|e| RunError::Input(e.to_string()))?;
    Ok((l.value, l.checksum))
}

/// Loads a checkpoint of a run directory.
pub fn load_checkpoint<H: Serialize + serde::de::DeserializeOwned>(
    dir: &Path,
) -> Result<Checkpoint<H>, RunError> {
    let p: PathBuf = dir.join(CHECKPOINT);
    load::<Checkpoint<H>>(&p)
        .map(|l| l.value)
        .map_err(|e| RunError::Input(format!("{}: {e}", dir.display())))
}
