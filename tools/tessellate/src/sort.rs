//! Spatial insertion order: a Hilbert curve inside biased randomized insertion order rounds
//! (BRIO, Amenta, Choi & Rote 2003).
//!
//! The points are shuffled with a fixed-seed generator, cut into rounds of doubling size
//! (…, n/8, n/4, n/2) and each round is sorted along a 3D Hilbert curve over the bounding
//! box. Randomness between rounds bounds the expected cavity sizes (also on lattices), the
//! curve inside a round keeps consecutive points close, so the walk from the last inserted
//! tetrahedron is short. The order depends only on the points: it is deterministic.

use ldpm_formats::vec3::bounding_box;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Bits per axis of the Hilbert grid (3 × 21 = 63 bits per key).
const BITS: u32 = 21;

/// Smallest BRIO round; smaller inputs are one Hilbert-sorted round.
const MIN_ROUND: usize = 512;

/// Index along the 3D Hilbert curve of grid cell `x` (each coordinate < 2^BITS), after
/// Skilling, "Programming the Hilbert curve" (AIP Conf. Proc. 707, 2004).
pub fn hilbert_key(mut x: [u32; 3]) -> u64 {
    let m = 1u32 << (BITS - 1);
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    for i in 1..3 {
        x[i] ^= x[i - 1];
    }
    let mut t = 0;
    q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    (spread3(x[0]) << 2) | (spread3(x[1]) << 1) | spread3(x[2])
}

/// Spreads the low 21 bits of `v` to every third bit of a u64.
#[inline]
fn spread3(v: u32) -> u64 {
    let mut x = u64::from(v) & 0x1f_ffff;
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Hilbert keys of all points on a grid over their bounding box.
pub fn hilbert_keys(points: &[[f64; 3]]) -> Vec<u64> {
    let (lo, hi) = bounding_box(points);
    let ext = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    let scale = if ext > 0.0 {
        ((1u64 << BITS) - 1) as f64 / ext
    } else {
        0.0
    };
    points
        .iter()
        .map(|p| {
            let q = [0, 1, 2].map(|a| (((p[a] - lo[a]) * scale) as u32).min((1 << BITS) - 1));
            hilbert_key(q)
        })
        .collect()
}

/// Sorts `idx` along the Hilbert curve (ties by index, so the order is total).
fn sort_round(idx: &mut [u32], keys: &[u64]) {
    idx.sort_unstable_by_key(|&i| (keys[i as usize], i));
}

/// The BRIO insertion order of `points` (a permutation of `0..n`).
pub fn brio_order(points: &[[f64; 3]]) -> Vec<u32> {
    let n = points.len();
    let keys = hilbert_keys(points);
    let mut idx: Vec<u32> = (0..n as u32).collect();
    // Fisher–Yates with a fixed seed: the order is a function of the input only.
    let mut rng = Pcg64Mcg::seed_from_u64(0x6272_696f);
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        idx.swap(i, j);
    }
    let mut end = n;
    let mut rounds = Vec::new();
    while end > MIN_ROUND {
        let start = end / 2;
        rounds.push(start..end);
        end = start;
    }
    rounds.push(0..end);
    for r in rounds {
        sort_round(&mut idx[r], &keys);
    }
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_is_a_bijection_with_unit_steps() {
        // On a 2^BITS grid the full curve is too large; check the first 4096 cells of the
        // curve restricted to an 8^3 block through adjacency of consecutive keys instead.
        let mut cells: Vec<([u32; 3], u64)> = Vec::new();
        let s = 1u32 << (BITS - 3); // coarse cells: top 3 bits only
        for x in 0..8 {
            for y in 0..8 {
                for z in 0..8 {
                    let c = [x * s, y * s, z * s];
                    cells.push(([x, y, z], hilbert_key(c) >> (3 * (BITS - 3))));
                }
            }
        }
        cells.sort_by_key(|c| c.1);
        for (i, c) in cells.iter().enumerate() {
            assert_eq!(c.1, i as u64, "keys of the 8^3 coarse cells are 0..512");
        }
        for w in cells.windows(2) {
            let d: u32 = (0..3).map(|a| w[0].0[a].abs_diff(w[1].0[a])).sum();
            assert_eq!(d, 1, "consecutive cells are face neighbours");
        }
    }

    #[test]
    fn spread_interleaves_bits() {
        for v in [0u32, 1, 2, 3, 0x1f_ffff, 0x12_3456] {
            let mut want = 0u64;
            for b in 0..21 {
                want |= u64::from((v >> b) & 1) << (3 * b);
            }
            assert_eq!(spread3(v), want, "{v:x}");
        }
    }

    #[test]
    fn brio_is_a_deterministic_permutation() {
        let pts: Vec<[f64; 3]> = (0..3000)
            .map(|i| {
                let f = i as f64;
                [(f * 0.37).sin(), (f * 0.11).cos(), (f * 0.73).sin()]
            })
            .collect();
        let a = brio_order(&pts);
        let mut s = a.clone();
        s.sort();
        assert_eq!(s, (0..3000).collect::<Vec<u32>>());
        assert_eq!(a, brio_order(&pts));
    }
}
