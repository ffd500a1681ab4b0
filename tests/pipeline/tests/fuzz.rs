//! Seeded mutation fuzzing of every artifact kind through every tool that reads it.
//!
//! Each case takes a small valid artifact (a 2D and a 3D field, a particle set, a
//! tessellation, a run checkpoint), mutates it, and runs a reader binary on it under a
//! 2 GiB address-space limit. Mutations: truncation at every header field and inside the
//! payload, bit flips anywhere (checksum left stale), payload bytes patched with the
//! checksum recomputed (so the decoder and `validate` see them), header version, payload
//! length (near 2^64 too) and kind patched, and trailing bytes. Every run must end within
//! [`TIMEOUT`], never by a signal or a panic (exit 101), and with status 0, 1 or 2; status
//! 2 must be one stderr line naming the file. A mutation that leaves the artifact invalid
//! (everything but the checksum-fixed payload patches) must give status 2.
//!
//! `make test` runs [`DEFAULT_MUTATIONS`] mutations per (kind, reader) pair;
//! `FUZZ_MUTATIONS=N` runs more, `FUZZ_SEED=S` another sequence.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use pipeline_tests::{SMALL_RUN, run_tool, seed_material, small_cube_place, tool};

const DEFAULT_MUTATIONS: usize = 1000;
const TIMEOUT: Duration = Duration::from_secs(20);
/// Address-space limit of each run: an absurd allocation aborts instead of succeeding.
const AS_LIMIT: u64 = 2 << 30;
const HEADER_LEN: usize = ldpm_formats::container::HEADER_LEN;

/// splitmix64: a small seeded stream for the mutations.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// A mutated artifact and whether it must be refused.
struct Mutant {
    bytes: Vec<u8>,
    what: String,
    must_fail: bool,
    /// The kind a kind swap wrote.
    kind_to: Option<&'static str>,
}

fn fix_checksum(b: &mut [u8]) {
    let c = ldpm_formats::container::checksum(&b[HEADER_LEN..]);
    b[40..48].copy_from_slice(&c.to_le_bytes());
}

fn mutate(orig: &[u8], i: usize, rng: &mut Rng) -> Mutant {
    let mut b = orig.to_vec();
    let n = b.len();
    // the first cases truncate at every header field boundary, then the mix is random
    const CUTS: [usize; 8] = [0, 4, 8, 20, 24, 28, 32, 40];
    if i < CUTS.len() {
        b.truncate(CUTS[i]);
        return Mutant {
            bytes: b,
            what: format!("truncated to {}", CUTS[i]),
            must_fail: true,
            kind_to: None,
        };
    }
    match rng.below(9) {
        0 => {
            let at = HEADER_LEN + rng.below(n - HEADER_LEN);
            b.truncate(at);
            Mutant {
                bytes: b,
                what: format!("truncated to {at}"),
                must_fail: true,
                kind_to: None,
            }
        }
        1 => {
            // a flip of the reserved word (28..32) is not an error: it is not read
            let mut at = rng.below(n);
            while (28..32).contains(&at) {
                at = rng.below(n);
            }
            let bit = rng.below(8);
            b[at] ^= 1 << bit;
            Mutant {
                bytes: b,
                what: format!("bit {bit} of byte {at} flipped"),
                must_fail: true,
                kind_to: None,
            }
        }
        2..=4 => {
            // payload bytes patched, checksum recomputed: decoding and validation see them
            let k = 1 + rng.below(4);
            let mut what = String::from("payload patched (checksum fixed):");
            for _ in 0..k {
                let at = HEADER_LEN + rng.below(n - HEADER_LEN);
                let v = match rng.below(4) {
                    0 => 0xFF,
                    1 => 0,
                    2 => 0xFB, // bincode varint tag of a u32 (a large length follows)
                    _ => rng.next() as u8,
                };
                b[at] = v;
                what.push_str(&format!(" [{at}]={v:#x}"));
            }
            fix_checksum(&mut b);
            Mutant {
                bytes: b,
                what,
                must_fail: false,
                kind_to: None,
            }
        }
        5 => {
            let v: u32 = match rng.below(3) {
                0 => u32::from_le_bytes(b[24..28].try_into().unwrap()).wrapping_add(1),
                1 => 0,
                _ => rng.next() as u32,
            };
            b[24..28].copy_from_slice(&v.to_le_bytes());
            Mutant {
                bytes: b,
                what: format!("version {v}"),
                must_fail: v != u32::from_le_bytes(orig[24..28].try_into().unwrap()),
                kind_to: None,
            }
        }
        6 => {
            let v: u64 = match rng.below(4) {
                0 => u64::MAX - rng.below(64) as u64,
                1 => (n - HEADER_LEN) as u64 + 1 + rng.below(1 << 20) as u64,
                2 => rng.below(n - HEADER_LEN) as u64,
                _ => rng.next(),
            };
            b[32..40].copy_from_slice(&v.to_le_bytes());
            Mutant {
                bytes: b,
                what: format!("payload length {v}"),
                must_fail: v != (n - HEADER_LEN) as u64,
                kind_to: None,
            }
        }
        7 => {
            let kinds = ["field", "particles", "tessellation", "checkpoint", "", "x"];
            let k = kinds[rng.below(kinds.len())];
            let mut raw = [0u8; 16];
            raw[..k.len()].copy_from_slice(k.as_bytes());
            let same = b[8..24] == raw;
            b[8..24].copy_from_slice(&raw);
            Mutant {
                bytes: b,
                what: format!("kind '{k}'"),
                must_fail: !same,
                kind_to: Some(k),
            }
        }
        _ => {
            let extra = 1 + rng.below(64);
            b.extend((0..extra).map(|_| rng.next() as u8));
            Mutant {
                bytes: b,
                what: format!("{extra} trailing bytes"),
                must_fail: true,
                kind_to: None,
            }
        }
    }
}

