//! `place coarsen`: a zoned set derived from a fully fine one. The fine zone is the fine
//! set's own, every rule of a zoned placement holds (brute force), the coarse region fills
//! its share, and sets that do not fit the zones are refused.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use ldpm_formats::particles::{NodeKind, Particles};
use place::config::parse_layer;
use place::run::{coarsen, generate};

/// A 160 × 40 × 40 mm prism at d0 = 4 mm everywhere, d_a = 12 mm.
const FINE: &str = r#"
[specimen]
shape = "prism"
lx = 160.0
ly = 40.0
lz = 40.0
[mix]
route = "direct"
aggregate_fraction = 0.7
[grading]
d0 = 4.0
da = 12.0
[placement]
seed = 3
"#;

/// The layer that zones [`FINE`]: d0 = 8 mm outside a fine slab x ∈ [60, 100] at d0 = 4 mm,
/// a transition of 16 mm.
const ZONES: &str = r#"
[placement]
zone_transition = 16.0
[grading]
d0 = 8.0
[[zone]]
name = "fine"
d0 = 4.0
x = [60.0, 100.0]
"#;

fn resolved(text: &str) -> place::config::Resolved {
    parse_layer(text, "c.toml").unwrap().resolve().unwrap()
}

/// [`FINE`] with the `zones` layer on top (as two `--config` files merge).
fn zoned_cfg(fine: &str, zones: &str) -> place::config::Resolved {
    let base = parse_layer(fine, "fine.toml").unwrap();
    base.merged(&parse_layer(zones, "zones.toml").unwrap())
        .resolve()
        .unwrap()
}

fn fine() -> Particles {
    generate(&resolved(FINE), None, false, &mut |_, _| {})
        .unwrap()
        .particles
}

fn coarsened(fine: &Particles) -> place::run::Outcome {
    coarsen(&zoned_cfg(FINE, ZONES), fine, "fine.particles", 7).unwrap()
}

fn interior(p: &Particles) -> Vec<([f64; 3], f64)> {
    (p.surface_count()..p.len())
        .map(|i| (p.positions[i], p.diameters[i]))
        .collect()
}

#[test]
fn the_fine_zone_is_the_fine_sets_own_and_every_rule_holds() {
    let f = fine();
    let out = coarsened(&f);
    let p = &out.particles;
    let z = p
        .zoning
        .as_ref()
        .expect("the coarsened set carries the zoning");
    let finest = |x: [f64; 3]| z.d_min(x) <= 4.0 * (1.0 + 1e-9);
    // the fine region: the same particles, bit for bit, but those a surface node of the
    // transition crowds (pushed inward, counted in the report), and no other
    let key = |a: &([f64; 3], f64)| (a.0.map(f64::to_bits), a.1.to_bits());
    let mut want: Vec<_> = interior(&f)
        .into_iter()
        .filter(|(x, _)| finest(*x))
        .collect();
    let got: std::collections::HashSet<_> = interior(p)
        .iter()
        .filter(|(x, _)| finest(*x))
        .map(key)
        .collect();
    want.sort_by_key(key);
    assert!(want.len() > 100, "only {} fine-zone particles", want.len());
    let missing: Vec<_> = want.iter().filter(|a| !got.contains(&key(a))).collect();
    let c = out.report.coarsened.clone().unwrap();
    assert_eq!(missing.len(), c.in_finest_region, "{missing:?}");
    assert!(
        missing.len() * 50 < want.len(),
        "{} of {} moved",
        missing.len(),
        want.len()
    );
    // no particle came in from outside: the new ones in it are the pushed ones
    assert!(got.len() <= want.len());
    for (x, _) in &missing {
        // next to the zone's boundary (within the crowding reach), at the surface
        assert!(x[0] < 60.0 + 12.0 || x[0] > 100.0 - 12.0, "{x:?}");
    }
    // elsewhere every particle is at least d_min, and most are the fine set's own
    let fine_set: std::collections::HashSet<_> = interior(&f).iter().map(key).collect();
    let (mut own, mut other) = (0, 0);
    for (x, d) in interior(p) {
        assert!(
            d >= z.d_min(x) * (1.0 - 1e-12),
            "d = {d} below d_min at {x:?}"
        );
        if fine_set.contains(&key(&(x, d))) {
            own += 1;
        } else {
            other += 1;
        }
    }
    let c = out.report.coarsened.as_ref().unwrap();
    assert_eq!(
        other, c.moved,
        "{other} particles not the fine set's, {} moved",
        c.moved
    );
    assert!(own > 2 * other, "{other} moved against {own} kept in place");
    // brute force over every pair, surface nodes with the radius of their local d0
    common::assert_gap_rule_by_brute_force(p);
    let g = &out.report.gaps;
    assert_eq!(
        (
            g.pair_violations,
            g.surface_node_violations,
            g.boundary_violations
        ),
        (0, 0, 0)
    );
    // interior particles largest first, as every placement writes them
    let ds: Vec<f64> = interior(p).iter().map(|a| a.1).collect();
    assert!(ds.windows(2).all(|w| w[0] >= w[1]));
}

