//! Command line of `mmed` (binary only: the library never sees argv).

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};
use ldpm_formats::cli::{CliError, Shared, input};
use ldpm_formats::container::write_atomic;

use mmed::fit::FitMethod;
use mmed::input::{Axis, Slice, SliceSpec};
use mmed::label::Connectivity;
use mmed::measure::{Boundary, Detector, Measurement, MmedParams, PooledReport, measure_pooled};
use mmed::sweep::{SliceMode, SweepParams, run_sweep, sweep_chart, sweep_csv, sweep_table};
use mmed::threshold::Phase;
use mmed::{MmedError, measure_mmed, overlay};

/// Correlation length of a random field by MMED: the mean distance between the centres of
/// circles fitted to the blobs of the Otsu-binarised field and their nearest neighbours.
///
/// `mmed FILE` is short for `mmed measure FILE`.
#[derive(Debug, Parser)]
#[command(name = "mmed", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
    #[command(flatten)]
    measure: MeasureArgs,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Measure a field (2D, or slices of a 3D field) or a grayscale PNG.
    Measure(MeasureArgs),
    /// Generate rfgen fields for a list of exponents a and tabulate RAL against a.
    Sweep(SweepArgs),
}

/// Options shared by `measure` and `sweep`.
#[derive(Debug, Args, Clone)]
struct MethodArgs {
    /// Foreground: values above (high) or at/below (low) the Otsu threshold.
    #[arg(long, default_value = "high", value_parser = parse::<Phase>)]
    phase: Phase,
    /// Pixel connectivity of the blobs: 4 (edge neighbours; keeps blobs that touch at a
    /// corner apart) or 8 (edge and corner neighbours).
    #[arg(long, default_value = "4", value_parser = parse::<Connectivity>)]
    connectivity: Connectivity,
    /// Image boundary: remove (the seed's method: drop blobs touching it) or periodic
    /// (periodic fields such as rfgen's: the image is a torus, minimum-image distances).
    #[arg(long, default_value = "remove", value_parser = parse::<Boundary>)]
    boundary: Boundary,
    /// Remove blobs smaller than this [pixels]; auto = the area of a square of 1/128 of the
    /// side (16 px at 512²), which removes digitisation specks and scales with resolution.
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "PX|auto")]
    min_area: Auto,
    /// Circle detector: components (one circle per remaining component, --fit) or surf
    /// (the seed's: SURF's Fast-Hessian blobs on the remaining foreground, radius 2.5σ − ½).
    #[arg(long, default_value = "components", value_parser = parse::<Detector>)]
    detector: Detector,
    /// Circle fit of the components detector: area (centroid + equivalent-area radius), lsq
    /// (= taubin, algebraic least squares on the outer boundary) or kasa.
    #[arg(long, default_value = "area", value_parser = parse::<FitMethod>)]
    fit: FitMethod,
    /// SURF octaves; auto = until the largest blob radius reaches a quarter of the image side.
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "N|auto")]
    surf_octaves: Auto,
    /// SURF layers per octave (3..=16; the inner ones are searched).
    #[arg(long, default_value_t = 4)]
    surf_scales: usize,
    /// SURF first filter side [px]: 9, 15, 21, … (3 × an odd lobe); auto = 3(1 + 2 round(n/512)),
    /// n the longer image side (9 up to 767 px, 15 at 1024), the same fraction of the image at
    /// every resolution.
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "PX|auto")]
    surf_initial: Auto,
    /// SURF sampling step of the first octave [px]; auto = max(1, round(n/512)).
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "PX|auto")]
    surf_sample: Auto,
    /// SURF response threshold on the area-normalised det of the 0/1 image [-] (resolution
    /// independent; a disk gives 1/12, a digitised rim's staircase at most 0.0094).
    #[arg(long, default_value_t = mmed::surf::DEFAULT_THRESHOLD)]
    surf_threshold: f64,
    /// SURF magnification of small images before detection [-]; auto = round(512/n) clamped
    /// to 1..=2, so the smallest detectable blob is the same fraction of the image from 256 px up.
    #[arg(long, default_value = "auto", value_parser = parse_auto, value_name = "N|auto")]
    surf_upsample: Auto,
    /// Bins of the Otsu histogram of float values [-] (8-bit PNGs use their 256 levels).
    #[arg(long, default_value_t = 256)]
    bins: usize,
    /// Specimen side d [mm]: also report the absolute length RAL × d.
    #[arg(long, value_name = "MM")]
    size: Option<f64>,
    #[command(flatten)]
    shared: Shared,
}

