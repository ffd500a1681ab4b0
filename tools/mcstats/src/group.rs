//! Grouping runs into configurations by their tags, and the reference (IRPP) group of each.
//!
//! A group is the set of runs with equal values of the grouping keys (by default every tag
//! except the per-realization ones, `realization` and `seed`); a key a run does not have
//! counts as its own value ("absent"), so IRPP runs without an `a` tag form one group.
//! Groups are ordered by the match keys (geometry), the reference group first, then by the
//! other keys with numbers compared as numbers (a = 1.0 < 1.5 < 10).

use std::cmp::Ordering;
use std::collections::BTreeMap;

use serde::Serialize;

use crate::McError;
use crate::input::{Run, Test};
use crate::stats::{Summary, summarize};

/// How runs are grouped and normalized.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupParams {
    /// Grouping keys; `None` = every tag except `ignore`.
    pub group_by: Option<Vec<String>>,
    /// Tags that vary within a configuration (default `realization`, `seed`).
    pub ignore: Vec<String>,
    /// The reference configuration as KEY=VALUE (default `scheme=irpp`); `None` disables
    /// the normalization.
    pub reference: Option<(String, String)>,
    /// Keys a group and its reference share (default `geometry`).
    pub match_keys: Vec<String>,
}

impl Default for GroupParams {
    fn default() -> Self {
        Self {
            group_by: None,
            ignore: vec!["realization".into(), "seed".into()],
            reference: Some(("scheme".into(), "irpp".into())),
            match_keys: vec!["geometry".into()],
        }
    }
}

/// Preferred order of well-known keys in labels and tables; other keys follow sorted.
const KEY_ORDER: [&str; 7] = [
    "geometry",
    "test",
    "scheme",
    "a",
    "direction",
    "study",
    "variant",
];

/// A group of runs sharing one configuration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    /// `key=value` pairs joined by `,` (absent keys left out), e.g. `geometry=cube,scheme=irpp`.
    pub label: String,
    /// A file-name-safe short name, e.g. `cube_pggf-r_a3.0`.
    pub slug: String,
    /// Values of the grouping keys (absent keys left out).
    pub tags: BTreeMap<String, String>,
    /// Test type of every member.
    pub test: Test,
    /// Indices of the member runs (into the run list), ordered by realization.
    pub runs: Vec<usize>,
    /// Index of the reference group, if any.
    pub reference: Option<usize>,
    /// Whether this group is a reference group itself.
    pub is_reference: bool,
}

/// A short title from tag values: text values as they are, numbers as `key = value`, joined
/// by `, ` in the given key order (e.g. `cube, pggf-r, a = 3.0`).
pub fn title_of(keys: &[String], tags: &BTreeMap<String, String>) -> String {
    let parts: Vec<String> = keys
        .iter()
        .filter_map(|k| {
            tags.get(k).map(|v| {
                if v.parse::<f64>().is_ok() {
                    format!("{k} = {v}")
                } else {
                    v.clone()
                }
            })
        })
        .collect();
    if parts.is_empty() {
        "all runs".to_owned()
    } else {
        parts.join(", ")
    }
}

/// Compares strings as numbers when both parse, else lexicographically.
pub fn cmp_values(a: &str, b: &str) -> Ordering {
    match (a.parse::<f64>(), b.parse::<f64>()) {
        (Ok(x), Ok(y)) if x.is_finite() && y.is_finite() => x.total_cmp(&y).then(a.cmp(b)),
        (Ok(_), Err(_)) => Ordering::Less,
        (Err(_), Ok(_)) => Ordering::Greater,
        _ => a.cmp(b),
    }
}

fn order_keys(keys: &mut [String]) {
    keys.sort_by(|a, b| {
        let ra = KEY_ORDER
            .iter()
            .position(|k| k == a)
            .unwrap_or(KEY_ORDER.len());
        let rb = KEY_ORDER
            .iter()
            .position(|k| k == b)
            .unwrap_or(KEY_ORDER.len());
        ra.cmp(&rb).then(a.cmp(b))
    });
}

