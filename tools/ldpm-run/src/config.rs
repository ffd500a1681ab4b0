//! The run configuration (TOML), validated before anything runs.
//!
//! Every table rejects unknown keys, so a typo is an error naming the key, not a silently
//! ignored setting. Units: mm, N, MPa, s.

use serde::{Deserialize, Serialize};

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
    /// Which plate gives the load–displacement curve (default: the first moving plate).
    #[serde(default)]
    pub loading: LoadingConfig,
}

/// Elastic facet parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Normal facet modulus E_0, MPa (> 0).
    #[serde(rename = "E0")]
    pub e0: f64,
    /// Shear-normal coupling α = E_T / E_N (≥ 0). Macroscopic E ≈ E_0(2+3α)/(4+α),
    /// ν ≈ (1−α)/(4+α).
    pub alpha: f64,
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
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndConfig {
    /// Stop when the loading displacement reaches this value, mm (0 = no limit).
    #[serde(default)]
    pub max_displacement: f64,
}

/// The curve's loading plate.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingConfig {
    /// Name of the plate (default: the first plate with a non-zero velocity).
    #[serde(default)]
    pub plate: Option<String>,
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
}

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
        nonneg("damping.mass", self.damping.mass)?;
        nonneg("end.max_displacement", self.end.max_displacement)?;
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
            if self.plates[..k].iter().any(|q| q.name == p.name) {
                return Err(format!(
                    "plate[{k}].name = '{}': names must be unique",
                    p.name
                ));
            }
        }
        if let Some(name) = &self.loading.plate
            && !self.plates.iter().any(|p| &p.name == name)
        {
            return Err(format!("loading.plate = '{name}': no plate has that name"));
        }
        Ok(())
    }

    /// Index of the loading plate, if any.
    pub fn loading_plate(&self) -> Option<usize> {
        match &self.loading.plate {
            Some(name) => self.plates.iter().position(|p| &p.name == name),
            None => self.plates.iter().position(|p| p.velocity != 0.0),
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
        assert_eq!(c.plates[0].mode, PlateMode::Frictionless);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = RunConfig::from_toml(&GOOD.replace("alpha = 0.25", "alpha = 0.25\nbeta = 1"))
            .unwrap_err();
        assert!(e.contains("beta"), "{e}");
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
}
