//! Placement of the particles, largest to smallest: IRPP and PGGF.
//!
//! # Rules a position must pass (both schemes)
//!
//! For a particle of radius `r` at `x`, with the gap factor δ_s:
//!
//! * **particles**: the clear gap to every placed particle `k` is at least
//!   `δ_s·(r + r_k)`, i.e. `|x − x_k| ≥ (1 + δ_s)(r + r_k)` (the seed's minimum-distance rule);
//! * **surface nodes**: the same rule against every surface node, which counts with the
//!   radius `r_s` it gets in the tessellation (`r_s = 0.55·d_0` by default, half of the
//!   fictitious diameter 1.1·d_0), so that no particle reaches into a surface node's cell;
//! * **boundary**: the particle lies inside with a clear gap of at least `δ_s·r` to the
//!   surface (the wall counts as a partner of radius 0): `distance(x, surface) ≥ (1 + δ_s)·r`.
//!
//! # IRPP (independent random particle placement)
//!
//! Each particle draws uniform random positions until one passes the rules, so its position
//! is uniform over the region still admissible for it. Two samplers give that same
//! distribution at different costs (`sampler`):
//!
//! * `uniform`: positions uniform in the specimen shrunk by `(1 + δ_s)·r` (the region the
//!   boundary rule allows), i.e. drawing in the whole specimen and rejecting boundary
//!   crossings without the wasted draws;
//! * `voxel` (default): as `uniform` until 80 % of the dead-voxel map ([`crate::deadmap`]) is
//!   dead, then positions uniform in the live voxels. Dead voxels hold no admissible point,
//!   so this is again uniform over the admissible region; near saturation it needs about
//!   ten times fewer draws.
//!
//! Before the grid query every test looks the position up in the dead-voxel map; a dead
//! voxel means the grid query would reject it too, so this only saves time.
//!
//! # PGGF (particle generation governed by a field), the seed's §4.1
//!
//! `N_0` random positions (uniform in the specimen, `N_0` = the number of particles) get their
//! intensities from the field and enter a max-priority queue. The particle at the head of the
//! size list takes the position at the head of the queue; if it conflicts with the boundary,
//! a placed particle or a surface node, the position is discarded for good and a fresh random
//! position is drawn, evaluated and pushed into the queue (no re-sort). Ties in intensity go
//! to the older position. Fresh positions are uniform in the whole specimen, as the seed
//! describes, so the free-space sampler of IRPP does not apply; candidates that fall in a
//! dead voxel are kept in a second, lighter queue with their priority only (they can only be
//! discarded), which gives the same sequence of placements at a lower cost per discard.
//!
//! # Jamming
//!
//! A particle that fails `max_attempts` consecutive positions ends the placement: the result
//! carries the particles placed so far and where it stopped.
//!
//! The placement is sequential by nature (each particle sees the ones before it) and runs on
//! one thread; its random streams are tied to the run seed, not to threads.

pub use ldpm_formats::report::place::AttemptStats;

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use ldpm_formats::field::Field;
use ldpm_formats::zoning::Zoning;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::deadmap::DeadMap;
use crate::geometry::Geometry;
use crate::grid::SphereGrid;

/// IRPP draws from the live voxels once this fraction of the dead-voxel map is dead.
pub const LIVE_SAMPLING_ABOVE: f64 = 0.8;

/// Random stream of the candidate positions.
pub const STREAM_POSITIONS: u64 = 2;

/// Placement scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// Independent random particle placement.
    #[default]
    Irpp,
    /// Particle generation governed by a field (the seed's §4.1).
    Pggf,
}

impl Scheme {
    /// Name as written in configs and artifacts.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Irpp => "irpp",
            Scheme::Pggf => "pggf",
        }
    }
}

/// The rules of a placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    /// Gap factor δ_s (clear gap ≥ δ_s·(r_1 + r_2)).
    pub gap_factor: f64,
    /// Radius a surface node counts with in the gap rule, mm.
    pub surface_node_radius: f64,
    /// Consecutive failed positions after which a particle jams.
    pub max_attempts: u64,
    /// IRPP position sampler.
    pub sampler: Sampler,
    /// Use the dead-voxel map (faster; the same placement for PGGF and for IRPP with the
    /// `uniform` sampler; off only to check that claim). The `voxel` sampler needs it.
    pub dead_voxels: bool,
}

/// How IRPP draws positions (both are uniform over the admissible region).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Sampler {
    /// Uniform in the specimen, then uniform in the live voxels near saturation.
    #[default]
    Voxel,
    /// Uniform in the specimen throughout.
    Uniform,
}

