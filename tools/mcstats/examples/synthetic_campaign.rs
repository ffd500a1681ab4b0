//! Writes a synthetic campaign of run directories in the layout and with the tags of
//! `pipelines/paper.mk` (the seed's 600 runs by default), for the mcstats benchmark
//! (`bench/mcstats.sh`) and for trying mcstats without running the solver.
//!
//! ```sh
//! cargo run --release -p mcstats --example synthetic_campaign -- OUT [--reps 20] [--study 40] [--rows 500] [--seed 1]
//! ```
//!
//! Each run gets a `summary.json` with the fields mcstats reads and a `curve.csv` of `--rows`
//! rows (a softening curve through a random peak). Values are random but seeded.

use std::fs;
use std::path::{Path, PathBuf};

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde_json::json;

struct Args {
    out: PathBuf,
    reps: usize,
    study: usize,
    rows: usize,
    seed: u64,
}

fn parse() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut a = Args {
        out: PathBuf::new(),
        reps: 20,
        study: 40,
        rows: 500,
        seed: 1,
    };
    let mut out = None;
    while let Some(x) = it.next() {
        let mut num = |name: &str| -> Result<u64, String> {
            it.next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("{name} needs a number"))
        };
        match x.as_str() {
            "--reps" => a.reps = num("--reps")? as usize,
            "--study" => a.study = num("--study")? as usize,
            "--rows" => a.rows = num("--rows")? as usize,
            "--seed" => a.seed = num("--seed")?,
            s if !s.starts_with('-') && out.is_none() => out = Some(PathBuf::from(s)),
            s => return Err(format!("unknown argument {s}")),
        }
    }
    a.out =
        out.ok_or("usage: synthetic_campaign OUT [--reps N] [--study N] [--rows N] [--seed N]")?;
    Ok(a)
}

fn write_run(dir: &Path, tags: &[(&str, String)], geom: &str, rows: usize, rng: &mut Pcg64Mcg) {
    let bending = geom == "beam";
    fs::create_dir_all(dir).unwrap();
    let f_scale = 1.0 + 0.08 * (rng.random::<f64>() - 0.5);
    let d_scale = 1.0 + 0.15 * (rng.random::<f64>() - 0.5);
    let (specimen, area, length, f_peak, d_peak) = if bending {
        (
            json!({"Prism": {"lx": 400.0, "ly": 100.0, "lz": 100.0}}),
            10000.0,
            100.0,
            9000.0 * f_scale,
            0.06 * d_scale,
        )
    } else if geom == "cylinder" {
        let area = std::f64::consts::PI * 75.0 * 75.0;
        (
            json!({"Cylinder": {"diameter": 150.0, "height": 300.0}}),
            area,
            300.0,
            area * 25.0 * f_scale,
            0.5 * d_scale,
        )
    } else {
        (
            json!({"Cube": {"edge": 150.0}}),
            22500.0,
            150.0,
            22500.0 * 30.0 * f_scale,
            0.3 * d_scale,
        )
    };
    let mut csv = String::from(
        "step,time_s,displacement_mm,reaction_N,stress_MPa,strain,kinetic_Nmm,internal_Nmm,external_Nmm,damping_Nmm,balance_error\n",
    );
    for i in 0..rows {
        let t = 2.0 * i as f64 / (rows - 1).max(1) as f64; // 0 … 2 × the peak displacement
        let shape = if t <= 1.0 {
            t * (2.0 - t)
        } else {
            1.0 - 0.3 * (t - 1.0)
        };
        let f = f_peak * shape * (1.0 + 0.01 * (rng.random::<f64>() - 0.5));
        let d = d_peak * t;
        csv.push_str(&format!(
            "{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},0,0,0,0,0\n",
            i * 100,
            t * 0.05,
            d,
            f,
            f / area,
            d / length
        ));
    }
    fs::write(dir.join("curve.csv"), csv).unwrap();
    let tags: serde_json::Map<String, serde_json::Value> = tags
        .iter()
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    let mut s = json!({
        "tool": "ldpm-run (synthetic)",
        "tags": tags,
        "specimen": specimen,
        "peak": {"force_N": f_peak, "displacement_mm": d_peak, "stress_MPa": f_peak / area,
                 "strain": d_peak / length, "time_s": 0.025, "step": rows * 50},
        "stop_reason": "post_peak",
        "steps": rows * 100,
        "model": {"nodes": 20000, "facets": 1_500_000, "tets": 125_000},
        "timings": {"wall_s": 10800.0, "per_step_s": 0.2, "ns_per_facet_step": 130.0},
        "energy_Nmm": {"external": 100.0},
        "kinetic_energy_check": {"max_ratio_to_external_work_before_peak": 0.01, "limit": 0.05, "warning": false},
        "analysis": {},
    });
    if bending {
        let d = 15.0 * rng.random::<f64>();
        s["analysis"]["beam_crack"] = json!({"found": true, "x_mm": 200.0 + d,
            "distance_from_midspan_mm": d, "max_bottom_opening_mm": 0.1});
    }
    fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&s).unwrap(),
    )
    .unwrap();
}

fn main() {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("synthetic_campaign: {e}");
            std::process::exit(2);
        }
    };
    let mut rng = Pcg64Mcg::seed_from_u64(a.seed);
    let mut n = 0usize;
    for (geom, dirs) in [
        ("beam", vec!["Y+", "Z+", "Z-"]),
        ("cylinder", vec!["Ax", "Tr"]),
        ("cube", vec!["Ax", "Tr"]),
    ] {
        let mut variants: Vec<(String, Vec<(&str, String)>)> =
            vec![("irpp".into(), vec![("scheme", "irpp".into())])];
        for av in ["1.0", "1.5", "2.0", "2.5", "3.0", "3.5"] {
            variants.push((
                format!("pggf-r_a{av}"),
                vec![("scheme", "pggf-r".into()), ("a", av.into())],
            ));
        }
        for d in &dirs {
            variants.push((
                format!("pggf-g_{d}"),
                vec![("scheme", "pggf-g".into()), ("direction", d.to_string())],
            ));
        }
        for (name, tags) in &variants {
            for r in 1..=a.reps {
                let mut t: Vec<(&str, String)> = vec![("geometry", geom.into())];
                t.extend(tags.iter().cloned());
                t.push(("realization", r.to_string()));
                write_run(
                    &a.out
                        .join("runs")
                        .join(geom)
                        .join(name)
                        .join(format!("r{r:03}")),
                    &t,
                    geom,
                    a.rows,
                    &mut rng,
                );
                n += 1;
            }
        }
    }
    for r in 1..=a.study {
        let t: Vec<(&str, String)> = vec![
            ("geometry", "cylinder".into()),
            ("scheme", "pggf-g".into()),
            ("direction", "Tr".into()),
            ("study", "sample-size".into()),
            ("realization", r.to_string()),
        ];
        write_run(
            &a.out.join("study").join(format!("r{r:03}")),
            &t,
            "cylinder",
            a.rows,
            &mut rng,
        );
        n += 1;
    }
    println!("{n} runs in {}", a.out.display());
}
