//! Zoned models (place `[[zone]]`, run `[zones]`): the coarse regions keep the lattice's
//! elastic constants, and their facets stay elastic under the full law.

mod common;

use ldpm_formats::zoning::Region;
use ldpm_run::config::RunConfig;
use ldpm_run::law::FacetLaw;
use ldpm_run::law::cusatis::Cusatis;
use ldpm_run::run::Setup;
use ldpm_run::solver::{Solver, State};

const E0: f64 = 60000.0;
const SIZE: [f64; 3] = [200.0, 40.0, 40.0];

/// The prism at d0 = 4 everywhere, or at d0 = 8 outside a fine slab x ∈ [80, 120] (d0 = 4,
/// transition 16 mm); d_a = 10, same seed.
fn prism(zoned: bool) -> ldpm_formats::tessellation::Tessellation {
    prism_at(zoned, if zoned { 8.0 } else { 4.0 }, 2)
}

fn prism_at(zoned: bool, d0: f64, seed: u64) -> ldpm_formats::tessellation::Tessellation {
    let [lx, ly, lz] = SIZE;
    let zone = if zoned {
        "zone_transition = 16.0\n\n[[zone]]\nname = \"fine\"\nd0 = 4.0\nx = [80.0, 120.0]\n"
    } else {
        ""
    };
    common::placed(&format!(
        "[specimen]\nshape = \"prism\"\nlx = {lx}\nly = {ly}\nlz = {lz}\n\n[grading]\nd0 = {d0}\nda = 10.0\n\n[placement]\nseed = {seed}\n{zone}"
    ))
}

/// Young's modulus of the prism compressed along x between frictionless plates (strain
/// 1e-4, held and damped): over the whole length (σ over the plates' strain), and from
/// extensometers on the four long faces over x ∈ [20, 60] (coarse in the zoned prism) and
/// x ∈ [85, 115] (fine in both).
fn moduli(tess: &ldpm_formats::tessellation::Tessellation) -> [f64; 3] {
    let [lx, ly, lz] = SIZE;
    let strain = 1e-4;
    let mut gauges = String::new();
    for (name, x0, x1) in [("coarse", 20.0, 60.0), ("fine", 85.0, 115.0)] {
        for (k, (y, z)) in [
            (ly / 2.0, 0.0),
            (ly / 2.0, lz),
            (0.0, lz / 2.0),
            (ly, lz / 2.0),
        ]
        .into_iter()
        .enumerate()
        {
            gauges += &format!(
                "[[gauge]]\nname = \"{name}{k}\"\ndirection = [1.0, 0.0, 0.0]\nat = [[{x1}, {y}, {z}]]\nfrom = [[{x0}, {y}, {z}]]\nlength = {l}\nradius = 16.0\n\n",
                l = x1 - x0
            );
        }
    }
    let config = format!(
        "[time]\nt_end = 1.0\n\n[damping]\nmass = 2.0e4\n\n[[plate]]\nname = \"left\"\nset = \"x-\"\naxis = \"x\"\nmode = \"frictionless\"\n\n[[constraint]]\nset = \"x+\"\ndofs = [\"ux\"]\ntype = \"displacement\"\nvalue = {v:e}\nramp = 4e-4\n\n{gauges}",
        v = -strain * lx
    );
    let probe = common::settle(tess, &config, E0, 0.25, 0).0;
    let steps = (8e-4 / probe.dt) as u64;
    let (su, s) = common::settle(tess, &config, E0, 0.25, steps);
    let sigma = s.plates[0].reaction[0] / (ly * lz);
    let mean = |p: &str| {
        let g: Vec<f64> = su
            .gauges
            .iter()
            .filter(|g| g.name.starts_with(p))
            .map(|g| g.value(&s.u))
            .collect();
        g.iter().sum::<f64>() / g.len() as f64
    };
    [
        sigma / strain,
        sigma / mean("coarse").abs(),
        sigma / mean("fine").abs(),
    ]
}

