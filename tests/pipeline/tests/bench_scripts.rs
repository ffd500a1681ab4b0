//! Every benchmark script end to end at tiny sizes (`BENCH_SMOKE=1 bash bench/run.sh`): a
//! renamed JSON field, a changed flag or a refused configuration breaks `make bench` long
//! before anyone reruns it at full size. The figures mean nothing here; what is checked is
//! that every section is there and every table is whole: each row has its header's cells,
//! none empty, no `nan`, `inf`, `None` or `null` in any cell, no Python traceback.
//!
//! The scripts run the tools and examples that `cargo test` has built (`BENCH_BUILD=0`,
//! `BIN` = this profile's directory). Peers run where they are installed (`bench/.venv`,
//! tetgen, yade) and are left out otherwise; when one ran, the suite runs a second time
//! with `BENCH_PEERS=0`, so both paths of every script are exercised on a machine with the
//! peers, and the no-peer path everywhere. The scripts need `bash` and `python3` (standard
//! library only). Without python3 both tests skip with a message on stderr, so `make test`
//! needs only Rust; `LDPMKIT_REQUIRE_BENCH=1` turns the skip into a failure, as `.ci/run`
//! does once it has installed python3.

use std::path::{Path, PathBuf};
use std::process::Command;

use pipeline_tests::tool;

/// The section headings `bench/run.sh` must write, one per table.
const SECTIONS: &[&str] = &[
    "### rfgen random",
    "### mmed measure (2D",
    "### mmed measure --detector surf",
    "### place (seed mix",
    "### tessellate: Delaunay tetrahedralization",
    "### tessellate: seed specimens end to end",
    "### ldpm-run facet throughput",
    "### ldpm-run: seed specimens to their peaks",
    "### Files of the seed cube",
    "### mcstats (600 synthetic run directories",
];

/// What each script writes when its peer is not there.
const PEER_ABSENT: &[&str] = &[
    "numpy: not installed here",
    "Peer: scikit-image and SciPy are not installed here",
    "blob_doh: scikit-image is not installed here",
    "CGAL not installed here",
    "TetGen: not installed here",
    "Yade is not installed here",
    "Peer: NumPy and SciPy are not installed here",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// Runs the whole bench suite at smoke size; returns the Markdown it wrote.
fn bin_dir() -> PathBuf {
    tool("rfgen").parent().unwrap().to_path_buf()
}

/// False (after saying so) where python3 is missing and the skip is allowed.
fn python_available(test: &str) -> bool {
    let ok = Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        let reason = "the bench scripts need python3 (its standard library only)";
        if std::env::var("LDPMKIT_REQUIRE_BENCH").is_ok_and(|v| v == "1") {
            panic!("{test} was skipped although LDPMKIT_REQUIRE_BENCH=1: {reason}");
        }
        eprintln!("SKIPPED {test}: {reason}");
    }
    ok
}

fn run_suite(peers: bool) -> String {
    let bin = bin_dir();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("BENCHMARKS.md");
    let o = Command::new("bash")
        .arg("bench/run.sh")
        .current_dir(root())
        .env("BENCH_SMOKE", "1")
        .env("BENCH_BUILD", "0")
        .env("BENCH_PEERS", if peers { "1" } else { "0" })
        .env("BENCH_OUT", &out)
        .env("BIN", &bin)
        .output()
        .expect("bash must be installed to run bench/run.sh");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "BENCH_SMOKE=1 bash bench/run.sh (peers {peers}) failed:\n{stderr}"
    );
    assert!(
        !stderr.contains("Traceback"),
        "a Python step of the bench failed:\n{stderr}"
    );
    std::fs::read_to_string(&out).unwrap()
}

/// The cells of one Markdown table row (`| a | b |` gives ["a", "b"]).
fn cells(line: &str) -> Vec<&str> {
    let inner = line.trim().trim_start_matches('|').trim_end_matches('|');
    inner.split('|').map(str::trim).collect()
}

