//! `ldpm-run --pilot` (issue 18): an elastic pass of a coarse model to the expected peak load
//! proposes fine zones where the facets reach their strength, or the whole specimen.

mod common;

use std::path::{Path, PathBuf};

use ldpm_formats::provenance::Provenance;
use ldpm_formats::report::pilot::{PilotReport, REPORT, ZONES};
use ldpm_run::run::RunOptions;
use ldpm_run::stage::{self, ExpectedPeak, Fresh, PilotJob, StageError};

/// The seed's material (Table 2, σ_t = 2.54 MPa), as the pipelines run it.
fn material() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pipelines/configs/materials/seed.toml")
}

/// The pass's time and output settings, shared by both specimens.
const PASS: &str =
    "[time]\nt_end = 0.02\nmass_scaling = 16.0\n\n[output]\ncurve_every = 50\nno_vtk = true\n\n";

/// A 240 × 40 × 40 mm beam on Ø10 mm rollers at x = 20 and 220 mm, loaded through a 10 mm
/// head plate at mid-span: the seed beam's set-up, more slender.
fn beam_run() -> String {
    PASS.to_string()
        + r#"[loading]
plate = "head"

[[roller]]
name = "left"
center = [20.0, 20.0, -5.0]
radius = 5.0
support = "pinned"

[[roller]]
name = "right"
center = [220.0, 20.0, -5.0]
radius = 5.0

[[plate]]
name = "head"
set = "z+"
within = [[115.0, -1.0, 39.0], [125.0, 41.0, 41.0]]
axis = "z"
mode = "contact"
velocity = -2.0
ramp = 1e-3
"#
}

/// A 60 mm cube between frictionless platens.
fn cube_run() -> String {
    PASS.to_string() + &common::frictionless_platens(4.0, 1e-3)
}

fn write_tess(dir: &Path, name: &str, size: [f64; 3], d0: f64, da: f64) -> PathBuf {
    let tess = common::placed_prism(size, d0, da, 3);
    let path = dir.join(name);
    ldpm_formats::container::save(&path, &Provenance::new("test", "0", "", None), &tess).unwrap();
    path
}

fn job(dir: &Path, tess: &Path, run: &str, load: f64, fine_d0: f64, out: &str) -> PilotJob {
    std::fs::write(dir.join("run.toml"), run).unwrap();
    PilotJob {
        fresh: Fresh {
            tess: tess.to_path_buf(),
            config: dir.join("run.toml"),
            material: Some(material()),
            overrides: Vec::new(),
            dir: dir.join(out),
            tags: Default::default(),
        },
        options: RunOptions::default(),
        expected_peak: ExpectedPeak::Load(load),
        fine_d0,
        threshold: None,
        pad: None,
    }
}

fn inside(z: &ldpm_formats::report::pilot::PilotZone, p: [f64; 3]) -> bool {
    [z.x, z.y, z.z]
        .iter()
        .zip(p)
        .all(|(r, v)| r.is_none_or(|[lo, hi]| (lo..=hi).contains(&v)))
}

