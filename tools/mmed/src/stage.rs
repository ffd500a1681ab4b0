//! The stage: a [`MeasureJob`] or a [`SweepJob`] in, `measure` or `sweep`, the report out
//! (and its files written). Progress and log lines go to an [`Observer`].

use std::io::Write;
use std::path::{Path, PathBuf};

use ldpm_formats::container::write_atomic;
use ldpm_formats::stage::{Event, Observer};

use crate::input::{Axis, Slice, SliceSpec};
use crate::measure::{Boundary, Measurement, MmedParams, PooledReport, measure_pooled};
use crate::sweep::{SweepParams, SweepReport, run_sweep, sweep_chart, sweep_csv};
use crate::threshold::Phase;
use crate::{MmedError, measure_mmed, overlay};

/// One measurement: the input, how to slice it, the method, and the files wanted.
#[derive(Debug, Clone)]
pub struct MeasureJob {
    /// A `.field` (2D, or 3D with a slice) or an 8/16-bit grayscale PNG.
    pub input: PathBuf,
    /// 3D fields: the one slice measured.
    pub slice: Option<SliceSpec>,
    /// 3D fields: every slice normal to this axis, pooled.
    pub slices: Option<Axis>,
    /// The method.
    pub params: MmedParams,
    /// The overlay PNG (one slice only).
    pub overlay: Option<PathBuf>,
    /// Overlay magnification (0: automatic).
    pub overlay_scale: u32,
    /// The circle table (one slice only).
    pub circles: Option<PathBuf>,
    /// The JSON report.
    pub output: Option<PathBuf>,
}

/// What a measurement gives: one slice or a pool of slices.
#[derive(Debug)]
pub enum Measured {
    /// One slice (or image).
    Single(Box<Measurement>),
    /// Every slice along an axis.
    Pooled(Box<PooledReport>),
}

/// The outcome of a [`MeasureJob`]: the measurement and its JSON report.
#[derive(Debug)]
pub struct MeasureOutcome {
    /// The measurement.
    pub measured: Measured,
    /// The JSON report (as written to the job's `output`).
    pub json: String,
}

