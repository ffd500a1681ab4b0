//! The mesh files of the LDPM preprocessor (the Cusatis group's generator, Chrono Workbench /
//! LDPM Workbench, whose output Chrono's LDPM module and jax-ldpm read): `tessellate import
//! --ldpm-pre` and `tessellate export --ldpm-pre`.
//!
//! # The files (`<geo>` is the prefix, `LDPMgeo000` by default)
//!
//! | file | rows | read | written |
//! |---|---|---|---|
//! | `<geo>-data-nodes.dat` | `X Y Z`, node `i` on row `i` | yes | yes, 18-line `//` header |
//! | `<geo>-data-tets.dat` | `n0 n1 n2 n3` (0-based) | yes | yes, 19-line `//` header |
//! | `<geo>-data-particles.dat` | `n x y z d`, `d = 0` for a surface node | yes | yes, `//` header |
//! | `<geo>-data-facets.dat` | 12 per tet: `Tet IDx IDy IDz Vol pArea cx cy cz px py pz qx qy qz sx sy sz mF` | checked | yes, no header |
//! | `<geo>-data-facetsVertices.dat` | 36 per tet: (tet point, face point, edge point) of each facet | checked | yes, no header |
//! | `<geo>-para-mesh.000.vtk` | legacy VTK of the nodes and tets | no | yes |
//!
//! Comment lines start with `//` or `#`; blank lines are skipped, CRLF is accepted. The 12
//! facets of a tet follow the table both codes share (edges (0,1), (0,2), (0,3), (1,2),
//! (1,3), (2,3), two facets each, [`crate::ldpm::FACETS`]); `p` is the unit direction
//! from the edge's first local node to its second, `pArea` the facet area projected on the
//! plane normal to `p`, `Vol` the two sub-tets of the facet. Facets and facet vertices are
//! written without a header because jax-ldpm reads them with `numpy.genfromtxt`, which a
//! `//` line breaks; Chrono skips only lines that start with `/`, so it reads both forms.
//!
//! The surface nodes are fictitious particles in the construction (diameter
//! `surface_factor × d_0`, 1.1 d_0 in both codes), but the files store `d = 0` for them and
//! not `d_0` (the generator's `minPar`). The import takes `--d0`, or else infers the
//! fictitious radius from the facet vertices: on an edge from a surface node to a particle
//! of radius `r_p`, length `L`, the edge point `E` lies at `(L + r_p − r_s)/2` from the
//! particle's centre, so `r_s = L + r_p − 2|E − x_p|`.
//!
//! Numbers are written in Rust's shortest round-trip form, so an export read back gives the
//! same nodes, diameters and tets bit for bit.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use ldpm_formats::construction::{EDGES, FACETS, tet_points};
use ldpm_formats::container::write_atomic;
use ldpm_formats::particles::{Grading, NodeKind, Particles, Specimen, SurfaceFace};
use ldpm_formats::report::tess::{LdpmPreCheck, LdpmPreDiffs, LdpmPreExport};
use ldpm_formats::tessellation::{NO_NEIGHBOR, Tessellation};
use ldpm_formats::vec3::{bounding_box, cross, dot, norm, sub};

use crate::DelaunayStats;
use crate::delaunay::Delaunay;
use crate::predicates::orient;

/// The files of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Files {
    /// `<dir>/<geo>`: the path the file names extend.
    pub prefix: PathBuf,
}

impl Files {
    /// The file `<prefix>-<suffix>`.
    pub fn file(&self, suffix: &str) -> PathBuf {
        let mut s = self.prefix.as_os_str().to_os_string();
        s.push("-");
        s.push(suffix);
        PathBuf::from(s)
    }

