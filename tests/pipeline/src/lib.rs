//! Cross-tool tests of ldpmkit live in `tests/`; this library only locates the binaries.

use std::path::PathBuf;

/// Path of a tool binary built in the same profile as the tests.
pub fn tool(name: &str) -> PathBuf {
    // tests run from target/<profile>/deps/; the binaries sit in target/<profile>/
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target profile directory");
    let p = dir.join(name);
    assert!(
        p.exists(),
        "{} is not built; run `cargo build --release --workspace` first",
        p.display()
    );
    p
}

/// Runs a tool binary with `args` and panics with its stderr unless it succeeds.
pub fn run_tool(name: &str, args: &[&str]) {
    let o = std::process::Command::new(tool(name))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{name}: cannot start ({e})"));
    assert!(
        o.status.success(),
        "{name} {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}
