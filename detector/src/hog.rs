//! The HOG descriptor exactly as OpenCV's `HOGDescriptor::compute` computes it (Dalal-Triggs):
//! gamma correction by square root, [-1, 0, 1] gradients with reflect-101 borders, the colour
//! channel of largest gradient, OpenCV's fast arctangent, unsigned orientation split between
//! the two nearest of `nbins` bins, a Gaussian block window, bilinear spreading over the cells
//! of a block, and L2-Hys normalisation. Layouts follow OpenCV: cells and blocks column-major.

use crate::model::HogModel;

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

/// How one block pixel feeds the block histogram (OpenCV's `PixData`).
#[derive(Clone, Copy, Debug, Default)]
struct PixData {
    dx: usize,
    dy: usize,
    hist_ofs: [usize; 4],
    hist_weights: [f32; 4],
    grad_weight: f32,
}

/// A HOG descriptor for one model's geometry, with its lookup tables.
pub struct Hog {
    model: HogModel,
    lut: [f32; 256],
    /// Block pixels: `count1` touching one cell, then two, then four (OpenCV's order).
    pix: Vec<PixData>,
    counts: [usize; 3],
    block_hist_len: usize,
    /// Block offsets within a window and their histogram offsets, column-major.
    blocks: Vec<(usize, usize, usize)>,
}

/// OpenCV's `atan_f32` (the polynomial behind `fastAtan2`/`cartToPolar`), in degrees [0, 360).
fn fast_atan_deg(y: f32, x: f32) -> f32 {
    const RAD2DEG: f32 = (180.0 / std::f64::consts::PI) as f32;
    let p1 = 0.999_787_841_279_480_7_f64 as f32 * RAD2DEG;
    let p3 = -0.325_808_397_464_097_5_f64 as f32 * RAD2DEG;
    let p5 = 0.155_578_651_846_328_1_f64 as f32 * RAD2DEG;
    let p7 = -0.044_326_555_547_921_28_f64 as f32 * RAD2DEG;
    let (ax, ay) = (x.abs(), y.abs());
    let eps = f64::EPSILON as f32;
    let c = ax.min(ay) / (ax.max(ay) + eps);
    let c2 = c * c;
    let mut a = (((p7 * c2 + p5) * c2 + p3) * c2 + p1) * c;
    if ax < ay {
        a = 90.0 - a;
    }
    if x < 0.0 {
        a = 180.0 - a;
    }
    if y < 0.0 {
        a = 360.0 - a;
    }
    a
}