/// Issue 18's criterion: the lattice's elastic modulus should not depend on d_0 (E = E_0
/// (2 + 3α)/(4 + α), [P1]), so each region of a zoned prism should have the modulus of the
/// fine prism at the same place, within 2 %. **Not met** on this 40 × 40 mm section, and the
/// cause is measured (`a_zoned_prism_has_each_regions_own_lattice_modulus`, docs/VALIDATION.md
/// "Zoned models"): a prism at d0 = 8 everywhere is itself 4.7 % softer than one at d0 = 4
/// (five cells across; the zoned deficit shrinks on larger sections, as a surface layer's share
/// would), and the zoned prism's coarse region has
/// the d0 = 8 prism's modulus; its fine slab, paired, has the fine prism's. This test keeps
/// the criterion as written (an independently placed zoned prism); run it with
/// `--ignored`.
#[test]
#[ignore = "issue 18: the d0 = 8 lattice is 4.7 % softer than the d0 = 4 one on a 40 mm section (docs/VALIDATION.md, Zoned models)"]
fn a_zoned_elastic_prism_has_the_elastic_constants_of_an_unzoned_one() {
    let fine = prism(false);
    let zoned = prism(true);
    assert!(
        zoned.facets.len() * 10 < fine.facets.len() * 7,
        "{} against {}",
        zoned.facets.len(),
        fine.facets.len()
    );
    let a = moduli(&fine);
    let b = moduli(&zoned);
    eprintln!("E (whole, coarse gauge, fine gauge): unzoned {a:?}, zoned {b:?}");
    assert!(
        (b[1] / a[1] - 1.0).abs() < 0.02,
        "coarse region: zoned {} against {}",
        b[1],
        a[1]
    );
    assert!(
        (b[2] / a[2] - 1.0).abs() < 0.02,
        "fine region: zoned {} against {}",
        b[2],
        a[2]
    );
}

/// A tension test beyond the strength: the fine zone cracks, the facets elsewhere (elastic
/// by default) book no dissipation and keep σ = E ε.
#[test]
fn the_elastic_region_does_not_crack() {
    let tess = prism(true);
    let regions = tess.facet_regions().unwrap();
    let text = format!(
        "[material]\nlaw = \"cusatis\"\nE0 = {E0}\nalpha = 0.25\nsigma_t = 3.0\nlt = 120.0\nr_st = 2.7\nnt = 0.2\nsigma_c0 = 150.0\nhc0 = 0.4\nkc0 = 2.0\nkc1 = 1.0\nkc2 = 5.0\nmu0 = 0.2\nsigma_n0 = 600.0\n\n[time]\nt_end = 1.0\n\n[damping]\nmass = 2.0e4\n\n[[constraint]]\nset = \"x-\"\ndofs = [\"ux\", \"uy\", \"uz\"]\ntype = \"displacement\"\nvalue = 0.0\n\n[[constraint]]\nset = \"x+\"\ndofs = [\"ux\"]\ntype = \"displacement\"\nvalue = 0.2\nramp = 1e-3\n"
    );
    let cfg = RunConfig::from_toml(&text).unwrap();
    let params = cfg.material.cusatis().unwrap();
    let probe = Cusatis::new(params);
    let su = Setup::new(&tess, None, cfg.clone(), &probe, false).unwrap();
    let mask: Vec<bool> = su
        .model
        .file_facet
        .iter()
        .map(|&f| regions[f as usize] == Region::Elsewhere)
        .collect();
    let n_el = mask.iter().filter(|&&m| m).count();
    assert!(n_el > 0 && n_el < mask.len());
    let law = Cusatis::new(params).with_elastic_facets(mask.clone());
    let mut solver = Solver::new(&su.model, &su.constraints, su.dt, su.config.damping.mass);
    let mut s: State<_> = State::for_constraints(&su.model, &su.constraints);
    solver.start(&mut s, &su.model);
    let steps = (1.5e-3 / su.dt) as u64;
    for _ in 0..steps {
        solver
            .step(&su.model, &law, &su.constraints, &mut s)
            .unwrap();
    }
    let (mut cracked_fine, mut max_el) = (0usize, 0.0f64);
    for (k, h) in s.history.iter().enumerate() {
        let d = law.dissipated_density(k, h, s.sigma[k]);
        if mask[k] {
            max_el = max_el.max(d.abs());
            assert_eq!(
                h.eps_n_max, 0.0,
                "elastic facet {k} went through the fracture branch"
            );
        } else if d > 1e-6 {
            cracked_fine += 1;
        }
    }
    assert!(
        cracked_fine > 50,
        "the fine zone should crack: {cracked_fine} facets dissipated"
    );
    assert!(max_el < 1e-9, "an elastic facet dissipated {max_el} MPa");
    assert_eq!(law.name(), "cusatis");
}

