//! The binary container shared by every ldpmkit artifact.
//!
//! # Layout (little-endian, 48-byte header)
//!
//! | bytes  | field          | content                                                   |
//! |--------|----------------|-----------------------------------------------------------|
//! | 0..8   | magic          | `LDPMKIT\0`                                               |
//! | 8..24  | kind           | artifact kind, ASCII, zero-padded (`field`, `particles`…) |
//! | 24..28 | format version | `u32`, bumped on every change of the artifact's fields    |
//! | 28..32 | reserved       | zero                                                      |
//! | 32..40 | payload length | `u64`, bytes after the header                             |
//! | 40..48 | checksum       | xxh3-64 of the payload                                    |
//!
//! The payload is bincode 2 (`config::standard()`, serde API) of `(Provenance, T)`.
//! bincode is not self-describing: a changed struct would misread old files silently, which
//! is why the version is checked before anything is decoded.
//!
//! Writes are atomic: the file is written under a temporary name in the same folder, synced,
//! then renamed, so a failed run never leaves a half-written file under the final name.

use std::fmt;
use std::fs;
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;
use xxhash_rust::xxh3::Xxh3;

use crate::Provenance;

/// Magic bytes opening every artifact.
pub const MAGIC: [u8; 8] = *b"LDPMKIT\0";
/// Header length in bytes (kept a multiple of 8 so payload arrays stay aligned).
pub const HEADER_LEN: usize = 48;
const KIND_LEN: usize = 16;

/// An artifact type: a serde type with a kind name and a format version.
pub trait Artifact: Serialize + DeserializeOwned {
    /// Kind written into the header (at most 16 ASCII bytes).
    const KIND: &'static str;
    /// Format version; bump it on every change of the type's fields.
    const VERSION: u32;
    /// Older format versions this build still reads, through [`Artifact::decode_older`].
    const OLDER: &'static [u32] = &[];
    /// Decodes the payload of an older `version` (one of [`Artifact::OLDER`]) into the
    /// current type; returns the provenance, the value and the bytes used. The payload's
    /// checksum is verified before.
    fn decode_older(version: u32, _payload: &[u8]) -> Result<(Provenance, Self, usize), String> {
        Err(format!("format version {version} has no decoder"))
    }
    /// Semantic checks after decoding (array lengths agree with the declared shape, …).
    /// A failure is reported as [`ErrorKind::Corrupt`].
    fn validate(&self) -> Result<(), String> {
        Ok(())
    }
}

/// A decoded header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// Artifact kind.
    pub kind: String,
    /// Format version.
    pub version: u32,
    /// Payload length in bytes.
    pub payload_len: u64,
    /// xxh3-64 of the payload.
    pub checksum: u64,
}

/// A loaded artifact with its provenance and the checksum that identifies it.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded<T> {
    /// The artifact.
    pub value: T,
    /// Where it came from.
    pub provenance: Provenance,
    /// Payload checksum (use it as the input checksum in a consumer's provenance).
    pub checksum: u64,
}

/// An artifact I/O error: the file it concerns and what went wrong.
#[derive(Debug)]
pub struct Error {
    /// The file read or written.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: ErrorKind,
}

