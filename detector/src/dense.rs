//! Every block histogram of an image (a pyramid level) in one streaming pass over its rows.
//!
//! With OpenCV's usual geometry (2x2 cells per block, block stride = cell size) the weight a
//! pixel gives a cell of a block is separable: Gaussian window and bilinear cell weight are each
//! a product of an x and a y factor. So each gradient row is first folded horizontally into
//! per-block-column cell histograms (the only scatter, once per pixel and block column), then
//! added with its y weights into the two block rows it belongs to (dense, vectorised). A block
//! row is normalised as soon as its last pixel row is in. No full-image gradient buffer is kept.
//! Results equal the block-by-block reference ([`Hog::block_grid`]) within float rounding.

use multiversion::multiversion;

use crate::hog::{BlockGrid, GammaRows, GradientRow, Gradients, Hog, ImageView, l2_hys};

/// Reusable buffers of [`Hog::image_block_grid`].
#[derive(Default)]
pub struct DenseScratch {
    rows: GammaRows,
    m0: Vec<f32>,
    m1: Vec<f32>,
    b0: Vec<u8>,
    b1: Vec<u8>,
    /// Horizontal fold of the current row, two copies (even and odd pixels): per block column,
    /// per bin, per cell column.
    fold: Vec<f32>,
    /// The two copies summed.
    merged: Vec<f32>,
    /// Two block rows in progress: per slot, per cell row, then as `fold`.
    acc: Vec<f32>,
    /// The reference path's gradients, for geometries the separable pass does not cover.
    grads: Gradients,
}

/// `y += a * x`, compiled for AVX2 and SSE4.1 and chosen at run time.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
fn axpy(y: &mut [f32], a: f32, x: &[f32]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * *x;
    }
}

/// One gradient row's magnitude shares and first bins.
struct Row<'a> {
    m0: &'a [f32],
    m1: &'a [f32],
    b0: &'a [u8],
}

/// Folds one gradient row horizontally into per-block-column cell histograms (layout: per block
/// column, `nbins + 1` bins x 2 cell columns; the wrap from the last bin to the first lands in
/// the extra bin). Each cell-wide segment of the row is the first half of one block column and
/// the second half of the one before. Even and odd pixels go to two copies (`fold`, `twin`),
/// which halves the chains of read-modify-writes to one bin (neighbours often share one).
fn fold_row(row: Row, wx: &[[f32; 2]], cw: usize, cols: usize, fold: &mut [f32], twin: &mut [f32]) {
    let stride = fold.len() / cols;
    for seg in 0..=cols {
        let x0 = seg * cw;
        let (m0, m1, b0) = (&row.m0[x0..x0 + cw], &row.m1[x0..x0 + cw], &row.b0[x0..x0 + cw]);
        let (mut fold_first, mut fold_second) = halves(&mut *fold, seg, cols, stride);
        let (mut twin_first, mut twin_second) = halves(&mut *twin, seg, cols, stride);
        for u in 0..cw {
            let (first, second) = if u % 2 == 0 {
                (fold_first.as_deref_mut(), fold_second.as_deref_mut())
            } else {
                (twin_first.as_deref_mut(), twin_second.as_deref_mut())
            };
            let (o, m) = (2 * b0[u] as usize, (m0[u], m1[u]));
            if let Some(col) = first {
                add4(col, o, m, wx[u]);
            }
            if let Some(col) = second {
                add4(col, o, m, wx[cw + u]);
            }
        }
    }
}

/// The block columns segment `seg` is the first and the second half of; at the ends only one.
type Halves<'a> = (Option<&'a mut [f32]>, Option<&'a mut [f32]>);

fn halves(copy: &mut [f32], seg: usize, cols: usize, stride: usize) -> Halves<'_> {
    if seg == 0 {
        (Some(&mut copy[..stride]), None)
    } else if seg == cols {
        (None, Some(&mut copy[(seg - 1) * stride..seg * stride]))
    } else {
        let (before, this) = copy[(seg - 1) * stride..(seg + 1) * stride].split_at_mut(stride);
        (Some(this), Some(before))
    }
}

/// Adds one pixel's shares to bins b0 and b0 + 1 of both cell columns of one block column: four
/// adjacent floats at `o` (clamped, which also lets the compiler drop the bounds check).
#[inline(always)]
fn add4(col: &mut [f32], o: usize, (m0, m1): (f32, f32), [f0, f1]: [f32; 2]) {
    let o = o.min(col.len() - 4);
    let dst: &mut [f32; 4] = (&mut col[o..o + 4]).try_into().expect("four floats");
    let add = [m0 * f0, m0 * f1, m1 * f0, m1 * f1];
    for k in 0..4 {
        dst[k] += add[k];
    }
}

impl Hog {
    /// Whether the block geometry is the separable one [`Hog::image_block_grid`] streams.
    fn separable(&self) -> bool {
        let m = &self.model;
        m.block_size.0 == 2 * m.cell_size.0
            && m.block_size.1 == 2 * m.cell_size.1
            && m.block_stride == m.cell_size
            && m.nbins as usize <= 255
    }

    /// One axis of the block weights: for each pixel offset in the block, the Gaussian window
    /// factor times the bilinear weight of each of the two cells (OpenCV's `PixData` factored).
    fn axis_weights(&self, block: usize, cell: usize) -> Vec<[f32; 2]> {
        let sigma = self.model.effective_win_sigma() as f32;
        let scale = 1.0 / (sigma * sigma * 2.0);
        let half = block as f32 * 0.5;
        (0..block)
            .map(|j| {
                let d = (j as f32 - half) * (j as f32 - half);
                let g = (-d * scale).exp();
                let pos = (j as f32 + 0.5) / cell as f32 - 0.5;
                [0, 1].map(|c| g * (1.0 - (pos - c as f32).abs()).max(0.0))
            })
            .collect()
    }

