//! The memory-bandwidth limit beside the solver (issue 19, `bench/ldpm-run.sh`): a STREAM-like
//! triad on this machine, and the solver's step under three laws on one model: the
//! kinematics alone (every array a step moves, no constitutive update), the elastic law and
//! the Cusatis law, with the bytes per facet per step each moves, so that a law's
//! ns/facet/step can be read as a multiple of what memory alone would allow.
//!
//! ```sh
//! cargo run --release -p ldpm-run --example bandwidth -- cube.tess --steps 300 --threads 2 \\
//!     [--config run.toml --material pipelines/configs/materials/seed.toml] \\
//!     [--kernels vector,scalar,avx2,avx512] [--passes 3]
//! ```
//!
//! Prints one JSON object: `triad_gb_s` (best of 10, arrays of 3 × 64 MiB, far above the
//! caches; 24 bytes per element as STREAM counts them) and per law (`kinematics`,
//! `elastic`, `cusatis`; the last only for a Cusatis material) `ns_per_facet_step` with the
//! first of `--kernels` and `by_kernel` with each (best of `--passes` passes of `--steps`
//! steps, the passes of every law and kernel taken in turn so that the VM's drifting speed
//! hits all alike: timed at different moments, the kinematics pass once came out slower
//! than the elastic law's whole step), the bytes a step moves per facet and the bound
//! `bytes / triad bandwidth` in ns.
//!
//! The byte count is a model, a lower bound: each array the step reads or writes is counted
//! once per step (facet records, strains, stresses, history; the per-tet volume and force
//! records; the per-node state, masses, forces and tet lists), the gathers of node DOFs
//! through the tets are taken to hit the cache.

use std::time::Instant;

use ldpm_formats::tessellation::{FACETS_PER_TET, Tessellation};
use ldpm_run::config::RunConfig;
use ldpm_run::law::cusatis::Cusatis;
use ldpm_run::law::elastic::Elastic;
use ldpm_run::law::{FacetInput, FacetLaw};
use ldpm_run::model::FacetGeom;
use ldpm_run::run::Setup;
use ldpm_run::solver::{Kernel, Solver, State};
use rayon::prelude::*;

/// No constitutive update: the stress stays at zero, so a step is its kinematics (strains,
/// forces, assembly, integration) and the memory it moves.
struct Kinematics;

impl FacetLaw for Kinematics {
    type History = ();
    const USES_VOLUMETRIC_STRAIN: bool = false;
    fn name(&self) -> &'static str {
        "kinematics"
    }
    #[inline]
    fn stress(&self, input: &FacetInput, _h: &mut ()) -> [f64; 3] {
        input.sigma_old
    }
    fn max_stiffness(&self, _facet: usize) -> (f64, f64) {
        (60_000.0, 15_000.0)
    }
}

/// Bytes a step moves per facet under law `L`: its history per facet, and the tet volumes
/// when it reads the volumetric strain.
fn bytes_per_facet<L: FacetLaw>(m: &ldpm_run::model::Model) -> f64 {
    let f = m.facet_count() as f64;
    let t = m.tets.len() as f64;
    let n = m.node_count() as f64;
    let facet = std::mem::size_of::<FacetGeom>() + 1 // geometry and node slots, read
        + 2 * (24 + 24 + std::mem::size_of::<L::History>()); // strains, stresses, history: read and written
    let tet = 16 // node ids
        + if L::USES_VOLUMETRIC_STRAIN { 8 } else { 0 }
        + 2 * 4 * 48; // the per-tet force record, written, then read by the assembly
    // u, v read and written; the node forces written and read; the masses read
    let node = 4 * 48 + 2 * 48 + 48 + 4; // and the CSR offset
    (facet as f64 * f + tet as f64 * t + node as f64 * n + 4.0 * m.node_tets.len() as f64) / f
}

/// One law stepping the shared model: its solver and state, for passes of timed steps.
struct Stepper<'a, L: FacetLaw> {
    su: &'a Setup,
    law: L,
    solver: Solver,
    s: State<L::History>,
}