    /// Finds the mesh: `arg` is a directory holding one `<geo>-data-nodes.dat`, or the prefix
    /// itself (`dir/LDPMgeo000`).
    pub fn locate(arg: &Path) -> Result<Self, String> {
        if arg.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(arg)
                .map_err(|e| format!("{}: {e}", arg.display()))?
                .filter_map(|e| e.ok())
                .filter_map(|e| {
                    let name = e.file_name().to_string_lossy().into_owned();
                    name.strip_suffix("-data-nodes.dat").map(|g| arg.join(g))
                })
                .collect();
            found.sort();
            return match found.len() {
                1 => Ok(Files {
                    prefix: found.remove(0),
                }),
                0 => Err(format!(
                    "{}: no <geo>-data-nodes.dat in this directory; give the directory of an LDPM-preprocessor mesh or its prefix (dir/LDPMgeo000)",
                    arg.display()
                )),
                _ => Err(format!(
                    "{}: {} meshes in this directory ({}); give the prefix of one (dir/LDPMgeo000)",
                    arg.display(),
                    found.len(),
                    found
                        .iter()
                        .map(|p| p.file_name().unwrap_or_default().to_string_lossy())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            };
        }
        let files = Files {
            prefix: arg.to_path_buf(),
        };
        let nodes = files.file("data-nodes.dat");
        if !nodes.is_file() {
            return Err(format!(
                "{}: not found; give the directory of an LDPM-preprocessor mesh or its prefix (dir/LDPMgeo000, the files being dir/LDPMgeo000-data-*.dat)",
                nodes.display()
            ));
        }
        Ok(files)
    }
}

/// The numeric rows of a text file: `(line number, values)`, comments and blank lines
/// skipped; each row has at least `min` values.
fn rows(path: &Path, min: usize, what: &str) -> Result<Vec<(usize, Vec<f64>)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with("//") || line.starts_with('#') {
            continue;
        }
        let mut v = Vec::with_capacity(min);
        for tok in line.split_whitespace() {
            v.push(tok.parse::<f64>().map_err(|_| {
                format!(
                    "{}:{}: `{tok}` is not a number (rows are {what})",
                    path.display(),
                    k + 1
                )
            })?);
        }
        if v.len() < min {
            return Err(format!(
                "{}:{}: {} values, expected {what}",
                path.display(),
                k + 1,
                v.len()
            ));
        }
        out.push((k + 1, v));
    }
    Ok(out)
}

/// An index column: a whole number in `0..n`.
fn index(path: &Path, line: usize, v: f64, n: usize, what: &str) -> Result<u32, String> {
    if v.fract() == 0.0 && v >= 0.0 && v < n as f64 {
        Ok(v as u32)
    } else {
        Err(format!(
            "{}:{line}: {what} {v} is not an index in 0..{n}",
            path.display()
        ))
    }
}

/// A tet list: rows `n0 n1 n2 n3` of 0-based node indices (`<geo>-data-tets.dat`, or any file
/// in that form for `tessellate --tets`).
pub fn read_tets(path: &Path, nodes: usize) -> Result<Vec<[u32; 4]>, String> {
    let r = rows(path, 4, "n0 n1 n2 n3 (0-based node indices)")?;
    if r.is_empty() {
        return Err(format!("{}: no tets", path.display()));
    }
    r.iter()
        .map(|(line, v)| {
            let mut t = [0u32; 4];
            for (k, x) in v.iter().take(4).enumerate() {
                t[k] = index(path, *line, *x, nodes, "node")?;
            }
            Ok(t)
        })
        .collect()
}

/// Turns a given tet list into the tetrahedralization the construction takes: each tet
/// positively oriented (a negative one has its last two vertices swapped, and is counted),
/// the neighbour across each face. Refused: a degenerate tet, a face shared by more than two
/// tets, a node in no tet.
pub fn given_tets(
    positions: &[[f64; 3]],
    tets: &[[u32; 4]],
    path: &Path,
) -> Result<(Delaunay, usize), String> {
    let bad = |m: String| format!("{}: {m}", path.display());
    let mut out = Vec::with_capacity(tets.len());
    let mut flipped = 0;
    for (k, t) in tets.iter().enumerate() {
        if let Some(&i) = t.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(bad(format!(
                "tet {k} refers to node {i}, but there are {} nodes",
                positions.len()
            )));
        }
        let x = t.map(|i| positions[i as usize]);
        // the exact orientation: a flat tet is refused, not reoriented by a rounding error
        match orient(&x[0], &x[1], &x[2], &x[3]) {
            0 => {
                return Err(bad(format!(
                    "tet {k} {t:?} has zero volume (its nodes are coplanar or repeated); remove it from the tet list"
                )));
            }
            1 => out.push(*t),
            _ => {
                flipped += 1;
                out.push([t[0], t[1], t[3], t[2]]);
            }
        }
    }
    let mut neighbors = vec![[NO_NEIGHBOR; 4]; out.len()];
    // face (sorted nodes) → the first tet and its vertex opposite the face, and how many
    let mut faces: HashMap<[u32; 3], (u32, u8, u8)> = HashMap::with_capacity(2 * out.len());
    for (t, v) in out.iter().enumerate() {
        for k in 0..4 {
            let mut f = [v[(k + 1) % 4], v[(k + 2) % 4], v[(k + 3) % 4]];
            f.sort_unstable();
            let e = faces.entry(f).or_insert((t as u32, k as u8, 0));
            e.2 += 1;
            match e.2 {
                1 => {}
                2 => {
                    let (u, j) = (e.0, e.1);
                    neighbors[u as usize][j as usize] = t as u32;
                    neighbors[t][k] = u;
                }
                _ => {
                    return Err(bad(format!(
                        "the face {f:?} belongs to three or more tets (tet {t} among them); the tet list must be a conforming mesh"
                    )));
                }
            }
        }
    }
    if let Some(i) = crate::unused_node(positions.len(), &out) {
        return Err(bad(format!(
            "node {i} is in no tet; every node needs a cell (remove it from the nodes or add its tets)"
        )));
    }
    let hull_faces = faces.values().filter(|e| e.2 == 1).count();
    let stats = DelaunayStats {
        points: positions.len(),
        tets: out.len(),
        hull_faces,
        walk_steps: 0,
        conflict_tets: 0,
        sos_decisions: 0,
    };
    Ok((
        Delaunay {
            tets: out,
            neighbors,
            stats,
        },
        flipped,
    ))
}