#[test]
fn a_beam_gets_a_zone_at_mid_span_and_a_cube_the_whole_specimen() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // the beam: bottom fibre at 1.5 σ_t by beam theory (σ = 3 F S / (2 b h²))
    let beam = write_tess(dir, "beam.tess", [240.0, 40.0, 40.0], 6.0, 8.0);
    let load = 1.5 * 2.54 * 2.0 * 40.0 * 40.0 * 40.0 / (3.0 * 200.0);
    let out = stage::pilot(&job(dir, &beam, &beam_run(), load, 3.0, "beam"), &mut ()).unwrap();
    let p = &out.report;
    assert_eq!(out.run.report.stop_reason, "max_load");
    assert!(p.load_reached_n >= load, "{p:?}");
    assert!(p.facets_above > 0 && !p.zones.is_empty(), "{p:?}");
    // the zones hold every marked facet
    assert_eq!(
        p.zones.iter().map(|z| z.facets_above).sum::<usize>(),
        p.facets_above
    );
    assert!(p.fine_share > 0.0 && p.fine_share <= p.max_share, "{p:?}");
    // mid-span bottom is fine, the top corners of the overhangs are not
    assert!(
        p.zones.iter().any(|z| inside(z, [120.0, 20.0, 1.0])),
        "{p:?}"
    );
    for corner in [[2.0, 2.0, 38.0], [238.0, 38.0, 38.0]] {
        assert!(
            !p.zones.iter().any(|z| inside(z, corner)),
            "{corner:?} in {p:?}"
        );
    }
    // linear elastic: the first facet reaches its strength at the load over the largest ratio
    let rel =
        (p.first_facet_at_strength_n * p.max_ratio - p.load_reached_n).abs() / p.load_reached_n;
    assert!(rel < 1e-12 && p.first_facet_at_strength_n < load, "{p:?}");
    // the files: the report reads back, and zones.toml is a place config layer that makes a
    // valid zoning of the beam with one zone per proposed zone
    let back: PilotReport = ldpm_formats::report::read_json(&out.run.dir.join(REPORT)).unwrap();
    assert_eq!((&back.zones, back.facets_above), (&p.zones, p.facets_above));
    assert!((back.max_ratio - p.max_ratio).abs() < 1e-12 * p.max_ratio);
    let text = std::fs::read_to_string(out.run.dir.join(ZONES)).unwrap();
    let specimen =
        "[specimen]\nshape = \"prism\"\nlx = 240.0\nly = 40.0\nlz = 40.0\n\n[grading]\nda = 8.0\n";
    let layers = [
        place::config::parse_layer(specimen, "specimen").unwrap(),
        place::config::parse_layer(&text, ZONES).unwrap(),
    ];
    let cfg = place::config::resolve_layers(&layers).unwrap();
    let zoning = cfg.zoning.expect("zones.toml declares zones");
    assert_eq!(zoning.zones.len(), p.zones.len());
    assert_eq!(zoning.d0_elsewhere, 6.0);
    assert!(zoning.zones.iter().all(|z| z.d0 == 3.0));

    // the cube in compression: stressed nearly uniformly, so the whole specimen
    let cube = write_tess(dir, "cube.tess", [60.0; 3], 8.0, 12.0);
    // about the seed cube's strength over σ_t (28 / 2.54 MPa)
    let load = 10.0 * 2.54 * 60.0 * 60.0;
    let out = stage::pilot(&job(dir, &cube, &cube_run(), load, 4.0, "cube"), &mut ()).unwrap();
    let p = &out.report;
    assert!(p.zones.is_empty(), "{p:?}");
    assert!(
        p.verdict.contains("model the whole specimen fine"),
        "{}",
        p.verdict
    );
    let text = std::fs::read_to_string(out.run.dir.join(ZONES)).unwrap();
    assert!(!text.contains("[[zone]]"), "{text}");
}

#[test]
fn a_pilot_refuses_what_cannot_make_one() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let beam = write_tess(dir, "beam.tess", [240.0, 40.0, 40.0], 6.0, 8.0);
    // a load the pass does not reach: it stops at a quarter of the beam's deflection
    let mut j = job(dir, &beam, &beam_run(), 812.8, 3.0, "short");
    j.fresh.overrides.push("end.max_displacement=0.005".into());
    match stage::pilot(&j, &mut ()) {
        Err(e @ StageError::PilotShort { .. }) => {
            assert!(!e.is_input());
            assert!(
                e.to_string().contains("below the expected peak load"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
    // a fine d0 that is not finer than the model's
    match stage::pilot(&job(dir, &beam, &beam_run(), 100.0, 6.0, "d0"), &mut ()) {
        Err(e @ StageError::Pilot(_)) => {
            assert!(e.is_input());
            assert!(e.to_string().contains("below the model's d0 = 6"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // the elastic law has no strength to compare with
    let mut j = job(dir, &beam, &beam_run(), 100.0, 3.0, "elastic");
    j.fresh.overrides.push("material.law=\"elastic\"".into());
    match stage::pilot(&j, &mut ()) {
        Err(e @ StageError::Pilot(_)) => {
            assert!(e.to_string().contains("law = \"cusatis\""), "{e}")
        }
        other => panic!("{other:?}"),
    }
    // a run directory without a summary to read the peak from
    let mut j = job(dir, &beam, &beam_run(), 100.0, 3.0, "from");
    j.expected_peak = ExpectedPeak::FromRun(dir.join("nowhere"));
    match stage::pilot(&j, &mut ()) {
        Err(e @ StageError::Pilot(_)) => {
            assert!(e.to_string().contains("nowhere/summary.json"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    // nonsense numbers
    for (load, d0) in [(0.0, 3.0), (f64::NAN, 3.0), (100.0, -1.0)] {
        let r = stage::pilot(&job(dir, &beam, &beam_run(), load, d0, "bad"), &mut ());
        assert!(matches!(r, Err(StageError::Pilot(_))), "{load} {d0}: {r:?}");
    }
}
