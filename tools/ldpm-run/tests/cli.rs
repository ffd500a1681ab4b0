//! The `ldpm-run` binary: run directory, checkpoint/restart identity, thread identity, and
//! clean failures.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn ldpm_run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ldpm-run"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const RUN: &str = r#"
[material]
E0 = 60000.0
alpha = 0.25

[time]
t_end = 6e-5

[output]
curve_every = 20
vtk_every = 100

[[plate]]
name = "bottom"
set = "z-"
axis = "z"
mode = "bonded"

[[plate]]
name = "top"
set = "z+"
axis = "z"
mode = "bonded"
velocity = -50.0
ramp = 2e-5
"#;

fn fixture(dir: &Path) -> (String, String) {
    let tess = common::box_tess([24.0, 24.0, 24.0], 4.0, 5);
    let tp = dir.join("cube.tess");
    ldpm_formats::save(
        &tp,
        &ldpm_formats::Provenance::new("test", "0", "{}", None),
        &tess,
    )
    .unwrap();
    let cp = dir.join("run.toml");
    std::fs::write(&cp, RUN).unwrap();
    (
        tp.to_string_lossy().into_owned(),
        cp.to_string_lossy().into_owned(),
    )
}

#[test]
fn run_writes_curve_summary_and_snapshots() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg) = fixture(d.path());
    let out = d.path().join("run");
    let o = ldpm_run(&[
        &tess,
        "--config",
        &cfg,
        "-o",
        &out.to_string_lossy(),
        "-q",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["stop_reason"], "t_end");
    assert!(summary["peak"]["force_N"].as_f64().unwrap() > 0.0);
    assert!(
        summary["energy_Nmm"]["balance_error_final"]
            .as_f64()
            .unwrap()
            < 0.02
    );
    let csv = std::fs::read_to_string(out.join("curve.csv")).unwrap();
    assert!(csv.starts_with("step,time_s,displacement_mm,reaction_N"));
    let rows = csv.lines().count();
    assert!(rows > 10, "{rows} rows");
    let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    assert!(pvd.contains("facets_0000000.vtu") && pvd.contains("nodes_0000100.vtu"));
    assert!(out.join("facets_0000100.vtu").exists());
    assert!(!out.join("curve.csv.part").exists());
    assert!(!out.join("checkpoint.ckpt").exists());
    // The stress grows with the compression.
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(last[4] > 0.0 && last[5] > 0.0);
}