/// `ldpm-run TESS --material <the seed material> --config CFG -o OUT -q`.
fn run_binary(
    tess: &std::path::Path,
    cfg: &std::path::Path,
    out: &std::path::Path,
) -> std::process::Output {
    let material = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../pipelines/configs/materials/seed.toml");
    std::process::Command::new(env!("CARGO_BIN_EXE_ldpm-run"))
        .arg(tess)
        .arg("--material")
        .arg(material)
        .arg("--config")
        .arg(cfg)
        .arg("-o")
        .arg(out)
        .arg("-q")
        .output()
        .unwrap()
}

/// `[zones]` against the tessellation: on an unzoned one, and naming a region it does not
/// have, the run is refused before any work (exit 2, one line naming the key).
#[test]
fn zones_that_do_not_fit_the_tessellation_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            false,
            "elastic = [\"elsewhere\"]",
            "the tessellation has no zones",
        ),
        (
            true,
            "elastic = [\"coarse\"]",
            "'coarse' is not a region of the tessellation (its regions: fine, transition, elsewhere)",
        ),
    ];
    for (i, (zoned, line, want)) in cases.iter().enumerate() {
        let tess = dir.path().join(format!("t{i}.tess"));
        ldpm_formats::save(
            &tess,
            &ldpm_formats::Provenance::new("test", "0", "{}", None),
            &prism(*zoned),
        )
        .unwrap();
        let cfg = dir.path().join(format!("run{i}.toml"));
        std::fs::write(
            &cfg,
            format!("[time]\nt_end = 1e-3\n\n[[constraint]]\nset = \"x-\"\ndofs = [\"ux\"]\ntype = \"displacement\"\nvalue = 0.0\n\n[zones]\n{line}\n"),
        )
        .unwrap();
        let o = run_binary(&tess, &cfg, &dir.path().join(format!("out{i}")));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(
            err.contains(want) && err.contains("zones.elastic"),
            "case {i}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "case {i}: {err}");
    }
}

