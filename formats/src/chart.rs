//! Small, hermetic charts for reports: line / marker / bar series with optional error bars,
//! written as PNG or SVG.
//!
//! Used by `mmed sweep` (RAL against the spectral exponent), `place` (sieve curves), `mcstats`
//! and the accuracy studies. The charts are drawn with plotters on its pure-Rust backends and
//! the DejaVu Sans font embedded in the binary (crate `dejavu`), so rendering needs no system
//! fonts or C libraries and gives byte-identical files on every machine.
//!
//! ```
//! use ldpm_formats::chart::{Chart, Series};
//! let chart = Chart::new("RAL against a")
//!     .x_label("spectral exponent a [-]")
//!     .y_label("RAL [-]")
//!     .series(
//!         Series::line_markers("mean ± std", vec![1.0, 2.0, 3.0], vec![0.02, 0.05, 0.09])
//!             .with_y_err(vec![0.002, 0.004, 0.01]),
//!     );
//! let svg = chart.to_svg().unwrap();
//! assert!(svg.starts_with("<svg"));
//! let png = chart.to_png().unwrap(); // encoded PNG bytes
//! assert_eq!(&png[1..4], b"PNG");
//! // chart.save("ral.png")? and chart.save("ral.svg")? write atomically.
//! ```
//!
//! Everything is plain data with public fields and builder methods; [`Chart::save`] picks the
//! format from the extension. [`write_png_rgb`] / [`write_png_gray`] save raw images (for
//! overlays drawn by the tools themselves) through the same atomic writer.

use std::fmt;
use std::io::Write;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;

use crate::container::write_atomic;

/// Okabe–Ito colour-blind-safe palette (black last), cycled for series without a colour.
pub const PALETTE: [[u8; 3]; 8] = [
    [0, 114, 178],   // blue
    [213, 94, 0],    // vermillion
    [0, 158, 115],   // bluish green
    [204, 121, 167], // reddish purple
    [230, 159, 0],   // orange
    [86, 180, 233],  // sky blue
    [240, 228, 66],  // yellow
    [0, 0, 0],       // black
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum SeriesKind {
    /// A polyline through the points in the given order.
    Line,
    /// A filled circle at each point.
    Markers,
    /// Polyline and markers.
    LineMarkers,
    /// A bar per point from the axis baseline (0, or the lower axis end when that is above
    /// 0 or the axis is logarithmic) to `y`, centred at `x`; `width` in x units.
    Bars {
        /// Bar width, x units.
        width: f64,
    },
}

/// One data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; series with an empty name get no legend entry.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Optional vertical error bars as absolute `[low, high]` ordinates per point.
    pub y_bounds: Option<Vec<[f64; 2]>>,
    /// How the series is drawn.
    pub kind: SeriesKind,
    /// RGB colour; `None` takes the next [`PALETTE`] entry.
    pub color: Option<[u8; 3]>,
    /// Line width in pixels (default 2).
    pub line_width: u32,
    /// Marker radius in pixels (default 4).
    pub marker_size: u32,
}

impl Series {
    /// A series of the given kind.
    pub fn new(name: &str, x: Vec<f64>, y: Vec<f64>, kind: SeriesKind) -> Self {
        Self {
            name: name.to_owned(),
            x,
            y,
            y_bounds: None,
            kind,
            color: None,
            line_width: 2,
            marker_size: 4,
        }
    }

    /// A polyline.
    pub fn line(name: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(name, x, y, SeriesKind::Line)
    }

    /// Markers only (a scatter plot).
    pub fn markers(name: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(name, x, y, SeriesKind::Markers)
    }

    /// Polyline with markers.
    pub fn line_markers(name: &str, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(name, x, y, SeriesKind::LineMarkers)
    }

    /// Bars of `width` (x units) centred at each `x` (a histogram when `x` are bin centres).
    pub fn bars(name: &str, x: Vec<f64>, y: Vec<f64>, width: f64) -> Self {
        Self::new(name, x, y, SeriesKind::Bars { width })
    }

