//! Benchmark of one MMED measurement end to end (Otsu threshold, labelling, boundary and
//! area filters, circle fits, Delaunay nearest neighbours) on an n × n rfgen field.
//!
//! ```text
//! cargo run --release -p mmed --example mmed_bench -- [--n 1024] [--a 1.5]
//!     [--convention amplitude|power] [--seed 1] [--reps 30] [--threads 0] [--npy PATH]
//!     [--detector components|surf] [--mask-npy PATH] [--circles-csv PATH]
//! ```
//!
//! `--mask-npy` writes the binary image the detector sees (uint8, the components kept by
//! the boundary and area filters) and `--circles-csv` the circles found (x, y, r in pixels,
//! x along the second numpy axis), for the SURF peer `bench/mmed_surf_peer.py`.
//!
//! The field is generated outside the timed region; `--npy` writes it (float32, shape
//! (n, n), row j = y index) for the scikit-image peer `bench/mmed_peer.py`. Prints one JSON
//! object: median and minimum wall time per measurement in ms, the median stage timings and
//! the result (circles, MMED, RAL) so the peer's answer can be compared.

use std::io::Write;
use std::time::Instant;

use mmed::input::Slice;
use mmed::measure::{Detector, MmedParams, kept_mask, measure_mmed};

fn arg<T: std::str::FromStr>(args: &[String], name: &str, default: T) -> T {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{name}: cannot parse '{v}'"))
        })
        .unwrap_or(default)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Writes a 2D array in NumPy's `.npy` format (version 1.0, C order): `descr` is the numpy
/// type (`<f4`, `|u1`), `data` the values' little-endian bytes.
fn write_npy(path: &std::path::Path, h: usize, w: usize, descr: &str, data: &[u8]) {
    let mut header =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({h}, {w}), }}");
    // magic (6) + version (2) + header length (2) + header + '\n' must be a multiple of 64
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    ldpm_formats::container::write_atomic(path, |f| {
        f.write_all(b"\x93NUMPY\x01\x00")?;
        f.write_all(&(header.len() as u16).to_le_bytes())?;
        f.write_all(header.as_bytes())?;
        f.write_all(data)
    })
    .expect("writing the .npy file");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = arg(&args, "--n", 1024);
    let a: f64 = arg(&args, "--a", 1.5);
    let seed: u64 = arg(&args, "--seed", 1);
    let reps: usize = arg(&args, "--reps", 30).max(1);
    let threads: usize = arg(&args, "--threads", 0);
    let convention: rfgen::spectrum::Convention = arg(
        &args,
        "--convention",
        rfgen::spectrum::Convention::Amplitude,
    );
    ldpm_formats::cli::set_threads(threads).expect("thread pool");

    let mut g = rfgen::random::FieldGenerator::new(
        [n, n, 1],
        rfgen::random::RandomParams {
            a,
            convention,
            ..Default::default()
        },
    )
    .expect("field generator");
    let field = g.generate(rfgen::random::realization_seed(seed, 0), 0);
    if let Some(i) = args.iter().position(|s| s == "--npy") {
        let bytes: Vec<u8> = field.values.iter().flat_map(|v| v.to_le_bytes()).collect();
        write_npy(std::path::Path::new(&args[i + 1]), n, n, "<f4", &bytes);
    }
    let slice = Slice::from_field_2d(&field).expect("2D field");
    let params = MmedParams {
        detector: arg(&args, "--detector", Detector::Components),
        ..Default::default()
    };

    // warm-up (starts the thread pool, faults the pages in)
    let first = measure_mmed(&slice, &params).expect("measurement");
    if let Some(i) = args.iter().position(|s| s == "--mask-npy") {
        let kept = kept_mask(&first.labels, &first.status);
        write_npy(std::path::Path::new(&args[i + 1]), n, n, "|u1", &kept);
    }
    if let Some(i) = args.iter().position(|s| s == "--circles-csv") {
        let mut s = String::from("x,y,r\n");
        for c in &first.circles {
            s += &format!(
                "{},{},{}\n",
                c.circle.center[0], c.circle.center[1], c.circle.radius
            );
        }
        std::fs::write(&args[i + 1], s).expect("writing the circles");
    }
    let mut total = Vec::with_capacity(reps);
    let mut stages: [Vec<f64>; 5] = Default::default();
    for _ in 0..reps {
        let t0 = Instant::now();
        let m = std::hint::black_box(measure_mmed(std::hint::black_box(&slice), &params))
            .expect("measurement");
        total.push(t0.elapsed().as_secs_f64() * 1e3);
        let t = m.report.timings_ms;
        for (v, x) in stages
            .iter_mut()
            .zip([t.threshold, t.label, t.filter, t.fit, t.nn])
        {
            v.push(x);
        }
    }
    let min = total.iter().copied().fold(f64::INFINITY, f64::min);
    let med = median(&mut total);
    let [th, la, fi, fit, nn] = stages.map(|mut v| median(&mut v));
    let r = &first.report;
    println!(
        "{{\"n\": {n}, \"a\": {a}, \"convention\": \"{}\", \"detector\": \"{}\", \"threads\": {}, \"reps\": {reps}, \
         \"median_ms\": {med:.4}, \"min_ms\": {min:.4}, \
         \"stages_median_ms\": {{\"threshold\": {th:.4}, \"label\": {la:.4}, \"filter\": {fi:.4}, \"fit\": {fit:.4}, \"nn\": {nn:.4}}}, \
         \"threshold\": {}, \"min_area_px\": {}, \"components\": {}, \"circles\": {}, \"mmed_px\": {}, \"ral\": {}}}",
        convention.name(),
        params.detector.name(),
        rayon::current_num_threads(),
        r.threshold.value,
        r.min_area_px,
        r.components.total,
        r.components.kept,
        r.mmed_px,
        r.ral
    );
}
