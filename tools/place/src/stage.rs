//! The stage: a [`Job`] (generate or import) in, [`run`], the [`Outcome`] out with its
//! files written; [`info`] summarises a `.particles` file. Progress and log lines go to an
//! [`Observer`].

use std::path::{Path, PathBuf};

use ldpm_formats::field::Field;
use ldpm_formats::particles::{NodeKind, Particles};
use ldpm_formats::stage::{Event, Observer};

use crate::config::{self, ConfigLayer, Resolved};
use crate::error::{PlaceError, input};
use crate::output;
use crate::run::{self, FieldInput, Outcome};

/// The files a placement writes.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// The `.particles`.
    pub particles: PathBuf,
    /// Nodes and surface triangles as `.vtp` or `.vtu`.
    pub vtk: Option<PathBuf>,
    /// The report as JSON.
    pub report: Option<PathBuf>,
    /// The reached sieve curve over the Fuller target (`.png` or `.svg`).
    pub sieve_plot: Option<PathBuf>,
}

impl Outputs {
    /// Checks, before any work, that every output can be written where asked.
    pub fn check(&self) -> Result<(), PlaceError> {
        if let Some(p) = &self.sieve_plot {
            let ext = p
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase);
            if !matches!(ext.as_deref(), Some("png" | "svg")) {
                return Err(input(format!(
                    "{}: the sieve plot must be a .png or .svg file",
                    p.display()
                )));
            }
        }
        use ldpm_formats::container::check_output_kind;
        check_output_kind(&self.particles, "a particle set", &["particles"]).map_err(input)?;
        if let Some(v) = &self.vtk {
            check_output_kind(v, "the VTK of a particle set", &["vtp", "vtu"]).map_err(input)?;
        }
        if let Some(r) = &self.report {
            check_output_kind(r, "the report", &["json"]).map_err(input)?;
        }
        let all = [
            Some(&self.particles),
            self.vtk.as_ref(),
            self.report.as_ref(),
        ];
        for p in all.into_iter().chain([self.sieve_plot.as_ref()]).flatten() {
            ldpm_formats::container::check_file_output(p).map_err(input)?;
        }
        Ok(())
    }
}

/// What to place.
#[derive(Debug, Clone)]
pub enum Source {
    /// A meso-structure by the configured scheme.
    Generate {
        /// Keep a jammed (partial) placement, with a warning.
        allow_partial: bool,
    },
    /// Another generator's particle list (CSV: x, y, z, d[, kind]).
    Import {
        /// The list.
        csv: PathBuf,
        /// Refuse a list that breaks the gap rule.
        strict: bool,
    },
    /// A zoned set derived from a fully fine one ([`run::coarsen`]): the config's zones,
    /// the fine set's own particles.
    Coarsen {
        /// The fully fine `.particles`.
        fine: PathBuf,
    },
}

/// One placement: the configuration layers (files in order, then the caller's own), the
/// field, the source and the outputs.
#[derive(Debug, Clone)]
pub struct Job {
    /// TOML configuration files, merged in order.
    pub config_files: Vec<PathBuf>,
    /// The caller's layer, applied last (the command line's options).
    pub overrides: ConfigLayer,
    /// The governing (PGGF) or recorded field.
    pub field: Option<PathBuf>,
    /// Generate or import.
    pub source: Source,
    /// Where the files go.
    pub outputs: Outputs,
}

impl Job {
    /// The configuration files' layers, in order.
    fn file_layers(&self) -> Result<Vec<ConfigLayer>, PlaceError> {
        self.config_files
            .iter()
            .map(|p| config::load_layer(p))
            .collect()
    }

    /// The configuration layers: the files, then the overrides.
    fn layers(&self) -> Result<Vec<ConfigLayer>, PlaceError> {
        let mut l = self.file_layers()?;
        l.push(self.overrides.clone());
        Ok(l)
    }

    /// The resolved configuration of a generated placement (`place --dry-run` plans it).
    pub fn resolve(&self) -> Result<Resolved, PlaceError> {
        let layers = self.layers()?;
        config::resolve_layers(&layers).map_err(|e| self.blame(&layers, e))
    }

