//! HOG features of an image: gamma-corrected rows, per-pixel gradients (through the kernels),
//! normalised block histograms on the block-stride grid, and a window's descriptor.

use std::ops::Range;

use multiversion::multiversion;

use super::layout::{BlockGrid, Hog};
use crate::kernels::{GradientRow, gradient_row_kernel};

/// An 8-bit image: `channels` = 1 (grey) or 3 (RGB), rows packed.
#[derive(Clone, Copy, Debug)]
pub struct ImageView<'a> {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub data: &'a [u8],
}

/// Per-pixel gradient of a (padded) image: magnitude split over two bins, and the bins.
#[derive(Clone, Debug, Default)]
pub struct Gradients {
    pub width: usize,
    pub height: usize,
    /// `mag * (1 - alpha)` and `mag * alpha` per pixel.
    pub weights: Vec<[f32; 2]>,
    /// The two bins per pixel.
    pub bins: Vec<[u8; 2]>,
}

/// Gamma-corrected rows of an image as planes (one per channel, each `padded width + 2` floats:
/// one reflected pixel beyond the padding on either side), the three a gradient row needs kept
/// in a ring so that each source row is converted once; only the columns asked for are filled.
#[derive(Default)]
pub(crate) struct GammaRows {
    buf: Vec<f32>,
    /// Padded row index held by each slot, and the plane indices filled.
    held: [(isize, usize, usize); 3],
    pad: (usize, usize),
    len: usize,
}

impl GammaRows {
    /// Prepares for `img` padded by `pad`.
    pub(crate) fn start(&mut self, img: &ImageView, pad: (usize, usize)) {
        self.pad = pad;
        self.len = img.channels * (img.width + 2 * pad.0 + 2);
        self.buf.resize(3 * self.len, 0.0);
        self.held = [(isize::MIN, 0, 0); 3];
    }

    /// The planes of padded rows `y - 1`, `y`, `y + 1`, filled at least where the gradients of
    /// padded columns `columns` read them.
    pub(crate) fn around(&mut self, hog: &Hog, img: &ImageView, y: usize, columns: Range<usize>) -> [&[f32]; 3] {
        let y = y as isize;
        let n = self.len / img.channels;
        let want = (columns.start.min(n), (columns.end + 2).min(n));
        for yy in y - 1..=y + 1 {
            let slot = yy.rem_euclid(3) as usize;
            let (row, lo, hi) = self.held[slot];
            if row == yy && lo <= want.0 && want.1 <= hi {
                continue;
            }
            let fill = if row == yy {
                (lo.min(want.0), hi.max(want.1))
            } else {
                want
            };
            let src = reflect101(yy - self.pad.1 as isize, img.height);
            let out = &mut self.buf[slot * self.len..][..self.len];
            fill_planes(hog, img, src, self.pad.0, fill.0..fill.1, out);
            self.held[slot] = (yy, fill.0, fill.1);
        }
        let row = |yy: isize| &self.buf[yy.rem_euclid(3) as usize * self.len..][..self.len];
        [row(y - 1), row(y), row(y + 1)]
    }
}

/// Plane indices `fill` of source row `src` of `img` as gamma-corrected planes padded by `pad`
/// (reflect-101; plane index i is padded column i - 1). Compiled for AVX-512, AVX2 and SSE4.1 and chosen at
/// run time.
#[multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn fill_planes(hog: &Hog, img: &ImageView, src: usize, pad: usize, fill: Range<usize>, out: &mut [f32]) {
    let (w, cn) = (img.width, img.channels);
    let n = w + 2 * pad + 2;
    let row = &img.data[src * w * cn..][..w * cn];
    let gamma = hog.model.gamma_correction;
    let level = |v: u8| if gamma { (v as f32).sqrt() } else { v as f32 };
    // The plane indices that hold image pixels, and the image columns they are.
    let inner = fill.start.max(pad + 1)..fill.end.min(pad + 1 + w);
    let pixels = inner.start.saturating_sub(pad + 1)..inner.end.saturating_sub(pad + 1);
    for (c, plane) in out.chunks_exact_mut(n).enumerate().take(cn) {
        if !inner.is_empty() {
            let dst = &mut plane[inner.clone()];
            let px = &row[pixels.start * cn..pixels.end * cn];
            if cn == 3 {
                // A constant stride, so that the deinterleave and square roots vectorise.
                let px = px.chunks_exact(3);
                if gamma {
                    dst.iter_mut().zip(px).for_each(|(o, p)| *o = (p[c] as f32).sqrt());
                } else {
                    dst.iter_mut().zip(px).for_each(|(o, p)| *o = p[c] as f32);
                }
            } else {
                // Equal to OpenCV's table of sqrt(0..255): the same correctly rounded square roots.
                for (o, p) in dst.iter_mut().zip(px.chunks_exact(cn)) {
                    *o = level(p[c]);
                }
            }
        }
        for xi in fill.clone().filter(|xi| !inner.contains(xi)) {
            plane[xi] = level(row[reflect101(xi as isize - 1 - pad as isize, w) * cn + c]);
        }
    }
}

