//! The explicit solver: facet strains → stresses → internal forces → central-difference
//! (leapfrog) update, with constraints, damping and energy bookkeeping.
//!
//! One step from `(u_n, v_{n−½})`:
//! 1. `update_facets`: one parallel pass over the tets; for each tet its volumetric strain,
//!    then the strains, stresses, forces and work increments of its 12 facets (contiguous in
//!    memory), whose forces and moments are summed into one 4-node force record per tet;
//! 2. `assemble_internal_forces`: a gather over each node's tet list (fixed order, so the
//!    sum is identical for any thread count). Summing per tet first moves 16 bytes per facet
//!    through memory instead of 72 and lets the volumetric strain live in a register
//!    (docs/BENCHMARK-RECORDS.md);
//! 3. `integrate_central_difference`: v_{n+½} = v_{n−½} + Δt M⁻¹(f_int − c M v_{n−½}),
//!    then the constrained DOFs are overwritten with their prescribed velocity and their
//!    reactions recorded, and u_{n+1} = u_n + Δt v_{n+½}.
//!
//! Energies at t_n: internal work W_int = Σ_f Aℓ ∫σ·dε (trapezoid per step), kinetic energy
//! ½ Σ v_{n−½}·M v_{n+½} (the leapfrog invariant: for a linear system it is conserved exactly
//! with W_int), external work of the constraint reactions and the damping loss.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::bc::{Constraints, Owner};
use crate::law::lanes::Isa;
use crate::law::{self, FacetInput, FacetLaw};
use crate::model::Model;
use ldpm_formats::tessellation::FACETS_PER_TET;
use ldpm_formats::vec3::{cross, dot};

/// Tets handed to one rayon task (fixed: reductions run over these blocks in order).
pub const TET_BLOCK: usize = 192;
/// Facets handed to one rayon task (the facets of [`TET_BLOCK`] tets).
pub const FACET_BLOCK: usize = TET_BLOCK * FACETS_PER_TET;
/// Nodes handed to one rayon task.
pub const NODE_BLOCK: usize = 1024;

/// Energies, N·mm.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Energies {
    /// Kinetic energy.
    pub kinetic: f64,
    /// Internal work of the facets (elastic energy plus dissipation).
    pub internal: f64,
    /// Work of the constraint reactions (plates, prescribed DOFs).
    pub external: f64,
    /// Energy removed by damping.
    pub damping: f64,
    /// Energy dissipated by friction (and impacts) at contact plates.
    pub friction: f64,
}

impl Energies {
    /// W_ext − (E_kin + W_int + W_damp + D_fric), N·mm.
    pub fn discrepancy(&self) -> f64 {
        self.external - (self.kinetic + self.internal + self.damping + self.friction)
    }

    /// |W_ext − (E_kin + W_int + W_damp + D_fric)| / max(scale, 1e-30).
    pub fn balance_error(&self) -> f64 {
        let stored = self.external - self.discrepancy();
        let scale = self.external.abs().max(stored.abs()).max(1e-30);
        self.discrepancy().abs() / scale
    }
}

/// The state of one rigid plate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PlateState {
    /// Displacement along its axis, mm.
    pub displacement: f64,
    /// Velocity along its axis, mm/s.
    pub velocity: f64,
    /// Force the plate exerts on the specimen, N (x, y, z).
    pub reaction: [f64; 3],
}

/// The evolving state of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State<H> {
    /// Steps done.
    pub step: u64,
    /// Time, s.
    pub t: f64,
    /// Node DOFs (u, θ), internal order.
    pub u: Vec<[f64; 6]>,
    /// Half-step velocities v_{n−½}.
    pub v: Vec<[f64; 6]>,
    /// Facet strains (ε_N, ε_M, ε_L).
    pub eps: Vec<[f64; 3]>,
    /// Facet stresses (σ_N, σ_M, σ_L), MPa.
    pub sigma: Vec<[f64; 3]>,
    /// Facet history of the law.
    pub history: Vec<H>,
    /// Energies at t.
    pub energy: Energies,
    /// Energy at the start (kinetic + internal), for the blow-up check.
    pub energy0: f64,
    /// Plates.
    pub plates: Vec<PlateState>,
    /// Accumulated slip of every node of every contact plate, mm.
    pub slip: Vec<Vec<f64>>,
    /// Nodes in contact at the last step, per contact plate.
    pub in_contact: Vec<u32>,
}

