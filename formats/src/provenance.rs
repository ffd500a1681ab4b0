//! Provenance carried by every artifact: who made it, with what, from what.

use serde::{Deserialize, Serialize};

/// Where an artifact came from. Stored inside every container payload.
///
/// Provenance holds no time stamps, host names or thread counts: two runs with the same
/// inputs, parameters and seed produce byte-identical files.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// Producer tool, e.g. `rfgen`.
    pub producer: String,
    /// Producer version (the crate version).
    pub producer_version: String,
    /// The full resolved parameters of the run, as JSON text.
    pub params_json: String,
    /// The seed of the run, where the run was seeded.
    pub seed: Option<u64>,
    /// The artifacts read to make this one.
    pub inputs: Vec<InputRef>,
}

/// One input artifact of a run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct InputRef {
    /// The path as given to the producer.
    pub path: String,
    /// The input's artifact kind.
    pub kind: String,
    /// The input's payload checksum (xxh3-64, as in its header).
    pub checksum: u64,
}

impl Provenance {
    /// Provenance with no inputs.
    pub fn new(producer: &str, version: &str, params_json: &str, seed: Option<u64>) -> Self {
        Self {
            producer: producer.to_owned(),
            producer_version: version.to_owned(),
            params_json: params_json.to_owned(),
            seed,
            inputs: Vec::new(),
        }
    }

    /// Adds an input reference (builder style).
    pub fn with_input(mut self, path: &str, kind: &str, checksum: u64) -> Self {
        self.inputs.push(InputRef {
            path: path.to_owned(),
            kind: kind.to_owned(),
            checksum,
        });
        self
    }
}
