//! The vector kernel against the scalar one (issue 19): the Cusatis law on lanes of facets
//! whose strain paths take different branches in the same lane group, bit for bit; whole
//! runs (tension past the peak, compression with crushing and friction) state for state;
//! and the command line's `--kernel` recorded in summary.json.

mod common;

use ldpm_run::config::RunConfig;
use ldpm_run::law::FacetInput;
use ldpm_run::law::FacetLaw;
use ldpm_run::law::cusatis::{Cusatis, CusatisHistory, CusatisParams, Multipliers};
use ldpm_run::law::lanes::Isa;
use ldpm_run::run::Setup;
use ldpm_run::solver::{Kernel, Solver, State};

fn seed() -> CusatisParams {
    common::seed_params()
}

/// xorshift64*: a fixed stream, no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// What the facets went through, so the test knows each branch was exercised.
#[derive(Debug, Default)]
struct Seen {
    softened: usize,
    crushed: usize,
    sliding: usize,
    failed: usize,
    elastic: usize,
}

const FACETS: usize = 96;
const STEPS: usize = 600;

/// Drives `FACETS` facets along random piecewise-linear strain paths (a new target every 40
/// steps, from deep compression to ten times the cracking strain, with shear), once facet by
/// facet through `stress` and once 12 at a time through `stress_block` (on the lanes of
/// `isa`: the portable ones for the baseline; 8 + 4 lanes on AVX-512), and asserts the two
/// give the same stresses and histories, bit for bit, at every step.
fn compare(law: &Cusatis, elastic: &[bool], seed: u64, isa: Isa) -> Seen {
    if isa.on_this_cpu() != isa {
        eprintln!(
            "this CPU lacks {}: the {} lanes ran instead",
            isa.name(),
            isa.on_this_cpu().name()
        );
    }
    let p = *law.params();
    let mut rng = Rng(seed);
    let lengths: Vec<f64> = (0..FACETS).map(|_| rng.range(2.0, 320.0)).collect();
    let crack = p.sigma_t / p.e0;
    let ec0 = p.sigma_c0 / p.e0;
    let mut eps = vec![[0.0f64; 3]; FACETS];
    let mut target = eps.clone();
    let mut start = eps.clone();
    let mut sig = vec![vec![[0.0f64; 3]; FACETS]; 2];
    let mut hist = vec![vec![CusatisHistory::default(); FACETS]; 2];
    let mut seen = Seen::default();
    let mut flags = vec![[false; 4]; FACETS];
    for step in 0..STEPS {
        if step % 40 == 0 {
            for f in 0..FACETS {
                start[f] = eps[f];
                target[f] = [
                    rng.range(-3.0 * ec0, 10.0 * crack),
                    rng.range(-2.0, 2.0) * ec0,
                    rng.range(-2.0, 2.0) * ec0,
                ];
            }
        }
        let t = (step % 40 + 1) as f64 / 40.0;
        let inputs: Vec<FacetInput> = (0..FACETS)
            .map(|f| {
                let e = [0, 1, 2].map(|c| start[f][c] + t * (target[f][c] - start[f][c]));
                // a tenth of the facets see a tet past the volumetric failure strain
                let eps_v = if f % 10 == 3 && step > STEPS / 2 {
                    0.25
                } else {
                    e[0] * 0.8
                };
                FacetInput {
                    facet: f,
                    eps: e,
                    eps_old: eps[f],
                    sigma_old: sig[0][f],
                    eps_v,
                    length: lengths[f],
                    dt: 1e-7,
                }
            })
            .collect();
        let scalar: Vec<[f64; 3]> = inputs
            .iter()
            .zip(hist[0].iter_mut())
            .map(|(i, h)| law.stress(i, h))
            .collect();
        let mut vector = vec![[0.0; 3]; FACETS];
        ldpm_run::law::stress_blocks(law, &inputs, &mut hist[1], &mut vector, isa);
        for f in 0..FACETS {
            for c in 0..3 {
                assert!(
                    scalar[f][c].to_bits() == vector[f][c].to_bits(),
                    "step {step}, facet {f}, component {c}: scalar {:e}, vector {:e}",
                    scalar[f][c],
                    vector[f][c]
                );
            }
            let (a, b) = (hist[0][f], hist[1][f]);
            assert!(
                a.eps_n_max.to_bits() == b.eps_n_max.to_bits()
                    && a.eps_t_max.to_bits() == b.eps_t_max.to_bits()
                    && a.work.to_bits() == b.work.to_bits(),
                "step {step}, facet {f}: histories {a:?} and {b:?}"
            );
            let (s, e) = (scalar[f], inputs[f].eps);
            if elastic[f] {
                continue;
            }
            let fl = &mut flags[f];
            fl[0] |=
                e[0] > 0.0 && a.eps_n_max > 3.0 * crack && s[0] < 0.9 * p.sigma_t && s[0] > 0.0;
            fl[1] |= s[0] < -p.sigma_c0 * 1.0001;
            fl[2] |= s[0] < 0.0 && (s[1] * s[1] + s[2] * s[2]).sqrt() > p.r_st * p.sigma_t;
            fl[3] |= inputs[f].eps_v > 0.2;
        }
        eps = inputs.iter().map(|i| i.eps).collect();
        sig[0] = scalar;
        sig[1] = vector;
    }
    for (f, fl) in flags.iter().enumerate() {
        seen.softened += fl[0] as usize;
        seen.crushed += fl[1] as usize;
        seen.sliding += fl[2] as usize;
        seen.failed += fl[3] as usize;
        seen.elastic += elastic[f] as usize;
    }
    seen
}

