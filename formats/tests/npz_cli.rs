//! `ldpm-npz` end to end: a field becomes an `.npz` whose `.npy` members hold its values,
//! and bad inputs fail with one line naming the file (exit status 2), writing nothing. (The
//! arrays are read back by NumPy in tests/pipeline/tests/readers.rs.)

use std::io::Read;
use std::process::Command;

use ldpm_formats::field::Field;
use ldpm_formats::{Provenance, save};

fn npz(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ldpm-npz"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_field_becomes_an_npz_of_npy_members() {
    let d = tempfile::tempdir().unwrap();
    let f = Field::from_fn([4, 3, 2], |i, j, k| (i + 10 * j + 100 * k) as f32);
    let path = d.path().join("a.field");
    save(&path, &Provenance::new("test", "0", "{}", Some(1)), &f).unwrap();
    let o = npz(&[path.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = d.path().join("a.field.npz");
    let bytes = std::fs::read(&out).unwrap();
    // a zip whose first member is values.npy: the NumPy magic and a (2, 3, 4) float32 header
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut member = Vec::new();
    z.by_name("values.npy")
        .unwrap()
        .read_to_end(&mut member)
        .unwrap();
    assert_eq!(&member[..8], b"\x93NUMPY\x01\x00");
    let hlen = u16::from_le_bytes([member[8], member[9]]) as usize;
    assert_eq!((10 + hlen) % 64, 0);
    let header = std::str::from_utf8(&member[10..10 + hlen]).unwrap();
    assert!(
        header.contains("'descr': '<f4'") && header.contains("'shape': (2, 3, 4)"),
        "{header}"
    );
    let values: Vec<f32> = member[10 + hlen..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(values, f.values);
    assert!(z.by_name("meta.npy").is_ok());
}

#[test]
fn bad_inputs_fail_with_one_line() {
    let d = tempfile::tempdir().unwrap();
    let text = d.path().join("x.field");
    std::fs::write(&text, "not an artifact").unwrap();
    for (args, needle) in [
        (vec![text.to_str().unwrap().to_string()], "x.field"),
        (
            vec![d.path().join("missing.tess").to_str().unwrap().to_string()],
            "missing.tess",
        ),
        (
            vec![
                text.to_str().unwrap().to_string(),
                "-o".into(),
                d.path().join("out.tess").to_str().unwrap().to_string(),
            ],
            "out.tess",
        ),
    ] {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = npz(&a);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(e.contains(needle), "{a:?}: {e}");
    }
    assert!(!d.path().join("x.field.npz").exists());
}