    /// Symmetric error bars: `y ± err` (one half-width per point).
    pub fn with_y_err(mut self, err: Vec<f64>) -> Self {
        // A length mismatch is reported by the renderer (`ChartError::LengthMismatch`).
        let b = err
            .iter()
            .enumerate()
            .map(|(i, &e)| {
                let y = self.y.get(i).copied().unwrap_or(f64::NAN);
                [y - e, y + e]
            })
            .collect();
        self.y_bounds = Some(b);
        self
    }

    /// Asymmetric error bars given as absolute lower and upper ordinates per point.
    pub fn with_y_bounds(mut self, low: Vec<f64>, high: Vec<f64>) -> Self {
        let n = low.len().max(high.len());
        self.y_bounds = Some(
            (0..n)
                .map(|i| {
                    [
                        low.get(i).copied().unwrap_or(f64::NAN),
                        high.get(i).copied().unwrap_or(f64::NAN),
                    ]
                })
                .collect(),
        );
        self
    }

    /// Sets the colour.
    pub fn with_color(mut self, rgb: [u8; 3]) -> Self {
        self.color = Some(rgb);
        self
    }

    /// Sets the line width (pixels).
    pub fn with_line_width(mut self, px: u32) -> Self {
        self.line_width = px;
        self
    }

    /// Sets the marker radius (pixels).
    pub fn with_marker_size(mut self, px: u32) -> Self {
        self.marker_size = px;
        self
    }
}

/// A 2D chart: title, axis labels, ranges and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title drawn above the plot.
    pub title: String,
    /// x-axis label (give the unit, e.g. `"a [-]"`).
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// Image width in pixels (default 800).
    pub width: u32,
    /// Image height in pixels (default 560).
    pub height: u32,
    /// Fixed x range; `None` fits the data (5 % padding).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` fits the data (5 % padding).
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic x axis (all x must be > 0).
    pub x_log: bool,
    /// Logarithmic y axis (all y and error bounds must be > 0).
    pub y_log: bool,
    /// Where the legend goes (default upper left).
    pub legend: LegendPosition,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

/// Legend placement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendPosition {
    /// Inside the plot, upper left.
    UpperLeft,
    /// Inside the plot, upper right.
    UpperRight,
    /// Inside the plot, lower left.
    LowerLeft,
    /// Inside the plot, lower right.
    LowerRight,
    /// No legend.
    None,
}

/// Why a chart could not be drawn or written.
#[derive(Debug)]
#[non_exhaustive]
pub enum ChartError {
    /// No series has a point.
    Empty,
    /// A series' `x`, `y` (and error bounds) differ in length.
    LengthMismatch {
        /// Series name.
        series: String,
    },
    /// A value is NaN or infinite.
    NonFinite {
        /// Series name.
        series: String,
    },
    /// A value is ≤ 0 on a logarithmic axis.
    NonPositiveOnLogAxis {
        /// Series name.
        series: String,
        /// `"x"` or `"y"`.
        axis: &'static str,
    },
    /// A fixed range is empty, reversed, non-finite or (log axis) not positive.
    BadRange(&'static str),
    /// The file extension is neither `png` nor `svg`.
    UnknownFormat(String),
    /// The image is empty, too large or the buffer has the wrong size.
    BadImage(String),
    /// plotters or the PNG encoder failed.
    Draw(String),
    /// The file could not be written.
    Io(crate::Error),
}

impl fmt::Display for ChartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ChartError::Empty => write!(f, "chart has no data points"),
            ChartError::LengthMismatch { series } => {
                write!(
                    f,
                    "chart series '{series}': x, y and error bounds differ in length"
                )
            }
            ChartError::NonFinite { series } => {
                write!(f, "chart series '{series}' has a NaN or infinite value")
            }
            ChartError::NonPositiveOnLogAxis { series, axis } => write!(
                f,
                "chart series '{series}' has a value <= 0 on the logarithmic {axis} axis"
            ),
            ChartError::BadRange(axis) => write!(
                f,
                "chart {axis} range must be finite with low < high (and > 0 on a log axis)"
            ),
            ChartError::UnknownFormat(p) => {
                write!(f, "{p}: chart files must end in .png or .svg")
            }
            ChartError::BadImage(m) => write!(f, "image: {m}"),
            ChartError::Draw(m) => write!(f, "drawing the chart failed: {m}"),
            ChartError::Io(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ChartError {}

impl From<crate::Error> for ChartError {
    fn from(e: crate::Error) -> Self {
        ChartError::Io(e)
    }
}

impl From<ChartError> for crate::cli::CliError {
    /// A failed write is a run failure (exit 1); bad chart data is an input error (exit 2).
    fn from(e: ChartError) -> Self {
        match e {
            ChartError::Io(io) => io.into(),
            ChartError::Draw(_) => crate::cli::CliError::Run(e.to_string()),
            other => crate::cli::CliError::Input(other.to_string()),
        }
    }
}

impl Default for Chart {
    fn default() -> Self {
        Self {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            width: 800,
            height: 560,
            x_range: None,
            y_range: None,
            x_log: false,
            y_log: false,
            legend: LegendPosition::UpperLeft,
            series: Vec::new(),
        }
    }
}

impl Chart {
    /// An empty chart with a title and the default size (800 × 560 px).
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_owned(),
            ..Self::default()
        }
    }