/// One mesh read from the files.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Where it was read from.
    pub files: Files,
    /// The nodes as a particle set (surface nodes first, as the files have them).
    pub particles: Particles,
    /// The tets of `<geo>-data-tets.dat`, as the file has them.
    pub tets: Vec<[u32; 4]>,
    /// The same tets positively oriented, with their neighbours ([`given_tets`]).
    pub dt: Delaunay,
    /// Tets of the file that were negatively oriented (reoriented in `dt`).
    pub reoriented: usize,
    /// The rows of `<geo>-data-facets.dat` (columns 0–17), if the file is there.
    pub facets: Option<Vec<[f64; 18]>>,
    /// The fictitious surface-node diameter the facet vertices imply, mm, and the spread of
    /// its estimates (largest deviation from the median), if they could be read.
    pub surface_diameter: Option<(f64, f64)>,
    /// Files read, in order.
    pub read: Vec<PathBuf>,
}

/// Reads a mesh: nodes, particle diameters and tets; the facets and facet vertices when
/// present (to check against and to infer the surface-node diameter).
pub fn read(files: &Files) -> Result<Mesh, String> {
    let mut read = Vec::new();
    let nodes_path = files.file("data-nodes.dat");
    let nodes = rows(&nodes_path, 3, "X Y Z")?;
    read.push(nodes_path.clone());
    let positions: Vec<[f64; 3]> = nodes.iter().map(|(_, v)| [v[0], v[1], v[2]]).collect();
    let n = positions.len();
    if n < 4 {
        return Err(format!(
            "{}: {n} nodes; a mesh needs at least 4",
            nodes_path.display()
        ));
    }
    let part_path = files.file("data-particles.dat");
    if !part_path.is_file() {
        return Err(format!(
            "{}: not found; the particle diameters (n x y z d) are needed for the facets",
            part_path.display()
        ));
    }
    let parts = rows(&part_path, 5, "n x y z d")?;
    read.push(part_path.clone());
    if parts.len() != n {
        return Err(format!(
            "{}: {} rows for the {n} nodes of {}",
            part_path.display(),
            parts.len(),
            nodes_path.display()
        ));
    }
    let mut diameters = vec![f64::NAN; n];
    let size = bbox_size(&positions);
    for (line, v) in &parts {
        let i = index(&part_path, *line, v[0], n, "node")? as usize;
        if !diameters[i].is_nan() {
            return Err(format!(
                "{}:{line}: node {i} appears twice",
                part_path.display()
            ));
        }
        let off = (0..3)
            .map(|a| (v[1 + a] - positions[i][a]).abs())
            .fold(0.0, f64::max);
        if off > 1e-6 * size {
            return Err(format!(
                "{}:{line}: node {i} at ({}, {}, {}) is {off:.3e} mm from its position in {}; the two files are not of one mesh",
                part_path.display(),
                v[1],
                v[2],
                v[3],
                nodes_path.display()
            ));
        }
        if !(v[4] >= 0.0 && v[4].is_finite()) {
            return Err(format!(
                "{}:{line}: diameter {} of node {i} is not a non-negative number",
                part_path.display(),
                v[4]
            ));
        }
        diameters[i] = v[4];
    }
    let surface = diameters.iter().take_while(|&&d| d == 0.0).count();
    if let Some(k) = diameters[surface..].iter().position(|&d| d == 0.0) {
        return Err(format!(
            "{}: node {} has d = 0 (a surface node) after particle {}; the generator lists the surface nodes first",
            part_path.display(),
            surface + k,
            surface
        ));
    }
    let tets_path = files.file("data-tets.dat");
    let tets = read_tets(&tets_path, n)?;
    let (dt, reoriented) = given_tets(&positions, &tets, &tets_path)?;
    read.push(tets_path);
    let nt = tets.len();

    let facets_path = files.file("data-facets.dat");
    let facets = if facets_path.is_file() {
        let r = rows(
            &facets_path,
            18,
            "Tet IDx IDy IDz Vol pArea cx cy cz px py pz qx qy qz sx sy sz mF",
        )?;
        read.push(facets_path.clone());
        if r.len() != 12 * nt {
            return Err(format!(
                "{}: {} facets for {nt} tets (12 per tet expected)",
                facets_path.display(),
                r.len()
            ));
        }
        let mut f = Vec::with_capacity(r.len());
        for (k, (line, v)) in r.iter().enumerate() {
            if v[0] != (k / 12) as f64 {
                return Err(format!(
                    "{}:{line}: facet of tet {}, expected {} (12 rows per tet, in tet order)",
                    facets_path.display(),
                    v[0],
                    k / 12
                ));
            }
            f.push(std::array::from_fn(|c| v[c]));
        }
        Some(f)
    } else {
        None
    };
    let verts_path = files.file("data-facetsVertices.dat");
    // inferred from the edge points between surface nodes and particles, if both are there
    let surface_diameter = match verts_path.is_file() && surface > 0 && surface < n {
        true => {
            let r = rows(&verts_path, 3, "X Y Z")?;
            read.push(verts_path.clone());
            if r.len() != 36 * nt {
                return Err(format!(
                    "{}: {} facet vertices for {nt} tets (36 per tet expected; a de-duplicated facetsVerticesNew file cannot be read)",
                    verts_path.display(),
                    r.len()
                ));
            }
            infer_surface_diameter(&positions, &diameters, &tets, &r)
        }
        false => None,
    };
    let particles = particle_set(positions, diameters, &dt, &nodes_path)?;
    Ok(Mesh {
        files: files.clone(),
        particles,
        tets,
        dt,
        reoriented,
        facets,
        surface_diameter,
        read,
    })
}

