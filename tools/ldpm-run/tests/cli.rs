//! The `ldpm-run` binary: run directory, checkpoint/restart identity, thread identity, and
//! clean failures.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{ldpm_run, stderr};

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
    let tp = common::save_tess(
        dir,
        "cube.tess",
        &common::box_tess([24.0, 24.0, 24.0], 4.0, 5),
    );
    let cp = dir.join("run.toml");
    std::fs::write(&cp, RUN).unwrap();
    (tp, cp.to_string_lossy().into_owned())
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

/// A killed run in `dir/part` (checkpoint at step 111, stopped at 130).
fn killed_run(tess: &str, cfg: &str, part: &Path, cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ldpm-run"))
        .current_dir(cwd)
        .args([
            tess,
            "--config",
            cfg,
            "-o",
            &part.to_string_lossy(),
            "-q",
            "--checkpoint-every",
            "37",
            "--abort-after",
            "130",
        ])
        .output()
        .unwrap()
}

/// The fixture's run killed in `dir/part`: (tess, config, part, part as text).
fn killed_fixture(dir: &Path) -> (String, String, std::path::PathBuf, String) {
    let (tess, cfg) = fixture(dir);
    let part = dir.join("part");
    let p = part.to_string_lossy().into_owned();
    assert_eq!(killed_run(&tess, &cfg, &part, dir).status.code(), Some(1));
    (tess, cfg, part, p)
}