fn slug_part(key: &str, value: &str) -> String {
    let v: String = value
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+') {
                c
            } else {
                '-'
            }
        })
        .collect();
    if value.parse::<f64>().is_ok() {
        format!("{key}{v}")
    } else {
        v
    }
}

/// Groups the runs; see the module documentation.
///
/// # Errors
/// A group with a single run (statistics need two), a group mixing compression and bending
/// runs, or a reference selector that matches several groups for one geometry.
pub fn group_runs(runs: &[Run], p: &GroupParams) -> Result<(Vec<String>, Vec<Group>), McError> {
    let mut keys: Vec<String> = match &p.group_by {
        Some(k) => {
            // a key no run carries groups nothing: a typo, or the wrong runs
            if let Some(missing) = k
                .iter()
                .find(|k| runs.iter().all(|r| !r.tags.contains_key(*k)))
            {
                let mut found: Vec<&str> = runs
                    .iter()
                    .flat_map(|r| r.tags.keys().map(String::as_str))
                    .collect();
                found.sort_unstable();
                found.dedup();
                return Err(McError::Input(format!(
                    "no run has the tag '{missing}' to group by (the runs have {found:?})"
                )));
            }
            k.clone()
        }
        None => {
            let mut all: Vec<String> = runs
                .iter()
                .flat_map(|r| r.tags.keys().cloned())
                .filter(|k| !p.ignore.contains(k))
                .collect();
            all.sort();
            all.dedup();
            all
        }
    };
    order_keys(&mut keys);
    // group key → member indices
    let mut map: BTreeMap<Vec<Option<String>>, Vec<usize>> = BTreeMap::new();
    for (i, r) in runs.iter().enumerate() {
        let k: Vec<Option<String>> = keys.iter().map(|k| r.tags.get(k).cloned()).collect();
        map.entry(k).or_default().push(i);
    }
    let is_ref = |tags: &BTreeMap<String, String>| {
        p.reference
            .as_ref()
            .is_some_and(|(k, v)| tags.get(k).is_some_and(|x| x == v))
    };
    let mut groups = Vec::with_capacity(map.len());
    for (k, mut members) in map {
        let tags: BTreeMap<String, String> = keys
            .iter()
            .zip(&k)
            .filter_map(|(key, v)| v.as_ref().map(|v| (key.clone(), v.clone())))
            .collect();
        let label_parts: Vec<String> = keys
            .iter()
            .zip(&k)
            .filter_map(|(key, v)| v.as_ref().map(|v| format!("{key}={v}")))
            .collect();
        let label = if label_parts.is_empty() {
            "all".to_owned()
        } else {
            label_parts.join(",")
        };
        let slug_parts: Vec<String> = keys
            .iter()
            .zip(&k)
            .filter_map(|(key, v)| v.as_ref().map(|v| slug_part(key, v)))
            .collect();
        let slug = if slug_parts.is_empty() {
            "all".to_owned()
        } else {
            slug_parts.join("_")
        };
        members.sort_by(|&a, &b| {
            let ra = runs[a].tags.get("realization");
            let rb = runs[b].tags.get("realization");
            match (ra, rb) {
                (Some(x), Some(y)) => cmp_values(x, y),
                _ => Ordering::Equal,
            }
            .then(runs[a].dir.cmp(&runs[b].dir))
        });
        if members.len() < 2 {
            return Err(McError::Input(format!(
                "group {label} has only one run ({}): statistics need at least two; add realizations, or group by other keys",
                runs[members[0]].dir.join("summary.json").display()
            )));
        }
        let test = runs[members[0]].test;
        if let Some(&j) = members.iter().find(|&&j| runs[j].test != test) {
            return Err(McError::Input(format!(
                "group {label} mixes {} ({}) and {} ({}) runs, whose F@P and D@P differ in meaning; group by geometry or tag the runs with test=...",
                test.name(),
                runs[members[0]].dir.join("summary.json").display(),
                runs[j].test.name(),
                runs[j].dir.join("summary.json").display()
            )));
        }
        groups.push(Group {
            is_reference: is_ref(&tags),
            label,
            slug,
            tags,
            test,
            runs: members,
            reference: None,
        });
    }
    // order: match keys, reference first, then the other keys (numbers as numbers)
    let sort_key = |g: &Group| -> Vec<Option<String>> {
        keys.iter().map(|k| g.tags.get(k).cloned()).collect()
    };
    let match_pos: Vec<usize> = keys
        .iter()
        .enumerate()
        .filter(|(_, k)| p.match_keys.contains(k))
        .map(|(i, _)| i)
        .collect();
    let cmp_opt = |a: &Option<String>, b: &Option<String>| match (a, b) {
        (None, None) => Ordering::Equal,
        (None, Some(_)) => Ordering::Less,
        (Some(_), None) => Ordering::Greater,
        (Some(x), Some(y)) => cmp_values(x, y),
    };
    groups.sort_by(|a, b| {
        let (ka, kb) = (sort_key(a), sort_key(b));
        for &i in &match_pos {
            let o = cmp_opt(&ka[i], &kb[i]);
            if o != Ordering::Equal {
                return o;
            }
        }
        b.is_reference.cmp(&a.is_reference).then_with(|| {
            for i in 0..keys.len() {
                let o = cmp_opt(&ka[i], &kb[i]);
                if o != Ordering::Equal {
                    return o;
                }
            }
            Ordering::Equal
        })
    });
    // unique slugs (fall back to key-value form on a collision)
    let mut seen = std::collections::HashMap::new();
    for g in &groups {
        *seen.entry(g.slug.clone()).or_insert(0usize) += 1;
    }
    for g in &mut groups {
        if seen[&g.slug] > 1 {
            g.slug = g
                .tags
                .iter()
                .map(|(k, v)| format!("{k}-{}", slug_part("", v)))
                .collect::<Vec<_>>()
                .join("_");
        }
    }
    // the reference of each group: the reference group with equal match keys
    let matches =
        |a: &Group, b: &Group| p.match_keys.iter().all(|k| a.tags.get(k) == b.tags.get(k));
    for i in 0..groups.len() {
        let cands: Vec<usize> = (0..groups.len())
            .filter(|&j| groups[j].is_reference && matches(&groups[i], &groups[j]))
            .collect();
        if cands.len() > 1 {
            let (k, v) = p
                .reference
                .as_ref()
                .expect("reference groups need a selector");
            return Err(McError::Input(format!(
                "the reference {k}={v} matches {} groups for {} ({}, {}); add keys a group must share with its reference (the match keys) so that each group has one reference",
                cands.len(),
                groups[i].label,
                groups[cands[0]].label,
                groups[cands[1]].label
            )));
        }
        if let Some(&j) = cands.first()
            && groups[i].test == groups[j].test
        {
            groups[i].reference = Some(j);
        }
    }
    Ok((keys, groups))
}

