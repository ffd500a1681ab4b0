//! The tables of a campaign: `table.csv` (every number at full precision), `table.md` (the
//! seed's Table 3 layout, rounded), `runs.csv` (one row per run), the subsampling and
//! mean-curve CSVs, and the `stats.json` document.

use std::fmt::Write as _;

use serde_json::{Value, json};

use crate::Analysis;
use crate::subsample::Study;

/// `x` with `s` significant digits: fixed notation for 1e-3 ≤ |x| < 1e6, scientific
/// otherwise; `–` for NaN.
pub fn sig(x: f64, s: usize) -> String {
    if !x.is_finite() {
        return "–".to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let mag = x.abs().log10().floor() as i32;
    if (-3..6).contains(&mag) {
        let dec = (s as i32 - 1 - mag).max(0) as usize;
        format!("{x:.dec$}")
    } else {
        format!("{x:.prec$e}", prec = s.saturating_sub(1))
    }
}

/// `mean ± sd` with the mean to 4 significant digits and the sd to at least 2, both with the
/// same decimals (at most 9; scientific notation when |mean| is outside 1e-3 … 1e6).
pub fn pm(mean: f64, sd: f64) -> String {
    let fixed =
        |x: f64| x == 0.0 || !x.is_finite() || (-3..6).contains(&(x.abs().log10().floor() as i32));
    if !fixed(mean) || mean == 0.0 {
        return format!("{} ± {}", sig(mean, 4), sig(sd, 2));
    }
    let dec = |x: f64, s: i32| {
        if x == 0.0 || !x.is_finite() {
            0
        } else {
            (s - 1 - x.abs().log10().floor() as i32).max(0)
        }
    };
    let d = dec(mean, 4).max(dec(sd, 2)).min(9) as usize;
    let sd_text = if sd.is_finite() {
        format!("{sd:.d$}")
    } else {
        "–".to_owned()
    };
    format!("{mean:.d$} ± {sd_text}")
}

/// A CSV cell: quoted when it holds a comma, quote or newline.
fn cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(String::new, num)
}