    /// Sets the x-axis label.
    pub fn x_label(mut self, s: &str) -> Self {
        self.x_label = s.to_owned();
        self
    }

    /// Sets the y-axis label.
    pub fn y_label(mut self, s: &str) -> Self {
        self.y_label = s.to_owned();
        self
    }

    /// Sets the image size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    /// Fixes the x range.
    pub fn x_range(mut self, low: f64, high: f64) -> Self {
        self.x_range = Some((low, high));
        self
    }

    /// Fixes the y range.
    pub fn y_range(mut self, low: f64, high: f64) -> Self {
        self.y_range = Some((low, high));
        self
    }

    /// Makes the x axis logarithmic.
    pub fn log_x(mut self) -> Self {
        self.x_log = true;
        self
    }

    /// Makes the y axis logarithmic.
    pub fn log_y(mut self) -> Self {
        self.y_log = true;
        self
    }

    /// Sets the legend position.
    pub fn legend(mut self, pos: LegendPosition) -> Self {
        self.legend = pos;
        self
    }

    /// Adds a series.
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Renders to raw RGB8 pixels (`width · height · 3` bytes, rows top to bottom).
    pub fn to_rgb(&self) -> Result<Vec<u8>, ChartError> {
        let ranges = self.check()?;
        let mut buf = vec![0u8; checked_len(self.width, self.height, 3)?];
        {
            let root =
                BitMapBackend::with_buffer(&mut buf, (self.width, self.height)).into_drawing_area();
            self.draw(root, ranges)?;
        }
        Ok(buf)
    }

    /// Renders to an encoded PNG file image.
    pub fn to_png(&self) -> Result<Vec<u8>, ChartError> {
        let rgb = self.to_rgb()?;
        encode_png(
            self.width,
            self.height,
            &rgb,
            image::ExtendedColorType::Rgb8,
        )
    }

    /// Renders to an SVG document.
    pub fn to_svg(&self) -> Result<String, ChartError> {
        let ranges = self.check()?;
        checked_len(self.width, self.height, 1)?;
        let mut s = String::new();
        {
            let root =
                SVGBackend::with_string(&mut s, (self.width, self.height)).into_drawing_area();
            self.draw(root, ranges)?;
        }
        Ok(s)
    }

