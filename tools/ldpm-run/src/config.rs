//! The run configuration (TOML), validated before anything runs.
//!
//! Every table rejects unknown keys, so a typo is an error naming the key, not a silently
//! ignored setting. Units: mm, N, MPa, s.

use serde::{Deserialize, Serialize};

use crate::law::cusatis::{CUSATIS_PARAMS, CusatisParams, Need, Range};

/// A whole run configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Facet material.
    pub material: Material,
    /// Time stepping.
    #[serde(default)]
    pub time: TimeConfig,
    /// Damping.
    #[serde(default)]
    pub damping: Damping,
    /// Outputs.
    #[serde(default)]
    pub output: OutputConfig,
    /// End criteria (besides `time.t_end`).
    #[serde(default)]
    pub end: EndConfig,
    /// Prescribed degrees of freedom.
    #[serde(default, rename = "constraint")]
    pub constraints: Vec<Constraint>,
    /// Rigid plates holding node sets to their motion.
    #[serde(default, rename = "plate")]
    pub plates: Vec<Plate>,
    /// Rigid rollers (supports and loading rollers of bending tests) in contact with the
    /// surface nodes they touch.
    #[serde(default, rename = "roller")]
    pub rollers: Vec<Roller>,
    /// Displacement and strain gauges read every curve row (`curve.csv` columns).
    #[serde(default, rename = "gauge")]
    pub gauges: Vec<Gauge>,
    /// Which plate or roller gives the load–displacement curve (default: the first moving
    /// plate, else the first moving roller).
    #[serde(default)]
    pub loading: LoadingConfig,
    /// Post-processing.
    #[serde(default)]
    pub analysis: AnalysisConfig,
    /// A zoned tessellation (place `[[zone]]`): which regions run the elastic law.
    #[serde(default, skip_serializing_if = "ZonesConfig::is_default")]
    pub zones: ZonesConfig,
}

/// Which facet law a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LawKind {
    /// Linear elastic facets (E_0, α).
    #[default]
    Elastic,
    /// The full Cusatis LDPM law (`ldpm-reference.md` §8).
    Cusatis,
}

/// Facet material. `E0` and `alpha` are always needed; the law `cusatis` needs the rest
/// (shipped presets: `pipelines/configs/materials/`, merged with `ldpm-run --material`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// `elastic` (default) or `cusatis`.
    #[serde(default)]
    pub law: LawKind,
    /// Preset name, informational (set by the preset files).
    #[serde(default)]
    pub name: Option<String>,
    /// Normal facet modulus E_0, MPa (> 0).
    #[serde(rename = "E0")]
    pub e0: f64,
    /// Shear-normal coupling α = E_T / E_N (≥ 0). Macroscopic E ≈ E_0(2+3α)/(4+α),
    /// ν ≈ (1−α)/(4+α).
    pub alpha: f64,
    /// The Cusatis parameters by key (`sigma_t`, `mu0`, …): their units, defaults and
    /// ranges are the table [`CUSATIS_PARAMS`] (`docs/ldpm-run.md`); another key is an
    /// input error.
    #[serde(flatten)]
    pub params: std::collections::BTreeMap<String, toml::Value>,
    /// Strain-rate effect (§9), default off.
    #[serde(default)]
    pub rate_effect: bool,
    /// Rate-effect velocity c_0, mm/s (needed when `rate_effect`).
    pub rate_c0: Option<f64>,
    /// Rate-effect factor c_1 (needed when `rate_effect`).
    pub rate_c1: Option<f64>,
    /// Where values come from, by key (`sigma_c0 = "assumed: [P2] §3, not in the seed"`):
    /// informational, copied into `summary.json` under `assumptions.declared`.
    #[serde(default)]
    pub sources: std::collections::BTreeMap<String, String>,
}

impl Material {
    /// The Cusatis parameters, or the name of the first missing or invalid one.
    pub fn cusatis(&self) -> Result<crate::law::cusatis::CusatisParams, String> {
        self.check_keys()?;
        let need = |v: Option<f64>, name: &str| {
            v.ok_or_else(|| format!("material.{name} is required by law = \"cusatis\" (see pipelines/configs/materials/)"))
        };
        let rate = if self.rate_effect {
            (
                true,
                need(self.rate_c0, "rate_c0")?,
                need(self.rate_c1, "rate_c1")?,
            )
        } else {
            (
                false,
                self.rate_c0.unwrap_or(1.0),
                self.rate_c1.unwrap_or(0.0),
            )
        };
        let p = CusatisParams::resolve(self.e0, self.alpha, |k| self.param(k), rate)
            .map_err(|e| e.to_string())?;
        let (c0, c1) = (p.rate_c0, p.rate_c1);
        if !Range::Positive.holds(c0) {
            return Err(format!(
                "material.rate_c0 = {c0}: must be a positive number"
            ));
        }
        if !Range::NonNegative.holds(c1) {
            return Err(format!("material.rate_c1 = {c1}: must be a number ≥ 0"));
        }
        if p.alpha <= 0.0 {
            return Err("material.alpha must be > 0 for law = \"cusatis\"".into());
        }
        Ok(p)
    }

