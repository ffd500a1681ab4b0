//! Configuration: TOML files (`--config`, repeatable) and command-line overrides, merged in
//! order into one [`Resolved`] configuration.
//!
//! ```toml
//! [specimen]            # required: shape and its dimensions, mm
//! shape = "cube"        # cube (edge) | prism (lx, ly, lz) | cylinder (diameter, height; axis z)
//! edge = 150.0
//!
//! [mix]                 # defaults: the seed's mix (Table 2)
//! route = "absolute-volume"   # absolute-volume | ac | direct
//! cement = 240.0        # kg/m³
//! water_cement = 0.83
//! aggregate_cement = 8.83
//! cement_density = 3150.0     # kg/m³
//! water_density = 1000.0      # kg/m³
//! aggregate_density = 2700.0  # kg/m³
//! air = 0.03            # volume fraction
//! # aggregate_fraction = 0.7  # v_a, for route = "direct"
//!
//! [grading]             # defaults: the seed's grading
//! fuller_n = 0.5
//! d0 = 4.0              # mm
//! da = 18.0             # mm
//!
//! [placement]
//! scheme = "irpp"       # irpp | pggf (needs --field)
//! gap_factor = 0.1      # δ_s: clear gap ≥ δ_s (r1 + r2)
//! surface_spacing = 1.0 # surface node spacing, in units of d0
//! surface_node_diameter = 1.1  # diameter a surface node counts with in the gap rule, units of d0
//! max_attempts = 1000000 # consecutive failed positions before a particle jams
//! sampler = "voxel"     # IRPP sampler: voxel | uniform (same distribution)
//! seed = 1
//! ```
//!
//! Layers are merged key by key, later layers winning; a layer that sets `specimen.shape`
//! replaces the whole `[specimen]` table of the layers before it (so a cylinder file after a
//! cube file does not inherit `edge`). Unknown keys are errors.

use std::path::Path;

use ldpm_formats::particles::Specimen;
use serde::{Deserialize, Serialize};

use crate::error::{PlaceError, input};
use crate::geometry::{self, Geometry};
use crate::grading::Fuller;
use crate::mix::{MixDesign, MixRoute};
use crate::placement::{Sampler, Scheme};
use ldpm_formats::zoning::{Zone, Zoning};

/// Specimen shape names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// Cube `[0, edge]^3`.
    Cube,
    /// Box `[0, lx] × [0, ly] × [0, lz]`.
    Prism,
    /// Cylinder with axis z.
    Cylinder,
}

/// `[specimen]`: shape and dimensions, mm.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecimenLayer {
    /// Shape.
    pub shape: Option<Shape>,
    /// Cube edge, mm.
    pub edge: Option<f64>,
    /// Prism length along x, mm.
    pub lx: Option<f64>,
    /// Prism length along y, mm.
    pub ly: Option<f64>,
    /// Prism length along z, mm.
    pub lz: Option<f64>,
    /// Cylinder diameter, mm.
    pub diameter: Option<f64>,
    /// Cylinder height (along z), mm.
    pub height: Option<f64>,
}

/// `[mix]`: see [`MixDesign`] for units and defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixLayer {
    /// Route to v_a.
    pub route: Option<MixRoute>,
    /// Cement content, kg/m³.
    pub cement: Option<f64>,
    /// w/c.
    pub water_cement: Option<f64>,
    /// a/c.
    pub aggregate_cement: Option<f64>,
    /// ρ_c, kg/m³.
    pub cement_density: Option<f64>,
    /// ρ_w, kg/m³.
    pub water_density: Option<f64>,
    /// ρ_agg, kg/m³.
    pub aggregate_density: Option<f64>,
    /// v_air.
    pub air: Option<f64>,
    /// v_a for the direct route.
    pub aggregate_fraction: Option<f64>,
}

/// `[grading]`: Fuller curve.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GradingLayer {
    /// Fuller exponent (default 0.5).
    pub fuller_n: Option<f64>,
    /// Minimum simulated size, mm (default 4).
    pub d0: Option<f64>,
    /// Maximum aggregate size, mm (default 18).
    pub da: Option<f64>,
}

