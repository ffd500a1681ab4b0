//! `ldpm-run --pilot`'s report (`pilot.json` in its run directory) and the fine zones it
//! proposes, written as a `place` config layer (`zones.toml`): the one home of both files'
//! contents, for the writer and for any reader.

use serde::{Deserialize, Serialize};

/// The report's file name in the pilot's run directory.
pub const REPORT: &str = "pilot.json";
/// The proposed zones' file name: a `place` config layer (put it after the mix config).
pub const ZONES: &str = "zones.toml";

/// What the pilot found: the elastic pass, the stress-to-strength map at the expected peak
/// load, and the zones proposed from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PilotReport {
    /// The tessellation of the pass (as given).
    pub tessellation: String,
    /// The expected peak load the pass ran to (the loading body's reaction), N.
    pub expected_peak_n: f64,
    /// The `summary.json` it was read from (`None`: given as a load).
    #[serde(default)]
    pub expected_peak_from: Option<String>,
    /// The load at the end of the pass, N (at least `expected_peak_n`).
    pub load_reached_n: f64,
    /// Steps of the pass.
    pub steps: u64,
    /// Facets of the pass's model.
    pub facets: usize,
    /// d_0 of the pass's model, mm (the coarse d_0 of the proposal).
    pub model_d0_mm: f64,
    /// d_0 of the proposed fine zones, mm.
    pub fine_d0_mm: f64,
    /// Largest particle of the model, mm.
    pub da_mm: f64,
    /// Facets at or above this ratio of their strength at the expected peak load mark the
    /// fine zone.
    pub threshold: f64,
    /// The margin of fine particles added around each marked region, mm (default 0: `place`'s
    /// transition band, 2 d_a by default, runs the full law around the zones).
    pub pad_mm: f64,
    /// Facets at or above the threshold.
    pub facets_above: usize,
    /// The largest ratio at the expected peak load.
    pub max_ratio: f64,
    /// Where it is (facet centroid), mm.
    pub max_position: [f64; 3],
    /// The load at which the first facet reaches its strength, N: the load reached over the
    /// largest ratio, which holds while the response is linear and the most stressed facet
    /// is in tension or shear (the ratio is then proportional to the stress).
    pub first_facet_at_strength_n: f64,
    /// The proposed fine zones (none where no zoning pays or none is needed).
    pub zones: Vec<PilotZone>,
    /// Their volume over the specimen's bounding box.
    pub fine_share: f64,
    /// Above this share the pilot proposes the fine model everywhere.
    pub max_share: f64,
    /// The proposal in one sentence.
    pub verdict: String,
}

impl super::Report for PilotReport {
    const VERSION: u32 = 1;
}

/// One proposed fine zone: a box in specimen coordinates (an axis the zone spans whole is
/// left out, as in a `place` `[[zone]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PilotZone {
    /// Name (`pilot1`, `pilot2`, … in order of their lower x, y, z).
    pub name: String,
    /// `[lo, hi]` along x, mm (`None`: the whole specimen along x).
    pub x: Option<[f64; 2]>,
    /// Along y.
    pub y: Option<[f64; 2]>,
    /// Along z.
    pub z: Option<[f64; 2]>,
    /// Marked facets inside.
    pub facets_above: usize,
    /// Their largest ratio.
    pub max_ratio: f64,
}

impl PilotReport {
    /// The proposal as a `place` config layer: `[grading] d0` the pass's (coarse) d_0 and one
    /// `[[zone]]` per proposed zone; with no zone, only comments that say why.
    pub fn zones_toml(&self) -> String {
        let mut s = format!(
            "# Fine zones proposed by ldpm-run --pilot on {} (docs/ldpm-run.md \"Pilot\"):\n\
             # facets at or above {} of their strength in an elastic pass to {:.6e} N, padded by\n\
             # {} mm (and place's transition band). Use after the mix config:\n\
             # place --config SPECIMEN --config MIX --config {ZONES}\n\
             # {}\n",
            self.tessellation, self.threshold, self.expected_peak_n, self.pad_mm, self.verdict
        );
        if self.zones.is_empty() {
            return s;
        }
        s += &format!("\n[grading]\nd0 = {:?}\n", self.model_d0_mm);
        for z in &self.zones {
            s += &format!(
                "\n# {} marked facets, largest ratio {:.3}\n[[zone]]\nname = \"{}\"\nd0 = {:?}\n",
                z.facets_above, z.max_ratio, z.name, self.fine_d0_mm
            );
            for (axis, r) in [("x", z.x), ("y", z.y), ("z", z.z)] {
                if let Some([lo, hi]) = r {
                    s += &format!("{axis} = [{lo:?}, {hi:?}]\n");
                }
            }
        }
        s
    }
}
