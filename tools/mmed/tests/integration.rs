//! Integration tests of `mmed`: the seed's periodic field, synthetic disk images, the
//! nearest-neighbour oracle, RAL of rfgen fields against a and resolution, and the CLI's
//! failure modes. Modules mirror `src/`.

use std::f64::consts::{PI, SQRT_2};

use ldpm_formats::field::Field;
use mmed::MmedError;
use mmed::fit::FitMethod;
use mmed::input::Slice;
use mmed::label::Connectivity;
use mmed::measure::{Boundary, MmedParams, measure_mmed};

/// f = cos(2πx/λ)·cos(2πy/λ) sampled at the pixel centres of an n × n lattice.
fn cos_cos(n: usize, lambda: f64) -> Field {
    Field::from_fn([n, n, 1], |i, j, _| {
        let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
        ((2.0 * PI * x / lambda).cos() * (2.0 * PI * y / lambda).cos()) as f32
    })
}

mod periodic_field {
    use super::*;

    /// The seed's Figure 3a: positive blobs on a square lattice rotated by 45°, touching
    /// only at corners; with 4-connectivity the MMED is λ/√2.
    #[test]
    fn cos_cos_gives_lambda_over_sqrt2() {
        let lambda = 64.0;
        let slice = Slice::from_field_2d(&cos_cos(512, lambda)).unwrap();
        for fit in [FitMethod::Area, FitMethod::Kasa, FitMethod::Taubin] {
            let p = MmedParams {
                connectivity: Connectivity::Four,
                fit,
                ..Default::default()
            };
            let m = measure_mmed(&slice, &p).unwrap();
            let want = lambda / SQRT_2;
            let got = m.report.nn_px.mean;
            assert!(
                (got - want).abs() < 0.01 * want,
                "{fit:?}: MMED {got} px, want {want}"
            );
            // 8 × 8 periods, 2 blobs per period; the blobs cut by the border are removed
            assert!(m.report.components.kept >= 90, "{:?}", m.report.components);
            assert!(m.report.components.touching_boundary > 0);
            assert!((m.report.ral - want / 512.0).abs() < 0.01 * want / 512.0);
            eprintln!("cos·cos λ = 64, fit {fit:?}: MMED {got:.4} px (λ/√2 = {want:.4})");
        }
    }

    /// 8-connectivity joins the corner-touching blobs into one cluster spanning the image.
    #[test]
    fn eight_connectivity_merges_the_lattice() {
        let slice = Slice::from_field_2d(&cos_cos(512, 64.0)).unwrap();
        let p = MmedParams {
            connectivity: Connectivity::Eight,
            ..Default::default()
        };
        assert!(matches!(
            measure_mmed(&slice, &p),
            Err(MmedError::TooFewBlobs { kept: 0, .. })
        ));
    }

    /// On the torus every blob is whole: 128 blobs, all at exactly λ/√2.
    #[test]
    fn periodic_boundary_keeps_every_blob() {
        let lambda = 64.0;
        let slice = Slice::from_field_2d(&cos_cos(512, lambda)).unwrap();
        let p = MmedParams {
            boundary: Boundary::Periodic,
            ..Default::default()
        };
        let m = measure_mmed(&slice, &p).unwrap();
        assert_eq!(m.report.components.kept, 128);
        assert_eq!(m.report.components.wrapping, 0);
        assert!((m.report.nn_px.mean - lambda / SQRT_2).abs() < 1e-6);
        assert!(m.report.nn_px.std < 1e-6);
    }
}

mod disks {
    use super::*;
    use image::ImageEncoder;

    /// Interior disks (x, y, r) in a 300 × 240 image, well apart.
    const DISKS: [(f64, f64, f64); 8] = [
        (60.3, 50.7, 12.0),
        (120.5, 48.2, 15.5),
        (200.8, 60.1, 10.2),
        (70.4, 130.6, 18.3),
        (150.2, 140.9, 9.4),
        (230.6, 150.3, 14.1),
        (100.1, 200.5, 11.7),
        (190.3, 205.2, 13.6),
    ];
    /// Disks cut by the border.
    const CUT: [(f64, f64, f64); 3] =
        [(5.0, 120.0, 12.0), (295.0, 30.0, 10.0), (150.0, 238.0, 8.0)];

