//! `pipelines/accuracy.mk` end to end on a few cases: the placement and fields studies at two
//! settings each, and the time-step study at the default step and at 3× the power-iteration
//! estimate (which must stop itself), reported by mcstats-accuracy with the failure marked.

use std::path::Path;
use std::process::Command;

use pipeline_tests::tool;

#[test]
fn accuracy_pipeline_runs_and_marks_the_failed_setting() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("acc");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let bin = tool("ldpm-run").parent().unwrap().to_path_buf();
    let o = Command::new("make")
        .current_dir(&root)
        .args(["-s", "-j", "1", "-f", "pipelines/accuracy.mk"])
        .arg(format!("BIN={}", bin.display()))
        .arg(format!("OUT={}", out.display()))
        .args([
            "SAFETY=0.9",
            "BEYOND=3.0",
            "GERSHGORIN_SAFETY=",
            "GAPS=0.1",
            "ATTEMPTS=10 1000",
            "PLACE_REPS=1 2",
            "FIELD_N=64 128",
            "FIELD_REPS=1 2",
            "timestep",
            "placement",
            "fields",
        ])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "make failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let case = |p: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("cases").join(p)).unwrap()).unwrap()
    };
    assert_eq!(case("timestep/power_0.9/case.json")["exit"], 0);
    let bad = case("timestep/fixed_3.0/case.json");
    assert_eq!(bad["exit"], 1, "{bad}");
    assert!(
        bad["message"]
            .as_str()
            .unwrap()
            .contains("unstable time step"),
        "{bad}"
    );
    let report = out.join("report");
    let accuracy = |only: &str| {
        Command::new(tool("mcstats-accuracy"))
            .arg("--spec")
            .arg(root.join("pipelines/configs/accuracy/studies.toml"))
            .arg("--cases")
            .arg(out.join("cases"))
            .arg("-o")
            .arg(&report)
            .args(["--only", only])
            .output()
            .unwrap()
    };
    let o = accuracy("timestep,placement,fields");
    assert!(
        o.status.success(),
        "mcstats-accuracy failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let md = std::fs::read_to_string(report.join("timestep.md")).unwrap();
    assert!(
        md.contains("**failed**") && md.contains("reference"),
        "{md}"
    );
    let pl = std::fs::read_to_string(report.join("placement.csv")).unwrap();
    // a larger attempt budget reaches at least as high a fraction (mean of two seeds)
    let fr: Vec<f64> = pl
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(5).unwrap().parse().unwrap())
        .collect();
    assert_eq!(fr.len(), 2, "{pl}");
    assert!(fr[1] > fr[0], "{pl}");
    for f in [
        "timestep.png",
        "placement.svg",
        "fields.png",
        "accuracy.json",
    ] {
        assert!(report.join(f).exists(), "{f}");
    }
    // an unknown study is a clear input error
    let o = accuracy("nosuch");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--only nosuch"));
}
