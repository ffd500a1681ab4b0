//! `rfgen`'s reports about fields and artifacts: `rfgen info --json` ([`ArtifactInfo`]) and
//! `rfgen spectrum --json` ([`SpectrumReport`]).

use serde::{Deserialize, Serialize};

/// Header, provenance and (for a field) statistics of one ldpmkit artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArtifactInfo {
    /// The file.
    pub path: String,
    /// Artifact kind (`field`, `particles`, `tessellation`, `checkpoint`).
    pub kind: String,
    /// The artifact's format version (its header's; `format_version` is this report's).
    pub artifact_version: u32,
    /// Payload length, bytes.
    pub payload_bytes: u64,
    /// Payload checksum (xxh3-64, hex).
    pub checksum: String,
    /// The tool that wrote it.
    pub producer: String,
    /// Its version.
    pub producer_version: String,
    /// The run seed, if any.
    pub seed: Option<u64>,
    /// The producer's parameters (its JSON, or the text when it is not JSON).
    pub params: serde_json::Value,
    /// The inputs it was made from.
    pub inputs: Vec<InputInfo>,
    /// Lattice and statistics, for a field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldSummary>,
}

impl super::Report for ArtifactInfo {
    const VERSION: u32 = 1;
}

/// One input of an artifact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputInfo {
    /// Its path as given.
    pub path: String,
    /// Its kind.
    pub kind: String,
    /// Its payload checksum (hex).
    pub checksum: String,
}

/// Lattice and value statistics of a field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldSummary {
    /// 2 or 3.
    pub dim: u8,
    /// Lattice shape.
    pub shape: [usize; 3],
    /// Lattice spacing on the unit box.
    pub spacing: f64,
    /// Value statistics.
    pub stats: crate::field::FieldStats,
    /// How it was made (debug form of the generator).
    pub generator: String,
}

/// The radially averaged power spectrum's log-log slope of a field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpectrumReport {
    /// The field.
    pub path: String,
    /// Fit range, cycles per unit length.
    pub k_range: [f64; 2],
    /// The fitted slope (`null`: fewer than three shells in the range).
    pub slope: Option<f64>,
    /// The slope of the generator's spectrum (random fields only).
    pub expected_slope: Option<f64>,
    /// Shells of the spectrum.
    pub shells: usize,
}

impl super::Report for SpectrumReport {
    const VERSION: u32 = 1;
}
