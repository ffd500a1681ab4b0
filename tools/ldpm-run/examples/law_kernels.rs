//! The Cusatis law alone, scalar against vector (issue 19): ns per facet update on facets
//! held in cache, for three mixes of strain states (all elastic-range tension and
//! compression; a tenth softening; a fifth crushed or sliding). Scalar (`stress` facet by
//! facet), the vector path on portable lanes (`F4`), on AVX2's four lanes and on AVX-512's
//! eight (each where this CPU has it, else the widest it has: `widest_isa`). Best of
//! `--reps` passes of `--facets` facets, the four interleaved so host drift hits all. JSON
//! on stdout.
//!
//!     cargo run --release -p ldpm-run --example law_kernels -- [--facets N] [--reps R]

use std::hint::black_box;
use std::time::Instant;

use ldpm_run::law::FacetInput;
use ldpm_run::law::FacetLaw;
use ldpm_run::law::cusatis::{Cusatis, CusatisHistory, CusatisParams};
use ldpm_run::law::lanes::Isa;

/// The seed material preset (pipelines/configs/materials/seed.toml).
fn seed() -> CusatisParams {
    let text = ldpm_run::config::merge_material_preset(
        "[time]\nt_end = 1e-4\n",
        include_str!("../../../pipelines/configs/materials/seed.toml"),
    )
    .expect("the seed preset merges");
    ldpm_run::config::RunConfig::from_toml(&text)
        .expect("the seed preset parses")
        .material
        .cusatis()
        .expect("the seed preset is a Cusatis material")
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Inputs and histories of `n` facets: `soft` of them past their tensile strength, `crush`
/// of them crushed or sliding, the rest in the elastic range (half in tension).
fn facets(n: usize, soft: f64, crush: f64) -> (Vec<FacetInput>, Vec<CusatisHistory>) {
    let p = seed();
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let crack = p.sigma_t / p.e0;
    let ec0 = p.sigma_c0 / p.e0;
    let mut inputs = Vec::with_capacity(n);
    let mut hist = Vec::with_capacity(n);
    for f in 0..n {
        let x = r.next();
        let (e, h) = if x < soft {
            let e = [
                3.0 * crack * (1.0 + r.next()),
                crack * r.next(),
                crack * r.next(),
            ];
            (e, e[0] * 0.99)
        } else if x < soft + crush {
            (
                [
                    -2.0 * ec0 * (1.0 + r.next()),
                    ec0 * r.next(),
                    ec0 * r.next(),
                ],
                0.0,
            )
        } else {
            let s = if r.next() < 0.5 { 0.5 } else { -3.0 };
            (
                [
                    s * crack * r.next(),
                    0.3 * crack * r.next(),
                    0.3 * crack * r.next(),
                ],
                0.0,
            )
        };
        let eo = e.map(|v| v * 0.999);
        let so = [e[0].min(0.0) * p.e0 * 0.999, 0.0, 0.0];
        inputs.push(FacetInput {
            facet: f,
            eps: e,
            eps_old: eo,
            sigma_old: so,
            eps_v: e[0] * 0.5,
            length: 2.0 + 10.0 * r.next(),
            dt: 1e-7,
        });
        hist.push(CusatisHistory {
            eps_n_max: h,
            eps_t_max: 0.0,
            work: 0.0,
        });
    }
    (inputs, hist)
}

fn arg(name: &str, default: usize) -> usize {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1))
        .map_or(default, |v| v.parse().expect("a number"))
}

fn main() {
    let n = arg("--facets", 2304) / 12 * 12;
    let reps = arg("--reps", 400);
    let law = Cusatis::new(seed());
    let mut rows = Vec::new();
    for (name, soft, crush) in [
        ("elastic range", 0.0, 0.0),
        ("10 % softening", 0.1, 0.0),
        ("20 % crushed or sliding", 0.0, 0.2),
    ] {
        let (inputs, hist0) = facets(n, soft, crush);
        let mut out = vec![[0.0; 3]; n];
        let isas = [Isa::Baseline, Isa::Avx2, Isa::Avx512];
        let mut best = [f64::INFINITY; 4];
        for _ in 0..reps {
            for (k, b) in best.iter_mut().enumerate() {
                let mut h = hist0.clone();
                let t = Instant::now();
                if k == 0 {
                    for ((i, hk), o) in inputs.iter().zip(&mut h).zip(&mut out) {
                        *o = law.stress(black_box(i), hk);
                    }
                } else {
                    ldpm_run::law::stress_blocks(&law, &inputs, &mut h, &mut out, isas[k - 1]);
                }
                black_box(&out);
                *b = b.min(t.elapsed().as_secs_f64() * 1e9 / n as f64);
            }
        }
        rows.push(format!(
            "{{\"mix\": \"{name}\", \"scalar_ns\": {:.2}, \"baseline_ns\": {:.2}, \"avx2_ns\": {:.2}, \"avx512_ns\": {:.2}, \"widest_isa\": \"{}\"}}",
            best[0],
            best[1],
            best[2],
            best[3],
            Isa::best().name()
        ));
    }
    println!(
        "{{\"facets\": {n}, \"reps\": {reps}, \"rows\": [{}]}}",
        rows.join(", ")
    );
}