impl Sampler {
    /// Name as written in configs.
    pub fn name(self) -> &'static str {
        match self {
            Sampler::Voxel => "voxel",
            Sampler::Uniform => "uniform",
        }
    }
}

/// Result of a placement.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// Centres of the placed particles, in placement order (largest first), mm.
    pub positions: Vec<[f64; 3]>,
    /// Field intensity at each placed centre (empty without a field).
    pub intensity: Vec<f32>,
    /// Attempt counters.
    pub stats: AttemptStats,
    /// If the placement jammed: the index (in the size list) of the particle that found no
    /// position, and the attempts spent on it.
    pub jam: Option<(usize, u64)>,
}

/// A field that governs (PGGF) or is only recorded at the nodes (IRPP): the field and the
/// length `d` its unit box maps onto.
///
/// [`FieldMap::at`] is [`Field::sample_physical`] (a test checks the bits), whose inner
/// loop avoids out-of-line `floor` calls because PGGF evaluates the field once per
/// candidate, tens of millions of times for a fine mesh.
#[derive(Debug, Clone, Copy)]
pub struct FieldMap<'a> {
    /// The field (3D).
    pub field: &'a Field,
    /// Physical edge of the field's box, mm (the specimen's largest dimension).
    pub d: f64,
}

impl<'a> FieldMap<'a> {
    /// The field `field` mapped onto `[0, d]^3`.
    pub fn new(field: &'a Field, d: f64) -> Self {
        Self { field, d }
    }

    /// Intensity at `x` (mm): trilinear interpolation, clamped outside the sample centres
    /// (`Field::sample_physical`).
    #[inline]
    pub fn at(&self, x: [f64; 3]) -> f64 {
        self.field.sample_physical(x, self.d)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Accept,
    Boundary,
    /// Finer than the zoning allows there.
    Zone,
    DeadVoxel,
    Overlap,
}

/// The zones of a multi-resolution specimen as the placement sees them: where each size may
/// go, and the gap-rule radius of each surface node (that of the local d0).
#[derive(Debug, Clone, Copy)]
pub struct Zoned<'a> {
    /// The zoning.
    pub zoning: &'a Zoning,
    /// Gap-rule radius of each surface node, mm (same order as the surface positions).
    pub surface_radii: &'a [f64],
}

struct Placer<'a> {
    geometry: &'a dyn Geometry,
    zoning: Option<&'a Zoning>,
    grid: SphereGrid,
    /// Dead-voxel map for the smallest radius of the list (see `deadmap`).
    dead: Option<DeadMap>,
    n_surface: u32,
    factor: f64,
    stats: AttemptStats,
}

impl<'a> Placer<'a> {
    fn new(
        geometry: &'a dyn Geometry,
        surface: &[[f64; 3]],
        diameters: &[f64],
        rules: &Rules,
        zoned: Option<Zoned<'a>>,
    ) -> Self {
        let (d_max, d_min) = extremes(diameters);
        let factor = 1.0 + rules.gap_factor;
        let reach_min = factor * 0.5 * d_min;
        let radius_of = |i: usize| zoned.map_or(rules.surface_node_radius, |z| z.surface_radii[i]);
        let rs_max = (0..surface.len())
            .map(radius_of)
            .fold(rules.surface_node_radius, f64::max);
        let reach_max = factor * (0.5 * d_max).max(rs_max);
        let mut grid = SphereGrid::new(geometry.bbox(), reach_max, 2.0 * reach_min);
        let mut dead = (rules.dead_voxels && !diameters.is_empty()).then(|| {
            let mut m = DeadMap::new(geometry.bbox(), reach_min);
            m.mark_outside(geometry);
            m
        });
        for (i, &p) in surface.iter().enumerate() {
            let rs = factor * radius_of(i);
            grid.insert(p, rs);
            if let Some(m) = dead.as_mut() {
                m.mark_ball(p, rs);
            }
        }
        Self {
            geometry,
            zoning: zoned.map(|z| z.zoning),
            grid,
            dead,
            n_surface: surface.len() as u32,
            factor,
            stats: AttemptStats::default(),
        }
    }

    /// Tests a position for a particle of radius `r` (at least the list's smallest).
    #[inline]
    fn test(&mut self, x: [f64; 3], r: f64, boundary_known_ok: bool) -> bool {
        self.check(x, r, boundary_known_ok) == Outcome::Accept
    }