/// A law's timed passes, whatever its history type (so the laws can alternate).
trait Pass {
    /// Wall time of `steps` steps, ns per facet per step.
    fn pass(&mut self, steps: u64) -> f64;
    /// Bytes a step moves per facet under this law ([`bytes_per_facet`]).
    fn bytes_per_facet(&self) -> f64;
    /// What the kernel runs for this law, as summary.json records it.
    fn kernel(&self) -> &'static str;
}

impl<'a, L: FacetLaw> Stepper<'a, L> {
    /// Ready to time: 10 steps taken (the first steps' page faults and ramps are not timed).
    fn new(su: &'a Setup, law: L, kernel: Kernel) -> Self {
        let mut solver = Solver::new(&su.model, &su.constraints, su.dt, su.config.damping.mass);
        solver.kernel = kernel;
        let mut s = State::for_constraints(&su.model, &su.constraints);
        solver.start(&mut s, &su.model);
        let mut me = Self { su, law, solver, s };
        me.pass(10);
        me
    }
}

impl<L: FacetLaw> Pass for Stepper<'_, L> {
    fn pass(&mut self, steps: u64) -> f64 {
        let su = self.su;
        let t0 = Instant::now();
        for _ in 0..steps {
            self.solver
                .step(&su.model, &self.law, &su.constraints, &mut self.s)
                .unwrap();
        }
        t0.elapsed().as_secs_f64() * 1e9 / (steps as f64 * su.model.facet_count() as f64)
    }
    fn bytes_per_facet(&self) -> f64 {
        bytes_per_facet::<L>(&self.su.model)
    }
    fn kernel(&self) -> &'static str {
        self.solver.kernel.on_this_cpu::<L>()
    }
}

