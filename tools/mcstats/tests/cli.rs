//! The mcstats command line on synthetic run directories (summary.json + curve.csv written by
//! the test with known values): tables against hand-computed statistics, every chart, the
//! subsampling study, determinism across thread counts, and the one-line errors.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{Value, json};

fn mcstats() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mcstats"))
}

fn run(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    let mut c = mcstats();
    for a in args {
        c.arg(a);
    }
    c.output().expect("mcstats runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Writes a run directory as ldpm-run does (the fields mcstats reads).
struct RunSpec<'a> {
    tags: &'a [(&'a str, &'a str)],
    specimen: Value,
    force_n: f64,
    disp_mm: f64,
    stress: f64,
    strain: f64,
    crack_mm: Option<f64>,
}

fn write_run(dir: &Path, s: &RunSpec) {
    fs::create_dir_all(dir).unwrap();
    let tags: serde_json::Map<String, Value> = s
        .tags
        .iter()
        .map(|(k, v)| (k.to_string(), json!(v)))
        .collect();
    let mut summary = json!({
        "tool": "ldpm-run",
        "tags": tags,
        "specimen": s.specimen,
        "peak": {"force_N": s.force_n, "displacement_mm": s.disp_mm, "stress_MPa": s.stress,
                 "strain": s.strain, "time_s": 0.01, "step": 1000},
        "stop_reason": "post_peak",
        "steps": 2000,
        "model": {"nodes": 100, "facets": 1200, "tets": 100},
        "timings": {"wall_s": 3.0, "per_step_s": 0.0015, "ns_per_facet_step": 1.25},
        "energy_Nmm": {"external": 10.0, "internal": 9.0},
        "kinetic_energy_check": {"max_ratio_to_external_work_before_peak": 0.01, "limit": 0.05, "warning": false},
        "analysis": {"dissipated_energy_Nmm": 1.0},
    });
    if let Some(d) = s.crack_mm {
        summary["analysis"]["beam_crack"] = json!({"found": true, "x_mm": 200.0 + d,
            "distance_from_midspan_mm": d, "max_bottom_opening_mm": 0.05});
    }
    fs::write(
        dir.join("summary.json"),
        serde_json::to_string_pretty(&summary).unwrap(),
    )
    .unwrap();
    // a curve rising linearly to the peak at step 10 and falling to 70 % by step 20
    let mut csv = String::from(
        "step,time_s,displacement_mm,reaction_N,stress_MPa,strain,kinetic_Nmm,internal_Nmm,external_Nmm,damping_Nmm,balance_error\n",
    );
    for i in 0..=20 {
        let t = i as f64 / 10.0;
        let f = if i <= 10 { t } else { 1.0 - 0.3 * (t - 1.0) };
        csv.push_str(&format!(
            "{},{},{},{},{},{},0,0,0,0,0\n",
            i * 100,
            t * 0.01,
            t * s.disp_mm,
            f * s.force_n,
            f * s.stress,
            t * s.strain
        ));
    }
    fs::write(dir.join("curve.csv"), csv).unwrap();
}

fn cube() -> Value {
    json!({"Cube": {"edge": 150.0}})
}

fn beam() -> Value {
    json!({"Prism": {"lx": 400.0, "ly": 100.0, "lz": 100.0}})
}

/// A variant: its folder name, its tags, the mean F@P of its runs.
type Variant = (String, Vec<(&'static str, String)>, f64);

/// A small campaign: cube and beam, IRPP, PGGF-R (a = 1.0, 2.5), PGGF-G (Ax, Tr / Y+, Z-),
/// three realizations each. F@P values are chosen so that the statistics are easy by hand.
fn campaign(root: &Path) -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    for (geom, spec, dirs_g) in [
        ("cube", cube(), ["Ax", "Tr"]),
        ("beam", beam(), ["Y+", "Z-"]),
    ] {
        let bend = geom == "beam";
        let mut variants: Vec<Variant> =
            vec![("irpp".into(), vec![("scheme", "irpp".into())], 30.0)];
        for (k, a) in ["1.0", "2.5"].iter().enumerate() {
            variants.push((
                format!("pggf-r_a{a}"),
                vec![("scheme", "pggf-r".into()), ("a", a.to_string())],
                28.0 + k as f64,
            ));
        }
        for (k, d) in dirs_g.iter().enumerate() {
            variants.push((
                format!("pggf-g_{d}"),
                vec![("scheme", "pggf-g".into()), ("direction", d.to_string())],
                32.0 + k as f64,
            ));
        }
        for (name, tags, base) in &variants {
            for r in 1..=3 {
                let rs = r.to_string();
                let mut t: Vec<(&str, &str)> = vec![("geometry", geom), ("realization", &rs)];
                for (k, v) in tags {
                    t.push((k, v.as_str()));
                }
                // values base − 1, base, base + 1 (mean base, sd 1)
                let v = base + (r as f64 - 2.0);
                let dir = root.join(geom).join(name).join(format!("r{r:03}"));
                write_run(
                    &dir,
                    &RunSpec {
                        tags: &t,
                        specimen: spec.clone(),
                        force_n: if bend { 1000.0 * v / 3.0 } else { v * 22500.0 },
                        disp_mm: if bend { 0.1 * v / 30.0 } else { 0.3 },
                        stress: if bend { 0.1 } else { v },
                        strain: if bend { 1e-4 } else { 0.002 * v / 30.0 },
                        crack_mm: bend.then_some(2.0 * r as f64),
                    },
                );
                dirs.push(dir);
            }
        }
    }
    dirs
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(p).unwrap()).unwrap()
}

fn group<'a>(stats: &'a Value, label: &str) -> &'a Value {
    stats["groups"]
        .as_array()
        .unwrap()
        .iter()
        .find(|g| g["label"] == label)
        .unwrap_or_else(|| panic!("no group {label}"))
}