    fn disk_png() -> Vec<u8> {
        let (w, h) = (300u32, 240u32);
        let mut px = vec![20u8; (w * h) as usize];
        for j in 0..h {
            for i in 0..w {
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                if DISKS
                    .iter()
                    .chain(&CUT)
                    .any(|&(cx, cy, r)| (x - cx).powi(2) + (y - cy).powi(2) <= r * r)
                {
                    px[(i + w * j) as usize] = 230;
                }
            }
        }
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new(&mut out)
            .write_image(&px, w, h, image::ExtendedColorType::L8)
            .unwrap();
        out
    }

    /// The mean nearest-neighbour distance of the true centres (all pairs, by hand).
    fn true_mean_nn() -> f64 {
        let mut sum = 0.0;
        for (i, a) in DISKS.iter().enumerate() {
            let mut best = f64::INFINITY;
            for (j, b) in DISKS.iter().enumerate() {
                if i != j {
                    best = best.min(((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt());
                }
            }
            sum += best;
        }
        sum / DISKS.len() as f64
    }

    #[test]
    fn centres_radii_and_mean_distance_are_recovered() {
        let slice = Slice::decode_png(&disk_png(), "disks.png").unwrap();
        assert!(slice.levels_u8.is_some());
        for fit in [FitMethod::Area, FitMethod::Kasa, FitMethod::Taubin] {
            let p = MmedParams {
                fit,
                ..Default::default()
            };
            let m = measure_mmed(&slice, &p).unwrap();
            let c = m.report.components;
            assert_eq!(c.total, 11, "{c:?}");
            assert_eq!(c.touching_boundary, 3, "the cut disks are dropped");
            assert_eq!(c.kept, 8);
            assert!(m.report.threshold.method.contains("imageproc"));
            for &(x, y, r) in &DISKS {
                let got = m
                    .circles
                    .iter()
                    .min_by(|a, b| {
                        let da = (a.circle.center[0] - x).hypot(a.circle.center[1] - y);
                        let db = (b.circle.center[0] - x).hypot(b.circle.center[1] - y);
                        da.total_cmp(&db)
                    })
                    .unwrap();
                let dc = (got.circle.center[0] - x).hypot(got.circle.center[1] - y);
                assert!(dc < 0.5, "{fit:?}: centre of ({x}, {y}) off by {dc}");
                let dr = (got.circle.radius - r).abs();
                assert!(dr < 1.0, "{fit:?}: radius {} for {r}", got.circle.radius);
            }
            let want = true_mean_nn();
            let got = m.report.nn_px.mean;
            assert!(
                (got - want).abs() < 0.5,
                "{fit:?}: mean nn {got}, want {want}"
            );
            eprintln!(
                "disks, fit {fit:?}: mean nn {got:.4} px (true {want:.4}); worst radius error {:.3}",
                DISKS
                    .iter()
                    .map(|&(x, y, r)| m
                        .circles
                        .iter()
                        .filter(|c| (c.circle.center[0] - x).hypot(c.circle.center[1] - y) < 1.0)
                        .map(|c| (c.circle.radius - r).abs())
                        .fold(0.0, f64::max))
                    .fold(0.0, f64::max)
            );
        }
    }

    /// Phase low measures the background's blobs: here the background is one component
    /// touching the border, so nothing is left.
    #[test]
    fn phase_low_of_disks_has_no_blobs() {
        let slice = Slice::decode_png(&disk_png(), "disks.png").unwrap();
        let p = MmedParams {
            phase: mmed::threshold::Phase::Low,
            ..Default::default()
        };
        let e = measure_mmed(&slice, &p).unwrap_err();
        assert!(matches!(e, MmedError::TooFewBlobs { .. }), "{e}");
    }
}

mod nn {
    use mmed::nn::{nearest_neighbours, nearest_neighbours_brute};
    use rand::{RngExt, SeedableRng};

    /// Large uniform and clustered sets, plus sets on an integer grid (many exact ties).
    #[test]
    fn spade_agrees_with_brute_force_on_large_sets() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let uniform: Vec<[f64; 2]> = (0..3000)
            .map(|_| [rng.random::<f64>() * 1024.0, rng.random::<f64>() * 1024.0])
            .collect();
        let mut clustered = Vec::new();
        for _ in 0..40 {
            let c = [rng.random::<f64>() * 1000.0, rng.random::<f64>() * 1000.0];
            for _ in 0..50 {
                clustered.push([
                    c[0] + rng.random::<f64>() * 3.0,
                    c[1] + rng.random::<f64>() * 3.0,
                ]);
            }
        }
        let grid: Vec<[f64; 2]> = (0..2000)
            .map(|_| {
                [
                    rng.random_range(0..60u32) as f64 + 0.5,
                    rng.random_range(0..60u32) as f64 + 0.5,
                ]
            })
            .collect();
        for pts in [uniform, clustered, grid] {
            assert_eq!(
                nearest_neighbours(&pts).unwrap(),
                nearest_neighbours_brute(&pts)
            );
        }
    }
}

mod rfgen_fields {
    use super::*;
    use mmed::sweep::{SweepParams, SweepReport, run_sweep, sweep_table};
    use rfgen::spectrum::Convention;