fn triad_gb_s(threads: usize) -> f64 {
    let len = 8 << 20; // 8 Mi f64 = 64 MiB per array
    let b = vec![1.0f64; len];
    let c = vec![2.0f64; len];
    let mut a = vec![0.0f64; len];
    let s = 3.0;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut best = f64::INFINITY;
    pool.install(|| {
        for _ in 0..10 {
            let t0 = Instant::now();
            a.par_chunks_mut(1 << 16)
                .zip(b.par_chunks(1 << 16))
                .zip(c.par_chunks(1 << 16))
                .for_each(|((a, b), c)| {
                    for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                        *a = b + s * c;
                    }
                });
            best = best.min(t0.elapsed().as_secs_f64());
        }
    });
    std::hint::black_box(&a);
    24.0 * len as f64 / best / 1e9
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str, default: usize| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .map_or(default, |v| v.parse().expect("a whole number"))
    };
    let Some(path) = args.first().filter(|a| !a.starts_with("--")) else {
        eprintln!("usage: bandwidth CUBE.tess [--steps 300] [--threads N]");
        std::process::exit(2);
    };
    let steps = value("--steps", 300) as u64;
    let threads = value("--threads", 1);
    let tess = ldpm_formats::load::<Tessellation>(path)
        .unwrap_or_else(|e| {
            eprintln!("bandwidth: {e}");
            std::process::exit(2)
        })
        .value;
    // The run config of the bench's throughput rows (--config RUN.toml --material PRESET.toml,
    // merged as the CLI merges them: the same platens, contact and friction), so that the
    // kinematics pass and the law rows step the same model; without them, a cube between a
    // fixed and a moving face.
    let text = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .map(|p| {
                std::fs::read_to_string(p).unwrap_or_else(|e| {
                    eprintln!("bandwidth: {flag} {p}: {e}");
                    std::process::exit(2)
                })
            })
    };
    let cfg = match (text("--config"), text("--material")) {
        (Some(c), Some(m)) => ldpm_run::config::merge_material_preset(&c, &m)
            .and_then(|t| RunConfig::from_toml(&t)),
        (None, None) => RunConfig::from_toml(
            "[material]\nlaw = \"elastic\"\nE0 = 60000.0\nalpha = 0.25\n\n[time]\nt_end = 1.0\n\n\
             [[constraint]]\nset = \"z-\"\ndofs = [\"uz\"]\ntype = \"displacement\"\nvalue = 0.0\n\n\
             [[constraint]]\nset = \"z+\"\ndofs = [\"uz\"]\ntype = \"velocity\"\nvalue = -5.0\nramp = 1e-3\n",
        ),
        _ => {
            eprintln!("bandwidth: give --config and --material together");
            std::process::exit(2)
        }
    }
    .unwrap_or_else(|e| {
        eprintln!("bandwidth: {e}");
        std::process::exit(2)
    });
    // --kernels a,b,...: each law steps with each kernel (one stepper per pair); default the
    // default kernel alone
    let kernels: Vec<Kernel> = args
        .iter()
        .position(|a| a == "--kernels")
        .and_then(|i| args.get(i + 1))
        .map_or("vector", |k| k.as_str())
        .split(',')
        .map(|k| {
            Kernel::parse(k).unwrap_or_else(|| {
                let names = Kernel::ALL.map(Kernel::name);
                eprintln!("bandwidth: --kernels takes names from {names:?}");
                std::process::exit(2)
            })
        })
        .collect();
    let passes = value("--passes", 3);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    // One model and time step for the three laws (the step's cost does not depend on Δt).
    let (elastic, cusatis) = (
        Elastic::new(cfg.material.e0, cfg.material.alpha),
        cfg.material.cusatis().ok().map(Cusatis::new),
    );
    let su = Setup::new(&tess, None, cfg, &elastic, true).expect("setup");
    drop(tess);
    // (law, kernel, best ns/facet/step, bytes per facet per step, what ran)
    let ns: Vec<(&str, Kernel, f64, f64, &str)> = pool.install(|| {
        let mut runs: Vec<(&str, Kernel, Box<dyn Pass>)> = Vec::new();
        for &k in &kernels {
            runs.push(("kinematics", k, Box::new(Stepper::new(&su, Kinematics, k))));
            runs.push(("elastic", k, Box::new(Stepper::new(&su, elastic, k))));
            if let Some(c) = &cusatis {
                runs.push(("cusatis", k, Box::new(Stepper::new(&su, c.clone(), k))));
            }
        }
        // best of the passes each, every law and kernel in turn, so that a drift of the VM's
        // speed hits all of them alike
        let mut best = vec![f64::INFINITY; runs.len()];
        for _ in 0..passes {
            for ((_, _, r), b) in runs.iter_mut().zip(&mut best) {
                *b = b.min(r.pass(steps));
            }
        }
        runs.iter()
            .zip(best)
            .map(|((l, k, r), b)| (*l, *k, b, r.bytes_per_facet(), r.kernel()))
            .collect()
    });
    let gb = triad_gb_s(threads);

    let m = &su.model;
    let mut per_law = Vec::new();
    for name in ["kinematics", "elastic", "cusatis"] {
        let mine: Vec<_> = ns.iter().filter(|r| r.0 == name).collect();
        // the first kernel's figures are the law's (the bytes are the same for every kernel)
        let Some(&&(_, _, first_ns, b, ran)) = mine.first() else {
            continue;
        };
        let by_kernel: Vec<String> = mine
            .iter()
            .map(|(_, k, t, ..)| format!("\"{}\": {t:.2}", k.name()))
            .collect();
        per_law.push(format!(
            "\"{name}\": {{\"kernel\": \"{}\", \"ns_per_facet_step\": {:.2}, \"by_kernel\": {{{}}}, \"bytes_per_facet_step\": {b:.1}, \"bound_ns\": {:.2}}}",
            ran,
            first_ns,
            by_kernel.join(", "),
            b / gb
        ));
    }
    println!(
        "{{\"threads\": {threads}, \"steps\": {steps}, \"passes\": {passes}, \"facets\": {}, \"tets\": {}, \"nodes\": {}, \"facets_per_tet\": {FACETS_PER_TET}, \"triad_gb_s\": {gb:.2}, \"laws\": {{{}}}}}",
        m.facet_count(),
        m.tets.len(),
        m.node_count(),
        per_law.join(", ")
    );
}