/// What went wrong reading or writing an artifact.
#[derive(Debug)]
#[non_exhaustive]
pub enum ErrorKind {
    /// The operating system refused (missing file, permissions, full disk).
    Io(io::Error),
    /// The file does not start with the ldpmkit magic bytes.
    NotAnArtifact,
    /// The file holds another kind of artifact than the one asked for.
    WrongKind {
        /// The kind the reader wanted.
        expected: String,
        /// The kind in the file.
        found: String,
    },
    /// The file was written by another format version of this kind.
    UnsupportedVersion {
        /// The artifact kind.
        kind: String,
        /// The version in the file.
        found: u32,
        /// The version this build reads.
        supported: u32,
    },
    /// The file is shorter than its header says.
    Truncated {
        /// Bytes the header announces (header included).
        expected: u64,
        /// Bytes present.
        found: u64,
    },
    /// The payload does not match its checksum, does not decode, or fails validation.
    Corrupt(String),
    /// The value could not be encoded.
    Encode(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.path.display();
        match &self.kind {
            ErrorKind::Io(e) => write!(f, "{p}: {e}"),
            ErrorKind::NotAnArtifact => {
                write!(
                    f,
                    "{p}: not an ldpmkit artifact (no LDPMKIT magic); give a file written by an ldpmkit tool"
                )
            }
            ErrorKind::WrongKind { expected, found } => write!(
                f,
                "{p}: wrong artifact kind: expected a '{expected}' file, found a '{found}' file; pass the {expected} file instead"
            ),
            ErrorKind::UnsupportedVersion {
                kind,
                found,
                supported,
            } => write!(
                f,
                "{p}: '{kind}' format version {found} is not supported (this build reads version {supported}); regenerate the file with this version of ldpmkit"
            ),
            ErrorKind::Truncated { expected, found } => write!(
                f,
                "{p}: truncated: the header announces {expected} bytes but the file has {found}; regenerate it"
            ),
            ErrorKind::Corrupt(why) => write!(f, "{p}: corrupt artifact: {why}; regenerate it"),
            ErrorKind::Encode(why) => write!(f, "{p}: could not encode artifact: {why}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ErrorKind::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl Error {
    fn new(path: &Path, kind: ErrorKind) -> Self {
        Self {
            path: path.to_path_buf(),
            kind,
        }
    }
}

/// Decodes a payload as `(Provenance, V)` with the container's bincode settings: for
/// [`Artifact::decode_older`], which decodes an older layout `V` and converts it.
pub fn decode_payload<V: DeserializeOwned>(
    payload: &[u8],
) -> Result<(Provenance, V, usize), String> {
    let ((p, v), used): ((Provenance, V), usize) =
        bincode::serde::decode_from_slice(payload, bincode_config()).map_err(|e| e.to_string())?;
    Ok((p, v, used))
}

fn bincode_config() -> bincode::config::Configuration {
    bincode::config::standard()
}

/// A checksum as every report and record writes it: 16 lowercase hex digits.
pub fn checksum_hex(checksum: u64) -> String {
    format!("{checksum:016x}")
}

/// xxh3-64 checksum of a byte slice (the container's payload checksum).
pub fn checksum(bytes: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(bytes)
}

fn encode_header(kind: &str, version: u32, payload: &[u8]) -> [u8; HEADER_LEN] {
    encode_header_parts(kind, version, payload.len() as u64, checksum(payload))
}

fn encode_header_parts(kind: &str, version: u32, len: u64, sum: u64) -> [u8; HEADER_LEN] {
    assert!(
        kind.len() <= KIND_LEN && kind.is_ascii(),
        "artifact kind must be ASCII ≤ 16 bytes"
    );
    let mut h = [0u8; HEADER_LEN];
    h[0..8].copy_from_slice(&MAGIC);
    h[8..8 + kind.len()].copy_from_slice(kind.as_bytes());
    h[24..28].copy_from_slice(&version.to_le_bytes());
    h[32..40].copy_from_slice(&len.to_le_bytes());
    h[40..48].copy_from_slice(&sum.to_le_bytes());
    h
}

fn decode_header(path: &Path, bytes: &[u8]) -> Result<Header, Error> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(Error::new(path, ErrorKind::NotAnArtifact));
    }
    if bytes.len() < HEADER_LEN {
        return Err(Error::new(
            path,
            ErrorKind::Truncated {
                expected: HEADER_LEN as u64,
                found: bytes.len() as u64,
            },
        ));
    }
    let kind_raw = &bytes[8..8 + KIND_LEN];
    let end = kind_raw.iter().position(|&b| b == 0).unwrap_or(KIND_LEN);
    // zero-padded: anything after the terminator is damage, not a longer name
    if kind_raw[end..].iter().any(|&b| b != 0) {
        return Err(Error::new(
            path,
            ErrorKind::Corrupt("artifact kind is not zero-padded".into()),
        ));
    }
    let kind = std::str::from_utf8(&kind_raw[..end])
        .map_err(|_| {
            Error::new(
                path,
                ErrorKind::Corrupt("artifact kind is not ASCII".into()),
            )
        })?
        .to_owned();
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
    let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().unwrap());
    Ok(Header {
        kind,
        version: u32_at(24),
        payload_len: u64_at(32),
        checksum: u64_at(40),
    })
}

