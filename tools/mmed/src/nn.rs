//! Nearest neighbours of 2D points from a Delaunay triangulation (spade).
//!
//! The nearest neighbour of a point is always one of its Delaunay neighbours (the empty
//! circle on the segment to the nearest point proves the edge), so scanning each vertex's
//! edges finds it in O(n log n) overall. Exact duplicates are removed before triangulating
//! (their nearest neighbour is the duplicate, at distance 0). Ties between equally distant
//! neighbours go to the smallest index, in both this and the brute-force oracle
//! [`nearest_neighbours_brute`], so the two agree exactly.
//!
//! [`nearest_neighbours_periodic`] does the same for a periodic point set (the centres of
//! blobs of a periodic field, in `[0, W) × [0, H)`): the points are triangulated with their
//! eight shifted copies, and each point's nearest neighbour is the nearest *image* of any
//! point, its own images at distance W or H included (minimum-image convention).

use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use crate::MmedError;

/// The nearest other point of a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    /// Index of the nearest other point.
    pub index: usize,
    /// Euclidean distance to it.
    pub distance: f64,
    /// The period shift of the neighbour's image (`[0, 0]` for non-periodic sets): the
    /// neighbour is at `points[index] + image · period`.
    pub image: [i32; 2],
}

#[derive(Debug, Clone, Copy)]
struct Site {
    p: Point2<f64>,
    idx: usize,
    image: [i32; 2],
}

impl HasPosition for Site {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.p
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn better(d: f64, i: usize, image: [i32; 2], best: Option<Neighbour>) -> bool {
    match best {
        None => true,
        Some(b) => d < b.distance || (d == b.distance && (i, image) < (b.index, b.image)),
    }
}

/// Each point's nearest other point, via a spade Delaunay triangulation.
///
/// # Errors
/// [`MmedError::BadInput`] for fewer than 2 points or a non-finite coordinate.
pub fn nearest_neighbours(points: &[[f64; 2]]) -> Result<Vec<Neighbour>, MmedError> {
    if points.len() < 2 {
        return Err(MmedError::BadInput(format!(
            "nearest neighbours need at least 2 points, got {}",
            points.len()
        )));
    }
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(MmedError::BadInput("a circle centre is not finite".into()));
    }
    // Exact duplicates: group them, keep the first of each group.
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        points[a][0]
            .total_cmp(&points[b][0])
            .then(points[a][1].total_cmp(&points[b][1]))
            .then(a.cmp(&b))
    });
    let mut best: Vec<Option<Neighbour>> = vec![None; points.len()];
    let mut sites = Vec::with_capacity(points.len());
    let mut g = 0;
    while g < order.len() {
        let mut e = g + 1;
        while e < order.len() && points[order[e]] == points[order[g]] {
            e += 1;
        }
        let group = &order[g..e];
        // `group` is sorted by index; each member's nearest is the smallest other index
        for &i in group {
            let j = if group[0] == i {
                group.get(1)
            } else {
                group.first()
            };
            if let Some(&j) = j {
                best[i] = Some(Neighbour {
                    index: j,
                    distance: 0.0,
                    image: [0, 0],
                });
            }
        }
        sites.push(Site {
            p: Point2::new(points[group[0]][0], points[group[0]][1]),
            idx: group[0],
            image: [0, 0],
        });
        g = e;
    }
    if sites.len() >= 2 {
        let tri: DelaunayTriangulation<Site> = DelaunayTriangulation::bulk_load(sites)
            .map_err(|e| MmedError::BadInput(format!("Delaunay triangulation failed: {e:?}")))?;
        for v in tri.vertices() {
            let i = v.data().idx;
            if best[i].is_some_and(|b| b.distance == 0.0) {
                continue; // has a duplicate
            }
            let pi = points[i];
            let mut b: Option<Neighbour> = None;
            for e in v.out_edges() {
                let j = e.to().data().idx;
                let d = dist(pi, points[j]);
                if better(d, j, [0, 0], b) {
                    b = Some(Neighbour {
                        index: j,
                        distance: d,
                        image: [0, 0],
                    });
                }
            }
            best[i] = b;
        }
    }
    // Duplicates of a group other than its first share the first's position; members whose
    // group representative found a neighbour at distance 0 are already set.
    best.into_iter()
        .map(|b| b.ok_or_else(|| MmedError::BadInput("isolated point in the triangulation".into())))
        .collect()
}