#[derive(Debug, Args, Clone)]
struct MeasureArgs {
    /// Input: a `.field` (2D, or 3D with --slice/--slices) or an 8/16-bit grayscale PNG.
    #[arg(value_name = "INPUT")]
    input: Option<PathBuf>,
    /// 3D fields: measure one slice, AXIS:POS with POS the relative position 0..1 (z:0.5).
    #[arg(long, value_parser = parse::<SliceSpec>, conflicts_with = "slices")]
    slice: Option<SliceSpec>,
    /// 3D fields: measure every slice normal to AXIS (x, y, z); distances are pooled and
    /// each slice is also reported.
    #[arg(long, value_parser = parse::<Axis>, value_name = "AXIS")]
    slices: Option<Axis>,
    /// Write the overlay PNG (binarised field, circles, nearest-neighbour links).
    #[arg(long, value_name = "PNG")]
    overlay: Option<PathBuf>,
    /// Overlay magnification [-] (0 = auto: the longer side at least 800 px).
    #[arg(long, default_value_t = 0)]
    overlay_scale: u32,
    /// Write the circles as CSV (x, y, r [px], area [px], nearest neighbour, distance [px]).
    #[arg(long, value_name = "CSV")]
    circles: Option<PathBuf>,
    /// Write the JSON report to this file.
    #[arg(short, long, value_name = "JSON")]
    output: Option<PathBuf>,
    #[command(flatten)]
    method: MethodArgs,
}

#[derive(Debug, Args)]
struct SweepArgs {
    /// Spectral exponents a of p(k) = 1/k^a [-], comma separated.
    #[arg(
        long = "a",
        value_delimiter = ',',
        default_value = "1.0,1.5,2.0,2.5,3.0,3.5"
    )]
    exponents: Vec<f64>,
    /// Realizations per exponent.
    #[arg(short = 'R', long, default_value_t = 8)]
    realizations: usize,
    /// Lattice points per side [-].
    #[arg(long, default_value_t = 512)]
    n: usize,
    /// Field dimension: 2 (n × n) or 3 (n × n × n, measured on --slice or --slices).
    #[arg(long, default_value_t = 2)]
    dim: u8,
    /// 3D: the slice measured, AXIS:POS.
    #[arg(long, value_parser = parse::<SliceSpec>, default_value = "z:0.5", conflicts_with = "slices")]
    slice: SliceSpec,
    /// 3D: measure and pool every slice normal to AXIS.
    #[arg(long, value_parser = parse::<Axis>, value_name = "AXIS")]
    slices: Option<Axis>,
    /// rfgen spectrum convention: amplitude (|F(k)| = k^-a) or power (|F(k)|² = k^-a).
    #[arg(long, default_value = "amplitude", value_parser = parse::<rfgen::spectrum::Convention>)]
    convention: rfgen::spectrum::Convention,
    /// Run seed; realization r uses rfgen's realization seed (seed, r) for every a.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the chart of RAL against a (.png or .svg; repeat for both).
    #[arg(long, value_name = "PNG|SVG")]
    chart: Vec<PathBuf>,
    /// Write the table as CSV.
    #[arg(long, value_name = "CSV")]
    csv: Option<PathBuf>,
    /// Write the JSON report to this file.
    #[arg(short, long, value_name = "JSON")]
    output: Option<PathBuf>,
    #[command(flatten)]
    method: MethodArgs,
}

fn parse<T: std::str::FromStr<Err = String>>(s: &str) -> Result<T, String> {
    s.parse()
}

/// A count, or `None` for automatic (`auto`): `--min-area` and the `--surf-*` counts.
#[derive(Debug, Clone, Copy)]
struct Auto(Option<usize>);

