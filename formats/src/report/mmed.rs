//! `mmed`'s reports (`mmed measure --json`, `-o`): one measurement ([`MmedReport`] with its
//! circles, [`MmedReportFile`]) or pooled slices ([`PooledReport`]), and the parameters and
//! counts they record. Written by `mmed`, read by `mcstats-accuracy` through the same types.

use serde::{Deserialize, Serialize};

/// The file `mmed measure -o` writes for one slice: the report and its circles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MmedReportFile {
    /// The measurement.
    #[serde(flatten)]
    pub report: MmedReport,
    /// The circles.
    pub circles: Vec<CircleRecord>,
}

impl super::Report for MmedReportFile {
    const VERSION: u32 = 1;
}

impl super::Report for PooledReport {
    const VERSION: u32 = 1;
}

/// Which class of the threshold is foreground (the blobs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Values above the threshold (default).
    #[default]
    High,
    /// Values at or below the threshold.
    Low,
}

impl std::str::FromStr for Phase {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "high" => Ok(Phase::High),
            "low" => Ok(Phase::Low),
            _ => Err(format!("unknown phase '{s}': use high or low")),
        }
    }
}

/// The threshold found, for the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Threshold {
    /// How it was computed (human-readable).
    pub method: String,
    /// Histogram bins.
    pub bins: usize,
    /// The last bin of the low class (k*).
    pub split_bin: usize,
    /// The threshold in value units: the upper edge of bin k* (for 8-bit images the level
    /// k* itself; pixels `> level` are high).
    pub value: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// The foreground class.
    pub phase: Phase,
    /// Fraction of pixels in the foreground.
    pub foreground_fraction: f64,
}

/// Pixel connectivity of the foreground.
///
/// The default is 4: Otsu's threshold of a symmetric field sits near the median, so about
/// half the pixels are foreground, above the site-percolation threshold of the 8-connected
/// square lattice (0.407) but below that of the 4-connected one (0.593). With 8-connectivity
/// the blobs of rough fields merge through single diagonal contacts into one spanning
/// cluster; 4-connectivity keeps them apart, as the blobs of the seed's Figure 3a, which
/// touch only at corners, are separate circles there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Connectivity {
    /// Edge neighbours only (N, S, E, W); the default.
    #[default]
    #[serde(rename = "4")]
    Four,
    /// Edge and corner neighbours.
    #[serde(rename = "8")]
    Eight,
}

impl std::str::FromStr for Connectivity {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "4" => Ok(Connectivity::Four),
            "8" => Ok(Connectivity::Eight),
            _ => Err(format!("connectivity must be 4 or 8, not '{s}'")),
        }
    }
}

/// A fitted circle, pixel units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Circle {
    /// Centre `[x, y]`.
    pub center: [f64; 2],
    /// Radius.
    pub radius: f64,
}

/// The fit to use, as chosen on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FitMethod {
    /// [`AreaFit`].
    #[default]
    Area,
    /// [`KasaFit`].
    Kasa,
    /// [`TaubinFit`] (`lsq` on the command line).
    Taubin,
}

impl std::str::FromStr for FitMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "area" => Ok(FitMethod::Area),
            "kasa" => Ok(FitMethod::Kasa),
            "lsq" | "taubin" => Ok(FitMethod::Taubin),
            _ => Err(format!(
                "unknown fit '{s}': use area, lsq (= taubin) or kasa"
            )),
        }
    }
}

/// Default response threshold: a fifth of a disk's response ([`DISK_RESPONSE`]), 0.0167.
/// Why: on pixel disks of radius 4–40 px the disk's own response is 0.073–0.084 and the
/// largest spurious response (the staircase of a digitised rim, at σ ≈ 2) is 0.0094
/// (docs/mmed.md); the threshold lies between them with a margin of 1.8 above the rim.
pub const DEFAULT_THRESHOLD: f64 = 0.2 * DISK_RESPONSE;

