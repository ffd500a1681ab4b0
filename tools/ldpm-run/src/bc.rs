//! Boundary conditions resolved to DOF constraints: fixed DOFs, prescribed velocities and
//! displacements (with ramps), and rigid plates (bonded or frictionless).

use std::collections::BTreeMap;

use crate::config::{ConstraintKind, NodeSet, PlateMode, RunConfig};
use crate::model::Model;

/// A motion law of a constrained DOF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Held at zero.
    Fixed,
    /// Velocity `v`, reached linearly over `ramp` s.
    Velocity {
        /// Final velocity.
        v: f64,
        /// Ramp time, s.
        ramp: f64,
    },
    /// Displacement `d`, reached linearly over `ramp` s, then held.
    Displacement {
        /// Final displacement.
        d: f64,
        /// Ramp time, s.
        ramp: f64,
    },
}

impl Motion {
    /// Velocity at time t.
    pub fn velocity(&self, t: f64) -> f64 {
        match *self {
            Motion::Fixed => 0.0,
            Motion::Velocity { v, ramp } => {
                if ramp > 0.0 && t < ramp {
                    v * t.max(0.0) / ramp
                } else {
                    v
                }
            }
            Motion::Displacement { d, ramp } => {
                if ramp > 0.0 && t < ramp {
                    d / ramp
                } else {
                    0.0
                }
            }
        }
    }

    /// Displacement at time t.
    pub fn displacement(&self, t: f64) -> f64 {
        match *self {
            Motion::Fixed => 0.0,
            Motion::Velocity { v, ramp } => {
                let t = t.max(0.0);
                if ramp > 0.0 && t < ramp {
                    0.5 * v * t * t / ramp
                } else {
                    v * (t - 0.5 * ramp)
                }
            }
            Motion::Displacement { d, ramp } => {
                if ramp > 0.0 && t < ramp {
                    d * t.max(0.0) / ramp
                } else {
                    d
                }
            }
        }
    }
}

/// Who owns a constrained DOF.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Owner {
    /// Plate k.
    Plate(usize),
    /// Constraint k of the config.
    Constraint(usize),
}

/// One constrained DOF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofConstraint {
    /// Internal node.
    pub node: u32,
    /// DOF 0..6.
    pub dof: u8,
    /// Its motion.
    pub motion: Motion,
    /// Its owner.
    pub owner: Owner,
}

/// A rigid plate, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateDef {
    /// Name.
    pub name: String,
    /// Axis 0..3.
    pub axis: usize,
    /// Motion along the axis.
    pub motion: Motion,
    /// Nodes held (internal).
    pub nodes: Vec<u32>,
}

/// A contact plate: unilateral, frictional (§13.3).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactDef {
    /// Index of the plate in [`Constraints::plates`].
    pub plate: usize,
    /// +1 when the specimen lies on the + side of the plate along its axis, −1 otherwise;
    /// the plate pushes along `side` × axis.
    pub side: f64,
    /// Initial plate position along its axis, mm.
    pub x0: f64,
    /// μ_s.
    pub mu_s: f64,
    /// μ_d.
    pub mu_d: f64,
    /// s_0, mm.
    pub s0: f64,
}

impl ContactDef {
    /// μ(s) = μ_d + (μ_s − μ_d) s_0/(s + s_0).
    pub fn mu(&self, slip: f64) -> f64 {
        self.mu_d + (self.mu_s - self.mu_d) * self.s0 / (slip + self.s0)
    }
}

/// All constraints of a run, sorted by (node, DOF); the first definition of a DOF wins
/// (plates before constraints, in config order).
#[derive(Debug, Clone, PartialEq)]
pub struct Constraints {
    /// The constrained DOFs.
    pub dofs: Vec<DofConstraint>,
    /// The plates.
    pub plates: Vec<PlateDef>,
    /// The contact plates (a subset of `plates`).
    pub contacts: Vec<ContactDef>,
    /// DOF definitions dropped because an earlier one held the same DOF.
    pub overridden: usize,
}

fn axis_index(c: char) -> usize {
    match c {
        'x' => 0,
        'y' => 1,
        _ => 2,
    }
}

/// Resolves a node set to internal node numbers.
pub fn resolve_set(model: &Model, set: &NodeSet) -> Result<Vec<u32>, String> {
    let base: Vec<u32> = match set.set.as_str() {
        "all" => (0..model.node_count() as u32).collect(),
        "surface" => {
            let mut v: Vec<u32> = model.sets.values().flatten().copied().collect();
            v.sort_unstable();
            v.dedup();
            v
        }
        label => model.sets.get(label).cloned().ok_or_else(|| {
            let known: Vec<&str> = model.sets.keys().map(String::as_str).collect();
            format!("node set '{label}' is not in the tessellation (it has {known:?}, plus 'surface' and 'all')")
        })?,
    };
    let nodes: Vec<u32> = match set.within {
        None => base,
        Some([lo, hi]) => base
            .into_iter()
            .filter(|&n| {
                let p = model.positions[n as usize];
                (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a])
            })
            .collect(),
    };
    if nodes.is_empty() {
        return Err(format!(
            "node set '{}' (with its 'within' box) holds no node",
            set.set
        ));
    }
    Ok(nodes)
}

impl Constraints {
    /// No constraints at all (free vibration, matrix-free products).
    pub fn none() -> Self {
        Self {
            dofs: Vec::new(),
            plates: Vec::new(),
            contacts: Vec::new(),
            overridden: 0,
        }
    }

