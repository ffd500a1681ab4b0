//! Boundary conditions resolved to DOF constraints: fixed DOFs, prescribed velocities and
//! displacements (with ramps), rigid plates (bonded, frictionless or in contact) and rigid
//! rollers in contact.

use std::collections::BTreeMap;

use crate::config::{ConstraintKind, NodeSet, PlateMode, Roller, RollerSupport, RunConfig};
use crate::model::Model;
use ldpm_formats::vec3::{cross, dot};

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
    /// The motion of a rigid body (plate, roller) given its velocity and ramp: fixed when
    /// the velocity is 0.
    pub fn of_body(v: f64, ramp: f64) -> Self {
        if v == 0.0 {
            Motion::Fixed
        } else {
            Motion::Velocity { v, ramp }
        }
    }

    /// The largest speed of the motion, mm/s (a displacement over a zero ramp: infinite).
    pub fn top_speed(&self) -> f64 {
        match *self {
            Motion::Fixed => 0.0,
            Motion::Velocity { v, .. } => v.abs(),
            Motion::Displacement { d, ramp } => {
                if ramp > 0.0 {
                    d.abs() / ramp
                } else if d == 0.0 {
                    0.0
                } else {
                    f64::INFINITY
                }
            }
        }
    }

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

    /// The velocity that carries the DOF from `from` at t to the prescribed displacement at
    /// t + Δt: (d(t + Δt) − from)/Δt. The central-difference update then lands every step
    /// on the motion's own displacement — also across the end of a ramp, where the velocity
    /// at the mid-step (the old rule) overshot a displacement ramp by up to Δt·d/ramp.
    pub fn velocity_to(&self, from: f64, t: f64, dt: f64) -> f64 {
        match self {
            Motion::Fixed => -from / dt,
            _ => (self.displacement(t + dt) - from) / dt,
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
    /// Nodes held (internal); for a contact body, the nodes it may touch.
    pub nodes: Vec<u32>,
    /// Where the body bears on the specimen at the start, as a box `[min, max]` (mm): the
    /// bounding box of a plate's nodes, the contact line of a seated roller. The pre-peak
    /// dissipation split measures its contact zones from it.
    pub footprint: [[f64; 3]; 2],
}

/// The shape of a contact body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactShape {
    /// A plane normal to the body's axis of motion.
    Plane,
    /// A circular cylinder whose axis is normal to the axis of motion.
    Roller {
        /// A point of the roller's axis at t = 0 (after seating), mm.
        center: [f64; 3],
        /// The roller's axis 0..3.
        axis: usize,
        /// Radius, mm.
        radius: f64,
        /// A node in contact does not slip across the roller's axis.
        pinned: bool,
    },
}

/// A contact plate: unilateral, frictional (§13.3).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactDef {
    /// Index of the plate in [`Constraints::plates`].
    pub plate: usize,
    /// Plane or roller.
    pub shape: ContactShape,
    /// +1 when the specimen lies on the + side of the plate along its axis, −1 otherwise;
    /// the plate pushes along `side` × axis.
    pub side: f64,
    /// Initial position along the axis of motion, mm (a roller: its axis's).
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
    /// How far each roller was moved to seat it (mm, along its direction; config order).
    pub roller_seating: Vec<f64>,
}

/// Index 0..3 of an axis named `x`, `y` or `z` (validated by the config).
pub(crate) fn axis_index(c: char) -> usize {
    match c {
        'x' => 0,
        'y' => 1,
        _ => 2,
    }
}

/// The bounding box of some nodes.
fn bbox_of(model: &Model, nodes: &[u32]) -> [[f64; 3]; 2] {
    let mut b = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
    for &n in nodes {
        let p = model.positions[n as usize];
        for a in 0..3 {
            b[0][a] = b[0][a].min(p[a]);
            b[1][a] = b[1][a].max(p[a]);
        }
    }
    b
}