/// The det response at the centre of a 0/1 disk at its best scale in the continuum limit:
/// D_yy = (disk in the column − 3 · disk in the middle lobe)/9l² at l = r (the middle lobe
/// a 2r × r rectangle inside the disk) is −(πr² − 3·(area of the disk's band |y| < r/2))/9r²
/// = −1/(2√3), so det = D_yy² = 1/12.
pub const DISK_RESPONSE: f64 = 1.0 / 12.0;

/// Detector parameters. `None` values are resolved from the image size by
/// [`SurfParams::resolve`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SurfParams {
    /// Octaves; `None` (auto): enough for the largest inner scale's radius to reach a
    /// quarter of the image's longer side.
    pub octaves: Option<usize>,
    /// Layers per octave (≥ 3; the inner `scales − 2` are searched). Default 4 (SURF).
    pub scales: usize,
    /// Side of the first filter, px (9, 15, 21, …: 3 × an odd lobe); `None` (auto):
    /// `3 (1 + 2 round(n/512))` with n the longer side (9 up to 767 px, 15 at 1024, 27 at
    /// 2048), so the ladder of scales is the same fraction of the image at every
    /// resolution, as `--min-area auto` is.
    pub initial: Option<usize>,
    /// Sampling step of the first octave, px; `None` (auto): `max(1, round(n/512))`.
    pub sample: Option<usize>,
    /// Response threshold on the area-normalised det of a 0/1 image (resolution
    /// independent). Default [`DEFAULT_THRESHOLD`].
    pub threshold: f64,
    /// Integer magnification of the mask before detection (each pixel becomes u × u);
    /// `None` (auto): `round(512/n)` clamped to 1..=[`MAX_AUTO_UPSAMPLE`]. Why: the
    /// smallest inner filter sees blobs of radius 4.5 px and more, 1/114 of a 512 px image
    /// but 1/57 of a 256 px one; doubling a 256 px image (as SIFT doubles its input, Lowe
    /// 2004) keeps the smallest detectable blob the same fraction of the image.
    /// Replicating pixels of a 0/1 image is exact (its box sums are the continuous ones),
    /// but it cannot add detail: beyond ×2 the filters find the corners of the magnified
    /// pixels (on a 64 px disk image ×8 found 24 such "blobs" of radius 0.6 px), so the
    /// automatic value stops at 2 and images under 256 px lose their smallest blobs.
    pub upsample: Option<usize>,
}

/// Parameters with every automatic value resolved for one image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ResolvedSurf {
    /// Octaves.
    pub octaves: usize,
    /// Layers per octave.
    pub scales: usize,
    /// First filter side, px.
    pub initial: usize,
    /// First octave's sampling step, px (of the magnified image).
    pub sample: usize,
    /// Magnification of the mask.
    pub upsample: usize,
}

/// What the detector did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SurfCounts {
    /// Scale-space maxima above the threshold.
    pub maxima: usize,
    /// Kept at their sample: the interpolation was singular or did not settle within
    /// [`MAX_MOVES`] moves (the refinement then starts from the sample).
    pub unsettled: usize,
    /// Dropped: a dark blob (positive trace: the background between foreground blobs).
    pub background: usize,
    /// Dropped: the same blob found in two octaves.
    pub duplicates: usize,
    /// Blobs kept.
    pub kept: usize,
}

impl Default for SurfParams {
    fn default() -> Self {
        Self {
            octaves: None,
            scales: 4,
            initial: None,
            sample: None,
            threshold: DEFAULT_THRESHOLD,
            upsample: None,
        }
    }
}

/// How the image boundary is treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// The seed's method (default): blobs that touch the image boundary are cut by it and
    /// removed.
    #[default]
    Remove,
    /// For periodic fields (rfgen's are): the image is a torus, blobs cut by the edge are
    /// joined with their other part, blobs that wind around the torus are removed, and
    /// distances are minimum-image distances (a blob's own image one period away counts as
    /// a neighbour, so one blob suffices).
    Periodic,
}