impl<H: Copy + Default> State<H> {
    /// The state at rest.
    pub fn new(model: &Model, plates: usize) -> Self {
        let (n, f) = (model.node_count(), model.facet_count());
        Self {
            step: 0,
            t: 0.0,
            u: vec![[0.0; 6]; n],
            v: vec![[0.0; 6]; n],
            eps: vec![[0.0; 3]; f],
            sigma: vec![[0.0; 3]; f],
            history: vec![H::default(); f],
            energy: Energies::default(),
            energy0: 0.0,
            plates: vec![PlateState::default(); plates],
            slip: Vec::new(),
            in_contact: Vec::new(),
        }
    }

    /// A state at rest sized for the constraints (contact slip arrays included).
    pub fn for_constraints(model: &Model, cons: &Constraints) -> Self {
        let mut s = Self::new(model, cons.plates.len());
        s.size_contacts(cons);
        s
    }
}

impl<H> State<H> {
    /// Zero slip and contact counts, one per contact body and node it may touch.
    pub fn size_contacts(&mut self, cons: &Constraints) {
        self.slip = cons
            .contacts
            .iter()
            .map(|c| vec![0.0; cons.plates[c.plate].nodes.len()])
            .collect();
        self.in_contact = vec![0; cons.contacts.len()];
    }
}

/// Why a step failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The state is no longer finite, or the energy grew far beyond what was put in.
    #[error(
        "unstable time step: at step {step} (t = {t:.6e} s) {what}; reduce dt (the stable estimate is {dt_stable:.4e} s)"
    )]
    Unstable {
        /// Step.
        step: u64,
        /// Time.
        t: f64,
        /// What was seen.
        what: String,
        /// The stable estimate.
        dt_stable: f64,
    },
}

/// Stable time-step estimates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StableStep {
    /// Rigorous Gershgorin bound on λ_max(M⁻¹K): Δt_G = 2/√λ_G, s.
    pub gershgorin: f64,
    /// Power-iteration estimate of the true critical step of the assembled elastic system,
    /// 2/√λ_max, s (λ_max estimated from below, so this is an upper estimate).
    pub power_iteration: f64,
}

/// Solver scratch (no state): per-tet and per-node forces.
#[derive(Debug)]
pub struct Solver {
    /// Forces and moments of each tet's facets on its four nodes (tet vertex order).
    tet_force: Vec<[[f64; 6]; 4]>,
    node_force: Vec<[f64; 6]>,
    v_old: Vec<[f64; 6]>,
    /// Reaction of each constrained DOF at the last step.
    pub reactions: Vec<f64>,
    /// Mass-proportional damping c, 1/s.
    pub damping: f64,
    /// Time step, s.
    pub dt: f64,
    /// Stable estimate used in messages.
    pub dt_stable: f64,
    /// How the facet pass is evaluated.
    pub kernel: Kernel,
}

/// Facet strains (ε_N, ε_M, ε_L) from the node DOFs: the rigid-body displacement jump at
/// the facet centroid over the edge length (`ldpm-reference.md` §6.1–6.2).
#[inline]
pub fn facet_strain(g: &crate::model::FacetGeom, qi: &[f64; 6], qj: &[f64; 6]) -> [f64; 3] {
    let ti = cross([qi[3], qi[4], qi[5]], g.ci);
    let tj = cross([qj[3], qj[4], qj[5]], g.cj());
    let jump = [
        qj[0] + tj[0] - qi[0] - ti[0],
        qj[1] + tj[1] - qi[1] - ti[1],
        qj[2] + tj[2] - qi[2] - ti[2],
    ];
    let inv = 1.0 / g.length;
    [
        dot(g.n, jump) * inv,
        dot(g.m, jump) * inv,
        dot(g.l(), jump) * inv,
    ]
}

