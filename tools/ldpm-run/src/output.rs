//! Run outputs: `curve.csv`, VTK snapshots (`facets_NNNNNN.vtu`, `nodes_NNNNNN.vtu`) and the
//! `run.pvd` collection, `summary.json`.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use ldpm_formats::container::write_atomic;
use ldpm_formats::tessellation::FACETS_PER_TET;
use ldpm_formats::vec3::{add, scale, sub};
use ldpm_formats::vtk::Compression;
use ldpm_formats::vtk::unstructured::{CellKind, UnstructuredMesh};

use crate::model::Model;
use crate::solver::State;

/// Header of `curve.csv`: the columns every run writes, then one per gauge.
pub fn curve_header<'a>(gauges: impl IntoIterator<Item = &'a str>) -> String {
    let mut h = crate::config::CURVE_COLUMNS.join(",");
    for g in gauges {
        h.push(',');
        h.push_str(g);
    }
    h.push('\n');
    h
}

/// One row of the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveRow {
    /// Step.
    pub step: u64,
    /// Time, s.
    pub t: f64,
    /// Loading displacement along the loading direction, mm.
    pub displacement: f64,
    /// Load: the force of the loading plate on the specimen along its motion, N.
    pub reaction: f64,
    /// Nominal stress reaction / area, MPa.
    pub stress: f64,
    /// Nominal strain displacement / height.
    pub strain: f64,
    /// Gauge readings, in config order (mm, or strains).
    pub gauges: Vec<f64>,
    /// Energy dissipated by the facets (fracture, crushing, friction within the material),
    /// N·mm: the part of the internal work that is not stored (0 for the elastic law).
    pub dissipated: f64,
}

/// Appends rows to `curve.csv.part` while the run goes; renamed to `curve.csv` at the end.
#[derive(Debug)]
pub struct CurveWriter {
    part: PathBuf,
    done: PathBuf,
    w: BufWriter<File>,
    bytes: u64,
}

impl CurveWriter {
    /// Starts a new curve in `dir` with `header` (or continues one truncated to
    /// `resume_bytes`).
    pub fn open(dir: &Path, resume_bytes: Option<u64>, header: &str) -> io::Result<Self> {
        let part = dir.join("curve.csv.part");
        let done = dir.join("curve.csv");
        let (file, bytes) = match resume_bytes {
            Some(b) => {
                let f = OpenOptions::new().write(true).open(&part)?;
                f.set_len(b)?;
                let mut f = f;
                use std::io::Seek;
                f.seek(io::SeekFrom::Start(b))?;
                (f, b)
            }
            None => {
                let mut f = File::create(&part)?;
                f.write_all(header.as_bytes())?;
                (f, header.len() as u64)
            }
        };
        Ok(Self {
            part,
            done,
            w: BufWriter::new(file),
            bytes,
        })
    }

    /// Writes a row.
    pub fn row<H>(&mut self, r: &CurveRow, s: &State<H>) -> io::Result<()> {
        let e = &s.energy;
        let mut line = format!(
            "{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.3e}",
            r.step,
            r.t,
            r.displacement,
            r.reaction,
            r.stress,
            r.strain,
            e.kinetic,
            e.internal,
            e.external,
            e.damping,
            e.friction,
            r.dissipated,
            e.balance_error()
        );
        for g in &r.gauges {
            line.push_str(&format!(",{g:.9e}"));
        }
        line.push('\n');
        self.bytes += line.len() as u64;
        self.w.write_all(line.as_bytes())
    }

    /// Flushes and returns the byte length (recorded in checkpoints).
    pub fn flush(&mut self) -> io::Result<u64> {
        self.w.flush()?;
        self.w.get_ref().sync_data()?;
        Ok(self.bytes)
    }

    /// Flushes and renames to `curve.csv`.
    pub fn finish(mut self) -> io::Result<()> {
        self.flush()?;
        fs::rename(&self.part, &self.done)
    }
}

/// VTK snapshots and their `.pvd` collection.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Snapshots {
    /// (time, step) of every snapshot written, in order.
    pub entries: Vec<(f64, u64)>,
}

/// Whether `name` is one of [`snapshot_names`]'s (of any step).
pub fn is_snapshot_name(name: &str) -> bool {
    name.strip_prefix("facets_")
        .or_else(|| name.strip_prefix("nodes_"))
        .and_then(|r| r.strip_suffix(".vtu"))
        .and_then(|digits| digits.parse::<u64>().ok())
        .is_some_and(|step| {
            let (f, n) = snapshot_names(step);
            name == f || name == n
        })
}

fn snapshot_names(step: u64) -> (String, String) {
    (
        format!("facets_{step:07}.vtu"),
        format!("nodes_{step:07}.vtu"),
    )
}