    /// A parameter of the law as given (`None`: absent).
    pub fn param(&self, key: &str) -> Option<f64> {
        match self.params.get(key)? {
            toml::Value::Float(x) => Some(*x),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }

    /// Every key of `[material]` beside the fixed ones must be a parameter of the table,
    /// and a number.
    pub fn check_keys(&self) -> Result<(), String> {
        if let Some(k) = self
            .params
            .keys()
            .find(|k| !CUSATIS_PARAMS.iter().any(|p| p.key == k.as_str()))
        {
            let known: Vec<&str> = CUSATIS_PARAMS.iter().map(|p| p.key).collect();
            return Err(format!(
                "material.{k}: unknown key; [material] takes law, name, E0, alpha, rate_effect, rate_c0, rate_c1, sources and the law's parameters {}",
                known.join(", ")
            ));
        }
        if let Some((k, v)) = self.params.iter().find(|(k, _)| self.param(k).is_none()) {
            return Err(format!("material.{k} = {v}: must be a number"));
        }
        Ok(())
    }
}

/// What is wrong with a material preset's own `[material]` table (an unknown key, a
/// value that is not a number), if anything: checked on its own so the message names the
/// preset, not the config it is merged under.
pub fn preset_problem(preset: &str) -> Option<String> {
    let pre: toml::Table = match toml::from_str(preset) {
        Ok(t) => t,
        Err(e) => return Some(e.message().to_string()),
    };
    let mut m = match pre.get("material") {
        Some(toml::Value::Table(m)) => m.clone(),
        _ => return Some("no [material] table".into()),
    };
    // E0 and alpha may come from the config: only the preset's own keys are judged here
    for k in ["E0", "alpha"] {
        m.entry(k).or_insert(toml::Value::Float(1.0));
    }
    match toml::Value::Table(m).try_into::<Material>() {
        Ok(mat) => mat.check_keys().err(),
        Err(e) => Some(e.message().to_string()),
    }
}

/// Merges a material preset (a TOML text with a `[material]` table) under a run config:
/// keys of the config's `[material]` override the preset's.
pub fn merge_material_preset(config: &str, preset: &str) -> Result<String, String> {
    let mut cfg: toml::Table =
        toml::from_str(config).map_err(|e| format!("config: {}", e.message()))?;
    let pre: toml::Table =
        toml::from_str(preset).map_err(|e| format!("material preset: {}", e.message()))?;
    let Some(toml::Value::Table(pm)) = pre.get("material").cloned() else {
        return Err("material preset: no [material] table".into());
    };
    let mut merged = pm;
    if let Some(toml::Value::Table(cm)) = cfg.get("material") {
        for (k, v) in cm {
            merged.insert(k.clone(), v.clone());
        }
    }
    cfg.insert("material".into(), toml::Value::Table(merged));
    toml::to_string(&cfg).map_err(|e| e.to_string())
}

/// Applies `KEY=VALUE` overrides to a config text: `KEY` is a dotted path of tables
/// (`time.safety`, `loading.rate_scale`), an array element by its index (`plate.1.velocity`:
/// the second `[[plate]]`); `VALUE` is read as a TOML value (`0.5`, `true`, `"power"`) and
/// as a string when it is not one (`power`). Missing tables are created; an index past the
/// end of an array is an error.
pub fn apply_overrides(config: &str, sets: &[String]) -> Result<String, OverrideError> {
    if sets.is_empty() {
        return Ok(config.to_string());
    }
    let mut cfg: toml::Table = toml::from_str(config).map_err(|e| OverrideError {
        set: None,
        problem: format!("config: {}", e.message()),
    })?;
    for set in sets {
        let bad = |problem: String| OverrideError {
            set: Some(set.clone()),
            problem,
        };
        let (key, value) = set
            .split_once('=')
            .filter(|(k, _)| !k.trim().is_empty())
            .ok_or_else(|| bad("give KEY=VALUE (e.g. time.safety=0.5)".into()))?;
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let parts: Vec<&str> = key.trim().split('.').collect();
        let (last, path) = parts.split_last().expect("split gives one part at least");
        let mut node = &mut cfg;
        let mut i = 0;
        while i < path.len() {
            let part = path[i];
            let entry = node
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            node = match entry {
                toml::Value::Table(t) => {
                    i += 1;
                    t
                }
                toml::Value::Array(a) => {
                    let n = a.len();
                    let idx: usize =
                        path.get(i + 1)
                            .and_then(|s| s.parse().ok())
                            .ok_or_else(|| {
                                bad(format!(
                                    "`{part}` is an array; give an index ({part}.0.KEY)"
                                ))
                            })?;
                    i += 2;
                    match a.get_mut(idx) {
                        Some(toml::Value::Table(t)) => t,
                        _ => {
                            return Err(bad(format!("`{part}` has {n} entries (indices 0..{n})")));
                        }
                    }
                }
                _ => return Err(bad(format!("`{part}` is not a table"))),
            };
        }
        node.insert(last.to_string(), value);
    }
    toml::to_string(&cfg).map_err(|e| OverrideError {
        set: None,
        problem: e.to_string(),
    })
}

/// Why [`apply_overrides`] refused: the override (`None`: the config text itself) and what
/// is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{problem}", set.as_ref().map(|s| format!("{s}: ")).unwrap_or_default())]
pub struct OverrideError {
    /// The `KEY=VALUE` refused.
    pub set: Option<String>,
    /// What is wrong.
    pub problem: String,
}

/// Where an ldpm-run default comes from, by the setting's dotted path.
fn default_source(path: &str) -> &'static str {
    let leaf = path.rsplit('.').next().unwrap_or(path);
    match leaf {
        "radius" if path.starts_with("roller") => {
            "ldpm-run default: a 10 mm roller, the usual 3PB bearing (EN 12390-5 allows rollers of 20–40 mm diameter)"
        }
        "mu_s" | "mu_d" => "ldpm-run default: frictionless contact",
        "s0" => "ldpm-run default s_0 = 1 mm (only used with friction)",
        "support" => "ldpm-run default: a roller free to roll",
        "safety" | "dt" | "estimate" | "mass_scaling" | "target_dt" => {
            "ldpm-run default time stepping (docs/ldpm-run.md, docs/ACCURACY.md)"
        }
        "radius" | "set" | "length" | "reach" | "direction" | "axis" => {
            "ldpm-run default (docs/ldpm-run.md)"
        }
        _ => "ldpm-run default (docs/ldpm-run.md)",
    }
}

