//! The whole `make demo` against a recorded manifest, byte for byte: every artifact, VTK
//! file, CSV table and chart, and every JSON report after removing its wall-clock timings.
//! A refactor must leave the manifest unchanged; a change that means to alter outputs
//! rewrites it (`GOLDEN_UPDATE=1 cargo test --release -p pipeline-tests --test demo_golden`)
//! and says why in its commit. `GOLDEN_BIN=DIR` runs the tools of another build (to
//! record the manifest of the commit before a refactor with that commit's binaries);
//! `GOLDEN_REUSE=1` with `GOLDEN_UPDATE=1` records the outputs the last run left in
//! `target/golden-demo` instead of running the demo again.
//!
//! The demo runs into `target/golden-demo` (relative to the repository root: artifact
//! provenance records paths as given, so the path is part of the bytes). What is left out
//! of the comparison: console logs (`*.log`), the timing keys of JSON reports
//! ([`TIMING_KEYS`]) and the timing columns of `runs.csv` ([`TIMING_COLUMNS`]); the
//! repository's absolute path reads as `<ROOT>` in `campaign.knobs`, in run directories'
//! `tessellation.path` and in JSON reports (`inputs.json` records absolute paths).
//!
//! The manifest was recorded on x86-64 Linux with this workspace's pinned dependencies;
//! another libm can change the last bits of transcendental functions, and then the demo
//! has to be re-recorded there before it can guard a refactor.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use pipeline_tests::tool;

const OUT: &str = "target/golden-demo";
const MANIFEST: &str = "tests/pipeline/golden/demo.manifest";
/// JSON keys (at any depth) that hold wall-clock times.
const TIMING_KEYS: &[&str] = &[
    "timings",
    "timings_ms",
    "wall_s",
    "process_s",
    "vtk_s",
    "write_s",
];
/// `runs.csv` columns that hold wall-clock times.
const TIMING_COLUMNS: &[&str] = &["wall_s", "per_step_s", "ns_per_facet_step"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn strip_timings(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !TIMING_KEYS.contains(&k.as_str()));
            m.values_mut().for_each(strip_timings);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_timings),
        _ => {}
    }
}

fn strip_columns(text: &str) -> String {
    let mut lines = text.lines();
    let Some(head) = lines.next() else {
        return String::new();
    };
    let keep: Vec<bool> = head
        .split(',')
        .map(|c| !TIMING_COLUMNS.contains(&c))
        .collect();
    let pick = |l: &str| {
        // the quoted `group` column holds commas: split on commas outside quotes
        let (mut cells, mut cur, mut quoted) = (Vec::new(), String::new(), false);
        for ch in l.chars() {
            match ch {
                '"' => {
                    quoted = !quoted;
                    cur.push(ch);
                }
                ',' if !quoted => cells.push(std::mem::take(&mut cur)),
                _ => cur.push(ch),
            }
        }
        cells.push(cur);
        cells
            .into_iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(c, _)| c)
            .collect::<Vec<_>>()
            .join(",")
    };
    std::iter::once(head)
        .chain(lines)
        .map(pick)
        .collect::<Vec<_>>()
        .join("\n")
}

/// The bytes of `path` that the comparison sees (`None`: left out).
fn normalised(path: &Path, root: &Path) -> Option<Vec<u8>> {
    let name = path.file_name()?.to_str()?;
    let bytes = std::fs::read(path).unwrap();
    // run directories record absolute paths (inputs.json, tessellation.path)
    let rooted = |b: Vec<u8>| {
        String::from_utf8(b)
            .unwrap()
            .replace(&root.display().to_string(), "<ROOT>")
            .into_bytes()
    };
    match path.extension().and_then(|e| e.to_str()) {
        Some("log") => None,
        Some("json") => {
            let mut v: serde_json::Value = serde_json::from_slice(&rooted(bytes))
                .unwrap_or_else(|e| panic!("{}: not JSON: {e}", path.display()));
            strip_timings(&mut v);
            Some(v.to_string().into_bytes())
        }
        Some("knobs") | Some("path") => Some(rooted(bytes)),
        _ if name == "runs.csv" => {
            Some(strip_columns(std::str::from_utf8(&bytes).unwrap()).into_bytes())
        }
        _ => Some(bytes),
    }
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// `relative path → xxh3-128 of the normalised bytes`.
fn fingerprint(out: &Path, root: &Path) -> BTreeMap<String, String> {
    let mut files = Vec::new();
    walk(out, &mut files);
    files
        .iter()
        .filter_map(|p| {
            let rel = p.strip_prefix(out).unwrap().to_string_lossy().into_owned();
            normalised(p, root).map(|b| (rel, format!("{:032x}", xxhash_rust::xxh3::xxh3_128(&b))))
        })
        .collect()
}

fn parse_manifest(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| l.split_once("  "))
        .map(|(h, p)| (p.to_string(), h.to_string()))
        .collect()
}

