//! Statistical checks of the spectral synthesis (release mode: `cargo test --release`).

use ldpm_formats::field::Field;
use rfgen::analysis::{radial_power_spectrum, spectral_slope};
use rfgen::gradient::{GradientParams, Profile, gradient_field};
use rfgen::random::{FieldGenerator, MarginalMap, RandomParams, realization_seed};
use rfgen::spectrum::Convention;

fn generate(
    shape: [usize; 3],
    a: f64,
    convention: Convention,
    map: MarginalMap,
    seed: u64,
) -> Field {
    let mut g = FieldGenerator::new(shape, RandomParams { a, convention, map }).unwrap();
    g.generate(realization_seed(seed, 0), 0)
}

/// Log-log slope of the radially averaged power spectrum over every shell from k = 1 to the
/// Nyquist frequency n/2 (see docs/rfgen.md for the effect of the fit range).
fn slope(f: &Field) -> f64 {
    let n = f.shape[0] as f64;
    spectral_slope(&radial_power_spectrum(f), 1.0, n / 2.0).unwrap()
}

#[test]
fn power_spectrum_slope_is_minus_2a_in_amplitude_convention() {
    for a in [1.0, 2.0, 3.0] {
        for shape in [[512, 512, 1], [128, 128, 128]] {
            let f = generate(shape, a, Convention::Amplitude, MarginalMap::Gaussian, 3);
            let s = slope(&f);
            assert!(
                (s + 2.0 * a).abs() <= 0.1,
                "a = {a}, shape {shape:?}: slope {s}"
            );
        }
    }
}

#[test]
fn power_spectrum_slope_is_minus_a_in_power_convention() {
    for a in [1.0, 2.0, 3.0] {
        for shape in [[512, 512, 1], [128, 128, 128]] {
            let f = generate(shape, a, Convention::Power, MarginalMap::Gaussian, 4);
            let s = slope(&f);
            assert!((s + a).abs() <= 0.1, "a = {a}, shape {shape:?}: slope {s}");
        }
    }
}

#[test]
fn non_cubic_lattice_keeps_the_slope() {
    // 256 × 128 × 64 covers [0,1] × [0,½] × [0,¼] with the same spacing and spectrum.
    let f = generate(
        [256, 128, 64],
        2.0,
        Convention::Amplitude,
        MarginalMap::Gaussian,
        5,
    );
    let s = spectral_slope(&radial_power_spectrum(&f), 4.0, 32.0).unwrap();
    assert!((s + 4.0).abs() <= 0.15, "slope {s}");
}

#[test]
fn standardized_to_zero_mean_unit_variance() {
    for (shape, a) in [
        ([256, 256, 1], 1.5),
        ([64, 48, 40], 3.5),
        ([100, 60, 1], 0.0),
    ] {
        let f = generate(shape, a, Convention::Amplitude, MarginalMap::Gaussian, 9);
        assert!(
            f.stats.mean.abs() < 1e-6,
            "{shape:?}: mean {}",
            f.stats.mean
        );
        assert!(
            (f.stats.std - 1.0).abs() < 1e-5,
            "{shape:?}: std {}",
            f.stats.std
        );
    }
}

#[test]
fn marginal_maps_hit_their_targets() {
    // a = 0.5: short correlation, so sample moments are close to the population ones.
    let shape = [512, 512, 1];
    let make = |map| generate(shape, 0.5, Convention::Amplitude, map, 21);
    let u = make(MarginalMap::Uniform);
    assert!(u.stats.min >= 0.0 && u.stats.max <= 1.0);
    assert!(
        (u.stats.mean - 0.5).abs() < 0.01,
        "uniform mean {}",
        u.stats.mean
    );
    assert!(
        (u.stats.std - (1.0f64 / 12.0).sqrt()).abs() < 0.01,
        "uniform std {}",
        u.stats.std
    );
    let l = make(MarginalMap::Lognormal {
        mean: 2.5,
        cov: 0.2,
    });
    assert!(l.stats.min > 0.0);
    assert!(
        (l.stats.mean / 2.5 - 1.0).abs() < 0.01,
        "lognormal mean {}",
        l.stats.mean
    );
    assert!(
        (l.stats.std / l.stats.mean / 0.2 - 1.0).abs() < 0.03,
        "lognormal cov"
    );
    let t = make(MarginalMap::Truncated {
        min: -1.0,
        max: 2.0,
    });
    assert!(t.stats.min >= -1.0 && t.stats.max <= 2.0);
    // Mean of N(0,1) truncated to [-1, 2]: (φ(-1) − φ(2)) / (Φ(2) − Φ(-1)) = 0.2288.
    assert!(
        (t.stats.mean - 0.2288).abs() < 0.01,
        "truncated mean {}",
        t.stats.mean
    );
}