/// How the facet pass is evaluated. Every kernel gives the same numbers bit for bit
/// (tested), so the choice is one of speed, like the thread count, and not part of a run's
/// physics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kernel {
    /// One facet at a time ([`FacetLaw::stress`]), compiled for the target's baseline.
    Scalar,
    /// The fastest measured: the law on AVX2's four lanes of facets
    /// ([`FacetLaw::stress_block`], `law::lanes`) where the CPU has it (detected at run
    /// time), also where it has AVX-512 (whose eight lanes took 1.02–1.04× the time over the
    /// seed cube's run to its peak, docs/BENCHMARK-RECORDS.md); the scalar kernel on a CPU
    /// without AVX2 (the portable lanes are slower than the scalar law there) and for a law
    /// with no lanes of its own (the elastic law).
    #[default]
    Vector,
    /// The vector kernel on AVX2's four lanes (the same as `Vector`); the scalar kernel
    /// without AVX2.
    Avx2,
    /// The vector kernel on AVX-512's eight lanes (a tet's 12 facets as 8 + 4); where the
    /// CPU lacks AVX-512F, the widest it has.
    Avx512,
}

impl Kernel {
    /// Every kernel, the default first.
    pub const ALL: [Kernel; 4] = [Kernel::Vector, Kernel::Scalar, Kernel::Avx2, Kernel::Avx512];

    /// Its command-line name (as serde spells it).
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Vector => "vector",
            Kernel::Scalar => "scalar",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
        }
    }

    /// From a command-line name ([`Kernel::name`]).
    pub fn parse(name: &str) -> Option<Kernel> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The lanes the law `L` runs on on this CPU (`Baseline`: the scalar kernel, also for a
    /// law with no lanes, [`FacetLaw::HAS_LANES`]).
    pub fn isa<L: FacetLaw>(self) -> Isa {
        match self {
            _ if !L::HAS_LANES => Isa::Baseline,
            Kernel::Scalar => Isa::Baseline,
            Kernel::Vector | Kernel::Avx2 => Isa::Avx2.on_this_cpu(),
            Kernel::Avx512 => Isa::Avx512.on_this_cpu(),
        }
    }

    /// What runs for the law `L` on this CPU, as `summary.json` records it: `vector/avx512`,
    /// `vector/avx2`, or `scalar/baseline` (also for a vector kernel on a CPU without AVX2,
    /// where the portable lanes are slower than the scalar law, and for a law with no lanes).
    pub fn on_this_cpu<L: FacetLaw>(self) -> &'static str {
        match self.isa::<L>() {
            Isa::Avx512 => "vector/avx512",
            Isa::Avx2 => "vector/avx2",
            Isa::Baseline => "scalar/baseline",
        }
    }
}

/// One rayon task of the facet pass: [`TET_BLOCK`] tets and their facets.
struct Block<'a, L: FacetLaw> {
    model: &'a Model,
    law: &'a L,
    u: &'a [[f64; 6]],
    dt: f64,
    first_tet: usize,
    eps: &'a mut [[f64; 3]],
    sig: &'a mut [[f64; 3]],
    hist: &'a mut [L::History],
    tforce: &'a mut [[[f64; 6]; 4]],
}