/// Each point's nearest other point by testing all pairs (the oracle for the tests).
///
/// # Panics
/// For fewer than 2 points.
pub fn nearest_neighbours_brute(points: &[[f64; 2]]) -> Vec<Neighbour> {
    assert!(points.len() >= 2);
    (0..points.len())
        .map(|i| {
            let mut b: Option<Neighbour> = None;
            for j in 0..points.len() {
                if j == i {
                    continue;
                }
                let d = dist(points[i], points[j]);
                if better(d, j, [0, 0], b) {
                    b = Some(Neighbour {
                        index: j,
                        distance: d,
                        image: [0, 0],
                    });
                }
            }
            b.unwrap()
        })
        .collect()
}

fn shifted(p: [f64; 2], image: [i32; 2], period: [f64; 2]) -> [f64; 2] {
    [
        p[0] + image[0] as f64 * period[0],
        p[1] + image[1] as f64 * period[1],
    ]
}

const IMAGES: [[i32; 2]; 9] = [
    [0, 0],
    [-1, -1],
    [0, -1],
    [1, -1],
    [-1, 0],
    [1, 0],
    [-1, 1],
    [0, 1],
    [1, 1],
];

/// Each point's nearest image of any point (its own images included) in the periodic
/// tiling with `period = [W, H]`; the points must lie in `[0, W) × [0, H)`.
///
/// # Errors
/// [`MmedError::BadInput`] for no points, a non-finite coordinate, a point outside the
/// period cell or a non-positive period.
pub fn nearest_neighbours_periodic(
    points: &[[f64; 2]],
    period: [f64; 2],
) -> Result<Vec<Neighbour>, MmedError> {
    if points.is_empty() {
        return Err(MmedError::BadInput(
            "nearest neighbours need at least 1 point".into(),
        ));
    }
    if !(period.iter().all(|p| p.is_finite() && *p > 0.0)) {
        return Err(MmedError::BadInput(format!("invalid period {period:?}")));
    }
    if points
        .iter()
        .any(|p| !(p[0] >= 0.0 && p[0] < period[0] && p[1] >= 0.0 && p[1] < period[1]))
    {
        return Err(MmedError::BadInput(
            "a circle centre is not finite or outside the period cell".into(),
        ));
    }
    // Exact duplicates as in the non-periodic case.
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        points[a][0]
            .total_cmp(&points[b][0])
            .then(points[a][1].total_cmp(&points[b][1]))
            .then(a.cmp(&b))
    });
    let mut best: Vec<Option<Neighbour>> = vec![None; points.len()];
    let mut reps = Vec::new();
    let mut g = 0;
    while g < order.len() {
        let mut e = g + 1;
        while e < order.len() && points[order[e]] == points[order[g]] {
            e += 1;
        }
        let group = &order[g..e];
        for &i in group {
            let j = if group[0] == i {
                group.get(1)
            } else {
                group.first()
            };
            if let Some(&j) = j {
                best[i] = Some(Neighbour {
                    index: j,
                    distance: 0.0,
                    image: [0, 0],
                });
            }
        }
        reps.push(group[0]);
        g = e;
    }
    let mut sites = Vec::with_capacity(9 * reps.len());
    for image in IMAGES {
        for &i in &reps {
            let q = shifted(points[i], image, period);
            sites.push(Site {
                p: Point2::new(q[0], q[1]),
                idx: i,
                image,
            });
        }
    }
    let tri: DelaunayTriangulation<Site> = DelaunayTriangulation::bulk_load(sites)
        .map_err(|e| MmedError::BadInput(format!("Delaunay triangulation failed: {e:?}")))?;
    for v in tri.vertices() {
        let site = v.data();
        if site.image != [0, 0] || best[site.idx].is_some_and(|b| b.distance == 0.0) {
            continue;
        }
        let i = site.idx;
        let mut b: Option<Neighbour> = None;
        for e in v.out_edges() {
            let t = *e.to().data();
            let d = dist(points[i], shifted(points[t.idx], t.image, period));
            if better(d, t.idx, t.image, b) {
                b = Some(Neighbour {
                    index: t.idx,
                    distance: d,
                    image: t.image,
                });
            }
        }
        best[i] = b;
    }
    best.into_iter()
        .map(|b| b.ok_or_else(|| MmedError::BadInput("isolated point in the triangulation".into())))
        .collect()
}

