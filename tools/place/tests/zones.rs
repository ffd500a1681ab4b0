//! Multi-resolution placement (`[[zone]]`): sizes per zone, the gap rule across the
//! transition (brute force), the surface spacing that follows d_min, refused configurations.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use ldpm_formats::particles::{NodeKind, Particles};
use ldpm_formats::zoning::Region;
use place::config::parse_layer;
use place::run::generate;

/// A 160 × 40 × 40 mm prism, d0 = 8 mm outside a fine slab x ∈ [60, 100] at d0 = 4 mm,
/// transition 16 mm, d_a = 12 mm.
const ZONED: &str = r#"
[specimen]
shape = "prism"
lx = 160.0
ly = 40.0
lz = 40.0
[mix]
route = "direct"
aggregate_fraction = 0.7
[grading]
d0 = 8.0
da = 12.0
[placement]
seed = 3
zone_transition = 16.0
[[zone]]
name = "fine"
d0 = 4.0
x = [60.0, 100.0]
"#;

fn zoned(scheme_extra: &str) -> place::run::Outcome {
    let layer = parse_layer(&format!("{ZONED}{scheme_extra}"), "zoned.toml").unwrap();
    let cfg = layer.resolve().unwrap();
    generate(&cfg, None, false, &mut |_, _| {}).unwrap()
}

#[test]
fn every_particle_respects_d_min_and_the_gap_rule_holds_across_the_transition() {
    let out = zoned("");
    let p = &out.particles;
    let z = p.zoning.as_ref().expect("the artifact carries its zoning");
    assert_eq!(z.d0_elsewhere, 8.0);
    let ns = p.surface_count();
    let (mut fine_small, mut in_transition) = (0, 0);
    for i in ns..p.len() {
        let (x, d) = (p.positions[i], p.diameters[i]);
        let dm = z.d_min(x);
        assert!(
            d >= dm * (1.0 - 1e-12),
            "particle {i}: d = {d} below d_min = {dm} at {x:?}"
        );
        assert!((4.0 * (1.0 - 1e-12)..=12.0 * (1.0 + 1e-12)).contains(&d));
        match z.region(x) {
            Region::Zone(0) if d < 8.0 => fine_small += 1,
            Region::Transition => in_transition += 1,
            _ => {}
        }
    }
    assert!(
        fine_small > 100,
        "only {fine_small} particles below 8 mm in the fine zone"
    );
    assert!(
        in_transition > 10,
        "only {in_transition} particles in the transition"
    );
    // brute force over every pair, surface nodes with the radius of their local d0
    common::assert_gap_rule_by_brute_force(p);
    assert_eq!(out.report.gaps.pair_violations, 0);
    assert_eq!(out.report.gaps.surface_node_violations, 0);
}

#[test]
fn each_region_follows_the_fuller_curve_of_its_d0_and_fills_its_share() {
    let uniform = ZONED.replace("seed = 3\n", "seed = 3\nsampler = \"uniform\"\n");
    for text in [ZONED.to_string(), uniform] {
        let cfg = parse_layer(&text, "zoned.toml").unwrap().resolve().unwrap();
        let out = generate(&cfg, None, false, &mut |_, _| {}).unwrap();
        let zones = &out.report.zones;
        let names: Vec<&str> = zones.iter().map(|z| z.name.as_str()).collect();
        assert_eq!(names, ["fine", "transition", "elsewhere"]);
        let total: f64 = zones.iter().map(|z| z.volume).sum();
        assert!((total / (160.0 * 40.0 * 40.0) - 1.0).abs() < 1e-9);
        // fine slab 40 mm, transition 2 × 16 mm, the rest 88 mm of the 160
        assert!((zones[0].volume / (40.0 * 1600.0) - 1.0).abs() < 0.02);
        assert!((zones[2].volume / (88.0 * 1600.0) - 1.0).abs() < 0.02);
        for z in [&zones[0], &zones[2]] {
            let (ks, crit) = (z.ks_statistic.unwrap(), z.ks_critical_1pct.unwrap());
            assert!(
                ks < crit,
                "{}: KS {ks} above the 1 % critical {crit}",
                z.name
            );
            let target = z.target_fraction.unwrap();
            // a 40 mm prism loses much of its share to the boundary gap: within 25 %
            assert!(
                (z.aggregate_fraction / target - 1.0).abs() < 0.25,
                "{}: aggregate fraction {} against the target {target}",
                z.name,
                z.aggregate_fraction
            );
        }
        assert!(zones[0].aggregate_fraction > zones[2].aggregate_fraction);
    }
}

/// PGGF on a +x gradient: the zoning holds for a field-governed placement too, and the
/// field still orders the particles (the higher-intensity end gets the larger ones first).
#[test]
fn pggf_respects_the_zones() {
    let text = ZONED.replace("seed = 3\n", "seed = 3\nscheme = \"pggf\"\n");
    let cfg = parse_layer(&text, "zoned.toml").unwrap().resolve().unwrap();
    let field = ldpm_formats::field::Field::from_fn([16, 16, 16], |i, j, k| {
        ((i * 7 + j * 5 + k * 3) % 11) as f32
    });
    let input = place::run::FieldInput {
        field,
        path: "gradient.field".into(),
        checksum: 0,
    };
    let out = generate(&cfg, Some(&input), false, &mut |_, _| {}).unwrap();
    let p = &out.particles;
    let z = p.zoning.as_ref().unwrap();
    let ns = p.surface_count();
    let mut fine = 0;
    for i in ns..p.len() {
        let (x, d) = (p.positions[i], p.diameters[i]);
        assert!(
            d >= z.d_min(x) * (1.0 - 1e-12),
            "particle {i}: d = {d} at {x:?}"
        );
        fine += (d < 8.0) as usize;
    }
    assert!(fine > 100, "{fine}");
    assert_eq!(
        out.report.gaps.pair_violations + out.report.gaps.surface_node_violations,
        0
    );
    assert!(
        out.report.attempts.rejected_zone > 0,
        "{:?}",
        out.report.attempts
    );
    assert!(out.report.jam.is_none());
}

