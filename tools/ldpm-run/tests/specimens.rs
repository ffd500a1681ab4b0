//! Small, fast specimens with the full law: compression between frictional platens and
//! three-point bending reach a peak and soften; F@P and D@P come from the curve; the
//! energy balances; friction raises the compressive peak.

mod common;

use ldpm_formats::tessellation::Tessellation;
use ldpm_run::config::RunConfig;
use ldpm_run::law::cusatis::{Cusatis, CusatisHistory};
use ldpm_run::model::Model;
use ldpm_run::run::{RunInputs, RunOptions, RunReport, Setup};
use ldpm_run::solver::State;

const SEED_MATERIAL: &str = include_str!("../../../pipelines/configs/materials/seed.toml");

fn run_case(tess: &Tessellation, config: &str) -> (RunReport, serde_json::Value, Vec<Vec<f64>>) {
    let text = ldpm_run::config::merge_material_preset(config, SEED_MATERIAL).unwrap();
    let cfg = RunConfig::from_toml(&text).unwrap();
    let model = Model::new(tess, None);
    let (law, _) = Cusatis::with_fields(cfg.material.cusatis().unwrap(), &tess.materials, &model);
    let beam = cfg.analysis.beam_crack;
    let bbox = tess.specimen.bbox();
    let su = Setup::new(tess, None, cfg, &law, false).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let none = |_: &State<CusatisHistory>| Vec::new();
    let post = |s: &State<CusatisHistory>| {
        let w = ldpm_run::analysis::crack_openings(&model, &law, s);
        beam.then(|| ldpm_formats::report::Analysis {
            beam_crack: Some(ldpm_run::analysis::beam_crack(
                &model, &w, bbox[2], bbox[0], 4.0,
            )),
            ..Default::default()
        })
    };
    let opts = RunOptions::default();
    let dissipation =
        |s: &State<CusatisHistory>| ldpm_run::analysis::facet_dissipation(&model, &law, s);
    let assumptions = su.config.assumptions(&text);
    let inp = RunInputs {
        setup: &su,
        law: &law,
        dir: dir.path(),
        tess: ("mem", 0),
        config_toml: &text,
        options: &opts,
        extra_arrays: &none,
        analysis: &post,
        dissipation: Some(&dissipation),
        assumptions,
        tags: Default::default(),
        strength_stop: true,
    };
    let r = ldpm_run::run::run(&inp, None, &mut ()).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    let csv = std::fs::read_to_string(dir.path().join("curve.csv")).unwrap();
    let rows = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (r, summary, rows)
}

fn cube() -> String {
    "[time]\nt_end = 0.01\n\n[output]\ncurve_every = 20\nno_vtk = true\n\n[end]\npost_peak_fraction = 0.7\n\n"
        .to_string()
        + &common::steel_platens(40.0, 2e-4)
}

#[test]
fn compression_peaks_softens_and_balances_energy() {
    let tess = common::box_tess([40.0, 40.0, 40.0], 5.0, 7);
    let (r, summary, rows) = run_case(&tess, &cube());
    eprintln!(
        "cube: {} steps, stop {}, peak {:.3} MPa at strain {:.3e}",
        r.steps, r.stop_reason, r.peak.stress, r.peak.strain
    );
    assert_eq!(
        r.stop_reason, "post_peak",
        "the load fell to 70 % of the peak"
    );
    assert!(
        r.peak.stress > 5.0 && r.peak.stress < 200.0,
        "peak stress {}",
        r.peak.stress
    );
    // F@P and D@P agree with the curve: no sampled row exceeds the tracked peak, and the
    // sampled maximum is within a sampling interval of it.
    let (imax, smax) = rows
        .iter()
        .enumerate()
        .map(|(i, r)| (i, r[4]))
        .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    assert!(smax <= r.peak.stress + 1e-12);
    assert!(smax > 0.97 * r.peak.stress, "{smax} vs {}", r.peak.stress);
    assert!((rows[imax][5] - r.peak.strain).abs() < 0.1 * r.peak.strain);
    let last = rows.last().unwrap();
    assert!(last[4] < 0.7 * r.peak.stress + 1e-9);
    let err = summary["energy_Nmm"]["balance_error_max"].as_f64().unwrap();
    assert!(err < 0.02, "energy balance error {err}");
    assert!(summary["energy_Nmm"]["friction"].as_f64().unwrap() >= 0.0);
}