    /// A resolve error with the input of its key: the last config file that sets it, or
    /// the overrides ([`PlaceError::Override`], which the CLI names by its flag).
    fn blame(&self, layers: &[ConfigLayer], e: PlaceError) -> PlaceError {
        let PlaceError::Input(msg) = &e else {
            return e;
        };
        // the last layer that sets a key the message names (a cross-key rule names two)
        let keys = config::keys_in(msg);
        let Some((i, key)) = keys
            .iter()
            .filter_map(|k| layers.iter().rposition(|l| l.sets(k)).map(|i| (i, *k)))
            .max_by_key(|(i, _)| *i)
        else {
            return e;
        };
        if i < self.config_files.len() {
            input(format!("{}: {msg}", self.config_files[i].display()))
        } else {
            PlaceError::Override {
                key: key.to_string(),
                message: msg.clone(),
            }
        }
    }

    fn load_field(&self) -> Result<Option<FieldInput>, PlaceError> {
        let Some(p) = &self.field else {
            return Ok(None);
        };
        let loaded = ldpm_formats::load::<Field>(p).map_err(|e| input(e.to_string()))?;
        Ok(Some(FieldInput {
            field: loaded.value,
            path: p.display().to_string(),
            checksum: loaded.checksum,
        }))
    }
}

/// Places (or imports) and writes the outputs.
pub fn run(job: &Job, observer: &mut dyn Observer) -> Result<Outcome, PlaceError> {
    job.outputs.check()?;
    let (outcome, cfg) = match &job.source {
        Source::Generate { allow_partial } => {
            let cfg = job.resolve()?;
            let field = job.load_field()?;
            let mut progress = |k: usize, n: usize| {
                observer.event(Event::Progress {
                    fraction: k as f64 / n.max(1) as f64,
                    status: &format!("{k}/{n} particles"),
                })
            };
            let o = run::generate(&cfg, field.as_ref(), *allow_partial, &mut progress)?;
            (o, cfg)
        }
        Source::Import { csv, strict } => {
            let csv_name = csv.display().to_string();
            let text = std::fs::read_to_string(csv)
                .map_err(|e| input(format!("{csv_name}: cannot read the particle list: {e}")))?;
            let data = crate::import::parse_csv(&text, &csv_name)?;
            let mut layers = job.file_layers()?;
            let set = layers
                .iter()
                .chain(std::iter::once(&job.overrides))
                .fold(ConfigLayer::default(), |acc, l| acc.merged(l));
            // the grading defaults to the range of the list
            if set.grading.d0.is_none() || set.grading.da.is_none() {
                let (lo, hi) = data.diameter_range().expect("parse_csv demands a particle");
                let mut g = ConfigLayer::default();
                if set.grading.da.is_none() {
                    g.grading.da = Some(hi);
                }
                if set.grading.d0.is_none() {
                    g.grading.d0 = Some(if lo < hi { lo } else { hi * (1.0 - 1e-6) });
                }
                layers.push(g);
            }
            layers.push(job.overrides.clone());
            let cfg = config::resolve_layers(&layers)?;
            let field = job.load_field()?;
            let o = run::import_particles(&cfg, &data, &csv_name, field.as_ref(), *strict)?;
            (o, cfg)
        }
        Source::Coarsen { fine } => {
            let cfg = job.resolve()?;
            if job.field.is_some() {
                return Err(input(
                    "place coarsen takes no field: the fine set's recorded intensities are kept",
                ));
            }
            let name = fine.display().to_string();
            let loaded = ldpm_formats::load::<Particles>(fine).map_err(|e| input(e.to_string()))?;
            let o = run::coarsen(&cfg, &loaded.value, &name, loaded.checksum)?;
            (o, cfg)
        }
    };
    write(&job.outputs, &outcome, &cfg.grading, observer)?;
    Ok(outcome)
}