/// `[placement]`: scheme and rules.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementLayer {
    /// Scheme (default irpp).
    pub scheme: Option<Scheme>,
    /// δ_s (default 0.1).
    pub gap_factor: Option<f64>,
    /// Surface node spacing / d0 (default 1.0).
    pub surface_spacing: Option<f64>,
    /// Surface node diameter in the gap rule / d0 (default 1.1).
    pub surface_node_diameter: Option<f64>,
    /// Attempt budget per particle (default 1 000 000).
    pub max_attempts: Option<u64>,
    /// IRPP sampler (default voxel).
    pub sampler: Option<Sampler>,
    /// Seed (default 1).
    pub seed: Option<u64>,
    /// Width of the graded band between a `[[zone]]` and the rest, mm (default 2 d_a).
    pub zone_transition: Option<f64>,
}

/// `[[zone]]`: a region of finer particles, where every given range holds
/// ([`ldpm_formats::zoning`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZoneLayer {
    /// Name (default `zone<i>`).
    pub name: Option<String>,
    /// Smallest particle diameter in the zone, mm (below grading.d0).
    pub d0: Option<f64>,
    /// `[lo, hi]` along x, mm.
    pub x: Option<[f64; 2]>,
    /// `[lo, hi]` along y, mm.
    pub y: Option<[f64; 2]>,
    /// `[lo, hi]` along z, mm.
    pub z: Option<[f64; 2]>,
}

/// One configuration layer (a TOML file or the command-line overrides).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigLayer {
    /// `[specimen]`.
    #[serde(default)]
    pub specimen: SpecimenLayer,
    /// `[mix]`.
    #[serde(default)]
    pub mix: MixLayer,
    /// `[grading]`.
    #[serde(default)]
    pub grading: GradingLayer,
    /// `[placement]`.
    #[serde(default)]
    pub placement: PlacementLayer,
    /// `[[zone]]` tables (a later layer's list replaces an earlier one's).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub zone: Vec<ZoneLayer>,
}

/// Placement parameters after defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacementConfig {
    /// Scheme.
    pub scheme: Scheme,
    /// Gap factor δ_s (default 0.1).
    pub gap_factor: f64,
    /// Surface node spacing in units of d0 (default 1.0).
    pub surface_spacing: f64,
    /// Diameter a surface node counts with in the gap rule, units of d0 (default 1.1).
    pub surface_node_diameter: f64,
    /// Consecutive failed positions before a particle jams (default 1 000 000).
    pub max_attempts: u64,
    /// IRPP sampler (default voxel).
    pub sampler: Sampler,
    /// Run seed (default 1).
    pub seed: u64,
}

/// The fully resolved and checked configuration of a run (stored as the artifact's
/// parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Resolved {
    /// Specimen.
    pub specimen: Specimen,
    /// Mix design.
    pub mix: MixDesign,
    /// Grading.
    pub grading: Fuller,
    /// Placement.
    pub placement: PlacementConfig,
    /// Zones of finer particles (`None`: one d0 everywhere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub zoning: Option<Zoning>,
}

impl Resolved {
    /// Surface node spacing h, mm.
    pub fn surface_spacing_mm(&self) -> f64 {
        self.placement.surface_spacing * self.grading.d0
    }

    /// Radius a surface node counts with in the gap rule, mm.
    pub fn surface_node_radius_mm(&self) -> f64 {
        0.5 * self.placement.surface_node_diameter * self.grading.d0
    }

    /// The gap-rule radius of each surface node at `positions` (that of the local d0), mm.
    pub fn surface_node_radii(&self, positions: &[[f64; 3]]) -> Vec<f64> {
        positions
            .iter()
            .map(|&x| 0.5 * self.placement.surface_node_diameter * self.d0_at(x))
            .collect()
    }

    /// The local d0 at `x`: the zoning's `d_min`, or the grading's d0, mm.
    pub fn d0_at(&self, x: [f64; 3]) -> f64 {
        match &self.zoning {
            Some(z) => z.d_min(x),
            None => self.grading.d0,
        }
    }

    /// The Fuller curve of the finest d0 (the grading itself without zones): the curve a
    /// zoned specimen's sizes are drawn from before thinning.
    pub fn finest_grading(&self) -> Fuller {
        Fuller {
            d0: self.finest_d0(),
            ..self.grading
        }
    }