fn toml_to_json(v: toml::Value) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

/// Lists the leaves of `full` that `given` does not hold (arrays of tables element-wise).
fn walk_defaults(
    full: &toml::Table,
    given: Option<&toml::Table>,
    prefix: &str,
    out: &mut Vec<serde_json::Value>,
) {
    for (k, v) in full {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if path == "material.sources" || path == "material.name" {
            continue;
        }
        let g = given.and_then(|t| t.get(k));
        match v {
            toml::Value::Table(t) => {
                walk_defaults(t, g.and_then(|x| x.as_table()), &path, out);
            }
            toml::Value::Array(a) if a.is_empty() => {}
            toml::Value::Array(a) if a.iter().all(|x| x.is_table()) => {
                let ga = g.and_then(|x| x.as_array());
                for (i, x) in a.iter().enumerate() {
                    let gi = ga.and_then(|ga| ga.get(i)).and_then(|y| y.as_table());
                    if let Some(t) = x.as_table() {
                        walk_defaults(t, gi, &format!("{path}.{i}"), out);
                    }
                }
            }
            _ if g.is_none() => out.push(serde_json::json!({
                "name": path, "value": toml_to_json(v.clone()), "source": default_source(&path),
            })),
            _ => {}
        }
    }
}

/// Time step choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Dt {
    /// `"auto"`: the stable estimate × `safety`.
    Auto(String),
    /// A fixed step, s.
    Fixed(f64),
}

/// Time stepping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeConfig {
    /// `"auto"` (default) or a fixed time step in s.
    #[serde(default = "default_dt")]
    pub dt: Dt,
    /// Safety factor on the stable step for `dt = "auto"` (default 0.9, in (0, 1]).
    #[serde(default = "default_safety")]
    pub safety: f64,
    /// End time, s (> 0).
    #[serde(default = "default_t_end")]
    pub t_end: f64,
    /// Step limit (0 = none).
    #[serde(default)]
    pub max_steps: u64,
    /// Uniform mass scaling factor (≥ 1; the stable step grows like its square root).
    #[serde(default = "one")]
    pub mass_scaling: f64,
    /// Which stable-step estimate `dt = "auto"` uses: `gershgorin` (default; a rigorous bound)
    /// or `power` (the power-iteration estimate of the true critical step of the elastic
    /// system: larger steps, no guarantee — the run still stops itself if it goes unstable).
    #[serde(default)]
    pub estimate: Estimate,
    /// Selective mass scaling: scale the mass and inertia of every node that would need a
    /// step below this one by the factor that step needs (s; 0 = off). With `dt = "auto"` the
    /// run then uses `safety ×` the chosen estimate of the scaled system.
    #[serde(default)]
    pub target_dt: f64,
}

fn one() -> f64 {
    1.0
}

/// The stable-step estimate used by `dt = "auto"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Estimate {
    /// Gershgorin bound on λ_max(M⁻¹K): rigorous.
    #[default]
    Gershgorin,
    /// Power iteration on the assembled elastic system: tighter, estimated.
    Power,
}

fn default_dt() -> Dt {
    Dt::Auto("auto".into())
}
fn default_safety() -> f64 {
    0.9
}
fn default_t_end() -> f64 {
    1e-3
}

impl Default for TimeConfig {
    fn default() -> Self {
        Self {
            dt: default_dt(),
            safety: default_safety(),
            t_end: default_t_end(),
            max_steps: 0,
            mass_scaling: 1.0,
            estimate: Estimate::Gershgorin,
            target_dt: 0.0,
        }
    }
}

/// Mass-proportional damping: a force −c·M·v on every DOF.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damping {
    /// c, 1/s (≥ 0, default 0).
    #[serde(default)]
    pub mass: f64,
}

/// Output cadence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// A `curve.csv` row every this many steps (default 100; the last step is always written).
    #[serde(default = "default_curve_every")]
    pub curve_every: u64,
    /// A VTK snapshot every this many steps (0 = only at the start and the end).
    #[serde(default)]
    pub vtk_every: u64,
    /// Write no VTK snapshots at all.
    #[serde(default)]
    pub no_vtk: bool,
}

fn default_curve_every() -> u64 {
    100
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            curve_every: default_curve_every(),
            vtk_every: 0,
            no_vtk: false,
        }
    }
}