/// Ratios of a group's mean and COV to those of its reference group.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Relative {
    /// mean / reference mean.
    pub mean: f64,
    /// COV / reference COV.
    pub cov: f64,
}

/// Statistics of the crack positions of a bending group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrackStats {
    /// Runs with a crack analysis.
    pub analysed: usize,
    /// Runs where a crack was found.
    pub found: usize,
    /// Distance from mid-span per member run (`None`: no crack found or no analysis).
    pub distances_mm: Vec<Option<f64>>,
    /// Statistics of the found distances (`None` when fewer than one).
    pub distance: Option<Summary>,
}

/// Statistics of one group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupStats {
    /// F@P over the members.
    pub fp: Summary,
    /// D@P over the members.
    pub dp: Summary,
    /// F@P relative to the reference group.
    pub fp_rel: Option<Relative>,
    /// D@P relative to the reference group.
    pub dp_rel: Option<Relative>,
    /// Crack positions (bending groups with a crack analysis).
    pub crack: Option<CrackStats>,
    /// Members whose kinetic-energy monitor warned before the peak.
    pub kinetic_warnings: usize,
    /// Count of each stop reason.
    pub stop_reasons: BTreeMap<String, usize>,
    /// Mean wall time per run, s.
    pub wall_s_mean: f64,
    /// Total wall time of the members, s.
    pub wall_s_total: f64,
}