    /// Writes a PNG atomically.
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), ChartError> {
        let bytes = self.to_png()?;
        write_atomic(path.as_ref(), |w| w.write_all(&bytes))?;
        Ok(())
    }

    /// Writes an SVG atomically.
    pub fn save_svg(&self, path: impl AsRef<Path>) -> Result<(), ChartError> {
        let s = self.to_svg()?;
        write_atomic(path.as_ref(), |w| w.write_all(s.as_bytes()))?;
        Ok(())
    }

    /// Writes PNG or SVG, chosen by the extension (`.png` / `.svg`, any case).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), ChartError> {
        let path = path.as_ref();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => self.save_png(path),
            Some("svg") => self.save_svg(path),
            _ => Err(ChartError::UnknownFormat(path.display().to_string())),
        }
    }

    /// Validates the data and resolves both axis ranges.
    fn check(&self) -> Result<[(f64, f64); 2], ChartError> {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            let n = s.x.len();
            if s.y.len() != n || s.y_bounds.as_ref().is_some_and(|b| b.len() != n) {
                return Err(ChartError::LengthMismatch {
                    series: s.name.clone(),
                });
            }
            let bounds = s.y_bounds.iter().flatten().flatten();
            let width = match s.kind {
                SeriesKind::Bars { width } => width,
                _ => 0.0,
            };
            if s.x
                .iter()
                .chain(&s.y)
                .chain(bounds.clone())
                .any(|v| !v.is_finite())
                || !width.is_finite()
                || width < 0.0
            {
                return Err(ChartError::NonFinite {
                    series: s.name.clone(),
                });
            }
            let nonpos = |v: &f64| *v <= 0.0;
            if self.x_log && s.x.iter().map(|x| x - 0.5 * width).any(|x| nonpos(&x)) {
                return Err(ChartError::NonPositiveOnLogAxis {
                    series: s.name.clone(),
                    axis: "x",
                });
            }
            if self.y_log && s.y.iter().chain(bounds.clone()).any(nonpos) {
                return Err(ChartError::NonPositiveOnLogAxis {
                    series: s.name.clone(),
                    axis: "y",
                });
            }
            for &x in &s.x {
                xs.push(x - 0.5 * width);
                xs.push(x + 0.5 * width);
            }
            ys.extend(s.y.iter().chain(bounds).copied());
            if matches!(s.kind, SeriesKind::Bars { .. }) && !self.y_log && n > 0 {
                ys.push(0.0);
            }
        }
        if xs.is_empty() {
            return Err(ChartError::Empty);
        }
        let x = resolve_range(self.x_range, &xs, self.x_log, "x")?;
        let y = resolve_range(self.y_range, &ys, self.y_log, "y")?;
        Ok([x, y])
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
        [(x0, x1), (y0, y1)]: [(f64, f64); 2],
    ) -> Result<(), ChartError> {
        register_fonts()?;
        root.fill(&WHITE).map_err(draw_err)?;
        let mut b = ChartBuilder::on(&root);
        b.margin(16)
            .x_label_area_size(52)
            .y_label_area_size(78)
            .caption(&self.title, ("sans-serif", 22).into_font());
        match (self.x_log, self.y_log) {
            (false, false) => {
                let c = b.build_cartesian_2d(x0..x1, y0..y1).map_err(draw_err)?;
                self.plot(c, y0)?;
            }
            (true, false) => {
                let c = b
                    .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                    .map_err(draw_err)?;
                self.plot(c, y0)?;
            }
            (false, true) => {
                let c = b
                    .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                    .map_err(draw_err)?;
                self.plot(c, y0)?;
            }
            (true, true) => {
                let c = b
                    .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                    .map_err(draw_err)?;
                self.plot(c, y0)?;
            }
        }
        root.present().map_err(draw_err)?;
        Ok(())
    }

    fn plot<'a, DB, X, Y>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<X, Y>>,
        y_low: f64,
    ) -> Result<(), ChartError>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let fmt = |v: &f64| format_tick(*v);
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .label_style(("sans-serif", 15).into_font())
            .axis_desc_style(("sans-serif", 17).into_font())
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(210, 210, 210))
            .draw()
            .map_err(draw_err)?;

        let baseline = if self.y_log || y_low > 0.0 {
            y_low
        } else {
            0.0
        };
        let mut legend = false;
        let mut next_color = 0usize;
        for s in &self.series {
            let rgb = s.color.unwrap_or_else(|| {
                let c = PALETTE[next_color % PALETTE.len()];
                next_color += 1;
                c
            });
            let color = RGBColor(rgb[0], rgb[1], rgb[2]);
            let line = color.stroke_width(s.line_width.max(1));
            let pts: Vec<(f64, f64)> = s.x.iter().copied().zip(s.y.iter().copied()).collect();
            let (draw_line, draw_markers) = match s.kind {
                SeriesKind::Line => (true, false),
                SeriesKind::Markers => (false, true),
                SeriesKind::LineMarkers => (true, true),
                SeriesKind::Bars { .. } => (false, false),
            };
            if let SeriesKind::Bars { width } = s.kind {
                let h = 0.5 * width;
                chart
                    .draw_series(pts.iter().map(|&(x, y)| {
                        Rectangle::new([(x - h, baseline), (x + h, y)], color.mix(0.7).filled())
                    }))
                    .map_err(draw_err)?;
            }
            if draw_line {
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), line))
                    .map_err(draw_err)?;
            }
            if draw_markers {
                let r = s.marker_size;
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, r, color.filled())))
                    .map_err(draw_err)?;
            }
            if let Some(b) = &s.y_bounds {
                chart
                    .draw_series(pts.iter().zip(b).map(|(&(x, y), &[lo, hi])| {
                        ErrorBar::new_vertical(x, lo, y, hi, color.stroke_width(1), 8)
                    }))
                    .map_err(draw_err)?;
            }
            if !s.name.is_empty() {
                // An empty series carries the legend entry, drawn in the series' style.
                legend = true;
                let a = chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())
                    .map_err(draw_err)?;
                a.label(s.name.as_str());
                let r = s.marker_size;
                match s.kind {
                    SeriesKind::Markers => {
                        a.legend(move |(x, y)| Circle::new((x + 10, y), r, color.filled()));
                    }
                    SeriesKind::Bars { .. } => {
                        a.legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.7).filled())
                        });
                    }
                    _ => {
                        a.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], line));
                    }
                }
            }
        }
        let pos = match self.legend {
            LegendPosition::UpperLeft => Some(SeriesLabelPosition::UpperLeft),
            LegendPosition::UpperRight => Some(SeriesLabelPosition::UpperRight),
            LegendPosition::LowerLeft => Some(SeriesLabelPosition::LowerLeft),
            LegendPosition::LowerRight => Some(SeriesLabelPosition::LowerRight),
            LegendPosition::None => None,
        };
        if let (true, Some(pos)) = (legend, pos) {
            chart
                .configure_series_labels()
                .position(pos)
                .label_font(("sans-serif", 15).into_font())
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(120, 120, 120))
                .draw()
                .map_err(draw_err)?;
        }
        Ok(())
    }
}