/// End criteria.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndConfig {
    /// Stop when the loading displacement reaches this value, mm (0 = no limit).
    #[serde(default)]
    pub max_displacement: f64,
    /// Stop when the load (the loading body's reaction, N) reaches this value (0 = no limit;
    /// `ldpm-run --pilot` runs its elastic pass to the expected peak load with it).
    #[serde(default)]
    pub max_load: f64,
    /// Stop after the peak when the load has fallen below this fraction of the peak load
    /// (0 = off; the shipped specimen configs use 0.7 for compression and 0.5 for beams).
    /// A peak at which the response was dynamic (kinetic energy above `kinetic_error` of the
    /// external work, the start-up transient) does not arm it.
    #[serde(default)]
    pub post_peak_fraction: f64,
    /// Kinetic energy above this fraction of the external work before the peak raises a
    /// warning in the summary (default 0.05).
    #[serde(default = "default_ke_ratio")]
    pub kinetic_warning: f64,
    /// Kinetic energy above this fraction of the external work before the peak fails the run
    /// (exit status 1, outputs kept): the response is dynamic, not quasi-static (default 0.25;
    /// 0 = never).
    #[serde(default = "default_ke_error")]
    pub kinetic_error: f64,
}

fn default_ke_error() -> f64 {
    0.25
}

fn default_ke_ratio() -> f64 {
    0.05
}

impl Default for EndConfig {
    fn default() -> Self {
        Self {
            max_displacement: 0.0,
            max_load: 0.0,
            post_peak_fraction: 0.0,
            kinetic_warning: default_ke_ratio(),
            kinetic_error: default_ke_error(),
        }
    }
}

/// `[zones]`: the law of each region of a zoned tessellation (`Tessellation::zoning`).
/// Regions are named by their zone's name, `transition` and `elsewhere`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZonesConfig {
    /// Regions whose facets are elastic (no cracking; the lattice's elastic constants do not
    /// depend on d_0). Default `["elsewhere"]` for a zoned tessellation and the `cusatis`
    /// law; `[]` runs the full law everywhere.
    #[serde(default)]
    pub elastic: Option<Vec<String>>,
    /// Stress-to-strength ratio of an elastic facet above which the run warns (default 0.8).
    #[serde(default)]
    pub strength_warning: Option<f64>,
    /// Ratio at which the run stops and fails: the fine zone is too small (default 1.0).
    #[serde(default)]
    pub strength_error: Option<f64>,
}

impl ZonesConfig {
    /// [`ZonesConfig::strength_warning`] with its default.
    pub fn strength_warning(&self) -> f64 {
        self.strength_warning.unwrap_or(0.8)
    }

    /// [`ZonesConfig::strength_error`] with its default.
    pub fn strength_error(&self) -> f64 {
        self.strength_error.unwrap_or(1.0)
    }

    /// True when nothing is set (the table is then not written into a run's config.toml).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Post-processing of the results.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisConfig {
    /// Locate the main crack of a beam: the x where the largest crack opening crosses the
    /// bottom face, and its distance from mid-span.
    #[serde(default)]
    pub beam_crack: bool,
    /// Radius of the zone around each plate or roller contact in the pre-peak dissipation
    /// split, mm (default 2 d_a, d_a the largest particle of the tessellation).
    #[serde(default)]
    pub contact_zone: Option<f64>,
    /// Half-width of the mid-span band of a beam (`beam_crack = true`) in the pre-peak
    /// dissipation split, mm (default half the beam's height).
    #[serde(default)]
    pub midspan_band: Option<f64>,
}

/// The curve's loading plate and the loading-rate knob.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingConfig {
    /// Name of the plate (default: the first plate with a non-zero velocity).
    #[serde(default)]
    pub plate: Option<String>,
    /// Multiplies every plate and constraint velocity and divides every ramp time (default 1;
    /// > 1 is faster and cheaper, with more dynamic overshoot).
    #[serde(default = "one")]
    pub rate_scale: f64,
}

impl Default for LoadingConfig {
    fn default() -> Self {
        Self {
            plate: None,
            rate_scale: 1.0,
        }
    }
}

/// A node set: a face label of the tessellation (`x-` … `z+`, `side`), `surface` (all
/// surface nodes) or `all`, optionally restricted to a box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSet {
    /// Face label, `surface` or `all`.
    pub set: String,
    /// Keep only nodes with `min ≤ x ≤ max` componentwise, mm.
    #[serde(default)]
    pub within: Option<[[f64; 3]; 2]>,
}

/// A degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// Translation x.
    Ux,
    /// Translation y.
    Uy,
    /// Translation z.
    Uz,
    /// Rotation about x.
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z.
    Rz,
}

impl Dof {
    /// Index 0..6 in the node's DOF vector (u, θ).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// How a constrained DOF moves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConstraintKind {
    /// Held at zero.
    Fixed,
    /// Prescribed velocity `value` (mm/s or rad/s), ramped linearly from 0 over `ramp` s.
    Velocity,
    /// Prescribed displacement `value` (mm or rad) reached linearly over `ramp` s, then held.
    Displacement,
}

/// Prescribed DOFs on a node set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// Nodes.
    #[serde(flatten)]
    pub nodes: NodeSet,
    /// DOFs constrained.
    pub dofs: Vec<Dof>,
    /// Kind of motion.
    #[serde(rename = "type")]
    pub kind: ConstraintKind,
    /// Velocity or displacement (unused for `fixed`).
    #[serde(default)]
    pub value: f64,
    /// Ramp time, s (0 = a step).
    #[serde(default)]
    pub ramp: f64,
}

/// How a plate holds its nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlateMode {
    /// All six DOFs follow the plate (translation along the axis, nothing else).
    Bonded,
    /// Only the normal translation follows the plate; tangential motion is free. One node
    /// of the set (the one nearest the set's centroid) is also held in the plane so the
    /// specimen has no rigid-body drift.
    Frictionless,
    /// Unilateral contact (no adhesion) with the friction law
    /// μ(s) = μ_d + (μ_s − μ_d) s_0/(s + s_0), s the accumulated slip of each node
    /// (`ldpm-reference.md` §13); `mu_s = mu_d = 0` is frictionless contact.
    Contact,
}

