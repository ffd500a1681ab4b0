//! Statistical checks of the placement schemes against the seed's intent (library level).

use ldpm_formats::field::Field;
use ldpm_formats::particles::NodeKind;
use place::config::{parse_layer, resolve_layers};
use place::run::{FieldInput, generate};

fn cfg(text: &str) -> place::config::Resolved {
    resolve_layers(&[parse_layer(text, "test.toml").unwrap()]).unwrap()
}

/// A smooth random-looking field: a sum of 12 plane waves with fixed pseudo-random wave
/// vectors and phases, standardised to zero mean and unit variance on the lattice.
fn smooth_random_field(n: usize) -> Field {
    let waves: Vec<([f64; 3], f64)> = (0..12)
        .map(|k| {
            let a = (k as f64 * 2.399_963).sin() * 3.0;
            let b = (k as f64 * 1.618_034).cos() * 3.0;
            let c = ((k * k) as f64 * 0.7).sin() * 3.0;
            ([a, b, c], k as f64 * 0.9)
        })
        .collect();
    let mut f = Field::from_fn([n, n, n], |i, j, k| {
        let x = [i, j, k].map(|v| (v as f64 + 0.5) / n as f64);
        waves
            .iter()
            .map(|(w, p)| {
                (std::f64::consts::TAU * (w[0] * x[0] + w[1] * x[1] + w[2] * x[2]) + p).cos()
            })
            .sum::<f64>() as f32
    });
    let (m, s) = (f.stats.mean as f32, f.stats.std as f32);
    for v in &mut f.values {
        *v = (*v - m) / s;
    }
    f.refresh_stats();
    f
}

fn input(field: Field) -> FieldInput {
    FieldInput {
        field,
        path: "test.field".into(),
        checksum: 0,
    }
}

const CUBE: &str = "[specimen]\nshape = \"cube\"\nedge = 80.0\n[grading]\nd0 = 4.0\nda = 12.0\n";

/// Mean of `f(i)` over the particles of rank `from..to` (fractions of the list, largest first).
fn over_ranks(
    p: &ldpm_formats::particles::Particles,
    from: f64,
    to: f64,
    f: impl Fn(usize) -> (f64, f64),
) -> f64 {
    let s = p.surface_count();
    let n = p.len() - s;
    let (a, b) = (
        s + (from * n as f64) as usize,
        s + ((to * n as f64) as usize).max(1),
    );
    let (mut num, mut den) = (0.0, 0.0);
    for i in a..b {
        let (v, w) = f(i);
        num += v * w;
        den += w;
    }
    num / den
}

#[test]
fn pggf_r_puts_large_particles_and_aggregate_volume_on_high_intensity() {
    let f = input(smooth_random_field(32));
    let irpp = generate(&cfg(CUBE), Some(&f), false, &mut |_, _| {}).unwrap();
    let pggf = generate(
        &cfg(&format!("{CUBE}[placement]\nscheme = \"pggf\"\n")),
        Some(&f),
        false,
        &mut |_, _| {},
    )
    .unwrap();
    let (fi, fp) = (
        irpp.report.field.clone().unwrap(),
        pggf.report.field.clone().unwrap(),
    );
    let top = |o: &place::run::Outcome| {
        over_ranks(&o.particles, 0.0, 0.1, |i| {
            (o.particles.intensity[i] as f64, 1.0)
        })
    };
    let (ti, tp) = (top(&irpp), top(&pggf));
    println!(
        "field mean in specimen {:.3}; IRPP: mean {:.3}, volume-weighted {:.3}, largest 10% {ti:.3}, corr(d, I) {:.3}; \
         PGGF: mean {:.3}, volume-weighted {:.3}, largest 10% {tp:.3}, corr(d, I) {:.3}",
        fi.mean_in_specimen,
        fi.mean_at_particles,
        fi.volume_weighted_mean_at_particles,
        fi.diameter_intensity_correlation,
        fp.mean_at_particles,
        fp.volume_weighted_mean_at_particles,
        fp.diameter_intensity_correlation
    );
    assert!(!fi.governing && fp.governing);
    // IRPP samples the field without bias (the field's std is 1)
    assert!(
        (fi.mean_at_particles - fi.mean_in_specimen).abs() < 0.15,
        "{fi:?}"
    );
    assert!(fi.diameter_intensity_correlation.abs() < 0.1, "{fi:?}");
    // PGGF: the largest particles sit clearly higher, and so does the aggregate volume
    assert!(tp > ti + 0.4, "largest 10%: PGGF {tp} vs IRPP {ti}");
    assert!(
        fp.volume_weighted_mean_at_particles > fi.volume_weighted_mean_at_particles + 0.08,
        "{fp:?} vs {fi:?}"
    );
    assert!(fp.diameter_intensity_correlation > 0.1, "{fp:?}");
    // Measured, and contrary to a naive expectation: the *number*-weighted mean is lower than
    // IRPP's, because the many small particles come last and find the high-intensity regions
    // taken (their candidates there are discarded), so they settle where the intensity is low.
    assert!(
        fp.mean_at_particles < fi.mean_at_particles,
        "{fp:?} vs {fi:?}"
    );
    assert_eq!(
        pggf.report.gaps.pair_violations + pggf.report.gaps.boundary_violations,
        0
    );
}