#[test]
fn friction_raises_the_compressive_peak() {
    let tess = common::box_tess([40.0, 40.0, 40.0], 5.0, 7);
    let (with, _, _) = run_case(&tess, &cube());
    let smooth = cube()
        .replace("mu_s = 0.13", "mu_s = 0.0")
        .replace("mu_d = 0.015", "mu_d = 0.0");
    let (without, _, _) = run_case(&tess, &smooth);
    eprintln!(
        "peak with friction {:.3} MPa, frictionless {:.3} MPa",
        with.peak.stress, without.peak.stress
    );
    assert!(
        with.peak.stress > without.peak.stress,
        "{} vs {}",
        with.peak.stress,
        without.peak.stress
    );
}

const BEAM: &str = r#"
[time]
t_end = 0.01

[output]
curve_every = 20
no_vtk = true

[end]
post_peak_fraction = 0.5

[analysis]
beam_crack = true

[[plate]]
name = "left"
set = "z-"
within = [[6.0, -1.0, -1.0], [14.0, 21.0, 1.0]]
axis = "z"
mode = "contact"
mu_s = 0.1
mu_d = 0.1

[[plate]]
name = "right"
set = "z-"
within = [[66.0, -1.0, -1.0], [74.0, 21.0, 1.0]]
axis = "z"
mode = "contact"
mu_s = 0.1
mu_d = 0.1

[[plate]]
name = "head"
set = "z+"
within = [[36.0, -1.0, 19.0], [44.0, 21.0, 21.0]]
axis = "z"
mode = "contact"
velocity = -20.0
ramp = 2e-4
mu_s = 0.1
mu_d = 0.1

[loading]
plate = "head"
"#;

#[test]
fn three_point_bending_drops_after_the_peak_and_finds_the_crack() {
    let tess = common::box_tess([80.0, 20.0, 20.0], 4.0, 3);
    let (r, summary, _) = run_case(&tess, BEAM);
    eprintln!(
        "beam: {} steps, stop {}, peak {:.1} N at {:.4} mm, crack {}",
        r.steps, r.stop_reason, r.peak.reaction, r.peak.displacement, summary["analysis"]
    );
    assert_eq!(r.stop_reason, "post_peak");
    assert!(r.peak.reaction > 0.0);
    let crack = &summary["analysis"]["beam_crack"];
    assert_eq!(crack["found"], true);
    let dist = crack["distance_from_midspan_mm"].as_f64().unwrap();
    assert!(
        dist < 20.0,
        "the crack lies between the supports near mid-span: {dist} mm"
    );
    let err = summary["energy_Nmm"]["balance_error_max"].as_f64().unwrap();
    assert!(err < 0.02, "energy balance error {err}");
}

const BEAM_ROLLERS: &str = r#"
[time]
t_end = 0.02

[output]
curve_every = 20
no_vtk = true

[end]
post_peak_fraction = 0.7

[analysis]
beam_crack = true

[[roller]]
name = "left"
center = [10.0, 10.0, -5.0]
radius = 5.0
support = "pinned"

[[roller]]
name = "right"
center = [70.0, 10.0, -5.0]
radius = 5.0

[[roller]]
name = "head"
center = [40.0, 10.0, 25.0]
radius = 5.0
velocity = -20.0
ramp = 2e-4

[[gauge]]
name = "deflection_mm"
direction = [0.0, 0.0, -1.0]
at = [[40.0, 0.0, 10.0], [40.0, 20.0, 10.0]]
from = [[10.0, 0.0, 10.0], [10.0, 20.0, 10.0], [70.0, 0.0, 10.0], [70.0, 20.0, 10.0]]
radius = 7.0

