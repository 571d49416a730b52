//! Every block histogram of an image (a pyramid level) in one streaming pass over its rows.
//!
//! With OpenCV's usual geometry (2x2 cells per block, block stride = cell size) the weight a
//! pixel gives a cell of a block is separable: Gaussian window and bilinear cell weight are each
//! a product of an x and a y factor. So each gradient row is first folded horizontally into
//! per-block-column cell histograms (the only scatter, once per pixel and block column), then
//! added with its y weights into the two block rows it belongs to (dense, vectorised). A block
//! row is normalised as soon as its last pixel row is in. No full-image gradient buffer is kept.
//! Results equal the block-by-block reference ([`Hog::block_grid`]) within float rounding.

use std::ops::Range;

use multiversion::multiversion;

use crate::hog::{BlockGrid, GammaRows, Gradients, Hog, ImageView};
use crate::kernels::GradientRow;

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
    /// Blocks being normalised, [`LANES`] at a time, interleaved.
    tile: Vec<f32>,
    /// The reference path's gradients, for geometries the separable pass does not cover.
    grads: Gradients,
}

/// Blocks normalised together, one per lane of a vector.
const LANES: usize = 8;

/// [`l2_hys`] of [`LANES`] blocks at once, block k in lane k (element i at `i * LANES + k`):
/// each lane's sums in the same order as `l2_hys`, so the results are identical; compiled for
/// AVX-512, AVX2 and SSE4.1 and chosen at run time.
#[multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn l2_hys_lanes(tile: &mut [f32], thresh: f32) {
    let len = (tile.len() / LANES) as f32;
    let mut sum = [0.0f32; LANES];
    for row in tile.chunks_exact(LANES) {
        for k in 0..LANES {
            sum[k] += row[k] * row[k];
        }
    }
    let scale = sum.map(|s| 1.0 / (s.sqrt() + len * 0.1));
    let mut sum2 = [0.0f32; LANES];
    for row in tile.chunks_exact_mut(LANES) {
        for k in 0..LANES {
            row[k] = (row[k] * scale[k]).min(thresh);
            sum2[k] += row[k] * row[k];
        }
    }
    let scale = sum2.map(|s| 1.0 / (s.sqrt() + 1e-3));
    for row in tile.chunks_exact_mut(LANES) {
        for k in 0..LANES {
            row[k] *= scale[k];
        }
    }
}

/// `out = a + b`, then `a` and `b` zeroed; compiled for AVX-512, AVX2 and SSE4.1 and chosen at run time.
#[multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn merge_and_clear(out: &mut [f32], a: &mut [f32], b: &mut [f32]) {
    for ((out, a), b) in out.iter_mut().zip(a.iter_mut()).zip(b.iter_mut()) {
        *out = *a + *b;
        (*a, *b) = (0.0, 0.0);
    }
}

