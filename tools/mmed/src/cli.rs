//! Command line of `mmed`: the flags ([`crate::args`]) as a library job, the job run, its
//! report printed, the library's errors with the flags they came from.

use clap::Parser;
use ldpm_formats::cli::{CliError, Terminal, flag_of, input};
use mmed::MmedError;
use mmed::measure::MmedParams;
use mmed::stage::{self, MeasureJob, SweepJob};
use mmed::sweep::{SliceMode, SweepParams, sweep_table};

use crate::args::{Cli, Cmd, MeasureArgs, MethodArgs, SweepArgs};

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
        Some(Cmd::Measure(a)) => measure(a),
        Some(Cmd::Sweep(a)) => sweep(a),
        None => measure(cli.measure),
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

/// The library's errors as the user reads them: parameters as their flags.
fn map_err(e: MmedError) -> CliError {
    let msg = match &e {
        MmedError::BadParameter { name, value, why } => {
            format!("invalid {} = {value}: {why}", flag_of(name))
        }
        MmedError::NeedsSlice { source_desc, shape } => format!(
            "{source_desc}: a 3D field {shape:?}; give --slice AXIS:POS (e.g. --slice z:0.5) or --slices AXIS"
        ),
        MmedError::SliceOfImage(name) => {
            format!("{name}: --slice/--slices apply to 3D fields, not to images")
        }
        MmedError::PooledOutputs => {
            "--overlay and --circles need one slice: use --slice AXIS:POS with them".into()
        }
        MmedError::ChartName(c) => format!(
            "--chart {}: the chart file must end in .png or .svg",
            c.display()
        ),
        MmedError::Io(m) => return CliError::Run(m.clone()),
        other => other.to_string(),
    };
    CliError::Input(msg)
}

fn measure(a: MeasureArgs) -> Result<(), CliError> {
    let Some(path) = a.input.clone() else {
        return Err(input(
            "no INPUT given: mmed [measure] FILE.field|FILE.png [options] (see mmed --help)",
        ));
    };
    let m = &a.method;
    m.shared.start_threads()?;
    let job = MeasureJob {
        input: path,
        slice: a.slice,
        slices: a.slices,
        params: method_params(m),
        overlay: a.overlay.clone(),
        overlay_scale: a.overlay_scale,
        circles: a.circles.clone(),
        output: a.output.clone(),
    };
    let out = stage::measure(&job, &mut Terminal::new("mmed", &m.shared)).map_err(map_err)?;
    if m.shared.json {
        println!("{}", out.json);
    } else {
        print!("{}", out.summary());
    }
    Ok(())
}

fn sweep(a: SweepArgs) -> Result<(), CliError> {
    let m = &a.method;
    m.shared.start_threads()?;
    let job = SweepJob {
        params: SweepParams {
            exponents: a.exponents.clone(),
            realizations: a.realizations,
            n: a.n,
            dim: a.dim,
            slice: match a.slices {
                Some(ax) => SliceMode::All(ax),
                None => SliceMode::Single(a.slice),
            },
            convention: a.convention,
            seed: a.seed.value(),
            mmed: method_params(m),
        },
        charts: a.chart.clone(),
        csv: a.csv.clone(),
        output: a.output.clone(),
    };
    let (rep, json) = stage::sweep(&job, &mut Terminal::new("mmed", &m.shared)).map_err(map_err)?;
    if m.shared.json {
        println!("{json}");
    } else {
        print!("{}", sweep_table(&rep));
    }
    Ok(())
}