    /// The finest d0 anywhere in the specimen, mm.
    pub fn finest_d0(&self) -> f64 {
        self.zoning
            .as_ref()
            .map_or(self.grading.d0, Zoning::finest_d0)
    }
}

/// Reads one TOML layer. Errors name the file and the line.
pub fn load_layer(path: &Path) -> Result<ConfigLayer, PlaceError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        input(format!(
            "{}: cannot read the config file: {e}; check the path",
            path.display()
        ))
    })?;
    parse_layer(&text, &path.display().to_string())
}

/// Parses one TOML layer; `name` is used in error messages.
pub fn parse_layer(text: &str, name: &str) -> Result<ConfigLayer, PlaceError> {
    toml::from_str::<ConfigLayer>(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let msg = e.message().replace('\n', " ");
        match line {
            Some(l) => input(format!(
                "{name}: line {l}: {msg}; see docs/place.md for the configuration keys"
            )),
            None => input(format!(
                "{name}: {msg}; see docs/place.md for the configuration keys"
            )),
        }
    })
}

fn or<T: Clone>(later: &Option<T>, earlier: &Option<T>) -> Option<T> {
    later.clone().or_else(|| earlier.clone())
}

impl ConfigLayer {
    /// This layer with `later` on top.
    pub fn merged(&self, later: &ConfigLayer) -> ConfigLayer {
        let (a, b) = (&self.specimen, &later.specimen);
        let specimen = if b.shape.is_some() {
            b.clone()
        } else {
            SpecimenLayer {
                shape: a.shape,
                edge: or(&b.edge, &a.edge),
                lx: or(&b.lx, &a.lx),
                ly: or(&b.ly, &a.ly),
                lz: or(&b.lz, &a.lz),
                diameter: or(&b.diameter, &a.diameter),
                height: or(&b.height, &a.height),
            }
        };
        let (a, b) = (&self.mix, &later.mix);
        let mix = MixLayer {
            route: or(&b.route, &a.route),
            cement: or(&b.cement, &a.cement),
            water_cement: or(&b.water_cement, &a.water_cement),
            aggregate_cement: or(&b.aggregate_cement, &a.aggregate_cement),
            cement_density: or(&b.cement_density, &a.cement_density),
            water_density: or(&b.water_density, &a.water_density),
            aggregate_density: or(&b.aggregate_density, &a.aggregate_density),
            air: or(&b.air, &a.air),
            aggregate_fraction: or(&b.aggregate_fraction, &a.aggregate_fraction),
        };
        let (a, b) = (&self.grading, &later.grading);
        let grading = GradingLayer {
            fuller_n: or(&b.fuller_n, &a.fuller_n),
            d0: or(&b.d0, &a.d0),
            da: or(&b.da, &a.da),
        };
        let (a, b) = (&self.placement, &later.placement);
        let placement = PlacementLayer {
            scheme: or(&b.scheme, &a.scheme),
            gap_factor: or(&b.gap_factor, &a.gap_factor),
            surface_spacing: or(&b.surface_spacing, &a.surface_spacing),
            surface_node_diameter: or(&b.surface_node_diameter, &a.surface_node_diameter),
            max_attempts: or(&b.max_attempts, &a.max_attempts),
            sampler: or(&b.sampler, &a.sampler),
            seed: or(&b.seed, &a.seed),
            zone_transition: or(&b.zone_transition, &a.zone_transition),
        };
        let zone = if later.zone.is_empty() {
            self.zone.clone()
        } else {
            later.zone.clone()
        };
        ConfigLayer {
            specimen,
            mix,
            grading,
            placement,
            zone,
        }
    }

