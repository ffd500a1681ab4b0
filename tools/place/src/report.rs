//! The run report: what was asked, what was reached, and how (JSON with `--json` or
//! `--report`, a text summary otherwise). The types live in `ldpm_formats::report::place`,
//! where every reader finds them.

pub use ldpm_formats::report::place::{
    CoarsenReport, Counts, FaceSummary, FieldReport, GradingReport, PlaceReport as Report,
    PlaceTimings as Timings, SurfaceReport, VolumeReport,
};
