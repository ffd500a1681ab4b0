//! Gauges: the measurements a lab takes, read from the node motions every curve row — the
//! net mid-span deflection of a beam (a yoke), its CMOD (a clip gauge over the bottom face),
//! the strain over the middle third of a compression specimen (an extensometer).
//!
//! A gauge point's displacement is the mean, over the nodes of its set near the point, of
//! the rigid-body motion of each node's cell carried to the point: u_i + θ_i × (p − x_i)
//! (`ldpm-reference.md` §6.1: in LDPM a cell moves as a rigid body). A gauge reads
//! d·(ū(at) − ū(from)) [/ length].

use crate::bc::resolve_set;
use crate::config::{Gauge, NodeSet, RunConfig};
use crate::model::Model;

/// A gauge point (or a line along `along`) and the nodes it averages.
#[derive(Debug, Clone, PartialEq)]
pub struct Anchor {
    /// The point, mm.
    pub point: [f64; 3],
    /// The point is a line along this axis.
    pub along: Option<usize>,
    /// Internal nodes averaged.
    pub nodes: Vec<u32>,
}

impl Anchor {
    /// Mean displacement of the point, mm.
    pub fn displacement(&self, model: &Model, u: &[[f64; 6]]) -> [f64; 3] {
        let mut acc = [0.0; 3];
        for &n in &self.nodes {
            let (x, q) = (model.positions[n as usize], &u[n as usize]);
            let mut r = [0.0; 3];
            for a in 0..3 {
                r[a] = self.point[a] - x[a];
            }
            if let Some(a) = self.along {
                r[a] = 0.0;
            }
            // u + θ × r
            acc[0] += q[0] + q[4] * r[2] - q[5] * r[1];
            acc[1] += q[1] + q[5] * r[0] - q[3] * r[2];
            acc[2] += q[2] + q[3] * r[1] - q[4] * r[0];
        }
        let k = 1.0 / self.nodes.len() as f64;
        acc.map(|v| v * k)
    }
}

/// A resolved gauge.
#[derive(Debug, Clone, PartialEq)]
pub struct GaugeDef {
    /// Name (the `curve.csv` column).
    pub name: String,
    /// Unit direction.
    pub direction: [f64; 3],
    /// Measuring points.
    pub at: Vec<Anchor>,
    /// Reference points.
    pub from: Vec<Anchor>,
    /// Gauge length (0 = a displacement).
    pub length: f64,
}

impl GaugeDef {
    /// The gauge's reading: mm, or a strain when it has a length.
    pub fn value(&self, model: &Model, u: &[[f64; 6]]) -> f64 {
        let mean = |anchors: &[Anchor]| {
            let mut m = [0.0; 3];
            for a in anchors {
                let d = a.displacement(model, u);
                for k in 0..3 {
                    m[k] += d[k] / anchors.len() as f64;
                }
            }
            m
        };
        let (p, q) = (mean(&self.at), mean(&self.from));
        let v: f64 = (0..3).map(|k| self.direction[k] * (p[k] - q[k])).sum();
        if self.length > 0.0 { v / self.length } else { v }
    }

    /// The unit: `mm` or `-` (a strain).
    pub fn unit(&self) -> &'static str {
        if self.length > 0.0 { "-" } else { "mm" }
    }
}

fn axis_index(c: char) -> usize {
    match c {
        'x' => 0,
        'y' => 1,
        _ => 2,
    }
}

fn anchor(model: &Model, g: &Gauge, set: &[u32], point: [f64; 3]) -> Option<Anchor> {
    let along = g.along.map(axis_index);
    let nodes: Vec<u32> = set
        .iter()
        .copied()
        .filter(|&n| {
            let x = model.positions[n as usize];
            let d2: f64 = (0..3)
                .filter(|&a| Some(a) != along)
                .map(|a| (x[a] - point[a]).powi(2))
                .sum();
            d2 <= g.radius * g.radius
        })
        .collect();
    (!nodes.is_empty()).then_some(Anchor {
        point,
        along,
        nodes,
    })
}

/// Resolves the config's gauges on a model; an error names the gauge and the point that has
/// no node near it.
pub fn resolve(model: &Model, cfg: &RunConfig) -> Result<Vec<GaugeDef>, String> {
    cfg.gauges
        .iter()
        .enumerate()
        .map(|(k, g)| {
            let set = resolve_set(
                model,
                &NodeSet {
                    set: g.set.clone(),
                    within: None,
                },
            )
            .map_err(|e| format!("gauge[{k}] '{}': {e}", g.name))?;
            let anchors = |pts: &[[f64; 3]], key: &str| {
                pts.iter()
                    .enumerate()
                    .map(|(j, &p)| {
                        anchor(model, g, &set, p).ok_or_else(|| {
                            format!(
                                "gauge[{k}] '{}': {key}[{j}] = {p:?}: no node of set '{}' within radius = {} mm; move the point onto the specimen's surface or raise `radius`",
                                g.name, g.set, g.radius
                            )
                        })
                    })
                    .collect::<Result<Vec<_>, String>>()
            };
            let at = anchors(&g.at, "at")?;
            let from = anchors(&g.from, "from")?;
            let norm = g.direction.iter().map(|v| v * v).sum::<f64>().sqrt();
            Ok(GaugeDef {
                name: g.name.clone(),
                direction: g.direction.map(|v| v / norm),
                at,
                from,
                length: g.length,
            })
        })
        .collect()
}