/// OpenCV's `borderInterpolate` with BORDER_REFLECT_101.
fn reflect101(p: isize, len: usize) -> usize {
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
    pub fn new(model: HogModel) -> Hog {
        let mut lut = [0f32; 256];
        for (i, v) in lut.iter_mut().enumerate() {
            *v = if model.gamma_correction {
                (i as f32).sqrt()
            } else {
                i as f32
            };
        }
        let (bw, bh) = (model.block_size.0 as usize, model.block_size.1 as usize);
        let (cw, ch) = (model.cell_size.0 as usize, model.cell_size.1 as usize);
        let (ncx, ncy) = (bw / cw, bh / ch);
        let nbins = model.nbins as usize;
        let sigma = model.effective_win_sigma() as f32;
        let scale = 1.0 / (sigma * sigma * 2.0);
        let (half_h, half_w) = (bh as f32 * 0.5, bw as f32 * 0.5);
        let weight = |i: usize, j: usize| {
            let di = (i as f32 - half_h) * (i as f32 - half_h);
            let dj = (j as f32 - half_w) * (j as f32 - half_w);
            (-(di + dj) * scale).exp()
        };
        let (mut one, mut two, mut four) = (Vec::new(), Vec::new(), Vec::new());
        let inside = |c: isize, n: usize| c >= 0 && (c as usize) < n;
        for j in 0..bw {
            for i in 0..bh {
                let mut cell_x = (j as f32 + 0.5) / cw as f32 - 0.5;
                let mut cell_y = (i as f32 + 0.5) / ch as f32 - 0.5;
                let (icx0, icy0) = (cell_x.floor() as isize, cell_y.floor() as isize);
                let (mut icx1, mut icy1) = (icx0 + 1, icy0 + 1);
                cell_x -= icx0 as f32;
                cell_y -= icy0 as f32;
                let ofs = |cx: isize, cy: isize| (cx as usize * ncy + cy as usize) * nbins;
                let mut d = PixData {
                    dx: j,
                    dy: i,
                    grad_weight: weight(i, j),
                    ..PixData::default()
                };
                if inside(icx0, ncx) && inside(icx1, ncx) {
                    if inside(icy0, ncy) && inside(icy1, ncy) {
                        d.hist_ofs = [ofs(icx0, icy0), ofs(icx1, icy0), ofs(icx0, icy1), ofs(icx1, icy1)];
                        d.hist_weights = [
                            (1.0 - cell_x) * (1.0 - cell_y),
                            cell_x * (1.0 - cell_y),
                            (1.0 - cell_x) * cell_y,
                            cell_x * cell_y,
                        ];
                        four.push(d);
                    } else {
                        if inside(icy0, ncy) {
                            icy1 = icy0;
                            cell_y = 1.0 - cell_y;
                        }
                        d.hist_ofs = [ofs(icx0, icy1), ofs(icx1, icy1), 0, 0];
                        d.hist_weights = [(1.0 - cell_x) * cell_y, cell_x * cell_y, 0.0, 0.0];
                        two.push(d);
                    }
                } else {
                    if inside(icx0, ncx) {
                        icx1 = icx0;
                        cell_x = 1.0 - cell_x;
                    }
                    if inside(icy0, ncy) && inside(icy1, ncy) {
                        d.hist_ofs = [ofs(icx1, icy0), ofs(icx1, icy1), 0, 0];
                        d.hist_weights = [cell_x * (1.0 - cell_y), cell_x * cell_y, 0.0, 0.0];
                        two.push(d);
                    } else {
                        if inside(icy0, ncy) {
                            icy1 = icy0;
                            cell_y = 1.0 - cell_y;
                        }
                        d.hist_ofs = [ofs(icx1, icy1), 0, 0, 0];
                        d.hist_weights = [cell_x * cell_y, 0.0, 0.0, 0.0];
                        one.push(d);
                    }
                }
            }
        }
        let counts = [one.len(), two.len(), four.len()];
        let mut pix = one;
        pix.extend(two);
        pix.extend(four);
        let block_hist_len = ncx * ncy * nbins;
        let (wx, wy) = (model.win_size.0 as usize, model.win_size.1 as usize);
        let (sx, sy) = (model.block_stride.0 as usize, model.block_stride.1 as usize);
        let (nbx, nby) = ((wx - bw) / sx + 1, (wy - bh) / sy + 1);
        let mut blocks = Vec::with_capacity(nbx * nby);
        for j in 0..nbx {
            for i in 0..nby {
                blocks.push((j * sx, i * sy, (j * nby + i) * block_hist_len));
            }
        }
        Hog {
            model,
            lut,
            pix,
            counts,
            block_hist_len,
            blocks,
        }
    }

    pub fn model(&self) -> &HogModel {
        &self.model
    }

    /// Length of one window's descriptor.
    pub fn descriptor_len(&self) -> usize {
        self.blocks.len() * self.block_hist_len
    }

    /// Gradients of `img` padded by `pad` pixels on every side (reflect-101), into `out`.
    pub fn gradients(&self, img: &ImageView, pad: (usize, usize), out: &mut Gradients) {
        let (w, h) = (img.width + 2 * pad.0, img.height + 2 * pad.1);
        out.width = w;
        out.height = h;
        out.weights.resize(w * h, [0.0; 2]);
        out.bins.resize(w * h, [0; 2]);
        let nbins = self.model.nbins as i32;
        let angle_scale = if self.model.signed_gradient {
            (nbins as f64 / (2.0 * std::f64::consts::PI)) as f32
        } else {
            (nbins as f64 / std::f64::consts::PI) as f32
        };
        let deg2rad = (std::f64::consts::PI / 180.0) as f32;
        let xmap: Vec<usize> = (-1..=w as isize)
            .map(|x| reflect101(x - pad.0 as isize, img.width))
            .collect();
        let lut = &self.lut;
        let cn = img.channels;
        let stride = img.width * cn;
        let simd_cols = w / 4 * 4;
        for y in 0..h {
            let row = |yy: isize| &img.data[reflect101(yy - pad.1 as isize, img.height) * stride..][..stride];
            let (cur, prev, next) = (row(y as isize), row(y as isize - 1), row(y as isize + 1));
            for x in 0..w {
                let (xl, xc, xr) = (xmap[x], xmap[x + 1], xmap[x + 2]);
                let (dx, dy) = if cn == 1 {
                    (
                        lut[cur[xr] as usize] - lut[cur[xl] as usize],
                        lut[next[xc] as usize] - lut[prev[xc] as usize],
                    )
                } else {
                    // The channel of largest magnitude, ties to the first looked at. OpenCV 4.14's
                    // SIMD path (columns below 4 * floor(width / 4)) looks at blue, green, red;
                    // its scalar tail at red, green, blue. Our pixels are RGB.
                    let grad = |c: usize| {
                        let dx = lut[cur[xr * 3 + c] as usize] - lut[cur[xl * 3 + c] as usize];
                        let dy = lut[next[xc * 3 + c] as usize] - lut[prev[xc * 3 + c] as usize];
                        (dx, dy, dx * dx + dy * dy)
                    };
                    let order = if x < simd_cols { [2, 1, 0] } else { [0, 1, 2] };
                    let (mut dx0, mut dy0, mut mag0) = grad(order[0]);
                    for c in [order[1], order[2]] {
                        let (dx, dy, mag) = grad(c);
                        if mag0 < mag {
                            (dx0, dy0, mag0) = (dx, dy, mag);
                        }
                    }
                    (dx0, dy0)
                };
                let mag = (dx * dx + dy * dy).sqrt();
                let mut angle = fast_atan_deg(dy, dx) * deg2rad * angle_scale - 0.5;
                let mut hidx = angle.floor() as i32;
                angle -= hidx as f32;
                let k = y * w + x;
                out.weights[k] = [mag * (1.0 - angle), mag * angle];
                if hidx < 0 {
                    hidx += nbins;
                } else if hidx >= nbins {
                    hidx -= nbins;
                }
                let h1 = if hidx + 1 < nbins { hidx + 1 } else { 0 };
                out.bins[k] = [hidx as u8, h1 as u8];
            }
        }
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
        // L2-Hys.
        let sum: f32 = hist.iter().map(|v| v * v).sum();
        let scale = 1.0 / (sum.sqrt() + hist.len() as f32 * 0.1);
        let thresh = self.model.l2_hys_threshold as f32;
        let mut sum2 = 0.0f32;
        for v in hist.iter_mut() {
            *v = (*v * scale).min(thresh);
            sum2 += *v * *v;
        }
        let scale = 1.0 / (sum2.sqrt() + 1e-3);
        hist.iter_mut().for_each(|v| *v *= scale);
    }

    /// The descriptor of the window whose top-left is (`x`, `y`) in `grads`.
    pub fn window(&self, grads: &Gradients, x: usize, y: usize, out: &mut [f32]) {
        for &(bx, by, ofs) in &self.blocks {
            self.block(grads, x + bx, y + by, &mut out[ofs..ofs + self.block_hist_len]);
        }
    }

    /// Every block histogram of `grads` on the block-stride grid, computed once and shared by
    /// all windows (a window is a gather of its blocks; see [`BlockGrid::window`]).
    pub fn block_grid(&self, grads: &Gradients, grid: &mut BlockGrid) {
        let (bw, bh) = (self.model.block_size.0 as usize, self.model.block_size.1 as usize);
        let (sx, sy) = (self.model.block_stride.0 as usize, self.model.block_stride.1 as usize);
        grid.cols = if grads.width >= bw {
            (grads.width - bw) / sx + 1
        } else {
            0
        };
        grid.rows = if grads.height >= bh {
            (grads.height - bh) / sy + 1
        } else {
            0
        };
        grid.block_len = self.block_hist_len;
        grid.stride = (sx, sy);
        grid.hist.resize(grid.cols * grid.rows * self.block_hist_len, 0.0);
        let len = self.block_hist_len;
        for (k, hist) in grid.hist.chunks_exact_mut(len).enumerate() {
            let (bx, by) = (k % grid.cols, k / grid.cols);
            self.block(grads, bx * sx, by * sy, hist);
        }
    }

    /// The linear SVM's score of every window on a `win_stride` grid (a multiple of the block
    /// stride) over `grid`: `w . descriptor + bias`, row-major, into `scores`. Returns the grid
    /// size (columns, rows).
    pub fn window_scores(&self, grid: &BlockGrid, win_stride: (usize, usize), scores: &mut Vec<f32>) -> (usize, usize) {
        let svm = &self.model.svm_detector;
        assert_eq!(svm.len(), self.descriptor_len() + 1, "the model has no SVM detector");
        let (sx, sy) = grid.stride;
        let (bpx, bpy) = (win_stride.0 / sx, win_stride.1 / sy);
        let (wx, wy) = (self.model.win_size.0 as usize, self.model.win_size.1 as usize);
        let (bw, bh) = (self.model.block_size.0 as usize, self.model.block_size.1 as usize);
        let (nbx, nby) = ((wx - bw) / sx + 1, (wy - bh) / sy + 1);
        let cols = if grid.cols >= nbx {
            (grid.cols - nbx) / bpx + 1
        } else {
            0
        };
        let rows = if grid.rows >= nby {
            (grid.rows - nby) / bpy + 1
        } else {
            0
        };
        scores.clear();
        let bias = svm[svm.len() - 1];
        let len = grid.block_len;
        for r in 0..rows {
            for c in 0..cols {
                let mut s = 0.0f32;
                for j in 0..nbx {
                    for i in 0..nby {
                        let block = grid.block(c * bpx + j, r * bpy + i);
                        let w = &svm[(j * nby + i) * len..][..len];
                        s += block.iter().zip(w).map(|(a, b)| a * b).sum::<f32>();
                    }
                }
                scores.push(s + bias);
            }
        }
        (cols, rows)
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

/// Normalised block histograms on the block-stride grid of one image (or pyramid level).
#[derive(Clone, Debug, Default)]
pub struct BlockGrid {
    pub cols: usize,
    pub rows: usize,
    block_len: usize,
    stride: (usize, usize),
    hist: Vec<f32>,
}

impl BlockGrid {
    /// The histogram of the block in grid column `c`, row `r`.
    pub fn block(&self, c: usize, r: usize) -> &[f32] {
        &self.hist[(r * self.cols + c) * self.block_len..][..self.block_len]
    }

    /// The descriptor of the window whose top-left block is (`c`, `r`), gathered from the grid
    /// in OpenCV's column-major block order.
    pub fn window(&self, hog: &Hog, c: usize, r: usize, out: &mut [f32]) {
        let (sx, sy) = self.stride;
        for &(bx, by, ofs) in &hog.blocks {
            out[ofs..ofs + self.block_len].copy_from_slice(self.block(c + bx / sx, r + by / sy));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan_is_close_to_atan2_in_every_quadrant() {
        for k in 0..360 {
            let t = (k as f32 + 0.3).to_radians();
            let (y, x) = (t.sin() * 3.0, t.cos() * 3.0);
            let exact = y.atan2(x).to_degrees().rem_euclid(360.0);
            assert!(
                (fast_atan_deg(y, x) - exact).abs() < 0.02,
                "{k}: {} vs {exact}",
                fast_atan_deg(y, x)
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