impl std::str::FromStr for Boundary {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "remove" => Ok(Boundary::Remove),
            "periodic" => Ok(Boundary::Periodic),
            _ => Err(format!("unknown boundary '{s}': use remove or periodic")),
        }
    }
}

/// How circles are found in the binarised image once the boundary and small components are
/// removed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Detector {
    /// One circle per remaining connected component ([`FitMethod`]).
    #[default]
    Components,
    /// The seed's: SURF's Fast-Hessian blob detector on the remaining foreground
    /// ([`crate::surf`]); a component can hold several blobs.
    Surf,
}

impl Detector {
    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Detector::Components => "components",
            Detector::Surf => "surf",
        }
    }
}

impl std::str::FromStr for Detector {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "components" => Ok(Detector::Components),
            "surf" => Ok(Detector::Surf),
            _ => Err(format!("unknown detector '{s}': use surf or components")),
        }
    }
}

/// Parameters of a measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MmedParams {
    /// Which side of the threshold is foreground. Default `high`.
    pub phase: Phase,
    /// Foreground connectivity. Default 4 (see [`Connectivity`]).
    pub connectivity: Connectivity,
    /// Image boundary treatment. Default `remove` (the seed's method).
    pub boundary: Boundary,
    /// Components smaller than this many pixels are removed; `None` (default) is
    /// [`auto_min_area`] of the image.
    pub min_area: Option<usize>,
    /// Circle detector. Default `components`.
    pub detector: Detector,
    /// SURF parameters (`detector = surf`).
    pub surf: SurfParams,
    /// Circle fit of the components detector. Default `area`.
    pub fit: FitMethod,
    /// Histogram bins of the float Otsu threshold (8-bit images always use their 256
    /// levels). Default 256.
    pub bins: usize,
    /// Side of the specimen, mm, to convert the RAL to an absolute length. Default none.
    pub size_mm: Option<f64>,
}

impl Default for MmedParams {
    fn default() -> Self {
        Self {
            phase: Phase::High,
            connectivity: Connectivity::Four,
            boundary: Boundary::Remove,
            min_area: None,
            detector: Detector::Components,
            surf: SurfParams::default(),
            fit: FitMethod::Area,
            bins: 256,
            size_mm: None,
        }
    }
}

/// Component counts through the filters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct MmedCounts {
    /// Components of the binarised image.
    pub total: usize,
    /// Removed: touching the image boundary (`remove`).
    pub touching_boundary: usize,
    /// Removed: winding around the torus (`periodic`).
    pub wrapping: usize,
    /// Left after the boundary filter.
    pub after_boundary: usize,
    /// Removed: smaller than `min_area` (among those not touching the boundary).
    pub small: usize,
    /// Left after the area filter.
    pub after_min_area: usize,
    /// Removed: no circle could be fitted (least-squares fits on degenerate outlines;
    /// components detector).
    pub fit_failed: usize,
    /// Circles measured.
    pub kept: usize,
}

/// Summary statistics of a set of distances, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DistanceStats {
    /// Number of distances.
    pub count: usize,
    /// Mean (this is the MMED).
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Sample standard deviation (divides by n − 1; 0 for one value).
    pub std: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

impl DistanceStats {
    /// Statistics of `d` (summed in the given order).
    pub fn of(d: &[f64]) -> Self {
        if d.is_empty() {
            return Self::default();
        }
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let var = if d.len() > 1 {
            d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        let mut s = d.to_vec();
        s.sort_by(f64::total_cmp);
        let m = s.len() / 2;
        let median = if s.len() % 2 == 1 {
            s[m]
        } else {
            0.5 * (s[m - 1] + s[m])
        };
        Self {
            count: d.len(),
            mean,
            median,
            std: var.sqrt(),
            min: s[0],
            max: s[s.len() - 1],
        }
    }
}

/// One measured circle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CircleRecord {
    /// Component label in the labelled image (SURF: the component under the centre, 0 if
    /// the centre falls on background).
    pub label: u32,
    /// Component area, pixels (SURF: of that component, 0 on background).
    pub area: usize,
    /// The fitted circle, pixels.
    pub circle: Circle,
    /// Index (in the circle list) of the nearest other circle.
    pub nn: usize,
    /// Distance to it, pixels.
    pub nn_distance: f64,
    /// Period shift of the neighbour's image (`periodic`; `[0, 0]` otherwise).
    pub nn_image: [i32; 2],
    /// SURF: the det response of the blob.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<f64>,
    /// SURF: the blob's scale σ, pixels (radius = 2.5 σ − ½).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
}