    #[inline]
    fn check(&mut self, x: [f64; 3], r: f64, boundary_known_ok: bool) -> Outcome {
        self.stats.total += 1;
        let reach = self.factor * r;
        if !boundary_known_ok && !self.geometry.contains(x, reach) {
            self.stats.rejected_boundary += 1;
            return Outcome::Boundary;
        }
        // a size may only go where the zoning's d_min allows it (sizes only decrease, so a
        // position refused here is refused for every later particle too)
        if self
            .zoning
            .is_some_and(|z| z.d_min(x) > 2.0 * r * (1.0 + 1e-12))
        {
            self.stats.rejected_zone += 1;
            return Outcome::Zone;
        }
        if self.dead.as_ref().is_some_and(|m| m.is_dead(x)) {
            self.stats.rejected_dead_voxel += 1;
            return Outcome::DeadVoxel;
        }
        match self.grid.first_conflict(x, reach) {
            None => Outcome::Accept,
            Some(id) if id < self.n_surface => {
                self.stats.rejected_surface_node += 1;
                Outcome::Overlap
            }
            Some(_) => {
                self.stats.rejected_particle += 1;
                Outcome::Overlap
            }
        }
    }

    fn commit(&mut self, x: [f64; 3], r: f64) {
        let reach = self.factor * r;
        self.grid.insert(x, reach);
        if let Some(m) = self.dead.as_mut() {
            m.mark_ball(x, reach);
        }
    }

    fn finish(&mut self) -> AttemptStats {
        if let Some(m) = &self.dead {
            self.stats.dead_voxel_fraction = m.dead_fraction();
        }
        self.stats
    }
}

/// Random stream of [`reseat`]'s tries.
pub const STREAM_RESEAT: u64 = 4;

/// Tries of [`reseat`] at random positions near a particle, after the pushes.
pub const RESEAT_TRIES: usize = 4000;

/// Tries of [`reseat`] anywhere in the specimen, after those near the particle.
pub const RESEAT_ANYWHERE: usize = 200_000;

/// Where [`reseat`] put a particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Seat {
    /// Where it was.
    Kept,
    /// Moved here: a kept surface node crowded it where it was.
    Moved([f64; 3]),
    /// Crowded, and no free position was found.
    Dropped,
}

/// Seats the particles of a coarsened set (`place coarsen`; centres and diameters, largest
/// first) against the kept `surface`, by the placement's own rules. A first pass keeps every
/// particle its position still allows (the set obeyed the rules against the finer surface it
/// was placed on, so only a coarser surface node can refuse one). A second pass, largest
/// first, moves each refused one: pushed away from the surface along the gradient of the
/// signed distance by steps of a quarter of its radius up to its diameter; failing that, to
/// the first free position of [`RESEAT_TRIES`] drawn uniformly within d_a of where it was,
/// then of [`RESEAT_ANYWHERE`] drawn in the whole specimen (as a placement would seat it);
/// failing that, it is dropped. A particle from outside the finest region (where `d_min` is
/// the finest d0) never moves into it, and one from inside it (a surface node of the
/// transition next to the zone can crowd it) is only pushed, staying inside it: the fine zones
/// keep the fine set's particles but those few. The result depends on `seed` only.
#[allow(clippy::too_many_arguments)]
pub fn reseat(
    geometry: &dyn Geometry,
    surface: &[[f64; 3]],
    particles: &[([f64; 3], f64)],
    rules: &Rules,
    zoned: Zoned<'_>,
    da: f64,
    seed: u64,
) -> Vec<Seat> {
    let diameters: Vec<f64> = particles.iter().map(|p| p.1).collect();
    let mut placer = Placer::new(geometry, surface, &diameters, rules, Some(zoned));
    let mut seats: Vec<Seat> = particles
        .iter()
        .map(|&(x, d)| {
            if placer.test(x, 0.5 * d, false) {
                placer.commit(x, 0.5 * d);
                Seat::Kept
            } else {
                Seat::Dropped
            }
        })
        .collect();
    let mut rng = Pcg64Mcg::seed_from_u64(ldpm_formats::seed::derive(seed, STREAM_RESEAT));
    let finest = zoned.zoning.finest_d0() * (1.0 + 1e-9);
    let coarse_here = |y: [f64; 3]| zoned.zoning.d_min(y) > finest;
    let inward = |x: [f64; 3]| {
        // the gradient of the signed distance (positive inside) by central differences
        let h = 1e-3;
        let g = [0, 1, 2].map(|a| {
            let (mut p, mut m) = (x, x);
            p[a] += h;
            m[a] -= h;
            (geometry.signed_distance(p) - geometry.signed_distance(m)) / (2.0 * h)
        });
        let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if n > 0.0 { g.map(|v| v / n) } else { [0.0; 3] }
    };
    let (lo, hi) = geometry.sampling_box(0.0);
    for (seat, &(x, d)) in seats.iter_mut().zip(particles) {
        if *seat == Seat::Kept {
            continue;
        }
        let r = 0.5 * d;
        let mut try_at = |y: [f64; 3]| {
            let ok = placer.test(y, r, false);
            if ok {
                placer.commit(y, r);
            }
            ok
        };
        let dir = inward(x);
        let coarse = coarse_here(x);
        let pushed = (1..=8)
            .map(|k| [0, 1, 2].map(|a| x[a] + 0.25 * r * k as f64 * dir[a]))
            .find(|&y| coarse_here(y) == coarse && try_at(y));
        *seat = match pushed {
            Some(y) => Seat::Moved(y),
            None if !coarse => Seat::Dropped,
            None => {
                // within d_a of where it was, then anywhere: one stream, drawn in this order
                let found = (0..RESEAT_TRIES + RESEAT_ANYWHERE)
                    .map(|k| {
                        if k >= RESEAT_TRIES {
                            return uniform_in(lo, hi, &mut rng);
                        }
                        loop {
                            let u = [0, 1, 2].map(|_| 2.0 * rng.random::<f64>() - 1.0);
                            if u[0] * u[0] + u[1] * u[1] + u[2] * u[2] <= 1.0 {
                                break [0, 1, 2].map(|a| x[a] + da * u[a]);
                            }
                        }
                    })
                    .find(|&y| coarse_here(y) && try_at(y));
                found.map_or(Seat::Dropped, Seat::Moved)
            }
        };
    }
    seats
}