/// Every width of the vector law: the portable lanes, AVX2's four, AVX-512's eight.
const ISAS: [Isa; 3] = [Isa::Baseline, Isa::Avx2, Isa::Avx512];

fn assert_every_branch(seen: &Seen, what: &str) {
    assert!(
        seen.softened > 5 && seen.crushed > 5 && seen.sliding > 5 && seen.failed > 3,
        "{what}: the paths must take every branch in many facets: {seen:?}"
    );
}

#[test]
fn the_vector_law_is_the_scalar_law_bit_for_bit_on_the_seed_material() {
    for isa in ISAS {
        let seen = compare(&Cusatis::new(seed()), &[false; FACETS], 1, isa);
        assert_every_branch(&seen, "seed");
    }
}

#[test]
fn the_vector_law_is_the_scalar_law_bit_for_bit_with_every_option_of_the_law() {
    // n_t ≠ 1 (the power), r_s > 0 (softened cohesion in tension and compression), k_t > 0
    // (the unloading cut), β, E_d ≠ E_0, μ_∞ > 0, the rate effect
    let mut p = seed();
    p.nt = 0.6;
    p.rs = 0.3;
    p.kt = 0.4;
    p.beta = 0.2;
    p.ed = 1.3;
    p.muinf = 0.05;
    p.rate_effect = true;
    p.rate_c0 = 1e-5;
    p.rate_c1 = 0.02;
    for isa in ISAS {
        let seen = compare(&Cusatis::new(p), &[false; FACETS], 2, isa);
        assert_every_branch(&seen, "options");
    }
}

#[test]
fn the_vector_law_is_the_scalar_law_bit_for_bit_with_multipliers_and_elastic_facets() {
    let mut rng = Rng(7);
    let mut field = || Some((0..FACETS).map(|_| rng.range(0.6, 1.4)).collect::<Vec<_>>());
    let mult = Multipliers {
        e0: field(),
        sigma_t: field(),
        sigma_s: field(),
        sigma_c0: field(),
    };
    // elastic facets in runs, so lane groups hold both kinds
    let elastic: Vec<bool> = (0..FACETS).map(|f| f % 7 < 3).collect();
    let law = Cusatis::with_multipliers(seed(), mult).with_elastic_facets(elastic.clone());
    for isa in ISAS {
        let seen = compare(&law, &elastic, 3, isa);
        assert!(seen.elastic > 30, "{seen:?}");
        assert_every_branch(&seen, "multipliers");
    }
}

/// A run of a 24 mm cube between bonded platens, the top one at `velocity` mm/s; `output`
/// and `time` the tables' bodies.
fn run_config(velocity: f64, time: &str, output: &str) -> String {
    format!(
        "[time]\n{time}\n\n[output]\n{output}\n\n{}",
        common::bonded_platens(velocity, 2e-5)
    )
}

/// Runs a 24 mm cube of the seed material for `steps` steps with each kernel (scalar, AVX2,
/// AVX-512 where the CPU has it), comparing the whole state every 50 steps; returns the final
/// state.
fn run_both(velocity: f64, steps: u64) -> State<CusatisHistory> {
    let tess = common::box_tess([24.0, 24.0, 24.0], 4.0, 11);
    let law = Cusatis::new(seed());
    let text = ldpm_run::config::merge_material_preset(
        &run_config(velocity, "t_end = 1.0", "curve_every = 25\nno_vtk = true"),
        common::SEED_MATERIAL,
    )
    .unwrap();
    let cfg = RunConfig::from_toml(&text).unwrap();
    let su = Setup::new(&tess, None, cfg, &law, false).unwrap();
    let mut solvers = [Kernel::Scalar, Kernel::Avx2, Kernel::Avx512].map(|k| {
        let mut s = Solver::new(&su.model, &su.constraints, su.dt, su.config.damping.mass);
        s.kernel = k;
        s
    });
    let mut states: [State<CusatisHistory>; 3] =
        std::array::from_fn(|_| State::for_constraints(&su.model, &su.constraints));
    for (solver, s) in solvers.iter_mut().zip(states.iter_mut()) {
        solver.start(s, &su.model);
    }
    for step in 1..=steps {
        for (solver, s) in solvers.iter_mut().zip(states.iter_mut()) {
            solver.step(&su.model, &law, &su.constraints, s).unwrap();
        }
        if step % 50 == 0 || step == steps {
            let [a, b, c] = &states;
            assert!(a == b, "the AVX2 kernel's state differs at step {step}");
            assert!(a == c, "the AVX-512 kernel's state differs at step {step}");
        }
    }
    let [a, ..] = states;
    a
}

