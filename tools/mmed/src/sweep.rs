//! `mmed sweep`: the RAL of `rfgen` random fields over a list of spectral exponents a (the
//! analogue of the seed's Table 1).
//!
//! For each exponent a and realization r a field is generated with
//! [`rfgen::random::FieldGenerator`] (plans reused across realizations) from the seed
//! `rfgen::random::realization_seed(seed, r)` and measured. The same R seeds are used for
//! every a (common random numbers): the white noise of realization r is the same for every
//! exponent, so differences between rows come from a, not from the noise. Realizations in
//! which fewer than two blobs survive are counted as failed and left out of the mean.

use serde::Serialize;

use rfgen::random::{FieldGenerator, RandomParams, realization_seed};
use rfgen::spectrum::Convention;

use crate::MmedError;
use crate::input::{Axis, Slice, SliceSpec};
use crate::measure::{DistanceStats, MmedParams, measure_mmed, measure_pooled};

/// Which part of a 3D field is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SliceMode {
    /// One slice.
    Single(SliceSpec),
    /// Every slice along the axis, pooled.
    All(Axis),
}

impl Serialize for SliceMode {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SliceMode::Single(sp) => s.serialize_str(&format!("{}:{}", sp.axis.name(), sp.pos)),
            SliceMode::All(a) => s.serialize_str(&format!("all {}", a.name())),
        }
    }
}

/// The seed's exponents: 1.0, 1.5, …, 3.5.
pub const DEFAULT_EXPONENTS: [f64; 6] = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5];

/// Parameters of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepParams {
    /// Spectral exponents a of p(k) = 1/k^a. Default [`DEFAULT_EXPONENTS`].
    pub exponents: Vec<f64>,
    /// Realizations per exponent (≥ 1). Default 8.
    pub realizations: usize,
    /// Lattice points per side (≥ 8). Default 512.
    pub n: usize,
    /// 2 (n × n fields) or 3 (n × n × n fields, measured on `slice`). Default 2.
    pub dim: u8,
    /// For 3D fields, the slice(s) measured. Default `z:0.5`.
    pub slice: SliceMode,
    /// Spectrum convention of rfgen. Default amplitude.
    #[serde(serialize_with = "ser_convention")]
    pub convention: Convention,
    /// Run seed. Default 1.
    pub seed: u64,
    /// Measurement parameters.
    pub mmed: MmedParams,
}

fn ser_convention<S: serde::Serializer>(c: &Convention, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(c.name())
}

impl Default for SweepParams {
    fn default() -> Self {
        Self {
            exponents: DEFAULT_EXPONENTS.to_vec(),
            realizations: 8,
            n: 512,
            dim: 2,
            slice: SliceMode::Single(SliceSpec {
                axis: Axis::Z,
                pos: 0.5,
            }),
            convention: Convention::Amplitude,
            seed: 1,
            mmed: MmedParams::default(),
        }
    }
}

/// One row of the table: an exponent and its RAL statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// Spectral exponent.
    pub a: f64,
    /// Mean RAL over the measured realizations (NaN → `null` when none).
    pub ral_mean: f64,
    /// Sample standard deviation of the RAL.
    pub ral_std: f64,
    /// Realizations measured.
    pub ok: usize,
    /// Realizations with fewer than two blobs.
    pub failed: usize,
    /// Mean number of circles per realization.
    pub circles_mean: f64,
    /// Mean MMED in pixels.
    pub mmed_px_mean: f64,
    /// Mean RAL × the specimen side, mm, when `--size` was given.
    pub length_mm: Option<f64>,
    /// RAL of each realization (`None` when it failed).
    pub ral: Vec<Option<f64>>,
}

/// The result of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    /// The parameters.
    pub params: SweepParams,
    /// One row per exponent, in the given order.
    pub rows: Vec<SweepRow>,
    /// Wall time generating fields, seconds.
    pub generate_s: f64,
    /// Wall time measuring, seconds.
    pub measure_s: f64,
}

