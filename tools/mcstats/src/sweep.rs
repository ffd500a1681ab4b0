//! Sweep families: groups that differ only in one key (the spectral exponent `a`, the
//! gradient `direction`), charted against it (the seed's Figures 6 and 9).
//!
//! For a sweep key K, the groups that have K are partitioned by their other grouping keys;
//! each part is a family, ordered by K (numbers as numbers). A family is numeric when every
//! value of K parses as a number (drawn on a numeric axis), else categorical (drawn at
//! positions 1, 2, … with the mapping in the axis label).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::group::{Group, cmp_values};

/// One family of groups along a sweep key.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Family {
    /// The sweep key (e.g. `a`).
    pub key: String,
    /// The shared tags of the members (every grouping key but `key`).
    pub tags: BTreeMap<String, String>,
    /// `key=value` label of the shared tags.
    pub label: String,
    /// File-name part, e.g. `beam_pggf-r_a`.
    pub slug: String,
    /// Whether every value of `key` is a number.
    pub numeric: bool,
    /// (value of `key`, group index), ordered by value.
    pub members: Vec<(String, usize)>,
    /// The reference group of the family (that of its members), if any.
    pub reference: Option<usize>,
}

impl Family {
    /// Abscissae: the values (numeric) or positions 1, 2, … (categorical).
    pub fn xs(&self) -> Vec<f64> {
        if self.numeric {
            self.members
                .iter()
                .map(|(v, _)| v.parse::<f64>().expect("numeric family"))
                .collect()
        } else {
            (1..=self.members.len()).map(|i| i as f64).collect()
        }
    }

    /// The x-axis label.
    pub fn x_label(&self) -> String {
        if self.numeric {
            if self.key == "a" {
                "spectral exponent a [-]".to_owned()
            } else {
                self.key.clone()
            }
        } else {
            let map: Vec<String> = self
                .members
                .iter()
                .enumerate()
                .map(|(i, (v, _))| format!("{} = {v}", i + 1))
                .collect();
            format!("{}: {}", self.key, map.join(", "))
        }
    }

    /// The x range with some padding (for reference lines across the chart).
    pub fn x_span(&self) -> (f64, f64) {
        let xs = self.xs();
        let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if self.numeric && hi > lo {
            let pad = 0.08 * (hi - lo);
            (lo - pad, hi + pad)
        } else {
            (lo - 0.5, hi + 0.5)
        }
    }
}

/// Builds the families of every sweep key (in the order of `sweep_keys`, then by label).
pub fn families(keys: &[String], groups: &[Group], sweep_keys: &[String]) -> Vec<Family> {
    let mut out = Vec::new();
    for k in sweep_keys {
        let mut parts: BTreeMap<Vec<(String, String)>, Vec<usize>> = BTreeMap::new();
        for (i, g) in groups.iter().enumerate() {
            if g.tags.contains_key(k) {
                let rest: Vec<(String, String)> = keys
                    .iter()
                    .filter(|x| *x != k)
                    .filter_map(|x| g.tags.get(x).map(|v| (x.clone(), v.clone())))
                    .collect();
                parts.entry(rest).or_default().push(i);
            }
        }
        let mut fams: Vec<Family> = parts
            .into_iter()
            .map(|(rest, idx)| {
                let mut members: Vec<(String, usize)> = idx
                    .iter()
                    .map(|&i| (groups[i].tags[k].clone(), i))
                    .collect();
                members.sort_by(|a, b| cmp_values(&a.0, &b.0));
                let numeric = members
                    .iter()
                    .all(|(v, _)| v.parse::<f64>().is_ok_and(f64::is_finite));
                let tags: BTreeMap<String, String> = rest.iter().cloned().collect();
                let label = if rest.is_empty() {
                    "all".to_owned()
                } else {
                    rest.iter()
                        .map(|(a, b)| format!("{a}={b}"))
                        .collect::<Vec<_>>()
                        .join(",")
                };
                let mut slug: Vec<String> = rest
                    .iter()
                    .map(|(_, v)| {
                        v.chars()
                            .map(|c| {
                                if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+') {
                                    c
                                } else {
                                    '-'
                                }
                            })
                            .collect()
                    })
                    .collect();
                slug.push(k.clone());
                Family {
                    key: k.clone(),
                    tags,
                    label,
                    slug: slug.join("_"),
                    numeric,
                    reference: members.first().and_then(|&(_, i)| groups[i].reference),
                    members,
                }
            })
            .collect();
        fams.sort_by(|a, b| a.label.cmp(&b.label));
        out.extend(fams);
    }
    // slugs must be unique (two families of different keys could collide only if a key
    // name equals a value; disambiguate with an index)
    let mut seen = std::collections::HashMap::<String, usize>::new();
    for f in &mut out {
        let n = seen.entry(f.slug.clone()).or_insert(0);
        *n += 1;
        if *n > 1 {
            f.slug = format!("{}{}", f.slug, n);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::Test;

    fn g(tags: &[(&str, &str)], reference: Option<usize>) -> Group {
        Group {
            label: String::new(),
            slug: String::new(),
            tags: tags
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
            test: Test::Compression,
            runs: vec![0, 1],
            reference,
            is_reference: false,
        }
    }

    #[test]
    fn families_by_key() {
        let keys: Vec<String> = ["geometry", "scheme", "a", "direction", "study"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let groups = vec![
            g(&[("geometry", "cyl"), ("scheme", "irpp")], Some(0)),
            g(
                &[("geometry", "cyl"), ("scheme", "pggf-r"), ("a", "3.0")],
                Some(0),
            ),
            g(
                &[("geometry", "cyl"), ("scheme", "pggf-r"), ("a", "1.5")],
                Some(0),
            ),
            g(
                &[
                    ("geometry", "cyl"),
                    ("scheme", "pggf-g"),
                    ("direction", "Tr"),
                ],
                Some(0),
            ),
            g(
                &[
                    ("geometry", "cyl"),
                    ("scheme", "pggf-g"),
                    ("direction", "Ax"),
                ],
                Some(0),
            ),
            g(
                &[
                    ("geometry", "cyl"),
                    ("scheme", "pggf-g"),
                    ("direction", "Tr"),
                    ("study", "ss"),
                ],
                Some(0),
            ),
        ];
        let f = families(&keys, &groups, &["a".to_string(), "direction".to_string()]);
        assert_eq!(f.len(), 3);
        assert_eq!(f[0].key, "a");
        assert!(f[0].numeric);
        assert_eq!(
            f[0].members,
            vec![("1.5".to_string(), 2), ("3.0".to_string(), 1)]
        );
        assert_eq!(f[0].xs(), vec![1.5, 3.0]);
        assert_eq!(f[0].slug, "cyl_pggf-r_a");
        assert_eq!(f[0].reference, Some(0));
        assert_eq!(f[1].label, "geometry=cyl,scheme=pggf-g");
        assert!(!f[1].numeric);
        assert_eq!(f[1].xs(), vec![1.0, 2.0]);
        assert_eq!(f[1].x_label(), "direction: 1 = Ax, 2 = Tr");
        assert_eq!(f[2].members.len(), 1);
        assert_eq!(f[2].slug, "cyl_pggf-g_ss_direction");
    }
}
