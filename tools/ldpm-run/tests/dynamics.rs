//! Explicit dynamics: energy conservation, instability detection, thread-count identity.

mod common;

use ldpm_run::config::RunConfig;
use ldpm_run::law::elastic::Elastic;
use ldpm_run::run::Setup;
use ldpm_run::solver::{Solver, State, StepError};

fn setup(extra: &str, dt_factor: Option<f64>) -> (Setup, Elastic) {
    setup_for(1e-4, extra, dt_factor)
}

/// [`setup`] for a run of `t_end` s.
fn setup_for(t_end: f64, extra: &str, dt_factor: Option<f64>) -> (Setup, Elastic) {
    let tess = common::box_tess([30.0, 30.0, 30.0], 5.0, 11);
    let law = Elastic::new(60000.0, 0.25);
    let mut text =
        common::ELASTIC_CONFIG.replace("t_end = 1e-4", &format!("t_end = {t_end:e}\n{extra}"));
    if let Some(f) = dt_factor {
        // Two passes: find the stable estimate, then fix dt at a multiple of it.
        let s = Setup::new(
            &tess,
            None,
            RunConfig::from_toml(&text).unwrap(),
            &law,
            false,
        )
        .unwrap();
        text = text.replace(
            &format!("t_end = {t_end:e}"),
            &format!("t_end = {t_end:e}\ndt = {:e}", f * s.stable.gershgorin),
        );
        let cfg = RunConfig::from_toml(&text).unwrap();
        return (Setup::new(&tess, None, cfg, &law, true).unwrap(), law);
    }
    (
        Setup::new(
            &tess,
            None,
            RunConfig::from_toml(&text).unwrap(),
            &law,
            false,
        )
        .unwrap(),
        law,
    )
}

/// The setup with a run long enough for any scaled step here (the stable-step tests do not
/// step; a 1e-4 s run is refused once a scaled step leaves fewer than 100 steps to it).
fn setup_long(extra: &str) -> Setup {
    setup_for(1e-1, extra, None).0
}

/// Random initial velocities (a free vibration with no constraints).
fn kick(s: &mut State<()>) {
    for (k, v) in s.v.iter_mut().enumerate() {
        let h = |d: u64| {
            (ldpm_formats::seed::splitmix64(k as u64 * 6 + d) >> 11) as f64 / (1u64 << 53) as f64
                - 0.5
        };
        *v = [
            10.0 * h(0),
            10.0 * h(1),
            10.0 * h(2),
            0.5 * h(3),
            0.5 * h(4),
            0.5 * h(5),
        ];
    }
}

fn free_vibration(dt_factor: f64, steps: u64) -> Result<(Vec<f64>, f64), StepError> {
    let (su, law) = setup("", Some(dt_factor));
    let mut solver = Solver::new(&su.model, &su.constraints, su.dt, 0.0);
    solver.dt_stable = su.stable.gershgorin;
    let mut s: State<()> = State::new(&su.model, 0);
    kick(&mut s);
    solver.start(&mut s, &su.model);
    let mut totals = Vec::new();
    for _ in 0..steps {
        solver.step(&su.model, &law, &su.constraints, &mut s)?;
        totals.push(s.energy.kinetic + s.energy.internal);
    }
    Ok((totals, s.energy0))
}

#[test]
fn free_vibration_conserves_energy_at_0_9_of_the_stable_step() {
    let (totals, e0) = free_vibration(0.9, 10_000).unwrap();
    let (lo, hi) = totals
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &e| {
            (a.min(e), b.max(e))
        });
    let drift = (totals.last().unwrap() - totals[0]).abs() / totals[0];
    let spread = (hi - lo) / totals[0];
    assert!(drift < 1e-3, "energy drift {drift:e} over 10,000 steps");
    assert!(spread < 1e-3, "energy spread {spread:e}");
    // The leapfrog energy starts from the kicked kinetic energy (within the first step).
    assert!((totals[0] / e0 - 1.0).abs() < 0.05, "{} vs {e0}", totals[0]);
}