/// `table.csv`: one row per group. Timings are left out (they are in `runs.csv` and
/// `stats.json`), so that a rerun of a seeded campaign reproduces the table byte for byte.
pub fn table_csv(a: &Analysis) -> String {
    let mut s = String::new();
    let mut head: Vec<String> = vec!["group".into()];
    head.extend(a.keys.iter().cloned());
    head.extend(
        [
            "test",
            "n",
            "fp_unit",
            "fp_mean",
            "fp_sd",
            "fp_cov_pct",
            "fp_min",
            "fp_max",
            "dp_unit",
            "dp_mean",
            "dp_sd",
            "dp_cov_pct",
            "dp_min",
            "dp_max",
            "reference",
            "fp_mean_rel",
            "fp_cov_rel",
            "dp_mean_rel",
            "dp_cov_rel",
            "crack_found",
            "crack_mean_mm",
            "crack_sd_mm",
            "kinetic_warnings",
            "post_peak_runs",
        ]
        .map(String::from),
    );
    s.push_str(&head.join(","));
    s.push('\n');
    for (g, st) in a.groups.iter().zip(&a.stats) {
        let mut row: Vec<String> = vec![cell(&g.label)];
        row.extend(
            a.keys
                .iter()
                .map(|k| cell(g.tags.get(k).map_or("", |v| v.as_str()))),
        );
        let t = g.test;
        row.push(t.name().into());
        row.push(g.runs.len().to_string());
        for (u, q) in [(t.f_unit(), &st.fp), (t.d_unit(), &st.dp)] {
            row.push(u.into());
            row.extend([
                num(q.mean),
                num(q.sd),
                num(100.0 * q.cov),
                num(q.min),
                num(q.max),
            ]);
        }
        row.push(cell(
            &g.reference
                .map_or_else(String::new, |r| a.groups[r].label.clone()),
        ));
        for r in [st.fp_rel, st.dp_rel] {
            row.push(opt(r.map(|r| r.mean)));
            row.push(opt(r.map(|r| r.cov)));
        }
        match &st.crack {
            Some(c) => {
                row.push(c.found.to_string());
                row.push(opt(c.distance.map(|d| d.mean)));
                row.push(opt(c.distance.map(|d| d.sd)));
            }
            None => row.extend([String::new(), String::new(), String::new()]),
        }
        row.push(st.kinetic_warnings.to_string());
        row.push(
            st.stop_reasons
                .get("post_peak")
                .copied()
                .unwrap_or(0)
                .to_string(),
        );
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// `table.md`: the seed's Table 3 layout with the normalized columns (Figure 6).
pub fn table_md(a: &Analysis) -> String {
    let mut s = String::new();
    let rname = a.reference_name();
    let _ = writeln!(
        s,
        "| group | n | F@P mean ± sd | COV F@P [%] | D@P mean ± sd | COV D@P [%] | F@P / {rname} | COV F@P / {rname} | D@P / {rname} | COV D@P / {rname} |"
    );
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (g, st) in a.groups.iter().zip(&a.stats) {
        let t = g.test;
        let unit = |u: &str| {
            if u == "-" {
                String::new()
            } else {
                format!(" {u}")
            }
        };
        let rel = |r: Option<crate::group::Relative>, m: bool| {
            r.map_or("–".to_owned(), |r| sig(if m { r.mean } else { r.cov }, 3))
        };
        let _ = writeln!(
            s,
            "| {} | {} | {}{} | {} | {}{} | {} | {} | {} | {} | {} |",
            g.label,
            g.runs.len(),
            pm(st.fp.mean, st.fp.sd),
            unit(t.f_unit()),
            sig(100.0 * st.fp.cov, 3),
            pm(st.dp.mean, st.dp.sd),
            unit(t.d_unit()),
            sig(100.0 * st.dp.cov, 3),
            rel(st.fp_rel, true),
            rel(st.fp_rel, false),
            rel(st.dp_rel, true),
            rel(st.dp_rel, false),
        );
    }
    let cracks: Vec<String> = a
        .groups
        .iter()
        .zip(&a.stats)
        .filter_map(|(g, st)| {
            let c = st.crack.as_ref()?;
            let d = c.distance?;
            Some(format!(
                "| {} | {} of {} | {} |",
                g.label,
                c.found,
                c.analysed,
                pm(d.mean, d.sd)
            ))
        })
        .collect();
    if !cracks.is_empty() {
        s.push_str("\n| group | cracks found | distance from mid-span [mm] |\n|---|---:|---:|\n");
        for c in cracks {
            s.push_str(&c);
            s.push('\n');
        }
    }
    let warned: usize = a.stats.iter().map(|s| s.kinetic_warnings).sum();
    let not_post_peak: usize = a
        .stats
        .iter()
        .map(|s| {
            s.stop_reasons
                .iter()
                .filter(|(k, _)| k.as_str() != "post_peak")
                .map(|(_, n)| n)
                .sum::<usize>()
        })
        .sum();
    let _ = writeln!(
        s,
        "\n{} runs in {} groups; F@P: stress [MPa] (compression) or force [kN] (bending); D@P: strain [-] or load-point displacement [mm]. {} runs stopped before the post-peak criterion; {} runs had the kinetic-energy warning before the peak.",
        a.runs.len(),
        a.groups.len(),
        not_post_peak,
        warned
    );
    s
}

/// `runs.csv`: one row per run.
pub fn runs_csv(a: &Analysis) -> String {
    let mut keys: Vec<String> = a.runs.iter().flat_map(|r| r.tags.keys().cloned()).collect();
    keys.sort();
    keys.dedup();
    let mut s = String::from("dir,group");
    for k in &keys {
        s.push(',');
        s.push_str(&cell(k));
    }
    s.push_str(",test,fp,dp,force_N,displacement_mm,stress_MPa,strain,peak_time_s,stop_reason,steps,nodes,facets,wall_s,ns_per_facet_step,kinetic_ratio,kinetic_warning,crack_found,crack_x_mm,crack_distance_mm\n");
    for (gi, g) in a.groups.iter().enumerate() {
        for &i in &g.runs {
            let r = &a.runs[i];
            let _ = gi;
            let mut row = vec![cell(&r.dir.display().to_string()), cell(&g.label)];
            row.extend(
                keys.iter()
                    .map(|k| cell(r.tags.get(k).map_or("", |v| v.as_str()))),
            );
            row.extend([
                r.test.name().to_owned(),
                num(r.fp),
                num(r.dp),
                num(r.peak.force_n),
                num(r.peak.displacement_mm),
                num(r.peak.stress_mpa),
                num(r.peak.strain),
                num(r.peak.time_s),
                cell(&r.stop_reason),
                r.steps.to_string(),
                r.model[0].to_string(),
                r.model[1].to_string(),
                num(r.wall_s),
                num(r.ns_per_facet_step),
                num(r.kinetic_ratio),
                r.kinetic_warning.to_string(),
                r.crack.map_or(String::new(), |c| c.found.to_string()),
                opt(r.crack.and_then(|c| c.x_mm)),
                opt(r.crack.and_then(|c| c.distance_mm)),
            ]);
            s.push_str(&row.join(","));
            s.push('\n');
        }
    }
    s
}

/// `subsample_GROUP.csv`: the rows of the studies of one group.
pub fn subsample_csv(studies: &[Study]) -> String {
    let mut s = String::from(
        "quantity,unit,k,subsets,combinations,exhaustive,mean_fractile,mean_of_means,t_upper_mean,t_upper_max,t_lower_mean,t_lower_min,sd_fractile,mean_of_sds,chi2_upper_mean,chi2_upper_max,chi2_lower_mean,chi2_lower_min\n",
    );
    for st in studies {
        for r in &st.rows {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                cell(&st.quantity),
                cell(&st.unit),
                r.k,
                r.subsets,
                r.combinations
                    .map_or_else(|| ">1.8e19".to_owned(), |c| c.to_string()),
                r.exhaustive,
                num(r.mean_fractile),
                num(r.mean_of_means),
                num(r.t_upper_mean),
                num(r.t_upper_max),
                num(r.t_lower_mean),
                num(r.t_lower_min),
                num(r.sd_fractile),
                num(r.mean_of_sds),
                num(r.chi2_upper_mean),
                num(r.chi2_upper_max),
                num(r.chi2_lower_mean),
                num(r.chi2_lower_min)
            );
        }
    }
    s
}

/// `curve_GROUP.csv`: the mean curve and envelope of one group.
pub fn envelope_csv(e: &crate::curves::Envelope, t: crate::input::Test) -> String {
    let (d, f) = match t {
        crate::input::Test::Compression => ("strain", "stress_MPa"),
        crate::input::Test::Bending => ("displacement_mm", "force_kN"),
    };
    let mut s = format!("{d},mean_{f},min_{f},max_{f}\n");
    for i in 0..e.d.len() {
        let _ = writeln!(
            s,
            "{},{},{},{}",
            num(e.d[i]),
            num(e.mean[i]),
            num(e.min[i]),
            num(e.max[i])
        );
    }
    s
}

fn finite_or_null(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn summary_json(s: &crate::stats::Summary, unit: &str) -> Value {
    json!({
        "unit": unit, "n": s.n, "mean": finite_or_null(s.mean), "sd": finite_or_null(s.sd),
        "cov": finite_or_null(s.cov), "min": finite_or_null(s.min), "max": finite_or_null(s.max),
    })
}

/// The `stats.json` document (`files`: the outputs written, relative to the stats folder).
pub fn stats_json(a: &Analysis, files: &[String]) -> Value {
    let groups: Vec<Value> = a
        .groups
        .iter()
        .zip(&a.stats)
        .enumerate()
        .map(|(gi, (g, st))| {
            let t = g.test;
            let mut fp = summary_json(&st.fp, t.f_unit());
            let mut dp = summary_json(&st.dp, t.d_unit());
            fp["values"] = json!(g.runs.iter().map(|&i| a.runs[i].fp).collect::<Vec<_>>());
            dp["values"] = json!(g.runs.iter().map(|&i| a.runs[i].dp).collect::<Vec<_>>());
            let rel = |r: Option<crate::group::Relative>| {
                r.map_or(Value::Null, |r| json!({"mean": finite_or_null(r.mean), "cov": finite_or_null(r.cov)}))
            };
            json!({
                "label": g.label,
                "slug": g.slug,
                "tags": g.tags,
                "test": t.name(),
                "n": g.runs.len(),
                "runs": g.runs.iter().map(|&i| a.runs[i].dir.display().to_string()).collect::<Vec<_>>(),
                "fp": fp,
                "dp": dp,
                "reference": g.reference.map(|r| a.groups[r].label.clone()),
                "relative_to_reference": {"fp": rel(st.fp_rel), "dp": rel(st.dp_rel)},
                "crack": st.crack.as_ref().map(|c| json!({
                    "analysed": c.analysed, "found": c.found,
                    "distances_mm": c.distances_mm,
                    "distance_mm": c.distance.map(|d| summary_json(&d, "mm")),
                })),
                "kinetic_warnings": st.kinetic_warnings,
                "stop_reasons": st.stop_reasons,
                "wall_s": {"mean": finite_or_null(st.wall_s_mean), "total": finite_or_null(st.wall_s_total)},
                "mean_curve_points": a.envelopes[gi].as_ref().map(|e| e.d.len()),
                "subsampling": a.subsampling[gi].as_ref().map(|s| serde_json::to_value(s).unwrap_or(Value::Null)),
            })
        })
        .collect();
    let families: Vec<Value> = a
        .families
        .iter()
        .map(|f| {
            json!({
                "key": f.key, "label": f.label, "slug": f.slug, "numeric": f.numeric,
                "members": f.members.iter().map(|(v, g)| json!({"value": v, "group": a.groups[*g].label})).collect::<Vec<_>>(),
                "reference": f.reference.map(|r| a.groups[r].label.clone()),
            })
        })
        .collect();
    json!({
        "tool": "mcstats",
        "version": env!("CARGO_PKG_VERSION"),
        "runs": a.runs.len(),
        "group_keys": a.keys,
        "params": a.params,
        "definitions": {
            "fp": "compression: nominal stress at peak [MPa]; bending: peak force [kN]",
            "dp": "compression: nominal strain at peak [-]; bending: load-point displacement at peak [mm]",
            "sd": "sample standard deviation (n - 1)",
            "cov": "sd / |mean| (fraction)",
            "fractile": "Hyndman-Fan definition 7 (linear interpolation of order statistics)",
        },
        "groups": groups,
        "families": families,
        "files": files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(28.873856, 4), "28.87");
        assert_eq!(sig(0.0026899, 3), "0.00269");
        assert_eq!(sig(123456.0, 4), "123456");
        assert_eq!(sig(1.5e-5, 3), "1.50e-5");
        assert_eq!(sig(-2.5, 2), "-2.5");
        assert_eq!(sig(f64::NAN, 3), "–");
        assert_eq!(sig(0.0, 3), "0");
    }

    #[test]
    fn mean_plus_minus_sd() {
        assert_eq!(pm(0.01654, 4.14e-4), "0.01654 ± 0.00041");
        assert_eq!(pm(21.62, 2.82), "21.62 ± 2.82");
        assert_eq!(pm(0.001697, 1.49e-4), "0.001697 ± 0.000149");
        assert_eq!(pm(28.87, 0.0123), "28.870 ± 0.012");
        assert_eq!(pm(1.5e-5, 1e-6), "1.500e-5 ± 1.0e-6");
        assert_eq!(pm(3.0, f64::NAN), "3.000 ± –");
    }

    #[test]
    fn csv_cells_are_quoted_when_needed() {
        assert_eq!(cell("a,b"), "\"a,b\"");
        assert_eq!(cell("x\"y"), "\"x\"\"y\"");
        assert_eq!(cell("plain"), "plain");
    }
}