    fn sweep(n: usize, r: usize, a: &[f64], conv: Convention, conn: Connectivity) -> SweepReport {
        let p = SweepParams {
            exponents: a.to_vec(),
            realizations: r,
            n,
            convention: conv,
            seed: 2026,
            mmed: MmedParams {
                connectivity: conn,
                ..Default::default()
            },
            ..Default::default()
        };
        let rep = run_sweep(&p, &mut |_, _| {}).unwrap();
        eprintln!(
            "n = {n}, R = {r}, {} convention, {conn:?}-connectivity\n{}",
            conv.name(),
            sweep_table(&rep)
        );
        rep
    }

    const A: [f64; 6] = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5];

    /// RAL increases strictly with a over 1.0 … 3.5 (n = 512, 8 realizations each) with
    /// the power convention (|F(k)|² = k^-a), where every exponent leaves blobs to measure.
    #[test]
    fn ral_increases_strictly_with_a_power_convention() {
        let rep = sweep(512, 8, &A, Convention::Power, Connectivity::Four);
        for w in rep.rows.windows(2) {
            assert!(w[0].ok >= 6 && w[1].ok >= 6, "too many failed realizations");
            assert!(
                w[1].ral_mean > w[0].ral_mean,
                "RAL({}) = {} is not above RAL({}) = {}",
                w[1].a,
                w[1].ral_mean,
                w[0].a,
                w[0].ral_mean
            );
        }
    }

    /// With rfgen's default amplitude convention (|F(k)| = k^-a, power k^-2a) RAL increases
    /// strictly over the exponents that can be measured (a ≤ 2); from a = 2.5 on the field is
    /// a handful of box-sized blobs, every one cut by the image boundary, and MMED has
    /// nothing left to measure (documented in docs/mmed.md).
    #[test]
    fn amplitude_convention_measurable_up_to_a2_then_no_blobs() {
        let rep = sweep(512, 8, &A, Convention::Amplitude, Connectivity::Four);
        let measurable: Vec<_> = rep.rows.iter().filter(|r| r.a <= 2.0).collect();
        for w in measurable.windows(2) {
            assert!(w[0].ok > 0 && w[1].ok > 0);
            assert!(
                w[1].ral_mean > w[0].ral_mean,
                "{} vs {}",
                w[1].ral_mean,
                w[0].ral_mean
            );
        }
        for r in rep.rows.iter().filter(|r| r.a >= 2.5) {
            assert_eq!(r.ok, 0, "a = {}: {} realizations measured", r.a, r.ok);
        }
    }