    /// Every normalised block histogram of `img` padded by `pad` (reflect-101) on the block
    /// stride grid, into `grid` (see the module notes).
    pub fn image_block_grid(
        &self,
        img: &ImageView,
        pad: (usize, usize),
        scratch: &mut DenseScratch,
        grid: &mut BlockGrid,
    ) {
        self.image_block_rows(img, pad, 0..usize::MAX, scratch, grid);
    }

    /// [`Self::image_block_grid`] for the block rows in `rows` only (clamped to the grid): the
    /// grid has the full image's shape, those rows hold exactly what the full pass gives them
    /// (gradients read the true rows around the band), the others are left as they were. Only
    /// the pixel rows those blocks cover (and one either side) are read.
    pub fn image_block_rows(
        &self,
        img: &ImageView,
        pad: (usize, usize),
        rows: std::ops::Range<usize>,
        scratch: &mut DenseScratch,
        grid: &mut BlockGrid,
    ) {
        if !self.separable() {
            self.gradients(img, pad, &mut scratch.grads);
            self.block_grid(&scratch.grads, grid);
            return;
        }
        let m = &self.model;
        let (bw, bh) = (m.block_size.0 as usize, m.block_size.1 as usize);
        let (cw, ch) = (m.cell_size.0 as usize, m.cell_size.1 as usize);
        let nbins = m.nbins as usize;
        let (w, h) = (img.width + 2 * pad.0, img.height + 2 * pad.1);
        let cols = if w >= bw { (w - bw) / cw + 1 } else { 0 };
        let grid_rows = if h >= bh { (h - bh) / ch + 1 } else { 0 };
        grid.reset(cols, grid_rows, 4 * nbins, (cw, ch));
        if cols == 0 || grid_rows == 0 {
            return;
        }
        let band = rows.start.min(grid_rows)..rows.end.min(grid_rows);
        if band.is_empty() {
            return;
        }
        let used_w = (cols + 1) * cw;
        let pixel_rows = band.start * ch..(band.end + 1) * ch;
        let (wx, wy) = (self.axis_weights(bw, cw), self.axis_weights(bh, ch));
        // Per block column: (nbins + 1) bins x 2 cell columns, bin-major (see the fold below).
        let stride = 2 * (nbins + 1);
        let line = cols * stride;
        let s = scratch;
        s.m0.resize(used_w, 0.0);
        s.m1.resize(used_w, 0.0);
        s.b0.resize(used_w, 0);
        s.b1.resize(used_w, 0);
        s.fold.clear();
        s.fold.resize(2 * line, 0.0);
        s.merged.resize(line, 0.0);
        s.acc.clear();
        s.acc.resize(4 * line, 0.0);
        s.rows.start(img, pad);
        let thresh = m.l2_hys_threshold as f32;
        for y in pixel_rows {
            let planes = s.rows.around(self, img, y);
            let row = GradientRow {
                m0: &mut s.m0,
                m1: &mut s.m1,
                b0: &mut s.b0,
                b1: &mut s.b1,
            };
            self.gradient_row(planes, img.channels, row);
            // Pixel x is offset u = x % cw in the first half of block column x / cw and offset
            // cw + u in the second half of the column before. For each: bins b0 and b0 + 1 (the
            // wrap from the last bin to the first lands in the extra slot `nbins`) of both cell
            // columns, four adjacent floats. Even and odd pixels go to two copies of the fold,
            // which halves the chains of read-modify-writes to one bin (neighbours often share one).
            let (fold, twin) = s.fold.split_at_mut(line);
            fold_row(
                Row {
                    m0: &s.m0,
                    m1: &s.m1,
                    b0: &s.b0,
                },
                &wx,
                cw,
                cols,
                fold,
                twin,
            );
            // Both copies into the row's fold, leaving them zeroed for the next row.
            let (fold, twin) = s.fold.split_at_mut(line);
            for ((out, a), b) in s.merged.iter_mut().zip(fold.iter_mut()).zip(twin.iter_mut()) {
                *out = *a + *b;
                (*a, *b) = (0.0, 0.0);
            }
            // Pixel row y is row v of cell row t: row v of block row t, row ch + v of t - 1.
            let (t, v) = (y / ch, y % ch);
            for (r, i) in [(t, v), (t.wrapping_sub(1), ch + v)] {
                if !band.contains(&r) {
                    continue;
                }
                for (c, &f) in wy[i].iter().enumerate() {
                    if f != 0.0 {
                        axpy(&mut s.acc[((r % 2) * 2 + c) * line..][..line], f, &s.merged);
                    }
                }
            }
            if v == ch - 1 && t >= 1 && band.contains(&(t - 1)) {
                // Block row t - 1 is complete: to OpenCV's cell order, normalise, reset its slot.
                let r = t - 1;
                let slot = &mut s.acc[(r % 2) * 2 * line..][..2 * line];
                for b in 0..cols {
                    let out = grid.block_mut(b, r);
                    for cy in 0..2 {
                        let src = &slot[cy * line + b * stride..][..stride];
                        for cx in 0..2 {
                            let cell = &mut out[(cx * 2 + cy) * nbins..][..nbins];
                            for (k, v) in cell.iter_mut().enumerate() {
                                *v = src[2 * k + cx];
                            }
                            cell[0] += src[2 * nbins + cx];
                        }
                    }
                    l2_hys(out, thresh);
                }
                slot.fill(0.0);
            }
        }
    }
}