    /// The specimen of this layer (shape and dimensions must be complete).
    pub fn specimen(&self) -> Result<Specimen, PlaceError> {
        let s = &self.specimen;
        let Some(shape) = s.shape else {
            return Err(input(
                "no specimen: give a specimen config (e.g. pipelines/configs/specimens/cube150.toml) \
                 or set specimen.shape and its sizes (shape = \"cube\", edge = 150)",
            ));
        };
        let need = |name: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                input(format!(
                    "specimen.{name} is missing for shape {}; set it in the config or with --{name}",
                    shape_name(shape)
                ))
            })
        };
        let unused: Vec<&str> = [
            ("edge", s.edge, shape == Shape::Cube),
            ("lx", s.lx, shape == Shape::Prism),
            ("ly", s.ly, shape == Shape::Prism),
            ("lz", s.lz, shape == Shape::Prism),
            ("diameter", s.diameter, shape == Shape::Cylinder),
            ("height", s.height, shape == Shape::Cylinder),
        ]
        .into_iter()
        .filter(|(_, v, used)| v.is_some() && !used)
        .map(|(n, _, _)| n)
        .collect();
        if !unused.is_empty() {
            return Err(input(format!(
                "specimen.{} is set but shape {} does not use it ({}); remove it",
                unused.join(", specimen."),
                shape_name(shape),
                match shape {
                    Shape::Cube => "a cube takes edge",
                    Shape::Prism => "a prism takes lx, ly, lz",
                    Shape::Cylinder => "a cylinder takes diameter and height",
                }
            )));
        }
        let spec = match shape {
            Shape::Cube => Specimen::Cube {
                edge: need("edge", s.edge)?,
            },
            Shape::Prism => Specimen::Prism {
                lx: need("lx", s.lx)?,
                ly: need("ly", s.ly)?,
                lz: need("lz", s.lz)?,
            },
            Shape::Cylinder => Specimen::Cylinder {
                diameter: need("diameter", s.diameter)?,
                height: need("height", s.height)?,
            },
        };
        geometry::from_specimen(&spec).map_err(input)?;
        Ok(spec)
    }

    /// The mix design with defaults for the keys not set.
    pub fn mix(&self) -> MixDesign {
        let d = MixDesign::default();
        let m = &self.mix;
        MixDesign {
            route: m.route.unwrap_or(d.route),
            cement: m.cement.unwrap_or(d.cement),
            water_cement: m.water_cement.unwrap_or(d.water_cement),
            aggregate_cement: m.aggregate_cement.unwrap_or(d.aggregate_cement),
            cement_density: m.cement_density.unwrap_or(d.cement_density),
            water_density: m.water_density.unwrap_or(d.water_density),
            aggregate_density: m.aggregate_density.unwrap_or(d.aggregate_density),
            air: m.air.unwrap_or(d.air),
            aggregate_fraction: m.aggregate_fraction,
        }
    }

    /// The grading with defaults, checked.
    pub fn grading(&self) -> Result<Fuller, PlaceError> {
        let g = &self.grading;
        Fuller::new(
            g.fuller_n.unwrap_or(0.5),
            g.d0.unwrap_or(4.0),
            g.da.unwrap_or(18.0),
        )
        .map_err(input)
    }

    /// The placement parameters with defaults, checked.
    pub fn placement(&self) -> Result<PlacementConfig, PlaceError> {
        let p = &self.placement;
        let c = PlacementConfig {
            scheme: p.scheme.unwrap_or_default(),
            gap_factor: p.gap_factor.unwrap_or(0.1),
            surface_spacing: p.surface_spacing.unwrap_or(1.0),
            surface_node_diameter: p.surface_node_diameter.unwrap_or(1.1),
            max_attempts: p.max_attempts.unwrap_or(1_000_000),
            sampler: p.sampler.unwrap_or_default(),
            seed: p.seed.unwrap_or(1),
        };
        if !(c.gap_factor.is_finite() && (0.0..1.0).contains(&c.gap_factor)) {
            return Err(input(format!(
                "placement.gap_factor = {} must lie in [0, 1) (the seed uses 0.1)",
                c.gap_factor
            )));
        }
        if !(c.surface_spacing.is_finite()
            && c.surface_spacing >= 0.25
            && c.surface_spacing <= 10.0)
        {
            return Err(input(format!(
                "placement.surface_spacing = {} (in units of d0) must lie in [0.25, 10] (default 1); \
                 fix it or --surface-spacing",
                c.surface_spacing
            )));
        }
        if !(c.surface_node_diameter.is_finite() && (0.0..=10.0).contains(&c.surface_node_diameter))
        {
            return Err(input(format!(
                "placement.surface_node_diameter = {} (in units of d0) must lie in [0, 10] (default 1.1)",
                c.surface_node_diameter
            )));
        }
        if c.max_attempts == 0 {
            return Err(input(
                "placement.max_attempts must be at least 1 (default 1000000)",
            ));
        }
        Ok(c)
    }

    /// Resolves and checks everything (including that the specimen can hold a particle of
    /// d_a and that the particle count is sane).
    pub fn resolve(&self) -> Result<Resolved, PlaceError> {
        let specimen = self.specimen()?;
        let mix = self.mix();
        let mix_report = mix.evaluate().map_err(input)?;
        let grading = self.grading()?;
        let placement = self.placement()?;
        let g = geometry::from_specimen(&specimen).map_err(input)?;
        let fit = (1.0 + placement.gap_factor) * grading.da;
        if g.inscribed_diameter() < fit {
            return Err(input(format!(
                "specimen {} is smaller than the largest aggregate: its smallest dimension {} mm must \
                 be at least (1 + δ_s)·d_a = {fit} mm; lower --da or enlarge the specimen",
                g.describe(),
                g.inscribed_diameter()
            )));
        }
        let zoning = self.zoning(&grading, g.as_ref())?;
        // the particle count is bounded by that of the specimen at its finest d0 (zones are
        // finer than grading.d0 and positive, so the curve stays valid)
        let finest = Fuller {
            d0: zoning.as_ref().map_or(grading.d0, Zoning::finest_d0),
            ..grading
        };
        let target = g.volume() * mix_report.aggregate_fraction * finest.simulated_share();
        let n = target / finest.mean_particle_volume();
        if n > 5.0e7 {
            return Err(input(format!(
                "about {n:.2e} particles for d0 = {} mm in {}: too many (limit 5e7); raise grading.d0",
                grading.d0,
                g.describe()
            )));
        }
        Ok(Resolved {
            specimen,
            mix,
            grading,
            placement,
            zoning,
        })
    }

    /// The `[[zone]]` tables as a checked zoning (`None` without zones). Each zone must meet
    /// the specimen.
    fn zoning(&self, grading: &Fuller, g: &dyn Geometry) -> Result<Option<Zoning>, PlaceError> {
        if self.zone.is_empty() {
            if let Some(w) = self.placement.zone_transition {
                return Err(input(format!(
                    "placement.zone_transition = {w} mm is set but no [[zone]] is declared; remove it or add a zone"
                )));
            }
            return Ok(None);
        }
        let zones = self
            .zone
            .iter()
            .enumerate()
            .map(|(i, z)| {
                let name = z.name.clone().unwrap_or_else(|| format!("zone{i}"));
                let d0 = z.d0.ok_or_else(|| {
                    input(format!(
                        "zone[{i}] '{name}': d0 is missing; give the zone's smallest particle size in mm (e.g. d0 = 4)"
                    ))
                })?;
                Ok(Zone {
                    name,
                    d0,
                    ranges: [z.x, z.y, z.z],
                })
            })
            .collect::<Result<Vec<_>, PlaceError>>()?;
        let zoning = Zoning {
            d0_elsewhere: grading.d0,
            transition: self.placement.zone_transition.unwrap_or(2.0 * grading.da),
            zones,
        };
        zoning.validate().map_err(input)?;
        let bbox = g.bbox();
        for (i, z) in zoning.zones.iter().enumerate() {
            if z.distance_to_box([0.0; 3], bbox) > 0.0 {
                return Err(input(format!(
                    "zone[{i}] '{}' lies outside the specimen's box [0, {}] × [0, {}] × [0, {}] mm; fix its x, y, z ranges",
                    z.name, bbox[0], bbox[1], bbox[2]
                )));
            }
        }
        Ok(Some(zoning))
    }
}