impl<L: FacetLaw> Block<'_, L> {
    /// Each tet: its volumetric strain, its 12 facets' strains, their stresses (one facet at
    /// a time for [`Isa::Baseline`], else the 12 through [`FacetLaw::stress_block`] on the
    /// lanes of `isa`), then their forces and moments summed into the tet's force record and
    /// their work increments, in facet order either way (so the sums are the same). The pass
    /// itself is
    /// compiled for the baseline and only the law for the lanes' instruction set
    /// ([`law::stress_block_on`], once per tet): the strains and forces compiled for AVX2
    /// took 1.1× the time (docs/BENCHMARK-RECORDS.md).
    fn run(self, isa: Isa) -> f64 {
        let Block {
            model,
            law,
            u,
            dt,
            first_tet,
            eps,
            sig,
            hist,
            tforce,
        } = self;
        let mut w = 0.0;
        for (lt, tf) in tforce.iter_mut().enumerate() {
            let t = first_tet + lt;
            let q = model.tets[t];
            // Volumetric strain (V − V₀)/(3V₀) of the tet.
            let eps_v = if L::USES_VOLUMETRIC_STRAIN {
                let v0 = model.tet_volume0[t];
                if v0 > 1e-10 {
                    (model.tet_volume_displaced(t, u) - v0) / (3.0 * v0)
                } else {
                    0.0
                }
            } else {
                0.0
            };
            let k0 = lt * FACETS_PER_TET;
            // the tet slots of each facet's two nodes (read once, used for strains and forces)
            let slots: [(usize, usize); FACETS_PER_TET] = std::array::from_fn(|kf| {
                let s = model.facet_slots[t * FACETS_PER_TET + kf];
                ((s & 3) as usize, (s >> 2 & 3) as usize)
            });
            let input = |kf: usize| {
                let (k, f) = (k0 + kf, t * FACETS_PER_TET + kf);
                let g = &model.facet_geom[f];
                let (si, sj) = slots[kf];
                FacetInput {
                    facet: f,
                    eps: facet_strain(g, &u[q[si] as usize], &u[q[sj] as usize]),
                    eps_old: eps[k],
                    sigma_old: sig[k],
                    eps_v,
                    length: g.length,
                    dt,
                }
            };
            let inputs: [FacetInput; FACETS_PER_TET] = std::array::from_fn(input);
            let mut stresses = [[0.0f64; 3]; FACETS_PER_TET];
            let h = &mut hist[k0..k0 + FACETS_PER_TET];
            if isa != Isa::Baseline {
                law::stress_block_on(isa, law, &inputs, h, &mut stresses);
            } else {
                for ((i, hk), o) in inputs.iter().zip(h).zip(&mut stresses) {
                    *o = law.stress(i, hk);
                }
            }
            let mut acc = [[0.0f64; 6]; 4];
            for (kf, (input, sn)) in inputs.iter().zip(stresses).enumerate() {
                let (k, f) = (k0 + kf, input.facet);
                let g = &model.facet_geom[f];
                let (si, sj) = slots[kf];
                let e = input.eps;
                let so = sig[k];
                let eo = eps[k];
                w += g.area
                    * g.length
                    * 0.5
                    * ((so[0] + sn[0]) * (e[0] - eo[0])
                        + (so[1] + sn[1]) * (e[1] - eo[1])
                        + (so[2] + sn[2]) * (e[2] - eo[2]));
                eps[k] = e;
                sig[k] = sn;
                // F = A(σ_N n + σ_M m + σ_L l): force on I, moment c_I × F; −F and
                // −c_J × F on J.
                let gl = g.l();
                let fv = [
                    g.area * (sn[0] * g.n[0] + sn[1] * g.m[0] + sn[2] * gl[0]),
                    g.area * (sn[0] * g.n[1] + sn[1] * g.m[1] + sn[2] * gl[1]),
                    g.area * (sn[0] * g.n[2] + sn[1] * g.m[2] + sn[2] * gl[2]),
                ];
                let mi = cross(g.ci, fv);
                let mj = cross(g.cj(), fv);
                for d in 0..3 {
                    acc[si][d] += fv[d];
                    acc[si][3 + d] += mi[d];
                    acc[sj][d] -= fv[d];
                    acc[sj][3 + d] -= mj[d];
                }
            }
            *tf = acc;
        }
        w
    }
}

impl Solver {
    /// Scratch for a model and its constraints.
    pub fn new(model: &Model, constraints: &Constraints, dt: f64, damping: f64) -> Self {
        Self {
            tet_force: vec![[[0.0; 6]; 4]; model.tets.len()],
            node_force: vec![[0.0; 6]; model.node_count()],
            v_old: vec![[0.0; 6]; model.node_count()],
            reactions: vec![0.0; constraints.dofs.len()],
            damping,
            dt,
            dt_stable: dt,
            kernel: Kernel::default(),
        }
    }

    /// Internal forces of the facets on the nodes at the state's `u` (after
    /// [`step`](Self::step), those of `u_n`).
    pub fn node_forces(&self) -> &[[f64; 6]] {
        &self.node_force
    }

    /// Strains, stresses, per-tet forces and the internal-work increment at `u`; returns
    /// ΔW_int.
    fn update_facets<L: FacetLaw>(
        &mut self,
        model: &Model,
        law: &L,
        s: &mut State<L::History>,
    ) -> f64 {
        let u = &s.u;
        let dt = self.dt;
        let isa = self.kernel.isa::<L>();
        let work: Vec<f64> = s
            .eps
            .par_chunks_mut(FACET_BLOCK)
            .zip(s.sigma.par_chunks_mut(FACET_BLOCK))
            .zip(s.history.par_chunks_mut(FACET_BLOCK))
            .zip(self.tet_force.par_chunks_mut(TET_BLOCK))
            .enumerate()
            .map(|(b, (((eps, sig), hist), tforce))| {
                let block = Block {
                    model,
                    law,
                    u,
                    dt,
                    first_tet: b * TET_BLOCK,
                    eps,
                    sig,
                    hist,
                    tforce,
                };
                block.run(isa)
            })
            .collect();
        work.iter().sum()
    }

