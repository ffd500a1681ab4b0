//! The command line of `mcstats` (binary only): clap arguments → [`mcstats::Params`] →
//! library calls → the statistics folder, the table on stdout.

use std::path::PathBuf;

use clap::Parser;
use ldpm_formats::cli::{CliError, Shared};

use mcstats::group::GroupParams;
use mcstats::subsample::SubsampleParams;
use mcstats::{Format, Params};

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
    /// Seed of the subset draws.
    #[arg(long, value_name = "N", default_value_t = 1)]
    seed: u64,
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

fn keys(v: &[String], opt: &str) -> Result<Vec<String>, CliError> {
    let out: Vec<String> = v
        .iter()
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .collect();
    if let Some(bad) = out.iter().find(|k| k.contains('=')) {
        return Err(CliError::Input(format!(
            "{opt} {bad}: give tag names only, e.g. {opt} geometry,scheme"
        )));
    }
    Ok(out)
}

impl Cli {
    /// Validates the options into parameters.
    fn params(&self) -> Result<Params, CliError> {
        let reference = match self.reference.trim() {
            "none" | "" => None,
            r => {
                let (k, v) = r
                    .split_once('=')
                    .filter(|(k, v)| !k.is_empty() && !v.is_empty())
                    .ok_or_else(|| {
                        CliError::Input(format!(
                            "--reference {r}: give KEY=VALUE (e.g. scheme=irpp) or none"
                        ))
                    })?;
                Some((k.trim().to_owned(), v.trim().to_owned()))
            }
        };
        let group_by = match &self.group_by {
            Some(v) => {
                let k = keys(v, "--group-by")?;
                if k.is_empty() {
                    return Err(CliError::Input(
                        "--group-by: give at least one tag name".into(),
                    ));
                }
                Some(k)
            }
            None => None,
        };
        let mut formats = Vec::new();
        for f in &self.formats {
            match f.trim().to_ascii_lowercase().as_str() {
                "png" => formats.push(Format::Png),
                "svg" => formats.push(Format::Svg),
                "" => {}
                other => {
                    return Err(CliError::Input(format!(
                        "--formats {other}: use png, svg or png,svg"
                    )));
                }
            }
        }
        formats.dedup();
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return Err(CliError::Input(format!(
                "--confidence {}: give a level between 0 and 1 (exclusive), e.g. 0.95",
                self.confidence
            )));
        }
        if !(0.0..=1.0).contains(&self.fractile) {
            return Err(CliError::Input(format!(
                "--fractile {}: give a probability between 0 and 1, e.g. 0.05",
                self.fractile
            )));
        }
        if self.subsets == 0 {
            return Err(CliError::Input(
                "--subsets 0: give at least 1 (the seed used 700)".into(),
            ));
        }
        if self.grid < 2 {
            return Err(CliError::Input(format!(
                "--grid {}: give at least 2 points",
                self.grid
            )));
        }
        Ok(Params {
            group: GroupParams {
                group_by,
                ignore: keys(&self.ignore, "--ignore")?,
                reference,
                match_keys: keys(&self.match_keys, "--match")?,
            },
            sweeps: keys(&self.sweep, "--sweep")?,
            subsample: self.subsample.then_some(SubsampleParams {
                max_subsets: self.subsets,
                confidence: self.confidence,
                fractile: self.fractile,
                seed: self.seed,
            }),
            curves: !self.no_curves,
            grid: self.grid,
            formats,
        })
    }
}

/// Parses the command line and runs the tool.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    cli.shared.start_threads()?;
    let params = cli.params()?;
    let log = |s: &str| {
        if !cli.shared.quiet {
            eprintln!("mcstats: {s}");
        }
    };
    let dirs = mcstats::input::discover(&cli.runs)?;
    log(&format!("reading {} run directories", dirs.len()));
    let runs = mcstats::read_runs(&dirs, params.curves, cli.measure.as_deref())?;
    let analysis = mcstats::analyze(runs, params)?;
    log(&format!(
        "{} runs in {} groups, {} sweep families",
        analysis.runs.len(),
        analysis.groups.len(),
        analysis.families.len()
    ));
    let written = mcstats::write_outputs(&analysis, &cli.output)?;
    for (f, why) in &written.skipped {
        log(&format!("warning: chart {f} skipped: {why}"));
    }
    let files = written.files;
    let charts = files
        .iter()
        .filter(|f| f.ends_with(".png") || f.ends_with(".svg"))
        .count();
    log(&format!(
        "wrote {} files ({charts} charts) to {}",
        files.len(),
        cli.output.display()
    ));
    if cli.shared.json {
        let text = std::fs::read_to_string(cli.output.join("stats.json")).map_err(|e| {
            CliError::Run(format!("{}: {e}", cli.output.join("stats.json").display()))
        })?;
        print!("{text}");
    } else {
        print!("{}", mcstats::report::table_md(&analysis));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Params, CliError> {
        let mut v = vec!["mcstats", "runs", "-o", "out"];
        v.extend_from_slice(args);
        Cli::try_parse_from(v)
            .map_err(|e| CliError::Input(e.to_string()))?
            .params()
    }

    #[test]
    fn defaults() {
        let p = parse(&[]).unwrap();
        assert_eq!(p, Params::default());
    }

    #[test]
    fn options_parse_and_validate() {
        let p = parse(&[
            "--group-by",
            "geometry,scheme",
            "--reference",
            "none",
            "--subsample",
            "--subsets",
            "50",
            "--formats",
            "svg",
            "--seed",
            "9",
        ])
        .unwrap();
        assert_eq!(
            p.group.group_by,
            Some(vec!["geometry".to_string(), "scheme".to_string()])
        );
        assert_eq!(p.group.reference, None);
        let s = p.subsample.unwrap();
        assert_eq!((s.max_subsets, s.seed), (50, 9));
        assert_eq!(p.formats, vec![Format::Svg]);
        let p = parse(&["--reference", "scheme=ref", "--match", "geometry,size"]).unwrap();
        assert_eq!(p.group.reference, Some(("scheme".into(), "ref".into())));
        assert_eq!(
            p.group.match_keys,
            vec!["geometry".to_string(), "size".to_string()]
        );
        for bad in [
            vec!["--reference", "irpp"],
            vec!["--formats", "jpg"],
            vec!["--confidence", "1.5"],
            vec!["--fractile", "-0.1"],
            vec!["--subsets", "0"],
            vec!["--grid", "1"],
            vec!["--group-by", "geometry=cube"],
        ] {
            let e = parse(&bad)
                .err()
                .unwrap_or_else(|| panic!("{bad:?} accepted"));
            assert_eq!(e.code(), 2);
            assert!(e.to_string().contains(bad[0]), "{e}");
        }
    }
}