/// `y += a * x`, compiled for AVX-512, AVX2 and SSE4.1 and chosen at run time.
#[multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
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
/// the extra bin; `stride` floats per block column), for block columns `blocks` only. Each cell-wide segment of the row is the
/// first half of one block column and the second half of the one before. Even and odd pixels go
/// to two copies (`fold`, `twin`), which halves the chains of read-modify-writes to one bin
/// (neighbours often share one). Compiled for AVX-512, AVX2 and SSE4.1
/// and chosen at run time.
#[multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn fold_row(
    row: Row,
    wx: &[[f32; 2]],
    cw: usize,
    stride: usize,
    blocks: Range<usize>,
    fold: &mut [f32],
    twin: &mut [f32],
) {
    for seg in blocks.start..=blocks.end {
        if seg > blocks.start && seg < blocks.end && cw.is_multiple_of(2) {
            // Inside the range every segment feeds two block columns: the same sums in the same
            // order as below, without the per-pixel choices.
            let x0 = seg * cw;
            let (m0, m1, b0) = (&row.m0[x0..x0 + cw], &row.m1[x0..x0 + cw], &row.b0[x0..x0 + cw]);
            let (fold_before, fold_this) = fold[(seg - 1) * stride..(seg + 1) * stride].split_at_mut(stride);
            let (twin_before, twin_this) = twin[(seg - 1) * stride..(seg + 1) * stride].split_at_mut(stride);
            let (w_first, w_second) = wx.split_at(cw);
            let pairs = m0
                .chunks_exact(2)
                .zip(m1.chunks_exact(2))
                .zip(b0.chunks_exact(2))
                .zip(w_first.chunks_exact(2).zip(w_second.chunks_exact(2)));
            for (((m0, m1), b0), (w_first, w_second)) in pairs {
                let (o, m) = (2 * b0[0] as usize, (m0[0], m1[0]));
                add4(fold_this, o, m, w_first[0]);
                add4(fold_before, o, m, w_second[0]);
                let (o, m) = (2 * b0[1] as usize, (m0[1], m1[1]));
                add4(twin_this, o, m, w_first[1]);
                add4(twin_before, o, m, w_second[1]);
            }
            continue;
        }
        let x0 = seg * cw;
        let (m0, m1, b0) = (&row.m0[x0..x0 + cw], &row.m1[x0..x0 + cw], &row.b0[x0..x0 + cw]);
        let (mut fold_first, mut fold_second) = halves(&mut *fold, seg, &blocks, stride);
        let (mut twin_first, mut twin_second) = halves(&mut *twin, seg, &blocks, stride);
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

/// The block columns segment `seg` is the first and the second half of, within `blocks`; at
/// its ends only one.
type Halves<'a> = (Option<&'a mut [f32]>, Option<&'a mut [f32]>);

fn halves<'a>(copy: &'a mut [f32], seg: usize, blocks: &Range<usize>, stride: usize) -> Halves<'a> {
    if seg == blocks.start {
        (Some(&mut copy[seg * stride..(seg + 1) * stride]), None)
    } else if seg == blocks.end {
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

/// The blocks computed in a band of block rows: every column, or per block row a range.
struct BandColumns<'a> {
    /// Block columns and rows of the grid.
    cols: usize,
    grid_rows: usize,
    /// The block rows computed (clamped to the grid).
    band: Range<usize>,
    /// The block row `columns[0]` is for.
    first: usize,
    columns: Option<&'a [Range<usize>]>,
}

impl BandColumns<'_> {
    /// The block columns computed in block row `r` (of the band).
    fn of(&self, r: usize) -> Range<usize> {
        match self.columns {
            Some(c) => c
                .get(r - self.first)
                .map_or(0..0, |c| c.start.min(self.cols)..c.end.min(self.cols)),
            None => 0..self.cols,
        }
    }

    /// The block columns pixel row `y` feeds (cells `ch` rows high): the hull of those of the
    /// two block rows it is in, or `None` when neither computes any.
    fn fed_by(&self, y: usize, ch: usize) -> Option<Range<usize>> {
        let t = y / ch;
        [t, t.wrapping_sub(1)]
            .into_iter()
            .filter(|r| self.band.contains(r))
            .map(|r| self.of(r))
            .filter(|b| !b.is_empty())
            .reduce(|a, b| a.start.min(b.start)..a.end.max(b.end))
    }
}

