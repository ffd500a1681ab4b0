//! The campaign pipelines with the real tools: `make -n -f pipelines/paper.mk` plans the seed's
//! 600 simulations; a tiny campaign runs end to end (rfgen → place → tessellate → ldpm-run →
//! mcstats), restarts redo only what is missing; and the same campaign on a single-node Slurm
//! on localhost (skipped, with the reason printed, where Slurm cannot run; set
//! LDPMKIT_REQUIRE_SLURM=1 to turn a skip into a failure, as `.ci/run` does once it has
//! installed Slurm).
//!
//! The tiny campaigns need the release binaries of every tool next to mcstats'
//! (`cargo test --release --workspace` builds them; so does `cargo build --release --workspace`).

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn bin_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_BIN_EXE_mcstats"))
        .parent()
        .unwrap()
        .to_path_buf();
    for t in ["rfgen", "place", "tessellate", "ldpm-run"] {
        assert!(
            dir.join(t).is_file(),
            "{} is missing: build every tool first (cargo build --release --workspace --bins)",
            dir.join(t).display()
        );
    }
    dir
}

fn make(args: &[&str]) -> std::process::Output {
    Command::new("make")
        .arg("--no-print-directory")
        .arg("-f")
        .arg(root().join("pipelines/paper.mk"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("make runs")
}

#[test]
fn paper_mk_plans_the_seeds_600_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = format!("OUT={}", tmp.path().join("paper").display());
    let o = make(&["-n", &out]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let runs: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.contains("/ldpm-run "))
        .collect();
    assert_eq!(runs.len(), 600, "the seed's 600 simulations");
    // 600 distinct run directories, 20 (or 40) realizations per configuration
    let dirs: BTreeSet<&str> = runs
        .iter()
        .map(|l| l.split(" -o ").nth(1).unwrap().split(' ').next().unwrap())
        .collect();
    assert_eq!(dirs.len(), 600);
    let count = |pat: &str| runs.iter().filter(|l| l.contains(pat)).count();
    assert_eq!(count("--tag geometry=beam "), 200, "beam: (1 + 6 + 3) × 20");
    assert_eq!(
        count("--tag geometry=cylinder "),
        220,
        "cylinder: (1 + 6 + 2) × 20 + 40"
    );
    assert_eq!(count("--tag geometry=cube "), 180, "cube: (1 + 6 + 2) × 20");
    assert_eq!(count("--tag scheme=irpp "), 60);
    assert_eq!(count("--tag scheme=pggf-r "), 360);
    assert_eq!(count("--tag scheme=pggf-g "), 180);
    assert_eq!(count("--tag study=sample-size "), 40);
    for a in ["1.0", "1.5", "2.0", "2.5", "3.0", "3.5"] {
        assert_eq!(count(&format!("--tag a={a} ")), 60, "a = {a}");
    }
    for (d, n) in [("Ax", 40), ("Tr", 80), ("Y+", 20), ("Z+", 20), ("Z-", 20)] {
        assert_eq!(count(&format!("--tag direction={d} ")), n, "{d}");
    }
    assert_eq!(count("--tag realization=40 "), 1);
    assert_eq!(
        count("--tag realization=20 "),
        28 + 1,
        "28 configurations and the study"
    );
    // the chain of every realization, and the random fields in the power convention
    let n = |pat: &str| lines.iter().filter(|l| l.contains(pat)).count();
    assert_eq!(n("/place "), 600);
    assert_eq!(n("/tessellate "), 600);
    assert_eq!(n("/rfgen random "), 360);
    assert_eq!(n("--convention power"), 360);
    assert_eq!(
        n("/rfgen gradient "),
        7,
        "beam Y+ Z+ Z-, cylinder Ax Tr, cube Ax Tr"
    );
    assert_eq!(n("/mcstats "), 2, "the campaign and the sample-size study");
    assert_eq!(n("--subsample"), 1);
    // the count target agrees
    let o = make(&["count", &out]);
    let c = String::from_utf8(o.stdout).unwrap();
    assert!(c.starts_with("runs: 600 (560 campaign + 40 sample-size study); random fields: 360; gradient fields: 7; done: 0"), "{c}");
    // knobs shrink it: REPS, GEOMETRIES, SCHEMES, A_VALUES, SS_REPS
    let o = make(&[
        "count",
        &out,
        "REPS=3",
        "GEOMETRIES=cube beam",
        "SCHEMES=irpp pggf-r",
        "A_VALUES=2.0 3.0",
        "SS_REPS=0",
    ]);
    let c = String::from_utf8(o.stdout).unwrap();
    assert!(
        c.starts_with(
            "runs: 18 (18 campaign + 0 sample-size study); random fields: 12; gradient fields: 0;"
        ),
        "{c}"
    );
}

fn run_tiny(out: &Path) {
    let bin = bin_dir();
    let o = Command::new("bash")
        .arg(root().join("tests/campaign/tiny.sh"))
        .arg(out)
        .arg(&bin)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "tiny campaign failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

const TINY: [&str; 10] = [
    "GEOMETRIES=beam cube",
    "REPS=2",
    "A_VALUES=2.0 3.0",
    "SS_REPS=5",
    "SCALE=0.15",
    "D0=5",
    "DA=6",
    "SPEED=20",
    "FIELD_N=32",
    "VTK=no",
];

fn tiny_make(out: &Path, extra: &[&str]) -> std::process::Output {
    let o = format!("OUT={}", out.display());
    let b = format!("BIN={}", bin_dir().display());
    let mut args: Vec<&str> = vec![&o, &b, "CURVE_EVERY=20"];
    args.extend_from_slice(&TINY);
    args.extend_from_slice(extra);
    make(&args)
}

/// `ADAPTIVE=1` (issue 18): beams are coarsened (`place coarsen`) from the fully fine beam of
/// the same seed with the zoned specimen config, its zones' d0 set to D0 and their bounds
/// scaled, ADAPTIVE_D0 = min(3 D0, 2 DA/3) elsewhere; their runs
/// read the yoke with a wider radius and are tagged; cubes stay as they are (D0 = 5, DA = 18:
/// ADAPTIVE_D0 = 12).
#[test]
fn adaptive_beams_get_scaled_zones_and_the_coarse_d0() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("adaptive");
    // make with the adaptive campaign's knobs and `extra`, which must succeed
    let run = |extra: &[&str]| {
        let out = format!("OUT={}", out.display());
        let mut a = vec![
            out.as_str(),
            "ADAPTIVE=1",
            "SCALE=0.5",
            "D0=5",
            "REPS=2",
            "GEOMETRIES=beam cube",
            "SCHEMES=irpp",
            "SS_REPS=0",
        ];
        a.extend_from_slice(extra);
        let o = make(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o
    };
    let spec = out.join("configs/beam.specimen.toml");
    run(&[spec.to_str().unwrap()]);
    let text = fs::read_to_string(&spec).unwrap();
    // the seed's fine zone x in [125, 275] and support box z in [0, 20], halved; zone d0 = D0
    for want in [
        "lx = 200",
        "x = [62.5, 137.5]",
        "x = [17.5, 32.5]",
        "z = [0, 10]",
        "d0 = 5\n",
    ] {
        assert!(text.contains(want), "{want} in:\n{text}");
    }
    assert!(!text.contains("d0 = 4.0"), "{text}");
    let plan = String::from_utf8(run(&["-n"]).stdout).unwrap();
    let lines = |pat: &str| -> Vec<&str> { plan.lines().filter(|l| l.contains(pat)).collect() };
    let beam_place = lines("/place --config");
    assert!(
        beam_place.iter().any(|l| l.contains("beam.fine.toml")
            && l.contains("--d0 5 ")
            && l.contains("place coarsen")
            && l.contains("beam.specimen.toml")
            && l.contains("--d0 12 ")),
        "{plan}"
    );
    // the fine set it is coarsened from is the fine campaign's: the same seed
    let fine_seed = |l: &str| {
        l.split("--seed ")
            .nth(1)
            .map(|t| t.split(' ').next().unwrap().to_string())
    };
    let plain = String::from_utf8(
        make(&[
            &format!("OUT={}", tmp.path().join("fine").display()),
            "SCALE=0.5",
            "D0=5",
            "REPS=2",
            "GEOMETRIES=beam",
            "SCHEMES=irpp",
            "SS_REPS=0",
            "-n",
        ])
        .stdout,
    )
    .unwrap();
    let seeds = |text: &str| -> Vec<Option<String>> {
        text.lines()
            .filter(|l| l.contains("/place --config"))
            .map(fine_seed)
            .collect()
    };
    assert_eq!(
        seeds(&plain),
        seeds(
            &plan
                .lines()
                .filter(|l| l.contains("beam.fine.toml"))
                .collect::<Vec<_>>()
                .join("\n")
        )
    );
    assert!(
        beam_place
            .iter()
            .any(|l| l.contains("cube.specimen.toml") && l.contains("--d0 5 ")),
        "{plan}"
    );
    let runs = lines("/ldpm-run ");
    let beams: Vec<&&str> = runs
        .iter()
        .filter(|l| l.contains("--tag geometry=beam "))
        .collect();
    assert_eq!(beams.len(), 2);
    assert!(
        beams
            .iter()
            .all(|l| l.contains("--tag model=adaptive") && l.contains("--set gauge.0.radius=18")),
        "{plan}"
    );
    assert!(
        runs.iter()
            .filter(|l| l.contains("--tag geometry=cube "))
            .all(|l| !l.contains("model=adaptive"))
    );
}

#[test]
fn tiny_campaign_end_to_end_and_restart() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("tiny");
    run_tiny(&out);
    // the table: 11 configurations of 2 runs, normalized by IRPP; the study of 5
    let md = fs::read_to_string(out.join("stats/table.md")).unwrap();
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| geometry="))
        .collect();
    assert_eq!(rows.len(), 11 + 6, "11 groups and 6 beam crack rows:\n{md}");
    assert!(
        rows.iter()
            .take(11)
            .all(|r| r.split('|').nth(2).unwrap().trim() == "2"),
        "{md}"
    );
    assert!(md.contains("| geometry=cube,scheme=irpp | 2 |"));
    let stats: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("stats/stats.json")).unwrap()).unwrap();
    let groups = stats["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 11);
    for g in groups {
        let fp = g["fp"]["mean"].as_f64().unwrap();
        let dp = g["dp"]["mean"].as_f64().unwrap();
        assert!(fp > 0.0 && dp > 0.0, "{}", g["label"]);
        if g["test"] == "bending" {
            assert_eq!(g["fp"]["unit"], "kN");
            assert!(g["crack"]["found"].as_u64().unwrap() >= 1, "{}", g["label"]);
        } else {
            assert_eq!(g["fp"]["unit"], "MPa");
            // a nominal strain at peak of a concrete specimen: well below 1 %
            assert!(dp < 0.01, "{}", g["label"]);
        }
        assert!(g["reference"].as_str().unwrap().ends_with("scheme=irpp"));
    }
    let study: serde_json::Value = serde_json::from_str(
        &fs::read_to_string(out.join("stats/sample-size/stats.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(study["groups"][0]["n"], 5);
    assert_eq!(
        study["groups"][0]["subsampling"][0]["rows"]
            .as_array()
            .unwrap()
            .len(),
        2,
        "k = 2, 3"
    );

    // finished: `make -q` agrees, and `make -n` has nothing to do
    assert!(
        tiny_make(&out, &["-q"]).status.success(),
        "a finished campaign is up to date"
    );
    // an interrupted campaign: one run and one placement lost
    let lost_run = out.join("runs/cube/irpp/r002/summary.json");
    let before = fs::read_to_string(&lost_run).unwrap();
    fs::remove_file(&lost_run).unwrap();
    fs::remove_file(out.join("particles/beam/pggf-r_a3.0/r001.particles")).unwrap();
    let o = tiny_make(&out, &["-n"]);
    let plan = String::from_utf8(o.stdout).unwrap();
    let tools: Vec<&str> = plan
        .lines()
        .filter_map(|l| {
            [
                "/rfgen ",
                "/place ",
                "/tessellate ",
                "/ldpm-run ",
                "/mcstats ",
            ]
            .into_iter()
            .find(|t| l.contains(t))
        })
        .collect();
    assert_eq!(
        tools,
        vec![
            "/place ",
            "/tessellate ",
            "/ldpm-run ",
            "/ldpm-run ",
            "/mcstats "
        ],
        "only the lost chains and the statistics are redone:\n{plan}"
    );
    let o = tiny_make(&out, &["-s"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // the redone run is the same run (seeded, deterministic), apart from its timings
    let after = fs::read_to_string(&lost_run).unwrap();
    let peak = |s: &str| {
        let v: serde_json::Value = serde_json::from_str(s).unwrap();
        (v["peak"].clone(), v["steps"].clone(), v["tags"].clone())
    };
    assert_eq!(peak(&before), peak(&after));
    assert!(tiny_make(&out, &["-q"]).status.success());
    // a knob that changes the physics redoes everything
    let o = tiny_make(&out, &["-n", "SEED=7"]);
    let plan = String::from_utf8(o.stdout).unwrap();
    assert_eq!(
        plan.lines().filter(|l| l.contains("/ldpm-run ")).count(),
        27
    );
}

#[test]
fn slurm_campaign_on_localhost() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = bin_dir();
    let o = Command::new("bash")
        .arg(root().join("tests/campaign/slurm.sh"))
        .arg(tmp.path())
        .arg(&bin)
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    if o.status.code() == Some(77) {
        let reason = err.lines().last().unwrap_or("no reason given");
        if std::env::var("LDPMKIT_REQUIRE_SLURM").is_ok_and(|v| v == "1") {
            panic!("the Slurm test was skipped although LDPMKIT_REQUIRE_SLURM=1: {reason}");
        }
        eprintln!("SKIPPED slurm_campaign_on_localhost: {reason}");
        return;
    }
    assert!(
        o.status.success(),
        "Slurm campaign failed:\n{}\n{err}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("slurm.sh: passed"));
    assert!(tmp.path().join("campaign/stats/table.md").is_file());
}
