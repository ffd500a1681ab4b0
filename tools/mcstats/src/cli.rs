//! The command line of `mcstats` (binary only): clap arguments → [`mcstats::Params`] →
//! library calls → the statistics folder, the table on stdout.

use std::path::PathBuf;

use clap::Parser;
use ldpm_formats::cli::{CliError, Shared, Terminal};
use ldpm_formats::stage::ParamError;
use mcstats::group::GroupParams;
use mcstats::subsample::SubsampleParams;
use mcstats::{Config, Format, McError, Params};

/// Monte Carlo statistics of ldpm-run run directories (stage 6 of ldpmkit).
///
/// Groups the runs by their tags (ldpm-run --tag KEY=VALUE), and writes to the output folder:
/// table.csv / table.md (n, mean, sd and COV of F@P and D@P per group, and the same divided
/// by the reference group's, e.g. IRPP), runs.csv, charts as PNG and SVG (Figure 5: mean
/// load-displacement curve with the min-max envelope; Figure 6: mean and COV against `a` and
/// the gradient direction; Figure 9: crack distance from mid-span for beams; with
/// --subsample, Figure 8: the subsampling study), and stats.json (last). F@P is the nominal
/// stress [MPa] for compression and the force [kN] for bending; D@P the nominal strain [-] or
/// the load-point displacement [mm]. The table is printed on stdout.
#[derive(Debug, Parser)]
#[command(name = "mcstats", version)]
pub struct Cli {
    /// Run directories (with summary.json and curve.csv), or folders searched recursively
    /// for them.
    #[arg(required = true, value_name = "RUN_OR_FOLDER")]
    runs: Vec<PathBuf>,
    /// Output folder (created; files of the same name are replaced).
    #[arg(short, long, value_name = "DIR")]
    output: PathBuf,
    /// Grouping keys, comma-separated [default: every tag except --ignore].
    #[arg(long, value_name = "KEY,...", value_delimiter = ',')]
    group_by: Option<Vec<String>>,
    /// Tags that vary within a configuration and do not group.
    #[arg(
        long,
        value_name = "KEY,...",
        value_delimiter = ',',
        default_value = "realization,seed"
    )]
    ignore: Vec<String>,
    /// The reference configuration that normalizes the others (`none` to switch off).
    #[arg(long, value_name = "KEY=VALUE|none", default_value = "scheme=irpp")]
    reference: String,
    /// Keys a group shares with its reference group.
    #[arg(
        long = "match",
        value_name = "KEY,...",
        value_delimiter = ',',
        default_value = "geometry"
    )]
    match_keys: Vec<String>,
    /// Keys to chart the groups against (Figures 6 and 9).
    #[arg(
        long,
        value_name = "KEY,...",
        value_delimiter = ',',
        default_value = "a,direction"
    )]
    sweep: Vec<String>,
    /// Run the subsampling study (the seed's §5.1, Figure 8) on every group with n ≥ 4.
    #[arg(long)]
    subsample: bool,
    /// Largest number of distinct subsets per subsample size (all of them where fewer exist).
    #[arg(long, value_name = "N", default_value_t = 700)]
    subsets: usize,
    /// Two-sided confidence level of the t and chi-square bounds.
    #[arg(
        long,
        value_name = "C",
        default_value_t = 0.95,
        allow_negative_numbers = true
    )]
    confidence: f64,
    /// Fractile of the subsample means and standard deviations.
    #[arg(
        long,
        value_name = "P",
        default_value_t = 0.05,
        allow_negative_numbers = true
    )]
    fractile: f64,
    #[command(flatten)]
    seed: ldpm_formats::cli::Seed,
    /// Take D@P and the curves' D from this gauge of the runs (a `[[gauge]]` name of the run
    /// config, e.g. `deflection_mm` for the net mid-span deflection of a beam, `gauge_strain`
    /// for an extensometer); default: the loading displacement of a beam (the seed's D@P)
    /// and the platen strain of a compression test.
    #[arg(long, value_name = "NAME")]
    measure: Option<String>,
    /// Do not read curve.csv (no Figure 5 and no mean-curve CSVs).
    #[arg(long)]
    no_curves: bool,
    /// Grid points of the mean load-displacement curves.
    #[arg(long, value_name = "N", default_value_t = 300)]
    grid: usize,
    /// Chart formats, comma-separated: png, svg.
    #[arg(
        long,
        value_name = "png,svg",
        value_delimiter = ',',
        default_value = "png,svg"
    )]
    formats: Vec<String>,
    #[command(flatten)]
    shared: Shared,
}

/// The flag each [`Params`] field comes from.
fn flag(name: &str) -> String {
    match name {
        "match_keys" => "--match".into(),
        "sweeps" => "--sweep".into(),
        n => ldpm_formats::cli::flag_of(n),
    }
}

/// The library's errors with the flags they came from.
fn map_err(e: McError) -> CliError {
    match e {
        McError::Param(p) => CliError::Input(p.with_flag(&flag(p.name))),
        McError::NoGauge { .. } => CliError::Input(format!("--measure: {e}")),
        McError::Curve { file, problem } => CliError::Input(format!(
            "{}: cannot read ({problem}); rerun the run, or pass --no-curves",
            file.display()
        )),
        other => other.into(),
    }
}

impl Cli {
    /// The options as the library's parameters (validated by the library).
    fn params(&self) -> Result<Params, CliError> {
        let param = |e: ParamError| map_err(e.into());
        let sub = SubsampleParams {
            max_subsets: self.subsets,
            confidence: self.confidence,
            fractile: self.fractile,
            seed: self.seed.value(),
        };
        let params = Params {
            group: GroupParams {
                group_by: self.group_by.as_deref().map(mcstats::tag_names),
                ignore: mcstats::tag_names(&self.ignore),
                reference: mcstats::parse_reference(&self.reference).map_err(param)?,
                match_keys: mcstats::tag_names(&self.match_keys),
            },
            sweeps: mcstats::tag_names(&self.sweep),
            subsample: self.subsample.then_some(sub.clone()),
            curves: !self.no_curves,
            grid: self.grid,
            formats: Format::parse_list(&self.formats).map_err(param)?,
        };
        // the subsampling options are checked even when --subsample is off
        let check = Params {
            subsample: Some(sub),
            ..params.clone()
        };
        check.validate().map_err(param)?;
        Ok(params)
    }
}

/// Parses the command line and runs the tool.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    cli.shared.start_threads()?;
    let cfg = Config {
        params: cli.params()?,
        inputs: cli.runs.clone(),
        output: cli.output.clone(),
        measure: cli.measure.clone(),
    };
    let out = mcstats::run(&cfg, &mut Terminal::new("mcstats", &cli.shared)).map_err(map_err)?;
    if cli.shared.json {
        print!("{}", out.written.stats_json);
    } else {
        print!("{}", mcstats::report::table_md(&out.analysis));
    }
    Ok(())
}

#[cfg(test)]
#[path = "cli_tests.rs"]
mod tests;