impl Mesh {
    /// The fictitious diameter of the surface nodes, mm, and where it came from: `--d0`
    /// (`surface_factor × d0`), the facet vertices (refused when they imply more than one:
    /// a zoned mesh), or none for a mesh without surface nodes.
    pub fn surface_diameter(
        &self,
        d0: Option<f64>,
        surface_factor: f64,
    ) -> Result<(&'static str, f64), String> {
        match (d0, self.surface_diameter) {
            (Some(d0), _) => Ok(("--d0", surface_factor * d0)),
            (None, Some((d, spread))) if spread > 1e-6 * d => Err(format!(
                "{}: the facet vertices imply surface-node diameters from {:.6} to {:.6} mm, not one; give the generator's minimum particle size with --d0",
                self.files.file("data-facetsVertices.dat").display(),
                d - spread,
                d + spread
            )),
            (None, Some((d, _))) => Ok(("facet vertices", d)),
            (None, None) if self.particles.surface_count() == 0 => Ok(("no surface nodes", 0.0)),
            (None, None) => Err(format!(
                "{}: the surface nodes' fictitious diameter is not in the files (no facet vertices to infer it from); give the generator's minimum particle size with --d0",
                self.files.prefix.display()
            )),
        }
    }
}

fn bbox_size(p: &[[f64; 3]]) -> f64 {
    let (lo, hi) = bounding_box(p);
    (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max)
}

