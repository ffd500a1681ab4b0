//! A planned real 2D/3D FFT: realfft along x (contiguous), rustfft along y and z, rayon over
//! lines. Plan once, transform many times.

use std::sync::Arc;

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

/// Complex sample type of the half spectrum.
pub type C32 = Complex<f32>;

/// Lines of the x transform handed to one rayon task.
const X_LINES_PER_TASK: usize = 64;

/// A planned real FFT on a lattice `[nx, ny, nz]` (nz = 1 for 2D), unnormalized.
///
/// The half spectrum has shape `[nx/2 + 1, ny, nz]`, x fastest; index `(ix, iy, iz)` holds
/// frequency `(ix, fy, fz)` with `fy = iy` for `iy ≤ ny/2` and `iy − ny` above (likewise z).
pub struct RealFft3 {
    shape: [usize; 3],
    nxh: usize,
    r2c: Arc<dyn RealToComplex<f32>>,
    c2r: Arc<dyn ComplexToReal<f32>>,
    y: [Arc<dyn Fft<f32>>; 2],
    z: Option<[Arc<dyn Fft<f32>>; 2]>,
}

impl std::fmt::Debug for RealFft3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RealFft3")
            .field("shape", &self.shape)
            .finish()
    }
}

impl RealFft3 {
    /// Plans the transforms for `shape`.
    pub fn new(shape: [usize; 3]) -> Self {
        let [nx, ny, nz] = shape;
        let mut rp = RealFftPlanner::<f32>::new();
        let mut cp = FftPlanner::<f32>::new();
        let z = (nz > 1).then(|| [cp.plan_fft_forward(nz), cp.plan_fft_inverse(nz)]);
        Self {
            shape,
            nxh: nx / 2 + 1,
            r2c: rp.plan_fft_forward(nx),
            c2r: rp.plan_fft_inverse(nx),
            y: [cp.plan_fft_forward(ny), cp.plan_fft_inverse(ny)],
            z,
        }
    }

    /// Lattice shape.
    pub fn shape(&self) -> [usize; 3] {
        self.shape
    }

    /// Half-spectrum shape `[nx/2 + 1, ny, nz]`.
    pub fn spectrum_shape(&self) -> [usize; 3] {
        [self.nxh, self.shape[1], self.shape[2]]
    }

    /// Number of complex values in the half spectrum.
    pub fn spectrum_len(&self) -> usize {
        self.nxh * self.shape[1] * self.shape[2]
    }

    /// Forward transform. `real` is used as scratch and left unspecified.
    ///
    /// # Panics
    /// If the buffer lengths do not match the plan.
    pub fn forward(&self, real: &mut [f32], spec: &mut [C32]) {
        let [nx, ny, nz] = self.shape;
        assert_eq!(real.len(), nx * ny * nz, "real buffer length");
        assert_eq!(spec.len(), self.spectrum_len(), "spectrum buffer length");
        let nxh = self.nxh;
        real.par_chunks_mut(nx * X_LINES_PER_TASK)
            .zip(spec.par_chunks_mut(nxh * X_LINES_PER_TASK))
            .for_each_init(
                || self.r2c.make_scratch_vec(),
                |scratch, (r, c)| {
                    for (rl, cl) in r.chunks_exact_mut(nx).zip(c.chunks_exact_mut(nxh)) {
                        // Lengths match the plan, so this cannot fail.
                        let _ = self.r2c.process_with_scratch(rl, cl, scratch);
                    }
                },
            );
        self.transform_y(spec, 0);
        if let Some(z) = &self.z {
            self.transform_z(spec, z[0].as_ref());
        }
    }

    /// Inverse transform (unnormalized: forward then inverse multiplies by nx·ny·nz).
    /// `spec` is used as scratch and left unspecified.
    ///
    /// # Panics
    /// If the buffer lengths do not match the plan.
    pub fn inverse(&self, spec: &mut [C32], real: &mut [f32]) {
        let [nx, ny, nz] = self.shape;
        assert_eq!(real.len(), nx * ny * nz, "real buffer length");
        assert_eq!(spec.len(), self.spectrum_len(), "spectrum buffer length");
        if let Some(z) = &self.z {
            self.transform_z(spec, z[1].as_ref());
        }
        self.transform_y(spec, 1);
        let nxh = self.nxh;
        let even = nx % 2 == 0;
        real.par_chunks_mut(nx * X_LINES_PER_TASK)
            .zip(spec.par_chunks_mut(nxh * X_LINES_PER_TASK))
            .for_each_init(
                || self.c2r.make_scratch_vec(),
                |scratch, (r, c)| {
                    for (rl, cl) in r.chunks_exact_mut(nx).zip(c.chunks_exact_mut(nxh)) {
                        // A Hermitian spectrum has real DC and Nyquist terms; rounding in the
                        // y/z passes leaves ~1e-7 imaginary parts, which are dropped here.
                        cl[0].im = 0.0;
                        if even {
                            cl[nxh - 1].im = 0.0;
                        }
                        let _ = self.c2r.process_with_scratch(cl, rl, scratch);
                    }
                },
            );
    }