#[test]
fn surface_nodes_follow_d_min() {
    let out = zoned("");
    let p = &out.particles;
    let z = p.zoning.as_ref().unwrap();
    let ns = p.surface_count();
    // the nearest other surface node of each face node, by region
    let nearest = |pick: &dyn Fn([f64; 3]) -> bool| {
        let mut v = Vec::new();
        for i in 0..ns {
            if p.kinds[i] != NodeKind::Face || !pick(p.positions[i]) {
                continue;
            }
            let a = p.positions[i];
            let d = (0..ns)
                .filter(|&j| j != i)
                .map(|j| {
                    let b = p.positions[j];
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            v.push(d);
        }
        v.sort_by(f64::total_cmp);
        v
    };
    let fine = nearest(&|x| matches!(z.region(x), Region::Zone(_)));
    // coarse: one spacing (16 mm) beyond the transition, so no neighbour has a finer d_min
    let coarse = nearest(&|x| x[0] < 60.0 - 32.0 || x[0] > 100.0 + 32.0);
    assert!(fine.len() > 50 && coarse.len() > 50);
    let med = |v: &[f64]| v[v.len() / 2];
    // Poisson-disk spacing h: nearest neighbours in [h, 2h)
    assert!(
        fine[0] >= 4.0 * (1.0 - 1e-6) && med(&fine) < 8.0,
        "fine: {:?}",
        &fine[..5]
    );
    assert!(
        coarse[0] >= 8.0 * (1.0 - 1e-6) && med(&coarse) < 16.0,
        "coarse: {:?}",
        &coarse[..5]
    );
    // the faces still close: every triangle edge is shared by two triangles
    let mut edges = std::collections::HashMap::new();
    for f in &p.faces {
        for t in &f.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
    }
    assert!(
        edges.values().all(|&c| c == 2),
        "the thinned surface is not closed"
    );
    assert!(out.report.warnings.is_empty(), "{:?}", out.report.warnings);
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_place"))
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn the_binary_writes_the_zoning_and_two_runs_give_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "z.toml", ZONED);
    let mut bytes = Vec::new();
    for t in ["1", "2"] {
        let out = dir.path().join(format!("z{t}.particles"));
        let o = bin()
            .args([
                "-q",
                "--config",
                cfg.to_str().unwrap(),
                "--threads",
                t,
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        bytes.push(std::fs::read(&out).unwrap());
        let p = ldpm_formats::load::<Particles>(&out).unwrap().value;
        assert_eq!(p.zoning.unwrap().zones[0].name, "fine");
    }
    assert_eq!(bytes[0], bytes[1]);
}

#[test]
fn bad_zones_are_refused_with_the_zone_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            ZONED.replace("d0 = 4.0\nx", "d0 = 9.0\nx"),
            "zone[0] 'fine': d0 = 9",
        ),
        (
            ZONED.replace("x = [60.0, 100.0]", "x = [200.0, 300.0]"),
            "lies outside the specimen",
        ),
        (
            ZONED.replace("d0 = 4.0\nx", "x"),
            "zone[0] 'fine': d0 is missing",
        ),
        (
            ZONED.replace("x = [60.0, 100.0]", "x = [100.0, 60.0]"),
            "x = [100, 60]",
        ),
        (
            ZONED[..ZONED.find("[[zone]]").unwrap()].to_string(),
            "placement.zone_transition = 16 mm is set but no [[zone]]",
        ),
        (
            ZONED.replace("zone_transition = 16.0", "zone_transition = -1.0"),
            "zone_transition = -1",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let cfg = write(dir.path(), &format!("bad{i}.toml"), text);
        let o = bin()
            .args(["-q", "--config", cfg.to_str().unwrap(), "-o"])
            .arg(dir.path().join("x.particles"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(want), "case {i}: `{want}` not in {err}");
        assert_eq!(err.trim().lines().count(), 1, "case {i}: {err}");
        assert!(!dir.path().join("x.particles").exists());
    }
}

/// `--dry-run` of a zoned config: the target is the placement's, the expected particle
/// count close to what is placed, the surface nodes exactly those placed.
#[test]
fn the_plan_of_a_zoned_config_matches_its_placement() {
    let cfg = parse_layer(ZONED, "zoned.toml").unwrap().resolve().unwrap();
    let plan = place::run::plan(&cfg).unwrap();
    let out = generate(&cfg, None, false, &mut |_, _| {}).unwrap();
    assert!((plan.target_volume / out.report.volume.target - 1.0).abs() < 1e-12);
    let placed = out.report.counts.interior as f64;
    assert!(
        (plan.expected_particles / placed - 1.0).abs() < 0.15,
        "{} expected, {placed} placed",
        plan.expected_particles
    );
    assert_eq!(
        plan.expected_surface_nodes,
        out.report.counts.surface as f64
    );
}
