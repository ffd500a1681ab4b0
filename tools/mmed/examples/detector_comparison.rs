//! RAL against a for several detectors in one table and one chart, from `mmed sweep -o`
//! reports (docs/VALIDATION.md, issue 15).
//!
//! ```text
//! cargo run --release -p mmed --example detector_comparison -- OUT.png \
//!     'surf, power=surf_power.json' 'components 4, power=comp4_power.json' ...
//! ```
//!
//! Each argument after the chart is `LABEL=REPORT.json`. Prints a Markdown table: per a, each
//! report's mean RAL ± its standard error (std/√ok), the relative standard error, and ok/R.
//! The chart draws the means with ±2 standard errors on a log RAL axis.

use serde_json::Value;

/// One row of a sweep: a, mean RAL, its standard error, realizations measured, realizations.
type Row = (f64, f64, f64, usize, usize);

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: detector_comparison OUT.png LABEL=REPORT.json ...");
        std::process::exit(2);
    }
    let out = &args[0];
    let mut sets: Vec<(String, Vec<Row>)> = Vec::new();
    for spec in &args[1..] {
        let Some((label, path)) = spec.split_once('=') else {
            eprintln!("{spec}: give LABEL=REPORT.json");
            std::process::exit(2);
        };
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
            eprintln!("{path}: {e}");
            std::process::exit(2)
        });
        let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| {
            eprintln!("{path}: not a sweep report: {e}");
            std::process::exit(2)
        });
        let r = v["params"]["realizations"].as_u64().unwrap_or(0) as usize;
        let rows = v["rows"]
            .as_array()
            .map(|rows| {
                rows.iter()
                    .map(|row| {
                        let ok = row["ok"].as_u64().unwrap_or(0) as usize;
                        let mean = row["ral_mean"].as_f64().unwrap_or(f64::NAN);
                        let std = row["ral_std"].as_f64().unwrap_or(f64::NAN);
                        let se = if ok > 0 {
                            std / (ok as f64).sqrt()
                        } else {
                            f64::NAN
                        };
                        (row["a"].as_f64().unwrap_or(f64::NAN), mean, se, ok, r)
                    })
                    .collect()
            })
            .unwrap_or_default();
        sets.push((label.trim().to_owned(), rows));
    }
    // the table
    let mut head = String::from("| a |");
    let mut rule = String::from("|---|");
    for (label, _) in &sets {
        head += &format!(" {label} |");
        rule += "---|";
    }
    println!("{head}\n{rule}");
    let exps: Vec<f64> = sets[0].1.iter().map(|r| r.0).collect();
    for (i, a) in exps.iter().enumerate() {
        let mut line = format!("| {a:.1} |");
        for (_, rows) in &sets {
            match rows.get(i) {
                Some(&(_, m, se, ok, r)) if ok > 0 => {
                    line += &format!(" {m:.4} ± {se:.4} ({:.1} %, {ok}/{r}) |", 100.0 * se / m)
                }
                Some(&(_, _, _, _, r)) => line += &format!(" – (0/{r}) |"),
                None => line += " |",
            }
        }
        println!("{line}");
    }
    // the chart
    use ldpm_formats::chart::{Chart, LegendPosition, Series};
    let palette = [
        [200, 30, 30],
        [30, 90, 200],
        [20, 150, 60],
        [230, 120, 0],
        [120, 40, 160],
        [90, 90, 90],
    ];
    let mut chart = Chart::new("RAL against a: SURF and the components detector (mean ± 2 SE)")
        .x_label("spectral exponent a [-]")
        .y_label("relative autocorrelation length RAL [-]")
        .log_y()
        .legend(LegendPosition::UpperLeft);
    for (k, (label, rows)) in sets.iter().enumerate() {
        let good: Vec<_> = rows.iter().filter(|r| r.3 > 0 && r.1 > 0.0).collect();
        if good.is_empty() {
            continue;
        }
        // a small offset in a keeps the error bars apart
        let dx = 0.03 * (k as f64 - (sets.len() as f64 - 1.0) / 2.0);
        chart = chart.series(
            Series::line_markers(
                label,
                good.iter().map(|r| r.0 + dx).collect(),
                good.iter().map(|r| r.1).collect(),
            )
            .with_y_bounds(
                good.iter().map(|r| (r.1 - 2.0 * r.2).max(1e-4)).collect(),
                good.iter().map(|r| r.1 + 2.0 * r.2).collect(),
            )
            .with_color(palette[k % palette.len()]),
        );
    }
    if let Err(e) = chart.save(out) {
        eprintln!("{out}: {e}");
        std::process::exit(1);
    }
}
