//! Every JSON report that crosses a stage boundary is read back through the `formats` type
//! its writer used: `place --report` (`PlaceReport`), `tessellate --report`
//! (`TessReportFile`), `mmed -o` (`MmedReportFile`), `rfgen info --json` (`ArtifactInfo`),
//! `rfgen spectrum --json` (`SpectrumReport`), `ldpm-run`'s `summary.json` (`RunSummary`).
//! Each carries its `format_version`; the values read are the ones the tool printed.

use std::path::Path;
use std::process::Command;

use ldpm_formats::report::field::{ArtifactInfo, SpectrumReport};
use ldpm_formats::report::mmed::MmedReportFile;
use ldpm_formats::report::place::PlaceReport;
use ldpm_formats::report::tess::TessReportFile;
use ldpm_formats::report::{Report, RunSummary, parse_json, read_json};
use pipeline_tests::{SMALL_RUN, run_tool as run, small_cube_place, tool};

fn stdout(name: &str, args: &[&str]) -> String {
    let o = Command::new(tool(name)).args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{name} {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn version_of(text: &str) -> u64 {
    let v: serde_json::Value = serde_json::from_str(text).unwrap();
    v["format_version"].as_u64().expect("format_version")
}

fn check_version<T: Report>(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    assert_eq!(
        version_of(&text),
        u64::from(T::VERSION),
        "{}",
        path.display()
    );
}

#[test]
fn reports_read_back_through_their_types() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    run(
        "rfgen",
        &[
            "random",
            "--n",
            "32",
            "--a",
            "3",
            "--seed",
            "4",
            "-q",
            "-o",
            &p("f.field"),
        ],
    );
    run(
        "rfgen",
        &[
            "random",
            "--dim",
            "2",
            "--n",
            "256",
            "--a",
            "3",
            "--convention",
            "power",
            "--seed",
            "2",
            "-q",
            "-o",
            &p("g.field"),
        ],
    );
    let info: ArtifactInfo = parse_json(
        &stdout("rfgen", &["info", &p("f.field"), "--json"]),
        Path::new("info"),
    )
    .unwrap();
    assert_eq!((info.kind.as_str(), info.artifact_version), ("field", 1));
    assert_eq!(info.field.as_ref().map(|f| f.shape), Some([32, 32, 32]));
    let spectrum_text = stdout("rfgen", &["spectrum", &p("f.field"), "--json"]);
    let spectrum: SpectrumReport = parse_json(&spectrum_text, Path::new("spectrum")).unwrap();
    assert!(
        spectrum.slope.is_some() && spectrum.shells > 3,
        "{spectrum:?}"
    );
    assert_eq!(
        version_of(&spectrum_text),
        u64::from(SpectrumReport::VERSION)
    );

    let (field, particles, place_json) = (p("f.field"), p("c.particles"), p("place.json"));
    run(
        "place",
        &small_cube_place(&field, &particles, &["--report", &place_json]),
    );
    let place: PlaceReport = read_json(Path::new(&p("place.json"))).unwrap();
    check_version::<PlaceReport>(Path::new(&p("place.json")));
    assert_eq!(place.scheme, "pggf");
    assert!(
        place.counts.interior > 0 && place.field.is_some(),
        "{place:?}"
    );

    run(
        "tessellate",
        &[
            &p("c.particles"),
            "-o",
            &p("c.tess"),
            "-q",
            "--report",
            &p("tess.json"),
        ],
    );
    let tess: TessReportFile = read_json(Path::new(&p("tess.json"))).unwrap();
    check_version::<TessReportFile>(Path::new(&p("tess.json")));
    assert_eq!(tess.report.facets, 12 * tess.report.tets);
    assert_eq!(tess.report.nodes, place.counts.total);

    run("mmed", &[&p("g.field"), "-q", "-o", &p("mmed.json")]);
    let mmed: MmedReportFile = read_json(Path::new(&p("mmed.json"))).unwrap();
    check_version::<MmedReportFile>(Path::new(&p("mmed.json")));
    assert_eq!(mmed.circles.len(), mmed.report.components.kept);
    assert!((mmed.report.ral - mmed.report.mmed_px / mmed.report.side_px as f64).abs() < 1e-12);

    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mat = root.join("pipelines/configs/materials/seed.toml");
    std::fs::write(dir.path().join("run.toml"), SMALL_RUN).unwrap();
    run(
        "ldpm-run",
        &[
            &p("c.tess"),
            "--material",
            &mat.to_string_lossy(),
            "--config",
            &p("run.toml"),
            "-o",
            &p("run"),
            "-q",
        ],
    );
    let summary: RunSummary = read_json(&dir.path().join("run/summary.json")).unwrap();
    check_version::<RunSummary>(&dir.path().join("run/summary.json"));
    assert!(summary.steps > 0);
}