#[test]
fn three_times_the_stable_step_is_detected() {
    match free_vibration(3.0, 10_000) {
        Err(StepError::Unstable { step, .. }) => assert!(step < 10_000),
        Ok(_) => panic!("3 × the stable step ran 10,000 steps without blowing up"),
    }
}

#[test]
fn gershgorin_bound_is_below_the_true_critical_step() {
    let (su, _) = setup("", None);
    let st = su.stable;
    assert!(st.gershgorin <= st.power_iteration * 1.0001, "{st:?}");
    // and not absurdly conservative
    assert!(st.gershgorin > 0.2 * st.power_iteration, "{st:?}");
    assert!((su.dt / st.gershgorin - 0.9).abs() < 1e-12);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let (su, law) = setup("", None);
                let mut solver = Solver::new(&su.model, &su.constraints, su.dt, 1000.0);
                let mut s: State<()> = State::new(&su.model, 0);
                kick(&mut s);
                solver.start(&mut s, &su.model);
                for _ in 0..300 {
                    solver
                        .step(&su.model, &law, &su.constraints, &mut s)
                        .unwrap();
                }
                let bits =
                    |v: &[[f64; 6]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
                (
                    bits(&s.u),
                    bits(&s.v),
                    s.energy.internal.to_bits(),
                    s.energy.damping.to_bits(),
                )
            })
    };
    assert_eq!(run(1), run(2));
}

#[test]
#[ignore = "throughput probe; the benchmark is bench/ldpm-run.sh"]
fn throughput_probe() {
    let tess = common::box_tess([100.0, 100.0, 100.0], 4.0, 1);
    let law = Elastic::new(60000.0, 0.25);
    let su = Setup::new(
        &tess,
        None,
        RunConfig::from_toml(common::ELASTIC_CONFIG).unwrap(),
        &law,
        false,
    )
    .unwrap();
    let mut solver = Solver::new(&su.model, &su.constraints, su.dt, 0.0);
    let mut s: State<()> = State::new(&su.model, 0);
    kick(&mut s);
    solver.start(&mut s, &su.model);
    let t = std::time::Instant::now();
    let steps = 200;
    for _ in 0..steps {
        solver
            .step(&su.model, &law, &su.constraints, &mut s)
            .unwrap();
    }
    let per = t.elapsed().as_secs_f64() / steps as f64;
    eprintln!(
        "facets {} nodes {}: {:.3} ms/step, {:.1} ns/facet/step",
        su.model.facet_count(),
        su.model.node_count(),
        per * 1e3,
        per * 1e9 / su.model.facet_count() as f64
    );
}

#[test]
fn uniform_and_selective_mass_scaling_raise_the_stable_step() {
    let base = setup_long("");
    let g0 = base.stable.gershgorin;
    let uni = setup_long("mass_scaling = 4.0\n");
    assert!(
        (uni.stable.gershgorin / g0 - 2.0).abs() < 1e-9,
        "×4 mass doubles the step"
    );
    assert!((uni.added_mass - 3.0).abs() < 1e-12);
    let target = 3.0 * g0;
    let sel = setup_long(&format!("target_dt = {target:e}\n"));
    assert!(
        sel.stable.gershgorin >= target * (1.0 - 1e-9),
        "{} vs {target}",
        sel.stable.gershgorin
    );
    assert!((sel.dt / (0.9 * sel.stable.gershgorin) - 1.0).abs() < 1e-12);
    assert!(sel.added_mass > 0.0, "selective scaling adds mass");
    // Per node: a scaled node keeps its rotational-to-translational inertia ratio.
    let mut scaled = 0;
    for (a, b) in base.model.mass.iter().zip(&sel.model.mass) {
        let f = b[0] / a[0];
        if f > 1.0 {
            scaled += 1;
        }
        for d in 0..6 {
            assert!((b[d] / a[d] - f).abs() <= 1e-12 * f, "{a:?} → {b:?}");
        }
    }
    assert!(scaled > 0, "no node scaled");
    // A target just above the bound scales only the nodes that need it.
    let mild = setup_long(&format!("target_dt = {:e}\n", 1.1 * g0));
    let n = base.model.mass.len();
    let some = base
        .model
        .mass
        .iter()
        .zip(&mild.model.mass)
        .filter(|(a, b)| b[0] > a[0])
        .count();
    assert!(some > 0 && some < n, "{some} of {n} nodes scaled");
    // Selective scaling adds far less mass than the uniform factor giving the same step (9).
    assert!(sel.added_mass < 8.0, "added {}", sel.added_mass);
}