/// Validates the sweep parameters.
pub fn check_sweep(p: &SweepParams) -> Result<(), MmedError> {
    let bad = |name, value: String, why: &str| {
        Err(MmedError::BadParameter {
            name,
            value,
            why: why.into(),
        })
    };
    if p.exponents.is_empty() {
        return bad(
            "a",
            String::new(),
            "give at least one exponent, e.g. 1,1.5,2",
        );
    }
    if let Some(a) = p.exponents.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
        return bad("a", a.to_string(), "exponents must be finite and >= 0");
    }
    if p.realizations == 0 {
        return bad("realizations", "0".into(), "need at least 1");
    }
    if p.n < 8 {
        return bad(
            "n",
            p.n.to_string(),
            "fields need at least 8 points per side",
        );
    }
    if p.dim != 2 && p.dim != 3 {
        return bad("dim", p.dim.to_string(), "use 2 or 3");
    }
    if p.dim == 3 && p.n > 512 {
        return bad(
            "n",
            p.n.to_string(),
            "3D sweeps are limited to n <= 512 (memory)",
        );
    }
    if p.dim == 2 && p.n > 16384 {
        return bad("n", p.n.to_string(), "2D sweeps are limited to n <= 16384");
    }
    crate::measure::check_params(&p.mmed)
}