fn write(
    out: &Outputs,
    o: &Outcome,
    grading: &crate::grading::Fuller,
    observer: &mut dyn Observer,
) -> Result<(), PlaceError> {
    let mut wrote = |p: &Path| observer.event(Event::Info(&format!("wrote {}", p.display())));
    output::write_particles(&out.particles, o)?;
    wrote(&out.particles);
    if let Some(p) = &out.vtk {
        output::write_vtp(p, o)?;
        wrote(p);
    }
    if let Some(p) = &out.report {
        output::write_report(p, &o.report)?;
        wrote(p);
    }
    if let Some(p) = &out.sieve_plot {
        output::write_sieve_plot(p, &o.report, grading)?;
        wrote(p);
    }
    for w in &o.report.warnings {
        observer.event(Event::Warning(w));
    }
    Ok(())
}

#[derive(Debug, serde::Serialize)]
/// A summary of a `.particles` file (what `place info` prints).
pub struct Info {
    pub file: String,
    pub producer: String,
    pub producer_version: String,
    pub seed: Option<u64>,
    pub inputs: Vec<String>,
    pub specimen: ldpm_formats::particles::Specimen,
    pub scheme: String,
    pub grading: ldpm_formats::particles::Grading,
    pub gap_factor: f64,
    pub aggregate_fraction: f64,
    pub target_volume: f64,
    pub placed_volume: f64,
    pub vertex: usize,
    pub edge: usize,
    pub face: usize,
    pub interior: usize,
    pub faces: Vec<(String, usize, usize)>,
    pub largest_diameter: f64,
    pub smallest_diameter: f64,
}

/// The summary of a `.particles` file.
pub fn info(file: &Path) -> Result<Info, PlaceError> {
    let l = ldpm_formats::load::<Particles>(file).map_err(|e| input(e.to_string()))?;
    let p = &l.value;
    let count = |k: NodeKind| p.kinds.iter().filter(|&&x| x == k).count();
    let s = p.surface_count();
    let i = Info {
        file: file.display().to_string(),
        producer: l.provenance.producer.clone(),
        producer_version: l.provenance.producer_version.clone(),
        seed: l.provenance.seed,
        inputs: l
            .provenance
            .inputs
            .iter()
            .map(|r| format!("{} ({}, {:016x})", r.path, r.kind, r.checksum))
            .collect(),
        specimen: p.specimen.clone(),
        scheme: p.scheme.clone(),
        grading: p.grading.clone(),
        gap_factor: p.gap_factor,
        aggregate_fraction: p.aggregate_fraction,
        target_volume: p.target_volume,
        placed_volume: p.placed_volume,
        vertex: count(NodeKind::Vertex),
        edge: count(NodeKind::Edge),
        face: count(NodeKind::Face),
        interior: count(NodeKind::Interior),
        faces: p
            .faces
            .iter()
            .map(|f| (f.label.clone(), f.nodes.len(), f.triangles.len()))
            .collect(),
        largest_diameter: p.diameters.get(s).copied().unwrap_or(0.0),
        smallest_diameter: p.diameters.last().copied().unwrap_or(0.0),
    };
    Ok(i)
}

impl Info {
    /// The summary as `place info` prints it.
    pub fn text(&self) -> String {
        let i = self;
        let spec = crate::geometry::from_specimen(&i.specimen)
            .map(|g| g.describe())
            .unwrap_or_else(|_| format!("{:?}", i.specimen));
        let seed = i.seed.map_or("none".to_string(), |s| s.to_string());
        let mut s = format!(
            "{}: {spec}, scheme {}, by {} {} (seed {seed})\n",
            i.file, i.scheme, i.producer, i.producer_version
        );
        s += &format!(
            "  nodes: {} vertex, {} edge, {} face, {} particles (d {} … {} mm)\n",
            i.vertex, i.edge, i.face, i.interior, i.largest_diameter, i.smallest_diameter
        );
        s += &format!(
            "  grading: Fuller n = {}, d0 = {} mm, da = {} mm; v_a = {:.4}; placed {:.6e} of {:.6e} mm³; gap factor {}\n",
            i.grading.fuller_n,
            i.grading.d0,
            i.grading.da,
            i.aggregate_fraction,
            i.placed_volume,
            i.target_volume,
            i.gap_factor
        );
        for (label, n, t) in &i.faces {
            s += &format!("  face {label}: {n} nodes, {t} triangles\n");
        }
        for r in &i.inputs {
            s += &format!("  input: {r}\n");
        }
        s
    }
}
