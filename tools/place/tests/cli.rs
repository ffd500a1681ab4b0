//! End-to-end tests of the `place` binary: outputs, determinism, rules on the seed cube,
//! exit statuses, import.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ldpm_formats::field::Field;
use ldpm_formats::particles::{NodeKind, Particles};
use place::geometry;
use place::grading::{Fuller, ks_critical_1pct, ks_statistic, sphere_volume};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_place"))
}

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../pipelines/configs")
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the place binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn save_field(path: &Path, f: &Field) {
    ldpm_formats::save(
        path,
        &ldpm_formats::Provenance::new("test", "0", "{}", None),
        f,
    )
    .unwrap();
}

/// The seed cube (150 mm, d0 = 4, da = 18, δ_s = 0.1) obeys every rule, checked on the
/// loaded artifact; 1 and 2 threads give identical bytes.
#[test]
fn seed_cube_obeys_the_rules_and_threads_do_not_change_the_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let mix = configs().join("mix/seed.toml");
    let cube = configs().join("specimens/cube150.toml");
    let mut outs = Vec::new();
    for t in ["1", "2"] {
        let out = dir.path().join(format!("c{t}.particles"));
        let vtp = dir.path().join(format!("c{t}.vtp"));
        let o = run(&[
            "-q",
            "--config",
            p(&mix),
            "--config",
            p(&cube),
            "--threads",
            t,
            "--seed",
            "7",
            "-o",
            p(&out),
            "--vtk",
            p(&vtp),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        outs.push((std::fs::read(&out).unwrap(), std::fs::read(&vtp).unwrap()));
    }
    assert!(
        outs[0].0 == outs[1].0,
        ".particles differ between 1 and 2 threads"
    );
    assert!(
        outs[0].1 == outs[1].1,
        ".vtp differ between 1 and 2 threads"
    );

    let l = ldpm_formats::load::<Particles>(dir.path().join("c1.particles")).unwrap();
    let pa = l.value;
    let g = geometry::from_specimen(&pa.specimen).unwrap();
    let s = pa.surface_count();
    let (pos, ds) = (&pa.positions[s..], &pa.diameters[s..]);
    // node order: surface nodes (vertices, edges, faces) first, then largest to smallest
    assert!(pa.kinds.windows(2).all(|w| (w[0] as u8) <= (w[1] as u8)));
    assert!(ds.windows(2).all(|w| w[0] >= w[1]));
    assert!(pa.diameters[..s].iter().all(|&d| d == 0.0));
    // surface nodes on the surface, particles inside with their clearance (1 + δ_s) r
    for x in &pa.positions[..s] {
        assert!(
            g.signed_distance(*x).abs() < 1e-9,
            "surface node {x:?} off the surface"
        );
    }
    for (x, d) in pos.iter().zip(ds) {
        assert!(
            g.signed_distance(*x) >= 1.1 * 0.5 * d * (1.0 - 1e-12),
            "{x:?} d {d}"
        );
    }
    // grid check of every pair (and of the surface nodes at r_s = 0.55 d0)
    let gaps = place::verify::check_gaps(
        g.as_ref(),
        &pa.positions[..s],
        &vec![0.55 * 4.0; s],
        pos,
        ds,
        0.1,
    );
    assert_eq!(gaps.pair_violations, 0, "{gaps:?}");
    assert_eq!(gaps.surface_node_violations, 0, "{gaps:?}");
    assert_eq!(gaps.boundary_violations, 0, "{gaps:?}");
    assert!(gaps.min_ratio.unwrap() >= 0.1 * (1.0 - 1e-9));
    // volume within one largest particle of the target
    let placed: f64 = ds.iter().map(|&d| sphere_volume(d)).sum();
    assert!(placed <= pa.target_volume + 1e-6);
    assert!(
        pa.target_volume - placed < sphere_volume(18.0),
        "{} vs {}",
        placed,
        pa.target_volume
    );
    assert!(
        (pa.target_volume / 150f64.powi(3) - 0.6946 * (1.0 - (4.0f64 / 18.0).sqrt())).abs() < 1e-3
    );
    // sizes follow the Fuller number distribution (KS at 1 %)
    let fu = Fuller::new(0.5, 4.0, 18.0).unwrap();
    let d = ks_statistic(ds, |x| fu.cdf(x));
    assert!(d < ks_critical_1pct(ds.len()), "KS D = {d}");
    // the faces close the surface: every edge of the triangles is shared, oppositely
    let mut dir_edges = std::collections::HashMap::new();
    for f in &pa.faces {
        for t in &f.triangles {
            for k in 0..3 {
                *dir_edges.entry((t[k], t[(k + 1) % 3])).or_insert(0u32) += 1;
            }
        }
    }
    for (&(a, b), &c) in &dir_edges {
        assert_eq!(c, 1);
        assert!(dir_edges.contains_key(&(b, a)), "open edge {a}-{b}");
    }
    assert_eq!(l.provenance.producer, "place");
    assert_eq!(l.provenance.seed, Some(7));
}

#[test]
fn outputs_json_report_sieve_plot_and_info() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d.particles");
    let rep = dir.path().join("d.json");
    let png = dir.path().join("d.png");
    let svg = dir.path().join("d.svg");
    let demo = configs().join("specimens/demo_cube50.toml");
    let o = run(&[
        "-q",
        "--config",
        p(&demo),
        "-o",
        p(&out),
        "--report",
        p(&rep),
        "--sieve-plot",
        p(&png),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout: serde_json::Value = serde_json::from_slice(&o.stdout).expect("--json prints JSON");
    let file: serde_json::Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
    assert_eq!(stdout["counts"], file["counts"]);
    assert_eq!(stdout["scheme"], "irpp");
    assert!(stdout["counts"]["interior"].as_u64().unwrap() > 100);
    assert_eq!(stdout["gaps"]["pair_violations"], 0);
    assert!(stdout["mix"]["ac_fraction"].as_f64().unwrap() > 0.78);
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    // text summary by default; SVG plot by extension
    let o = run(&[
        "-q",
        "--config",
        p(&demo),
        "-o",
        p(&out),
        "--sieve-plot",
        p(&svg),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("place generate: cube 50 mm") && text.contains("smallest clear gap"),
        "{text}"
    );
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let o = run(&["info", p(&out)]);
    assert!(o.status.success());
    assert!(String::from_utf8(o.stdout).unwrap().contains("face z+"));
    // dry run prints the plan without writing
    let o = run(&["--config", p(&demo), "--dry-run"]);
    assert!(o.status.success());
    assert!(
        String::from_utf8(o.stdout)
            .unwrap()
            .starts_with("plan: cube 50 mm")
    );
}

#[test]
fn help_lists_options_with_units_and_defaults() {
    let o = run(&["--help"]);
    let h = String::from_utf8(o.stdout).unwrap();
    for s in [
        "--d0",
        "--da",
        "--gap-factor",
        "--scheme",
        "--field",
        "--allow-partial",
        "--sieve-plot",
        "mm",
        "default: 0.1",
        "kg/m³",
    ] {
        assert!(h.contains(s), "--help lacks {s}");
    }
    let o = run(&["import", "--help"]);
    assert!(String::from_utf8(o.stdout).unwrap().contains("--strict"));
}

/// Bad input exits 2 with one line naming the option, and writes nothing.
#[test]
fn bad_inputs_exit_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.particles");
    let f2 = dir.path().join("flat.field");
    save_field(&f2, &Field::from_fn([8, 8, 1], |i, j, _| (i + j) as f32));
    let bad_toml = dir.path().join("bad.toml");
    std::fs::write(
        &bad_toml,
        "[specimen]\nshape = \"cube\"\nedge = 100.0\n[grading]\nsize = 3\n",
    )
    .unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--shape", "cube", "--edge", "100", "--d0", "18"],
            "grading.d0",
        ),
        (
            vec!["--shape", "cube", "--edge", "100", "--d0", "0"],
            "positive",
        ),
        (vec!["--shape", "cube", "--edge", "-5"], "positive"),
        (
            vec![
                "--shape",
                "cube",
                "--edge",
                "100",
                "--aggregate-fraction",
                "1.2",
            ],
            "outside (0, 1)",
        ),
        (
            vec!["--shape", "cube", "--edge", "100", "--air", "1.5"],
            "mix.air",
        ),
        (
            vec!["--shape", "cube", "--edge", "15"],
            "smaller than the largest aggregate",
        ),
        (
            vec!["--shape", "cube", "--edge", "100", "--scheme", "pggf"],
            "--field",
        ),
        (
            vec![
                "--shape",
                "cube",
                "--edge",
                "100",
                "--scheme",
                "pggf",
                "--field",
                p(&f2),
            ],
            "2D",
        ),
        (
            vec![
                "--shape",
                "cube",
                "--edge",
                "100",
                "--field",
                "/nonexistent.field",
            ],
            "nonexistent",
        ),
        (vec!["--config", p(&bad_toml)], "line 5"),
        (vec!["--shape", "cylinder", "--edge", "100"], "diameter"),
        (
            vec!["--shape", "cube", "--edge", "100", "--gap-factor", "1.5"],
            "gap_factor",
        ),
    ];
    for (args, needle) in cases {
        let mut a = vec!["-q"];
        a.extend(&args);
        a.extend(["-o", p(&out)]);
        let o = run(&a);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(
            e.trim_end().lines().count(),
            1,
            "{args:?}: not one line: {e}"
        );
        assert!(e.contains(needle), "{args:?}: '{needle}' not in {e}");
        assert!(!out.exists(), "{args:?} wrote an output");
    }
    // no output given
    let o = run(&["--shape", "cube", "--edge", "100"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn jam_exits_1_with_counts_and_allow_partial_keeps_the_set() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("j.particles");
    let rep = dir.path().join("j.json");
    let args = [
        "-q",
        "--shape",
        "cube",
        "--edge",
        "40",
        "--d0",
        "4",
        "--da",
        "10",
        "--aggregate-fraction",
        "0.9",
        "--max-attempts",
        "3000",
        "-o",
        p(&out),
        "--report",
        p(&rep),
    ];
    let o = run(&args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("placement jammed: placed") && e.contains("--allow-partial"),
        "{e}"
    );
    assert!(!out.exists() && !rep.exists());
    let mut a = args.to_vec();
    a.push("--allow-partial");
    let o = run(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
    assert_eq!(r["partial"], true);
    assert!(
        r["warnings"][0]
            .as_str()
            .unwrap()
            .contains("partial placement kept")
    );
    let placed = r["volume"]["particles_placed"].as_u64().unwrap();
    assert!(placed < r["volume"]["particles_planned"].as_u64().unwrap());
    assert_eq!(r["jam"]["placed"].as_u64().unwrap(), placed);
    let l = ldpm_formats::load::<Particles>(&out).unwrap();
    assert_eq!(l.value.len() - l.value.surface_count(), placed as usize);
}

#[test]
fn pggf_runs_from_a_field_file_and_records_it() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("g.field");
    save_field(&f, &Field::from_fn([4, 4, 32], |_, _, k| k as f32 / 31.0));
    let out = dir.path().join("g.particles");
    let demo = configs().join("specimens/demo_cube50.toml");
    let o = run(&[
        "-q",
        "--config",
        p(&demo),
        "--scheme",
        "pggf",
        "--field",
        p(&f),
        "-o",
        p(&out),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["scheme"], "pggf");
    assert_eq!(r["field"]["governing"], true);
    let l = ldpm_formats::load::<Particles>(&out).unwrap();
    assert_eq!(l.provenance.inputs.len(), 1);
    assert_eq!(l.provenance.inputs[0].kind, "field");
    assert_eq!(
        l.provenance.inputs[0].checksum,
        ldpm_formats::checksum_file(&f).unwrap()
    );
    assert!(l.value.intensity.iter().any(|&v| v > 0.5));
}

fn to_csv(p: &Particles, with_surface: bool) -> String {
    let mut s = String::from("x,y,z,d,kind\n");
    for i in 0..p.len() {
        let k = match p.kinds[i] {
            NodeKind::Vertex => "vertex",
            NodeKind::Edge => "edge",
            NodeKind::Face => "face",
            NodeKind::Interior => "interior",
        };
        if with_surface || p.kinds[i] == NodeKind::Interior {
            let x = p.positions[i];
            s += &format!(
                "{:?},{:?},{:?},{:?},{k}\n",
                x[0], x[1], x[2], p.diameters[i]
            );
        }
    }
    s
}

#[test]
fn import_round_trip_and_validation() {
    let dir = tempfile::tempdir().unwrap();
    let generated = dir.path().join("gen.particles");
    let o = run(&[
        "-q",
        "--shape",
        "cylinder",
        "--diameter",
        "60",
        "--height",
        "80",
        "--d0",
        "4",
        "--da",
        "10",
        "-o",
        p(&generated),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let orig = ldpm_formats::load::<Particles>(&generated).unwrap().value;
    // full list (surface nodes included), shuffled order of particles
    let mut text = to_csv(&orig, true);
    let mut lines: Vec<&str> = text.lines().collect();
    lines[1..].reverse();
    text = lines.join("\n");
    let csv = dir.path().join("list.csv");
    std::fs::write(&csv, &text).unwrap();
    let imp = dir.path().join("imp.particles");
    let o = run(&[
        "import",
        "-q",
        "--csv",
        p(&csv),
        "--shape",
        "cylinder",
        "--diameter",
        "60",
        "--height",
        "80",
        "--d0",
        "4",
        "--da",
        "10",
        "-o",
        p(&imp),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["surface"]["source"], "imported");
    assert_eq!(r["gaps"]["pair_violations"], 0);
    let back = ldpm_formats::load::<Particles>(&imp).unwrap().value;
    let s = orig.surface_count();
    assert_eq!(back.surface_count(), s);
    assert_eq!(
        back.positions[s..],
        orig.positions[s..],
        "particles come back largest first"
    );
    assert_eq!(back.diameters, orig.diameters);
    assert_eq!(back.scheme, "import");
    // the re-triangulated faces cover the same area
    for (a, b) in r["surface"]["faces"]
        .as_array()
        .unwrap()
        .iter()
        .zip(&orig.faces)
    {
        assert_eq!(a["nodes"].as_u64().unwrap() as usize, b.nodes.len());
        assert!(a["area_ratio"].as_f64().unwrap() > 0.98);
    }

    // particles only, one pair overlapping: reported, and an error with --strict
    let mut only = to_csv(&orig, false);
    let first = orig.positions[s];
    only += &format!(
        "{},{},{},4.0,interior\n",
        first[0] + 1.0,
        first[1],
        first[2]
    );
    std::fs::write(&csv, &only).unwrap();
    let o = run(&[
        "import",
        "--csv",
        p(&csv),
        "--shape",
        "cylinder",
        "--diameter",
        "60",
        "--height",
        "80",
        "-o",
        p(&imp),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["surface"]["source"], "generated");
    assert!(r["gaps"]["overlaps"].as_u64().unwrap() >= 1);
    assert!(stderr(&o).contains("gap rule violated"));
    // grading inferred from the list
    assert!((r["grading"]["da"].as_f64().unwrap() - orig.diameters[s]).abs() < 1e-12);
    let o = run(&[
        "import",
        "-q",
        "--strict",
        "--csv",
        p(&csv),
        "--shape",
        "cylinder",
        "--diameter",
        "60",
        "--height",
        "80",
        "-o",
        p(&imp),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--strict"));

    // a centre outside the specimen is an input error
    std::fs::write(&csv, "x,y,z,d\n1,1,40,4\n30,30,40,4\n").unwrap();
    let o = run(&[
        "import",
        "-q",
        "--csv",
        p(&csv),
        "--shape",
        "cylinder",
        "--diameter",
        "60",
        "--height",
        "80",
        "-o",
        p(&imp),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("line 2"), "{}", stderr(&o));
}

/// Every out-of-range config value names the file that set it (was: the key only), or
/// the flag when a flag set it.
#[test]
fn bad_config_values_name_their_file_or_flag() {
    let d = tempfile::tempdir().unwrap();
    let cube = configs().join("specimens/cube150.toml");
    let cases = [
        ("[grading]\nd0 = -4.0\n", "grading.d0"),
        ("[grading]\nda = 0.5\n", "grading.d"),
        ("[grading]\nfuller_n = -1.0\n", "grading.fuller_n"),
        ("[placement]\ngap_factor = 7.0\n", "placement.gap_factor"),
        (
            "[placement]\nsurface_spacing = -1.0\n",
            "placement.surface_spacing",
        ),
        ("[mix]\nwater_cement = -1.0\n", "mix.water_cement"),
        ("[mix]\ncement = -240.0\n", "mix.cement"),
        ("[mix]\nair = 2.0\n", "mix.air"),
        ("[specimen]\nedge = -150.0\n", "specimen.edge"),
    ];
    for (k, (text, key)) in cases.iter().enumerate() {
        let f = d.path().join(format!("bad{k}.toml"));
        std::fs::write(&f, text).unwrap();
        let o = run(&["--config", p(&cube), "--config", p(&f), "--dry-run", "-q"]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{text}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(
            e.contains(&format!("bad{k}.toml: {key}")),
            "{text}: the file and the key: {e}"
        );
    }
    // a flag over a file: the flag is named
    let f = d.path().join("bad0.toml");
    let o = run(&[
        "--config",
        p(&cube),
        "--config",
        p(&f),
        "--d0",
        "-3",
        "--dry-run",
        "-q",
    ]);
    assert!(stderr(&o).contains("--d0: grading.d0"), "{}", stderr(&o));
    let o = run(&["--config", p(&cube), "--wc", "-3", "--dry-run", "-q"]);
    assert!(
        stderr(&o).contains("--wc: mix.water_cement"),
        "{}",
        stderr(&o)
    );
}