/// Runs a sweep. `progress(done, total)` is called after each realization.
///
/// # Errors
/// Invalid parameters; errors other than too few blobs in a realization.
pub fn run_sweep(
    p: &SweepParams,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SweepReport, MmedError> {
    check_sweep(p)?;
    let shape = if p.dim == 2 { [p.n, p.n, 1] } else { [p.n; 3] };
    let total = p.exponents.len() * p.realizations;
    let (mut gen_s, mut meas_s) = (0.0, 0.0);
    let mut rows = Vec::with_capacity(p.exponents.len());
    let mut done = 0;
    for &a in &p.exponents {
        let mut generator = FieldGenerator::new(
            shape,
            RandomParams {
                a,
                convention: p.convention,
                ..Default::default()
            },
        )
        .map_err(|e| MmedError::BadParameter {
            name: "a",
            value: a.to_string(),
            why: e.to_string(),
        })?;
        let mut rals = Vec::with_capacity(p.realizations);
        let (mut circles, mut mmed_px, mut ok) = (0usize, 0.0f64, 0usize);
        for r in 0..p.realizations as u64 {
            let t0 = std::time::Instant::now();
            let field = generator.generate(realization_seed(p.seed, r), r);
            let t1 = std::time::Instant::now();
            let name = format!("a = {a}, realization {r}");
            let result = if p.dim == 2 {
                let s = Slice::from_field(&field, None, &name)?;
                measure_mmed(&s, &p.mmed).map(|m| (m.report.ral, m.report.mmed_px, m.circles.len()))
            } else {
                match p.slice {
                    SliceMode::Single(spec) => {
                        let s = Slice::from_field(&field, Some(spec), &name)?;
                        measure_mmed(&s, &p.mmed)
                            .map(|m| (m.report.ral, m.report.mmed_px, m.circles.len()))
                    }
                    SliceMode::All(axis) => {
                        let slices = Slice::all_planes(&field, axis, &name)?;
                        measure_pooled(&slices, &p.mmed, &name)
                            .map(|m| (m.ral, m.mmed_px, m.circles))
                    }
                }
            };
            meas_s += t1.elapsed().as_secs_f64();
            gen_s += (t1 - t0).as_secs_f64();
            match result {
                Ok((ral, px, nc)) => {
                    rals.push(Some(ral));
                    circles += nc;
                    mmed_px += px;
                    ok += 1;
                }
                Err(MmedError::TooFewBlobs { .. } | MmedError::TooFewSurfBlobs { .. }) => {
                    rals.push(None)
                }
                Err(e) => return Err(e),
            }
            done += 1;
            progress(done, total);
        }
        let vals: Vec<f64> = rals.iter().flatten().copied().collect();
        let st = DistanceStats::of(&vals);
        let (mean, std) = if ok > 0 {
            (st.mean, st.std)
        } else {
            (f64::NAN, f64::NAN)
        };
        rows.push(SweepRow {
            a,
            ral_mean: mean,
            ral_std: std,
            ok,
            failed: p.realizations - ok,
            circles_mean: if ok > 0 {
                circles as f64 / ok as f64
            } else {
                0.0
            },
            mmed_px_mean: if ok > 0 {
                mmed_px / ok as f64
            } else {
                f64::NAN
            },
            length_mm: p.mmed.size_mm.filter(|_| ok > 0).map(|d| mean * d),
            ral: rals,
        });
    }
    Ok(SweepReport {
        params: p.clone(),
        rows,
        generate_s: gen_s,
        measure_s: meas_s,
    })
}

/// The chart of a sweep: RAL mean ± std against a, with each realization as a light dot.
pub fn sweep_chart(rep: &SweepReport) -> ldpm_formats::chart::Chart {
    use ldpm_formats::chart::{Chart, Series};
    let p = &rep.params;
    let good: Vec<&SweepRow> = rep.rows.iter().filter(|r| r.ok > 0).collect();
    let mut chart = Chart::new(&format!(
        "MMED: RAL against a ({}D, n = {}, {} realizations, {} convention)",
        p.dim,
        p.n,
        p.realizations,
        p.convention.name()
    ))
    .x_label("spectral exponent a of p(k) = 1/k^a [-]")
    .y_label("relative autocorrelation length RAL [-]");
    // realizations underneath, the mean on top
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for r in &rep.rows {
        for v in r.ral.iter().flatten() {
            xs.push(r.a);
            ys.push(*v);
        }
    }
    if !xs.is_empty() {
        chart = chart.series(
            Series::markers("realizations", xs, ys)
                .with_color([150, 150, 150])
                .with_marker_size(2),
        );
    }
    chart = chart.series(
        Series::line_markers(
            "mean ± std",
            good.iter().map(|r| r.a).collect(),
            good.iter().map(|r| r.ral_mean).collect(),
        )
        .with_y_err(good.iter().map(|r| r.ral_std).collect()),
    );
    chart
}

/// The table as text: `a  RAL mean  std  ok/R  circles  MMED px`.
pub fn sweep_table(rep: &SweepReport) -> String {
    let size = rep.params.mmed.size_mm;
    let mut s = String::from("    a   RAL mean    RAL std   ok/R   circles   MMED [px]");
    if let Some(d) = size {
        s.push_str(&format!("   length [mm] (d = {d} mm)"));
    }
    s.push('\n');
    for r in &rep.rows {
        if r.ok == 0 {
            s.push_str(&format!(
                "{:5.2}          -          -   0/{:<3}   no realization left enough blobs (structure at the box scale)\n",
                r.a, r.failed
            ));
            continue;
        }
        s.push_str(&format!(
            "{:5.2} {:10.5} {:10.5} {:>3}/{:<3} {:9.1} {:11.2}",
            r.a,
            r.ral_mean,
            r.ral_std,
            r.ok,
            r.ok + r.failed,
            r.circles_mean,
            r.mmed_px_mean
        ));
        if let Some(l) = r.length_mm {
            s.push_str(&format!(" {l:13.2}"));
        }
        s.push('\n');
    }
    s
}

/// The table as CSV (`a,ral_mean,ral_std,ok,failed,circles_mean,mmed_px_mean,length_mm`;
/// NaN for exponents without a measured realization, empty length without `--size`).
pub fn sweep_csv(rep: &SweepReport) -> String {
    let mut s = String::from("a,ral_mean,ral_std,ok,failed,circles_mean,mmed_px_mean,length_mm\n");
    for r in &rep.rows {
        let l = r.length_mm.map(|v| v.to_string()).unwrap_or_default();
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{l}\n",
            r.a, r.ral_mean, r.ral_std, r.ok, r.failed, r.circles_mean, r.mmed_px_mean
        ));
    }
    s
}