/// A roller resolved on the model: its candidate nodes (within radius + reach of its axis)
/// and its seated position (moved along its direction of motion until it touches the first
/// of them). Returns the plate and contact definitions and the seating shift (mm).
fn resolve_roller(
    model: &Model,
    k: usize,
    r: &Roller,
    plate: usize,
) -> Result<(PlateDef, ContactDef, f64), String> {
    let name = |e: String| format!("roller[{k}] '{}': {e}", r.name);
    let (a, d) = (axis_index(r.axis), axis_index(r.direction));
    let w = 3 - a - d;
    let set = NodeSet {
        set: r.set.clone(),
        within: None,
    };
    let reach = r.radius + r.reach();
    let nodes: Vec<u32> = resolve_set(model, &set)
        .map_err(name)?
        .into_iter()
        .filter(|&n| {
            let p = model.positions[n as usize];
            (p[d] - r.center[d]).hypot(p[w] - r.center[w]) <= reach
        })
        .collect();
    if nodes.is_empty() {
        return Err(name(format!(
            "no node of set '{}' lies within radius + reach = {reach} mm of its axis; move `center` next to the face it bears on or raise `reach`",
            r.set
        )));
    }
    // The specimen's side of the roller along the direction of motion, and the shift at
    // which each node would touch: (p_d − s)² + p_w² = R² on the near branch.
    let mean_d = nodes
        .iter()
        .map(|&n| model.positions[n as usize][d] - r.center[d])
        .sum::<f64>()
        / nodes.len() as f64;
    let side = if mean_d >= 0.0 { 1.0 } else { -1.0 };
    let shift = nodes
        .iter()
        .filter_map(|&n| {
            let p = model.positions[n as usize];
            let (pd, pw) = (p[d] - r.center[d], p[w] - r.center[w]);
            (pw.abs() <= r.radius).then(|| side * (pd - side * (r.radius * r.radius - pw * pw).sqrt()))
        })
        .reduce(f64::min)
        .map(|s| side * s)
        .ok_or_else(|| {
            name(format!(
                "none of its {} candidate nodes lies within its radius across its motion; move `center`",
                nodes.len()
            ))
        })?;
    let mut center = r.center;
    center[d] += shift;
    // The contact line: the roller's generatrix facing the specimen, over the candidates'
    // extent along its axis.
    let span = bbox_of(model, &nodes);
    let mut line = [center, center];
    line[0][d] += side * r.radius;
    line[1][d] += side * r.radius;
    line[0][a] = span[0][a];
    line[1][a] = span[1][a];
    let motion = Motion::of_body(r.velocity, r.ramp);
    let contact = ContactDef {
        plate,
        shape: ContactShape::Roller {
            center,
            axis: a,
            radius: r.radius,
            pinned: r.support == RollerSupport::Pinned,
        },
        side,
        x0: center[d],
        mu_s: r.mu_s,
        mu_d: r.mu_d,
        s0: r.s0,
    };
    let def = PlateDef {
        name: r.name.clone(),
        axis: d,
        motion,
        nodes,
        footprint: line,
    };
    Ok((def, contact, shift))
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
            roller_seating: Vec::new(),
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
            let motion = Motion::of_body(p.velocity, p.ramp);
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
                    shape: ContactShape::Plane,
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
                    footprint: bbox_of(model, &nodes),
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
                footprint: bbox_of(model, &nodes),
                nodes,
            });
        }
        let mut roller_seating = Vec::new();
        for (k, r) in cfg.rollers.iter().enumerate() {
            let (def, contact, shift) = resolve_roller(model, k, r, plates.len())?;
            plates.push(def);
            contacts.push(contact);
            roller_seating.push(shift);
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
            roller_seating,
        })
    }
}

/// One step of every contact body (`ldpm-reference.md` §13.3), after the free update of the
/// velocities: each node whose predicted gap to a plate or roller closes within the step lands
/// on it at t + Δt (no adhesion), and its tangential velocity is stopped where the friction
/// cone allows. Sets each body's reaction and contact count, adds the bodies' work to `ext`
/// and the energy lost at the contacts to `s.energy.friction` (in node order, so the sums are
/// those of the step's own loop they came from).
pub(crate) fn contact_step<H>(
    model: &Model,
    cons: &Constraints,
    s: &mut crate::solver::State<H>,
    v_old: &[[f64; 6]],
    dt: f64,
    ext: &mut f64,
) {
    if s.slip.len() != cons.contacts.len() {
        s.size_contacts(cons);
    }
    for (ci, c) in cons.contacts.iter().enumerate() {
        let def = &cons.plates[c.plate];
        let a = def.axis;
        let d_n = def.motion.displacement(s.t);
        let vp = def.motion.velocity_to(d_n, s.t, dt);
        let xp = c.x0 + d_n;
        let io = ContactIo {
            model,
            c,
            nodes: &def.nodes,
            u: &s.u,
            v_old,
            v: &mut s.v,
            slip: &mut s.slip[ci],
            ext: &mut *ext,
            friction: &mut s.energy.friction,
        };
        let (reaction, count) = match c.shape {
            ContactShape::Roller {
                center,
                axis,
                radius,
                pinned,
            } => {
                let mut cen = center;
                cen[a] = xp;
                RollerStep {
                    center: cen,
                    axis,
                    radius,
                    pinned,
                    dir: a,
                    vp,
                    dt,
                }
                .apply(io)
            }
            ContactShape::Plane => PlaneStep {
                axis: a,
                x: xp,
                vp,
                dt,
            }
            .apply(io),
        };
        s.plates[c.plate].reaction = reaction;
        s.in_contact[ci] = count;
    }
}