/// Computes the statistics of every group (references resolved by index).
pub fn group_stats(runs: &[Run], groups: &[Group]) -> Vec<GroupStats> {
    let base: Vec<(Summary, Summary)> = groups
        .iter()
        .map(|g| {
            let fp: Vec<f64> = g.runs.iter().map(|&i| runs[i].fp).collect();
            let dp: Vec<f64> = g.runs.iter().map(|&i| runs[i].dp).collect();
            (summarize(&fp), summarize(&dp))
        })
        .collect();
    let rel = |s: &Summary, r: &Summary| Relative {
        mean: s.mean / r.mean,
        cov: s.cov / r.cov,
    };
    groups
        .iter()
        .zip(&base)
        .map(|(g, (fp, dp))| {
            let reference = g.reference.map(|j| &base[j]);
            let crack = if g.runs.iter().any(|&i| runs[i].crack.is_some()) {
                let distances_mm: Vec<Option<f64>> = g
                    .runs
                    .iter()
                    .map(|&i| runs[i].crack.and_then(|c| c.distance_mm))
                    .collect();
                let found: Vec<f64> = distances_mm.iter().flatten().copied().collect();
                Some(CrackStats {
                    analysed: g.runs.iter().filter(|&&i| runs[i].crack.is_some()).count(),
                    found: found.len(),
                    distance: (!found.is_empty()).then(|| summarize(&found)),
                    distances_mm,
                })
            } else {
                None
            };
            let mut stop_reasons = BTreeMap::new();
            for &i in &g.runs {
                *stop_reasons.entry(runs[i].stop_reason.clone()).or_insert(0) += 1;
            }
            let wall: Vec<f64> = g.runs.iter().map(|&i| runs[i].wall_s).collect();
            GroupStats {
                fp: *fp,
                dp: *dp,
                fp_rel: reference.map(|r| rel(fp, &r.0)),
                dp_rel: reference.map(|r| rel(dp, &r.1)),
                crack,
                kinetic_warnings: g.runs.iter().filter(|&&i| runs[i].kinetic_warning).count(),
                stop_reasons,
                wall_s_mean: crate::stats::mean(&wall),
                wall_s_total: wall.iter().sum(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    pub(crate) fn run(tags: &[(&str, &str)], fp: f64, dp: f64, test: Test) -> Run {
        Run {
            dir: PathBuf::from(format!(
                "runs/{}",
                tags.iter()
                    .map(|(k, v)| format!("{k}{v}"))
                    .collect::<String>()
            )),
            tags: tags
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            test,
            specimen: ldpm_formats::particles::Specimen::Cube { edge: 150.0 },
            peak: crate::input::Peak {
                force_n: fp,
                displacement_mm: dp,
                stress_mpa: fp,
                strain: dp,
                time_s: 0.0,
                step: 0,
            },
            fp,
            dp,
            stop_reason: "post_peak".into(),
            steps: 1,
            model: [1, 1, 1],
            wall_s: 2.0,
            per_step_s: 1.0,
            ns_per_facet_step: 1.0,
            external_work_nmm: 1.0,
            kinetic_warning: false,
            kinetic_ratio: 0.0,
            crack: None,
            curve: None,
            measure: None,
        }
    }

    fn campaign() -> Vec<Run> {
        let mut v = Vec::new();
        for (g, base) in [("cube", 30.0), ("beam", 10.0)] {
            let t = if g == "beam" {
                Test::Bending
            } else {
                Test::Compression
            };
            for r in 1..=3 {
                let rs = r.to_string();
                let x = base + r as f64;
                v.push(run(
                    &[("geometry", g), ("scheme", "irpp"), ("realization", &rs)],
                    x,
                    0.01 * x,
                    t,
                ));
                for a in ["10.0", "2.0", "1.5"] {
                    let y = 0.9 * base + 2.0 * r as f64;
                    v.push(run(
                        &[
                            ("geometry", g),
                            ("scheme", "pggf-r"),
                            ("a", a),
                            ("realization", &rs),
                        ],
                        y,
                        0.01 * y,
                        t,
                    ));
                }
            }
        }
        v
    }

    #[test]
    fn groups_order_reference_and_normalization() {
        let runs = campaign();
        let (keys, groups) = group_runs(&runs, &GroupParams::default()).unwrap();
        assert_eq!(keys, vec!["geometry", "scheme", "a"]);
        let labels: Vec<&str> = groups.iter().map(|g| g.label.as_str()).collect();
        assert_eq!(
            labels,
            vec![
                "geometry=beam,scheme=irpp",
                "geometry=beam,scheme=pggf-r,a=1.5",
                "geometry=beam,scheme=pggf-r,a=2.0",
                "geometry=beam,scheme=pggf-r,a=10.0",
                "geometry=cube,scheme=irpp",
                "geometry=cube,scheme=pggf-r,a=1.5",
                "geometry=cube,scheme=pggf-r,a=2.0",
                "geometry=cube,scheme=pggf-r,a=10.0",
            ]
        );
        assert_eq!(groups[1].slug, "beam_pggf-r_a1.5");
        assert_eq!(groups[5].reference, Some(4));
        assert_eq!(groups[4].reference, Some(4));
        assert_eq!(groups[2].reference, Some(0));
        assert!(groups[0].is_reference && !groups[1].is_reference);
        let st = group_stats(&runs, &groups);
        // cube irpp: 31, 32, 33 → mean 32, sd 1; pggf-r: 29, 31, 33 → mean 31, sd 2
        assert!((st[4].fp.mean - 32.0).abs() < 1e-12 && (st[4].fp.sd - 1.0).abs() < 1e-12);
        let rel = st[5].fp_rel.unwrap();
        assert!((rel.mean - 31.0 / 32.0).abs() < 1e-12);
        assert!((rel.cov - (2.0 / 31.0) / (1.0 / 32.0)).abs() < 1e-12);
        let rr = st[4].fp_rel.unwrap();
        assert!((rr.mean - 1.0).abs() < 1e-15 && (rr.cov - 1.0).abs() < 1e-15);
        // members ordered by realization
        let reals: Vec<&str> = groups[4]
            .runs
            .iter()
            .map(|&i| runs[i].tags["realization"].as_str())
            .collect();
        assert_eq!(reals, vec!["1", "2", "3"]);
    }

    #[test]
    fn single_member_group_is_an_error_naming_the_file() {
        let mut runs = campaign();
        runs.push(run(
            &[
                ("geometry", "cylinder"),
                ("scheme", "irpp"),
                ("realization", "1"),
            ],
            1.0,
            1.0,
            Test::Compression,
        ));
        let e = group_runs(&runs, &GroupParams::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("geometry=cylinder,scheme=irpp has only one run"),
            "{e}"
        );
        assert!(e.contains("summary.json"), "{e}");
    }

    #[test]
    fn explicit_keys_and_mixed_tests() {
        let runs = campaign();
        let p = GroupParams {
            group_by: Some(vec!["scheme".into()]),
            ..GroupParams::default()
        };
        let e = group_runs(&runs, &p).unwrap_err().to_string();
        assert!(e.contains("mixes") && e.contains("bending"), "{e}");
        let p = GroupParams {
            group_by: Some(vec!["geometry".into()]),
            reference: None,
            ..GroupParams::default()
        };
        let (_, g) = group_runs(&runs, &p).unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].runs.len(), 12);
        assert!(g.iter().all(|g| g.reference.is_none()));
    }

    #[test]
    fn numeric_aware_ordering() {
        assert_eq!(cmp_values("1.5", "10.0"), Ordering::Less);
        assert_eq!(cmp_values("2", "10"), Ordering::Less);
        assert_eq!(cmp_values("Ax", "Tr"), Ordering::Less);
        assert_eq!(cmp_values("3", "Ax"), Ordering::Less);
    }
}