/// The hull of `reflect101(p)` for `p` in `p0..p1` (an image axis of `len`, padded by
/// reflection), empty when `p0..p1` is.
fn reflected_hull(p0: isize, p1: isize, len: usize) -> Range<usize> {
    if p0 >= p1 || len == 0 {
        return 0..0;
    }
    let n = len as isize;
    let (mut lo, mut hi) = (p0.clamp(0, n), p1.clamp(0, n));
    if p0 < 0 {
        // reflect101(-k) = k.
        (lo, hi) = (0, hi.max((1 - p0).min(n)));
    }
    if p1 > n {
        // reflect101(n - 1 + k) = n - 1 - k.
        (lo, hi) = (lo.min((2 * n - 1 - p1).max(0)), n);
    }
    lo as usize..hi as usize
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

    /// The block grid of a `w` x `h` (padded) image and which of its blocks `rows` and
    /// `columns` ask for (see [`Self::image_block_rows`]).
    fn band_columns<'a>(
        &self,
        (w, h): (usize, usize),
        rows: Range<usize>,
        columns: Option<&'a [Range<usize>]>,
    ) -> BandColumns<'a> {
        let m = &self.model;
        let (bw, bh) = (m.block_size.0 as usize, m.block_size.1 as usize);
        let (cw, ch) = (m.cell_size.0 as usize, m.cell_size.1 as usize);
        let cols = if w >= bw { (w - bw) / cw + 1 } else { 0 };
        let grid_rows = if h >= bh { (h - bh) / ch + 1 } else { 0 };
        BandColumns {
            cols,
            grid_rows,
            band: rows.start.min(grid_rows)..rows.end.min(grid_rows),
            first: rows.start,
            columns,
        }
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

    /// For each row of `img` (`height` rows of `width` pixels), the columns
    /// [`Self::image_block_rows`] reads of it with the same `pad`, `rows` and `columns` (empty:
    /// the row is not read), into `out`: what a resize has to make of a pyramid level.
    pub fn pixels_read(
        &self,
        (width, height): (usize, usize),
        pad: (usize, usize),
        rows: Range<usize>,
        columns: Option<&[Range<usize>]>,
        out: &mut Vec<Range<usize>>,
    ) {
        out.clear();
        out.resize(height, 0..0);
        if !self.separable() {
            out.fill(0..width);
            return;
        }
        let (cw, ch) = (self.model.cell_size.0 as usize, self.model.cell_size.1 as usize);
        let band_columns = self.band_columns((width + 2 * pad.0, height + 2 * pad.1), rows, columns);
        let band = band_columns.band.clone();
        if band_columns.cols == 0 || band.is_empty() {
            return;
        }
        for y in band.start * ch..(band.end + 1) * ch {
            let Some(blocks) = band_columns.fed_by(y, ch) else {
                continue;
            };
            // Gradients of padded columns a..b read padded columns a - 1..b + 1 of rows y - 1,
            // y and y + 1 (see GammaRows).
            let (a, b) = (blocks.start * cw, (blocks.end + 1) * cw);
            let read = reflected_hull(a as isize - 1 - pad.0 as isize, b as isize + 1 - pad.0 as isize, width);
            for yy in y as isize - 1..=y as isize + 1 {
                let src = &mut out[crate::hog::reflect101(yy - pad.1 as isize, height)];
                *src = if src.start >= src.end {
                    read.clone()
                } else {
                    src.start.min(read.start)..src.end.max(read.end)
                };
            }
        }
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
        self.image_block_rows(img, pad, 0..usize::MAX, None, scratch, grid);
    }

    /// [`Self::image_block_grid`] for the block rows in `rows` only (clamped to the grid) and,
    /// when `columns` is given, in block row `rows.start + i` only the block columns
    /// `columns[i]`: the grid has the full image's shape, those blocks hold exactly what the
    /// full pass gives them (gradients read the true pixels around them), the others are left
    /// as they were. Each pixel row is read only over the hull of the blocks of the two block
    /// rows it feeds, and one pixel either side ([`Self::pixels_read`] says exactly which).
    pub fn image_block_rows(
        &self,
        img: &ImageView,
        pad: (usize, usize),
        rows: Range<usize>,
        columns: Option<&[Range<usize>]>,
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
        let band_columns = self.band_columns((img.width + 2 * pad.0, img.height + 2 * pad.1), rows, columns);
        let (cols, band) = (band_columns.cols, band_columns.band.clone());
        grid.reset(cols, band_columns.grid_rows, 4 * nbins, (cw, ch));
        if cols == 0 || band.is_empty() {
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
            // Pixel row y is row v of cell row t: row v of block row t, row ch + v of t - 1.
            let (t, v) = (y / ch, y % ch);
            let targets = [(t, v), (t.wrapping_sub(1), ch + v)];
            if let Some(blocks) = band_columns.fed_by(y, ch) {
                let pixels = blocks.start * cw..(blocks.end + 1) * cw;
                let planes = s.rows.around(self, img, y, pixels.clone());
                let row = GradientRow {
                    m0: &mut s.m0,
                    m1: &mut s.m1,
                    b0: &mut s.b0,
                    b1: &mut s.b1,
                };
                self.gradient_row(planes, img.channels, row, pixels);
                // Pixel x is offset u = x % cw in the first half of block column x / cw and
                // offset cw + u in the second half of the column before. For each: bins b0 and
                // b0 + 1 (the wrap from the last bin to the first lands in the extra slot
                // `nbins`) of both cell columns, four adjacent floats. Even and odd pixels go to
                // two copies of the fold, which halves the chains of read-modify-writes to one
                // bin (neighbours often share one).
                let (fold, twin) = s.fold.split_at_mut(line);
                let row = Row {
                    m0: &s.m0,
                    m1: &s.m1,
                    b0: &s.b0,
                };
                fold_row(row, &wx, cw, stride, blocks.clone(), fold, twin);
                // Both copies into the row's fold, leaving them zeroed for the next row.
                let span = blocks.start * stride..blocks.end * stride;
                let (fold, twin) = s.fold.split_at_mut(line);
                let merged = &mut s.merged[span.clone()];
                merge_and_clear(merged, &mut fold[span.clone()], &mut twin[span.clone()]);
                for (r, i) in targets {
                    if !band.contains(&r) {
                        continue;
                    }
                    for (c, &f) in wy[i].iter().enumerate() {
                        if f != 0.0 {
                            let acc = &mut s.acc[((r % 2) * 2 + c) * line..][..line];
                            axpy(&mut acc[span.clone()], f, merged);
                        }
                    }
                }
            }
            if v == ch - 1 && t >= 1 && band.contains(&(t - 1)) {
                // Block row t - 1 is complete: to OpenCV's cell order, normalise, reset its slot.
                let r = t - 1;
                let slot = &mut s.acc[(r % 2) * 2 * line..][..2 * line];
                let block_len = 4 * nbins;
                s.tile.resize(LANES * block_len, 0.0);
                let computed = band_columns.of(r);
                for first in computed.clone().step_by(LANES) {
                    let group = first..(first + LANES).min(computed.end);
                    // Lane k of the tile holds block first + k, element i at i * LANES + k
                    // (`k % LANES`, k being below LANES, lets the compiler drop bounds checks).
                    for (k, b) in group.clone().enumerate().map(|(k, b)| (k % LANES, b)) {
                        for cy in 0..2 {
                            let src = &slot[cy * line + b * stride..][..stride];
                            for cx in 0..2 {
                                let cell = (cx * 2 + cy) * nbins;
                                let cells = s.tile[cell * LANES..][..nbins * LANES].chunks_exact_mut(LANES);
                                for (lanes, bin) in cells.zip(src.chunks_exact(2)) {
                                    lanes[k] = bin[cx];
                                }
                                s.tile[cell * LANES + k] += src[2 * nbins + cx];
                            }
                        }
                    }
                    l2_hys_lanes(&mut s.tile, thresh);
                    for (k, b) in group.enumerate().map(|(k, b)| (k % LANES, b)) {
                        for (v, lanes) in grid.block_mut(b, r).iter_mut().zip(s.tile.chunks_exact(LANES)) {
                            *v = lanes[k];
                        }
                    }
                }
                slot.fill(0.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_normalised_in_lanes_equal_one_at_a_time_bit_for_bit() {
        let len = 36;
        let mut state = 7u32;
        let mut blocks: Vec<Vec<f32>> = (0..LANES)
            .map(|_| {
                (0..len)
                    .map(|_| {
                        state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
                        (state >> 8) as f32 / (1u32 << 24) as f32 * 3.0
                    })
                    .collect()
            })
            .collect();
        let mut tile = vec![0.0; LANES * len];
        for (k, b) in blocks.iter().enumerate() {
            for (i, v) in b.iter().enumerate() {
                tile[i * LANES + k] = *v;
            }
        }
        l2_hys_lanes(&mut tile, 0.2);
        for (k, b) in blocks.iter_mut().enumerate() {
            crate::hog::l2_hys(b, 0.2);
            let lane: Vec<u32> = (0..len).map(|i| tile[i * LANES + k].to_bits()).collect();
            assert_eq!(lane, b.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "block {k}");
        }
    }
}
