//! What the window-scoring kernels share: where a level's windows sit in its block grid, which
//! columns of each window row to score, and the portable dot product.

/// Where a level's windows are in its block grid (see `Hog::window_scores` in the HOG code).
pub(crate) struct ScoreShape {
    pub(crate) cols: usize,
    pub(crate) rows: usize,
    /// Block columns per window, and the length of one window column of blocks.
    pub(crate) nbx: usize,
    pub(crate) column: usize,
    /// Offsets (in floats) from one window to the next along x and along y.
    pub(crate) step: (usize, usize),
    /// Length of one grid column.
    pub(crate) grid_column: usize,
}

/// The columns of window row `r` to score: `row_columns[r]` (clamped), or all `cols`.
pub(crate) fn kept_columns(
    row_columns: Option<&[std::ops::Range<usize>]>,
    r: usize,
    cols: usize,
) -> std::ops::Range<usize> {
    match row_columns {
        Some(rc) => rc.get(r).map_or(0..0, |c| c.start.min(cols)..c.end.min(cols)),
        None => 0..cols,
    }
}

/// A dot product with eight independent lanes of accumulation (so that it vectorises).
#[inline(always)]
pub(crate) fn dot(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut lanes = [0.0f32; 8];
    let (ac, bc) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ac.remainder().iter().zip(bc.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ac.zip(bc) {
        for k in 0..8 {
            lanes[k] += x[k] * y[k];
        }
    }
    lanes.iter().sum::<f32>() + tail
}