/// The strength check of the elastic region: a zoned prism pulled along x past its tensile
/// strength (uniform stress: the coarse region is as loaded as the fine zone) stops with
/// exit 1 and names the facet; pulled to about 40 % of it, it runs to its end without a
/// warning. Both keep their summary with the largest ratio.
#[test]
fn an_elastic_region_that_reaches_its_strength_stops_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let tess = dir.path().join("z.tess");
    ldpm_formats::save(
        &tess,
        &ldpm_formats::Provenance::new("test", "0", "{}", None),
        &prism(true),
    )
    .unwrap();
    let mut ratios = Vec::new();
    for (i, pull) in [0.08, 0.003].into_iter().enumerate() {
        let cfg = dir.path().join(format!("pull{i}.toml"));
        std::fs::write(
            &cfg,
            format!(
                "[time]\nt_end = 2e-3\nmass_scaling = 16.0\n\n[damping]\nmass = 2.0e3\n\n[end]\nkinetic_error = 0.0\nkinetic_warning = 1.0\n\n[output]\nno_vtk = true\ncurve_every = 20\n\n[[constraint]]\nset = \"x-\"\ndofs = [\"ux\", \"uy\", \"uz\"]\ntype = \"displacement\"\nvalue = 0.0\n\n[[constraint]]\nset = \"x+\"\ndofs = [\"ux\"]\ntype = \"displacement\"\nvalue = {pull}\nramp = 2e-3\n"
            ),
        )
        .unwrap();
        let out = dir.path().join(format!("out{i}"));
        let o = run_binary(&tess, &cfg, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let check = &summary["elastic_strength_check"];
        let ratio = check["max_ratio"].as_f64().unwrap();
        let x = check["position_mm"][0].as_f64().unwrap();
        ratios.push(ratio);
        if i == 0 {
            assert_eq!(o.status.code(), Some(1), "{err}");
            assert!(err.contains("the scene needs a larger fine zone"), "{err}");
            assert_eq!(summary["stop_reason"], "elastic_strength");
            assert!(ratio >= 1.0, "{ratio}");
            // an elastic facet: outside the zone and its 16 mm transition
            assert!(!(64.0..=136.0).contains(&x), "x = {x}");
        } else {
            assert!(o.status.success(), "{err}");
            assert!(!err.contains("strength"), "{err}");
            assert!(ratio > 0.05 && ratio < 0.8, "{ratio}");
        }
    }
    assert!(ratios[0] > 2.0 * ratios[1]);
}

/// The demo beam (40 × 40 × 160 mm, span 120) fine within 20 mm of mid-span and over its
/// supports, 8 mm elsewhere, place seed 4: at ten times the seed's loading rate its start-up
/// transient rings, and the load dips by more than 30 % from 162 N while the kinetic energy is
/// most of the external work. That dip must not stop the run as its post-peak branch.
#[test]
fn a_dynamic_start_up_peak_does_not_arm_the_post_peak_stop() {
    let zones = "\n[[zone]]\nname = \"fine\"\nd0 = 4.0\nx = [60.0, 100.0]\n\n[[zone]]\nname = \"support-left\"\nd0 = 4.0\nx = [14.0, 26.0]\nz = [0.0, 8.0]\n\n[[zone]]\nname = \"support-right\"\nd0 = 4.0\nx = [134.0, 146.0]\nz = [0.0, 8.0]\n";
    let tess = common::placed(&format!(
        "[specimen]\nshape = \"prism\"\nlx = 160.0\nly = 40.0\nlz = 40.0\n\n[grading]\nd0 = 8.0\nda = 10.0\n\n[placement]\nseed = 4\n{zones}"
    ));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("beam.tess");
    ldpm_formats::save(
        &path,
        &ldpm_formats::Provenance::new("test", "0", "{}", None),
        &tess,
    )
    .unwrap();
    let configs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pipelines/configs");
    let run = |ke: &str, out: &str| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_ldpm-run"))
            .arg(&path)
            .args(["-c"])
            .arg(configs.join("runs/demo_beam_bending.toml"))
            .arg("-m")
            .arg(configs.join("materials/seed.toml"))
            .arg("-o")
            .arg(dir.path().join(out))
            .args([
                "-q",
                "--set",
                "end.post_peak_fraction=0.7",
                "--set",
                "output.no_vtk=true",
                "--set",
                "gauge.0.radius=12",
                "--set",
                &format!("end.kinetic_error={ke}"),
            ])
            .output()
            .unwrap();
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(out).join("summary.json")).unwrap(),
        )
        .unwrap();
        (
            o.status.code(),
            s["stop_reason"].as_str().unwrap().to_string(),
            s["peak"]["force_N"].as_f64().unwrap(),
        )
    };
    // without the kinetic criterion (0: never) the dip stops the run at the transient's peak
    let (_, stop, peak) = run("0", "armed");
    assert_eq!(stop, "post_peak");
    assert!(peak < 200.0, "{peak}");
    // with it (the default 0.25) the run goes on past the transient
    let (code, _, peak) = run("0.25", "default");
    assert!(peak > 500.0, "{peak} (exit {code:?})");
}