/// A rigid plate moving along a coordinate axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plate {
    /// Name used in outputs.
    pub name: String,
    /// Nodes held.
    #[serde(flatten)]
    pub nodes: NodeSet,
    /// Axis of motion: `x`, `y` or `z`.
    pub axis: char,
    /// Bonded or frictionless.
    pub mode: PlateMode,
    /// Velocity along the axis, mm/s (0 = a fixed plate).
    #[serde(default)]
    pub velocity: f64,
    /// Ramp time to reach the velocity, s.
    #[serde(default)]
    pub ramp: f64,
    /// Contact: static friction coefficient μ_s.
    #[serde(default)]
    pub mu_s: f64,
    /// Contact: dynamic friction coefficient μ_d.
    #[serde(default)]
    pub mu_d: f64,
    /// Contact: characteristic slip s_0, mm.
    #[serde(default = "default_s0")]
    pub s0: f64,
    /// Contact: the side of the plate the specimen is on, `+` or `-` along the axis
    /// (default from the set label: `z-` → `+`, `z+` → `-`).
    #[serde(default)]
    pub side: Option<char>,
}

fn default_s0() -> f64 {
    1.0
}

/// How a roller holds the surface it touches along its tangent across its axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RollerSupport {
    /// A roller free to roll: no tangential force but friction (μ, default 0).
    #[default]
    Free,
    /// A pinned bearing: a node in contact does not slip across the roller's axis (the
    /// specimen cannot slide off it); along the axis friction as for `free`.
    Pinned,
}

/// A rigid roller: a circular cylinder of `radius` whose axis runs along `axis` through
/// `center`, in unilateral contact with the nodes of `set` that it touches (node
/// translations only: node rotations stay free). Before the run it is moved along
/// `direction` until it touches the nearest node (seated, as a lab seats a specimen).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Roller {
    /// Name used in outputs (unique among plates and rollers).
    pub name: String,
    /// A point on the roller's axis, mm.
    pub center: [f64; 3],
    /// Radius, mm (default 10).
    #[serde(default = "default_roller_radius")]
    pub radius: f64,
    /// The roller's axis: `x`, `y` or `z` (default `y`).
    #[serde(default = "default_roller_axis")]
    pub axis: char,
    /// Axis along which the roller moves and is seated (default `z`; not the roller's axis).
    #[serde(default = "default_roller_direction")]
    pub direction: char,
    /// `free` (default) or `pinned`.
    #[serde(default)]
    pub support: RollerSupport,
    /// Velocity along `direction`, mm/s (0 = a fixed roller).
    #[serde(default)]
    pub velocity: f64,
    /// Ramp time to reach the velocity, s.
    #[serde(default)]
    pub ramp: f64,
    /// Static friction coefficient μ_s (default 0: frictionless).
    #[serde(default)]
    pub mu_s: f64,
    /// Dynamic friction coefficient μ_d (default 0).
    #[serde(default)]
    pub mu_d: f64,
    /// Characteristic slip s_0, mm.
    #[serde(default = "default_s0")]
    pub s0: f64,
    /// Nodes the roller may touch (default `surface`); of them, those within `reach` of its
    /// surface are contact candidates.
    #[serde(default = "default_roller_set")]
    pub set: String,
    /// Candidates lie within radius + reach of the axis, mm (default half the radius).
    #[serde(default)]
    pub reach: Option<f64>,
}

fn default_roller_radius() -> f64 {
    10.0
}
fn default_roller_axis() -> char {
    'y'
}
fn default_roller_direction() -> char {
    'z'
}
fn default_roller_set() -> String {
    "surface".into()
}

impl Roller {
    /// Contact candidates lie within `radius + reach()` of the axis, mm.
    pub fn reach(&self) -> f64 {
        self.reach.unwrap_or(0.5 * self.radius)
    }
}

/// A gauge: the mean displacement of the points `at` minus that of the points `from`,
/// along `direction`, divided by `length` when given (a strain). A point's displacement is
/// the mean over the nodes of `set` within `radius` of it of the rigid-body motion of each
/// node's cell carried to the point, u_i + θ_i × (p − x_i); with `along`, the points are
/// lines along that axis (a knife edge across the width) and the nodes within `radius` of
/// the line count. Examples: net mid-span deflection (a yoke), CMOD (a clip gauge over the
/// bottom face), an extensometer over the middle third of a compression specimen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gauge {
    /// Name: the `curve.csv` column and the key in `summary.json` (letters, digits, `_`).
    pub name: String,
    /// Direction the displacement difference is read along (normalised).
    pub direction: [f64; 3],
    /// Measuring points (their displacements averaged).
    pub at: Vec<[f64; 3]>,
    /// Reference points (their mean displacement is subtracted; none: absolute).
    #[serde(default)]
    pub from: Vec<[f64; 3]>,
    /// Gauge length, mm: the value is divided by it (a strain); 0 = a displacement in mm.
    #[serde(default)]
    pub length: f64,
    /// Nodes within this distance of a point (or line) are averaged, mm (default 5).
    #[serde(default = "default_gauge_radius")]
    pub radius: f64,
    /// The points are lines along this axis (`x`, `y`, `z`).
    #[serde(default)]
    pub along: Option<char>,
    /// Nodes the gauge attaches to (default `surface`).
    #[serde(default = "default_roller_set")]
    pub set: String,
}