    /// Transforms along y: per z plane, the plane's rows are the y samples.
    fn transform_y(&self, spec: &mut [C32], dir: usize) {
        let (nxh, ny) = (self.nxh, self.shape[1]);
        let fft = self.y[dir].as_ref();
        spec.par_chunks_mut(nxh * ny).for_each_init(
            || ColumnScratch::new(fft, nxh * ny),
            |s, plane| {
                let mut rows: Vec<&mut [C32]> = plane.chunks_exact_mut(nxh).collect();
                s.transform(fft, &mut rows);
            },
        );
    }

    /// Transforms along z: for each y, the rows `(·, y, z)` for all z.
    fn transform_z(&self, spec: &mut [C32], fft: &dyn Fft<f32>) {
        let (nxh, ny, nz) = (self.nxh, self.shape[1], self.shape[2]);
        let mut by_y: Vec<Vec<&mut [C32]>> = (0..ny).map(|_| Vec::with_capacity(nz)).collect();
        for (r, row) in spec.chunks_exact_mut(nxh).enumerate() {
            by_y[r % ny].push(row);
        }
        by_y.into_par_iter().for_each_init(
            || ColumnScratch::new(fft, nxh * nz),
            |s, mut rows| s.transform(fft, &mut rows),
        );
    }
}

/// Per-task buffers for transforming a set of rows along the row index.
struct ColumnScratch {
    buf: Vec<C32>,
    scratch: Vec<C32>,
}

impl ColumnScratch {
    fn new(fft: &dyn Fft<f32>, len: usize) -> Self {
        Self {
            buf: vec![C32::default(); len],
            scratch: vec![C32::default(); fft.get_inplace_scratch_len()],
        }
    }

    /// `rows[t][x]` is sample t of line x: gather the lines contiguously, transform, scatter.
    fn transform(&mut self, fft: &dyn Fft<f32>, rows: &mut [&mut [C32]]) {
        let m = rows.len();
        let w = rows[0].len();
        let buf = &mut self.buf[..m * w];
        for (t, row) in rows.iter().enumerate() {
            for (x, v) in row.iter().enumerate() {
                buf[x * m + t] = *v;
            }
        }
        fft.process_with_scratch(buf, &mut self.scratch);
        for (t, row) in rows.iter_mut().enumerate() {
            for (x, v) in row.iter_mut().enumerate() {
                *v = buf[x * m + t];
            }
        }
    }
}

/// Signed frequency of index `i` on an axis of `n` samples.
#[inline]
pub fn signed_frequency(i: usize, n: usize) -> f64 {
    if i <= n / 2 {
        i as f64
    } else {
        i as f64 - n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct O(N²) DFT of a real 3D array: the oracle.
    fn naive_dft(real: &[f32], shape: [usize; 3]) -> Vec<(f64, f64)> {
        let [nx, ny, nz] = shape;
        let nxh = nx / 2 + 1;
        let mut out = vec![(0.0, 0.0); nxh * ny * nz];
        for kz in 0..nz {
            for ky in 0..ny {
                for kx in 0..nxh {
                    let (mut re, mut im) = (0.0, 0.0);
                    for z in 0..nz {
                        for y in 0..ny {
                            for x in 0..nx {
                                let ph = -2.0
                                    * std::f64::consts::PI
                                    * ((kx * x) as f64 / nx as f64
                                        + (ky * y) as f64 / ny as f64
                                        + (kz * z) as f64 / nz as f64);
                                let v = real[x + nx * (y + ny * z)] as f64;
                                re += v * ph.cos();
                                im += v * ph.sin();
                            }
                        }
                    }
                    out[kx + nxh * (ky + ny * kz)] = (re, im);
                }
            }
        }
        out
    }

    #[test]
    fn matches_naive_dft_and_round_trips() {
        for shape in [[6, 5, 1], [8, 4, 6], [5, 7, 3]] {
            let n: usize = shape.iter().product();
            let real: Vec<f32> = (0..n).map(|i| ((i * 37 % 11) as f32 - 5.0) * 0.3).collect();
            let plan = RealFft3::new(shape);
            let mut spec = vec![C32::default(); plan.spectrum_len()];
            let mut work = real.clone();
            plan.forward(&mut work, &mut spec);
            let want = naive_dft(&real, shape);
            for (g, w) in spec.iter().zip(&want) {
                assert!((g.re as f64 - w.0).abs() < 1e-4 && (g.im as f64 - w.1).abs() < 1e-4);
            }
            let mut back = vec![0f32; n];
            plan.inverse(&mut spec, &mut back);
            for (b, r) in back.iter().zip(&real) {
                assert!((b / n as f32 - r).abs() < 1e-5, "{shape:?}");
            }
        }
    }

    #[test]
    fn signed_frequencies() {
        assert_eq!(
            (0..6).map(|i| signed_frequency(i, 6)).collect::<Vec<_>>(),
            [0., 1., 2., 3., -2., -1.]
        );
        assert_eq!(
            (0..5).map(|i| signed_frequency(i, 5)).collect::<Vec<_>>(),
            [0., 1., 2., -2., -1.]
        );
    }
}