/// What one contact body's step reads and updates: the nodes it may touch with their
/// displacements and velocities (before and after the free update), their cumulative slips,
/// and the run's external work and contact dissipation, to which it adds.
struct ContactIo<'a> {
    model: &'a Model,
    c: &'a ContactDef,
    nodes: &'a [u32],
    u: &'a [[f64; 6]],
    v_old: &'a [[f64; 6]],
    v: &'a mut [[f64; 6]],
    slip: &'a mut [f64],
    ext: &'a mut f64,
    friction: &'a mut f64,
}

/// One step of a rigid plate's contact: the plane normal to `axis` at `x`, moving at `vp`.
struct PlaneStep {
    axis: usize,
    x: f64,
    vp: f64,
    dt: f64,
}

impl PlaneStep {
    /// Updates the velocities of the nodes in contact; returns the force on the specimen
    /// and the nodes in contact, adding the plate's work and the energy dissipated at the
    /// contact node by node.
    fn apply(&self, io: ContactIo) -> ([f64; 3], u32) {
        let ContactIo {
            model,
            c,
            nodes,
            u,
            v_old,
            v,
            slip,
            ext,
            friction,
        } = io;
        let (a, xp, vp, dt) = (self.axis, self.x, self.vp, self.dt);
        let mut reaction = [0.0; 3];
        let mut count = 0u32;
        for (k, &node) in nodes.iter().enumerate() {
            let i = node as usize;
            let m = model.mass[i][0];
            let vo = [v_old[i][0], v_old[i][1], v_old[i][2]];
            let vs = [v[i][0], v[i][1], v[i][2]];
            let gap = c.side * (model.positions[i][a] + u[i][a] - xp);
            let rel = c.side * (vs[a] - vp);
            if gap + dt * rel >= 0.0 {
                continue;
            }
            count += 1;
            // Normal: land on the plate at t + Δt; no adhesion (λ ≥ 0 by construction).
            // (target − rel = −(gap + Δt·rel)/Δt > 0, so λ > 0.)
            let target = -gap / dt;
            let lambda = m * (target - rel) / dt;
            let mut vn = vs;
            vn[a] = vp + c.side * target;
            // Tangential: stick if the needed force is inside the friction cone.
            let t1 = (a + 1) % 3;
            let t2 = (a + 2) % 3;
            let fs = [-m * vs[t1] / dt, -m * vs[t2] / dt];
            let fs_norm = (fs[0] * fs[0] + fs[1] * fs[1]).sqrt();
            let cap = c.mu(slip[k]) * lambda;
            let ft = if fs_norm <= cap {
                fs
            } else {
                [cap * fs[0] / fs_norm, cap * fs[1] / fs_norm]
            };
            vn[t1] = vs[t1] + dt * ft[0] / m;
            vn[t2] = vs[t2] + dt * ft[1] / m;
            slip[k] += dt * (vn[t1] * vn[t1] + vn[t2] * vn[t2]).sqrt();
            let mut f = [0.0; 3];
            f[a] = c.side * lambda;
            f[t1] = ft[0];
            f[t2] = ft[1];
            // Work of the plate (moving along its axis) and work done on the specimen;
            // their difference is dissipated at the contact.
            let w_plate = f[a] * vp * dt;
            let w_spec: f64 = (0..3).map(|d| f[d] * 0.5 * (vo[d] + vn[d]) * dt).sum();
            *ext += w_plate;
            *friction += w_plate - w_spec;
            v[i][..3].copy_from_slice(&vn);
            for d in 0..3 {
                reaction[d] += f[d];
            }
        }
        (reaction, count)
    }
}

/// One step of a rigid roller's contact (the roller analogue of the plate loop in
/// [`Solver::step`], `ldpm-reference.md` §13.3 with a curved surface): each candidate node
/// whose predicted gap to the cylinder closes within the step lands on it at t + Δt along
/// the radial normal n (no adhesion); the tangential velocity relative to the roller is
/// stopped when the friction cone allows (or always across the axis for a pinned roller).
struct RollerStep {
    /// Axis point at t_n, mm.
    center: [f64; 3],
    /// The roller's axis 0..3.
    axis: usize,
    radius: f64,
    pinned: bool,
    /// Axis of motion 0..3 and velocity along it over the step.
    dir: usize,
    vp: f64,
    dt: f64,
}

