//! The run directory: what a run records of its inputs at the start, what a restart checks
//! against that record, and which files are the run's outputs (cleared before a new run).
//!
//! A restart continues under the recorded `config.toml` and tessellation. Continuing under
//! an edited config is how a run "succeeds" with a jump in its loading (a `rate_scale`
//! halved mid-run), so the start records the checksum of every input in [`INPUTS`] and a
//! restart refuses a changed one unless it is told to go on (`force_edited`), which is then
//! recorded there too. The tessellation is recorded by its absolute path and by its path
//! relative to the run directory, so a restart works from any working directory and after
//! the run directory and its mesh were moved together.

use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

/// The record of a run's inputs, written at its start.
pub const INPUTS: &str = "inputs.json";

/// Version of [`InputsRecord`].
pub const INPUTS_VERSION: u32 = 1;

/// What a run was started from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputsRecord {
    /// [`INPUTS_VERSION`].
    pub format_version: u32,
    /// xxh3-64 of the run directory's `config.toml` (the config with its preset and
    /// overrides, as the run reads it), hex.
    pub config_checksum: String,
    /// The tessellation.
    pub tessellation: TessRecord,
    /// Where the config came from (provenance; a restart reads only `config.toml`).
    pub sources: Sources,
    /// Inputs a restart found edited and continued under because it was told to.
    #[serde(default)]
    pub forced_edits: Vec<ForcedEdit>,
}

/// The tessellation of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TessRecord {
    /// The path as given on the command line (the summary's `tessellation`).
    pub given: String,
    /// Absolute path at the start.
    pub absolute: PathBuf,
    /// Path relative to the run directory (used when the absolute one is gone: the two
    /// were moved together).
    pub relative_to_run_dir: Option<PathBuf>,
    /// The container's payload checksum, hex.
    pub checksum: String,
}

/// The files a new run's config was composed from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Sources {
    /// The run configuration and its checksum.
    pub config: FileRecord,
    /// The material preset, if any.
    pub material: Option<FileRecord>,
    /// `--set` overrides, in order.
    pub overrides: Vec<String>,
}

/// A file and the checksum of its contents.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FileRecord {
    /// Absolute path (as given if it could not be resolved).
    pub path: PathBuf,
    /// xxh3-64 of the contents, hex.
    pub checksum: String,
}

/// A restart that continued under an edited input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForcedEdit {
    /// The file in the run directory.
    pub file: String,
    /// Checksum recorded before.
    pub recorded: String,
    /// Checksum found (and recorded from then on).
    pub found: String,
    /// Step of the checkpoint the restart continued from.
    pub at_step: u64,
}

/// The checksum of a text as it is recorded.
pub fn text_checksum(text: &str) -> String {
    use ldpm_formats::container::{checksum, checksum_hex};
    checksum_hex(checksum(text.as_bytes()))
}

/// `path` made absolute (canonical where it exists).
pub fn absolute(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| {
        std::env::current_dir()
            .map(|c| c.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    })
}

/// `to` relative to the folder `from` (both absolute), if they share a root.
pub fn relative(from: &Path, to: &Path) -> Option<PathBuf> {
    let (f, t): (Vec<Component>, Vec<Component>) =
        (from.components().collect(), to.components().collect());
    if f.first() != t.first() {
        return None;
    }
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let mut r = PathBuf::new();
    for _ in common..f.len() {
        r.push("..");
    }
    for c in &t[common..] {
        r.push(c.as_os_str());
    }
    Some(r)
}

/// Where a restart finds the recorded tessellation: the absolute path, else the path
/// relative to the run directory. `Err` lists both.
pub fn find_tessellation(dir: &Path, t: &TessRecord) -> Result<PathBuf, String> {
    if t.absolute.is_file() {
        return Ok(t.absolute.clone());
    }
    if let Some(r) = &t.relative_to_run_dir {
        let p = dir.join(r);
        if p.is_file() {
            return Ok(p);
        }
    }
    Err(format!(
        "the tessellation is neither at {} nor at {} relative to the run directory; put it back (a restart needs the same mesh)",
        t.absolute.display(),
        t.relative_to_run_dir
            .as_deref()
            .map(|r| r.display().to_string())
            .unwrap_or_else(|| "(no relative path)".into())
    ))
}

/// The tessellation of a run directory written before [`INPUTS`] existed: as recorded in
/// `tessellation.path`, else relative to the run directory.
pub fn legacy_tessellation(dir: &Path, recorded: &str) -> PathBuf {
    let p = PathBuf::from(recorded);
    if p.is_relative() && !p.exists() && dir.join(&p).exists() {
        return dir.join(p);
    }
    p
}

/// Whether `name` is one of the files a run writes into its directory.
pub fn is_run_output(name: &str) -> bool {
    const FILES: [&str; 11] = [
        "config.toml",
        crate::stage::TAGS,
        "tessellation.path",
        INPUTS,
        "curve.csv",
        "curve.csv.part",
        "summary.json",
        crate::run::CHECKPOINT,
        "run.pvd",
        "curve.png",
        "prepeak_dissipation.png",
    ];
    FILES.contains(&name) || crate::output::is_snapshot_name(name)
}

/// Removes the outputs of an earlier run from `dir` (other files are left alone); returns
/// how many were removed.
pub fn clear_outputs(dir: &Path) -> std::io::Result<usize> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(e),
    };
    let mut n = 0;
    for e in entries {
        let e = e?;
        let name = e.file_name();
        if e.file_type()?.is_file() && is_run_output(&name.to_string_lossy()) {
            std::fs::remove_file(e.path())?;
            n += 1;
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_out_of_the_run_directory() {
        let r = relative(Path::new("/a/b/run"), Path::new("/a/m/cube.tess")).unwrap();
        assert_eq!(r, PathBuf::from("../../m/cube.tess"));
        let r = relative(Path::new("/a/b"), Path::new("/a/b/x.tess")).unwrap();
        assert_eq!(r, PathBuf::from("x.tess"));
    }

    #[test]
    fn only_the_runs_own_files_are_outputs() {
        for n in [
            "curve.csv",
            "summary.json",
            "facets_0000100.vtu",
            "nodes_1234567.vtu",
            INPUTS,
        ] {
            assert!(is_run_output(n), "{n}");
        }
        for n in [
            "notes.txt",
            "facets_12.vtu",
            "my_facets_0000100.vtu",
            "curve.csv.bak",
        ] {
            assert!(!is_run_output(n), "{n}");
        }
    }
}