/// A reader: how to run a tool on a file of one kind (`{}` in the arguments is the
/// mutated file; a restart reads its run directory, which the closure prepares).
struct Reader {
    name: &'static str,
    tool: &'static str,
    args: Vec<String>,
    /// For `ldpm-run --restart`: the run directory to copy, the mutant goes to
    /// `checkpoint.ckpt` in the copy.
    restart_dir: Option<PathBuf>,
}

/// A reader of a file (not a restart).
fn reader(name: &'static str, tool: &'static str, args: Vec<String>) -> Reader {
    Reader {
        name,
        tool,
        args,
        restart_dir: None,
    }
}

fn run_once(r: &Reader, file: &Path, work: &Path) -> std::process::Output {
    let args: Vec<String> = match &r.restart_dir {
        Some(src) => {
            let dir = work.join("run");
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            for e in std::fs::read_dir(src).unwrap() {
                let e = e.unwrap();
                if e.file_name() != "checkpoint.ckpt" {
                    std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
                }
            }
            std::fs::copy(file, dir.join("checkpoint.ckpt")).unwrap();
            vec![
                "--restart".into(),
                dir.to_string_lossy().into_owned(),
                "-q".into(),
            ]
        }
        None => r
            .args
            .iter()
            .map(|a| {
                a.replace("{}", &file.to_string_lossy())
                    .replace("{out}", &work.to_string_lossy())
            })
            .collect(),
    };
    let mut cmd = Command::new(tool(r.tool));
    cmd.args(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    limit_address_space(&mut cmd);
    let mut child = cmd.spawn().unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!(
                "{}: still running after {TIMEOUT:?} on {} ({})",
                r.name,
                file.display(),
                String::from_utf8_lossy(&o.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[cfg(target_os = "linux")]
fn limit_address_space(cmd: &mut Command) {
    use std::os::unix::process::CommandExt;
    // SAFETY: setrlimit is async-signal-safe; the closure touches nothing else.
    unsafe {
        cmd.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: AS_LIMIT,
                rlim_max: AS_LIMIT,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
}

#[cfg(not(target_os = "linux"))]
fn limit_address_space(_cmd: &mut Command) {}

/// Checks one run's ending; `Err` says what is wrong.
fn judge(r: &Reader, m: &Mutant, named: &str, o: &std::process::Output) -> Result<(), String> {
    let err = String::from_utf8_lossy(&o.stderr);
    let ctx = || format!("{} on a mutant ({}): {}", r.name, m.what, err.trim_end());
    let Some(code) = o.status.code() else {
        return Err(format!("killed by a signal: {}", ctx()));
    };
    if err.contains("panicked") || code == 101 {
        return Err(format!("panic: {}", ctx()));
    }
    if !matches!(code, 0..=2) {
        return Err(format!("exit status {code}: {}", ctx()));
    }
    // `rfgen info` reads a checkpoint's header and provenance only (its state's type is
    // ldpm-run's): a payload relabelled as a checkpoint is not decoded
    let unread = r.name == "rfgen info" && m.kind_to == Some("checkpoint");
    if m.must_fail && code != 2 && !unread {
        return Err(format!("exit status {code} for an invalid file: {}", ctx()));
    }
    if code == 2 && (err.trim_end().lines().count() != 1 || !err.contains(named)) {
        return Err(format!("not one line naming the file: {}", ctx()));
    }
    Ok(())
}

#[test]
fn every_reader_survives_every_mutation_of_every_artifact_kind() {
    let n: usize = std::env::var("FUZZ_MUTATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_MUTATIONS);
    let seed: u64 = std::env::var("FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(17);
    // tmpfs where there is one: the tools sync every output, which a disk makes slow
    let shm = Path::new("/dev/shm");
    let d = if shm.is_dir() {
        tempfile::tempdir_in(shm).unwrap()
    } else {
        tempfile::tempdir().unwrap()
    };
    let p = |s: &str| d.path().join(s).to_string_lossy().into_owned();
    let (f2, f3, parts, tess) = (p("f2.field"), p("f3.field"), p("c.particles"), p("c.tess"));
    run_tool(
        "rfgen",
        &[
            "random", "--dim", "2", "--n", "64", "--a", "2", "--seed", "3", "-q", "-o", &f2,
        ],
    );
    run_tool(
        "rfgen",
        &[
            "random", "--dim", "3", "--n", "8", "--seed", "4", "-q", "-o", &f3,
        ],
    );
    // a 20 mm cube (3,360 facets, 0.46 MB): every mutant is written and read whole
    let mut place = small_cube_place(&f3, &parts, &[]);
    for (flag, v) in [("--edge", "20"), ("--aggregate-fraction", "0.3")] {
        let k = place.iter().position(|a| *a == flag).unwrap() + 1;
        place[k] = v;
    }
    run_tool("place", &place);
    run_tool("tessellate", &[&parts, "-o", &tess, "-q"]);
    std::fs::write(d.path().join("run.toml"), SMALL_RUN).unwrap();
    let mat = seed_material();
    let run_dir = d.path().join("killed");
    let o = Command::new(tool("ldpm-run"))
        .args([
            &tess,
            "--material",
            &mat,
            "--config",
            &p("run.toml"),
            "-o",
            &run_dir.to_string_lossy(),
            "-q",
            "--checkpoint-every",
            "20",
            "--abort-after",
            "30",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let ckpt = run_dir.join("checkpoint.ckpt");
    let short = [
        "time.max_steps=3",
        "end.kinetic_error=0",
        "output.no_vtk=true",
    ];
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let cases: Vec<(&str, PathBuf, Vec<Reader>)> = vec![
        (
            "2D field",
            f2.clone().into(),
            vec![
                reader("rfgen info", "rfgen", s(&["info", "{}"])),
                reader("rfgen spectrum", "rfgen", s(&["spectrum", "{}"])),
                reader(
                    "mmed measure",
                    "mmed",
                    s(&[
                        "measure",
                        "{}",
                        "-q",
                        "--threads",
                        "1",
                        "--boundary",
                        "periodic",
                    ]),
                ),
            ],
        ),
        (
            "3D field",
            f3.clone().into(),
            vec![
                reader(
                    "rfgen combine",
                    "rfgen",
                    s(&["combine", "{}", "{}", "-q", "-o", "{out}/c.field"]),
                ),
                reader(
                    "tessellate --material-field",
                    "tessellate",
                    s(&[
                        &parts,
                        "-o",
                        "{out}/m.tess",
                        "-q",
                        "--threads",
                        "1",
                        "--material-field",
                        "{}",
                        "--property",
                        "tensile_strength",
                        "--mean",
                        "2.5",
                        "--cov",
                        "0.1",
                    ]),
                ),
            ],
        ),
        (
            "particles",
            parts.clone().into(),
            vec![
                reader("rfgen info", "rfgen", s(&["info", "{}"])),
                reader(
                    "tessellate",
                    "tessellate",
                    s(&["{}", "-o", "{out}/t.tess", "-q", "--threads", "1"]),
                ),
            ],
        ),
        (
            "tessellation",
            tess.clone().into(),
            vec![
                reader("rfgen info", "rfgen", s(&["info", "{}"])),
                reader(
                    "ldpm-run",
                    "ldpm-run",
                    s(&[
                        "{}",
                        "--material",
                        &mat,
                        "--config",
                        &p("run.toml"),
                        "-o",
                        "{out}/r",
                        "-q",
                        "--threads",
                        "1",
                        "--set",
                        short[0],
                        "--set",
                        short[1],
                        "--set",
                        short[2],
                    ]),
                ),
            ],
        ),
        (
            "checkpoint",
            ckpt.clone(),
            vec![Reader {
                name: "ldpm-run --restart",
                tool: "ldpm-run",
                args: vec![],
                restart_dir: Some(run_dir.clone()),
            }],
        ),
    ];
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get()) * 2;
    let failures = Mutex::new(Vec::<String>::new());
    let t0 = Instant::now();
    let mut total = 0;
    for (kind, path, readers) in &cases {
        let orig = std::fs::read(path).unwrap();
        // mutant i from its own stream, made where it is run: the test keeps no mutants in
        // memory (a large parent makes every fork of a reader slow)
        let kind_seed = seed ^ xxhash_rust::xxh3::xxh3_64(kind.as_bytes());
        let mutant = |i: usize| {
            let mut rng = Rng(kind_seed ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
            mutate(&orig, i, &mut rng)
        };
        for r in readers {
            let next = AtomicUsize::new(0);
            std::thread::scope(|sc| {
                for w in 0..workers {
                    let (next, mutant, failures) = (&next, &mutant, &failures);
                    let work = d.path().join(format!("w{w}"));
                    std::fs::create_dir_all(&work).unwrap();
                    sc.spawn(move || {
                        let ext = path
                            .extension()
                            .map_or("bin".into(), |e| e.to_string_lossy());
                        let file = work.join(format!("mutant.{ext}"));
                        loop {
                            let i = next.fetch_add(1, Ordering::Relaxed);
                            if i >= n {
                                break;
                            }
                            let m = &mutant(i);
                            std::fs::write(&file, &m.bytes).unwrap();
                            let o = run_once(r, &file, &work);
                            // a restart names its run directory, a reader the file
                            let named = match &r.restart_dir {
                                Some(_) => work.join("run").to_string_lossy().into_owned(),
                                None => file.to_string_lossy().into_owned(),
                            };
                            if let Err(e) = judge(r, m, &named, &o) {
                                let mut f = failures.lock().unwrap();
                                if f.len() < 20 {
                                    f.push(format!("{kind}, mutation {i}: {e}"));
                                }
                            }
                        }
                    });
                }
            });
            total += n;
            eprintln!(
                "fuzz: {kind} through {}: {n} mutations, {:.1} s so far",
                r.name,
                t0.elapsed().as_secs_f64()
            );
        }
    }
    let f = failures.into_inner().unwrap();
    eprintln!(
        "fuzz: {total} runs ({n} mutations per kind and reader, seed {seed}) in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(
        f.is_empty(),
        "{} failures (first 20):\n{}",
        f.len(),
        f.join("\n")
    );
}