/// The periodic nearest images by testing all points and all nine images (the oracle).
pub fn nearest_neighbours_periodic_brute(points: &[[f64; 2]], period: [f64; 2]) -> Vec<Neighbour> {
    (0..points.len())
        .map(|i| {
            let mut b: Option<Neighbour> = None;
            for j in 0..points.len() {
                for image in IMAGES {
                    if j == i && image == [0, 0] {
                        continue;
                    }
                    let d = dist(points[i], shifted(points[j], image, period));
                    if better(d, j, image, b) {
                        b = Some(Neighbour {
                            index: j,
                            distance: d,
                            image,
                        });
                    }
                }
            }
            b.unwrap()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn agrees_with_brute_force_on_random_point_sets() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(2024);
        for case in 0..60 {
            let n = 2 + case * 7;
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|_| [rng.random::<f64>() * 512.0, rng.random::<f64>() * 300.0])
                .collect();
            assert_eq!(
                nearest_neighbours(&pts).unwrap(),
                nearest_neighbours_brute(&pts),
                "case {case}"
            );
        }
    }

    #[test]
    fn degenerate_sets_lattices_lines_and_duplicates() {
        // square lattice: 4 equidistant neighbours, ties go to the smallest index
        let grid: Vec<[f64; 2]> = (0..64)
            .map(|k| [(k % 8) as f64 * 3.0, (k / 8) as f64 * 3.0])
            .collect();
        assert_eq!(
            nearest_neighbours(&grid).unwrap(),
            nearest_neighbours_brute(&grid)
        );
        // collinear points
        let line: Vec<[f64; 2]> = [0.0, 5.0, 1.0, 2.5, 9.0]
            .iter()
            .map(|&x| [x, 2.0 * x])
            .collect();
        assert_eq!(
            nearest_neighbours(&line).unwrap(),
            nearest_neighbours_brute(&line)
        );
        // duplicates
        let dup = vec![[1.0, 1.0], [4.0, 5.0], [1.0, 1.0], [9.0, 9.0], [1.0, 1.0]];
        let nn = nearest_neighbours(&dup).unwrap();
        assert_eq!(nn, nearest_neighbours_brute(&dup));
        assert_eq!(
            nn[0],
            Neighbour {
                index: 2,
                distance: 0.0,
                image: [0, 0]
            }
        );
        assert_eq!(nn[4].index, 0);
        assert_eq!(nn[3].index, 1);
        // all points equal
        let same = vec![[2.0, 2.0]; 3];
        assert_eq!(
            nearest_neighbours(&same).unwrap(),
            nearest_neighbours_brute(&same)
        );
        // two points
        let two = [[0.0, 0.0], [3.0, 4.0]];
        assert_eq!(nearest_neighbours(&two).unwrap()[1].distance, 5.0);
        assert!(nearest_neighbours(&[[0.0, 0.0]]).is_err());
        assert!(nearest_neighbours(&[[0.0, 0.0], [f64::NAN, 1.0]]).is_err());
    }

    #[test]
    fn periodic_agrees_with_brute_force() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(99);
        for case in 0..40 {
            let n = 1 + case * 5;
            let period = [200.0, 150.0];
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|_| {
                    [
                        rng.random::<f64>() * period[0],
                        rng.random::<f64>() * period[1],
                    ]
                })
                .collect();
            assert_eq!(
                nearest_neighbours_periodic(&pts, period).unwrap(),
                nearest_neighbours_periodic_brute(&pts, period),
                "case {case}"
            );
        }
        // one point: its own image one period away (the shorter period)
        let one = nearest_neighbours_periodic(&[[3.0, 4.0]], [10.0, 7.0]).unwrap();
        assert_eq!((one[0].index, one[0].distance), (0, 7.0));
        // two points near opposite edges are neighbours through the edge
        let two = nearest_neighbours_periodic(&[[1.0, 5.0], [99.0, 5.0]], [100.0, 100.0]).unwrap();
        assert_eq!((two[0].index, two[0].image), (1, [-1, 0]));
        assert!((two[0].distance - 2.0).abs() < 1e-12);
        assert!(nearest_neighbours_periodic(&[[100.0, 5.0]], [100.0, 100.0]).is_err());
        // a lattice with exact ties and duplicates
        let mut grid: Vec<[f64; 2]> = (0..36)
            .map(|k| [(k % 6) as f64 * 5.0, (k / 6) as f64 * 5.0])
            .collect();
        grid.push([10.0, 10.0]);
        assert_eq!(
            nearest_neighbours_periodic(&grid, [30.0, 30.0]).unwrap(),
            nearest_neighbours_periodic_brute(&grid, [30.0, 30.0])
        );
    }
}