/// Writes an RGB8 image (`width · height · 3` bytes, rows top to bottom) as PNG, atomically.
pub fn write_png_rgb(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> Result<(), ChartError> {
    let bytes = encode_png(width, height, rgb, image::ExtendedColorType::Rgb8)?;
    write_atomic(path.as_ref(), |w| w.write_all(&bytes))?;
    Ok(())
}

/// Writes an 8-bit grayscale image (`width · height` bytes) as PNG, atomically.
pub fn write_png_gray(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    gray: &[u8],
) -> Result<(), ChartError> {
    let bytes = encode_png(width, height, gray, image::ExtendedColorType::L8)?;
    write_atomic(path.as_ref(), |w| w.write_all(&bytes))?;
    Ok(())
}

fn encode_png(
    width: u32,
    height: u32,
    data: &[u8],
    color: image::ExtendedColorType,
) -> Result<Vec<u8>, ChartError> {
    use image::ImageEncoder;
    let channels = match color {
        image::ExtendedColorType::L8 => 1,
        _ => 3,
    };
    if data.len() != checked_len(width, height, channels)? {
        return Err(ChartError::BadImage(format!(
            "{} bytes for a {width} × {height} image with {channels} channel(s)",
            data.len()
        )));
    }
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(data, width, height, color)
        .map_err(|e| ChartError::Draw(e.to_string()))?;
    Ok(out)
}

fn checked_len(width: u32, height: u32, channels: usize) -> Result<usize, ChartError> {
    if width == 0 || height == 0 || width > 16384 || height > 16384 {
        return Err(ChartError::BadImage(format!(
            "size {width} × {height} px must be 1..=16384 on each side"
        )));
    }
    Ok(width as usize * height as usize * channels)
}

fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> ChartError {
    ChartError::Draw(e.to_string())
}

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` family (once per process).
fn register_fonts() -> Result<(), ChartError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .is_ok()
            && plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold())
                .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(ChartError::Draw(
            "the embedded DejaVu font did not load".into(),
        ))
    }
}

/// Resolves an axis range: the fixed one (checked), or the data's with 5 % padding
/// (multiplicative on a log axis); a degenerate span is widened.
fn resolve_range(
    fixed: Option<(f64, f64)>,
    values: &[f64],
    log: bool,
    axis: &'static str,
) -> Result<(f64, f64), ChartError> {
    if let Some((lo, hi)) = fixed {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) || (log && lo <= 0.0) {
            return Err(ChartError::BadRange(axis));
        }
        return Ok((lo, hi));
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if log {
        let (l, h) = (lo.log10(), hi.log10());
        let pad = if h > l { 0.05 * (h - l) } else { 0.5 };
        Ok((10f64.powf(l - pad), 10f64.powf(h + pad)))
    } else {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else if lo != 0.0 {
            0.1 * lo.abs()
        } else {
            1.0
        };
        Ok((lo - pad, hi + pad))
    }
}

/// Tick label: at most 4 significant digits, no trailing zeros, scientific for very large or
/// small magnitudes.
pub fn format_tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { v.to_string() };
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        // 1.50e3 → 1.5e3
        return match s.split_once('e') {
            Some((m, e)) => {
                let m = m.trim_end_matches('0').trim_end_matches('.');
                format!("{m}e{e}")
            }
            None => s,
        };
    }
    let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Chart {
        Chart::new("test chart")
            .x_label("a [-]")
            .y_label("RAL [-]")
            .series(
                Series::line_markers("mean", vec![1.0, 1.5, 2.0], vec![0.02, 0.03, 0.05])
                    .with_y_err(vec![0.001, 0.002, 0.004]),
            )
            .series(Series::markers("points", vec![1.2, 1.8], vec![0.025, 0.04]))
            .series(Series::line("", vec![1.0, 2.0], vec![0.01, 0.06]))
    }

    /// Pixels that are neither white nor the grid's light grey.
    fn ink(rgb: &[u8]) -> usize {
        rgb.chunks(3).filter(|p| p.iter().any(|&c| c < 200)).count()
    }

    #[test]
    fn png_renders_text_and_data_deterministically() {
        let c = sample();
        let a = c.to_rgb().unwrap();
        assert_eq!(a.len(), 800 * 560 * 3);
        assert!(ink(&a) > 2000, "too little ink: {}", ink(&a));
        // The first palette colour (blue) appears: the data was drawn.
        assert!(a.chunks(3).any(|p| p == [0, 114, 178]));
        // Text is drawn: the title region (top 40 rows) has dark pixels.
        let top = &a[..800 * 40 * 3];
        assert!(ink(top) > 50, "title not drawn");
        assert_eq!(a, c.to_rgb().unwrap(), "rendering is not deterministic");
        let png = c.to_png().unwrap();
        let back = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(back.dimensions(), (800, 560));
        assert_eq!(back.into_raw(), a);
    }

    #[test]
    fn svg_has_title_labels_and_legend() {
        let s = sample().to_svg().unwrap();
        assert!(s.starts_with("<svg"));
        for t in ["test chart", "a [-]", "RAL [-]", "mean", "points"] {
            assert!(s.contains(t), "missing {t}");
        }
        assert_eq!(s, sample().to_svg().unwrap());
    }

    #[test]
    fn log_axes_and_bars_render() {
        let c = Chart::new("sieve")
            .log_x()
            .x_label("d [mm]")
            .y_label("passing [%]")
            .series(Series::line(
                "Fuller",
                vec![0.1, 1.0, 10.0],
                vec![10.0, 31.6, 100.0],
            ))
            .series(Series::bars(
                "hist",
                vec![1.0, 2.0, 4.0],
                vec![3.0, 5.0, 2.0],
                0.5,
            ));
        assert!(ink(&c.to_rgb().unwrap()) > 1000);
        let c = Chart::new("loglog").log_x().log_y().series(Series::markers(
            "p",
            vec![1.0, 10.0, 100.0],
            vec![1e-3, 1e-2, 1e-1],
        ));
        assert!(c.to_svg().unwrap().contains("<circle"));
    }

    #[test]
    fn bad_data_is_rejected_not_panicking() {
        assert!(matches!(Chart::new("e").to_svg(), Err(ChartError::Empty)));
        let c = Chart::new("m").series(Series::line("s", vec![1.0, 2.0], vec![1.0]));
        assert!(matches!(c.to_rgb(), Err(ChartError::LengthMismatch { .. })));
        let c = Chart::new("n").series(Series::line("s", vec![1.0, f64::NAN], vec![1.0, 2.0]));
        assert!(matches!(c.to_rgb(), Err(ChartError::NonFinite { .. })));
        let c = Chart::new("l")
            .log_y()
            .series(Series::line("s", vec![1.0, 2.0], vec![0.0, 2.0]));
        assert!(matches!(
            c.to_svg(),
            Err(ChartError::NonPositiveOnLogAxis { axis: "y", .. })
        ));
        let c = Chart::new("r").x_range(2.0, 1.0).series(Series::line(
            "s",
            vec![1.0, 2.0],
            vec![1.0, 2.0],
        ));
        assert!(matches!(c.to_svg(), Err(ChartError::BadRange("x"))));
        let c = Chart::new("e")
            .series(Series::line("s", vec![1.0, 2.0], vec![1.0, 2.0]).with_y_err(vec![0.1]));
        assert!(c.to_svg().is_err());
        let c = sample().size(0, 10);
        assert!(matches!(c.to_rgb(), Err(ChartError::BadImage(_))));
        // a single point and a flat series still get a usable range
        let c = Chart::new("one").series(Series::markers("p", vec![3.0], vec![0.0]));
        assert!(c.to_rgb().is_ok());
    }

    #[test]
    fn save_picks_format_by_extension_and_is_atomic() {
        let d = tempfile::tempdir().unwrap();
        let c = sample();
        c.save(d.path().join("c.png")).unwrap();
        c.save(d.path().join("c.SVG")).unwrap();
        let png = std::fs::read(d.path().join("c.png")).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let svg = std::fs::read_to_string(d.path().join("c.SVG")).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(matches!(
            c.save(d.path().join("c.jpg")),
            Err(ChartError::UnknownFormat(_))
        ));
        assert!(matches!(
            c.save(d.path().join("missing/c.png")),
            Err(ChartError::Io(_))
        ));
        // no temporary files are left behind
        let names: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }

    #[test]
    fn raw_png_writers_round_trip() {
        let d = tempfile::tempdir().unwrap();
        let rgb: Vec<u8> = (0..4 * 3 * 3).map(|i| i as u8).collect();
        write_png_rgb(d.path().join("a.png"), 4, 3, &rgb).unwrap();
        let back = image::open(d.path().join("a.png")).unwrap().to_rgb8();
        assert_eq!(back.into_raw(), rgb);
        let g: Vec<u8> = (0..12).map(|i| (i * 20) as u8).collect();
        write_png_gray(d.path().join("g.png"), 4, 3, &g).unwrap();
        let back = image::open(d.path().join("g.png")).unwrap().to_luma8();
        assert_eq!(back.into_raw(), g);
        assert!(matches!(
            write_png_rgb(d.path().join("b.png"), 4, 4, &rgb),
            Err(ChartError::BadImage(_))
        ));
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(format_tick(0.0), "0");
        assert_eq!(format_tick(0.30000000000000004), "0.3");
        assert_eq!(format_tick(1.5), "1.5");
        assert_eq!(format_tick(150.0), "150");
        assert_eq!(format_tick(0.0125), "0.0125");
        assert_eq!(format_tick(2.5e-5), "2.5e-5");
        assert_eq!(format_tick(-3.0), "-3");
        assert_eq!(format_tick(1.0e6), "1e6");
    }
}