/// The median fictitious surface diameter the edge points imply, and the largest deviation
/// from it (see the module docs).
fn infer_surface_diameter(
    x: &[[f64; 3]],
    d: &[f64],
    tets: &[[u32; 4]],
    verts: &[(usize, Vec<f64>)],
) -> Option<(f64, f64)> {
    let mut r_s = Vec::new();
    for (t, v) in tets.iter().enumerate() {
        for (f, &(e, _)) in FACETS.iter().enumerate() {
            let (a, b) = EDGES[e];
            let (ga, gb) = (v[a] as usize, v[b] as usize);
            let (s, p) = match (d[ga] == 0.0, d[gb] == 0.0) {
                (true, false) => (ga, gb),
                (false, true) => (gb, ga),
                _ => continue,
            };
            let ev = &verts[36 * t + 3 * f + 2].1;
            let ep = [ev[0], ev[1], ev[2]];
            let l = norm(sub(x[s], x[p]));
            r_s.push(l + 0.5 * d[p] - 2.0 * norm(sub(ep, x[p])));
        }
    }
    if r_s.is_empty() {
        return None;
    }
    r_s.sort_by(f64::total_cmp);
    let med = r_s[r_s.len() / 2];
    let spread = (r_s[0] - med).abs().max((r_s[r_s.len() - 1] - med).abs());
    Some((2.0 * med, 2.0 * spread))
}