#[test]
fn same_seed_same_bytes_any_thread_count_other_seed_other_field() {
    let run = |threads: usize, seed: u64| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                generate(
                    [96, 80, 72],
                    2.5,
                    Convention::Amplitude,
                    MarginalMap::Gaussian,
                    seed,
                )
            })
    };
    let bits = |f: &Field| f.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let one = run(1, 77);
    let two = run(2, 77);
    assert_eq!(bits(&one), bits(&two));
    let other = run(2, 78);
    assert_ne!(bits(&one), bits(&other));
    // A different realization of the same run seed differs too.
    let mut g = FieldGenerator::new([32, 32, 1], RandomParams::default()).unwrap();
    let (r0, r1) = (
        g.generate(realization_seed(1, 0), 0),
        g.generate(realization_seed(1, 1), 1),
    );
    assert_ne!(bits(&r0), bits(&r1));
}

#[test]
fn larger_exponent_gives_smoother_fields() {
    // Mean squared difference of neighbours falls as a grows (a longer correlation).
    let rough = |a: f64| {
        let f = generate(
            [256, 256, 1],
            a,
            Convention::Amplitude,
            MarginalMap::Gaussian,
            5,
        );
        let mut s = 0.0;
        for j in 0..256 {
            for i in 0..255 {
                s += (f.get(i + 1, j, 0) - f.get(i, j, 0)).powi(2) as f64;
            }
        }
        s
    };
    let r: Vec<f64> = [1.0, 1.5, 2.0, 3.0].into_iter().map(rough).collect();
    assert!(r.windows(2).all(|w| w[1] < w[0]), "{r:?}");
}

#[test]
fn gradient_fields_are_monotone_along_and_constant_across() {
    for (shape, axis) in [([20, 30, 40], 0), ([20, 30, 40], 2), ([16, 24, 1], 1)] {
        for sign in [1i8, -1] {
            for profile in [Profile::Linear, Profile::Power(2.0)] {
                let f = gradient_field(
                    shape,
                    &GradientParams {
                        axis,
                        sign,
                        profile,
                    },
                )
                .unwrap();
                assert!(f.stats.min >= 0.0 && f.stats.max <= 1.0);
                for k in 0..shape[2] {
                    for j in 0..shape[1] {
                        for i in 0..shape[0] {
                            let idx = [i, j, k];
                            let v = f.get(i, j, k);
                            // constant across: equals the value on the axis line
                            let mut base = [0usize; 3];
                            base[axis] = idx[axis];
                            assert_eq!(v, f.get(base[0], base[1], base[2]));
                            // strictly monotone along
                            if idx[axis] + 1 < shape[axis] {
                                let mut nxt = idx;
                                nxt[axis] += 1;
                                let w = f.get(nxt[0], nxt[1], nxt[2]);
                                assert!(if sign > 0 { w > v } else { w < v });
                            }
                        }
                    }
                }
            }
        }
    }
    // A 2D field has no z axis.
    let p = GradientParams {
        axis: 2,
        sign: 1,
        profile: Profile::Linear,
    };
    assert!(gradient_field([8, 8, 1], &p).is_err());
}

#[test]
fn combine_is_the_weighted_sum() {
    let a = generate(
        [32, 32, 1],
        2.0,
        Convention::Amplitude,
        MarginalMap::Gaussian,
        1,
    );
    let g = gradient_field(
        [32, 32, 1],
        &GradientParams {
            axis: 0,
            sign: 1,
            profile: Profile::Linear,
        },
    )
    .unwrap();
    let c = rfgen::combine::combine(&[&a, &g], &[0.5, 2.0], &[1, 2], false).unwrap();
    for i in 0..c.len() {
        let want = 0.5 * a.values[i] as f64 + 2.0 * g.values[i] as f64;
        assert!((c.values[i] as f64 - want).abs() < 1e-6);
    }
    let b = generate(
        [32, 16, 1],
        2.0,
        Convention::Amplitude,
        MarginalMap::Gaussian,
        1,
    );
    assert!(rfgen::combine::combine(&[&a, &b], &[1.0, 1.0], &[1, 2], false).is_err());
    assert!(rfgen::combine::combine(&[&a], &[1.0, 1.0], &[1], false).is_err());
}