fn uniform_in(lo: [f64; 3], hi: [f64; 3], rng: &mut Pcg64Mcg) -> [f64; 3] {
    [
        lo[0] + (hi[0] - lo[0]) * rng.random::<f64>(),
        lo[1] + (hi[1] - lo[1]) * rng.random::<f64>(),
        lo[2] + (hi[2] - lo[2]) * rng.random::<f64>(),
    ]
}

/// Places `diameters` (largest first) with independent random positions (IRPP).
///
/// `field`, if given, is only sampled at the placed centres (recorded, not governing).
#[allow(clippy::too_many_arguments)]
pub fn place_irpp(
    geometry: &dyn Geometry,
    surface: &[[f64; 3]],
    diameters: &[f64],
    rules: &Rules,
    zoned: Option<Zoned<'_>>,
    field: Option<FieldMap<'_>>,
    seed: u64,
    progress: &mut dyn FnMut(usize),
) -> Placed {
    let mut rng = Pcg64Mcg::seed_from_u64(ldpm_formats::seed::derive(seed, STREAM_POSITIONS));
    let mut placer = Placer::new(geometry, surface, diameters, rules, zoned);
    let mut positions = Vec::with_capacity(diameters.len());
    let box_like = is_box(geometry);
    let mut jam = None;
    for (i, &d) in diameters.iter().enumerate() {
        let r = 0.5 * d;
        let (lo, hi) = geometry.sampling_box(placer.factor * r);
        // a zoned specimen: draw where this size may go (a box inside the sampling box)
        let (lo, hi) = match zoned {
            Some(z) => match z.zoning.allowed_box(d, lo, hi) {
                Some(b) => b,
                None => {
                    jam = Some((i, 0));
                    break;
                }
            },
            None => (lo, hi),
        };
        let mut tries = 0u64;
        // once most voxels are dead, draw from the live ones only (see `deadmap`)
        let live = rules.sampler == Sampler::Voxel
            && placer
                .dead
                .as_ref()
                .is_some_and(|m| m.dead_fraction() > LIVE_SAMPLING_ABOVE);
        let found = loop {
            if tries >= rules.max_attempts {
                break None;
            }
            tries += 1;
            if live {
                let m = placer.dead.as_ref().expect("live sampling needs the map");
                let Some(x) = m.sample_live(&mut rng) else {
                    break None; // no voxel can take even the smallest particle
                };
                placer.stats.drawn_from_live_voxels += 1;
                match placer.check(x, r, false) {
                    Outcome::Accept => break Some(x),
                    Outcome::Boundary => {
                        if let Some(m) = placer.dead.as_mut() {
                            m.mark_if_in_margin(x, geometry);
                        }
                    }
                    Outcome::Zone | Outcome::Overlap | Outcome::DeadVoxel => {}
                }
            } else {
                let x = uniform_in(lo, hi, &mut rng);
                if placer.test(x, r, box_like) {
                    break Some(x);
                }
            }
        };
        placer.stats.max_for_one_particle = placer.stats.max_for_one_particle.max(tries);
        match found {
            Some(x) => {
                placer.commit(x, r);
                positions.push(x);
            }
            None => {
                jam = Some((i, tries));
                break;
            }
        }
        if i % 1024 == 1023 {
            progress(i + 1);
        }
    }
    progress(positions.len());
    let intensity = match field {
        Some(f) => positions.iter().map(|&x| f.at(x) as f32).collect(),
        None => Vec::new(),
    };
    Placed {
        positions,
        intensity,
        stats: placer.finish(),
        jam,
    }
}