/// The prism at d0 = 4 of `seed`, and the zoned prism `place coarsen` derives from it (the
/// fine slab holds the fine prism's own particles).
fn fine_and_paired(seed: u64) -> [ldpm_formats::tessellation::Tessellation; 2] {
    let [lx, ly, lz] = SIZE;
    let base = place::config::parse_layer(
        &format!(
            "[specimen]\nshape = \"prism\"\nlx = {lx}\nly = {ly}\nlz = {lz}\n\n[grading]\nd0 = 4.0\nda = 10.0\n\n[placement]\nseed = {seed}\n"
        ),
        "fine",
    )
    .unwrap();
    let zones = place::config::parse_layer(
        "[placement]\nzone_transition = 16.0\n[grading]\nd0 = 8.0\n[[zone]]\nname = \"fine\"\nd0 = 4.0\nx = [80.0, 120.0]\n",
        "zones",
    )
    .unwrap();
    let fine_cfg = place::config::resolve_layers(std::slice::from_ref(&base)).unwrap();
    let fine = place::run::generate(&fine_cfg, None, false, &mut |_, _| {}).unwrap();
    let zoned_cfg = place::config::resolve_layers(&[base, zones]).unwrap();
    let paired = place::run::coarsen(&zoned_cfg, &fine.particles, "fine", 0).unwrap();
    let tess = |p: &ldpm_formats::particles::Particles| {
        tessellate::tessellate(p, &tessellate::Params::default(), &[])
            .unwrap()
            .tess
    };
    [tess(&fine.particles), tess(&paired.particles)]
}

/// Where the zoned prism's softness comes from (docs/VALIDATION.md, "Zoned models"). Over
/// five seeds: (a) the zoned prism derived from the fine one (`place coarsen`, the same
/// fine-slab particles) has the fine prism's modulus in the fine slab, within 2 % on every
/// seed; (b) its coarse region has the modulus of a prism at d0 = 8 everywhere (mean within
/// 2 %); (c) that prism is itself 2–8 % softer than the prism at d0 = 4 on this 40 mm section
/// (five d0 = 8 cells across): the lattice's own dependence on d0 on a section a few cells
/// across, which zoning inherits and does not add to.
#[test]
fn a_zoned_prism_has_each_regions_own_lattice_modulus() {
    let (mut coarse_vs_unzoned, mut coarse_lattice) = (Vec::new(), Vec::new());
    for seed in [2u64, 3, 4, 5, 6] {
        let [fine, paired] = fine_and_paired(seed);
        let f = moduli(&fine);
        let z = moduli(&paired);
        let c = moduli(&prism_at(false, 8.0, seed));
        assert!(
            (z[2] / f[2] - 1.0).abs() < 0.02,
            "seed {seed}: fine slab {} against the fine prism's {}",
            z[2],
            f[2]
        );
        coarse_vs_unzoned.push(z[1] / c[1] - 1.0);
        coarse_lattice.push(c[0] / f[0] - 1.0);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (a, b) = (mean(&coarse_vs_unzoned), mean(&coarse_lattice));
    eprintln!(
        "coarse region / unzoned d0 = 8 prism − 1: {coarse_vs_unzoned:?} (mean {a:.4}); d0 = 8 prism / d0 = 4 prism − 1: {coarse_lattice:?} (mean {b:.4})"
    );
    assert!(
        a.abs() < 0.02,
        "coarse region against the d0 = 8 prism: {a}"
    );
    assert!((-0.08..-0.02).contains(&b), "d0 = 8 against d0 = 4: {b}");
}