#[test]
fn campaign_tables_and_every_chart() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    campaign(&runs);
    let out = tmp.path().join("stats");
    let o = run(&[&runs, &"-o", &out, &"-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(table.starts_with("| group | n |"), "{table}");
    // 10 groups and the crack table of the 5 beam groups
    assert_eq!(
        table
            .lines()
            .filter(|l| l.starts_with("| geometry="))
            .count(),
        10 + 5,
        "{table}"
    );

    let s = read_json(&out.join("stats.json"));
    assert_eq!(s["runs"], 30);
    assert_eq!(s["groups"].as_array().unwrap().len(), 10);
    // cube IRPP: F@P 29, 30, 31 MPa → mean 30, sd 1, COV 1/30
    let g = group(&s, "geometry=cube,scheme=irpp");
    assert_eq!(g["n"], 3);
    assert_eq!(g["fp"]["unit"], "MPa");
    assert!((g["fp"]["mean"].as_f64().unwrap() - 30.0).abs() < 1e-12);
    assert!((g["fp"]["sd"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert!((g["fp"]["cov"].as_f64().unwrap() - 1.0 / 30.0).abs() < 1e-12);
    // D@P is the strain: 0.002·v/30
    assert!((g["dp"]["mean"].as_f64().unwrap() - 0.002).abs() < 1e-15);
    // PGGF-R a = 2.5: F@P 28, 29, 30 → mean 29, relative mean 29/30, relative COV (1/29)/(1/30)
    let g = group(&s, "geometry=cube,scheme=pggf-r,a=2.5");
    assert_eq!(g["reference"], "geometry=cube,scheme=irpp");
    let rel = &g["relative_to_reference"]["fp"];
    assert!((rel["mean"].as_f64().unwrap() - 29.0 / 30.0).abs() < 1e-12);
    assert!((rel["cov"].as_f64().unwrap() - 30.0 / 29.0).abs() < 1e-12);
    // beam: F@P in kN (force / 1000), D@P the displacement in mm; cracks 2, 4, 6 mm
    let g = group(&s, "geometry=beam,scheme=irpp");
    assert_eq!(g["test"], "bending");
    assert_eq!(g["fp"]["unit"], "kN");
    assert!((g["fp"]["mean"].as_f64().unwrap() - 10.0).abs() < 1e-12);
    assert!((g["dp"]["mean"].as_f64().unwrap() - 0.1).abs() < 1e-15);
    assert_eq!(g["crack"]["found"], 3);
    assert!((g["crack"]["distance_mm"]["mean"].as_f64().unwrap() - 4.0).abs() < 1e-12);
    assert!((g["crack"]["distance_mm"]["sd"].as_f64().unwrap() - 2.0).abs() < 1e-12);

    // table.csv: a header and one row per group, the group keys as columns
    let csv = fs::read_to_string(out.join("table.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 11);
    assert!(
        lines[0].starts_with(
            "group,geometry,scheme,a,direction,test,n,fp_unit,fp_mean,fp_sd,fp_cov_pct"
        )
    );
    assert!(
        lines
            .iter()
            .any(|l| l
                .starts_with("\"geometry=cube,scheme=irpp\",cube,irpp,,,compression,3,MPa,30,1,")),
        "{csv}"
    );
    let runs_csv = fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(runs_csv.lines().count(), 31);

    // every chart, PNG and SVG
    let mut expect: Vec<String> = Vec::new();
    for g in [
        "cube_irpp",
        "cube_pggf-r_a1.0",
        "cube_pggf-r_a2.5",
        "cube_pggf-g_Ax",
        "cube_pggf-g_Tr",
        "beam_irpp",
        "beam_pggf-r_a1.0",
        "beam_pggf-r_a2.5",
        "beam_pggf-g_Y+",
        "beam_pggf-g_Z-",
    ] {
        expect.push(format!("fig5_{g}"));
    }
    for f in [
        "cube_pggf-r_a",
        "cube_pggf-g_direction",
        "beam_pggf-r_a",
        "beam_pggf-g_direction",
    ] {
        for c in ["fp_mean", "fp_cov", "dp_mean", "dp_cov", "normalized"] {
            expect.push(format!("fig6_{f}_{c}"));
        }
    }
    for f in ["beam_pggf-r_a", "beam_pggf-g_direction"] {
        expect.push(format!("fig9_{f}_crack_realizations"));
        expect.push(format!("fig9_{f}_crack_mean"));
    }
    for stem in &expect {
        let png =
            fs::read(out.join(format!("{stem}.png"))).unwrap_or_else(|_| panic!("{stem}.png"));
        assert_eq!(&png[1..4], b"PNG", "{stem}");
        let svg = fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{stem}");
    }
    let files: Vec<String> = s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_owned())
        .collect();
    assert_eq!(
        files.iter().filter(|f| f.ends_with(".png")).count(),
        expect.len()
    );
    assert_eq!(files.last().unwrap(), "stats.json");
    // no Figure 8 without --subsample; no compression crack chart
    assert!(!out.join("fig8_cube_irpp_fp_mean.png").exists());
    assert!(!out.join("fig9_cube_pggf-r_a_crack_mean.png").exists());
    // the mean curve of the cube IRPP group: linear rise, so at the peak strain of the
    // smallest run the mean is the mean of the three curves there
    let curve = fs::read_to_string(out.join("curve_cube_irpp.csv")).unwrap();
    assert!(curve.starts_with("strain,mean_stress_MPa,min_stress_MPa,max_stress_MPa\n"));
    assert_eq!(curve.lines().count(), 301);
}

#[test]
fn outputs_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    campaign(&runs);
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    for (dir, t) in [(&a, "1"), (&b, "2")] {
        let o = run(&[&runs, &"-o", dir, &"-q", &"--threads", &t, &"--subsample"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let mut names: Vec<_> = fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert!(names.len() > 60);
    for n in names {
        assert_eq!(
            fs::read(a.join(&n)).unwrap(),
            fs::read(b.join(&n)).unwrap(),
            "{n:?}"
        );
    }
}

#[test]
fn subsampling_study_of_forty_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("study");
    let mut vals = Vec::new();
    for r in 1..=40 {
        let v = 20.0 + ((r * 37) % 11) as f64 * 0.5;
        vals.push(v);
        let rs = r.to_string();
        write_run(
            &runs.join(format!("r{r:03}")),
            &RunSpec {
                tags: &[
                    ("geometry", "cylinder"),
                    ("scheme", "pggf-g"),
                    ("direction", "Tr"),
                    ("study", "sample-size"),
                    ("realization", &rs),
                ],
                specimen: json!({"Cylinder": {"diameter": 150.0, "height": 300.0}}),
                force_n: v * 17671.0,
                disp_mm: 0.6,
                stress: v,
                strain: 0.002,
                crack_mm: None,
            },
        );
    }
    let out = tmp.path().join("stats");
    let o = run(&[&runs, &"-o", &out, &"-q", &"--subsample"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let slug = "cylinder_pggf-g_Tr_sample-size";
    let csv = fs::read_to_string(out.join(format!("subsample_{slug}.csv"))).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let fp: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "F@P").collect();
    assert_eq!(fp.len(), 37, "sizes 2 … 38");
    // C(40, 2) = C(40, 38) = 780 > 700: 700 drawn subsets, not exhaustive
    assert_eq!(&fp[0][2..6], &["2", "700", "780", "false"]);
    assert_eq!(&fp[36][2..6], &["38", "700", "780", "false"]);
    // the t bounds of the largest size bracket the full mean
    let mean = vals.iter().sum::<f64>() / 40.0;
    let lo: f64 = fp[36][10].parse().unwrap();
    let hi: f64 = fp[36][8].parse().unwrap();
    assert!(lo < mean && mean < hi, "{lo} {mean} {hi}");
    for stem in ["fp_mean", "fp_sd", "dp_mean", "dp_sd"] {
        assert!(
            out.join(format!("fig8_{slug}_{stem}.png")).is_file(),
            "{stem}"
        );
        assert!(
            out.join(format!("fig8_{slug}_{stem}.svg")).is_file(),
            "{stem}"
        );
    }
    let s = read_json(&out.join("stats.json"));
    let study = &s["groups"][0]["subsampling"][0];
    assert_eq!(study["quantity"], "F@P");
    assert_eq!(study["n"], 40);
    assert!((study["full_mean"].as_f64().unwrap() - mean).abs() < 1e-12);
    // reproducible with the same seed, different with another
    let again = tmp.path().join("again");
    let o = run(&[&runs, &"-o", &again, &"-q", &"--subsample"]);
    assert!(o.status.success());
    assert_eq!(
        csv,
        fs::read_to_string(again.join(format!("subsample_{slug}.csv"))).unwrap()
    );
    let other = tmp.path().join("other");
    let o = run(&[&runs, &"-o", &other, &"-q", &"--subsample", &"--seed", &"7"]);
    assert!(o.status.success());
    assert_ne!(
        csv,
        fs::read_to_string(other.join(format!("subsample_{slug}.csv"))).unwrap()
    );

    // with 8 runs every size is enumerated: C(8, k) = 28, 56, 70, 56, 28
    let small = tmp.path().join("small");
    for r in 1..=8 {
        let rs = r.to_string();
        write_run(
            &small.join(format!("r{r}")),
            &RunSpec {
                tags: &[("geometry", "cube"), ("realization", &rs)],
                specimen: cube(),
                force_n: 1.0,
                disp_mm: 0.1,
                stress: 20.0 + r as f64,
                strain: 0.002,
                crack_mm: None,
            },
        );
    }
    let out = tmp.path().join("small_stats");
    let o = run(&[&small, &"-o", &out, &"-q", &"--subsample"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = fs::read_to_string(out.join("subsample_cube.csv")).unwrap();
    let counts: Vec<(String, String)> = csv
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("F@P"))
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[3].to_owned(), c[5].to_owned())
        })
        .collect();
    let want: Vec<(String, String)> = [28, 56, 70, 56, 28]
        .iter()
        .map(|n| (n.to_string(), "true".to_string()))
        .collect();
    assert_eq!(counts, want);
}

fn one_line_error(o: &Output, code: i32, needles: &[&str]) {
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
    let e = stderr(o);
    assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
    assert!(e.starts_with("mcstats: "), "{e}");
    for n in needles {
        assert!(e.contains(n), "'{n}' not in: {e}");
    }
}

#[test]
fn a_missing_field_names_the_file_and_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    let dirs = campaign(&runs);
    let bad = &dirs[4];
    let p = bad.join("summary.json");
    let mut v = read_json(&p);
    v["peak"].as_object_mut().unwrap().remove("force_N");
    fs::write(&p, v.to_string()).unwrap();
    let out = tmp.path().join("stats");
    let o = run(&[&runs, &"-o", &out, &"-q"]);
    one_line_error(&o, 2, &[&p.display().to_string(), "'peak.force_N'"]);
    assert!(
        !out.join("stats.json").exists(),
        "nothing written on bad input"
    );
    // a truncated summary
    fs::write(&p, "{\"tags\": {").unwrap();
    let o = run(&[&runs, &"-o", &out, &"-q"]);
    one_line_error(&o, 2, &[&p.display().to_string(), "not valid JSON"]);
    // a missing curve
    write_run(
        bad,
        &RunSpec {
            tags: &[
                ("geometry", "cube"),
                ("scheme", "irpp"),
                ("realization", "9"),
            ],
            specimen: cube(),
            force_n: 1.0,
            disp_mm: 1.0,
            stress: 30.0,
            strain: 0.002,
            crack_mm: None,
        },
    );
    fs::remove_file(bad.join("curve.csv")).unwrap();
    let o = run(&[&runs, &"-o", &out, &"-q"]);
    one_line_error(
        &o,
        2,
        &[&bad.join("curve.csv").display().to_string(), "--no-curves"],
    );
    let o = run(&[&runs, &"-o", &out, &"--no-curves", &"-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("fig5_cube_irpp.png").exists());
    // a curve without a needed column
    fs::write(bad.join("curve.csv"), "step,time_s\n0,0\n").unwrap();
    let o = run(&[&runs, &"-o", &out, &"-q"]);
    one_line_error(&o, 2, &["curve.csv", "missing column 'displacement_mm'"]);
}

#[test]
fn a_group_of_one_run_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    campaign(&runs);
    let lone = runs.join("cylinder/irpp/r001");
    write_run(
        &lone,
        &RunSpec {
            tags: &[
                ("geometry", "cylinder"),
                ("scheme", "irpp"),
                ("realization", "1"),
            ],
            specimen: json!({"Cylinder": {"diameter": 150.0, "height": 300.0}}),
            force_n: 1.0,
            disp_mm: 1.0,
            stress: 30.0,
            strain: 0.002,
            crack_mm: None,
        },
    );
    let o = run(&[&runs, &"-o", &tmp.path().join("s"), &"-q"]);
    one_line_error(
        &o,
        2,
        &[
            "geometry=cylinder,scheme=irpp has only one run",
            &lone.join("summary.json").display().to_string(),
        ],
    );
}

#[test]
fn bad_inputs_and_options() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    fs::create_dir_all(&empty).unwrap();
    let o = run(&[&empty, &"-o", &tmp.path().join("s"), &"-q"]);
    one_line_error(&o, 2, &[&empty.display().to_string(), "no summary.json"]);
    let o = run(&[
        &tmp.path().join("nope"),
        &"-o",
        &tmp.path().join("s"),
        &"-q",
    ]);
    one_line_error(&o, 2, &["nope", "not a directory"]);
    let runs = tmp.path().join("runs");
    campaign(&runs);
    let o = run(&[
        &runs,
        &"-o",
        &tmp.path().join("s"),
        &"--reference",
        &"irpp",
        &"-q",
    ]);
    one_line_error(&o, 2, &["--reference irpp", "KEY=VALUE"]);
    let o = run(&[
        &runs,
        &"-o",
        &tmp.path().join("s"),
        &"--group-by",
        &"scheme",
        &"-q",
    ]);
    one_line_error(&o, 2, &["mixes bending", "compression"]);
    // an output folder that cannot be created: an input error found before any work
    // (issue 17: it was exit 1 after the analysis)
    let file = tmp.path().join("a_file");
    fs::write(&file, "x").unwrap();
    let o = run(&[&runs, &"-o", &file.join("stats"), &"-q"]);
    one_line_error(&o, 2, &["a_file is a file, not a folder"]);
    // --help lists every option with its default
    let o = run(&[&"--help"]);
    let h = String::from_utf8(o.stdout).unwrap();
    for opt in [
        "--group-by",
        "--ignore",
        "--reference",
        "--match",
        "--sweep",
        "--subsample",
        "--subsets",
        "--confidence",
        "--fractile",
        "--seed",
        "--no-curves",
        "--grid",
        "--formats",
        "--json",
        "--quiet",
        "--threads",
    ] {
        assert!(h.contains(opt), "{opt}");
    }
    assert!(h.contains("[default: 700]") && h.contains("[default: scheme=irpp]"));
}

#[test]
fn json_on_stdout_and_explicit_grouping() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    campaign(&runs);
    let out = tmp.path().join("s");
    let o = run(&[
        &runs.join("cube"),
        &"-o",
        &out,
        &"-q",
        &"--json",
        &"--group-by",
        &"geometry,scheme",
        &"--formats",
        &"svg",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    // PGGF-R a = 1.0 and 2.5 pooled: 27 28 29 28 29 30 → mean 28.5
    let g = group(&v, "geometry=cube,scheme=pggf-r");
    assert_eq!(g["n"], 6);
    assert!((g["fp"]["mean"].as_f64().unwrap() - 28.5).abs() < 1e-12);
    assert!(out.join("fig5_cube_pggf-r.svg").is_file());
    assert!(!out.join("fig5_cube_pggf-r.png").exists());
}

#[test]
fn charts_of_undefined_values_are_skipped_not_fatal() {
    // a configuration whose runs never carried load: F@P = 0, so its COV is 0/0
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    for (name, scheme, a, stress) in [
        ("irpp", "irpp", None, 30.0),
        ("a1", "pggf-r", Some("1.0"), 0.0),
        ("a2", "pggf-r", Some("2.0"), 31.0),
    ] {
        for r in 1..=2 {
            let rs = r.to_string();
            let mut tags = vec![
                ("geometry", "cube"),
                ("scheme", scheme),
                ("realization", rs.as_str()),
            ];
            if let Some(a) = a {
                tags.push(("a", a));
            }
            write_run(
                &runs.join(name).join(&rs),
                &RunSpec {
                    tags: &tags,
                    specimen: cube(),
                    force_n: 1.0,
                    disp_mm: 0.1,
                    stress,
                    strain: 0.002 * r as f64,
                    crack_mm: None,
                },
            );
        }
    }
    let out = tmp.path().join("s");
    let o = run(&[&runs, &"-o", &out]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: chart fig6_cube_pggf-r_a_fp_cov.png skipped"),
        "{}",
        stderr(&o)
    );
    let s = read_json(&out.join("stats.json"));
    let skipped: Vec<&str> = s["skipped_charts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["file"].as_str().unwrap())
        .collect();
    assert!(
        skipped.contains(&"fig6_cube_pggf-r_a_fp_cov.png"),
        "{skipped:?}"
    );
    assert!(!out.join("fig6_cube_pggf-r_a_fp_cov.png").exists());
    assert!(out.join("fig6_cube_pggf-r_a_fp_mean.png").is_file());
    let md = fs::read_to_string(out.join("table.md")).unwrap();
    assert!(
        md.contains("| geometry=cube,scheme=pggf-r,a=1.0 | 2 | 0 ± 0 MPa | – |"),
        "{md}"
    );
}

#[test]
fn a_cut_curve_an_unknown_grouping_tag_and_an_absent_reference_are_not_silent() {
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    let dirs = campaign(&runs);
    let out = tmp.path().join("stats");
    // a curve.csv cut mid-row (a killed run): its last row would parse as "1.2"
    let cf = dirs[2].join("curve.csv");
    let text = fs::read_to_string(&cf).unwrap();
    let cut = &text[..text.len() - 3];
    fs::write(&cf, cut).unwrap();
    let o = run(&[&runs, &"-o", &out, &"-q"]);
    one_line_error(&o, 2, &[&cf.display().to_string(), "the last line is cut"]);
    // a row with a cell too few, even when the file ends in a newline
    let mut rows: Vec<&str> = text.lines().collect();
    let last = rows.pop().unwrap();
    let short = last.rsplit_once(',').unwrap().0.to_string();
    let mut fixed = rows.join("\n");
    fixed.push('\n');
    fixed.push_str(&short);
    fixed.push('\n');
    fs::write(&cf, fixed).unwrap();
    let o = run(&[&runs, &"-o", &out, &"-q"]);
    one_line_error(
        &o,
        2,
        &[&cf.display().to_string(), "cells under a header of"],
    );
    fs::write(&cf, &text).unwrap();
    // a grouping tag no run carries
    let o = run(&[
        &runs,
        &"-o",
        &out,
        &"--group-by",
        &"geometry,nonexist",
        &"-q",
    ]);
    one_line_error(&o, 2, &["no run has the tag 'nonexist'", "geometry"]);
    // a reference no run matches: the analysis runs, and says nothing is normalized
    let o = run(&[&runs, &"-o", &out, &"--reference", &"nope=1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: no run is tagged nope=1"),
        "{}",
        stderr(&o)
    );
}