/// A candidate position of PGGF, ordered by intensity (then older first).
#[derive(Debug, Clone, Copy)]
struct Candidate {
    intensity: f64,
    seq: u64,
    x: [f64; 3],
}

impl PartialEq for Candidate {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Candidate {
    fn cmp(&self, o: &Self) -> Ordering {
        self.intensity
            .total_cmp(&o.intensity)
            .then_with(|| o.seq.cmp(&self.seq))
    }
}

/// The priority of a candidate without its position (for candidates known to be unusable).
#[derive(Debug, Clone, Copy)]
struct Key {
    intensity: f64,
    seq: u64,
}

impl PartialEq for Key {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key {
    fn cmp(&self, o: &Self) -> Ordering {
        self.intensity
            .total_cmp(&o.intensity)
            .then_with(|| o.seq.cmp(&self.seq))
    }
}

/// The stream of fresh PGGF candidates: uniform positions in the specimen, in the order the
/// generator gives them, with their intensities and whether they fall in a dead voxel.
///
/// Candidates are prepared a batch at a time so that the memory reads of the field and the
/// dead-voxel map overlap (the reads dominate the cost). A candidate flagged dead stays dead
/// (the map only grows); one flagged live that has died meanwhile is caught by the full test.
/// The sequence of positions is that of drawing one at a time.
struct CandidateSource<'a> {
    geometry: &'a dyn Geometry,
    field: FieldMap<'a>,
    lo: [f64; 3],
    hi: [f64; 3],
    seq: u64,
    buf: Vec<(Candidate, bool)>,
    next: usize,
}

const BATCH: usize = 32;

impl<'a> CandidateSource<'a> {
    fn new(geometry: &'a dyn Geometry, field: FieldMap<'a>) -> Self {
        let (lo, hi) = geometry.sampling_box(0.0);
        Self {
            geometry,
            field,
            lo,
            hi,
            seq: 0,
            buf: Vec::with_capacity(BATCH),
            next: 0,
        }
    }