/// Named per-facet and per-node arrays added to a snapshot by the law's outputs.
pub type ExtraFacetArrays = Vec<(String, u32, Vec<f32>)>;

impl Snapshots {
    /// Writes the snapshot of `s` into `dir` and rewrites `run.pvd`.
    pub fn write<H>(
        &mut self,
        dir: &Path,
        model: &Model,
        s: &State<H>,
        extra: ExtraFacetArrays,
    ) -> Result<(), ldpm_formats::Error> {
        let (fname, nname) = snapshot_names(s.step);
        write_facets(&dir.join(&fname), model, s, extra)?;
        write_nodes(&dir.join(&nname), model, s)?;
        self.entries.retain(|e| e.1 != s.step);
        self.entries.push((s.t, s.step));
        self.write_pvd(dir)
    }

    /// Writes `run.pvd` (part 0 facets, part 1 nodes).
    pub fn write_pvd(&self, dir: &Path) -> Result<(), ldpm_formats::Error> {
        let mut xml = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for &(t, step) in &self.entries {
            let (f, n) = snapshot_names(step);
            xml.push_str(&format!(
                "    <DataSet timestep=\"{t:.9e}\" part=\"0\" file=\"{f}\"/>\n"
            ));
            xml.push_str(&format!(
                "    <DataSet timestep=\"{t:.9e}\" part=\"1\" file=\"{n}\"/>\n"
            ));
        }
        xml.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&dir.join("run.pvd"), |w| w.write_all(xml.as_bytes()))
    }
}

fn write_facets<H>(
    path: &Path,
    model: &Model,
    s: &State<H>,
    extra: ExtraFacetArrays,
) -> Result<(), ldpm_formats::Error> {
    let nf = model.facet_count();
    let mut mesh = match &model.facet_vertices {
        Some(v) => {
            let pts: Vec<[f64; 3]> = v.iter().flatten().copied().collect();
            let mut m = UnstructuredMesh::new(&pts);
            let tris: Vec<[u32; 3]> = (0..nf as u32)
                .map(|f| [3 * f, 3 * f + 1, 3 * f + 2])
                .collect();
            m.add_cells(CellKind::Triangle, &tris);
            m
        }
        None => {
            let pts: Vec<[f64; 3]> = (0..nf)
                .map(|f| {
                    let [i, _] = model.facet_nodes[f];
                    let (x, c) = (model.positions[i as usize], model.facet_geom[f].ci);
                    [x[0] + c[0], x[1] + c[1], x[2] + c[2]]
                })
                .collect();
            let mut m = UnstructuredMesh::new(&pts);
            let verts: Vec<[u32; 1]> = (0..nf as u32).map(|f| [f]).collect();
            m.add_cells(CellKind::Vertex, &verts);
            m
        }
    };
    // The displacement of each point (for Warp By Vector): the mean of the rigid-body
    // motions of the facet's two cells at the point, u + θ × (x − x_node).
    let rigid = |i: u32, x: &[f64; 3]| {
        let (q, r) = (&s.u[i as usize], sub(*x, model.positions[i as usize]));
        [
            q[0] + q[4] * r[2] - q[5] * r[1],
            q[1] + q[5] * r[0] - q[3] * r[2],
            q[2] + q[3] * r[1] - q[4] * r[0],
        ]
    };
    let per_point = mesh.points.len() / nf.max(1);
    let disp: Vec<[f64; 3]> = mesh
        .points
        .iter()
        .enumerate()
        .map(|(p, x)| {
            let [i, j] = model.facet_nodes[p / per_point];
            scale(add(rigid(i, x), rigid(j, x)), 0.5)
        })
        .collect();
    mesh.point_vectors("displacement_mm", disp);
    let flat = |v: &[[f64; 3]]| v.iter().flatten().map(|&x| x as f32).collect::<Vec<f32>>();
    mesh.cell_array("strain_NML", 3, flat(&s.eps));
    mesh.cell_array("stress_NML_MPa", 3, flat(&s.sigma));
    mesh.cell_scalars(
        "facet_id",
        model
            .file_facet
            .iter()
            .map(|&f| f as i32)
            .collect::<Vec<i32>>(),
    );
    mesh.cell_scalars(
        "tet_id",
        model
            .file_facet
            .iter()
            .map(|&f| (f as usize / FACETS_PER_TET) as i32)
            .collect::<Vec<i32>>(),
    );
    // the facet's nodes I < J in the file's numbering (the node snapshot's node_id)
    mesh.cell_array(
        "node_IJ",
        2,
        model
            .facet_nodes
            .iter()
            .flat_map(|&[i, j]| {
                [
                    model.file_node[i as usize] as i32,
                    model.file_node[j as usize] as i32,
                ]
            })
            .collect::<Vec<i32>>(),
    );
    for (name, comps, data) in extra {
        mesh.cell_array(&name, comps, data);
    }
    mesh.write(path, Compression::Zlib(1))
}