    /// Gathers the per-tet forces into node forces (each node's tets in a fixed order).
    fn assemble_internal_forces(&mut self, model: &Model) {
        let tf = &self.tet_force;
        self.node_force
            .par_chunks_mut(NODE_BLOCK)
            .enumerate()
            .for_each(|(b, chunk)| {
                for (k, out) in chunk.iter_mut().enumerate() {
                    let node = b * NODE_BLOCK + k;
                    let mut acc = [0.0; 6];
                    for &e in model.node_tets(node) {
                        let f = &tf[(e >> 2) as usize][(e & 3) as usize];
                        for d in 0..6 {
                            acc[d] += f[d];
                        }
                    }
                    *out = acc;
                }
            });
    }

    /// Computes the internal forces at the state's `u` without advancing (start-up and the
    /// patch tests). Returns the internal-work increment since the stored strains.
    pub fn evaluate<L: FacetLaw>(
        &mut self,
        model: &Model,
        law: &L,
        s: &mut State<L::History>,
    ) -> f64 {
        let dw = self.update_facets(model, law, s);
        self.assemble_internal_forces(model);
        dw
    }

    /// One central-difference step.
    pub fn step<L: FacetLaw>(
        &mut self,
        model: &Model,
        law: &L,
        cons: &Constraints,
        s: &mut State<L::History>,
    ) -> Result<(), StepError> {
        let dt = self.dt;
        let c = self.damping;
        let dw = self.evaluate(model, law, s);
        s.energy.internal += dw;
        // Free update of every DOF, keeping v_{n−½} for the energies.
        self.v_old.copy_from_slice(&s.v);
        let v_old = &self.v_old;
        let nf = &self.node_force;
        s.v.par_chunks_mut(NODE_BLOCK)
            .enumerate()
            .for_each(|(b, chunk)| {
                for (k, v) in chunk.iter_mut().enumerate() {
                    let i = b * NODE_BLOCK + k;
                    let m = &model.mass[i];
                    for d in 0..6 {
                        if m[d] > 0.0 {
                            v[d] += dt * (nf[i][d] / m[d] - c * v[d]);
                        }
                    }
                }
            });
        // Constrained DOFs: the velocity that lands them on their prescribed displacement at
        // t + Δt; reaction = force needed.
        let mut ext = 0.0;
        for p in s.plates.iter_mut() {
            p.reaction = [0.0; 3];
        }
        for (r, dc) in self.reactions.iter_mut().zip(&cons.dofs) {
            let (i, d) = (dc.node as usize, dc.dof as usize);
            let vp = dc.motion.velocity_to(s.u[i][d], s.t, dt);
            let m = model.mass[i][d];
            let vo = v_old[i][d];
            *r = m * (vp - vo) / dt - nf[i][d] + c * m * vo;
            s.v[i][d] = vp;
            ext += *r * 0.5 * (vo + vp) * dt;
            if let Owner::Plate(k) = dc.owner
                && d < 3
            {
                s.plates[k].reaction[d] += *r;
            }
        }
        // Contact bodies (plates and rollers): unilateral, frictional (bc.rs).
        crate::bc::contact_step(model, cons, s, v_old, dt, &mut ext);
        // Positions, kinetic energy (leapfrog invariant) and damping loss.
        let sums: Vec<(f64, f64)> =
            s.u.par_chunks_mut(NODE_BLOCK)
                .zip(s.v.par_chunks(NODE_BLOCK))
                .enumerate()
                .map(|(b, (uc, vc))| {
                    let (mut ke, mut dmp) = (0.0, 0.0);
                    for k in 0..uc.len() {
                        let i = b * NODE_BLOCK + k;
                        let (m, vo, vn) = (&model.mass[i], &v_old[i], &vc[k]);
                        for d in 0..6 {
                            uc[k][d] += dt * vn[d];
                            ke += 0.5 * m[d] * vo[d] * vn[d];
                            dmp += c * m[d] * vo[d] * 0.5 * (vo[d] + vn[d]) * dt;
                        }
                    }
                    (ke, dmp)
                })
                .collect();
        let ke: f64 = sums.iter().map(|x| x.0).sum();
        let dmp: f64 = sums.iter().map(|x| x.1).sum();
        s.energy.kinetic = ke;
        s.energy.damping += dmp;
        s.energy.external += ext;
        for (p, def) in s.plates.iter_mut().zip(&cons.plates) {
            p.velocity = def
                .motion
                .velocity_to(def.motion.displacement(s.t), s.t, dt);
            p.displacement = def.motion.displacement(s.t + dt);
        }
        s.t += dt;
        s.step += 1;
        self.check_stability(s)
    }