/// The nodes as a particle set: the specimen (a box or a z-axis cylinder) from the surface
/// nodes, each surface node classified by the faces it lies on, and each face's triangles
/// from the boundary of the tets.
fn particle_set(
    positions: Vec<[f64; 3]>,
    diameters: Vec<f64>,
    dt: &Delaunay,
    nodes_path: &Path,
) -> Result<Particles, String> {
    let n = positions.len();
    let (lo, hi) = bounding_box(&positions);
    let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let size = ext.iter().copied().fold(0.0, f64::max);
    // the generator's surface mesh is stored in single precision
    let tol = 1e-5 * size;
    let surface: Vec<usize> = (0..n).filter(|&i| diameters[i] == 0.0).collect();
    let on_planes = |x: &[f64; 3]| -> Vec<usize> {
        (0..6)
            .filter(|&f| {
                let a = f / 2;
                let w = if f % 2 == 0 { lo[a] } else { hi[a] };
                (x[a] - w).abs() <= tol
            })
            .collect()
    };
    let box_labels = ["x-", "x+", "y-", "y+", "z-", "z+"];
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let radius = 0.5 * ext[0];
    let on_cylinder = |x: &[f64; 3]| -> Vec<usize> {
        let rho = ((x[0] - centre[0]).powi(2) + (x[1] - centre[1]).powi(2)).sqrt();
        let mut f = Vec::new();
        if (x[2] - lo[2]).abs() <= tol {
            f.push(0);
        }
        if (x[2] - hi[2]).abs() <= tol {
            f.push(1);
        }
        if (rho - radius).abs() <= tol {
            f.push(2);
        }
        f
    };
    let is_box = surface
        .iter()
        .all(|&i| !on_planes(&positions[i]).is_empty());
    let is_cyl = !is_box
        && (ext[0] - ext[1]).abs() <= tol
        && surface
            .iter()
            .all(|&i| !on_cylinder(&positions[i]).is_empty());
    let (labels, member, specimen): (Vec<&str>, Vec<Vec<usize>>, Specimen) = if surface.is_empty()
        || is_box
    {
        let specimen = if (ext[0] - ext[1]).abs() <= tol && (ext[1] - ext[2]).abs() <= tol {
            Specimen::Cube { edge: ext[0] }
        } else {
            Specimen::Prism {
                lx: ext[0],
                ly: ext[1],
                lz: ext[2],
            }
        };
        let member = (0..n)
            .map(|i| {
                if diameters[i] == 0.0 {
                    on_planes(&positions[i])
                } else {
                    Vec::new()
                }
            })
            .collect();
        (box_labels.to_vec(), member, specimen)
    } else if is_cyl {
        let member = (0..n)
            .map(|i| {
                if diameters[i] == 0.0 {
                    on_cylinder(&positions[i])
                } else {
                    Vec::new()
                }
            })
            .collect();
        (
            vec!["z-", "z+", "side"],
            member,
            Specimen::Cylinder {
                diameter: ext[0],
                height: ext[2],
            },
        )
    } else {
        let i = surface
            .iter()
            .copied()
            .find(|&i| on_planes(&positions[i]).is_empty())
            .unwrap_or(surface[0]);
        let x = positions[i];
        return Err(format!(
            "{}: surface node {i} at ({}, {}, {}) lies on no face of the nodes' bounding box, nor of a z-axis cylinder; tessellate import reads boxes and z-axis cylinders",
            nodes_path.display(),
            x[0],
            x[1],
            x[2]
        ));
    };
    let kinds: Vec<NodeKind> = (0..n)
        .map(|i| {
            if diameters[i] > 0.0 {
                NodeKind::Interior
            } else {
                match member[i].len() {
                    1 => NodeKind::Face,
                    2 => NodeKind::Edge,
                    _ => NodeKind::Vertex,
                }
            }
        })
        .collect();
    // boundary triangles: the faces without a neighbour, counter-clockwise seen from outside
    // their (positive) tet
    let mut hull: Vec<[u32; 3]> = Vec::new();
    for (v, nb) in dt.tets.iter().zip(&dt.neighbors) {
        for k in (0..4).filter(|&k| nb[k] == NO_NEIGHBOR) {
            hull.push(match k {
                0 => [v[1], v[3], v[2]],
                1 => [v[0], v[2], v[3]],
                2 => [v[0], v[3], v[1]],
                _ => [v[0], v[1], v[2]],
            });
        }
    }
    hull.sort_unstable();
    let mut faces: Vec<SurfaceFace> = labels
        .iter()
        .map(|l| SurfaceFace {
            label: l.to_string(),
            nodes: Vec::new(),
            triangles: Vec::new(),
        })
        .collect();
    for i in 0..n {
        for &f in &member[i] {
            faces[f].nodes.push(i as u32);
        }
    }
    if !surface.is_empty() {
        for tri in hull {
            let common: Vec<usize> = member[tri[0] as usize]
                .iter()
                .copied()
                .filter(|f| tri[1..].iter().all(|&j| member[j as usize].contains(f)))
                .collect();
            let [a, b, c] = tri.map(|i| positions[i as usize]);
            let nrm = cross(sub(b, a), sub(c, a));
            let outward = |f: usize| -> f64 {
                let dir = if labels.len() == 6 {
                    let mut e = [0.0; 3];
                    e[f / 2] = if f.is_multiple_of(2) { -1.0 } else { 1.0 };
                    e
                } else if f < 2 {
                    [0.0, 0.0, if f == 0 { -1.0 } else { 1.0 }]
                } else {
                    let m = [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0];
                    [m[0] - centre[0], m[1] - centre[1], 0.0]
                };
                dot(nrm, dir) / norm(nrm).max(f64::MIN_POSITIVE) / norm(dir).max(f64::MIN_POSITIVE)
            };
            let Some(best) = common
                .iter()
                .copied()
                .max_by(|&f, &g| outward(f).total_cmp(&outward(g)))
            else {
                return Err(format!(
                    "{}: the boundary of the tets has a triangle {tri:?} that is not on one face of the specimen (an interior node is exposed or the tets do not fill the specimen)",
                    nodes_path.display()
                ));
            };
            faces[best].triangles.push(tri);
        }
    }
    faces.retain(|f| !f.nodes.is_empty());
    let da = diameters.iter().copied().fold(0.0, f64::max);
    let placed_volume = diameters
        .iter()
        .map(|d| std::f64::consts::PI / 6.0 * d * d * d)
        .sum();
    let d_min = diameters
        .iter()
        .copied()
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min);
    Ok(Particles {
        specimen,
        grading: Grading {
            fuller_n: 0.5,
            d0: if d_min.is_finite() { d_min } else { 0.0 },
            da,
        },
        aggregate_fraction: 0.0,
        target_volume: placed_volume,
        placed_volume,
        scheme: "ldpm-pre".into(),
        gap_factor: 0.0,
        intensity: vec![0.0; n],
        positions,
        diameters,
        kinds,
        faces,
        zoning: None,
    })
}