[[gauge]]
name = "cmod_mm"
direction = [1.0, 0.0, 0.0]
at = [[48.0, 10.0, 0.0]]
from = [[32.0, 10.0, 0.0]]
along = "y"
radius = 7.0
"#;

#[test]
fn three_point_bending_on_rollers_reports_lab_measures_and_where_energy_went() {
    let tess = common::box_tess([80.0, 20.0, 20.0], 4.0, 3);
    let (r, summary, rows) = run_case(&tess, BEAM_ROLLERS);
    eprintln!(
        "beam on rollers: {} steps, stop {}, peak {:.1} N at {:.4} mm, gauges {}, split {}",
        r.steps,
        r.stop_reason,
        r.peak.reaction,
        r.peak.displacement,
        summary["peak"]["gauges"],
        summary["prepeak_dissipation"]
    );
    assert_eq!(r.stop_reason, "post_peak");
    let g = &summary["peak"]["gauges"];
    let (net, cmod) = (
        g["deflection_mm"].as_f64().unwrap(),
        g["cmod_mm"].as_f64().unwrap(),
    );
    assert!(
        net > 0.0 && cmod > 0.0,
        "the beam bends, its bottom face opens: {g}"
    );
    // On the rising branch both measures grow with the load (on this 20 mm deep beam the
    // yoke's 7 mm patches reach the head's indentation, so net ≈ D; the seed beam's yoke
    // reads a third of the head travel, docs/VALIDATION.md).
    let lin = &summary["linearity"];
    let (d40, n40) = (
        lin["displacement_mm"]["at_40pct"].as_f64().unwrap(),
        lin["deflection_mm"]["at_40pct"].as_f64().unwrap(),
    );
    assert!(
        n40 > 0.0 && d40 > 0.0 && n40 < net && d40 < r.peak.displacement,
        "{lin}"
    );
    // curve.csv carries the gauges as columns, equal to the summary's at the peak step.
    let at_peak = rows.iter().find(|row| row[0] as u64 == r.peak.step);
    if let Some(row) = at_peak {
        assert!(
            (row[11] - net).abs() <= 1e-9 * net.abs().max(1e-12),
            "{} vs {net}",
            row[11]
        );
    }
    // The seated rollers and the split of the energy dissipated before the peak.
    for ro in summary["rollers"].as_array().unwrap() {
        assert!(ro["seated_by_mm"].as_f64().unwrap().abs() < 5.0, "{ro}");
        assert!(ro["candidate_nodes"].as_u64().unwrap() > 0);
    }
    let split = &summary["prepeak_dissipation"];
    let regions = split["regions_Nmm"].as_object().unwrap();
    for k in [
        "near_left",
        "near_right",
        "near_head",
        "midspan_band",
        "rest",
    ] {
        assert!(regions.contains_key(k), "{k} in {split}");
    }
    let total: f64 = regions.values().map(|v| v.as_f64().unwrap()).sum();
    assert!((total - split["total_Nmm"].as_f64().unwrap()).abs() <= 1e-9 * total.abs());
    assert!(total > 0.0, "a beam dissipates before its peak");
    // Linearity of the rising branch, per measure: softening, not stiffening.
    let lin = &lin["deflection_mm"]["secant_at_peak_over_secant_at_40pct"];
    let lin = lin.as_f64().unwrap();
    assert!(lin > 0.05 && lin <= 1.2, "{lin}");
    // Assumptions: the friction the rollers were not given, the Cusatis defaults not in the
    // preset (none: the seed preset lists them all) and nothing the config gave.
    let defaults = summary["assumptions"]["defaults"].as_array().unwrap();
    let names: Vec<&str> = defaults
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"roller.0.mu_s"), "{names:?}");
    assert!(!names.contains(&"roller.0.radius"), "{names:?}");
    assert!(
        !names.iter().any(|n| n.starts_with("material.E0")),
        "{names:?}"
    );
    let err = summary["energy_Nmm"]["balance_error_max"].as_f64().unwrap();
    assert!(err < 0.02, "energy balance error {err}");
}