/// L2-Hys block normalisation as OpenCV does it: L2 with `0.1 * len` regulariser, clip, L2 again.
pub(crate) fn l2_hys(hist: &mut [f32], thresh: f32) {
    let sum: f32 = hist.iter().map(|v| v * v).sum();
    let scale = 1.0 / (sum.sqrt() + hist.len() as f32 * 0.1);
    let mut sum2 = 0.0f32;
    for v in hist.iter_mut() {
        *v = (*v * scale).min(thresh);
        sum2 += *v * *v;
    }
    let scale = 1.0 / (sum2.sqrt() + 1e-3);
    hist.iter_mut().for_each(|v| *v *= scale);
}

/// OpenCV's `borderInterpolate` with BORDER_REFLECT_101.
pub(crate) fn reflect101(p: isize, len: usize) -> usize {
    let len = len as isize;
    if len == 1 {
        return 0;
    }
    let mut p = p;
    while p < 0 || p >= len {
        p = if p < 0 { -p } else { 2 * len - p - 2 };
    }
    p as usize
}

impl Hog {
    /// Gradients of `img` padded by `pad` pixels on every side (reflect-101), into `out`.
    pub fn gradients(&self, img: &ImageView, pad: (usize, usize), out: &mut Gradients) {
        let (w, h) = (img.width + 2 * pad.0, img.height + 2 * pad.1);
        out.width = w;
        out.height = h;
        out.weights.resize(w * h, [0.0; 2]);
        out.bins.resize(w * h, [0; 2]);
        let mut rows = GammaRows::default();
        rows.start(img, pad);
        let (mut m0, mut m1, mut b0, mut b1) = (vec![0.0; w], vec![0.0; w], vec![0; w], vec![0; w]);
        for y in 0..h {
            let planes = rows.around(self, img, y, 0..w);
            let row = GradientRow {
                m0: &mut m0,
                m1: &mut m1,
                b0: &mut b0,
                b1: &mut b1,
            };
            self.gradient_row(planes, img.channels, row, 0..w);
            for x in 0..w {
                out.weights[y * w + x] = [m0[x], m1[x]];
                out.bins[y * w + x] = [b0[x], b1[x]];
            }
        }
    }

    /// Gradient of pixels `columns` of one padded row of `out.m0.len()` pixels, from the
    /// gamma-corrected planes of the rows above, at and below it (see [`GammaRows`]).
    pub(crate) fn gradient_row(&self, rows: [&[f32]; 3], channels: usize, out: GradientRow, columns: Range<usize>) {
        let nbins = self.model.nbins as f32;
        let angle_scale = if self.model.signed_gradient {
            (self.model.nbins as f64 / (2.0 * std::f64::consts::PI)) as f32
        } else {
            (self.model.nbins as f64 / std::f64::consts::PI) as f32
        };
        let plane = rows[1].len() / channels;
        gradient_row_kernel(rows, channels, plane, angle_scale, nbins, out, columns);
    }

    /// The normalised histogram of the block whose top-left is (`x`, `y`) in `grads`.
    fn block(&self, grads: &Gradients, x: usize, y: usize, hist: &mut [f32]) {
        hist.fill(0.0);
        let [c1, c2, _] = self.counts;
        for (k, p) in self.pix.iter().enumerate() {
            let idx = (y + p.dy) * grads.width + x + p.dx;
            let (a, b) = (grads.weights[idx], grads.bins[idx]);
            let cells = if k < c1 {
                1
            } else if k < c1 + c2 {
                2
            } else {
                4
            };
            for c in 0..cells {
                let w = p.grad_weight * p.hist_weights[c];
                let h = &mut hist[p.hist_ofs[c]..];
                h[b[0] as usize] += a[0] * w;
                h[b[1] as usize] += a[1] * w;
            }
        }
        l2_hys(hist, self.model.l2_hys_threshold as f32);
    }