    /// The same field is self-similar: for a = 3 (power convention) the RAL at n = 256 and
    /// n = 512 agree within 15 % (32 realizations each, so the statistical error of each
    /// mean is about 5 %). With rfgen's amplitude convention a = 3 has no measurable blobs;
    /// its amplitude-convention twin is a = 1.5, which is the same field as power a = 3.
    #[test]
    fn ral_is_resolution_independent_for_a3() {
        for conn in [Connectivity::Four, Connectivity::Eight] {
            let lo = sweep(256, 32, &[3.0], Convention::Power, conn);
            let hi = sweep(512, 32, &[3.0], Convention::Power, conn);
            let (a, b) = (lo.rows[0].ral_mean, hi.rows[0].ral_mean);
            let rel = (a - b).abs() / b;
            eprintln!(
                "{conn:?}: RAL(256) = {a:.5}, RAL(512) = {b:.5}, difference {:.1} %",
                100.0 * rel
            );
            assert!(rel < 0.15, "{conn:?}: RAL(256) = {a}, RAL(512) = {b}");
        }
        let twin = sweep(256, 4, &[1.5], Convention::Amplitude, Connectivity::Four);
        let power = sweep(256, 4, &[3.0], Convention::Power, Connectivity::Four);
        assert_eq!(
            twin.rows[0].ral, power.rows[0].ral,
            "amplitude 1.5 ≡ power 3"
        );
    }
}

mod cli {
    use super::*;
    use ldpm_formats::{Provenance, save};
    use std::path::Path;
    use std::process::Command;

    fn mmed(args: &[&str]) -> (i32, String, String) {
        let out = Command::new(env!("CARGO_BIN_EXE_mmed"))
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }

    fn save_field(dir: &Path, name: &str, f: &Field) -> String {
        let p = dir.join(name);
        save(&p, &Provenance::new("test", "0", "{}", None), f).unwrap();
        p.to_str().unwrap().to_owned()
    }