/// Checks the report: every section present once, every table whole; returns the number of
/// data rows.
fn check_report(md: &str, label: &str) -> usize {
    assert!(
        md.starts_with("# Benchmarks") && md.contains("BENCH_SMOKE=1"),
        "{label}: not a smoke report:\n{md}"
    );
    for key in [
        "- date: ",
        "- machine: ",
        "- commit: ",
        "Other runnable processes at the end",
    ] {
        assert!(md.contains(key), "{label}: no `{key}` line");
    }
    for s in SECTIONS {
        assert_eq!(
            md.matches(s).count(),
            1,
            "{label}: section `{s}` should appear once:\n{md}"
        );
    }
    let lines: Vec<&str> = md.lines().collect();
    let mut rows = 0;
    let mut i = 0;
    while i < lines.len() {
        if !lines[i].starts_with('|') {
            i += 1;
            continue;
        }
        let header = cells(lines[i]);
        assert!(
            lines.get(i + 1).is_some_and(|l| l.starts_with("|---")),
            "{label}: table header without a separator: {}",
            lines[i]
        );
        let mut j = i + 2;
        let mut body = 0;
        while j < lines.len() && lines[j].starts_with('|') {
            let row = cells(lines[j]);
            assert_eq!(
                row.len(),
                header.len(),
                "{label}: row has {} cells, its header {}:\n{}\n{}",
                row.len(),
                header.len(),
                lines[i],
                lines[j]
            );
            for c in &row {
                let lower = c.to_lowercase();
                assert!(!c.is_empty(), "{label}: empty cell in {}", lines[j]);
                for bad in ["nan", "inf", "none", "null"] {
                    assert!(
                        !lower
                            .split(|ch: char| !ch.is_alphanumeric())
                            .any(|w| w == bad),
                        "{label}: `{bad}` in {}",
                        lines[j]
                    );
                }
            }
            body += 1;
            j += 1;
        }
        assert!(body > 0, "{label}: table without rows: {}", lines[i]);
        rows += body;
        i = j;
    }
    rows
}

#[test]
fn every_bench_script_runs_end_to_end_at_smoke_size() {
    if !python_available("every_bench_script_runs_end_to_end_at_smoke_size") {
        return;
    }
    let md = run_suite(true);
    let rows = check_report(&md, "peers as installed");
    // rfgen 2, mmed 2 + 2, place 3, tessellate 2 + 2, ldpm-run 8 (elastic: scalar only) + 6 (the bandwidth bound)
    // + 3, files 7, mcstats 3
    assert_eq!(rows, 40, "unexpected number of table rows:\n{md}");
    let ran: Vec<&str> = PEER_ABSENT
        .iter()
        .filter(|m| !md.contains(*m))
        .copied()
        .collect();
    if !ran.is_empty() {
        let bare = run_suite(false);
        assert_eq!(check_report(&bare, "BENCH_PEERS=0"), rows);
        for m in PEER_ABSENT {
            let m = if m.starts_with("Yade") {
                "Yade left out"
            } else {
                m
            };
            assert!(bare.contains(m), "BENCH_PEERS=0: no `{m}`:\n{bare}");
        }
    }
}

#[test]
fn compare_builds_runs_end_to_end_at_smoke_size() {
    let bin = bin_dir();
    let o = Command::new("bash")
        .arg("bench/compare_builds.sh")
        .arg(&bin)
        .arg(&bin)
        .arg("1")
        .current_dir(root())
        .env("BENCH_SMOKE", "1")
        .output()
        .expect("bash must be installed to run bench/compare_builds.sh");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "BENCH_SMOKE=1 bash bench/compare_builds.sh failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // the table alone on stdout: header, separator, one row per case (the mcstats case only
    // where a demo's runs are on disk)
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines.len() == 8 || lines.len() == 9, "{stdout}");
    for l in &lines[2..] {
        let c = cells(l);
        assert_eq!(c.len(), 4, "{l}");
        for x in &c[1..] {
            let v: f64 = x
                .parse()
                .unwrap_or_else(|_| panic!("not a number: `{x}` in {l}"));
            assert!(v.is_finite() && v > 0.0, "{l}");
        }
    }
}