/// Checks that the file is exactly as long as its header announces (header + payload). The
/// sum is checked: a payload length near 2^64 is a corrupt header, not an overflow.
fn check_len(path: &Path, header: &Header, len: usize) -> Result<(), Error> {
    let expected = (HEADER_LEN as u64)
        .checked_add(header.payload_len)
        .ok_or_else(|| {
            Error::new(
                path,
                ErrorKind::Corrupt(format!(
                    "the header's payload length {} is larger than any file",
                    header.payload_len
                )),
            )
        })?;
    let found = len as u64;
    if found < expected {
        return Err(Error::new(path, ErrorKind::Truncated { expected, found }));
    }
    if found > expected {
        return Err(Error::new(
            path,
            ErrorKind::Corrupt(format!(
                "{} trailing bytes after the payload",
                found - expected
            )),
        ));
    }
    Ok(())
}

/// Test aid for the readers of older versions: the container `bytes` with its payload less
/// its last `drop_tail` bytes, under format `version`, the header made consistent (length
/// and checksum). Dropping a trailing `Option` tag of `None` (one 0) turns a payload into
/// the layout before that field was added.
#[cfg(test)]
pub(crate) fn rewrap(bytes: &[u8], version: u32, drop_tail: usize) -> Vec<u8> {
    let payload = &bytes[HEADER_LEN..bytes.len() - drop_tail];
    let kind = std::str::from_utf8(&bytes[8..8 + KIND_LEN])
        .expect("ASCII kind")
        .trim_end_matches('\0');
    let mut out = encode_header(kind, version, payload).to_vec();
    out.extend_from_slice(payload);
    out
}

/// Encodes an artifact into container bytes (header + payload).
pub fn to_bytes<T: Artifact>(provenance: &Provenance, value: &T) -> Result<Vec<u8>, String> {
    let payload = bincode::serde::encode_to_vec((provenance, value), bincode_config())
        .map_err(|e| e.to_string())?;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&encode_header(T::KIND, T::VERSION, &payload));
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Decodes container bytes; `path` is only used in error messages.
pub fn from_bytes<T: Artifact>(path: &Path, bytes: &[u8]) -> Result<Loaded<T>, Error> {
    let header = decode_header(path, bytes)?;
    if header.kind != T::KIND {
        return Err(Error::new(
            path,
            ErrorKind::WrongKind {
                expected: T::KIND.to_owned(),
                found: header.kind,
            },
        ));
    }
    let older = T::OLDER.contains(&header.version);
    if header.version != T::VERSION && !older {
        return Err(Error::new(
            path,
            ErrorKind::UnsupportedVersion {
                kind: header.kind,
                found: header.version,
                supported: T::VERSION,
            },
        ));
    }
    check_len(path, &header, bytes.len())?;
    let payload = &bytes[HEADER_LEN..];
    let sum = checksum(payload);
    if sum != header.checksum {
        return Err(Error::new(
            path,
            ErrorKind::Corrupt(format!(
                "payload checksum {sum:016x} does not match the header's {:016x}",
                header.checksum
            )),
        ));
    }
    let (provenance, value, used) = if older {
        T::decode_older(header.version, payload).map_err(|e| {
            Error::new(
                path,
                ErrorKind::Corrupt(format!("payload (version {}): {e}", header.version)),
            )
        })?
    } else {
        let ((provenance, value), used): ((Provenance, T), usize) =
            bincode::serde::decode_from_slice(payload, bincode_config())
                .map_err(|e| Error::new(path, ErrorKind::Corrupt(format!("payload: {e}"))))?;
        (provenance, value, used)
    };
    if used != payload.len() {
        return Err(Error::new(
            path,
            ErrorKind::Corrupt("payload longer than its content".into()),
        ));
    }
    value
        .validate()
        .map_err(|why| Error::new(path, ErrorKind::Corrupt(why)))?;
    Ok(Loaded {
        value,
        provenance,
        checksum: sum,
    })
}

