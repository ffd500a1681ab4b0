//! The charts of a campaign (built as [`Chart`] values; [`crate::write_outputs`] saves them
//! as PNG and/or SVG through `ldpm_formats::chart`, hermetic fonts, atomic writes).
//!
//! | file stem | content | seed |
//! |---|---|---|
//! | `fig5_GROUP` | mean load–displacement curve, min–max envelope (grey), min and max curves, the peaks of the members | Figure 5 |
//! | `fig6_FAMILY_{fp,dp}_mean` | mean F@P or D@P ± 1 sd against the sweep key, the reference (IRPP) mean as a line | Figure 6 |
//! | `fig6_FAMILY_{fp,dp}_cov` | COV of F@P or D@P [%] against the sweep key, the reference COV as a line | Figure 6 |
//! | `fig6_FAMILY_normalized` | mean and COV of F@P and D@P divided by the reference's, the reference at 1 | Figure 6 |
//! | `fig8_GROUP_{fp,dp}_mean` | subsampling: the full-sample mean, the 5 % fractile of the subsample means, the mean and the extreme t bounds | Figure 8a |
//! | `fig8_GROUP_{fp,dp}_sd` | the same for the standard deviation with χ² bounds | Figure 8b |
//! | `fig9_FAMILY_crack_realizations` | crack distance from mid-span per realization (beams) | Figure 9a |
//! | `fig9_FAMILY_crack_mean` | mean crack distance ± 1 sd against the sweep key, the reference mean as a line | Figure 9b |

use ldpm_formats::chart::{Chart, LegendPosition, PALETTE, Series};

use crate::Analysis;
use crate::subsample::Study;
use crate::sweep::Family;

const GREY_BAND: [u8; 3] = [205, 205, 205];
const GREY_EDGE: [u8; 3] = [140, 140, 140];
const BLACK: [u8; 3] = [0, 0, 0];
const BLUE: [u8; 3] = PALETTE[0];
const RED: [u8; 3] = PALETTE[1];
const GREEN: [u8; 3] = PALETTE[2];
const PURPLE: [u8; 3] = PALETTE[3];
const ORANGE: [u8; 3] = PALETTE[4];

/// Short number format for legends (4 significant digits).
pub fn sig(x: f64) -> String {
    crate::report::sig(x, 4)
}

/// Grid points of the grey envelope band: about one per pixel of the plot area, so that the
/// vertical bars that draw it fill it.
const BAND_POINTS: usize = 720;

fn hline(name: &str, (x0, x1): (f64, f64), y: f64, color: [u8; 3]) -> Series {
    Series::line(name, vec![x0, x1], vec![y, y])
        .with_color(color)
        .with_line_width(2)
}

fn title(a: &Analysis, tags: &std::collections::BTreeMap<String, String>) -> String {
    crate::group::title_of(&a.keys, tags)
}

/// Figure 5 of one group, or `None` without an envelope.
pub fn fig5(a: &Analysis, g: usize) -> Option<Chart> {
    let e = a.envelopes[g].as_ref()?;
    let grp = &a.groups[g];
    let t = grp.test;
    let fp: Vec<f64> = grp.runs.iter().map(|&i| a.runs[i].fp).collect();
    let dp: Vec<f64> = grp.runs.iter().map(|&i| a.runs[i].dp).collect();
    let cs: Vec<&crate::input::Curve> = grp
        .runs
        .iter()
        .filter_map(|&i| a.runs[i].curve.as_ref())
        .collect();
    let band = crate::curves::envelope(&cs, BAND_POINTS).unwrap_or_else(|| e.clone());
    Some(
        Chart::new(&format!(
            "{}: load–displacement (n = {})",
            title(a, &grp.tags),
            grp.runs.len()
        ))
        .x_label(&match &a.runs[grp.runs[0]].measure {
            Some(m) => format!("{m} [{}]", t.d_unit()),
            None => t.d_label().to_owned(),
        })
        .y_label(t.f_label())
        .legend(LegendPosition::LowerRight)
        .series(
            Series::line("min–max envelope", band.d.clone(), band.mean.clone())
                .with_y_bounds(band.min.clone(), band.max.clone())
                .with_color(GREY_BAND)
                .with_line_width(1),
        )
        .series(
            Series::line("", e.d.clone(), e.min.clone())
                .with_color(GREY_EDGE)
                .with_line_width(1),
        )
        .series(
            Series::line("", e.d.clone(), e.max.clone())
                .with_color(GREY_EDGE)
                .with_line_width(1),
        )
        .series(
            Series::line(
                &format!("mean of {}", e.members),
                e.d.clone(),
                e.mean.clone(),
            )
            .with_color(BLACK)
            .with_line_width(2),
        )
        .series(
            Series::markers("peaks (D@P, F@P)", dp, fp)
                .with_color(RED)
                .with_marker_size(3),
        ),
    )
}

fn family_series(f: &Family, name: &str, y: Vec<f64>) -> Series {
    if f.numeric {
        Series::line_markers(name, f.xs(), y)
    } else {
        Series::markers(name, f.xs(), y).with_marker_size(5)
    }
}