#[test]
fn a_restart_refuses_an_edited_config_unless_forced_and_records_it() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg, part, p) = killed_fixture(d.path());
    let rec: ldpm_run::rundir::InputsRecord =
        serde_json::from_str(&std::fs::read_to_string(part.join("inputs.json")).unwrap()).unwrap();
    assert_eq!(
        rec.config_checksum,
        ldpm_run::rundir::text_checksum(
            &std::fs::read_to_string(part.join("config.toml")).unwrap()
        )
    );
    assert!(rec.tessellation.absolute.is_absolute());
    // the edit that made a run "succeed" with a jump in its loading
    let toml = std::fs::read_to_string(part.join("config.toml")).unwrap();
    let edited = toml.replace("velocity = -50.0", "velocity = -25.0");
    assert_ne!(toml, edited);
    std::fs::write(part.join("config.toml"), &edited).unwrap();
    let o = ldpm_run(&["--restart", &p, "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("config.toml changed since the run started") && e.contains("--force-edited"),
        "{e}"
    );
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    let o = ldpm_run(&["--restart", &p, "-q", "--force-edited"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let rec: ldpm_run::rundir::InputsRecord =
        serde_json::from_str(&std::fs::read_to_string(part.join("inputs.json")).unwrap()).unwrap();
    assert_eq!(rec.forced_edits.len(), 1);
    assert_eq!(rec.forced_edits[0].file, "config.toml");
    assert_eq!(rec.forced_edits[0].at_step, 111);
    assert_eq!(
        rec.config_checksum,
        ldpm_run::rundir::text_checksum(&edited)
    );
    // --force-edited means nothing without --restart
    let o = ldpm_run(&[&tess, "--config", &cfg, "-o", &p, "-q", "--force-edited"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_restart_finds_its_tessellation_from_anywhere_and_after_a_move() {
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a");
    std::fs::create_dir(&a).unwrap();
    fixture(&a);
    let part = a.join("runs/part");
    // the mesh as typed, relative to where the run started
    assert_eq!(
        killed_run("cube.tess", "run.toml", &part, &a).status.code(),
        Some(1)
    );
    // restarted from another folder: the recorded path is absolute
    let o = Command::new(env!("CARGO_BIN_EXE_ldpm-run"))
        .current_dir(d.path())
        .args([
            "--restart",
            &part.to_string_lossy(),
            "-q",
            "--abort-after",
            "160",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("--abort-after"), "{}", stderr(&o));
    // the run directory and its mesh moved together: found relative to the run directory
    let b = d.path().join("b");
    std::fs::rename(&a, &b).unwrap();
    let o = ldpm_run(&["--restart", &b.join("runs/part").to_string_lossy(), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: ldpm_formats::report::RunSummary =
        ldpm_formats::report::read_json(&b.join("runs/part/summary.json")).unwrap();
    assert_eq!(
        s.tessellation.path, "cube.tess",
        "the summary names the mesh as given"
    );
    // the mesh gone: one line naming both places
    std::fs::remove_file(b.join("cube.tess")).unwrap();
    let (tess, cfg) = fixture(d.path());
    let c = d.path().join("c");
    assert_eq!(killed_run(&tess, &cfg, &c, d.path()).status.code(), Some(1));
    std::fs::remove_file(&tess).unwrap();
    let o = ldpm_run(&["--restart", &c.to_string_lossy(), "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("relative to the run directory"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_new_run_into_an_old_run_directory_clears_the_old_outputs_first() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg) = fixture(d.path());
    let dir = d.path().join("run");
    let p = dir.to_string_lossy().into_owned();
    let o = ldpm_run(&[&tess, "--config", &cfg, "-o", &p, "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let old_snapshot = dir.join("facets_0000100.vtu");
    assert!(dir.join("summary.json").exists() && dir.join("curve.csv").exists());
    assert!(old_snapshot.exists());
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    // a stale temp file of a killed process (no pid is this large on Linux)
    std::fs::write(dir.join(".summary.json.4294967.tmp"), "half").unwrap();
    // the new run is killed early: none of the old run's outputs may stay beside it
    let o = ldpm_run(&[
        &tess,
        "--config",
        &cfg,
        "-o",
        &p,
        "-q",
        "--abort-after",
        "30",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    for gone in [
        "summary.json",
        "curve.csv",
        "facets_0000100.vtu",
        "nodes_0000100.vtu",
    ] {
        assert!(!dir.join(gone).exists(), "{gone} of the old run is left");
    }
    let pvd = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
    assert!(
        !pvd.contains("0000100"),
        "run.pvd lists the new run's snapshots only"
    );
    assert!(dir.join("notes.txt").exists(), "other files are kept");
    if Path::new("/proc/self").exists() {
        assert!(!dir.join(".summary.json.4294967.tmp").exists());
    }
}

#[test]
fn a_restart_refuses_a_curve_with_other_columns() {
    // a run started by a build whose curve.csv had other columns (before the friction and
    // dissipation columns, say)
    let d = tempfile::tempdir().unwrap();
    let (_, _, part, p) = killed_fixture(d.path());
    let path = part.join("curve.csv.part");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replacen("friction_Nmm,dissipated_Nmm,", "", 1)).unwrap();
    let o = ldpm_run(&["--restart", &p, "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("curve.csv.part: its columns begin"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_restart_names_the_missing_file() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg, part, p) = killed_fixture(d.path());
    std::fs::remove_file(part.join("curve.csv.part")).unwrap();
    let o = ldpm_run(&["--restart", &p, "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("curve.csv.part: missing"),
        "{}",
        stderr(&o)
    );
    // a finished run has nothing to restart
    let full = d.path().join("full");
    let f = full.to_string_lossy().into_owned();
    let o = ldpm_run(&[&tess, "--config", &cfg, "-o", &f, "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = ldpm_run(&["--restart", &f, "-q"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("the run is complete"), "{}", stderr(&o));
}

#[test]
fn config_errors_name_the_input_they_come_from() {
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg) = fixture(d.path());
    let out = d.path().join("o").to_string_lossy().into_owned();
    let one_line = |o: &Output| {
        assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
        let e = stderr(o);
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        e
    };
    // an override: named as given, not as a line of the composed text (was "line 60" of
    // a 39-line config)
    let o = ldpm_run(&[
        &tess,
        "--config",
        &cfg,
        "-o",
        &out,
        "-q",
        "--set",
        "time.safety=\"abc\"",
    ]);
    let e = one_line(&o);
    assert!(
        e.contains("--set time.safety=\"abc\"") && !e.contains("line "),
        "{e}"
    );
    // the second of two overrides
    let o = ldpm_run(&[
        &tess,
        "--config",
        &cfg,
        "-o",
        &out,
        "-q",
        "--set",
        "time.safety=0.5",
        "--set",
        "output.curve_every=\"x\"",
    ]);
    let e = one_line(&o);
    assert!(e.contains("--set output.curve_every=\"x\""), "{e}");
    // an unknown key of the preset: the preset is named (was: the run config)
    let preset = d.path().join("preset.toml");
    std::fs::write(
        &preset,
        "[material]\nE0 = 60000.0\nalpha = 0.25\nsigma_tt = 3.0\n",
    )
    .unwrap();
    let p = preset.to_string_lossy().into_owned();
    let o = ldpm_run(&[&tess, "--config", &cfg, "-m", &p, "-o", &out, "-q"]);
    let e = one_line(&o);
    assert!(
        e.contains("preset.toml: material.sigma_tt: unknown key"),
        "{e}"
    );
    assert!(!e.contains("run.toml"), "{e}");
    // an error of the config under a preset: the config's own line
    let good = d.path().join("good.toml");
    std::fs::write(&good, "[material]\nE0 = 60000.0\nalpha = 0.25\n").unwrap();
    let bad_cfg = d.path().join("bad.toml");
    let text = RUN.replace("t_end = 6e-5", "t_end = \"soon\"");
    let line = text.lines().position(|l| l.contains("soon")).unwrap() + 1;
    std::fs::write(&bad_cfg, &text).unwrap();
    let o = ldpm_run(&[
        &tess,
        "--config",
        &bad_cfg.to_string_lossy(),
        "-m",
        &good.to_string_lossy(),
        "-o",
        &out,
        "-q",
    ]);
    let e = one_line(&o);
    assert!(
        e.contains(&format!("bad.toml: line {line}:")),
        "want line {line}: {e}"
    );
}

#[test]
fn progress_follows_the_nearest_end_and_is_logged_without_a_terminal() {
    let mut c = ldpm_run::config::RunConfig::from_toml(RUN).unwrap();
    c.end.max_displacement = 2.0;
    c.end.post_peak_fraction = 0.8;
    let p = |t, d, load, peak| ldpm_run::run::progress_of(&c, t, 10, d, load, peak);
    // t_end = 6e-5 s: by time, by displacement, whichever is further
    assert!((p(3e-5, 0.1, 1.0, 1.0) - 0.5).abs() < 1e-12);
    assert!((p(3e-5, 1.5, 1.0, 1.0) - 0.75).abs() < 1e-12);
    // past the peak: the drop toward 80 % of it (at 90 %: half way)
    assert!((p(1e-6, 0.1, 90.0, 100.0) - 0.5).abs() < 1e-12);
    assert_eq!(p(1e-6, 0.1, 70.0, 100.0), 1.0);
    // the binary: a start-up line, then progress lines with an ETA (stderr is a pipe)
    let d = tempfile::tempdir().unwrap();
    let (tess, cfg) = fixture(d.path());
    let out = d.path().join("o").to_string_lossy().into_owned();
    let o = Command::new(env!("CARGO_BIN_EXE_ldpm-run"))
        .env(ldpm_formats::cli::PROGRESS_SECONDS_ENV, "1e-6")
        .args([
            &tess,
            "--config",
            &cfg,
            "-o",
            &out,
            "--set",
            "time.t_end=3e-4",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let first = e.lines().next().unwrap();
    for want in [
        "nodes",
        "facets",
        "dt ",
        "Gershgorin",
        "steps to time.t_end",
        "no checkpoints",
    ] {
        assert!(first.contains(want), "{want}: {first}");
    }
    let fractions: Vec<f64> = e
        .lines()
        .filter(|l| l.contains(" % step ") && l.contains("ETA"))
        .map(|l| {
            l.trim_start_matches("ldpm-run: ")
                .split(" %")
                .next()
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert!(fractions.len() >= 2, "{e}");
    assert!(fractions.windows(2).all(|w| w[0] <= w[1]), "{fractions:?}");
    // -q: nothing on stderr
    let o = ldpm_run(&[&tess, "--config", &cfg, "-o", &out, "-q"]);
    assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
}

#[test]
fn the_energy_balance_plots_from_curve_csv() {
    // a cube of the seed material crushed between steel platens: friction at the plates and
    // dissipation in the facets
    let d = tempfile::tempdir().unwrap();
    let tp = common::save_tess(
        d.path(),
        "cube.tess",
        &common::box_tess([24.0, 24.0, 24.0], 4.0, 5),
    );
    let cp = d.path().join("run.toml");
    let text = format!(
        "[time]\nt_end = 1e-4\n\n[output]\ncurve_every = 20\nno_vtk = true\n\n[end]\nkinetic_error = 0\nkinetic_warning = 1\n\n{}",
        common::steel_platens(1000.0, 2e-5)
    );
    std::fs::write(&cp, text).unwrap();
    let material = common::SEED_MATERIAL_PATH;
    let out = d.path().join("run");
    let o = ldpm_run(&[
        &tp,
        "-c",
        &cp.to_string_lossy(),
        "-m",
        material,
        "-o",
        &out.to_string_lossy(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("curve.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    let [kin, int, ext, damp, fric, diss, bal] = [
        "kinetic_Nmm",
        "internal_Nmm",
        "external_Nmm",
        "damping_Nmm",
        "friction_Nmm",
        "dissipated_Nmm",
        "balance_error",
    ]
    .map(col);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 10);
    for r in &rows[1..] {
        // the balance error of the row, recomputed from the row's own energy columns
        let stored = r[kin] + r[int] + r[damp] + r[fric];
        let err = (r[ext] - stored).abs() / r[ext].abs().max(stored.abs()).max(1e-30);
        assert!(
            (err - r[bal]).abs() <= 1e-3 * r[bal].abs() + 1e-12,
            "row {r:?}: balance {err:e} from the columns, {:e} written",
            r[bal]
        );
        assert!(r[diss] >= 0.0 && r[diss] <= r[int] * (1.0 + 1e-9), "{r:?}");
    }
    let last = rows.last().unwrap();
    assert!(
        last[fric] > 0.0,
        "the platens dissipated nothing by friction: {last:?}"
    );
    assert!(last[diss] > 0.0, "the facets dissipated nothing: {last:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let total = summary["analysis"]["dissipated_energy_Nmm"]
        .as_f64()
        .unwrap();
    assert!(
        (last[diss] - total).abs() <= 1e-6 * total,
        "curve {:e}, summary {total:e}",
        last[diss]
    );
}