fn write_nodes<H>(path: &Path, model: &Model, s: &State<H>) -> Result<(), ldpm_formats::Error> {
    let n = model.node_count();
    // File order: file node k is internal node internal_node[k].
    let pick = |f: &dyn Fn(usize) -> [f64; 3]| -> Vec<[f64; 3]> {
        (0..n).map(|k| f(model.internal_node[k] as usize)).collect()
    };
    let pts = pick(&|i| model.positions[i]);
    let mut mesh = UnstructuredMesh::new(&pts);
    let verts: Vec<[u32; 1]> = (0..n as u32).map(|k| [k]).collect();
    mesh.add_cells(CellKind::Vertex, &verts);
    mesh.point_vectors(
        "displacement_mm",
        pick(&|i| [s.u[i][0], s.u[i][1], s.u[i][2]]),
    );
    mesh.point_vectors("rotation_rad", pick(&|i| [s.u[i][3], s.u[i][4], s.u[i][5]]));
    mesh.point_vectors(
        "velocity_mm_s",
        pick(&|i| [s.v[i][0], s.v[i][1], s.v[i][2]]),
    );
    mesh.point_scalars(
        "kind",
        (0..n)
            .map(|k| model.kinds[model.internal_node[k] as usize] as u8)
            .collect::<Vec<u8>>(),
    );
    mesh.point_scalars(
        "diameter_mm",
        (0..n)
            .map(|k| model.diameters[model.internal_node[k] as usize])
            .collect::<Vec<f64>>(),
    );
    mesh.point_scalars("node_id", (0..n as i32).collect::<Vec<i32>>());
    mesh.write(path, Compression::Zlib(1))
}

/// `curve.png`: the load against every displacement measure of the run (the loading
/// displacement and the gauges in mm), or the nominal stress against every strain measure
/// (the platen strain and the strain gauges) when the run has strain gauges and no
/// displacement gauges; read back from the finished `curve.csv`.
pub fn curve_chart(
    dir: &Path,
    gauges: &[crate::gauges::GaugeDef],
    loading_name: &str,
) -> Result<(), String> {
    use ldpm_formats::chart::{Chart, LegendPosition, Series};
    let text = fs::read_to_string(dir.join("curve.csv")).map_err(|e| e.to_string())?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let col = |name: &str| -> Vec<f64> {
        let k = header.iter().position(|h| *h == name).unwrap_or(0);
        rows.iter()
            .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
            .collect()
    };
    let strains = gauges.iter().any(|g| g.length > 0.0) && gauges.iter().all(|g| g.length > 0.0);
    let (y, y_label, base, base_label, x_label) = if strains {
        (
            col("stress_MPa"),
            "nominal stress [MPa]",
            "strain",
            "platen strain",
            "strain [-]",
        )
    } else {
        (
            col("reaction_N").iter().map(|v| v / 1000.0).collect(),
            "load [kN]",
            "displacement_mm",
            "load-point displacement",
            "displacement [mm]",
        )
    };
    let mut chart = Chart::new(&format!(
        "{}: load against each measure ({loading_name})",
        dir.display()
    ))
    .x_label(x_label)
    .y_label(y_label)
    .legend(LegendPosition::LowerRight)
    .series(Series::line(base_label, col(base), y.clone()));
    for g in gauges.iter().filter(|g| (g.length > 0.0) == strains) {
        chart = chart.series(Series::line(&g.name, col(&g.name), y.clone()));
    }
    chart
        .save_png(dir.join("curve.png"))
        .map_err(|e| e.to_string())
}

/// `prepeak_dissipation.png`: the energy dissipated before the peak, one bar per region.
pub fn dissipation_chart(dir: &Path, split: &crate::run::DissipationSplit) -> Result<(), String> {
    use ldpm_formats::chart::{Chart, LegendPosition, Series};
    let total: f64 = split.regions.iter().map(|r| r.1).sum();
    let mut chart = Chart::new(&format!(
        "energy dissipated before the peak: {total:.3e} N·mm (step {}; facets below zero {:.2e})",
        split.step, split.negative_nmm
    ))
    .x_label("region")
    .y_label("share of the pre-peak dissipation [%]")
    .y_range(0.0, 100.0)
    .legend(LegendPosition::UpperRight);
    for (k, (name, v)) in split.regions.iter().enumerate() {
        let share = if total > 0.0 { 100.0 * v / total } else { 0.0 };
        chart = chart.series(Series::bars(name, vec![k as f64 + 1.0], vec![share], 0.7));
    }
    chart
        .save_png(dir.join("prepeak_dissipation.png"))
        .map_err(|e| e.to_string())
}