    fn next(&mut self, rng: &mut Pcg64Mcg, map: Option<&DeadMap>) -> (Candidate, bool) {
        if self.next == self.buf.len() {
            self.buf.clear();
            self.next = 0;
            for _ in 0..BATCH {
                let x = loop {
                    let x = uniform_in(self.lo, self.hi, rng);
                    if self.geometry.contains(x, 0.0) {
                        break x;
                    }
                };
                self.seq += 1;
                self.buf.push((
                    Candidate {
                        intensity: 0.0,
                        seq: self.seq,
                        x,
                    },
                    false,
                ));
            }
            for (c, dead) in self.buf.iter_mut() {
                c.intensity = self.field.at(c.x);
                *dead = map.is_some_and(|m| m.is_dead(c.x));
            }
        }
        self.next += 1;
        self.buf[self.next - 1]
    }
}

/// Places `diameters` (largest first) with the seed's PGGF algorithm governed by `field`.
pub fn place_pggf(
    geometry: &dyn Geometry,
    surface: &[[f64; 3]],
    diameters: &[f64],
    rules: &Rules,
    zoned: Option<Zoned<'_>>,
    field: FieldMap<'_>,
    seed: u64,
    progress: &mut dyn FnMut(usize),
) -> Placed {
    let mut rng = Pcg64Mcg::seed_from_u64(ldpm_formats::seed::derive(seed, STREAM_POSITIONS));
    let mut placer = Placer::new(geometry, surface, diameters, rules, zoned);
    let mut source = CandidateSource::new(geometry, field);
    let n0 = diameters.len();
    // Candidates in a voxel that is dead for the smallest radius can never be used: they
    // keep only their place in the priority order (intensity, seq), in a lighter heap.
    let mut live: BinaryHeap<Candidate> = BinaryHeap::with_capacity(n0);
    let mut dead: BinaryHeap<Key> = BinaryHeap::new();
    let push = |(c, is_dead): (Candidate, bool),
                live: &mut BinaryHeap<Candidate>,
                dead: &mut BinaryHeap<Key>| {
        if is_dead {
            dead.push(Key {
                intensity: c.intensity,
                seq: c.seq,
            });
        } else {
            live.push(c);
        }
    };
    for _ in 0..n0 {
        let c = source.next(&mut rng, placer.dead.as_ref());
        push(c, &mut live, &mut dead);
    }
    placer.stats.candidates_generated = n0 as u64;
    let mut pending: Option<(Candidate, bool)> = None;
    let mut positions = Vec::with_capacity(n0);
    let mut intensity = Vec::with_capacity(n0);
    let mut jam = None;
    for (i, &d) in diameters.iter().enumerate() {
        let r = 0.5 * d;
        let mut tries = 0u64;
        let found = loop {
            if tries >= rules.max_attempts {
                break None;
            }
            tries += 1;
            // the head of the pool: the pending fresh candidate, or the top of a queue
            let key_of = |c: &Candidate| Key {
                intensity: c.intensity,
                seq: c.seq,
            };
            let top_live = live.peek().map(key_of);
            let top_dead = dead.peek().copied();
            let best = [pending.map(|(c, _)| key_of(&c)), top_live, top_dead]
                .into_iter()
                .enumerate()
                .filter_map(|(k, v)| v.map(|v| (k, v)))
                .max_by(|a, b| a.1.cmp(&b.1))
                .map(|(k, _)| k)
                .expect("one candidate per unplaced particle");
            let head: Option<Candidate> = match best {
                0 => {
                    let (c, is_dead) = pending.take().expect("chosen");
                    (!is_dead).then_some(c)
                }
                1 => Some(live.pop().expect("peeked")),
                _ => {
                    dead.pop();
                    None
                }
            };
            match head {
                Some(c) => {
                    if placer.test(c.x, r, false) {
                        break Some(c);
                    }
                }
                None => {
                    placer.stats.total += 1;
                    placer.stats.rejected_dead_voxel += 1;
                }
            }
            // discarded: a fresh candidate joins the pool (held aside until it is not the head)
            if let Some(p) = pending.take() {
                push(p, &mut live, &mut dead);
            }
            pending = Some(source.next(&mut rng, placer.dead.as_ref()));
            placer.stats.candidates_generated += 1;
        };
        placer.stats.max_for_one_particle = placer.stats.max_for_one_particle.max(tries);
        match found {
            Some(c) => {
                placer.commit(c.x, r);
                positions.push(c.x);
                intensity.push(c.intensity as f32);
            }
            None => {
                jam = Some((i, tries));
                break;
            }
        }
        if i % 1024 == 1023 {
            progress(i + 1);
        }
    }
    progress(positions.len());
    Placed {
        positions,
        intensity,
        stats: placer.finish(),
        jam,
    }
}

fn extremes(ds: &[f64]) -> (f64, f64) {
    let mut max: f64 = 0.0;
    let mut min = f64::INFINITY;
    for &d in ds {
        max = max.max(d);
        min = min.min(d);
    }
    if ds.is_empty() {
        (1.0, 1.0)
    } else {
        (max, min)
    }
}

/// True when the sampling box equals the allowed region (no extra inside test needed).
fn is_box(g: &dyn Geometry) -> bool {
    matches!(
        g.specimen(),
        ldpm_formats::particles::Specimen::Cube { .. }
            | ldpm_formats::particles::Specimen::Prism { .. }
    )
}

#[cfg(test)]
const GOLDEN_HEAD: [&str; 3] = ["15.176469353", "13.828290261", "13.828209294"];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{BoxSpecimen, CylinderSpecimen};

    fn rules() -> Rules {
        Rules {
            gap_factor: 0.1,
            surface_node_radius: 1.1,
            max_attempts: 100_000,
            sampler: Sampler::Voxel,
            dead_voxels: true,
        }
    }