#[test]
fn the_whole_demo_matches_its_recorded_manifest() {
    let root = root();
    // GOLDEN_BIN: another build's binaries (to record the manifest of the commit before a
    // refactor with that commit's tools)
    let bin = std::env::var_os("GOLDEN_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| tool("ldpm-run").parent().unwrap().to_path_buf());
    let out = root.join(OUT);
    // GOLDEN_REUSE=1 (with GOLDEN_UPDATE): record the outputs of the last run, once its
    // failure has shown that exactly the intended files changed
    let reuse = std::env::var_os("GOLDEN_REUSE").is_some() && out.exists();
    if out.exists() && !reuse {
        std::fs::remove_dir_all(&out).unwrap();
    }
    if !reuse {
        let o = Command::new("make")
            .current_dir(&root)
            .args(["--no-print-directory", "-j", "2", "-f", "pipelines/demo.mk"])
            .arg(format!("BIN={}", bin.display()))
            .arg(format!("OUT={OUT}"))
            .output()
            .expect("make");
        assert!(
            o.status.success(),
            "the demo failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let now = fingerprint(&out, &root);
    let manifest = root.join(MANIFEST);
    if std::env::var_os("GOLDEN_UPDATE").is_some() {
        let mut text = String::from(
            "# make demo's outputs, normalised as tests/pipeline/tests/demo_golden.rs says\n\
             # (xxh3-128 of each file; JSON without timings). Regenerate after an intended change:\n\
             # GOLDEN_UPDATE=1 cargo test --release -p pipeline-tests --test demo_golden\n",
        );
        for (p, h) in &now {
            text.push_str(&format!("{h}  {p}\n"));
        }
        std::fs::write(&manifest, text).unwrap();
        return;
    }
    let want = parse_manifest(&std::fs::read_to_string(&manifest).unwrap());
    let mut problems = Vec::new();
    for (p, h) in &want {
        match now.get(p) {
            None => problems.push(format!("missing: {p}")),
            Some(g) if g != h => problems.push(format!("changed: {p}")),
            _ => {}
        }
    }
    problems.extend(
        now.keys()
            .filter(|p| !want.contains_key(*p))
            .map(|p| format!("new: {p}")),
    );
    assert!(
        problems.is_empty(),
        "{} of {} demo outputs differ from {MANIFEST} (first 30 below); outputs kept in {OUT}. \
         If the change is intended, regenerate the manifest (see the test's doc):\n{}",
        problems.len(),
        want.len(),
        problems
            .iter()
            .take(30)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert!(want.len() > 300, "the manifest lists {} files", want.len());
}

#[test]
fn the_normaliser_drops_timings_and_nothing_else() {
    let mut v = serde_json::json!({"peak": {"force_N": 1.0}, "timings": {"wall_s": 2.0},
        "groups": [{"wall_s": {"mean": 1.0}, "fp": 3.0}]});
    strip_timings(&mut v);
    assert_eq!(
        v,
        serde_json::json!({"peak": {"force_N": 1.0}, "groups": [{"fp": 3.0}]})
    );
    let csv = "dir,group,fp,wall_s,ns_per_facet_step,steps\nr1,\"a=1,b=2\",3.5,6.1,100.2,40\n";
    assert_eq!(
        strip_columns(csv),
        "dir,group,fp,steps\nr1,\"a=1,b=2\",3.5,40"
    );
}