    #[test]
    fn measure_writes_report_overlay_and_circles() {
        let d = tempfile::tempdir().unwrap();
        let f = save_field(d.path(), "cc.field", &cos_cos(256, 32.0));
        let ov = d.path().join("ov.png");
        let csv = d.path().join("c.csv");
        let js = d.path().join("r.json");
        let (code, out, err) = mmed(&[
            "measure",
            &f,
            "--overlay",
            ov.to_str().unwrap(),
            "--circles",
            csv.to_str().unwrap(),
            "-o",
            js.to_str().unwrap(),
            "--size",
            "150",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("RAL") && out.contains("mm"), "{out}");
        let img = image::open(&ov).unwrap();
        assert_eq!((img.width(), img.height()), (1024, 1024)); // auto scale 4
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
        let ral = v["ral"].as_f64().unwrap();
        let want = 32.0 / SQRT_2 / 256.0;
        assert!((ral - want).abs() < 0.01 * want, "{ral}");
        assert!((v["length_mm"].as_f64().unwrap() - 150.0 * ral).abs() < 1e-9);
        let n = v["circles"].as_array().unwrap().len();
        assert_eq!(
            std::fs::read_to_string(&csv).unwrap().lines().count(),
            n + 1
        );
        // `mmed FILE` is `mmed measure FILE`; --json prints the same report
        let (code, out, _) = mmed(&[&f, "--json", "-q"]);
        assert_eq!(code, 0);
        let w: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(w["ral"], v["ral"]);
    }

    #[test]
    fn surf_measure_lists_blobs_with_response_and_scale() {
        let d = tempfile::tempdir().unwrap();
        let f = save_field(d.path(), "cc.field", &cos_cos(256, 32.0));
        let csv = d.path().join("c.csv");
        let js = d.path().join("r.json");
        let ov = d.path().join("ov.png");
        let (code, out, err) = mmed(&[
            "measure",
            &f,
            "--detector",
            "surf",
            "--circles",
            csv.to_str().unwrap(),
            "--overlay",
            ov.to_str().unwrap(),
            "-o",
            js.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("surf ") && out.contains("blobs"), "{out}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
        assert_eq!(v["detector"], "surf");
        assert_eq!(v["surf"]["resolved"]["upsample"], 2); // 256 px → ×2
        let circles = v["circles"].as_array().unwrap();
        assert!(!circles.is_empty());
        for c in circles {
            let (r, s) = (
                c["circle"]["radius"].as_f64().unwrap(),
                c["scale"].as_f64().unwrap(),
            );
            // radius = (2.5 σ_u − ½)/u on the ×2 grid
            assert!((r - (2.5 * 2.0 * s - 0.5) / 2.0).abs() < 1e-9, "{c}");
            assert!(c["response"].as_f64().unwrap() > mmed::surf::DEFAULT_THRESHOLD);
        }
        let ral = v["ral"].as_f64().unwrap();
        let want = 32.0 / SQRT_2 / 256.0;
        assert!((ral - want).abs() < 0.01 * want, "{ral}");
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(
            text.starts_with("x_px,y_px,r_px,area_px,label,nn,nn_distance_px,response,scale_px")
        );
        assert_eq!(text.lines().count(), circles.len() + 1);
        assert!(image::open(&ov).is_ok());
        // the sweep takes the detector too
        let (code, out, err) = mmed(&[
            "sweep",
            "--detector",
            "surf",
            "--n",
            "128",
            "-R",
            "2",
            "--a",
            "1.5",
            "--convention",
            "power",
            "-q",
        ]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("1.50"), "{out}");
    }

    #[test]
    fn failures_are_one_line_errors_with_exit_status_2() {
        let d = tempfile::tempdir().unwrap();
        let constant = save_field(
            d.path(),
            "c.field",
            &Field::from_fn([64, 64, 1], |_, _, _| 1.5),
        );
        let one_blob = save_field(
            d.path(),
            "one.field",
            &Field::from_fn([64, 64, 1], |i, j, _| {
                let r2 = (i as f32 - 31.5).powi(2) + (j as f32 - 31.5).powi(2);
                (-r2 / 100.0).exp()
            }),
        );
        let cube = save_field(
            d.path(),
            "cube.field",
            &Field::from_fn([16, 16, 16], |i, j, k| (i + j * k) as f32),
        );
        let rgb = d.path().join("rgb.png");
        image::RgbImage::new(16, 16).save(&rgb).unwrap();
        let not_a_field = d.path().join("x.field");
        std::fs::write(&not_a_field, b"hello").unwrap();
        let cases: Vec<(Vec<String>, &str)> = vec![
            (vec![constant.clone()], "Otsu"),
            (vec![one_blob.clone()], "at least 2"),
            (vec![rgb.to_str().unwrap().into()], "grayscale"),
            (vec![cube.clone()], "--slice"),
            (vec![cube.clone(), "--slice".into(), "q:0.5".into()], "axis"),
            (vec![not_a_field.to_str().unwrap().into()], "x.field"),
            (vec!["/nonexistent/f.field".into()], "f.field"),
            (
                vec![one_blob.clone(), "--fit".into(), "surf".into()],
                "surf",
            ),
            (vec![one_blob.clone(), "--size=-3".into()], "--size"),
            (
                vec![one_blob.clone(), "--threads".into(), "100000".into()],
                "at most 1024",
            ),
            (
                vec![one_blob.clone(), "--detector".into(), "sift".into()],
                "surf or components",
            ),
            (
                vec![one_blob.clone(), "--detector".into(), "surf".into()],
                "SURF found",
            ),
            (
                vec![
                    one_blob.clone(),
                    "--detector=surf".into(),
                    "--surf-initial".into(),
                    "12".into(),
                ],
                "--surf-initial",
            ),
            (
                vec![
                    one_blob.clone(),
                    "--detector=surf".into(),
                    "--surf-scales=2".into(),
                ],
                "--surf-scales",
            ),
            (
                vec![
                    one_blob.clone(),
                    "--detector=surf".into(),
                    "--surf-threshold=-1".into(),
                ],
                "--surf-threshold",
            ),
            (
                vec![
                    one_blob.clone(),
                    "--detector=surf".into(),
                    "--surf-upsample=999".into(),
                ],
                "--surf-upsample",
            ),
            (
                vec![
                    one_blob.clone(),
                    "--detector=surf".into(),
                    "--surf-octaves=x".into(),
                ],
                "--surf-octaves",
            ),
            (
                vec![constant.clone(), "--slice".into(), "z:0.5".into()],
                "2D",
            ),
            (vec![], "INPUT"),
            (vec!["sweep".into(), "--n".into(), "4".into()], "--n"),
            (
                vec!["sweep".into(), "--chart".into(), "x.jpg".into()],
                ".png or .svg",
            ),
        ];
        for (args, needle) in cases {
            let a: Vec<&str> = args.iter().map(String::as_str).collect();
            let (code, out, err) = mmed(&a);
            assert_eq!(code, 2, "{args:?}: {err}");
            assert!(out.is_empty(), "{args:?} printed {out}");
            assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
            assert!(err.contains(needle), "{args:?}: '{err}' lacks '{needle}'");
            assert!(!err.contains("panicked"));
        }
        // a single blob is enough on the torus (its own image one period away)
        let (code, out, err) = mmed(&[&one_blob, "--boundary", "periodic", "-q"]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains("RAL         1.00000"), "{out}");
        // no half-written output after a failure
        let ov = d.path().join("never.png");
        let (code, _, _) = mmed(&[&constant, "--overlay", ov.to_str().unwrap()]);
        assert_eq!(code, 2);
        assert!(!ov.exists());
    }

    #[test]
    fn slices_of_3d_fields_are_pooled_identically_for_any_thread_count() {
        let d = tempfile::tempdir().unwrap();
        let mut g = rfgen::random::FieldGenerator::new(
            [64, 64, 64],
            rfgen::random::RandomParams {
                a: 1.0,
                ..Default::default()
            },
        )
        .unwrap();
        let f = save_field(
            d.path(),
            "cube.field",
            &g.generate(rfgen::random::realization_seed(3, 0), 0),
        );
        let (c1, o1, e1) = mmed(&[&f, "--slices", "z", "--json", "--threads", "1"]);
        let (c2, o2, _) = mmed(&[&f, "--slices", "z", "--json", "--threads", "2"]);
        assert_eq!((c1, c2), (0, 0), "{e1}");
        assert_eq!(o1, o2);
        let v: serde_json::Value = serde_json::from_str(&o1).unwrap();
        assert_eq!(v["slices"], 64);
        assert_eq!(v["per_slice"].as_array().unwrap().len(), 64);
        assert!(v["ral"].as_f64().unwrap() > 0.0);
        // one slice, and its RAL is relative to the field's side (64)
        let (c, o, _) = mmed(&[&f, "--slice", "y:0.25", "--json"]);
        assert_eq!(c, 0);
        let s: serde_json::Value = serde_json::from_str(&o).unwrap();
        assert_eq!(s["side_px"], 64);
        assert!(s["source"].as_str().unwrap().contains("y=16"));
    }

    #[test]
    fn sweep_writes_table_chart_and_csv() {
        let d = tempfile::tempdir().unwrap();
        let png = d.path().join("s.png");
        let svg = d.path().join("s.svg");
        let csv = d.path().join("s.csv");
        let args = [
            "sweep",
            "--n",
            "128",
            "-R",
            "2",
            "--a",
            "1,1.5",
            "--chart",
            png.to_str().unwrap(),
            "--chart",
            svg.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
            "-q",
        ];
        let (code, out, err) = mmed(&args);
        assert_eq!(code, 0, "{err}");
        assert_eq!(out.lines().count(), 3, "{out}");
        assert!(image::open(&png).is_ok());
        assert!(std::fs::read_to_string(&svg).unwrap().contains("RAL"));
        assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 3);
        // same seed, same table
        let (_, again, _) = mmed(&args);
        assert_eq!(again, out);
    }
}