#[test]
fn a_cube_pulled_past_its_peak_is_the_same_run_with_either_kernel() {
    let s = run_both(200.0, 2500);
    // many facets softened: their largest normal strain is past ten times the cracking strain
    let p = seed();
    let cracked = s
        .history
        .iter()
        .filter(|h| h.eps_n_max > 10.0 * p.sigma_t / p.e0)
        .count();
    assert!(cracked > 100, "{cracked} facets cracked");
}

#[test]
fn a_cube_crushed_with_friction_is_the_same_run_with_either_kernel() {
    let s = run_both(-1000.0, 2500);
    let p = seed();
    let crushed = s.sigma.iter().filter(|x| x[0] < -p.sigma_c0).count();
    let sliding = s
        .sigma
        .iter()
        .filter(|x| x[0] < 0.0 && x[1].hypot(x[2]) > p.r_st * p.sigma_t)
        .count();
    let cracked = s
        .history
        .iter()
        .filter(|h| h.eps_n_max > 10.0 * p.sigma_t / p.e0)
        .count();
    assert!(
        crushed > 10 && sliding > 100 && cracked > 100,
        "crushed {crushed}, sliding {sliding}, cracked {cracked}"
    );
}

#[test]
fn the_kernel_flag_gives_the_same_files_and_is_recorded() {
    let d = tempfile::tempdir().unwrap();
    let tp = common::save_tess(
        d.path(),
        "cube.tess",
        &common::box_tess([24.0, 24.0, 24.0], 4.0, 5),
    );
    let cp = d.path().join("run.toml");
    std::fs::write(
        &cp,
        run_config(200.0, "t_end = 1e-4", "curve_every = 25\nvtk_every = 400"),
    )
    .unwrap();
    let material = common::SEED_MATERIAL_PATH;
    let mut kernels = Vec::new();
    let runs = [
        ("scalar", "1"),
        ("vector", "1"),
        ("vector", "2"),
        ("avx2", "2"),
        ("avx512", "1"),
    ];
    for (kernel, threads) in runs {
        let out = d.path().join(format!("{kernel}{threads}"));
        let o = common::ldpm_run(&[
            &tp,
            "-c",
            &cp.to_string_lossy(),
            "-m",
            material,
            "-o",
            &out.to_string_lossy(),
            "-q",
            "--threads",
            threads,
            "--kernel",
            kernel,
        ]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        kernels.push(summary["timings"]["kernel"].as_str().unwrap().to_string());
        let mut files: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n == "curve.csv" || n.ends_with(".vtu") || n.ends_with(".vtp"))
            .collect();
        files.sort();
        assert!(files.iter().any(|f| f.ends_with(".vtu")), "{files:?}");
        if kernel != "scalar" || threads != "1" {
            for f in &files {
                assert!(
                    std::fs::read(out.join(f)).unwrap()
                        == std::fs::read(d.path().join("scalar1").join(f)).unwrap(),
                    "{f} differs from the scalar kernel's ({kernel}, {threads} threads)"
                );
            }
        }
    }
    // what each asks for, or the widest this CPU has below it
    let expect = |isa: Isa| match isa.on_this_cpu() {
        Isa::Avx512 => "vector/avx512",
        Isa::Avx2 => "vector/avx2",
        Isa::Baseline => "scalar/baseline",
    };
    assert_eq!(kernels[0], "scalar/baseline");
    // the default is the four AVX2 lanes, also where the CPU has AVX-512 (measured faster)
    assert_eq!(kernels[1], expect(Isa::Avx2));
    assert_eq!(kernels[3], expect(Isa::Avx2));
    assert_eq!(kernels[4], expect(Isa::Avx512));
    // the elastic law has no lanes: the vector kernel runs (and records) the scalar one
    let elastic = d.path().join("elastic.toml");
    let seed = std::fs::read_to_string(material).unwrap();
    assert!(seed.contains("law = \"cusatis\""));
    std::fs::write(
        &elastic,
        seed.replace("law = \"cusatis\"", "law = \"elastic\""),
    )
    .unwrap();
    let out = d.path().join("elastic_vector");
    let o = common::ldpm_run(&[
        &tp,
        "-c",
        &cp.to_string_lossy(),
        "-m",
        &elastic.to_string_lossy(),
        "-o",
        &out.to_string_lossy(),
        "-q",
        "--kernel",
        "vector",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["timings"]["kernel"], "scalar/baseline");
    let o = common::ldpm_run(&[&tp, "-c", &cp.to_string_lossy(), "--kernel", "simd"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(common::stderr(&o).contains("--kernel"));
}