/// The largest differences between a tessellation built on a file's tets and the file's own
/// facets. Facets are matched by their edge and face, so a tet the import reoriented is
/// compared facet for facet; the tets whose construction points were pulled inside
/// ([`crate::ldpm::REPAIR_MARGIN`], which the generator does not do) are counted and left
/// out of the `regular` maxima.
pub fn compare(
    tess: &Tessellation,
    repaired: &[bool],
    file_tets: &[[u32; 4]],
    file: &[[f64; 18]],
) -> LdpmPreCheck {
    let mut c = LdpmPreCheck {
        facets: file.len(),
        repaired_tets: repaired.iter().filter(|&&r| r).count(),
        ..Default::default()
    };
    let f = &tess.facets;
    for (t, ft) in file_tets.iter().enumerate() {
        let keys: [(u32, u32, u32); 12] = std::array::from_fn(|k| {
            let (e, opp) = FACETS[k];
            let (a, b) = EDGES[e];
            let (i, j) = (ft[a].min(ft[b]), ft[a].max(ft[b]));
            (i, j, ft[opp])
        });
        let ours = tess.tets[t];
        for (k, &(e, opp)) in FACETS.iter().enumerate() {
            let (a, b) = EDGES[e];
            let key = (ours[a].min(ours[b]), ours[a].max(ours[b]), ours[opp]);
            let Some(fk) = keys.iter().position(|&q| q == key) else {
                continue;
            };
            let row = &file[12 * t + fk];
            let g = 12 * t + k;
            let (fa, fb) = EDGES[FACETS[fk].0];
            // p runs from the file's first local node to its second; n from I to J (I < J)
            let s = if ft[fa] < ft[fb] { 1.0 } else { -1.0 };
            let p = [s * row[9], s * row[10], s * row[11]];
            let dn = norm(sub(f.normal[g], p));
            let dc = norm(sub(f.centroid[g], [row[6], row[7], row[8]]));
            let da = (f.area[g] - row[5]).abs() / row[5].abs().max(f64::MIN_POSITIVE);
            let vol = f.sub_volumes[g][0] + f.sub_volumes[g][1];
            let dv = (vol - row[4]).abs() / row[4].abs().max(f64::MIN_POSITIVE);
            let widen = |m: &mut LdpmPreDiffs| {
                m.normal = m.normal.max(dn);
                m.centroid_mm = m.centroid_mm.max(dc);
                m.area_rel = m.area_rel.max(da);
                m.sub_volume_rel = m.sub_volume_rel.max(dv);
            };
            widen(&mut c.all);
            if !repaired[t] {
                widen(&mut c.regular);
            }
        }
    }
    c
}

/// The files an export writes, as suffixes of the prefix, in the order written.
pub const EXPORTED: [&str; 6] = [
    "data-nodes.dat",
    "data-tets.dat",
    "data-particles.dat",
    "data-facets.dat",
    "data-facetsVertices.dat",
    "para-mesh.000.vtk",
];

fn header(w: &mut impl Write, title: &str, structure: &[&str]) -> std::io::Result<()> {
    let rule =
        "// ================================================================================";
    writeln!(w, "{rule}")?;
    writeln!(
        w,
        "// ldpmkit {} - tessellate export --ldpm-pre",
        env!("CARGO_PKG_VERSION")
    )?;
    writeln!(w, "//")?;
    writeln!(
        w,
        "// The LDPM-preprocessor layout (Chrono Workbench), read by Chrono::LDPM and jax-ldpm."
    )?;
    writeln!(
        w,
        "// Units: mm. Numbers in shortest round-trip form (read back bit for bit)."
    )?;
    for _ in 0..5 {
        writeln!(w, "//")?;
    }
    writeln!(w, "{rule}")?;
    writeln!(w, "// {title}")?;
    writeln!(w, "{rule}")?;
    writeln!(w, "//")?;
    writeln!(w, "// Data Structure:")?;
    for s in structure {
        writeln!(w, "// {s}")?;
    }
    writeln!(w, "//")?;
    writeln!(w, "{rule}")
}