fn parse_auto(s: &str) -> Result<Auto, String> {
    if s == "auto" {
        return Ok(Auto(None));
    }
    s.parse::<usize>()
        .map(|v| Auto(Some(v)))
        .map_err(|_| format!("'{s}' is not a count; give an integer >= 0 or auto"))
}

/// Parses argv and runs.
pub fn run() -> Result<(), CliError> {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind as K;
            if matches!(e.kind(), K::DisplayHelp | K::DisplayVersion) {
                let _ = e.print();
                return Ok(());
            }
            // clap's own message is multi-line; keep its first line
            let msg = e.to_string();
            let first = msg
                .lines()
                .next()
                .unwrap_or("bad usage")
                .trim_start_matches("error: ");
            return Err(input(format!("{first} (see mmed --help)")));
        }
    };
    match cli.cmd {
        Some(Cmd::Measure(a)) => run_measure(a),
        Some(Cmd::Sweep(a)) => run_sweep_cmd(a),
        None => run_measure(cli.measure),
    }
}

fn method_params(m: &MethodArgs) -> MmedParams {
    MmedParams {
        phase: m.phase,
        connectivity: m.connectivity,
        boundary: m.boundary,
        min_area: m.min_area.0,
        detector: m.detector,
        surf: mmed::surf::SurfParams {
            octaves: m.surf_octaves.0,
            scales: m.surf_scales,
            initial: m.surf_initial.0,
            sample: m.surf_sample.0,
            threshold: m.surf_threshold,
            upsample: m.surf_upsample.0,
        },
        fit: m.fit,
        bins: m.bins,
        size_mm: m.size,
    }
}

fn log(quiet: bool, msg: &str) {
    if !quiet {
        eprintln!("mmed: {msg}");
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), CliError> {
    write_atomic(path, |w| w.write_all(text.as_bytes())).map_err(CliError::from)
}

fn is_png(path: &Path) -> Result<bool, CliError> {
    let mut f = std::fs::File::open(path).map_err(|e| {
        input(format!(
            "{}: {e}; give an existing .field or .png",
            path.display()
        ))
    })?;
    let mut magic = [0u8; 8];
    let n = std::io::Read::read(&mut f, &mut magic).unwrap_or(0);
    Ok(n == 8 && magic == *b"\x89PNG\r\n\x1a\n")
}

fn run_measure(a: MeasureArgs) -> Result<(), CliError> {
    let Some(path) = a.input.clone() else {
        return Err(input(
            "no INPUT given: mmed [measure] FILE.field|FILE.png [options] (see mmed --help)",
        ));
    };
    let m = &a.method;
    m.shared.start_threads()?;
    let params = method_params(m);
    mmed::measure::check_params(&params)?;
    let name = path.display().to_string();
    if is_png(&path)? {
        if a.slice.is_some() || a.slices.is_some() {
            return Err(input(format!(
                "{name}: --slice/--slices apply to 3D fields, not to images"
            )));
        }
        let slice = Slice::load_png(&path)?;
        return finish_single(&a, &params, &slice);
    }
    let field = Slice::load_field(&path)?.value;
    if let Some(axis) = a.slices {
        if a.overlay.is_some() || a.circles.is_some() {
            return Err(input(
                "--overlay and --circles need one slice: use --slice AXIS:POS with them",
            ));
        }
        let slices = Slice::all_planes(&field, axis, &name)?;
        log(
            m.shared.quiet,
            &format!(
                "measuring {} slices normal to {}",
                slices.len(),
                axis.name()
            ),
        );
        let rep = measure_pooled(&slices, &params, &name)?;
        let json = serde_json::to_string_pretty(&rep).map_err(|e| CliError::Run(e.to_string()))?;
        if let Some(o) = &a.output {
            write_text(o, &(json.clone() + "\n"))?;
        }
        if m.shared.json {
            println!("{json}");
        } else {
            print!("{}", pooled_summary(&rep));
        }
        return Ok(());
    }
    if field.dim == 3 && a.slice.is_none() {
        return Err(input(format!(
            "{name}: a 3D field {:?}; give --slice AXIS:POS (e.g. --slice z:0.5) or --slices AXIS",
            field.shape
        )));
    }
    let slice = Slice::from_field(&field, a.slice, &name)?;
    finish_single(&a, &params, &slice)
}

fn finish_single(a: &MeasureArgs, params: &MmedParams, slice: &Slice) -> Result<(), CliError> {
    let m = &a.method;
    let meas = measure_mmed(slice, params)?;
    if let Some(p) = &a.overlay {
        let scale = if a.overlay_scale == 0 {
            overlay::auto_scale(slice.width, slice.height)
        } else {
            a.overlay_scale
        };
        overlay::write_overlay(p, slice, &meas, scale)?;
        log(
            m.shared.quiet,
            &format!("overlay written to {}", p.display()),
        );
    }
    if let Some(p) = &a.circles {
        write_text(p, &circles_csv(&meas))?;
    }
    let json = report_json(&meas)?;
    if let Some(o) = &a.output {
        write_text(o, &(json.clone() + "\n"))?;
    }
    if m.shared.json {
        println!("{json}");
    } else {
        print!("{}", summary(&meas));
    }
    Ok(())
}

fn report_json(m: &Measurement) -> Result<String, CliError> {
    #[derive(serde::Serialize)]
    struct Out<'a> {
        #[serde(flatten)]
        report: &'a mmed::MmedReport,
        circles: &'a [mmed::measure::CircleRecord],
    }
    serde_json::to_string_pretty(&Out {
        report: &m.report,
        circles: &m.circles,
    })
    .map_err(|e| CliError::Run(e.to_string()))
}

