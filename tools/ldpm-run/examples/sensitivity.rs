//! One-factor-at-a-time sensitivity table and chart from finished run directories.
//!
//! ```sh
//! cargo run --release -p ldpm-run --example sensitivity -- chart.png \
//!     "beam, baseline=runs/beam_base" "beam, roller R 20 mm=runs/beam_r20" \
//!     "cube, baseline=runs/cube_base" "cube, μ0 = 0.4=runs/cube_mu0"
//! ```
//!
//! Each argument is `SPECIMEN, CASE=DIR`; the first case of a specimen is its baseline. Prints
//! a Markdown table (F@P, the loading displacement and every gauge at the peak, each with its
//! change against the baseline) and charts the changes of F@P and D@P (load point) in percent.

use ldpm_formats::chart::{Chart, LegendPosition, Series};
use ldpm_formats::report::{RunSummary, read_json};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: sensitivity OUT.png 'SPECIMEN, CASE=DIR' ...");
        std::process::exit(2);
    }
    type Gauges = std::collections::BTreeMap<String, f64>;
    let mut base: std::collections::BTreeMap<String, (f64, f64, Gauges)> = Default::default();
    let (mut labels, mut dfp, mut ddp, mut dg) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    // The gauge charted beside the loading displacement: the beam's net deflection, the
    // compression specimens' extensometer.
    let charted = |g: &Gauges| {
        ["deflection_mm", "gauge_strain"]
            .iter()
            .find_map(|k| g.get(*k).copied())
            .unwrap_or(f64::NAN)
    };
    println!(
        "| specimen | case | F@P | Δ | D@P load point (mm or strain) | Δ | gauges at the peak | Δ |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for a in &args[1..] {
        let Some((label, dir)) = a.split_once('=') else {
            eprintln!("sensitivity: '{a}': give 'SPECIMEN, CASE=DIR'");
            std::process::exit(2);
        };
        let (spec, case) = label
            .split_once(',')
            .map_or((label, ""), |(s, c)| (s, c.trim()));
        let path = std::path::Path::new(dir).join("summary.json");
        let v: RunSummary = match read_json(&path) {
            Ok(v) => v,
            Err(e) => {
                eprintln!("sensitivity: {e}");
                std::process::exit(2);
            }
        };
        let p = &v.peak;
        let bending = v.analysis.as_ref().is_some_and(|a| a.beam_crack.is_some());
        let (fp, dp) = if bending {
            (p.force_n / 1000.0, p.displacement_mm)
        } else {
            (p.stress_mpa, p.strain)
        };
        let gauges = p.gauges.clone();
        let b = base
            .entry(spec.to_string())
            .or_insert((fp, dp, gauges.clone()))
            .clone();
        let rel = |x: f64, x0: f64| 100.0 * (x - x0) / x0;
        let g: Vec<String> = gauges.iter().map(|(k, x)| format!("{k} {x:.4e}")).collect();
        let gd: Vec<String> = gauges
            .iter()
            .map(|(k, &x)| {
                let x0 = b.2.get(k).copied().unwrap_or(f64::NAN);
                format!("{:+.1} %", rel(x, x0))
            })
            .collect();
        println!(
            "| {spec} | {case} | {fp:.4} {} | {:+.1} % | {dp:.4e} | {:+.1} % | {} | {} |",
            if bending { "kN" } else { "MPa" },
            rel(fp, b.0),
            rel(dp, b.1),
            g.join(", "),
            gd.join(", ")
        );
        if (fp, dp) != (b.0, b.1) || !labels.is_empty() {
            labels.push(format!("{spec}, {case}"));
            dfp.push(rel(fp, b.0));
            ddp.push(rel(dp, b.1));
            dg.push(rel(charted(&gauges), charted(&b.2)));
        }
    }
    let x: Vec<f64> = (1..=labels.len()).map(|k| k as f64).collect();
    let mut chart = Chart::new("change against the baseline of each specimen")
        .x_label("case (see the legend order)")
        .y_label("change [%]")
        // room on the right for the legend, which lists every case
        .x_range(0.5, 2.0 * labels.len() as f64 + 0.5)
        .legend(LegendPosition::UpperRight)
        .series(Series::bars(
            "F@P",
            x.iter().map(|v| v - 0.25).collect(),
            dfp,
            0.24,
        ))
        .series(Series::bars(
            "D@P (load point, platen strain)",
            x.clone(),
            ddp,
            0.24,
        ))
        .series(Series::bars(
            "D@P (net deflection, extensometer)",
            x.iter().map(|v| v + 0.25).collect(),
            dg,
            0.24,
        ));
    for (k, l) in labels.iter().enumerate() {
        chart = chart.series(Series::markers(&format!("{}: {l}", k + 1), vec![], vec![]));
    }
    if let Err(e) = chart.save_png(&args[0]) {
        eprintln!("sensitivity: {}: {e}", args[0]);
        std::process::exit(1);
    }
}
