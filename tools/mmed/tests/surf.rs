//! The SURF detector (`--detector surf`) on cases with known answers: pixel disks of radius
//! 4–40 px, blank images, the seed's periodic cos·cos field, rotation by 90° and resolution.
//! Run in release (`make test` does); each test prints the figures docs/mmed.md quotes.

use std::f64::consts::{PI, SQRT_2};

use ldpm_formats::field::Field;
use mmed::input::Slice;
use mmed::measure::{Detector, MmedParams, measure_mmed};
use mmed::surf::{SurfParams, detect};

/// A 0/1 disk of radius `r` centred at `c` (pixel centres at i + ½).
fn paint_disk(m: &mut [u8], w: usize, c: [f64; 2], r: f64) {
    let h = m.len() / w;
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (i as f64 + 0.5 - c[0], j as f64 + 0.5 - c[1]);
            if x * x + y * y <= r * r {
                m[i + w * j] = 1;
            }
        }
    }
}

/// xorshift in [0, 1): the tests' own reproducible sequence.
fn uniform(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn disks_are_found_once_with_their_centres_and_radii() {
    // 60 disks, radii log-uniform in [4, 40] px, centres anywhere within a pixel, one per
    // 512² image (so no neighbour changes the response), default parameters.
    let n = 512;
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let (mut worst_c, mut worst_r, mut sum_r) = (0.0f64, 0.0f64, 0.0);
    let cases = 60;
    for _ in 0..cases {
        let r = 4.0 * 10f64.powf(uniform(&mut state));
        let c = [
            200.0 + 100.0 * uniform(&mut state),
            200.0 + 100.0 * uniform(&mut state),
        ];
        let mut m = vec![0u8; n * n];
        paint_disk(&mut m, n, c, r);
        let (blobs, counts, _) = detect(&m, n, n, false, &SurfParams::default()).unwrap();
        assert_eq!(
            blobs.len(),
            1,
            "disk r = {r:.2} at {c:?}: {} blobs ({counts:?})",
            blobs.len()
        );
        let b = blobs[0];
        let d = ((b.center[0] - c[0]).powi(2) + (b.center[1] - c[1]).powi(2)).sqrt();
        let e = b.radius / r - 1.0;
        worst_c = worst_c.max(d);
        worst_r = worst_r.max(e.abs());
        sum_r += e;
        assert!(
            d <= 0.5,
            "disk r = {r:.2} at {c:?}: centre off by {d:.3} px"
        );
        assert!(
            e.abs() <= 0.10,
            "disk r = {r:.2}: radius {:.3} ({e:+.3})",
            b.radius
        );
        assert!(
            b.response > 0.07 && b.response < 0.09,
            "response {}",
            b.response
        );
    }
    println!(
        "{cases} disks r = 4–40 px: worst centre error {worst_c:.3} px, worst radius error {:.1} %, mean radius error {:+.2} %",
        100.0 * worst_r,
        100.0 * sum_r / cases as f64
    );
}

#[test]
fn disks_on_small_images_are_found_once_after_magnification() {
    // 256² images are magnified ×2 (auto) and 64² ones ×2 too (the cap): the corners of the
    // magnified pixels must not become blobs
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for n in [256usize, 64] {
        let (mut worst, mut worst_r): (f64, f64) = (0.0, 0.0);
        for _ in 0..30 {
            let r = 3.0 * (n as f64 / 64.0).min(8.0).powf(uniform(&mut state));
            let c = [
                0.4 * n as f64 + 0.2 * n as f64 * uniform(&mut state),
                0.4 * n as f64 + 0.2 * n as f64 * uniform(&mut state),
            ];
            let mut m = vec![0u8; n * n];
            paint_disk(&mut m, n, c, r);
            let (blobs, counts, res) = detect(&m, n, n, false, &SurfParams::default()).unwrap();
            assert_eq!(res.upsample, 2);
            assert_eq!(
                blobs.len(),
                1,
                "n {n}, disk r = {r:.2} at {c:?}: {blobs:?} ({counts:?})"
            );
            let d = (blobs[0].center[0] - c[0]).hypot(blobs[0].center[1] - c[1]);
            worst = worst.max(d);
            assert!(d <= 0.5, "n {n}, r = {r:.2}: centre off by {d:.3} px");
            // the disk is digitised on the original pixels: its radius is known to about
            // half a pixel, whatever the magnification
            let e = blobs[0].radius - r;
            worst_r = worst_r.max(e.abs());
            assert!(
                e.abs() <= 0.6,
                "n {n}, r = {r:.2}: radius {}",
                blobs[0].radius
            );
        }
        println!(
            "n = {n} (×2): 30 disks r ≥ 3 px, worst centre error {worst:.3} px, worst radius error {worst_r:.3} px"
        );
    }
}

#[test]
fn blank_and_constant_images_give_no_blobs() {
    let blank = vec![0u8; 300 * 200];
    let (b, c, _) = detect(&blank, 300, 200, false, &SurfParams::default()).unwrap();
    assert!(b.is_empty() && c.maxima == 0, "{c:?}");
    // on the torus a constant image has no edge anywhere
    let full = vec![1u8; 300 * 200];
    let (b, c, _) = detect(&full, 300, 200, true, &SurfParams::default()).unwrap();
    assert!(b.is_empty() && c.maxima == 0, "{c:?}");
    // through the pipeline a constant field is refused (Otsu is undefined)
    let f = Field::from_fn([64, 64, 1], |_, _, _| 1.0);
    let s = Slice::from_field_2d(&f).unwrap();
    let p = MmedParams {
        detector: Detector::Surf,
        ..Default::default()
    };
    assert!(measure_mmed(&s, &p).is_err());
}

/// rfgen's generator of n × n fields with the power convention and exponent a.
fn power_field_generator(n: usize, a: f64) -> rfgen::random::FieldGenerator {
    rfgen::random::FieldGenerator::new(
        [n, n, 1],
        rfgen::random::RandomParams {
            a,
            convention: rfgen::spectrum::Convention::Power,
            ..Default::default()
        },
    )
    .unwrap()
}

fn cos_cos(n: usize, lambda: f64) -> Field {
    Field::from_fn([n, n, 1], |i, j, _| {
        let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
        ((2.0 * PI * x / lambda).cos() * (2.0 * PI * y / lambda).cos()) as f32
    })
}

#[test]
fn cos_cos_gives_lambda_over_sqrt2() {
    for lambda in [32.0, 64.0, 128.0] {
        let slice = Slice::from_field_2d(&cos_cos(512, lambda)).unwrap();
        let p = MmedParams {
            detector: Detector::Surf,
            ..Default::default()
        };
        let m = measure_mmed(&slice, &p).unwrap();
        let want = lambda / SQRT_2;
        let got = m.report.mmed_px;
        println!(
            "cos·cos λ = {lambda}: MMED {got:.3} px (λ/√2 = {want:.3}, {:+.3} %), {} blobs, mean radius {:.2} px",
            100.0 * (got / want - 1.0),
            m.circles.len(),
            m.report.mean_radius_px
        );
        // λ = 128 leaves 25 blobs, 16 of them next to a removed border blob: the filters
        // (3l ≈ 105 px wide) see the neighbours on one side only and move those centres by
        // ~3 px outward (docs/VALIDATION.md); on the torus every blob is interior.
        let bound = if lambda < 100.0 { 0.01 } else { 0.03 };
        assert!(
            (got / want - 1.0).abs() < bound,
            "λ = {lambda}: {got} vs {want}"
        );
        let pp = MmedParams {
            boundary: mmed::measure::Boundary::Periodic,
            ..p
        };
        let mp = measure_mmed(&slice, &pp).unwrap();
        println!(
            "  periodic: MMED {:.3} px ({:+.3} %), {} blobs",
            mp.report.mmed_px,
            100.0 * (mp.report.mmed_px / want - 1.0),
            mp.circles.len()
        );
        assert!(
            (mp.report.mmed_px / want - 1.0).abs() < 0.01,
            "periodic λ = {lambda}"
        );
        // one blob per positive diamond not cut by the boundary
        let per_side = (512.0 / lambda) as usize;
        assert!(m.circles.len() + 4 * per_side >= per_side * per_side / 2);
    }
}

#[test]
fn rotating_the_image_by_90_degrees_rotates_the_circles() {
    // a few disks and a dumbbell on a 256 × 192 image
    let (w, h) = (256usize, 192usize);
    let mut m = vec![0u8; w * h];
    for (c, r) in [
        ([60.3, 50.7], 9.0),
        ([150.2, 60.1], 14.5),
        ([90.8, 140.4], 6.2),
        ([200.5, 130.9], 20.0),
    ] {
        paint_disk(&mut m, w, c, r);
    }
    paint_disk(&mut m, w, [30.0, 160.0], 7.0);
    paint_disk(&mut m, w, [42.0, 160.0], 7.0);
    // rotation: pixel (i, j) → (h − 1 − j, i) of an h × w image; a point (x, y) → (h − y, x)
    let mut rot = vec![0u8; w * h];
    for j in 0..h {
        for i in 0..w {
            rot[(h - 1 - j) + h * i] = m[i + w * j];
        }
    }
    let p = SurfParams::default();
    let (a, _, _) = detect(&m, w, h, false, &p).unwrap();
    let (b, _, _) = detect(&rot, h, w, false, &p).unwrap();
    assert_eq!(a.len(), b.len(), "{a:?}\n{b:?}");
    let mut worst: f64 = 0.0;
    for x in &a {
        let want = [h as f64 - x.center[1], x.center[0]];
        let y = b
            .iter()
            .min_by(|p, q| {
                let d =
                    |z: &mmed::surf::SurfBlob| (z.center[0] - want[0]).hypot(z.center[1] - want[1]);
                d(p).total_cmp(&d(q))
            })
            .unwrap();
        let d = (y.center[0] - want[0]).hypot(y.center[1] - want[1]);
        worst = worst.max(d);
        assert!(d < 0.5, "{x:?} → {y:?} (want centre {want:?})");
        assert!((y.radius / x.radius - 1.0).abs() < 0.05, "{x:?} → {y:?}");
    }
    println!(
        "90° rotation: {} blobs, worst centre difference {worst:.3} px",
        a.len()
    );
}

/// The RAL of rfgen fields (power a = 3, the demo's) at 1024², block-averaged to 512² and
/// 256², averaged over six fields. One field's RAL moves between resolutions by up to ±25 %
/// with SURF (±12 % with the components detector): a small blob that appears or vanishes
/// next to a large one changes a nearest-neighbour distance by its whole length (the
/// figures per field are in docs/VALIDATION.md). The measure is resolution independent in
/// the mean, which is what this checks.
#[test]
fn the_mean_ral_does_not_depend_on_the_resolution() {
    let mut g = power_field_generator(1024, 3.0);
    let down = |f: &Field, k: usize| {
        let n = f.shape[0] / k;
        Field::from_fn([n, n, 1], |i, j, _| {
            let mut s = 0.0f64;
            for dj in 0..k {
                for di in 0..k {
                    s += f.get(i * k + di, j * k + dj, 0) as f64;
                }
            }
            (s / (k * k) as f64) as f32
        })
    };
    let p = MmedParams {
        detector: Detector::Surf,
        ..Default::default()
    };
    let seeds = 1..=6u64;
    let mut sums = [0.0f64; 3];
    for seed in seeds.clone() {
        let fine = g.generate(rfgen::random::realization_seed(seed, 0), 0);
        let mut row = Vec::new();
        for (k, f) in [fine.clone(), down(&fine, 2), down(&fine, 4)]
            .iter()
            .enumerate()
        {
            let m = measure_mmed(&Slice::from_field_2d(f).unwrap(), &p).unwrap();
            let c =
                measure_mmed(&Slice::from_field_2d(f).unwrap(), &MmedParams::default()).unwrap();
            sums[k] += m.report.ral;
            row.push(format!(
                "{:.4} ({} blobs; components {:.4}, {})",
                m.report.ral,
                m.circles.len(),
                c.report.ral,
                c.circles.len()
            ));
        }
        println!("field {seed}: n = 1024, 512, 256: {}", row.join(", "));
    }
    let n = seeds.count() as f64;
    let means = sums.map(|s| s / n);
    let mean = means.iter().sum::<f64>() / 3.0;
    println!("mean RAL at n = 1024, 512, 256: {means:.4?}");
    for m in means {
        assert!((m / mean - 1.0).abs() < 0.10, "mean RALs {means:?}");
    }
}

#[test]
fn blobs_do_not_depend_on_the_thread_count() {
    let f = power_field_generator(512, 2.0).generate(rfgen::random::realization_seed(3, 0), 0);
    let s = Slice::from_field_2d(&f).unwrap();
    let p = MmedParams {
        detector: Detector::Surf,
        ..Default::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| measure_mmed(&s, &p).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert!(a.circles.len() > 50);
    assert_eq!(a.circles, b.circles);
    assert_eq!(a.report.surf, b.report.surf);
}