fn circles_csv(m: &Measurement) -> String {
    let mut s = String::from("x_px,y_px,r_px,area_px,label,nn,nn_distance_px,response,scale_px\n");
    let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    for c in &m.circles {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            c.circle.center[0],
            c.circle.center[1],
            c.circle.radius,
            c.area,
            c.label,
            c.nn,
            c.nn_distance,
            opt(c.response),
            opt(c.scale)
        ));
    }
    s
}

fn summary(m: &Measurement) -> String {
    let r = &m.report;
    let c = &r.components;
    let t = &r.threshold;
    let mut s = String::new();
    s += &format!(
        "source      {} ({} × {} px; RAL relative to {} px)\n",
        r.source, r.width, r.height, r.side_px
    );
    s += &format!(
        "threshold   {:.6} ({}; foreground {}, {:.1} % of pixels)\n",
        t.value,
        t.method,
        if t.phase == Phase::High {
            "high"
        } else {
            "low"
        },
        100.0 * t.foreground_fraction
    );
    let removed = if r.params.boundary == Boundary::Periodic {
        format!("{} winding around the torus", c.wrapping)
    } else {
        format!("{} touching the boundary", c.touching_boundary)
    };
    match &r.surf {
        None => {
            s += &format!(
                "components  {} found, {removed} -> {}, {} smaller than {} px -> {}, {} without a circle -> {} circles ({} fit, mean radius {:.2} px)\n",
                c.total,
                c.after_boundary,
                c.small,
                r.min_area_px,
                c.after_min_area,
                c.fit_failed,
                c.kept,
                r.fit,
                r.mean_radius_px
            );
        }
        Some(sr) => {
            s += &format!(
                "components  {} found, {removed} -> {}, {} smaller than {} px -> {}\n",
                c.total, c.after_boundary, c.small, r.min_area_px, c.after_min_area,
            );
            let (q, sc) = (&sr.resolved, &sr.counts);
            s += &format!(
                "surf        {} octaves × {} scales from a {} px filter, sample {} px, magnified ×{}, threshold {}: {} maxima, {} dark, {} duplicates -> {} blobs (mean radius {:.2} px; {} started from their sample)\n",
                q.octaves,
                q.scales,
                q.initial,
                q.sample,
                q.upsample,
                sr.threshold,
                sc.maxima,
                sc.background,
                sc.duplicates,
                sc.kept,
                r.mean_radius_px,
                sc.unsettled
            );
        }
    }
    let d = &r.nn_px;
    s += &format!(
        "nn distance mean {:.3} px, median {:.3}, std {:.3}, min {:.3}, max {:.3} (n = {})\n",
        d.mean, d.median, d.std, d.min, d.max, d.count
    );
    s += &format!(
        "MMED        {:.3} px\nRAL         {:.5}\n",
        r.mmed_px, r.ral
    );
    if let (Some(l), Some(size)) = (r.length_mm, r.params.size_mm) {
        s += &format!("length      {l:.3} mm (RAL × {size} mm)\n");
    }
    let tm = &r.timings_ms;
    s += &format!(
        "time        {:.2} ms (threshold {:.2}, label {:.2}, filter {:.2}, {} {:.2}, nn {:.2})\n",
        tm.total,
        tm.threshold,
        tm.label,
        tm.filter,
        if r.surf.is_some() { "surf" } else { "fit" },
        tm.fit,
        tm.nn
    );
    s
}

