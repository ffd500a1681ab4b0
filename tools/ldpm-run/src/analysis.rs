//! Post-processing of a run: crack openings, dissipated energy (and where it was dissipated
//! before the peak), the main crack of a beam.

use ldpm_formats::report::BeamCrack;

use crate::law::cusatis::{Cusatis, CusatisHistory};
use crate::model::Model;
use crate::run::{DissipationSplit, Setup};
use crate::solver::State;

/// Crack opening magnitude |w| (mm) of every facet (internal order).
pub fn crack_openings(model: &Model, law: &Cusatis, s: &State<CusatisHistory>) -> Vec<f64> {
    (0..model.facet_count())
        .map(|f| {
            let w = law.crack_opening(f, model.facet_geom[f].length, s.eps[f], s.sigma[f]);
            (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()
        })
        .collect()
}

/// VTK arrays of the law per facet: crack opening (N, M, L and |w|, mm), dissipated energy
/// density (MPa = mJ/mm³), tensile damage ω ([`Cusatis::tensile_damage`]) and `cracked`
/// (1 where ω > 0: the facet has passed its tensile strength, 0 elsewhere).
pub fn cusatis_arrays(
    model: &Model,
    law: &Cusatis,
    s: &State<CusatisHistory>,
) -> Vec<(String, u32, Vec<f32>)> {
    let nf = model.facet_count();
    let mut w3 = Vec::with_capacity(3 * nf);
    let mut wn = Vec::with_capacity(nf);
    let mut d = Vec::with_capacity(nf);
    let mut dmg = Vec::with_capacity(nf);
    for f in 0..nf {
        let w = law.crack_opening(f, model.facet_geom[f].length, s.eps[f], s.sigma[f]);
        w3.extend(w.iter().map(|&x| x as f32));
        wn.push((w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt() as f32);
        d.push(law.dissipated_density(f, &s.history[f], s.sigma[f]) as f32);
        dmg.push(law.tensile_damage(f, model.facet_geom[f].length, &s.history[f]) as f32);
    }
    let cracked = dmg
        .iter()
        .map(|&w| if w > 0.0 { 1.0 } else { 0.0 })
        .collect();
    vec![
        ("crack_opening_NML_mm".into(), 3, w3),
        ("crack_opening_mm".into(), 1, wn),
        ("dissipated_density_MPa".into(), 1, d),
        ("damage".into(), 1, dmg),
        ("cracked".into(), 1, cracked),
    ]
}

/// Total dissipated energy Σ A ℓ D_f, N·mm.
pub fn dissipated_energy(model: &Model, law: &Cusatis, s: &State<CusatisHistory>) -> f64 {
    facet_dissipation(model, law, s).iter().sum()
}

/// The main crack of a beam (x long, z up, span centred at `mid` = L/2): among the facets
/// whose centroid lies in the bottom tenth of the height, the crack openings weighted by the
/// facet areas are binned along x (bins of `bin` mm); the crack is at the opening-weighted
/// mean x of the fullest bin and its two neighbours.
pub fn beam_crack(
    model: &Model,
    openings: &[f64],
    height: f64,
    length: f64,
    bin: f64,
) -> BeamCrack {
    let nb = ((length / bin).ceil() as usize).max(1);
    let mut sum = vec![0.0; nb];
    let mut wx = vec![0.0; nb];
    let mut wmax: f64 = 0.0;
    for f in 0..model.facet_count() {
        let g = &model.facet_geom[f];
        let c = model.facet_centroid(f);
        if c[2] > 0.1 * height || openings[f] <= 0.0 {
            continue;
        }
        let b = ((c[0] / bin) as usize).min(nb - 1);
        sum[b] += openings[f] * g.area;
        wx[b] += openings[f] * g.area * c[0];
        wmax = wmax.max(openings[f]);
    }
    let best = sum
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(i, _)| i);
    if sum[best] <= 0.0 {
        return BeamCrack {
            found: false,
            x_mm: None,
            distance_from_midspan_mm: None,
            max_bottom_opening_mm: None,
        };
    }
    let lo = best.saturating_sub(1);
    let hi = (best + 1).min(nb - 1);
    let (s, w): (f64, f64) = (lo..=hi)
        .map(|b| (sum[b], wx[b]))
        .fold((0.0, 0.0), |a, v| (a.0 + v.0, a.1 + v.1));
    let x = w / s;
    BeamCrack {
        found: true,
        x_mm: Some(x),
        distance_from_midspan_mm: Some((x - 0.5 * length).abs()),
        max_bottom_opening_mm: Some(wmax),
    }
}

/// Squared distance from a point to a box `[min, max]` (a degenerate box is a segment).
fn dist2_to_box(p: [f64; 3], b: &[[f64; 3]; 2]) -> f64 {
    (0..3)
        .map(|a| {
            let d = (b[0][a] - p[a]).max(p[a] - b[1][a]).max(0.0);
            d * d
        })
        .sum()
}

/// Splits per-facet dissipated energies (N·mm, internal order) into regions: the contact
/// zone of every plate and roller (facet centroids within `analysis.contact_zone`, default
/// 2 d_a, of its footprint; the first body in config order wins where zones overlap), then
/// for a beam (`analysis.beam_crack`) the mid-span band |x − L/2| ≤ `analysis.midspan_band`
/// (default h/2), then the rest.
pub fn dissipation_split(
    setup: &Setup,
    energy: &[f64],
    step: u64,
    reaction: f64,
) -> DissipationSplit {
    let model = &setup.model;
    let an = &setup.config.analysis;
    let zone = an.contact_zone.unwrap_or(2.0 * setup.largest_particle);
    let bbox = setup.specimen.bbox();
    let band = if an.beam_crack {
        an.midspan_band.unwrap_or(0.5 * bbox[2])
    } else {
        0.0
    };
    let bodies = &setup.constraints.plates;
    let mut sums = vec![0.0; bodies.len() + 2];
    let z2 = zone * zone;
    let (mut negative_nmm, mut negative_facets) = (0.0, 0u64);
    for (f, &e) in energy.iter().enumerate() {
        if e == 0.0 {
            continue;
        }
        if e < 0.0 {
            negative_nmm += e;
            negative_facets += 1;
        }
        let c = model.facet_centroid(f);
        let k = bodies
            .iter()
            .position(|b| dist2_to_box(c, &b.footprint) <= z2)
            .unwrap_or(if band > 0.0 && (c[0] - 0.5 * bbox[0]).abs() <= band {
                bodies.len()
            } else {
                bodies.len() + 1
            });
        sums[k] += e;
    }
    let mut regions: Vec<(String, f64)> = bodies
        .iter()
        .zip(&sums)
        .map(|(b, &v)| (format!("near_{}", b.name), v))
        .collect();
    if band > 0.0 {
        regions.push(("midspan_band".into(), sums[bodies.len()]));
    }
    regions.push(("rest".into(), sums[bodies.len() + 1]));
    DissipationSplit {
        step,
        reaction,
        regions,
        contact_zone_mm: zone,
        midspan_band_mm: band,
        negative_nmm,
        negative_facets,
    }
}

/// Energy dissipated in every facet, A ℓ D_f (N·mm, internal order).
pub fn facet_dissipation(model: &Model, law: &Cusatis, s: &State<CusatisHistory>) -> Vec<f64> {
    (0..model.facet_count())
        .map(|f| {
            let g = &model.facet_geom[f];
            g.area * g.length * law.dissipated_density(f, &s.history[f], s.sigma[f])
        })
        .collect()
}