#[test]
fn killed_and_restarted_run_gives_the_same_curve() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg) = fixture(d.path());
    let full = d.path().join("full");
    let o = ldpm_run(&[&tess, "--config", &cfg, "-o", &full.to_string_lossy(), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let part = d.path().join("part");
    let p = part.to_string_lossy().into_owned();
    let o = ldpm_run(&[
        &tess,
        "--config",
        &cfg,
        "-o",
        &p,
        "-q",
        "--checkpoint-every",
        "37",
        "--abort-after",
        "130",
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "the abort aid exits like a killed run"
    );
    assert!(part.join("checkpoint.ckpt").exists());
    assert!(!part.join("curve.csv").exists());
    // A restart without --checkpoint-every keeps the run's cadence (every 37 steps): stopped
    // again at step 160, it has checkpointed at step 148.
    let steps = ldpm_formats::report::read_json::<ldpm_formats::report::RunSummary>(
        &full.join("summary.json"),
    )
    .unwrap()
    .steps;
    assert!(steps > 160, "the run has {steps} steps");
    let o = ldpm_run(&["--restart", &p, "-q", "--abort-after", "160"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let ck = ldpm_run::run::load_checkpoint::<()>(&part).unwrap();
    assert_eq!(ck.state.step, 148);
    assert_eq!(ck.cadence, (Some(37), None));
    let o = ldpm_run(&["--restart", &p, "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(full.join("curve.csv")).unwrap(),
        std::fs::read(part.join("curve.csv")).unwrap()
    );
}

#[test]
fn a_restart_keeps_the_tags_of_the_start() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg) = fixture(d.path());
    let part = d.path().join("part");
    let p = part.to_string_lossy().into_owned();
    let o = ldpm_run(&[
        &tess,
        "--config",
        &cfg,
        "-o",
        &p,
        "-q",
        "--tag",
        "geometry=cube",
        "--tag",
        "realization=7",
        "--checkpoint-every",
        "37",
        "--abort-after",
        "130",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("--abort-after"), "{}", stderr(&o));
    assert!(part.join("tags.json").exists());
    // tags on a restart would contradict the recorded ones
    let o = ldpm_run(&["--restart", &p, "-q", "--tag", "realization=8"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("tags.json"), "{}", stderr(&o));
    let o = ldpm_run(&["--restart", &p, "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: ldpm_formats::report::RunSummary =
        ldpm_formats::report::read_json(&part.join("summary.json")).unwrap();
    let want: std::collections::BTreeMap<String, String> =
        [("geometry", "cube"), ("realization", "7")]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
    assert_eq!(s.tags, want);
}

#[test]
fn a_checkpoint_cadence_of_nothing_or_nonsense_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg) = fixture(d.path());
    for every in ["0", "0m", "0.001s", "-1m", "NaNm", "infs", "10x"] {
        let out = d.path().join("o");
        let o = ldpm_run(&[
            &tess,
            "--config",
            &cfg,
            "-o",
            &out.to_string_lossy(),
            "-q",
            &format!("--checkpoint-every={every}"),
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{every}: {e}");
        assert!(e.contains("--checkpoint-every"), "{every}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{every}: {e}");
        assert!(!out.exists(), "{every}: nothing written");
    }
}

#[test]
fn curve_does_not_depend_on_threads() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg) = fixture(d.path());
    for t in ["1", "2"] {
        let out = d.path().join(format!("t{t}"));
        let o = ldpm_run(&[
            &tess,
            "--config",
            &cfg,
            "-o",
            &out.to_string_lossy(),
            "-q",
            "--threads",
            t,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(d.path().join("t1/curve.csv")).unwrap(),
        std::fs::read(d.path().join("t2/curve.csv")).unwrap()
    );
}

#[test]
fn unstable_forced_step_stops_with_status_1() {
    let d = tempfile::tempdir().unwrap();
    let (tess, _) = fixture(d.path());
    let cfg = d.path().join("fast.toml");
    std::fs::write(&cfg, RUN.replace("t_end = 6e-5", "t_end = 6e-5\ndt = 2e-6")).unwrap();
    let out = d.path().join("u");
    let c = cfg.to_string_lossy().into_owned();
    let o = ldpm_run(&[&tess, "--config", &c, "-o", &out.to_string_lossy(), "-q"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "above the stable step without --force-dt: {}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("--force-dt"));
    let o = ldpm_run(&[
        &tess,
        "--config",
        &c,
        "-o",
        &out.to_string_lossy(),
        "-q",
        "--force-dt",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("unstable time step"), "{}", stderr(&o));
    assert!(!out.join("summary.json").exists());
}

#[test]
fn bad_inputs_exit_2_naming_the_problem() {
    let d = tempfile::tempdir().unwrap();
    let (tess, _) = fixture(d.path());
    let field = d.path().join("f.field");
    let f = ldpm_formats::field::Field::from_fn([4, 4, 1], |_, _, _| 0.0);
    ldpm_formats::save(
        &field,
        &ldpm_formats::Provenance::new("t", "0", "{}", None),
        &f,
    )
    .unwrap();
    let cases: Vec<(String, String, &str)> = vec![
        (
            tess.clone(),
            RUN.replace("alpha = 0.25", "alpha = 0.25\npoisson = 0.2"),
            "poisson",
        ),
        (
            tess.clone(),
            RUN.replace("E0 = 60000.0", "E0 = -1.0"),
            "material.E0",
        ),
        (
            tess.clone(),
            RUN.replace("alpha = 0.25", "alpha = 0.25\nsigma_t = \"strong\""),
            "material.sigma_t = \"strong\": must be a number",
        ),
        (
            tess.clone(),
            RUN.replace("set = \"z+\"", "set = \"top\""),
            "top",
        ),
        (
            field.to_string_lossy().into_owned(),
            RUN.to_string(),
            "expected a 'tessellation' file",
        ),
        // a step that cannot resolve the loading (one 0.9 s step went 72 mm past a 3 mm
        // limit to a peak of 1.9e6 MPa, exit 0): fewer than 100 steps to the run's end
        (
            tess.clone(),
            RUN.replace("t_end = 6e-5", "t_end = 6e-5\ntarget_dt = 1.0"),
            "lower time.target_dt",
        ),
        (
            tess.clone(),
            RUN.replace("t_end = 6e-5", "t_end = 6e-5\nmass_scaling = 1e6"),
            "lower time.mass_scaling",
        ),
        (
            tess.clone(),
            RUN.replace("[output]", "[end]\nmax_displacement = 1e-6\n\n[output]"),
            "steps to end.max_displacement",
        ),
    ];
    for (k, (input, text, needle)) in cases.into_iter().enumerate() {
        let cfg = d.path().join(format!("c{k}.toml"));
        std::fs::write(&cfg, text).unwrap();
        let out = d.path().join(format!("o{k}"));
        let o = ldpm_run(&[
            &input,
            "--config",
            &cfg.to_string_lossy(),
            "-o",
            &out.to_string_lossy(),
            "-q",
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{needle}: {err}");
        assert!(err.contains(needle), "{needle}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!out.join("summary.json").exists());
    }
}

#[test]
fn a_loading_rate_whose_kinetic_energy_swamps_the_response_fails_the_run() {
    let d = tempfile::tempdir().unwrap();
    let (tess, _) = fixture(d.path());
    let mat =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pipelines/configs/materials/seed.toml");
    let fast = "[time]\nt_end = 1e-4\n\n[output]\nno_vtk = true\n\n".to_string()
        + &common::steel_platens(4000.0, 1e-6);
    let cfg = d.path().join("fast.toml");
    std::fs::write(&cfg, fast).unwrap();
    let out = d.path().join("fast");
    let o = ldpm_run(&[
        &tess,
        "--material",
        &mat.to_string_lossy(),
        "--config",
        &cfg.to_string_lossy(),
        "-o",
        &out.to_string_lossy(),
        "-q",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("not quasi-static"), "{err}");
    // The outputs are complete and flag it.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["kinetic_energy_check"]["warning"], true);
    assert!(out.join("curve.csv").exists());
}