/// Writes a tessellation as LDPM-preprocessor files `<prefix>-data-*.dat` and
/// `<prefix>-para-mesh.000.vtk` (each written whole or not at all).
pub fn export(tess: &Tessellation, prefix: &Path) -> Result<LdpmPreExport, ldpm_formats::Error> {
    let files = Files {
        prefix: prefix.to_path_buf(),
    };
    let x = &tess.nodes.positions;
    let n = x.len();
    let nt = tess.tets.len();
    let surface = |i: usize| tess.nodes.kinds[i] != NodeKind::Interior;
    let mut written = Vec::new();

    let p = files.file(EXPORTED[0]);
    write_atomic(&p, |w| {
        header(w, "Node Data File", &["X Y Z"])?;
        for q in x {
            writeln!(w, "{:?} {:?} {:?}", q[0], q[1], q[2])?;
        }
        Ok(())
    })?;
    written.push(p);

    let p = files.file(EXPORTED[1]);
    write_atomic(&p, |w| {
        header(
            w,
            "Tetrahedra Data File",
            &[
                "Node 1 Node 2 Node 3 Node 4",
                "Note: Node numbers are zero-indexed",
            ],
        )?;
        for t in &tess.tets {
            writeln!(w, "{} {} {} {}", t[0], t[1], t[2], t[3])?;
        }
        Ok(())
    })?;
    written.push(p);

    let p = files.file(EXPORTED[2]);
    write_atomic(&p, |w| {
        header(
            w,
            "Particle Data File",
            &[
                "n x y z d",
                "Note: d = 0 for the surface nodes (fictitious particles in the facets)",
            ],
        )?;
        for (i, q) in x.iter().enumerate() {
            let d = if surface(i) {
                0.0
            } else {
                tess.nodes.diameters[i]
            };
            writeln!(w, "{i} {:?} {:?} {:?} {:?}", q[0], q[1], q[2], d)?;
        }
        Ok(())
    })?;
    written.push(p);

    let f = &tess.facets;
    let p = files.file(EXPORTED[3]);
    write_atomic(&p, |w| {
        for (t, v) in tess.tets.iter().enumerate() {
            for (k, &(e, _)) in FACETS.iter().enumerate() {
                let g = 12 * t + k;
                let (a, b) = EDGES[e];
                // p from the first local node of the edge to the second; n runs I → J, I < J
                let s = if v[a] < v[b] { 1.0 } else { -1.0 };
                let pn = f.normal[g].map(|c| s * c);
                let q = f.tangent_m[g];
                let sv = cross(pn, q);
                let c = f.centroid[g];
                let id = 3 * g;
                writeln!(
                    w,
                    "{t} {} {} {} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} 0",
                    id,
                    id + 1,
                    id + 2,
                    f.sub_volumes[g][0] + f.sub_volumes[g][1],
                    f.area[g],
                    c[0],
                    c[1],
                    c[2],
                    pn[0],
                    pn[1],
                    pn[2],
                    q[0],
                    q[1],
                    q[2],
                    sv[0],
                    sv[1],
                    sv[2]
                )?;
            }
        }
        Ok(())
    })?;
    written.push(p);

    let p = files.file(EXPORTED[4]);
    write_atomic(&p, |w| {
        for v in &tess.tets {
            let xs = v.map(|i| x[i as usize]);
            let rs = v.map(|i| 0.5 * tess.nodes.diameters[i as usize]);
            let pts = tet_points(*v, xs, rs);
            for &(e, k) in FACETS.iter() {
                for q in [pts.t, pts.f[k], pts.e[e]] {
                    writeln!(w, "{:?} {:?} {:?}", q[0], q[1], q[2])?;
                }
            }
        }
        Ok(())
    })?;
    written.push(p);

    let p = files.file(EXPORTED[5]);
    write_atomic(&p, |w| {
        writeln!(w, "# vtk DataFile Version 2.0")?;
        writeln!(w, "Unstructured Grid")?;
        writeln!(w, "ASCII")?;
        writeln!(w, "DATASET UNSTRUCTURED_GRID")?;
        writeln!(w, "POINTS {n} double")?;
        for q in x {
            writeln!(w, "{:?} {:?} {:?}", q[0], q[1], q[2])?;
        }
        writeln!(w)?;
        writeln!(w, "CELLS {nt} {}", 5 * nt)?;
        for t in &tess.tets {
            writeln!(w, "4 {} {} {} {}", t[0], t[1], t[2], t[3])?;
        }
        writeln!(w)?;
        writeln!(w, "CELL_TYPES {nt}")?;
        for _ in 0..nt {
            writeln!(w, "10")?;
        }
        Ok(())
    })?;
    written.push(p);

    Ok(LdpmPreExport {
        files: written.iter().map(|p| p.display().to_string()).collect(),
        nodes: n,
        surface_nodes: (0..n).filter(|&i| surface(i)).count(),
        tets: nt,
        facets: f.len(),
        not_written: tess.materials.iter().map(|m| m.property.clone()).collect(),
    })
}