/// Saves an artifact atomically; returns its payload checksum.
///
/// The payload is streamed to the file through the checksum (no in-memory copy of the
/// encoded artifact), then the header is written in front of it.
///
/// # Errors
/// [`ErrorKind::Io`] when the folder is not writable, [`ErrorKind::Encode`] when the value
/// cannot be serialised.
pub fn save<T: Artifact>(
    path: impl AsRef<Path>,
    provenance: &Provenance,
    value: &T,
) -> Result<u64, Error> {
    let path = path.as_ref();
    let mut encode_error = None;
    let mut sum = 0;
    write_atomic(path, |w| {
        w.write_all(&[0u8; HEADER_LEN])?;
        let mut hw = HashingWriter {
            inner: &mut *w,
            hasher: Xxh3::new(),
            len: 0,
        };
        if let Err(e) =
            bincode::serde::encode_into_std_write((provenance, value), &mut hw, bincode_config())
        {
            let msg = e.to_string();
            encode_error = Some(msg.clone());
            return Err(io::Error::other(msg));
        }
        let (len, digest) = (hw.len, hw.hasher.digest());
        sum = digest;
        let header = encode_header_parts(T::KIND, T::VERSION, len, digest);
        w.seek(SeekFrom::Start(0))?;
        w.write_all(&header)
    })
    .map_err(|e| match encode_error.take() {
        Some(msg) => Error::new(path, ErrorKind::Encode(msg)),
        None => e,
    })?;
    Ok(sum)
}

/// A writer that counts and hashes what passes through it.
struct HashingWriter<W> {
    inner: W,
    hasher: Xxh3,
    len: u64,
}

impl<W: Write> Write for HashingWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        self.len += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// Loads an artifact, checking magic, kind, version, length and checksum before decoding.
///
/// # Errors
/// One [`ErrorKind`] per failure, each with the path.
pub fn load<T: Artifact>(path: impl AsRef<Path>) -> Result<Loaded<T>, Error> {
    let path = path.as_ref();
    let bytes = fs::read(path).map_err(|e| Error::new(path, ErrorKind::Io(e)))?;
    from_bytes(path, &bytes)
}

/// Reads only the header of any artifact (for `info` commands and input checksums).
pub fn peek_header(path: impl AsRef<Path>) -> Result<Header, Error> {
    let path = path.as_ref();
    let mut f = fs::File::open(path).map_err(|e| Error::new(path, ErrorKind::Io(e)))?;
    let mut buf = Vec::with_capacity(HEADER_LEN);
    Read::by_ref(&mut f)
        .take(HEADER_LEN as u64)
        .read_to_end(&mut buf)
        .map_err(|e| Error::new(path, ErrorKind::Io(e)))?;
    decode_header(path, &buf)
}

/// Reads the header and the provenance of any artifact kind (the provenance is the first
/// element of every payload), verifying length and checksum.
pub fn load_provenance(path: impl AsRef<Path>) -> Result<(Header, Provenance), Error> {
    let path = path.as_ref();
    let bytes = fs::read(path).map_err(|e| Error::new(path, ErrorKind::Io(e)))?;
    let header = decode_header(path, &bytes)?;
    check_len(path, &header, bytes.len())?;
    let payload = &bytes[HEADER_LEN..];
    if checksum(payload) != header.checksum {
        return Err(Error::new(
            path,
            ErrorKind::Corrupt("payload checksum mismatch".into()),
        ));
    }
    let (prov, _): (Provenance, usize) =
        bincode::serde::decode_from_slice(payload, bincode_config())
            .map_err(|e| Error::new(path, ErrorKind::Corrupt(format!("provenance: {e}"))))?;
    Ok((header, prov))
}

/// The payload checksum recorded in an artifact's header.
pub fn checksum_file(path: impl AsRef<Path>) -> Result<u64, Error> {
    Ok(peek_header(path)?.checksum)
}

/// Checks, before any work, that a file can be written at `path`: its folder exists and is a
/// folder. The message names the path and the fix. Temporary files of `path` left by a
/// killed process are removed ([`remove_stale_temps`]).
pub fn check_file_output(path: &Path) -> Result<(), String> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if dir.is_dir() {
        if let Some(name) = path.file_name() {
            remove_stale_temps(dir, Some(&name.to_string_lossy()));
        }
        return Ok(());
    }
    Err(match first_existing(dir) {
        Some(f) if !f.is_dir() => format!(
            "{}: {} is a file, not a folder; choose another path",
            path.display(),
            f.display()
        ),
        _ => format!(
            "{}: the folder {} does not exist; create it first",
            path.display(),
            dir.display()
        ),
    })
}

