//! Gauges: the measurements a lab takes, read from the node motions every curve row — the
//! net mid-span deflection of a beam (a yoke), its CMOD (a clip gauge over the bottom face),
//! the strain over the middle third of a compression specimen (an extensometer).
//!
//! A gauge point's displacement is the value at the point of the affine field
//! u(x) = a + G (x − p) fitted by least squares to the translations of the nodes of its set
//! near the point (a knife edge of finite size: it smooths the cell-to-cell scatter of the
//! mesostructure, and reads any affine field, rigid motions included, exactly — a plain mean
//! of the nodes would read their centroid, millimetres off the point on a coarse surface).
//! The fit is a fixed weighted sum a = Σ w_i u_i, the weights computed once. A gauge reads
//! d·(u(at) − u(from)) [/ length].

use crate::bc::{axis_index, resolve_set};
use crate::config::{Gauge, NodeSet, RunConfig};
use crate::model::Model;

/// A gauge point (or a line along `along`), the nodes it reads and their weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Anchor {
    /// The point, mm.
    pub point: [f64; 3],
    /// The point is a line along this axis.
    pub along: Option<usize>,
    /// Internal nodes read.
    pub nodes: Vec<u32>,
    /// Their weights (sum 1): the affine least-squares fit evaluated at the point.
    pub weights: Vec<f64>,
}

impl Anchor {
    /// Displacement of the point, mm.
    pub fn displacement(&self, u: &[[f64; 6]]) -> [f64; 3] {
        let mut acc = [0.0; 3];
        for (&n, &w) in self.nodes.iter().zip(&self.weights) {
            let q = &u[n as usize];
            for a in 0..3 {
                acc[a] += w * q[a];
            }
        }
        acc
    }
}

/// Weights w_i with Σ w_i f(x_i) = a for the least-squares fit f ≈ a + g·r_i, r_i the
/// offsets of the nodes from the point: w = e_0ᵀ (Σ φ_i φ_iᵀ + Λ)⁻¹ φ_i with φ_i = (1, r_i).
/// A small ridge Λ on g (1e-6 of Σ|r_i|²) settles directions the nodes do not span (a
/// face's normal, a line's axis), where g is then 0.
fn affine_weights(offsets: &[[f64; 3]]) -> Vec<f64> {
    let mut m = nalgebra::Matrix4::<f64>::zeros();
    for r in offsets {
        let phi = nalgebra::Vector4::new(1.0, r[0], r[1], r[2]);
        m += phi * phi.transpose();
    }
    let ridge = 1e-6
        * offsets
            .iter()
            .map(|r| r.iter().map(|v| v * v).sum::<f64>())
            .sum::<f64>();
    for k in 1..4 {
        m[(k, k)] += ridge.max(1e-300);
    }
    let Some(inv) = m.try_inverse() else {
        return vec![1.0 / offsets.len() as f64; offsets.len()];
    };
    let row = inv.row(0);
    offsets
        .iter()
        .map(|r| row[0] + row[1] * r[0] + row[2] * r[1] + row[3] * r[2])
        .collect()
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
    pub fn value(&self, u: &[[f64; 6]]) -> f64 {
        let mean = |anchors: &[Anchor]| {
            let mut m = [0.0; 3];
            for a in anchors {
                let d = a.displacement(u);
                for k in 0..3 {
                    m[k] += d[k] / anchors.len() as f64;
                }
            }
            m
        };
        let (p, q) = (mean(&self.at), mean(&self.from));
        let v: f64 = (0..3).map(|k| self.direction[k] * (p[k] - q[k])).sum();
        if self.length > 0.0 {
            v / self.length
        } else {
            v
        }
    }

    /// The unit: `mm` or `-` (a strain).
    pub fn unit(&self) -> &'static str {
        if self.length > 0.0 { "-" } else { "mm" }
    }
}

/// How far from its point an anchor's fit reads, |Σ w_i r_i| (mm): 0 when the nodes
/// surround the point, the distance to their row when they all lie in a row beside it.
pub fn fit_offset(a: &Anchor, model: &Model) -> f64 {
    let mut o = [0.0; 3];
    for (&n, &w) in a.nodes.iter().zip(&a.weights) {
        let x = model.positions[n as usize];
        for k in 0..3 {
            if Some(k) != a.along {
                o[k] += w * (x[k] - a.point[k]);
            }
        }
    }
    (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt()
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
    if nodes.is_empty() {
        return None;
    }
    let offsets: Vec<[f64; 3]> = nodes
        .iter()
        .map(|&n| {
            let x = model.positions[n as usize];
            let mut r = [x[0] - point[0], x[1] - point[1], x[2] - point[2]];
            if let Some(a) = along {
                r[a] = 0.0;
            }
            r
        })
        .collect();
    let weights = affine_weights(&offsets);
    Some(Anchor {
        point,
        along,
        nodes,
        weights,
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
                        let a = anchor(model, g, &set, p).ok_or_else(|| {
                            format!(
                                "gauge[{k}] '{}': {key}[{j}] = {p:?}: no node of set '{}' within radius = {} mm; move the point onto the specimen's surface or raise `radius`",
                                g.name, g.set, g.radius
                            )
                        })?;
                        // Nodes all in a row beside the point read the row, not the point.
                        let off = fit_offset(&a, model);
                        if off > 0.5 * g.radius {
                            return Err(format!(
                                "gauge[{k}] '{}': {key}[{j}] = {p:?}: its {} nodes within radius = {} mm do not surround the point (they read {off:.2} mm off it); raise `radius`",
                                g.name,
                                a.nodes.len(),
                                g.radius
                            ));
                        }
                        Ok(a)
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
