//! Benchmark driver for `bench/tessellate.sh` (not a test; timings only mean something on an
//! otherwise idle machine).
//!
//! ```text
//! tessellate_bench gen DIR [N]        point sets (TetGen .node) and seed-like particles
//! tessellate_bench delaunay FILE.node [REPS]   median Delaunay time of our construction
//! ```
//!
//! `gen` writes `random.node` (N uniform points in the unit cube, seed 42), `ldpm.node`
//! (an LDPM-like set: regular grids on the six faces plus uniform interior points),
//! `seed-cube.particles` (150 mm cube) and `seed-cylinder.particles` (Ø150 × 300 mm), both
//! synthetic stand-ins with the seed's d_0 = 4 mm, d_a = 18 mm and a particle volume
//! fraction of 0.37, used when no `place` output is given.

use std::io::{BufRead, Write};
use std::path::Path;
use std::time::Instant;

use ldpm_formats::{Provenance, save};
use tessellate::synthetic::{
    SyntheticSpec, box_particles, cylinder_particles, ldpm_like_points, random_points,
};

fn write_node(path: &Path, pts: &[[f64; 3]]) {
    let f = std::fs::File::create(path).unwrap();
    let mut w = std::io::BufWriter::new(f);
    writeln!(w, "{} 3 0 0", pts.len()).unwrap();
    for (i, p) in pts.iter().enumerate() {
        writeln!(w, "{} {:.17e} {:.17e} {:.17e}", i, p[0], p[1], p[2]).unwrap();
    }
}

fn read_node(path: &Path) -> Vec<[f64; 3]> {
    let f = std::fs::File::open(path).unwrap();
    let mut lines = std::io::BufReader::new(f).lines();
    let n: usize = lines
        .next()
        .unwrap()
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let mut pts = Vec::with_capacity(n);
    for l in lines.take(n) {
        let l = l.unwrap();
        let v: Vec<f64> = l
            .split_whitespace()
            .skip(1)
            .take(3)
            .map(|x| x.parse().unwrap())
            .collect();
        pts.push([v[0], v[1], v[2]]);
    }
    pts
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("gen") => {
            let dir = Path::new(&args[2]);
            let n: usize = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(100_000);
            std::fs::create_dir_all(dir).unwrap();
            write_node(&dir.join("random.node"), &random_points(n, 42));
            write_node(&dir.join("ldpm.node"), &ldpm_like_points(n, 42));
            let spec = SyntheticSpec {
                d0: 4.0,
                da: 18.0,
                fraction: 0.37,
                spacing: 6.0,
                gap: 0.1,
                attempts: 5000,
                seed: 2019,
            };
            let prov = Provenance::new("tessellate_bench", "0", "{}", Some(2019));
            let cube = box_particles([150.0; 3], &spec);
            save(dir.join("seed-cube.particles"), &prov, &cube).unwrap();
            let cyl = cylinder_particles(150.0, 300.0, &spec);
            save(dir.join("seed-cylinder.particles"), &prov, &cyl).unwrap();
            eprintln!(
                "wrote {n}-point sets; seed cube {} nodes, seed cylinder {} nodes",
                cube.len(),
                cyl.len()
            );
        }
        Some("delaunay") => {
            let pts = read_node(Path::new(&args[2]));
            let reps: usize = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(5);
            let mut times = Vec::new();
            let mut tets = 0;
            for _ in 0..reps {
                let t = Instant::now();
                let d = tessellate::delaunay::tetrahedralize(&pts).unwrap();
                times.push(t.elapsed().as_secs_f64());
                tets = d.tets.len();
                std::hint::black_box(&d);
            }
            times.sort_by(f64::total_cmp);
            println!(
                "{{\"points\": {}, \"tets\": {}, \"median_s\": {}, \"min_s\": {}}}",
                pts.len(),
                tets,
                times[times.len() / 2],
                times[0]
            );
        }
        _ => {
            eprintln!("usage: tessellate_bench gen DIR [N] | delaunay FILE.node [REPS]");
            std::process::exit(2);
        }
    }
}