#[test]
fn pggf_g_with_a_z_gradient_lifts_the_large_particles() {
    // linear +z gradient, as `rfgen gradient --axis z` makes
    let f = input(Field::from_fn([4, 4, 64], |_, _, k| {
        (k as f32 + 0.5) / 64.0
    }));
    let run = |scheme: &str| {
        let text = format!("{CUBE}[placement]\nscheme = \"{scheme}\"\n");
        generate(&cfg(&text), Some(&f), false, &mut |_, _| {}).unwrap()
    };
    let (irpp, pggf) = (run("irpp"), run("pggf"));
    // volume centroid (z) of the largest 10 % of the particles (they come first)
    let zc = |o: &place::run::Outcome, to: f64| {
        over_ranks(&o.particles, 0.0, to, |i| {
            (
                o.particles.positions[i][2],
                o.particles.diameters[i].powi(3),
            )
        })
    };
    let (zi, zp, zp_all) = (zc(&irpp, 0.1), zc(&pggf, 0.1), zc(&pggf, 1.0));
    println!(
        "volume centroid z of the largest 10 %: IRPP {zi:.2}, PGGF {zp:.2}; PGGF all particles {zp_all:.2}; mid-height 40"
    );
    assert!((zi - 40.0).abs() < 6.0, "IRPP {zi}");
    assert!(zp > 40.0 + 8.0, "PGGF {zp}");
    assert!(zp_all > 40.0, "PGGF all {zp_all}");
    assert!(
        pggf.particles.kinds[pggf.particles.surface_count()..]
            .iter()
            .all(|k| *k == NodeKind::Interior)
    );
}

/// The figures quoted in docs/place.md for the seed cube (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn seed_cube_figures() {
    let grad = input(Field::from_fn([4, 4, 64], |_, _, k| {
        (k as f32 + 0.5) / 64.0
    }));
    let rnd = input(smooth_random_field(64));
    for (name, f) in [("gradient +z", &grad), ("random", &rnd)] {
        for scheme in ["irpp", "pggf"] {
            let text = format!(
                "[specimen]\nshape = \"cube\"\nedge = 150.0\n[placement]\nscheme = \"{scheme}\"\n"
            );
            let o = generate(&cfg(&text), Some(f), false, &mut |_, _| {}).unwrap();
            let p = &o.particles;
            let c = |to: f64| {
                (
                    over_ranks(p, 0.0, to, |i| (p.positions[i][2], p.diameters[i].powi(3))),
                    over_ranks(p, 0.0, to, |i| (p.intensity[i] as f64, 1.0)),
                )
            };
            let fr = o.report.field.unwrap();
            println!(
                "{name} {scheme}: volume centroid z and mean intensity of the largest 5 % {:.2?}, 10 % {:.2?}, 20 % {:.2?}, all {:.2?}; \
                 mean intensity {:.3} (volume-weighted {:.3}, specimen {:.3}), corr(d, I) {:.3}, attempts {}",
                c(0.05),
                c(0.1),
                c(0.2),
                c(1.0),
                fr.mean_at_particles,
                fr.volume_weighted_mean_at_particles,
                fr.mean_in_specimen,
                fr.diameter_intensity_correlation,
                o.report.attempts.total
            );
        }
    }
}