/// The Figure 6 charts of one family: `(stem suffix, chart)`.
pub fn fig6(a: &Analysis, f: &Family) -> Vec<(String, Chart)> {
    let mut out = Vec::new();
    let first = f.members[0].1;
    let t = a.groups[first].test;
    let span = f.x_span();
    let reference = f.reference.map(|r| (&a.groups[r], &a.stats[r]));
    let ref_name = a.reference_name();
    for (q, name, unit) in [("fp", "F@P", t.f_unit()), ("dp", "D@P", t.d_unit())] {
        let pick = |s: &crate::group::GroupStats| if q == "fp" { s.fp } else { s.dp };
        let means: Vec<f64> = f
            .members
            .iter()
            .map(|&(_, g)| pick(&a.stats[g]).mean)
            .collect();
        let sds: Vec<f64> = f
            .members
            .iter()
            .map(|&(_, g)| pick(&a.stats[g]).sd)
            .collect();
        let covs: Vec<f64> = f
            .members
            .iter()
            .map(|&(_, g)| 100.0 * pick(&a.stats[g]).cov)
            .collect();
        let mut mean_chart = Chart::new(&format!("{}: mean {name}", title(a, &f.tags)))
            .x_label(&f.x_label())
            .y_label(&format!("mean {name} [{unit}]"))
            .series(
                family_series(f, &format!("mean {name} ± 1 sd"), means)
                    .with_y_err(sds)
                    .with_color(BLACK),
            );
        let mut cov_chart = Chart::new(&format!("{}: COV of {name}", title(a, &f.tags)))
            .x_label(&f.x_label())
            .y_label(&format!("COV of {name} [%]"))
            .series(family_series(f, &format!("COV {name}"), covs).with_color(RED));
        if let Some((_, rs)) = reference {
            let r = pick(rs);
            mean_chart = mean_chart.series(hline(
                &format!("{ref_name} mean {} {unit}", sig(r.mean)),
                span,
                r.mean,
                BLUE,
            ));
            cov_chart = cov_chart.series(hline(
                &format!("{ref_name} COV {} %", sig(100.0 * r.cov)),
                span,
                100.0 * r.cov,
                BLUE,
            ));
        }
        out.push((format!("{q}_mean"), mean_chart));
        out.push((format!("{q}_cov"), cov_chart));
    }
    if reference.is_some() {
        let rel = |q: &str, m: bool| -> Vec<f64> {
            f.members
                .iter()
                .map(|&(_, g)| {
                    let s = &a.stats[g];
                    let r = if q == "fp" { s.fp_rel } else { s.dp_rel };
                    r.map_or(f64::NAN, |r| if m { r.mean } else { r.cov })
                })
                .collect()
        };
        let series = [
            ("mean F@P", rel("fp", true), BLACK),
            ("mean D@P", rel("dp", true), GREEN),
            ("COV F@P", rel("fp", false), RED),
            ("COV D@P", rel("dp", false), ORANGE),
        ];
        if series
            .iter()
            .all(|(_, v, _)| v.iter().all(|x| x.is_finite()))
        {
            let mut c = Chart::new(&format!("{}: normalized by {ref_name}", title(a, &f.tags)))
                .x_label(&f.x_label())
                .y_label(&format!("value / {ref_name} value [-]"))
                .legend(LegendPosition::UpperRight)
                .series(hline(&format!("{ref_name} = 1"), span, 1.0, BLUE));
            for (name, v, color) in series {
                c = c.series(family_series(f, name, v).with_color(color));
            }
            out.push(("normalized".to_owned(), c));
        }
    }
    out
}

/// The Figure 9 charts of one family (bending groups with crack data), or nothing.
pub fn fig9(a: &Analysis, f: &Family) -> Vec<(String, Chart)> {
    let with_cracks = |g: usize| {
        a.stats[g]
            .crack
            .as_ref()
            .is_some_and(|c| c.distance.is_some())
    };
    if !f.members.iter().all(|&(_, g)| with_cracks(g)) {
        return Vec::new();
    }
    let mut per = Chart::new(&format!(
        "{}: crack distance from mid-span",
        title(a, &f.tags)
    ))
    .x_label("realization [-]")
    .y_label("distance from mid-span [mm]")
    .legend(LegendPosition::UpperRight);
    let mut list: Vec<(String, usize)> = f
        .members
        .iter()
        .map(|(v, g)| (format!("{} = {v}", f.key), *g))
        .collect();
    if let Some(r) = f.reference.filter(|&r| with_cracks(r)) {
        list.insert(0, (a.reference_name(), r));
    }
    for (i, (name, g)) in list.iter().enumerate() {
        let c = a.stats[*g].crack.as_ref().expect("checked");
        let (x, y): (Vec<f64>, Vec<f64>) = c
            .distances_mm
            .iter()
            .enumerate()
            .filter_map(|(j, d)| d.map(|d| ((j + 1) as f64, d)))
            .unzip();
        per = per.series(
            Series::markers(name, x, y)
                .with_color(PALETTE[i % PALETTE.len()])
                .with_marker_size(5),
        );
    }
    let means: Vec<f64> = f
        .members
        .iter()
        .map(|&(_, g)| {
            a.stats[g]
                .crack
                .as_ref()
                .and_then(|c| c.distance)
                .map_or(f64::NAN, |s| s.mean)
        })
        .collect();
    let sds: Vec<f64> = f
        .members
        .iter()
        .map(|&(_, g)| {
            a.stats[g]
                .crack
                .as_ref()
                .and_then(|c| c.distance)
                .map_or(0.0, |s| if s.sd.is_finite() { s.sd } else { 0.0 })
        })
        .collect();
    let mut mean = Chart::new(&format!("{}: mean crack distance", title(a, &f.tags)))
        .x_label(&f.x_label())
        .y_label("mean distance from mid-span [mm]")
        .series(
            family_series(f, "mean ± 1 sd", means)
                .with_y_err(sds)
                .with_color(BLACK),
        );
    if let Some(r) = f.reference.filter(|&r| with_cracks(r)) {
        let m = a.stats[r]
            .crack
            .as_ref()
            .and_then(|c| c.distance)
            .expect("checked")
            .mean;
        mean = mean.series(hline(
            &format!("{} {} mm", a.reference_name(), sig(m)),
            f.x_span(),
            m,
            BLUE,
        ));
    }
    vec![
        ("crack_realizations".to_owned(), per),
        ("crack_mean".to_owned(), mean),
    ]
}