    /// Resolves the config's plates and constraints on the model.
    pub fn new(model: &Model, cfg: &RunConfig) -> Result<Self, String> {
        let mut map: BTreeMap<(u32, u8), DofConstraint> = BTreeMap::new();
        let mut overridden = 0;
        let mut add = |c: DofConstraint| match map.entry((c.node, c.dof)) {
            std::collections::btree_map::Entry::Occupied(_) => overridden += 1,
            std::collections::btree_map::Entry::Vacant(v) => {
                v.insert(c);
            }
        };
        let mut plates = Vec::new();
        let mut contacts = Vec::new();
        for (k, p) in cfg.plates.iter().enumerate() {
            let nodes = resolve_set(model, &p.nodes).map_err(|e| format!("plate[{k}]: {e}"))?;
            let axis = axis_index(p.axis);
            let motion = if p.velocity == 0.0 {
                Motion::Fixed
            } else {
                Motion::Velocity {
                    v: p.velocity,
                    ramp: p.ramp,
                }
            };
            let owner = Owner::Plate(k);
            if p.mode == PlateMode::Contact {
                // `side` is the specimen's side of the plate; from a label, the z- face lies
                // on a plate below it (side +), the z+ face on a plate above it (side −).
                let side = match p.side {
                    Some('-') => -1.0,
                    Some(_) => 1.0,
                    None if p.nodes.set.ends_with('+') => -1.0,
                    None => 1.0,
                };
                let coords = nodes.iter().map(|&n| model.positions[n as usize][axis]);
                let x0 = if side > 0.0 {
                    coords.fold(f64::INFINITY, f64::min)
                } else {
                    coords.fold(f64::NEG_INFINITY, f64::max)
                };
                contacts.push(ContactDef {
                    plate: k,
                    side,
                    x0,
                    mu_s: p.mu_s,
                    mu_d: p.mu_d,
                    s0: p.s0,
                });
                plates.push(PlateDef {
                    name: p.name.clone(),
                    axis,
                    motion,
                    nodes,
                });
                continue;
            }
            for &n in &nodes {
                add(DofConstraint {
                    node: n,
                    dof: axis as u8,
                    motion,
                    owner,
                });
                if p.mode == PlateMode::Bonded {
                    for d in (0..6).filter(|&d| d != axis) {
                        add(DofConstraint {
                            node: n,
                            dof: d as u8,
                            motion: Motion::Fixed,
                            owner,
                        });
                    }
                }
            }
            if p.mode == PlateMode::Frictionless {
                // Anchor: the node nearest the set's centroid is held in the plane.
                let mut c = [0.0; 3];
                for &n in &nodes {
                    for a in 0..3 {
                        c[a] += model.positions[n as usize][a] / nodes.len() as f64;
                    }
                }
                let d2 = |n: u32| {
                    let p = model.positions[n as usize];
                    (0..3).map(|a| (p[a] - c[a]).powi(2)).sum::<f64>()
                };
                let anchor = *nodes
                    .iter()
                    .min_by(|&&a, &&b| d2(a).total_cmp(&d2(b)).then(a.cmp(&b)))
                    .unwrap();
                for d in (0..3).filter(|&d| d != axis) {
                    add(DofConstraint {
                        node: anchor,
                        dof: d as u8,
                        motion: Motion::Fixed,
                        owner,
                    });
                }
            }
            plates.push(PlateDef {
                name: p.name.clone(),
                axis,
                motion,
                nodes,
            });
        }
        for (k, c) in cfg.constraints.iter().enumerate() {
            let nodes =
                resolve_set(model, &c.nodes).map_err(|e| format!("constraint[{k}]: {e}"))?;
            let motion = match c.kind {
                ConstraintKind::Fixed => Motion::Fixed,
                ConstraintKind::Velocity => Motion::Velocity {
                    v: c.value,
                    ramp: c.ramp,
                },
                ConstraintKind::Displacement => Motion::Displacement {
                    d: c.value,
                    ramp: c.ramp,
                },
            };
            for &n in &nodes {
                for d in &c.dofs {
                    add(DofConstraint {
                        node: n,
                        dof: d.index() as u8,
                        motion,
                        owner: Owner::Constraint(k),
                    });
                }
            }
        }
        Ok(Self {
            dofs: map.into_values().collect(),
            plates,
            contacts,
            overridden,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_integrate_consistently() {
        let m = Motion::Velocity { v: 2.0, ramp: 0.5 };
        assert_eq!(m.velocity(0.25), 1.0);
        assert_eq!(m.velocity(1.0), 2.0);
        assert!((m.displacement(0.5) - 0.5).abs() < 1e-15);
        assert!((m.displacement(1.0) - 1.5).abs() < 1e-15);
        // midpoint rule of the velocity integrates the displacement exactly on the ramp
        let (t, dt) = (0.1, 0.01);
        assert!(
            (m.displacement(t + dt) - m.displacement(t) - dt * m.velocity(t + 0.5 * dt)).abs()
                < 1e-15
        );
        let d = Motion::Displacement { d: 3.0, ramp: 1.0 };
        assert_eq!(d.displacement(0.5), 1.5);
        assert_eq!(d.displacement(2.0), 3.0);
        assert_eq!(d.velocity(2.0), 0.0);
    }
}