    fn check_stability<H>(&self, s: &State<H>) -> Result<(), StepError> {
        let e = &s.energy;
        let stored = e.kinetic.abs() + e.internal;
        let budget_extra = e.friction.abs();
        let unstable = |what: String| {
            Err(StepError::Unstable {
                step: s.step,
                t: s.t,
                what,
                dt_stable: self.dt_stable,
            })
        };
        if !(stored.is_finite() && e.external.is_finite()) {
            return unstable("the state is no longer finite".into());
        }
        let budget = s.energy0 + e.external.abs() + e.damping.abs() + budget_extra;
        if stored > 10.0 * budget && stored > 1e-6 {
            return unstable(format!(
                "the energy grew to {stored:.3e} N·mm, {:.1e} times the work put in",
                stored / budget.max(1e-300)
            ));
        }
        Ok(())
    }

    /// Sets the initial total energy (after initial velocities are set).
    pub fn start<H>(&self, s: &mut State<H>, model: &Model) {
        let mut ke = 0.0;
        for (v, m) in s.v.iter().zip(&model.mass) {
            for d in 0..6 {
                ke += 0.5 * m[d] * v[d] * v[d];
            }
        }
        s.energy0 = ke + s.energy.internal;
    }
}

/// Stable-step estimates for a law's largest stiffnesses (§12.2).
///
/// Gershgorin: for each facet the 12×12 stiffness K_f = (A/ℓ) Σ_k D_k b_k b_kᵀ with
/// b_k = [−e_k, −(c_I × e_k), e_k, c_J × e_k] (e_k = n, m, l; D = E_N, E_T, E_T); row sums
/// of |K_f| are accumulated per DOF; λ_max(M⁻¹K) ≤ max_i Σ_j |K_ij| / M_ii. Power iteration
/// runs 60 matrix-free products with the elastic force routine.
pub fn stable_step<L: FacetLaw>(model: &Model, law: &L) -> StableStep {
    stable_step_with_rows(model, law, &gershgorin_rows(model, law))
}

/// [`stable_step`] with the Gershgorin row sums already computed (they do not depend on the
/// masses, so mass scaling and the step estimate share one pass over the facets).
pub fn stable_step_with_rows<L: FacetLaw>(model: &Model, law: &L, sum: &[[f64; 6]]) -> StableStep {
    let mut lam_g = 0.0f64;
    for (s, m) in sum.iter().zip(&model.mass) {
        for d in 0..6 {
            if m[d] > 0.0 {
                lam_g = lam_g.max(s[d] / m[d]);
            }
        }
    }
    let lam_p = power_iteration(model, law, 60);
    StableStep {
        gershgorin: 2.0 / lam_g.sqrt(),
        power_iteration: if lam_p > 0.0 {
            2.0 / lam_p.sqrt()
        } else {
            f64::INFINITY
        },
    }
}

/// Σ_j |K_ij| of every DOF (the Gershgorin row sums of the assembled stiffness bound).
pub fn gershgorin_rows<L: FacetLaw>(model: &Model, law: &L) -> Vec<[f64; 6]> {
    let n = model.node_count();
    let rows: Vec<[f64; 12]> = (0..model.facet_count())
        .into_par_iter()
        .with_min_len(FACET_BLOCK)
        .map(|f| {
            let g = &model.facet_geom[f];
            let (en, et) = law.max_stiffness(f);
            let mut b = [[0.0; 12]; 3];
            for (k, e) in [g.n, g.m, g.l()].into_iter().enumerate() {
                let ri = cross(g.ci, e);
                let rj = cross(g.cj(), e);
                for a in 0..3 {
                    b[k][a] = -e[a];
                    b[k][3 + a] = -ri[a];
                    b[k][6 + a] = e[a];
                    b[k][9 + a] = rj[a];
                }
            }
            let d = [en, et, et];
            let s = g.area / g.length;
            let mut row = [0.0; 12];
            for i in 0..12 {
                let mut acc = 0.0;
                for j in 0..12 {
                    let kij: f64 = (0..3).map(|k| d[k] * b[k][i] * b[k][j]).sum();
                    acc += kij.abs();
                }
                row[i] = s * acc;
            }
            row
        })
        .collect();
    let mut sum = vec![[0.0f64; 6]; n];
    for (f, r) in rows.iter().enumerate() {
        let [i, j] = model.facet_nodes[f];
        for d in 0..6 {
            sum[i as usize][d] += r[d];
            sum[j as usize][d] += r[6 + d];
        }
    }
    sum
}

