//! The speed-against-accuracy aggregation on hand-made case folders: errors against the
//! finest setting and against exact values, realizations, failed settings, outputs, bytes.
//! The aggregation fixtures address a plain `result.json`; the typed reports a study reads
//! by name (`summary.json`, `case.json`, …) are refused when they are not of their type.

use std::path::Path;

use mcstats::accuracy::{Spec, run, study};

fn case(root: &Path, name: &str, x: f64, series: &str, real: i64, exit: i64, peak: f64, cost: f64) {
    let d = root.join(name);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("case.json"),
        format!(
            r#"{{"x": {x}, "series": "{series}", "realization": {real}, "exit": {exit}, "wall_s": {cost}, "message": "unstable time step: at step 12"}}"#
        ),
    )
    .unwrap();
    if exit == 0 {
        std::fs::write(
            d.join("result.json"),
            format!(
                r#"{{"peak": {{"stress_MPa": {peak}, "slope": {}}}, "timings": {{"wall_to_peak_s": {cost}}}, "exact": -2.0}}"#,
                peak - 40.0
            ),
        )
        .unwrap();
    }
}

const SPEC: &str = r#"
[[study]]
name = "ts"
title = "time step"
x_label = "safety"
cost = "result.json#/timings/wall_to_peak_s"
reference = "min"
metrics = [
  { name = "F@P", value = "result.json#/peak/stress_MPa" },
  { name = "slope", value = "result.json#/peak/slope", exact = "result.json#/exact" },
  { name = "raw", value = "result.json#/peak/stress_MPa", error = false },
]
"#;

#[test]
fn errors_failures_and_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("cases");
    let ts = root.join("ts");
    case(&ts, "a", 0.3, "power", 1, 0, 40.0, 30.0);
    case(&ts, "b1", 0.9, "power", 1, 0, 41.0, 10.0);
    case(&ts, "b2", 0.9, "power", 2, 0, 43.0, 12.0);
    case(&ts, "c", 3.0, "power", 1, 1, 0.0, 0.5);
    let spec: Spec = toml::from_str(SPEC).unwrap();
    let r = study(&spec.study[0], &root).unwrap();
    assert_eq!(r.cases.len(), 4);
    assert_eq!(r.groups.len(), 3);
    let g = &r.groups;
    // reference: the smallest x
    assert!(g[0].reference && g[0].error[0] == 0.0);
    // 0.9: mean of 41 and 43 = 42, error 2/40
    assert_eq!(g[1].n, 2);
    assert!((g[1].mean[0] - 42.0).abs() < 1e-12);
    assert!((g[1].error[0] - 0.05).abs() < 1e-12, "{:?}", g[1]);
    // COV of (41, 43): sd √2 / 42
    assert!((g[1].cov[0] - 2f64.sqrt() / 42.0).abs() < 1e-12);
    assert!((g[1].cost - 11.0).abs() < 1e-12);
    // exact reference per case: slopes 1 and 3 against -2 → errors 1.5 and 2.5, mean 2
    assert!((g[1].error[1] - 2.0).abs() < 1e-12, "{:?}", g[1]);
    // the failed setting: no value, no error, its wall time as the cost, the message kept
    assert_eq!(g[2].failed, 1);
    assert!(g[2].mean[0].is_nan() && g[2].error[0].is_nan());
    assert!((g[2].cost - 0.5).abs() < 1e-12);
    assert!(g[2].message.contains("exit 1: unstable time step"));

    let out = dir.path().join("report");
    run(&spec, &root, &out).unwrap();
    for f in [
        "ts.md",
        "ts.csv",
        "ts.png",
        "ts.svg",
        "accuracy.md",
        "accuracy.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let md = std::fs::read_to_string(out.join("ts.md")).unwrap();
    assert!(
        md.contains("reference") && md.contains("**failed**"),
        "{md}"
    );
    // same inputs, same bytes
    let out2 = dir.path().join("report2");
    run(&spec, &root, &out2).unwrap();
    for f in ["ts.md", "ts.csv", "ts.png", "ts.svg", "accuracy.md"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(out2.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("cases");
    let spec: Spec = toml::from_str(SPEC).unwrap();
    // no cases yet
    let e = study(&spec.study[0], &root).unwrap_err().to_string();
    assert!(
        e.contains("run `make accuracy` first") || e.contains("No such file"),
        "{e}"
    );
    // a missing value names the file and the pointer
    let ts = root.join("ts");
    std::fs::create_dir_all(ts.join("a")).unwrap();
    std::fs::write(
        ts.join("a/case.json"),
        r#"{"x": 1, "series": "s", "realization": 1, "exit": 0, "wall_s": 1}"#,
    )
    .unwrap();
    std::fs::write(
        ts.join("a/result.json"),
        r#"{"timings": {"wall_to_peak_s": 1}}"#,
    )
    .unwrap();
    let e = study(&spec.study[0], &root).unwrap_err().to_string();
    assert!(
        e.contains("result.json") && e.contains("/peak/stress_MPa"),
        "{e}"
    );
    // a run's summary.json is read through RunSummary: a missing field is named, and a
    // summary of a newer format is refused, naming the file
    let on_summary = SPEC.replace("result.json", "summary.json");
    let sspec: Spec = toml::from_str(&on_summary).unwrap();
    std::fs::write(
        ts.join("a/summary.json"),
        r#"{"peak": {"stress_MPa": 1}, "timings": {"wall_to_peak_s": 1}}"#,
    )
    .unwrap();
    let e = study(&sspec.study[0], &root).unwrap_err().to_string();
    assert!(
        e.contains("summary.json") && e.contains("missing field 'peak.force_N'"),
        "{e}"
    );
    std::fs::write(
        ts.join("a/summary.json"),
        r#"{"format_version": 99, "peak": {"stress_MPa": 1}, "timings": {"wall_to_peak_s": 1}}"#,
    )
    .unwrap();
    let e = study(&sspec.study[0], &root).unwrap_err().to_string();
    assert!(
        e.contains("summary.json") && e.contains("format_version 99"),
        "{e}"
    );
    // case.json is read through its type: a missing field is named
    std::fs::write(
        ts.join("a/case.json"),
        r#"{"x": 1, "series": "s", "realization": 1, "wall_s": 1}"#,
    )
    .unwrap();
    let e = study(&spec.study[0], &root).unwrap_err().to_string();
    assert!(
        e.contains("case.json") && e.contains("missing field 'exit'"),
        "{e}"
    );
    // a bad reference rule
    let bad = SPEC.replace("reference = \"min\"", "reference = \"finest\"");
    let spec: Spec = toml::from_str(&bad).unwrap();
    let e = study(&spec.study[0], &root).unwrap_err().to_string();
    assert!(e.contains("\"min\" or \"max\""), "{e}");
}