/// File extensions of the formats ldpmkit reads or writes.
const KNOWN_EXTENSIONS: &[&str] = &[
    "field",
    "particles",
    "tess",
    "ckpt",
    "vti",
    "vtu",
    "vtp",
    "pvd",
    "png",
    "svg",
    "csv",
    "json",
    "toml",
    "npy",
    "txt",
];

/// Checks that an output of a kind written as `.{ext}` (one of `exts`, the first the
/// usual one) is not named as another format (`-o x.png` for a field): `Err` names the
/// path and the fix. Names without an extension, or with one ldpmkit does not know, pass.
pub fn check_output_kind(path: &Path, what: &str, exts: &[&str]) -> Result<(), String> {
    let Some(ext) = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
    else {
        return Ok(());
    };
    if exts.contains(&ext.as_str()) || !KNOWN_EXTENSIONS.contains(&ext.as_str()) {
        return Ok(());
    }
    Err(format!(
        "{}: {what} is written as .{}, not .{ext}; name it {}",
        path.display(),
        exts[0],
        path.with_extension(exts[0]).display()
    ))
}

/// Checks, before any work, that a folder can be made at `path` (with its parents): `path`
/// is a folder or absent, and the nearest existing ancestor is a folder. Temporary files
/// left in it by killed processes are removed ([`remove_stale_temps`]).
pub fn check_dir_output(path: &Path) -> Result<(), String> {
    if path.is_dir() {
        remove_stale_temps(path, None);
    }
    match first_existing(path) {
        Some(f) if !f.is_dir() => Err(if f == path {
            format!(
                "{}: is a file, not a folder; choose another path",
                path.display()
            )
        } else {
            format!(
                "{}: {} is a file, not a folder; choose another path",
                path.display(),
                f.display()
            )
        }),
        _ => Ok(()),
    }
}

/// Removes the temporary files [`write_atomic`] left in `dir` when its process was killed
/// (`.NAME.PID.tmp` of a process that no longer runs; of the file `NAME` only, if given);
/// returns how many. Where the process table cannot be read (no `/proc`), only those older
/// than a day go. Errors are ignored: this is housekeeping, not the tool's work.
pub fn remove_stale_temps(dir: &Path, name: Option<&str>) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let proc_table = Path::new("/proc/self").exists();
    let me = std::process::id();
    let mut n = 0;
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(pid) = temp_owner(&file.to_string_lossy(), name) else {
            continue;
        };
        let dead = if proc_table {
            pid != me && !Path::new("/proc").join(pid.to_string()).exists()
        } else {
            e.metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age.as_secs() > 86_400)
        };
        if dead && e.file_type().is_ok_and(|t| t.is_file()) && fs::remove_file(e.path()).is_ok() {
            n += 1;
        }
    }
    n
}

/// The temporary file [`write_atomic`] fills for the file `name` in process `pid`.
fn temp_name(name: &str, pid: u32) -> String {
    format!(".{name}.{pid}.tmp")
}

/// The process id in a temporary file's name ([`temp_name`]; of `NAME`, if given).
fn temp_owner(file: &str, name: Option<&str>) -> Option<u32> {
    let stem = file.strip_prefix('.')?.strip_suffix(".tmp")?;
    let (target, pid) = stem.rsplit_once('.')?;
    if target.is_empty() || name.is_some_and(|n| n != target) {
        return None;
    }
    pid.parse().ok()
}

/// `path` or its nearest ancestor that exists.
fn first_existing(path: &Path) -> Option<&Path> {
    path.ancestors()
        .find(|a| !a.as_os_str().is_empty() && a.exists())
}

