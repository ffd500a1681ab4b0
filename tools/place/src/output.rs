//! Output files: the `.particles` artifact, the `.vtp` point cloud, the JSON report and the
//! sieve plot. Every file is written atomically (through `ldpm_formats::write_atomic`).

use std::io::Write;
use std::path::Path;

use ldpm_formats::chart::{Chart, LegendPosition, Series};
use ldpm_formats::container::write_atomic;

use crate::error::PlaceError;
use crate::grading::Fuller;
use crate::report::Report;
use crate::run::Outcome;

fn out_err(e: impl std::fmt::Display) -> PlaceError {
    PlaceError::Output(e.to_string())
}

/// Saves the artifact; returns its payload checksum.
pub fn write_particles(path: &Path, o: &Outcome) -> Result<u64, PlaceError> {
    ldpm_formats::save(path, &o.provenance, &o.particles).map_err(out_err)
}

/// Writes the point cloud as `.vtp` (PolyData) or `.vtu` (UnstructuredGrid, for meshio), by
/// the extension.
pub fn write_vtp(path: &Path, o: &Outcome) -> Result<(), PlaceError> {
    ldpm_formats::vtk::points::write_particles_vtk(path, &o.particles).map_err(out_err)
}

/// Writes the report as pretty JSON (with its `format_version`, keys in alphabetical order).
pub fn write_report(path: &Path, r: &Report) -> Result<(), PlaceError> {
    let text = ldpm_formats::report::to_json_text(r).map_err(out_err)?;
    write_atomic(path, |w| {
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })
    .map_err(out_err)
}

/// The sieve chart: the target Fuller curve (volume passing, all aggregate) from d_0/8 to
/// d_a, and the reached curve of the placed particles over `[d_0, d_a]` (it starts at the
/// lumped fine share F(d_0)).
pub fn sieve_chart(r: &Report, grading: &Fuller) -> Chart {
    let lo = grading.d0 / 8.0;
    let n = 60;
    let xs: Vec<f64> = (0..=n)
        .map(|k| (lo.ln() + (grading.da.ln() - lo.ln()) * k as f64 / n as f64).exp())
        .collect();
    let ys: Vec<f64> = xs.iter().map(|&d| grading.passing(d)).collect();
    Chart::new(&format!(
        "Sieve curve: {} ({}), {} particles",
        r.specimen, r.scheme, r.volume.particles_placed
    ))
    .x_label("sieve size d [mm]")
    .y_label("volume fraction passing [-]")
    .log_x()
    .y_range(0.0, 1.0)
    .legend(LegendPosition::UpperLeft)
    .series(Series::line(
        &format!("Fuller target, n = {}", grading.n),
        xs,
        ys,
    ))
    .series(Series::line_markers(
        &format!("placed (d ≥ d0 = {} mm)", grading.d0),
        r.sieve.iter().map(|p| p.size).collect(),
        r.sieve.iter().map(|p| p.reached).collect(),
    ))
}

/// Writes the sieve chart as PNG or SVG (by the extension).
pub fn write_sieve_plot(path: &Path, r: &Report, grading: &Fuller) -> Result<(), PlaceError> {
    sieve_chart(r, grading).save(path).map_err(out_err)
}