/// The two Figure 8 charts of one quantity's subsampling study: `(suffix, chart)`.
pub fn fig8(
    label: &str,
    s: &Study,
    q: &str,
    fractile: f64,
    confidence: f64,
) -> Vec<(String, Chart)> {
    if s.rows.is_empty() {
        return Vec::new();
    }
    let k: Vec<f64> = s.rows.iter().map(|r| r.k as f64).collect();
    let span = (k[0] - 0.5, k[k.len() - 1] + 0.5);
    let col = |f: fn(&crate::subsample::SizeRow) -> f64| s.rows.iter().map(f).collect::<Vec<f64>>();
    let pct = format!("{}", 100.0 * fractile);
    let conf = format!("{}", 100.0 * confidence);
    let unit = if s.unit == "-" {
        String::new()
    } else {
        format!(" [{}]", s.unit)
    };
    let mean = Chart::new(&format!("{label}: mean {} by subsample size", s.quantity))
        .x_label("subsample size k [-]")
        .y_label(&format!("{}{unit}", s.quantity))
        .legend(LegendPosition::UpperRight)
        .series(hline(
            &format!("mean of all {} = {}", s.n, sig(s.full_mean)),
            span,
            s.full_mean,
            BLACK,
        ))
        .series(
            Series::markers(
                &format!("{pct} % fractile of subsample means"),
                k.clone(),
                col(|r| r.mean_fractile),
            )
            .with_color(GREEN),
        )
        .series(
            Series::line_markers(
                &format!("mean {conf} % t bounds"),
                k.clone(),
                col(|r| r.t_upper_mean),
            )
            .with_color(BLUE)
            .with_line_width(1),
        )
        .series(
            Series::line_markers("", k.clone(), col(|r| r.t_lower_mean))
                .with_color(BLUE)
                .with_line_width(1),
        )
        .series(
            Series::line_markers(
                &format!("extreme {conf} % t bounds"),
                k.clone(),
                col(|r| r.t_upper_max),
            )
            .with_color(RED)
            .with_line_width(1),
        )
        .series(
            Series::line_markers("", k.clone(), col(|r| r.t_lower_min))
                .with_color(RED)
                .with_line_width(1),
        );
    let sd = Chart::new(&format!("{label}: sd of {} by subsample size", s.quantity))
        .x_label("subsample size k [-]")
        .y_label(&format!("standard deviation of {}{unit}", s.quantity))
        .legend(LegendPosition::UpperRight)
        .series(hline(
            &format!("sd of all {} = {}", s.n, sig(s.full_sd)),
            span,
            s.full_sd,
            BLACK,
        ))
        .series(
            Series::markers(
                &format!("{pct} % fractile of subsample sds"),
                k.clone(),
                col(|r| r.sd_fractile),
            )
            .with_color(GREEN),
        )
        .series(
            Series::markers("mean of subsample sds", k.clone(), col(|r| r.mean_of_sds))
                .with_color(PURPLE),
        )
        .series(
            Series::line_markers(
                &format!("mean {conf} % χ² bounds"),
                k.clone(),
                col(|r| r.chi2_upper_mean),
            )
            .with_color(BLUE)
            .with_line_width(1),
        )
        .series(
            Series::line_markers("", k.clone(), col(|r| r.chi2_lower_mean))
                .with_color(BLUE)
                .with_line_width(1),
        )
        .series(
            Series::line_markers(
                &format!("extreme {conf} % χ² bounds"),
                k.clone(),
                col(|r| r.chi2_upper_max),
            )
            .with_color(RED)
            .with_line_width(1),
        )
        .series(
            Series::line_markers("", k, col(|r| r.chi2_lower_min))
                .with_color(RED)
                .with_line_width(1),
        );
    vec![(format!("{q}_mean"), mean), (format!("{q}_sd"), sd)]
}