#[test]
fn the_surface_is_a_zoned_placements_and_the_coarse_region_fills_its_share() {
    let f = fine();
    let out = coarsened(&f);
    // the surface nodes: those of a zoned placement of the same seed (which builds the fine
    // surface and thins it the same way)
    let zoned = generate(&zoned_cfg(FINE, ZONES), None, false, &mut |_, _| {})
        .unwrap()
        .particles;
    let (a, b) = (out.particles.surface_count(), zoned.surface_count());
    assert_eq!(a, b);
    assert_eq!(out.particles.positions[..a], zoned.positions[..b]);
    assert_eq!(out.particles.faces, zoned.faces);
    assert!(a < f.surface_count() * 3 / 4, "the surface was not thinned");
    // the coarse region holds what a zoned placement of the prism holds there, within 5 %
    // (the fine set's large particles there, those a coarser surface node crowds seated
    // again; a 40 mm prism loses a share to the boundary gap either way)
    let c = out.report.coarsened.as_ref().unwrap();
    assert_eq!(c.kept, out.particles.len() - a);
    assert_eq!(c.crowded, c.moved + c.dropped);
    assert!(c.crowded > 0, "{c:?}");
    assert!(c.dropped_volume < 0.01 * out.report.volume.target, "{c:?}");
    let elsewhere = |r: &place::report::Report| {
        r.zones
            .iter()
            .find(|z| z.name == "elsewhere")
            .unwrap()
            .aggregate_fraction
    };
    let zoned_report = generate(&zoned_cfg(FINE, ZONES), None, false, &mut |_, _| {})
        .unwrap()
        .report;
    let ratio = elsewhere(&out.report) / elsewhere(&zoned_report);
    assert!(
        (0.95..1.05).contains(&ratio),
        "the coarse region holds {ratio} of a zoned placement's"
    );
}

#[test]
fn coarsening_is_deterministic_and_thread_independent() {
    let f = fine();
    let dir = tempfile::tempdir().unwrap();
    let fine_path = dir.path().join("fine.particles");
    save(&fine_path, &f);
    let (base, zones) = (
        write(dir.path(), "fine.toml", FINE),
        write(dir.path(), "zones.toml", ZONES),
    );
    let mut bytes = Vec::new();
    for t in ["1", "2"] {
        let out = dir.path().join(format!("c{t}.particles"));
        let o = coarsen_cli(&base, &zones, &fine_path, &out, &["--threads", t]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        bytes.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(bytes[0], bytes[1]);
}

#[test]
fn sets_that_do_not_fit_the_zones_are_refused_naming_the_file_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let f = fine();
    let fine_path = dir.path().join("fine.particles");
    save(&fine_path, &f);
    let cases = [
        // no zones in the config
        (FINE.to_string(), String::new(), "needs [[zone]] tables"),
        // the zones' finest d0 is not the fine set's
        (
            FINE.to_string(),
            ZONES.replace("d0 = 4.0\nx", "d0 = 6.0\nx"),
            "finest d0 is 6",
        ),
        // another specimen
        (
            FINE.replace("lx = 160.0", "lx = 170.0"),
            ZONES.to_string(),
            "another specimen",
        ),
    ];
    for (i, (base_text, zones_text, want)) in cases.iter().enumerate() {
        let base = write(dir.path(), &format!("base{i}.toml"), base_text);
        let zones = write(dir.path(), &format!("zones{i}.toml"), zones_text);
        let o = coarsen_cli(
            &base,
            &zones,
            &fine_path,
            &dir.path().join("out.particles"),
            &[],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(want), "case {i}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "case {i}: {err}");
        assert!(!dir.path().join("out.particles").exists());
    }
    // a zoned set cannot be coarsened again
    let zoned = dir.path().join("zoned.particles");
    let (base, zones) = (
        write(dir.path(), "fine.toml", FINE),
        write(dir.path(), "zones.toml", ZONES),
    );
    let o = coarsen_cli(&base, &zones, &fine_path, &zoned, &[]);
    assert!(o.status.success());
    let o = coarsen_cli(
        &base,
        &zones,
        &zoned,
        &dir.path().join("again.particles"),
        &[],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("zoned already"), "{err}");
    let p = ldpm_formats::load::<Particles>(&zoned).unwrap().value;
    assert!(
        p.kinds[..p.surface_count()]
            .iter()
            .all(|k| *k != NodeKind::Interior)
    );
}

/// `place coarsen FINE --config BASE --config ZONES -o OUT [extra…]`.
fn coarsen_cli(
    base: &Path,
    zones: &Path,
    fine: &Path,
    out: &Path,
    extra: &[&str],
) -> std::process::Output {
    bin()
        .args(["coarsen", "-q"])
        .args(extra)
        .arg("--config")
        .arg(base)
        .arg("--config")
        .arg(zones)
        .arg(fine)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

fn save(path: &Path, p: &Particles) {
    let prov = ldpm_formats::Provenance::new("test", "0", "{}", Some(3));
    ldpm_formats::save(path, &prov, p).unwrap();
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_place"))
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}