#[test]
#[ignore = "throughput probe of the full law"]
fn throughput_probe_cusatis() {
    use ldpm_run::law::cusatis::{Cusatis, CusatisHistory};
    let tess = common::box_tess([100.0, 100.0, 100.0], 4.0, 1);
    let text = ldpm_run::config::merge_material_preset(
        &(common::ELASTIC_CONFIG.to_string() + "\n[[plate]]\nname = \"b\"\nset = \"z-\"\naxis = \"z\"\nmode = \"contact\"\n[[plate]]\nname = \"t\"\nset = \"z+\"\naxis = \"z\"\nmode = \"contact\"\nvelocity = -500.0\n"),
        include_str!("../../../pipelines/configs/materials/seed.toml"),
    )
    .unwrap();
    let cfg = RunConfig::from_toml(&text).unwrap();
    let law = Cusatis::new(cfg.material.cusatis().unwrap());
    let su = Setup::new(&tess, None, cfg, &law, false).unwrap();
    let mut solver = Solver::new(&su.model, &su.constraints, su.dt, 0.0);
    let mut s: State<CusatisHistory> = State::for_constraints(&su.model, &su.constraints);
    solver.start(&mut s, &su.model);
    for _ in 0..200 {
        solver
            .step(&su.model, &law, &su.constraints, &mut s)
            .unwrap();
    }
    let t = std::time::Instant::now();
    let steps = 300;
    for _ in 0..steps {
        solver
            .step(&su.model, &law, &su.constraints, &mut s)
            .unwrap();
    }
    let per = t.elapsed().as_secs_f64() / steps as f64;
    eprintln!(
        "cusatis: facets {}: {:.3} ms/step, {:.1} ns/facet/step",
        su.model.facet_count(),
        per * 1e3,
        per * 1e9 / su.model.facet_count() as f64
    );
}

#[test]
fn power_iteration_estimate_runs_stably_at_its_safety_factor() {
    // `estimate = "power"` uses the power-iteration estimate of the true critical step
    // (tighter than Gershgorin, not a bound); at the default safety 0.9 a free vibration
    // must stay stable and conserve energy.
    let (su, law) = setup("estimate = \"power\"\n", None);
    assert!(
        su.dt > 0.9 * su.stable.gershgorin * 1.2,
        "dt {} vs Gershgorin {}",
        su.dt,
        su.stable.gershgorin
    );
    let mut solver = Solver::new(&su.model, &su.constraints, su.dt, 0.0);
    solver.dt_stable = su.stable.gershgorin;
    let mut s: State<()> = State::new(&su.model, 0);
    kick(&mut s);
    solver.start(&mut s, &su.model);
    let mut first = None;
    for _ in 0..10_000 {
        solver
            .step(&su.model, &law, &su.constraints, &mut s)
            .unwrap();
        let e = s.energy.kinetic + s.energy.internal;
        let e0 = *first.get_or_insert(e);
        assert!((e / e0 - 1.0).abs() < 1e-3, "energy drift {}", e / e0 - 1.0);
    }
}