/// Mass scaling (`ldpm-reference.md` §12.3): multiplies every mass by `uniform` (≥ 1), then,
/// when `target_dt` > 0, scales the whole mass of every node (its mass and its rotational
/// inertia by one factor) whose Gershgorin bound would need a step below `target_dt`, by just
/// what that step needs (selective scaling, per node as [LAB] does per tet). Scaling the six
/// DOFs of a node by one factor keeps its rotational-to-translational inertia ratio: scaling
/// each DOF on its own, as a first version did, raised mostly the rotational inertia (whose
/// rows are the tightest), which froze the rotations and raised the peak of the demo cube by
/// 5 % for 0.7 % of added mass (docs/ACCURACY.md, study 2). Returns the added mass as a
/// fraction of the translational mass. `rows` are the [`gershgorin_rows`] of the model.
pub fn scale_masses(model: &mut Model, rows: &[[f64; 6]], uniform: f64, target_dt: f64) -> f64 {
    let m0: f64 = model.mass.iter().map(|m| m[0]).sum();
    for m in model.mass.iter_mut() {
        for v in m.iter_mut() {
            *v *= uniform;
        }
    }
    if target_dt > 0.0 {
        let lam = (2.0 / target_dt).powi(2);
        for (m, r) in model.mass.iter_mut().zip(rows) {
            let f = (0..6)
                .filter(|&d| m[d] > 0.0)
                .map(|d| r[d] / (m[d] * lam))
                .fold(1.0, f64::max);
            if f > 1.0 {
                m.iter_mut().for_each(|v| *v *= f);
            }
        }
    }
    let m1: f64 = model.mass.iter().map(|m| m[0]).sum();
    (m1 - m0) / m0
}

/// λ_max of M⁻¹K for the elastic stiffness, by power iteration on M^{-½}KM^{-½}.
fn power_iteration<L: FacetLaw>(model: &Model, law: &L, iters: usize) -> f64 {
    let (en, et) = law.max_stiffness(0);
    let elastic = crate::law::elastic::Elastic { e_n: en, e_t: et };
    let cons = Constraints::none();
    let mut solver = Solver::new(model, &cons, 1.0, 0.0);
    let mut s: State<()> = State::new(model, 0);
    let n = model.node_count();
    // Deterministic start vector.
    let mut x: Vec<[f64; 6]> = (0..n)
        .map(|i| {
            let mut v = [0.0; 6];
            for d in 0..6 {
                let h = ldpm_formats::seed::splitmix64((i * 6 + d) as u64);
                v[d] = (h >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            }
            v
        })
        .collect();
    let inv_sqrt_m: Vec<[f64; 6]> = model
        .mass
        .iter()
        .map(|m| m.map(|v| if v > 0.0 { 1.0 / v.sqrt() } else { 0.0 }))
        .collect();
    let mut lambda = 0.0;
    for _ in 0..iters {
        let norm = x.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 {
            return 0.0;
        }
        for (u, (xv, w)) in s.u.iter_mut().zip(x.iter().zip(&inv_sqrt_m)) {
            for d in 0..6 {
                u[d] = xv[d] / norm * w[d];
            }
        }
        s.eps.iter_mut().for_each(|e| *e = [0.0; 3]);
        s.sigma.iter_mut().for_each(|e| *e = [0.0; 3]);
        solver.evaluate(model, &elastic, &mut s);
        // y = M^{-½} K M^{-½} x̂ = −M^{-½} f_int
        let mut rayleigh = 0.0;
        for (k, (f, w)) in solver.node_force.iter().zip(&inv_sqrt_m).enumerate() {
            for d in 0..6 {
                let y = -f[d] * w[d];
                rayleigh += y * x[k][d] / norm;
                x[k][d] = y;
            }
        }
        lambda = rayleigh;
    }
    lambda
}
