//! Where everything sits in a HOG descriptor: the per-model tables of how each block pixel feeds
//! its block's cells and where each block goes in a window's descriptor ([`Hog`]), and the grid
//! of an image's block histograms that windows gather from ([`BlockGrid`]).

use crate::model::HogModel;

/// How one block pixel feeds the block histogram (OpenCV's `PixData`).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct PixData {
    pub(super) dx: usize,
    pub(super) dy: usize,
    pub(super) hist_ofs: [usize; 4],
    pub(super) hist_weights: [f32; 4],
    pub(super) grad_weight: f32,
}

/// A HOG descriptor for one model's geometry, with its lookup tables.
pub struct Hog {
    pub(crate) model: HogModel,
    /// Block pixels: `count1` touching one cell, then two, then four (OpenCV's order).
    pub(super) pix: Vec<PixData>,
    pub(super) counts: [usize; 3],
    pub(super) block_hist_len: usize,
    /// Block offsets within a window and their histogram offsets, column-major.
    pub(super) blocks: Vec<(usize, usize, usize)>,
}

impl Hog {
    /// The descriptor of `model`'s geometry, with its tables built.
    pub fn new(model: HogModel) -> Hog {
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
            pix,
            counts,
            block_hist_len,
            blocks,
        }
    }

    /// The model this descriptor was built for.
    pub fn model(&self) -> &HogModel {
        &self.model
    }

    /// Length of one window's descriptor.
    pub fn descriptor_len(&self) -> usize {
        self.blocks.len() * self.block_hist_len
    }
}

/// Normalised block histograms on the block-stride grid of one image (or pyramid level),
/// column-major like OpenCV's window descriptor, so that a window's column of blocks is one
/// contiguous run.
#[derive(Clone, Debug, Default)]
pub struct BlockGrid {
    pub cols: usize,
    pub rows: usize,
    pub(crate) block_len: usize,
    pub(crate) stride: (usize, usize),
    pub(crate) hist: Vec<f32>,
}

impl BlockGrid {
    pub(crate) fn reset(&mut self, cols: usize, rows: usize, block_len: usize, stride: (usize, usize)) {
        self.cols = cols;
        self.rows = rows;
        self.block_len = block_len;
        self.stride = stride;
        self.hist.resize(cols * rows * block_len, 0.0);
    }

    /// The histogram of the block in grid column `c`, row `r`.
    pub fn block(&self, c: usize, r: usize) -> &[f32] {
        &self.hist[(c * self.rows + r) * self.block_len..][..self.block_len]
    }

    pub(crate) fn block_mut(&mut self, c: usize, r: usize) -> &mut [f32] {
        let len = self.block_len;
        &mut self.hist[(c * self.rows + r) * len..][..len]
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