    /// The descriptor of the window whose top-left is (`x`, `y`) in `grads`.
    pub fn window(&self, grads: &Gradients, x: usize, y: usize, out: &mut [f32]) {
        for &(bx, by, ofs) in &self.blocks {
            self.block(grads, x + bx, y + by, &mut out[ofs..ofs + self.block_hist_len]);
        }
    }

    /// Every block histogram of `grads` on the block-stride grid, computed once and shared by
    /// all windows (a window is a gather of its blocks; see [`BlockGrid::window`]). This is the
    /// reference path, block by block in OpenCV's order; detection uses the faster
    /// [`Hog::image_block_grid`], equal to it within float rounding.
    pub fn block_grid(&self, grads: &Gradients, grid: &mut BlockGrid) {
        let (bw, bh) = (self.model.block_size.0 as usize, self.model.block_size.1 as usize);
        let (sx, sy) = (self.model.block_stride.0 as usize, self.model.block_stride.1 as usize);
        grid.reset(
            if grads.width >= bw {
                (grads.width - bw) / sx + 1
            } else {
                0
            },
            if grads.height >= bh {
                (grads.height - bh) / sy + 1
            } else {
                0
            },
            self.block_hist_len,
            (sx, sy),
        );
        let len = self.block_hist_len;
        let rows = grid.rows;
        for (k, hist) in grid.hist.chunks_exact_mut(len).enumerate() {
            let (bx, by) = (k / rows, k % rows);
            self.block(grads, bx * sx, by * sy, hist);
        }
    }

    /// `HOGDescriptor::compute` of an image exactly the window's size (one window, no padding).
    pub fn compute(&self, img: &ImageView) -> Vec<f32> {
        let mut grads = Gradients::default();
        self.gradients(img, (0, 0), &mut grads);
        let mut out = vec![0.0; self.descriptor_len()];
        self.window(&grads, 0, 0, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::kernels::{gradient_rgb_scalar, taps};
    use crate::model::HogModel;

    #[test]
    fn vector_and_scalar_gradients_are_identical() {
        // Small integer planes make exact ties between channels common.
        let model = HogModel::default();
        let hog = Hog::new(model);
        let w = 45;
        let n = w + 2;
        let mut state = 12345u32;
        let mut rand = || {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            ((state >> 16) % 6) as f32
        };
        let rows: Vec<Vec<f32>> = (0..3).map(|_| (0..3 * n).map(|_| rand()).collect()).collect();
        // The gradients of `columns` (the rest of the row left at 0), by the vector kernel or
        // the scalar reference.
        let run = |vector: bool, columns: std::ops::Range<usize>| {
            let (mut m0, mut m1, mut b0, mut b1) = (vec![0.0; w], vec![0.0; w], vec![0u8; w], vec![0u8; w]);
            let out = GradientRow {
                m0: &mut m0,
                m1: &mut m1,
                b0: &mut b0,
                b1: &mut b1,
            };
            if vector {
                hog.gradient_row([&rows[0], &rows[1], &rows[2]], 3, out, columns);
            } else {
                let angle_scale = (9.0 / std::f64::consts::PI) as f32;
                let planes = [0, 1, 2].map(|c| taps([&rows[0], &rows[1], &rows[2]], n, 0, w, c));
                gradient_rgb_scalar(planes, angle_scale, 9.0, out, 0, w / 4 * 4);
            }
            (m0, m1, b0, b1)
        };
        let full = run(true, 0..w);
        assert_eq!(full, run(false, 0..w));
        // Some columns alone, across the point where OpenCV's channel order changes (44).
        for columns in [3..42, 5..45, 41..45, 0..9] {
            let (m0, m1, b0, b1) = run(true, columns.clone());
            let c = columns.clone();
            assert_eq!(
                (&m0[c.clone()], &m1[c.clone()], &b0[c.clone()], &b1[c.clone()]),
                (&full.0[c.clone()], &full.1[c.clone()], &full.2[c.clone()], &full.3[c]),
                "columns {columns:?}"
            );
        }
    }

    #[test]
    fn reflect_101_mirrors_without_repeating_the_edge() {
        assert_eq!(
            (reflect101(-1, 5), reflect101(-2, 5), reflect101(5, 5), reflect101(6, 5)),
            (1, 2, 3, 2)
        );
    }
}
