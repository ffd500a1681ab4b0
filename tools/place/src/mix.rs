//! Mix design → aggregate volume fraction `v_a` (`ldpm-reference.md` §1.1, §15).
//!
//! Two routes exist and they disagree for the seed's mix:
//!
//! * **absolute volume** (the open LDPM generator's route, and the one of Cusatis et al.'s
//!   generation): the unit volume of concrete is cement + water + air + aggregate, so
//!   `v_a = 1 − c/ρ_c − (w/c)·c/ρ_w − v_air`;
//! * **a/c**: the aggregate mass is `(a/c)·c`, so `v_a = (a/c)·c / ρ_agg`.
//!
//! For the seed (c = 240 kg/m³, w/c = 0.83, a/c = 8.83, ρ_c = 3150, ρ_w = 1000,
//! ρ_agg = 2700 kg/m³, v_air = 0.03) the first gives 0.695 and the second 0.785, and with the
//! second the component volumes add up to 1.09 m³ per m³ of concrete. The seed configs use the
//! absolute-volume route (see `docs/place.md`). Both are always reported.
//!
//! Contents and densities are in kg/m³, the unit of mix design tables (1 kg/m³ =
//! 1e-12 t/mm³); only ratios enter `v_a`, so the unit cancels.

pub use ldpm_formats::report::place::MixReport;

use serde::{Deserialize, Serialize};

/// Which route turns the mix into `v_a`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum MixRoute {
    /// `v_a = 1 − c/ρ_c − w/ρ_w − v_air` (default).
    #[default]
    AbsoluteVolume,
    /// `v_a = (a/c)·c/ρ_agg`.
    Ac,
    /// `v_a = aggregate_fraction` as given.
    Direct,
}

impl MixRoute {
    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            MixRoute::AbsoluteVolume => "absolute-volume",
            MixRoute::Ac => "ac",
            MixRoute::Direct => "direct",
        }
    }
}

/// Mix design parameters (defaults: the seed's Table 2 mix).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MixDesign {
    /// Route to `v_a` (default `absolute-volume`).
    pub route: MixRoute,
    /// Cement content c, kg/m³ (default 240).
    pub cement: f64,
    /// Water–cement ratio w/c (default 0.83).
    pub water_cement: f64,
    /// Aggregate–cement ratio a/c by mass (default 8.83).
    pub aggregate_cement: f64,
    /// Cement density ρ_c, kg/m³ (default 3150).
    pub cement_density: f64,
    /// Water density ρ_w, kg/m³ (default 1000).
    pub water_density: f64,
    /// Aggregate density ρ_agg, kg/m³ (default 2700).
    pub aggregate_density: f64,
    /// Entrapped air volume fraction v_air (default 0.03).
    pub air: f64,
    /// Aggregate volume fraction v_a for `route = "direct"` (no default).
    pub aggregate_fraction: Option<f64>,
}

impl Default for MixDesign {
    fn default() -> Self {
        Self {
            route: MixRoute::AbsoluteVolume,
            cement: 240.0,
            water_cement: 0.83,
            aggregate_cement: 8.83,
            cement_density: 3150.0,
            water_density: 1000.0,
            aggregate_density: 2700.0,
            air: 0.03,
            aggregate_fraction: None,
        }
    }
}

fn positive(name: &str, v: f64, example: &str) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "mix.{name} = {v} must be positive (e.g. {example})"
        ))
    }
}