    fn brute_ok(g: &dyn Geometry, surf: &[[f64; 3]], ds: &[f64], xs: &[[f64; 3]], r: &Rules) {
        let f = 1.0 + r.gap_factor;
        let dist = |a: [f64; 3], b: [f64; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        for i in 0..xs.len() {
            let ri = 0.5 * ds[i];
            assert!(
                g.signed_distance(xs[i]) >= f * ri - 1e-9,
                "particle {i} crosses the boundary"
            );
            for j in 0..i {
                let rj = 0.5 * ds[j];
                assert!(
                    dist(xs[i], xs[j]) >= f * (ri + rj) * (1.0 - 1e-12),
                    "pair {i} {j}"
                );
            }
            for s in surf {
                assert!(dist(xs[i], *s) >= f * (ri + r.surface_node_radius) * (1.0 - 1e-12));
            }
        }
    }

    fn sizes(n: usize) -> Vec<f64> {
        let mut v: Vec<f64> = (0..n)
            .map(|i| 2.0 + 6.0 * ((i * 7919) % n) as f64 / n as f64)
            .collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    #[test]
    fn irpp_obeys_every_rule_brute_force() {
        let g = BoxSpecimen {
            l: [40.0, 30.0, 35.0],
            cube: false,
        };
        let surf = crate::surface::build_surface(&g, 2.0, 1).positions;
        let ds = sizes(100);
        let p = place_irpp(&g, &surf, &ds, &rules(), None, None, 5, &mut |_| {});
        assert!(p.jam.is_none());
        assert_eq!(p.positions.len(), ds.len());
        brute_ok(&g, &surf, &ds, &p.positions, &rules());
    }

    #[test]
    fn pggf_obeys_every_rule_and_follows_the_field() {
        let g = CylinderSpecimen { r: 20.0, h: 40.0 };
        let surf = crate::surface::build_surface(&g, 2.0, 1).positions;
        let ds = sizes(100);
        // intensity = z / d (a +z gradient)
        let field = Field::from_fn([4, 4, 16], |_, _, k| (k as f32 + 0.5) / 16.0);
        let fm = FieldMap::new(&field, 40.0);
        let p = place_pggf(&g, &surf, &ds, &rules(), None, fm, 5, &mut |_| {});
        assert!(p.jam.is_none());
        brute_ok(&g, &surf, &ds, &p.positions, &rules());
        assert_eq!(p.intensity.len(), p.positions.len());
        for (x, i) in p.positions.iter().zip(&p.intensity) {
            assert!((fm.at(*x) as f32 - i).abs() < 1e-6);
        }
        // the first (largest) particles sit high
        let top: f64 = p.positions[..10].iter().map(|x| x[2]).sum::<f64>() / 10.0;
        assert!(top > 26.0, "mean z of the 10 largest = {top}");
        assert!(p.stats.candidates_generated >= ds.len() as u64);
    }

    #[test]
    fn jam_is_reported_with_the_stuck_particle() {
        let g = BoxSpecimen {
            l: [20.0; 3],
            cube: true,
        };
        let ds = vec![6.0; 400];
        let r = Rules {
            max_attempts: 2000,
            ..rules()
        };
        let p = place_irpp(&g, &[], &ds, &r, None, None, 1, &mut |_| {});
        let (i, tries) = p.jam.expect("400 spheres of 6 mm do not fit in 20 mm");
        assert_eq!(i, p.positions.len());
        assert_eq!(tries, 2000);
        assert!(i > 5 && i < 100, "{i}");
    }

    #[test]
    fn field_map_equals_field_sample_physical_bit_for_bit() {
        use rand::RngExt;
        let mut rng = Pcg64Mcg::seed_from_u64(4);
        for shape in [[8, 8, 8], [5, 7, 3], [1, 6, 4], [16, 16, 16]] {
            let field = Field::from_fn(shape, |i, j, k| {
                ((i * 31 + j * 17 + k * 7) % 13) as f32 * 0.37 - 2.0
            });
            let fm = FieldMap::new(&field, 150.0);
            for _ in 0..5000 {
                let x = [0, 1, 2].map(|_| -10.0 + 170.0 * rng.random::<f64>());
                assert_eq!(
                    fm.at(x).to_bits(),
                    field.sample_physical(x, 150.0).to_bits(),
                    "{shape:?} {x:?}"
                );
            }
        }
    }

    #[test]
    fn same_seed_same_positions() {
        let g = BoxSpecimen {
            l: [30.0; 3],
            cube: true,
        };
        let ds = sizes(200);
        let a = place_irpp(&g, &[], &ds, &rules(), None, None, 77, &mut |_| {});
        let b = place_irpp(&g, &[], &ds, &rules(), None, None, 77, &mut |_| {});
        let c = place_irpp(&g, &[], &ds, &rules(), None, None, 78, &mut |_| {});
        assert_eq!(a, b);
        assert_ne!(a.positions, c.positions);
    }

    fn seed_like(edge: f64, seed: u64) -> (BoxSpecimen, Vec<[f64; 3]>, Vec<f64>) {
        let g = BoxSpecimen {
            l: [edge; 3],
            cube: true,
        };
        let surf = crate::surface::build_surface(&g, 3.0, seed).positions;
        let fu = crate::grading::Fuller::new(0.5, 3.0, 8.0).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let ds = crate::grading::sample_diameters(&fu, 0.28 * edge.powi(3), &mut rng);
        (g, surf, ds)
    }

    fn seed_rules() -> Rules {
        Rules {
            surface_node_radius: 0.55 * 3.0,
            max_attempts: 1_000_000,
            ..rules()
        }
    }

    #[test]
    fn dead_voxel_map_changes_no_placement() {
        let (g, surf, ds) = seed_like(40.0, 3);
        let on = Rules {
            sampler: Sampler::Uniform,
            ..seed_rules()
        };
        let off = Rules {
            dead_voxels: false,
            ..on
        };
        let a = place_irpp(&g, &surf, &ds, &on, None, None, 9, &mut |_| {});
        let b = place_irpp(&g, &surf, &ds, &off, None, None, 9, &mut |_| {});
        assert!(a.jam.is_none());
        assert!(a.stats.rejected_dead_voxel > 0);
        assert_eq!(a.positions, b.positions);
        let field = Field::from_fn([8, 8, 8], |i, j, k| ((i * 3 + j * 5 + k * 7) % 11) as f32);
        let fm = FieldMap::new(&field, 40.0);
        let a = place_pggf(&g, &surf, &ds, &seed_rules(), None, fm, 9, &mut |_| {});
        let b = place_pggf(
            &g,
            &surf,
            &ds,
            &Rules {
                dead_voxels: false,
                ..seed_rules()
            },
            None,
            fm,
            9,
            &mut |_| {},
        );
        assert!(a.jam.is_none());
        assert!(a.stats.rejected_dead_voxel > 0);
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.intensity, b.intensity);
        assert_eq!(a.stats.total, b.stats.total);
    }

    /// The voxel sampler and the uniform sampler place with the same distribution: the
    /// nearest-neighbour gaps of the late (small) particles pass a two-sample KS test at 1 %.
    #[test]
    fn voxel_and_uniform_samplers_agree_in_distribution() {
        let mut gaps = [Vec::new(), Vec::new()];
        let mut live_draws = 0;
        for seed in 0..12u64 {
            let (g, surf, ds) = seed_like(36.0, 100 + seed);
            for (k, sampler) in [Sampler::Voxel, Sampler::Uniform].into_iter().enumerate() {
                let r = Rules {
                    sampler,
                    ..seed_rules()
                };
                let p = place_irpp(&g, &surf, &ds, &r, None, None, 1000 + seed, &mut |_| {});
                assert!(p.jam.is_none());
                if k == 0 {
                    live_draws += p.stats.drawn_from_live_voxels;
                }
                let n = p.positions.len();
                for i in (n * 7 / 10)..n {
                    let mut best = f64::INFINITY;
                    for j in 0..n {
                        if j != i {
                            let d = ((p.positions[i][0] - p.positions[j][0]).powi(2)
                                + (p.positions[i][1] - p.positions[j][1]).powi(2)
                                + (p.positions[i][2] - p.positions[j][2]).powi(2))
                            .sqrt();
                            best = best.min(d / (0.5 * (ds[i] + ds[j])) - 1.0);
                        }
                    }
                    gaps[k].push(best);
                }
            }
        }
        assert!(
            live_draws > 1000,
            "the voxel sampler was hardly used: {live_draws}"
        );
        let (a, b) = (&mut gaps[0].clone(), &mut gaps[1].clone());
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        let (n, m) = (a.len() as f64, b.len() as f64);
        let (mut i, mut j, mut d) = (0usize, 0usize, 0f64);
        while i < a.len() && j < b.len() {
            if a[i] <= b[j] {
                i += 1;
            } else {
                j += 1;
            }
            d = d.max((i as f64 / n - j as f64 / m).abs());
        }
        let crit = 1.628 * ((n + m) / (n * m)).sqrt();
        println!("two-sample KS D = {d:.4}, critical {crit:.4}, n = {n}, live draws {live_draws}");
        assert!(d < crit, "two-sample KS D = {d}, critical {crit}");
    }

    #[test]
    fn golden_values_guard_the_streams() {
        use rand::RngExt;
        assert_eq!(
            Pcg64Mcg::seed_from_u64(12345).random::<u64>(),
            0x653e_6e1a_470a_bf05
        );
        let fu = crate::grading::Fuller::new(0.5, 4.0, 18.0).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(ldpm_formats::seed::derive(1, 1));
        let ds = crate::grading::sample_diameters(&fu, 2.0e4, &mut rng);
        let head: Vec<String> = ds[..3].iter().map(|d| format!("{d:.9}")).collect();
        assert_eq!(head, GOLDEN_HEAD, "size stream changed");
    }
}