fn shape_name(s: Shape) -> &'static str {
    match s {
        Shape::Cube => "cube",
        Shape::Prism => "prism",
        Shape::Cylinder => "cylinder",
    }
}

/// Merges `layers` in order and resolves them.
impl ConfigLayer {
    /// Whether this layer sets `key` (`section.name`, e.g. `grading.d0`).
    pub fn sets(&self, key: &str) -> bool {
        let Some((section, name)) = key.split_once('.') else {
            return false;
        };
        serde_json::to_value(self).is_ok_and(|v| {
            v.get(section)
                .and_then(|t| t.get(name))
                .is_some_and(|x| !x.is_null())
        })
    }
}

/// The config keys a resolve error names (`grading.d0 = 4 mm must be below grading.da`).
pub fn keys_in(message: &str) -> Vec<&str> {
    message
        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.'))
        .map(|w| w.trim_end_matches('.'))
        .filter(|w| {
            w.split_once('.')
                .is_some_and(|(a, b)| SECTIONS.contains(&a) && !b.is_empty() && !b.contains('.'))
        })
        .collect()
}

/// The tables of a config layer.
const SECTIONS: [&str; 4] = ["specimen", "mix", "grading", "placement"];

pub fn resolve_layers(layers: &[ConfigLayer]) -> Result<Resolved, PlaceError> {
    layers
        .iter()
        .fold(ConfigLayer::default(), |acc, l| acc.merged(l))
        .resolve()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer(text: &str) -> ConfigLayer {
        parse_layer(text, "t.toml").unwrap()
    }

    #[test]
    fn defaults_are_the_seed() {
        let r = resolve_layers(&[layer("[specimen]\nshape = \"cube\"\nedge = 150.0\n")]).unwrap();
        assert_eq!(r.specimen, Specimen::Cube { edge: 150.0 });
        assert_eq!((r.grading.n, r.grading.d0, r.grading.da), (0.5, 4.0, 18.0));
        assert_eq!(r.mix, MixDesign::default());
        assert_eq!(r.placement.gap_factor, 0.1);
        assert_eq!(r.placement.scheme, Scheme::Irpp);
    }

    #[test]
    fn later_layers_win_and_shape_replaces_the_specimen() {
        let a = layer("[specimen]\nshape = \"cube\"\nedge = 150.0\n[grading]\nd0 = 8.0\n");
        let b = layer("[specimen]\nshape = \"cylinder\"\ndiameter = 150.0\nheight = 300.0\n");
        let c = layer("[grading]\nd0 = 6.0\n[placement]\nscheme = \"pggf\"\n");
        let r = resolve_layers(&[a.clone(), b, c]).unwrap();
        assert_eq!(
            r.specimen,
            Specimen::Cylinder {
                diameter: 150.0,
                height: 300.0
            }
        );
        assert_eq!(r.grading.d0, 6.0);
        assert_eq!(r.placement.scheme, Scheme::Pggf);
        // dimension override without a shape keeps the earlier shape
        let d = layer("[specimen]\nedge = 100.0\n");
        assert_eq!(
            resolve_layers(&[a, d]).unwrap().specimen,
            Specimen::Cube { edge: 100.0 }
        );
    }

    #[test]
    fn errors_name_the_key_and_the_line() {
        let e = parse_layer("[grading]\nd0 = 4.0\nsize = 3\n", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("g.toml: line 3") && e.contains("size"), "{e}");
        let e = resolve_layers(&[layer("[grading]\nd0 = 4.0\n")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no specimen"), "{e}");
        let e = resolve_layers(&[layer("[specimen]\nshape = \"cube\"\nedge = 10.0\n")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("smaller than the largest aggregate"), "{e}");
        let e = resolve_layers(&[layer("[specimen]\nshape = \"cylinder\"\nedge = 10.0\n")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not use"), "{e}");
        let e = resolve_layers(&[layer(
            "[specimen]\nshape = \"cube\"\nedge = 100.0\n[grading]\nd0 = 20.0\n",
        )])
        .unwrap_err()
        .to_string();
        assert!(e.contains("grading.d0"), "{e}");
        let e = resolve_layers(&[layer(
            "[specimen]\nshape = \"cube\"\nedge = 100.0\n[mix]\nroute = \"direct\"\naggregate_fraction = 1.5\n",
        )])
        .unwrap_err()
        .to_string();
        assert!(e.contains("outside (0, 1)"), "{e}");
        assert!(!e.contains('\n'));
    }
}