fn default_gauge_radius() -> f64 {
    5.0
}

/// Names of the `curve.csv` columns every run writes (a gauge may not take one).
pub const CURVE_COLUMNS: [&str; 13] = [
    "step",
    "time_s",
    "displacement_mm",
    "reaction_N",
    "stress_MPa",
    "strain",
    "kinetic_Nmm",
    "internal_Nmm",
    "external_Nmm",
    "damping_Nmm",
    "friction_Nmm",
    "dissipated_Nmm",
    "balance_error",
];

impl RunConfig {
    /// Parses TOML; errors name the offending key.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let cfg: RunConfig = toml::from_str(text).map_err(|e| {
            let msg = e.message().to_owned();
            match e.span() {
                Some(span) => {
                    let line = text[..span.start.min(text.len())].lines().count().max(1);
                    format!("line {line}: {msg}")
                }
                None => msg,
            }
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks the ranges of every parameter.
    pub fn validate(&self) -> Result<(), String> {
        self.material.check_keys()?;
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v}: must be a positive number"))
            }
        };
        let nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v}: must be a number ≥ 0"))
            }
        };
        pos("material.E0", self.material.e0)?;
        nonneg("material.alpha", self.material.alpha)?;
        if self.material.law == LawKind::Cusatis {
            self.material.cusatis()?;
        }
        match &self.time.dt {
            Dt::Auto(s) if s == "auto" => {}
            Dt::Auto(s) => {
                return Err(format!(
                    "time.dt = \"{s}\": use \"auto\" or a number of seconds"
                ));
            }
            Dt::Fixed(v) => pos("time.dt", *v)?,
        }
        if !(self.time.safety > 0.0 && self.time.safety <= 1.0) {
            return Err(format!(
                "time.safety = {}: must be in (0, 1]",
                self.time.safety
            ));
        }
        pos("time.t_end", self.time.t_end)?;
        if !(self.time.mass_scaling.is_finite() && self.time.mass_scaling >= 1.0) {
            return Err(format!(
                "time.mass_scaling = {}: must be ≥ 1",
                self.time.mass_scaling
            ));
        }
        nonneg("time.target_dt", self.time.target_dt)?;
        pos("loading.rate_scale", self.loading.rate_scale)?;
        nonneg("damping.mass", self.damping.mass)?;
        nonneg("end.max_displacement", self.end.max_displacement)?;
        nonneg("end.max_load", self.end.max_load)?;
        let (warn, err) = (self.zones.strength_warning(), self.zones.strength_error());
        if !(warn > 0.0 && err > 0.0 && warn <= err) {
            return Err(format!(
                "zones.strength_warning = {warn} and zones.strength_error = {err}: both must be positive ratios with the warning at most the error (defaults 0.8 and 1)"
            ));
        }
        if !(0.0..1.0).contains(&self.end.post_peak_fraction) {
            return Err(format!(
                "end.post_peak_fraction = {}: must be in [0, 1)",
                self.end.post_peak_fraction
            ));
        }
        nonneg("end.kinetic_warning", self.end.kinetic_warning)?;
        nonneg("end.kinetic_error", self.end.kinetic_error)?;
        if self.output.curve_every == 0 {
            return Err("output.curve_every = 0: must be at least 1".into());
        }
        for (k, c) in self.constraints.iter().enumerate() {
            if c.dofs.is_empty() {
                return Err(format!("constraint[{k}].dofs: list at least one DOF"));
            }
            if !c.value.is_finite() {
                return Err(format!("constraint[{k}].value: must be a number"));
            }
            nonneg(&format!("constraint[{k}].ramp"), c.ramp)?;
        }
        for (k, p) in self.plates.iter().enumerate() {
            if !matches!(p.axis, 'x' | 'y' | 'z') {
                return Err(format!("plate[{k}].axis = '{}': use x, y or z", p.axis));
            }
            if !p.velocity.is_finite() {
                return Err(format!("plate[{k}].velocity: must be a number"));
            }
            nonneg(&format!("plate[{k}].ramp"), p.ramp)?;
            if p.mode == PlateMode::Contact {
                nonneg(&format!("plate[{k}].mu_s"), p.mu_s)?;
                nonneg(&format!("plate[{k}].mu_d"), p.mu_d)?;
                pos(&format!("plate[{k}].s0"), p.s0)?;
                let side = p.side.or_else(|| {
                    p.nodes
                        .set
                        .chars()
                        .last()
                        .filter(|c| matches!(c, '+' | '-'))
                });
                match side {
                    Some('+') | Some('-') => {}
                    _ => {
                        return Err(format!(
                            "plate[{k}].side: give side = \"+\" or \"-\" (the specimen's side of the plate along its axis)"
                        ));
                    }
                }
            }
            if self.plates[..k].iter().any(|q| q.name == p.name) {
                return Err(format!(
                    "plate[{k}].name = '{}': names must be unique",
                    p.name
                ));
            }
        }
        for (k, r) in self.rollers.iter().enumerate() {
            let at = |key: &str| format!("roller[{k}].{key}");
            for (key, c) in [("axis", r.axis), ("direction", r.direction)] {
                if !matches!(c, 'x' | 'y' | 'z') {
                    return Err(format!("{} = '{c}': use x, y or z", at(key)));
                }
            }
            if r.axis == r.direction {
                return Err(format!(
                    "{} = '{}' is the roller's own axis: a roller moves across its axis (e.g. axis = \"y\", direction = \"z\")",
                    at("direction"),
                    r.direction
                ));
            }
            if r.center.iter().any(|v| !v.is_finite()) {
                return Err(format!("{}: give three numbers, mm", at("center")));
            }
            pos(&at("radius"), r.radius)?;
            pos(&at("reach"), r.reach())?;
            if !r.velocity.is_finite() {
                return Err(format!("{}: must be a number", at("velocity")));
            }
            nonneg(&at("ramp"), r.ramp)?;
            nonneg(&at("mu_s"), r.mu_s)?;
            nonneg(&at("mu_d"), r.mu_d)?;
            pos(&at("s0"), r.s0)?;
            if self.plates.iter().any(|p| p.name == r.name)
                || self.rollers[..k].iter().any(|q| q.name == r.name)
            {
                return Err(format!(
                    "{} = '{}': names must be unique among plates and rollers",
                    at("name"),
                    r.name
                ));
            }
        }
        for (k, g) in self.gauges.iter().enumerate() {
            let at = |key: &str| format!("gauge[{k}].{key}");
            if g.name.is_empty()
                || !g
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_')
            {
                return Err(format!(
                    "{} = '{}': use letters, digits and _ (it names a curve.csv column)",
                    at("name"),
                    g.name
                ));
            }
            if CURVE_COLUMNS.contains(&g.name.as_str())
                || self.gauges[..k].iter().any(|q| q.name == g.name)
            {
                return Err(format!(
                    "{} = '{}': taken by another column of curve.csv; choose another name",
                    at("name"),
                    g.name
                ));
            }
            let norm = g.direction.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(format!(
                    "{}: give a non-zero vector, e.g. [0, 0, -1]",
                    at("direction")
                ));
            }
            if g.at.is_empty() {
                return Err(format!("{}: give at least one point [x, y, z]", at("at")));
            }
            if g.at.iter().chain(&g.from).flatten().any(|v| !v.is_finite()) {
                return Err(format!("{}: points must be numbers, mm", at("at/from")));
            }
            nonneg(&at("length"), g.length)?;
            pos(&at("radius"), g.radius)?;
            if let Some(c) = g.along
                && !matches!(c, 'x' | 'y' | 'z')
            {
                return Err(format!("{} = '{c}': use x, y or z", at("along")));
            }
        }
        if let Some(v) = self.analysis.contact_zone {
            pos("analysis.contact_zone", v)?;
        }
        if let Some(v) = self.analysis.midspan_band {
            pos("analysis.midspan_band", v)?;
        }
        if let Some(name) = &self.loading.plate
            && self.body_index(name).is_none()
        {
            return Err(format!(
                "loading.plate = '{name}': no plate or roller has that name"
            ));
        }
        Ok(())
    }

    /// What a run takes from defaults rather than from the user's files, as `summary.json`
    /// records it: `defaults` lists every setting absent from `given` (the config text as
    /// read, preset and `--set` overrides merged) with the value used and its source, the
    /// Cusatis parameters the law fills in included; `declared` lists the
    /// `[material.sources]` entries (what a preset says of where its values come from).
    pub fn assumptions(&self, given: &str) -> serde_json::Value {
        let given: toml::Table = toml::from_str(given).unwrap_or_default();
        let full = toml::Table::try_from(self).unwrap_or_default();
        let mut out = Vec::new();
        walk_defaults(&full, Some(&given), "", &mut out);
        if self.material.law == LawKind::Cusatis {
            let m = toml::Table::try_from(&self.material).unwrap_or_default();
            for (key, value, source) in CUSATIS_PARAMS.iter().filter_map(|p| match p.need {
                Need::Default(v, src) => Some((p.key, v, src)),
                Need::Required => None,
            }) {
                if !m.contains_key(key) {
                    out.push(serde_json::json!({
                        "name": format!("material.{key}"), "value": value, "source": source,
                    }));
                }
            }
        }
        let declared: Vec<serde_json::Value> = self
            .material
            .sources
            .iter()
            .map(|(k, src)| {
                let value = toml::Table::try_from(&self.material)
                    .ok()
                    .and_then(|m| m.get(k).cloned())
                    .map(toml_to_json)
                    .unwrap_or(serde_json::Value::Null);
                serde_json::json!({ "name": format!("material.{k}"), "value": value, "source": src })
            })
            .collect();
        serde_json::json!({ "defaults": out, "declared": declared })
    }

    /// Index of a plate or roller by name in the list of rigid bodies (plates first, then
    /// rollers: the order of [`crate::bc::Constraints::plates`]).
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.plates.iter().position(|p| p.name == name).or_else(|| {
            self.rollers
                .iter()
                .position(|r| r.name == name)
                .map(|k| self.plates.len() + k)
        })
    }

    /// Index of the loading body (plate or roller, as [`body_index`](Self::body_index)).
    pub fn loading_plate(&self) -> Option<usize> {
        match &self.loading.plate {
            Some(name) => self.body_index(name),
            None => self
                .plates
                .iter()
                .position(|p| p.velocity != 0.0)
                .or_else(|| {
                    self.rollers
                        .iter()
                        .position(|r| r.velocity != 0.0)
                        .map(|k| self.plates.len() + k)
                }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
[material]
E0 = 60000.0
alpha = 0.25

[time]
dt = "auto"
t_end = 0.002

[[plate]]
name = "bottom"
set = "z-"
axis = "z"
mode = "frictionless"

[[plate]]
name = "top"
set = "z+"
axis = "z"
mode = "frictionless"
velocity = -50.0
ramp = 0.0005
"#;

    #[test]
    fn parses_and_picks_the_moving_plate() {
        let c = RunConfig::from_toml(GOOD).unwrap();
        assert_eq!(c.loading_plate(), Some(1));
        assert_eq!(c.time.safety, 0.9);
        // overrides: tables, array elements, bare strings, created tables
        let text = "[time]\nsafety = 0.9\n[[plate]]\nname = \"a\"\n[[plate]]\nname = \"b\"\nvelocity = -8.0\n";
        let o = apply_overrides(
            text,
            &[
                "time.safety=0.5".into(),
                "time.estimate=power".into(),
                "plate.1.velocity=-16".into(),
                "loading.rate_scale=2".into(),
            ],
        )
        .unwrap();
        let t: toml::Table = toml::from_str(&o).unwrap();
        assert_eq!(t["time"]["safety"].as_float(), Some(0.5));
        assert_eq!(t["time"]["estimate"].as_str(), Some("power"));
        assert_eq!(t["plate"][1]["velocity"].as_integer(), Some(-16));
        assert_eq!(t["plate"][0]["name"].as_str(), Some("a"));
        assert_eq!(t["loading"]["rate_scale"].as_integer(), Some(2));
        for bad in [
            "plate.5.velocity=1",
            "plate.velocity=1",
            "=3",
            "time.safety.x=1",
        ] {
            assert!(apply_overrides(text, &[bad.into()]).is_err(), "{bad}");
        }
        assert_eq!(c.plates[0].mode, PlateMode::Frictionless);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = RunConfig::from_toml(&GOOD.replace("alpha = 0.25", "alpha = 0.25\nbetta = 1"))
            .unwrap_err();
        assert!(e.contains("betta"), "{e}");
        let e = RunConfig::from_toml(&GOOD.replace("E0 = 60000.0", "E0 = -5.0")).unwrap_err();
        assert!(e.contains("material.E0"), "{e}");
        let e = RunConfig::from_toml(&GOOD.replace("dt = \"auto\"", "dt = \"fast\"")).unwrap_err();
        assert!(e.contains("time.dt"), "{e}");
        let e = RunConfig::from_toml(&GOOD.replace(
            "axis = \"z\"\nmode = \"frictionless\"\nvelocity",
            "axis = \"w\"\nmode = \"frictionless\"\nvelocity",
        ))
        .unwrap_err();
        assert!(e.contains("axis"), "{e}");
    }

    #[test]
    fn rollers_gauges_and_assumptions() {
        let text = format!(
            "{GOOD}\n[[roller]]\nname = \"r\"\ncenter = [50.0, 50.0, -10.0]\n\n[[gauge]]\nname = \"net_mm\"\ndirection = [0.0, 0.0, -1.0]\nat = [[1.0, 2.0, 3.0]]\n"
        );
        let c = RunConfig::from_toml(&text).unwrap();
        assert_eq!(c.rollers[0].radius, 10.0);
        assert_eq!(c.rollers[0].reach(), 5.0);
        assert_eq!(c.body_index("r"), Some(2));
        for (from, to, key) in [
            ("name = \"r\"", "name = \"top\"", "roller[0].name"),
            (
                "center = [50.0, 50.0, -10.0]",
                "center = [50.0, 50.0, -10.0]\naxis = \"z\"",
                "roller[0].direction",
            ),
            (
                "center = [50.0, 50.0, -10.0]",
                "center = [50.0, 50.0, -10.0]\nradius = 0.0",
                "roller[0].radius",
            ),
            ("name = \"net_mm\"", "name = \"strain\"", "gauge[0].name"),
            ("name = \"net_mm\"", "name = \"net mm\"", "gauge[0].name"),
            (
                "direction = [0.0, 0.0, -1.0]",
                "direction = [0.0, 0.0, 0.0]",
                "gauge[0].direction",
            ),
            ("at = [[1.0, 2.0, 3.0]]", "at = []", "gauge[0].at"),
        ] {
            let e = RunConfig::from_toml(&text.replace(from, to)).unwrap_err();
            assert!(e.contains(key), "{key}: {e}");
        }
        // A Cusatis material without the optional parameters: the law's defaults are listed,
        // with their sources; what the text gave is not.
        let cus = text.replace(
            "alpha = 0.25",
            "alpha = 0.25\nlaw = \"cusatis\"\nsigma_t = 3.0\nlt = 120.0\nr_st = 2.7\nnt = 0.2\nsigma_c0 = 150.0\nhc0 = 0.4\nkc0 = 2.0\nkc1 = 1.0\nkc2 = 5.0\nmu0 = 0.2\nsigma_n0 = 600.0\n[material.sources]\nmu0 = \"assumed\"",
        );
        let c = RunConfig::from_toml(&cus).unwrap();
        let a = c.assumptions(&cus);
        let names: Vec<&str> = a["defaults"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d["name"].as_str().unwrap())
            .collect();
        for k in [
            "material.hc1",
            "material.rs",
            "time.safety",
            "roller.0.mu_s",
            "roller.0.radius",
        ] {
            assert!(names.contains(&k), "{k} in {names:?}");
        }
        for k in [
            "material.E0",
            "material.mu0",
            "time.t_end",
            "roller.0.center",
            "gauge.0.at",
        ] {
            assert!(!names.contains(&k), "{k} in {names:?}");
        }
        assert_eq!(a["declared"][0]["name"], "material.mu0");
        assert_eq!(a["declared"][0]["value"], 0.2);
        assert_eq!(a["declared"][0]["source"], "assumed");
    }
}