impl MixDesign {
    /// Checks the parameters and evaluates both routes.
    pub fn evaluate(&self) -> Result<MixReport, String> {
        positive("cement", self.cement, "240 kg/m³")?;
        if self.cement < 1.0 {
            return Err(format!(
                "mix.cement = {} is far too small: give the content in kg/m³ (e.g. 240), not t/mm³",
                self.cement
            ));
        }
        positive("water_cement", self.water_cement, "0.83")?;
        positive("aggregate_cement", self.aggregate_cement, "8.83")?;
        for (name, v) in [
            ("cement_density", self.cement_density),
            ("water_density", self.water_density),
            ("aggregate_density", self.aggregate_density),
        ] {
            positive(name, v, "3150 kg/m³")?;
            if v < 100.0 {
                return Err(format!(
                    "mix.{name} = {v} is too small for a density in kg/m³ (e.g. 1000, 2700)"
                ));
            }
        }
        if !(self.air.is_finite() && (0.0..1.0).contains(&self.air)) {
            return Err(format!(
                "mix.air = {} must be a volume fraction in [0, 1) (e.g. 0.03)",
                self.air
            ));
        }
        let cement_volume = self.cement / self.cement_density;
        let water_volume = self.water_cement * self.cement / self.water_density;
        let absolute = 1.0 - cement_volume - water_volume - self.air;
        let ac_mass = self.aggregate_cement * self.cement;
        let ac = ac_mass / self.aggregate_density;
        let report = |route: MixRoute, va: f64| MixReport {
            route: route.name().into(),
            aggregate_fraction: va,
            absolute_volume_fraction: absolute,
            ac_fraction: ac,
            ac_volume_sum: cement_volume + water_volume + self.air + ac,
            cement_volume,
            water_volume,
            ac_aggregate_mass: ac_mass,
            implied_aggregate_cement: absolute * self.aggregate_density / self.cement,
        };
        let va = match self.route {
            MixRoute::AbsoluteVolume => absolute,
            MixRoute::Ac => ac,
            MixRoute::Direct => self.aggregate_fraction.ok_or_else(|| {
                "mix.route = \"direct\" needs mix.aggregate_fraction (e.g. 0.7)".to_string()
            })?,
        };
        if !(va.is_finite() && va > 0.0 && va < 1.0) {
            return Err(format!(
                "aggregate volume fraction v_a = {va:.4} by route {} lies outside (0, 1); check the mix \
                 (cement, water_cement, air, aggregate_cement, densities) or give \
                 --aggregate-fraction",
                self.route.name()
            ));
        }
        Ok(report(self.route, va))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_mix_both_routes() {
        let m = MixDesign::default();
        let r = m.evaluate().unwrap();
        // absolute volume: 1 − 240/3150 − 199.2/1000 − 0.03
        assert!(
            (r.absolute_volume_fraction - (1.0 - 240.0 / 3150.0 - 0.1992 - 0.03)).abs() < 1e-12
        );
        assert!((r.absolute_volume_fraction - 0.69461).abs() < 1e-4);
        // a/c: 8.83 · 240 / 2700
        assert!((r.ac_fraction - 2119.2 / 2700.0).abs() < 1e-12);
        // the routes disagree and the a/c route's volumes exceed 1
        assert!(
            r.ac_volume_sum > 1.08 && r.ac_volume_sum < 1.10,
            "{}",
            r.ac_volume_sum
        );
        assert_eq!(r.route, "absolute-volume");
        assert_eq!(r.aggregate_fraction, r.absolute_volume_fraction);
        let ac = MixDesign {
            route: MixRoute::Ac,
            ..m
        };
        assert_eq!(ac.evaluate().unwrap().aggregate_fraction, r.ac_fraction);
    }

    #[test]
    fn direct_route_and_bad_fractions() {
        let mut m = MixDesign {
            route: MixRoute::Direct,
            ..Default::default()
        };
        assert!(m.evaluate().unwrap_err().contains("aggregate_fraction"));
        m.aggregate_fraction = Some(0.7);
        assert_eq!(m.evaluate().unwrap().aggregate_fraction, 0.7);
        m.aggregate_fraction = Some(1.2);
        assert!(m.evaluate().unwrap_err().contains("outside (0, 1)"));
        let m = MixDesign {
            cement: 900.0,
            water_cement: 0.9,
            ..Default::default()
        };
        assert!(m.evaluate().unwrap_err().contains("outside (0, 1)"));
        let m = MixDesign {
            air: 1.5,
            ..Default::default()
        };
        assert!(m.evaluate().unwrap_err().contains("mix.air"));
        let m = MixDesign {
            cement: 2.4e-10,
            ..Default::default()
        };
        assert!(m.evaluate().unwrap_err().contains("kg/m³"));
    }
}