/// Writes a file atomically: `write` fills a temporary file in the same folder, which is
/// synced and renamed onto `path` only when `write` succeeded. On failure nothing is left
/// under `path` (an older file there is kept) and the temporary file is removed.
///
/// Every ldpmkit output (artifacts, VTK, CSV, JSON, PNG) goes through this function.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut io::BufWriter<fs::File>) -> io::Result<()>,
) -> Result<(), Error> {
    let io_err = |e| Error::new(path, ErrorKind::Io(e));
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| io_err(io::Error::new(io::ErrorKind::InvalidInput, "no file name")))?;
    let tmp = dir.join(temp_name(&name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let file = fs::File::create(&tmp)?;
        let mut w = io::BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[test]
    fn outputs_named_as_another_format_are_refused() {
        let c = |p: &str| check_output_kind(Path::new(p), "a field", &["field"]);
        assert!(
            c("x.field").is_ok() && c("x").is_ok() && c("x.dat").is_ok() && c("x.FIELD").is_ok()
        );
        let e = c("out/x.png").unwrap_err();
        assert!(e.contains("out/x.png") && e.contains("out/x.field"), "{e}");
        assert!(c("x.tess").is_err() && c("x.vti").is_err());
    }

    #[test]
    fn temporary_names_are_parsed_back_to_their_owner() {
        let t = temp_name("summary.json", 4242);
        assert_eq!(temp_owner(&t, Some("summary.json")), Some(4242));
        assert_eq!(temp_owner(&t, None), Some(4242));
        assert_eq!(temp_owner(&t, Some("curve.csv")), None);
    }

    #[test]
    fn temporary_files_of_dead_processes_are_removed_before_work() {
        let d = tempfile::tempdir().unwrap();
        let me = std::process::id();
        // 4294967 is above Linux's largest pid (2^22): no such process
        let dead = d.path().join(".out.bin.4294967.tmp");
        let live = d.path().join(format!(".out.bin.{me}.tmp"));
        let other = d.path().join(".other.bin.4294967.tmp");
        let not_ours = d.path().join(".out.bin.tmp");
        for p in [&dead, &live, &other, &not_ours] {
            fs::write(p, b"x").unwrap();
        }
        check_file_output(&d.path().join("out.bin")).unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!dead.exists(), "the dead process's temp file is removed");
        }
        assert!(live.exists() && other.exists() && not_ours.exists());
        check_dir_output(d.path()).unwrap();
        if Path::new("/proc/self").exists() {
            assert!(
                !other.exists(),
                "a folder output cleans every dead temp file"
            );
        }
        assert!(live.exists() && not_ours.exists());
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    struct Thing {
        xs: Vec<f64>,
        name: String,
    }
    impl Artifact for Thing {
        const KIND: &'static str = "thing";
        const VERSION: u32 = 3;
        fn validate(&self) -> Result<(), String> {
            if self.xs.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err("NaN".into())
            }
        }
    }
    #[derive(Debug, Serialize, Deserialize)]
    struct Other(u8);
    impl Artifact for Other {
        const KIND: &'static str = "other";
        const VERSION: u32 = 1;
    }

    fn sample() -> (Provenance, Thing) {
        (
            Provenance::new("test", "0.1", r#"{"a":1}"#, Some(7)).with_input("in.x", "x", 42),
            Thing {
                xs: vec![1.0, 2.5, -3.0],
                name: "t".into(),
            },
        )
    }

    #[test]
    fn round_trip_and_checksum() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.thing");
        let (prov, t) = sample();
        let sum = save(&p, &prov, &t).unwrap();
        let l = load::<Thing>(&p).unwrap();
        assert_eq!(l.value, t);
        assert_eq!(l.provenance, prov);
        assert_eq!(l.checksum, sum);
        assert_eq!(checksum_file(&p).unwrap(), sum);
        let h = peek_header(&p).unwrap();
        assert_eq!((h.kind.as_str(), h.version), ("thing", 3));
        // the streamed file equals the in-memory encoding
        assert_eq!(fs::read(&p).unwrap(), to_bytes(&prov, &t).unwrap());
        // no temporary file left behind
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn each_failure_has_its_error() {
        let (prov, t) = sample();
        let bytes = to_bytes(&prov, &t).unwrap();
        let p = Path::new("x.thing");
        // truncated
        let e = from_bytes::<Thing>(p, &bytes[..bytes.len() - 3]).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::Truncated { .. }), "{e}");
        let e = from_bytes::<Thing>(p, &bytes[..20]).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::Truncated { .. }), "{e}");
        // flipped payload byte
        let mut b = bytes.clone();
        let last = b.len() - 2;
        b[last] ^= 0x40;
        let e = from_bytes::<Thing>(p, &b).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::Corrupt(_)), "{e}");
        // wrong kind
        let e = from_bytes::<Other>(p, &bytes).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::WrongKind { .. }), "{e}");
        assert!(
            e.to_string()
                .contains("expected a 'other' file, found a 'thing' file")
        );
        // future version
        let mut b = bytes.clone();
        b[24..28].copy_from_slice(&4u32.to_le_bytes());
        let e = from_bytes::<Thing>(p, &b).unwrap_err();
        assert!(
            matches!(e.kind, ErrorKind::UnsupportedVersion { found: 4, .. }),
            "{e}"
        );
        // not an artifact
        let e = from_bytes::<Thing>(p, b"hello world, this is text").unwrap_err();
        assert!(matches!(e.kind, ErrorKind::NotAnArtifact));
        // trailing garbage
        let mut b = bytes.clone();
        b.push(0);
        assert!(matches!(
            from_bytes::<Thing>(p, &b).unwrap_err().kind,
            ErrorKind::Corrupt(_)
        ));
        // a payload length near 2^64 is a corrupt header (it wrapped the sum before)
        let mut huge = bytes.clone();
        huge[32..40].copy_from_slice(&(u64::MAX - 10).to_le_bytes());
        let e = from_bytes::<Thing>(p, &huge).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::Corrupt(_)), "{e}");
        assert!(e.to_string().contains("larger than any file"), "{e}");
        // the same checks when only the provenance is read (`rfgen info`)
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("x.thing");
        for (bad, what) in [(&huge, "larger than any file"), (&b, "trailing bytes")] {
            std::fs::write(&f, bad).unwrap();
            let e = load_provenance(&f).unwrap_err();
            assert!(e.to_string().contains(what), "{e}");
        }
        std::fs::write(&f, &bytes).unwrap();
        assert_eq!(load_provenance(&f).unwrap().1, prov);
    }

    #[test]
    fn validation_failure_is_corrupt() {
        let prov = Provenance::new("t", "0", "{}", None);
        let bytes = to_bytes(
            &prov,
            &Thing {
                xs: vec![f64::NAN],
                name: String::new(),
            },
        )
        .unwrap();
        let e = from_bytes::<Thing>(Path::new("n"), &bytes).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::Corrupt(ref s) if s == "NaN"));
    }

    /// Found by the fuzz harness: a flipped bit in the kind's zero padding left a file
    /// that read as valid.
    #[test]
    fn a_kind_with_damaged_padding_is_corrupt() {
        let prov = Provenance::new("t", "0", "{}", None);
        let thing = Thing {
            xs: vec![1.0],
            name: String::new(),
        };
        let mut bytes = to_bytes(&prov, &thing).unwrap();
        assert!(from_bytes::<Thing>(Path::new("n"), &bytes).is_ok());
        bytes[8 + "thing".len() + 3] ^= 0x20;
        let e = from_bytes::<Thing>(Path::new("n"), &bytes).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::Corrupt(ref s) if s.contains("zero-padded")));
    }

    #[test]
    fn outputs_are_checked_before_any_work() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a_file");
        std::fs::write(&file, b"x").unwrap();
        assert!(check_file_output(&dir.path().join("out.json")).is_ok());
        assert!(check_file_output(Path::new("relative.json")).is_ok());
        let e = check_file_output(&dir.path().join("missing/out.json")).unwrap_err();
        assert!(e.contains("does not exist; create it first"), "{e}");
        let e = check_file_output(&file.join("out.json")).unwrap_err();
        assert!(e.contains("is a file, not a folder"), "{e}");
        assert!(check_dir_output(&dir.path().join("new/run")).is_ok());
        let e = check_dir_output(&file.join("run")).unwrap_err();
        assert!(e.contains("is a file, not a folder"), "{e}");
        let e = check_dir_output(&file).unwrap_err();
        assert!(e.contains("is a file, not a folder"), "{e}");
    }

    #[test]
    fn failed_write_leaves_nothing() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.txt");
        let r = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 0);
    }
}