fn pooled_summary(r: &PooledReport) -> String {
    let mut s = format!(
        "source      {} ({} slices, {} skipped, {} circles)\n",
        r.source, r.slices, r.skipped, r.circles
    );
    let d = &r.nn_px;
    s += &format!(
        "nn distance mean {:.3} px, median {:.3}, std {:.3} (n = {}, pooled)\n",
        d.mean, d.median, d.std, d.count
    );
    s += &format!(
        "MMED        {:.3} px\nRAL         {:.5} pooled; per slice {:.5} ± {:.5}\n",
        r.mmed_px, r.ral, r.ral_per_slice_mean, r.ral_per_slice_std
    );
    if let Some(l) = r.length_mm {
        s += &format!("length      {l:.3} mm\n");
    }
    s += "slice       RAL      circles\n";
    for p in &r.per_slice {
        match p.ral {
            Some(v) => s += &format!("{:5} {:12.5} {:8}\n", p.plane, v, p.circles),
            None => s += &format!("{:5}      skipped (fewer than 2 circles)\n", p.plane),
        }
    }
    s
}

fn run_sweep_cmd(a: SweepArgs) -> Result<(), CliError> {
    let m = &a.method;
    m.shared.start_threads()?;
    for c in &a.chart {
        let ext = c
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("png" | "svg")) {
            return Err(input(format!(
                "--chart {}: the chart file must end in .png or .svg",
                c.display()
            )));
        }
    }
    let params = SweepParams {
        exponents: a.exponents.clone(),
        realizations: a.realizations,
        n: a.n,
        dim: a.dim,
        slice: match a.slices {
            Some(ax) => SliceMode::All(ax),
            None => SliceMode::Single(a.slice),
        },
        convention: a.convention,
        seed: a.seed,
        mmed: method_params(m),
    };
    mmed::sweep::check_sweep(&params)?;
    let bar = if m.shared.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new((params.exponents.len() * params.realizations) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "mmed sweep {bar:40} {pos}/{len} fields {elapsed}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    };
    let rep = run_sweep(&params, &mut |d, _| bar.set_position(d as u64)).map_err(|e| match e {
        MmedError::Io(m) => CliError::Run(m),
        other => CliError::Input(other.to_string()),
    })?;
    bar.finish_and_clear();
    if let Some(p) = &a.csv {
        write_text(p, &sweep_csv(&rep))?;
    }
    let json = serde_json::to_string_pretty(&rep).map_err(|e| CliError::Run(e.to_string()))?;
    if let Some(o) = &a.output {
        write_text(o, &(json.clone() + "\n"))?;
    }
    if m.shared.json {
        println!("{json}");
    } else {
        print!("{}", sweep_table(&rep));
        log(
            m.shared.quiet,
            &format!(
                "generating {:.2} s, measuring {:.2} s",
                rep.generate_s, rep.measure_s
            ),
        );
    }
    if !a.chart.is_empty() && rep.rows.iter().all(|r| r.ok == 0) {
        return Err(CliError::Run(
            "no exponent left a measurable realization, so no chart was written".into(),
        ));
    }
    for c in &a.chart {
        sweep_chart(&rep).save(c)?;
        log(m.shared.quiet, &format!("chart written to {}", c.display()));
    }
    Ok(())
}
