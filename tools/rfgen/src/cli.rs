//! Command line of `rfgen`: parse (clap) → validate into library parameters → run → write.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use ldpm_formats::cli::{CliError, Shared, input};
use ldpm_formats::field::{Field, Generator};
use ldpm_formats::{Provenance, load, save, vtk};
use rfgen::gradient::{GradientParams, Profile, gradient_field};
use rfgen::random::{FieldGenerator, MarginalMap, RandomParams, realization_seed};
use rfgen::spectrum::Convention;
use serde_json::json;

const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Random and gradient fields for ldpmkit (stage 1 of the pipeline).
///
/// Fields live on an isotropic lattice over the unit box (spacing 1/max(n)); `place` and
/// `tessellate` map the unit box onto [0, d]^3, d the specimen's largest dimension.
#[derive(Parser, Debug)]
#[command(name = "rfgen", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Gaussian random field by FFT spectral synthesis: DFT of seeded white noise × |k|^-a,
    /// inverse DFT, DC removed, standardized to mean 0 and variance 1.
    Random(RandomArgs),
    /// Directional field in [0, 1] along one axis (PGGF-G casting direction).
    Gradient(GradientArgs),
    /// Weighted sum of fields of equal shape.
    Combine(CombineArgs),
    /// Header, provenance and statistics of any ldpmkit artifact.
    Info(InfoArgs),
    /// Radially averaged power spectrum of a field and its log-log slope.
    Spectrum(SpectrumArgs),
}

#[derive(Args, Debug)]
struct Lattice {
    /// Dimension of the field: 2 or 3.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
    dim: u8,
    /// Lattice points per side (cubic lattice n^dim). Ignored when --shape is given.
    #[arg(long, default_value_t = 128)]
    n: usize,
    /// Lattice shape NX,NY[,NZ] (any sizes; spacing is 1/max). Sets the dimension.
    #[arg(long, value_delimiter = ',')]
    shape: Option<Vec<usize>>,
}

impl Lattice {
    fn shape(&self) -> Result<[usize; 3], CliError> {
        let s = match &self.shape {
            Some(v) if v.len() == 2 => [v[0], v[1], 1],
            Some(v) if v.len() == 3 => [v[0], v[1], v[2]],
            Some(v) => {
                return Err(input(format!(
                    "--shape: {} values given; give NX,NY (2D) or NX,NY,NZ (3D)",
                    v.len()
                )));
            }
            None if self.dim == 2 => [self.n, self.n, 1],
            None => [self.n; 3],
        };
        rfgen::check_shape(s).map_err(|e| input(format!("--shape/--n: {e}")))?;
        Ok(s)
    }
}

#[derive(Args, Debug)]
struct Common {
    /// Output field file (`.field`). With --realizations R > 1, `{r}` in the name is replaced
    /// by the realization number, or `_rNNN` is added before the extension.
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the field as VTK ImageData (`.vti`), same naming rule as --output.
    #[arg(long)]
    vtk: Option<PathBuf>,
    #[command(flatten)]
    shared: Shared,
}

