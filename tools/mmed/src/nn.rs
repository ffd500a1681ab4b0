//! Nearest neighbours of 2D points from a Delaunay triangulation (spade).
//!
//! The nearest neighbour of a point is always one of its Delaunay neighbours (the empty
//! circle on the segment to the nearest point proves the edge), so scanning each vertex's
//! edges finds it in O(n log n) overall. Exact duplicates are removed before triangulating
//! (their nearest neighbour is the duplicate, at distance 0). Ties between equally distant
//! neighbours go to the smallest index, in both this and the brute-force oracle
//! [`nearest_neighbours_brute`], so the two agree exactly.

use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use crate::MmedError;

/// The nearest other point of a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    /// Index of the nearest other point.
    pub index: usize,
    /// Euclidean distance to it.
    pub distance: f64,
}

#[derive(Debug, Clone, Copy)]
struct Site {
    p: Point2<f64>,
    idx: usize,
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

fn better(d: f64, i: usize, best: Option<Neighbour>) -> bool {
    match best {
        None => true,
        Some(b) => d < b.distance || (d == b.distance && i < b.index),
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
                });
            }
        }
        sites.push(Site {
            p: Point2::new(points[group[0]][0], points[group[0]][1]),
            idx: group[0],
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
                if better(d, j, b) {
                    b = Some(Neighbour {
                        index: j,
                        distance: d,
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
                if better(d, j, b) {
                    b = Some(Neighbour {
                        index: j,
                        distance: d,
                    });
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
                distance: 0.0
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
}