impl RollerStep {
    /// Updates the velocities of the nodes in contact; returns the force on the specimen
    /// and the nodes in contact, adding the roller's work and the energy dissipated at the
    /// contact (each summed over the nodes first).
    fn apply(&self, io: ContactIo) -> ([f64; 3], u32) {
        let ContactIo {
            model,
            c,
            nodes,
            u,
            v_old,
            v,
            slip,
            ext: ext_total,
            friction: friction_total,
        } = io;
        let dt = self.dt;
        let mut vr = [0.0; 3];
        vr[self.dir] = self.vp;
        let mut ea = [0.0; 3];
        ea[self.axis] = 1.0;
        let (mut reaction, mut count, mut ext, mut fric) = ([0.0; 3], 0u32, 0.0, 0.0);
        for (k, &node) in nodes.iter().enumerate() {
            let i = node as usize;
            let m = model.mass[i][0];
            let mut r = [0.0; 3];
            for d in 0..3 {
                r[d] = model.positions[i][d] + u[i][d] - self.center[d];
            }
            r[self.axis] = 0.0;
            let dist = dot(r, r).sqrt();
            if dist == 0.0 {
                continue;
            }
            let n = [r[0] / dist, r[1] / dist, r[2] / dist];
            let gap = dist - self.radius;
            let vs = [v[i][0], v[i][1], v[i][2]];
            let rel = dot(n, [vs[0] - vr[0], vs[1] - vr[1], vs[2] - vr[2]]);
            if gap + dt * rel >= 0.0 {
                continue;
            }
            count += 1;
            let target = -gap / dt;
            let lambda = m * (target - rel) / dt;
            let mut vn = [0.0; 3];
            for d in 0..3 {
                vn[d] = vs[d] + (target - rel) * n[d];
            }
            // Tangential velocity relative to the roller, in the frame (t1 = e_a × n, e_a).
            let t1 = cross(ea, n);
            let vrel = [vn[0] - vr[0], vn[1] - vr[1], vn[2] - vr[2]];
            let fs = [-m * dot(vrel, t1) / dt, -m * dot(vrel, ea) / dt];
            let cap = c.mu(slip[k]) * lambda;
            let ft = if self.pinned {
                [fs[0], fs[1].clamp(-cap, cap)]
            } else {
                let norm = fs[0].hypot(fs[1]);
                if norm <= cap {
                    fs
                } else {
                    [cap * fs[0] / norm, cap * fs[1] / norm]
                }
            };
            for d in 0..3 {
                vn[d] += dt * (ft[0] * t1[d] + ft[1] * ea[d]) / m;
            }
            let vt = [
                dot([vn[0] - vr[0], vn[1] - vr[1], vn[2] - vr[2]], t1),
                vn[self.axis] - vr[self.axis],
            ];
            slip[k] += dt * vt[0].hypot(vt[1]);
            let mut f = [0.0; 3];
            for d in 0..3 {
                f[d] = lambda * n[d] + ft[0] * t1[d] + ft[1] * ea[d];
            }
            let w_body = f[self.dir] * self.vp * dt;
            let w_spec: f64 = (0..3)
                .map(|d| f[d] * 0.5 * (v_old[i][d] + vn[d]) * dt)
                .sum();
            ext += w_body;
            fric += w_body - w_spec;
            v[i][..3].copy_from_slice(&vn);
            for d in 0..3 {
                reaction[d] += f[d];
            }
        }
        *ext_total += ext;
        *friction_total += fric;
        (reaction, count)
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

    #[test]
    fn a_displacement_ramp_ending_inside_a_step_lands_on_its_target() {
        // 2e-3 mm over 2e-3 s with a step that does not divide the ramp: the mid-step
        // velocity of the old rule gave 2.000373e-3 mm.
        let m = Motion::Displacement {
            d: 2e-3,
            ramp: 2e-3,
        };
        let dt = 3.73e-7;
        let (mut u, mut t, mut old) = (0.0f64, 0.0f64, 0.0f64);
        while t < 3e-3 {
            u += dt * m.velocity_to(u, t, dt);
            old += dt * m.velocity(t + 0.5 * dt);
            t += dt;
            assert!(u <= 2e-3 * (1.0 + 1e-12), "overshoot {u:e} at t = {t:e}");
        }
        assert!((u - 2e-3).abs() < 1e-15, "{u:e}");
        assert!(old > 2e-3 * (1.0 + 1e-5), "the old rule overshot: {old:e}");
        // A velocity motion follows its displacement across the end of its ramp.
        let v = Motion::Velocity { v: 2.0, ramp: 1e-3 };
        let (mut u, mut t) = (0.0f64, 0.0f64);
        for _ in 0..10_000 {
            u += dt * v.velocity_to(u, t, dt);
            t += dt;
        }
        assert!(
            (u - v.displacement(t)).abs() < 1e-12,
            "{u:e} vs {:e}",
            v.displacement(t)
        );
        // A fixed DOF is pulled back to zero.
        assert_eq!(Motion::Fixed.velocity_to(0.0, 1.0, dt), 0.0);
    }
}