/// Wall time of the stages, milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MmedTimings {
    /// Otsu threshold and mask.
    pub threshold: f64,
    /// Connected components.
    pub label: f64,
    /// Boundary and area filters.
    pub filter: f64,
    /// Circle fits, or the SURF detection.
    pub fit: f64,
    /// Delaunay nearest neighbours.
    pub nn: f64,
    /// Everything.
    pub total: f64,
}

/// The report of one measurement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MmedReport {
    /// What was measured.
    pub source: String,
    /// Pixels along x.
    pub width: usize,
    /// Pixels along y.
    pub height: usize,
    /// The length the RAL is relative to, pixels.
    pub side_px: usize,
    /// The parameters.
    pub params: MmedParams,
    /// The `min_area` applied, pixels (resolved when automatic).
    pub min_area_px: usize,
    /// The detector used.
    pub detector: String,
    /// The circle fit used (components detector; `"none"` with SURF).
    pub fit: String,
    /// SURF: the resolved parameters and what the detector did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surf: Option<SurfReport>,
    /// The threshold.
    pub threshold: Threshold,
    /// Component counts.
    pub components: MmedCounts,
    /// Nearest-neighbour distances, pixels.
    pub nn_px: DistanceStats,
    /// MMED, pixels (= `nn_px.mean`).
    pub mmed_px: f64,
    /// Relative autocorrelation length: MMED / side.
    pub ral: f64,
    /// MMED in mm (RAL × size) when a size was given.
    pub length_mm: Option<f64>,
    /// Mean fitted radius, pixels.
    pub mean_radius_px: f64,
    /// Stage timings.
    pub timings_ms: MmedTimings,
}

/// The SURF part of a report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SurfReport {
    /// Parameters with the automatic ones resolved for this image.
    pub resolved: ResolvedSurf,
    /// The response threshold.
    pub threshold: f64,
    /// What the detector did.
    pub counts: SurfCounts,
}

/// The pooled result of many slices (`--slices AXIS`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PooledReport {
    /// What was measured.
    pub source: String,
    /// Slices measured.
    pub slices: usize,
    /// Slices skipped because fewer than 2 circles survived.
    pub skipped: usize,
    /// All nearest-neighbour distances of all measured slices (each slice's neighbours
    /// found within the slice), pixels.
    pub nn_px: DistanceStats,
    /// Pooled MMED, pixels.
    pub mmed_px: f64,
    /// Pooled RAL.
    pub ral: f64,
    /// Mean and sample standard deviation of the per-slice RALs.
    pub ral_per_slice_mean: f64,
    /// Sample standard deviation of the per-slice RALs.
    pub ral_per_slice_std: f64,
    /// Pooled MMED in mm, when a size was given.
    pub length_mm: Option<f64>,
    /// Circles in all slices.
    pub circles: usize,
    /// Per slice: plane index and its report (`None` when skipped).
    pub per_slice: Vec<SliceResult>,
}

/// One slice of a pooled measurement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SliceResult {
    /// Plane index along the axis.
    pub plane: usize,
    /// Its RAL, when measured.
    pub ral: Option<f64>,
    /// Circles measured.
    pub circles: usize,
    /// Why it was skipped.
    pub skipped: Option<String>,
}