impl MeasureOutcome {
    /// The text summary.
    pub fn summary(&self) -> String {
        match &self.measured {
            Measured::Single(m) => summary(m),
            Measured::Pooled(p) => pooled_summary(p),
        }
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), MmedError> {
    write_atomic(path, |w| w.write_all(text.as_bytes())).map_err(|e| MmedError::Io(e.to_string()))
}

fn is_png(path: &Path) -> Result<bool, MmedError> {
    let mut f = std::fs::File::open(path).map_err(|e| {
        MmedError::BadInput(format!(
            "{}: {e}; give an existing .field or .png",
            path.display()
        ))
    })?;
    let mut magic = [0u8; 8];
    let n = std::io::Read::read(&mut f, &mut magic).unwrap_or(0);
    Ok(n == 8 && magic == *b"\x89PNG\r\n\x1a\n")
}

/// Measures the job's input and writes the files it asks for.
pub fn measure(job: &MeasureJob, observer: &mut dyn Observer) -> Result<MeasureOutcome, MmedError> {
    let params = &job.params;
    crate::measure::check_params(params)?;
    for p in [&job.overlay, &job.circles, &job.output]
        .into_iter()
        .flatten()
    {
        ldpm_formats::container::check_file_output(p).map_err(MmedError::BadInput)?;
    }
    let name = job.input.display().to_string();
    let sliced = job.slice.is_some() || job.slices.is_some();
    if is_png(&job.input)? {
        if sliced {
            return Err(MmedError::SliceOfImage(name));
        }
        return single(job, &Slice::load_png(&job.input)?, observer);
    }
    let field = Slice::load_field(&job.input)?.value;
    if let Some(axis) = job.slices {
        if job.overlay.is_some() || job.circles.is_some() {
            return Err(MmedError::PooledOutputs);
        }
        let slices = Slice::all_planes(&field, axis, &name)?;
        observer.event(Event::Info(&format!(
            "measuring {} slices normal to {}",
            slices.len(),
            axis.name()
        )));
        let rep = measure_pooled(&slices, params, &name)?;
        let json =
            ldpm_formats::report::to_json_text(&rep).map_err(|e| MmedError::Io(e.to_string()))?;
        if let Some(o) = &job.output {
            write_text(o, &(json.clone() + "\n"))?;
        }
        return Ok(MeasureOutcome {
            measured: Measured::Pooled(Box::new(rep)),
            json,
        });
    }
    if field.dim == 3 && job.slice.is_none() {
        return Err(MmedError::NeedsSlice {
            source_desc: name,
            shape: field.shape,
        });
    }
    single(job, &Slice::from_field(&field, job.slice, &name)?, observer)
}

fn single(
    job: &MeasureJob,
    slice: &Slice,
    observer: &mut dyn Observer,
) -> Result<MeasureOutcome, MmedError> {
    let meas = measure_mmed(slice, &job.params)?;
    if let Some(p) = &job.overlay {
        let scale = match job.overlay_scale {
            0 => overlay::auto_scale(slice.width, slice.height),
            s => s,
        };
        overlay::write_overlay(p, slice, &meas, scale)?;
        observer.event(Event::Info(&format!("overlay written to {}", p.display())));
    }
    if let Some(p) = &job.circles {
        write_text(p, &circles_csv(&meas))?;
    }
    let json = report_json(&meas)?;
    if let Some(o) = &job.output {
        write_text(o, &(json.clone() + "\n"))?;
    }
    Ok(MeasureOutcome {
        measured: Measured::Single(Box::new(meas)),
        json,
    })
}

/// A sweep of RAL against a, and the files wanted.
#[derive(Debug, Clone)]
pub struct SweepJob {
    /// The sweep.
    pub params: SweepParams,
    /// Charts (`.png` or `.svg`).
    pub charts: Vec<PathBuf>,
    /// The table as CSV.
    pub csv: Option<PathBuf>,
    /// The JSON report.
    pub output: Option<PathBuf>,
}

/// Runs the sweep and writes its files; returns the report and its JSON text.
pub fn sweep(
    job: &SweepJob,
    observer: &mut dyn Observer,
) -> Result<(SweepReport, String), MmedError> {
    for c in &job.charts {
        let ext = c
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("png" | "svg")) {
            return Err(MmedError::ChartName(c.clone()));
        }
    }
    crate::sweep::check_sweep(&job.params)?;
    for p in job.charts.iter().chain(&job.csv).chain(&job.output) {
        ldpm_formats::container::check_file_output(p).map_err(MmedError::BadInput)?;
    }
    let rep = run_sweep(&job.params, &mut |done, total| {
        observer.event(Event::Progress {
            fraction: done as f64 / total.max(1) as f64,
            status: &format!("{done}/{total} fields"),
        })
    })?;
    if let Some(p) = &job.csv {
        write_text(p, &sweep_csv(&rep))?;
    }
    let json = serde_json::to_string_pretty(&rep).map_err(|e| MmedError::Io(e.to_string()))?;
    if let Some(o) = &job.output {
        write_text(o, &(json.clone() + "\n"))?;
    }
    observer.event(Event::Info(&format!(
        "generating {:.2} s, measuring {:.2} s",
        rep.generate_s, rep.measure_s
    )));
    if !job.charts.is_empty() && rep.rows.iter().all(|r| r.ok == 0) {
        return Err(MmedError::Io(
            "no exponent left a measurable realization, so no chart was written".into(),
        ));
    }
    for c in &job.charts {
        sweep_chart(&rep).save(c).map_err(|e| {
            MmedError::Io(match e {
                ldpm_formats::chart::ChartError::Io(io) => io.to_string(),
                other => format!("{}: {other}", c.display()),
            })
        })?;
        observer.event(Event::Info(&format!("chart written to {}", c.display())));
    }
    Ok((rep, json))
}

/// The JSON report of one measurement: the report and its circles.
pub fn report_json(m: &Measurement) -> Result<String, MmedError> {
    let file = ldpm_formats::report::mmed::MmedReportFile {
        report: m.report.clone(),
        circles: m.circles.clone(),
    };
    ldpm_formats::report::to_json_text(&file).map_err(|e| MmedError::Io(e.to_string()))
}

/// The circles as CSV (x, y, r, area, label, nearest neighbour, distance, SURF response and scale).
pub fn circles_csv(m: &Measurement) -> String {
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

/// The text summary `mmed` prints for one measurement.
pub fn summary(m: &Measurement) -> String {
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

/// The text summary `mmed` prints for pooled slices.
pub fn pooled_summary(r: &PooledReport) -> String {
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