#[derive(Args, Debug)]
struct RandomArgs {
    #[command(flatten)]
    lattice: Lattice,
    /// Spectral exponent a of p(k) = 1/k^a (≥ 0; larger a = longer correlation).
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true)]
    a: f64,
    /// amplitude: Fourier amplitude |k|^-a, power spectrum |k|^-2a (the seed's reading);
    /// power: power spectrum |k|^-a (amplitude |k|^-a/2).
    #[arg(long, default_value = "amplitude")]
    convention: Convention,
    /// Marginal map after standardization: gaussian | uniform | lognormal:MEAN:COV |
    /// truncated:MIN:MAX (standard normal truncated to [MIN, MAX]).
    #[arg(long, default_value = "gaussian")]
    map: String,
    /// Run seed; realization r uses the derived seed splitmix64(seed ^ splitmix64(r)).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Number of realizations (one file each; plans and buffers are reused).
    #[arg(long, default_value_t = 1)]
    realizations: u64,
    #[command(flatten)]
    common: Common,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Axis {
    X,
    Y,
    Z,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Sign {
    #[value(name = "+")]
    Plus,
    #[value(name = "-")]
    Minus,
}

#[derive(Args, Debug)]
struct GradientArgs {
    #[command(flatten)]
    lattice: Lattice,
    /// Axis of the gradient.
    #[arg(long)]
    axis: Axis,
    /// + increases along the axis (0 → 1), - decreases (1 → 0).
    #[arg(long, default_value = "+", allow_hyphen_values = true)]
    sign: Sign,
    /// Profile along the axis: linear | power:P (value t^P, t the relative position).
    #[arg(long, default_value = "linear")]
    profile: String,
    #[command(flatten)]
    common: Common,
}

#[derive(Args, Debug)]
struct CombineArgs {
    /// Input fields (same shape).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Weights, one per input, comma separated (default: all 1).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    weights: Option<Vec<f64>>,
    /// Standardize the sum to mean 0 and variance 1.
    #[arg(long)]
    standardize: bool,
    #[command(flatten)]
    common: Common,
}

#[derive(Args, Debug)]
struct InfoArgs {
    /// Any ldpmkit artifact.
    file: PathBuf,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct SpectrumArgs {
    /// A `.field` file.
    file: PathBuf,
    /// Fit range of the slope, in cycles per unit length (default: 1 to the Nyquist
    /// frequency of the shortest axis).
    #[arg(long, value_delimiter = ',', num_args = 1)]
    k_range: Option<Vec<f64>>,
    /// Write the shells (k, power, modes) as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Parses and runs the command line.
pub fn run() -> Result<(), CliError> {
    let cli = Cli::parse();
    match cli.command {
        Command::Random(a) => run_random(a),
        Command::Gradient(a) => run_gradient(a),
        Command::Combine(a) => run_combine(a),
        Command::Info(a) => run_info(a),
        Command::Spectrum(a) => run_spectrum(a),
    }
}

/// The output path of realization `r` of `count`.
fn realization_path(p: &Path, r: u64, count: u64) -> PathBuf {
    if count <= 1 {
        return p.to_path_buf();
    }
    let s = p.to_string_lossy();
    if s.contains("{r}") {
        return PathBuf::from(s.replace("{r}", &format!("{r:03}")));
    }
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match p.extension() {
        Some(e) => format!("{stem}_r{r:03}.{}", e.to_string_lossy()),
        None => format!("{stem}_r{r:03}"),
    };
    p.with_file_name(name)
}

fn write_outputs(
    common: &Common,
    r: u64,
    count: u64,
    prov: &Provenance,
    field: &Field,
) -> Result<serde_json::Value, CliError> {
    let path = realization_path(&common.output, r, count);
    let checksum = save(&path, prov, field)?;
    let vtk_path = common.vtk.as_ref().map(|v| realization_path(v, r, count));
    if let Some(v) = &vtk_path {
        vtk::write_field_vti(v, field, "value")?;
    }
    Ok(json!({
        "path": path,
        "vtk": vtk_path,
        "checksum": format!("{checksum:016x}"),
        "shape": field.shape,
        "stats": { "min": field.stats.min, "max": field.stats.max,
                   "mean": field.stats.mean, "std": field.stats.std },
    }))
}

fn print_summary(json_out: bool, doc: serde_json::Value) {
    if json_out {
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return;
    }
    for f in doc["files"].as_array().into_iter().flatten() {
        let st = &f["stats"];
        println!(
            "{}  shape {}  mean {:.3e}  std {:.4}  min {:.4}  max {:.4}",
            f["path"].as_str().unwrap_or(""),
            f["shape"],
            st["mean"].as_f64().unwrap_or(0.0),
            st["std"].as_f64().unwrap_or(0.0),
            st["min"].as_f64().unwrap_or(0.0),
            st["max"].as_f64().unwrap_or(0.0),
        );
    }
}

fn progress(count: u64, quiet: bool) -> ProgressBar {
    if quiet || count <= 1 {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(count);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} realizations, ETA {eta}")
    {
        pb.set_style(style);
    }
    pb
}

fn run_random(a: RandomArgs) -> Result<(), CliError> {
    a.common.shared.start_threads()?;
    let shape = a.lattice.shape()?;
    let map = MarginalMap::parse(&a.map).map_err(input)?;
    if a.realizations == 0 {
        return Err(input("--realizations: must be at least 1"));
    }
    let params = RandomParams {
        a: a.a,
        convention: a.convention,
        map,
    };
    let mut generator =
        FieldGenerator::new(shape, params).map_err(|e| input(format!("rfgen random: {e}")))?;
    let params_json = json!({
        "command": "random", "shape": shape, "a": a.a, "convention": a.convention.name(),
        "map": map.describe(), "seed": a.seed, "realizations": a.realizations,
    });
    let pb = progress(a.realizations, a.common.shared.quiet);
    let mut files = Vec::new();
    let t0 = Instant::now();
    let mut values = Vec::new();
    for r in 0..a.realizations {
        let seed = realization_seed(a.seed, r);
        generator.generate_into(seed, &mut values);
        let field = Field::new(
            shape,
            std::mem::take(&mut values),
            Generator::Random {
                a: a.a,
                convention: a.convention.name().into(),
                seed,
                realization: r,
                map: map.describe(),
            },
        );
        let prov = Provenance::new("rfgen", VERSION, &params_json.to_string(), Some(a.seed));
        let mut entry = write_outputs(&a.common, r, a.realizations, &prov, &field)?;
        entry["realization"] = json!(r);
        entry["seed"] = json!(seed);
        entry["timings_s"] = json!(generator.timings());
        files.push(entry);
        values = field.values;
        pb.inc(1);
    }
    pb.finish_and_clear();
    print_summary(
        a.common.shared.json,
        json!({ "command": "random", "params": params_json, "files": files,
                "wall_s": t0.elapsed().as_secs_f64() }),
    );
    Ok(())
}

fn run_gradient(g: GradientArgs) -> Result<(), CliError> {
    g.common.shared.start_threads()?;
    let shape = g.lattice.shape()?;
    let profile = Profile::parse(&g.profile).map_err(input)?;
    let axis = g.axis as usize;
    let sign = match g.sign {
        Sign::Plus => 1,
        Sign::Minus => -1,
    };
    let params = GradientParams {
        axis,
        sign,
        profile,
    };
    let field =
        gradient_field(shape, &params).map_err(|e| input(format!("rfgen gradient: {e}")))?;
    let axis_name = ["x", "y", "z"][axis];
    let params_json = json!({
        "command": "gradient", "shape": shape, "axis": axis_name,
        "sign": if sign > 0 { "+" } else { "-" }, "profile": profile.describe(),
    });
    let prov = Provenance::new("rfgen", VERSION, &params_json.to_string(), None);
    let entry = write_outputs(&g.common, 0, 1, &prov, &field)?;
    print_summary(
        g.common.shared.json,
        json!({ "command": "gradient", "params": params_json, "files": [entry] }),
    );
    Ok(())
}

fn run_combine(c: CombineArgs) -> Result<(), CliError> {
    c.common.shared.start_threads()?;
    let loaded = c
        .inputs
        .iter()
        .map(load::<Field>)
        .collect::<Result<Vec<_>, _>>()?;
    let weights = c.weights.clone().unwrap_or_else(|| vec![1.0; loaded.len()]);
    if weights.len() != loaded.len() {
        return Err(input(format!(
            "--weights: {} weights for {} input fields; give one weight per input",
            weights.len(),
            loaded.len()
        )));
    }
    let fields: Vec<&Field> = loaded.iter().map(|l| &l.value).collect();
    let sums: Vec<u64> = loaded.iter().map(|l| l.checksum).collect();
    let field = rfgen::combine::combine(&fields, &weights, &sums, c.standardize).map_err(|e| {
        let first = c.inputs[0].display();
        input(format!(
            "rfgen combine: {e} (first input {first}); combine fields of one shape"
        ))
    })?;
    let params_json = json!({
        "command": "combine", "inputs": c.inputs, "weights": weights, "standardize": c.standardize,
    });
    let mut prov = Provenance::new("rfgen", VERSION, &params_json.to_string(), None);
    for (p, l) in c.inputs.iter().zip(&loaded) {
        prov = prov.with_input(&p.to_string_lossy(), "field", l.checksum);
    }
    let entry = write_outputs(&c.common, 0, 1, &prov, &field)?;
    print_summary(
        c.common.shared.json,
        json!({ "command": "combine", "params": params_json, "files": [entry] }),
    );
    Ok(())
}

/// The artifact kinds `info` reads, with the format version this build reads (`None`: the
/// kind's version belongs to its tool, e.g. ldpm-run's checkpoints).
fn known_kind(kind: &str) -> Option<Option<u32>> {
    use ldpm_formats::Artifact;
    use ldpm_formats::particles::Particles;
    use ldpm_formats::tessellation::Tessellation;
    match kind {
        k if k == Field::KIND => Some(Some(Field::VERSION)),
        k if k == Particles::KIND => Some(Some(Particles::VERSION)),
        k if k == Tessellation::KIND => Some(Some(Tessellation::VERSION)),
        "checkpoint" => Some(None),
        _ => None,
    }
}

fn run_info(i: InfoArgs) -> Result<(), CliError> {
    let (header, prov) = ldpm_formats::container::load_provenance(&i.file)?;
    match known_kind(&header.kind) {
        None => {
            return Err(input(format!(
                "{}: unknown artifact kind '{}' (ldpmkit writes field, particles, tessellation and checkpoint files)",
                i.file.display(),
                header.kind
            )));
        }
        Some(Some(v)) if v != header.version => {
            return Err(input(format!(
                "{}: {} format version {} (this build reads version {v}); use the ldpmkit that wrote it",
                i.file.display(),
                header.kind,
                header.version
            )));
        }
        _ => {}
    }
    let mut doc = json!({
        "path": i.file,
        "kind": header.kind,
        "format_version": header.version,
        "payload_bytes": header.payload_len,
        "checksum": format!("{:016x}", header.checksum),
        "producer": prov.producer,
        "producer_version": prov.producer_version,
        "seed": prov.seed,
        "params": serde_json::from_str::<serde_json::Value>(&prov.params_json)
            .unwrap_or(serde_json::Value::String(prov.params_json.clone())),
        "inputs": prov.inputs.iter().map(|r| json!({"path": r.path, "kind": r.kind,
            "checksum": format!("{:016x}", r.checksum)})).collect::<Vec<_>>(),
    });
    if header.kind == "field" {
        let f = load::<Field>(&i.file)?.value;
        doc["field"] = json!({
            "dim": f.dim, "shape": f.shape, "spacing": f.spacing(),
            "stats": { "min": f.stats.min, "max": f.stats.max, "mean": f.stats.mean, "std": f.stats.std },
            "generator": format!("{:?}", f.generator),
        });
    }
    if i.json {
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
    } else {
        print_text(&doc, 0);
    }
    Ok(())
}

fn print_text(v: &serde_json::Value, indent: usize) {
    let pad = "  ".repeat(indent);
    if let Some(obj) = v.as_object() {
        for (k, val) in obj {
            match val {
                serde_json::Value::Object(_) => {
                    println!("{pad}{k}:");
                    print_text(val, indent + 1);
                }
                serde_json::Value::String(s) => println!("{pad}{k}: {s}"),
                _ => println!("{pad}{k}: {val}"),
            }
        }
    }
}

fn run_spectrum(s: SpectrumArgs) -> Result<(), CliError> {
    use rfgen::analysis::{radial_power_spectrum, spectral_slope};
    let loaded = load::<Field>(&s.file)?;
    let f = &loaded.value;
    let shells = radial_power_spectrum(f);
    let kmax = shells.last().map_or(1.0, |sh| sh.k.round());
    let (lo, hi) = match s.k_range.as_deref() {
        None => (1.0, kmax),
        Some([lo, hi]) if lo < hi && *lo > 0.0 => (*lo, *hi),
        Some(_) => return Err(input("--k-range: give LO,HI with 0 < LO < HI")),
    };
    let slope = spectral_slope(&shells, lo, hi);
    if let Some(path) = &s.csv {
        let mut text = String::from("k,power,modes\n");
        for sh in &shells {
            text.push_str(&format!("{},{},{}\n", sh.k, sh.power, sh.modes));
        }
        ldpm_formats::container::write_atomic(path, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())
        })?;
    }
    let expected = match &f.generator {
        Generator::Random { a, convention, .. } => convention
            .parse::<Convention>()
            .ok()
            .map(|c| c.power_slope(*a)),
        _ => None,
    };
    if s.json {
        let doc = json!({ "path": s.file, "k_range": [lo, hi], "slope": slope,
                          "expected_slope": expected, "shells": shells.len() });
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
    } else {
        match slope {
            Some(v) => println!(
                "{}: slope {v:.4} over k in [{lo}, {hi}] ({} shells){}",
                s.file.display(),
                shells.len(),
                expected
                    .map(|e| format!(", expected {e}"))
                    .unwrap_or_default()
            ),
            None => {
                return Err(input(format!(
                    "{}: fewer than three shells in k in [{lo}, {hi}]; widen --k-range",
                    s.file.display()
                )));
            }
        }
    }
    Ok(())
}
