//! The linear SVM's scores of the windows on a block grid: every window, or the rows and columns
//! a detection plan keeps, through the window-scoring kernels.

use super::layout::{BlockGrid, Hog};
use crate::kernels::{ScoreShape, score_windows};

/// The score of a window the plan does not score: below every threshold.
pub const UNSCORED: f32 = f32::NEG_INFINITY;

impl Hog {
    /// The linear SVM's score of every window on a `win_stride` grid (a multiple of the block
    /// stride) over `grid`: `w . descriptor + bias`, row-major, into `scores`. Returns the grid
    /// size (columns, rows). Each window column of blocks is contiguous in the grid and in the
    /// weights, so a score is a few long dot products.
    pub fn window_scores(&self, grid: &BlockGrid, win_stride: (usize, usize), scores: &mut Vec<f32>) -> (usize, usize) {
        self.window_scores_planned(grid, win_stride, 0..usize::MAX, None, scores)
    }

    /// [`Self::window_scores`] of the window rows in `rows` only (clamped to the window grid),
    /// scoring in the `k`-th of them only the columns of `row_columns[k]` when given (the other
    /// windows get [`UNSCORED`]): `scores` holds those rows, row-major. Returns (window
    /// columns, window rows of the whole grid); the blocks those windows cover must be in `grid`.
    pub fn window_scores_planned(
        &self,
        grid: &BlockGrid,
        win_stride: (usize, usize),
        rows: std::ops::Range<usize>,
        row_columns: Option<&[std::ops::Range<usize>]>,
        scores: &mut Vec<f32>,
    ) -> (usize, usize) {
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
        let window_rows = if grid.rows >= nby {
            (grid.rows - nby) / bpy + 1
        } else {
            0
        };
        let band = rows.start.min(window_rows)..rows.end.min(window_rows);
        scores.clear();
        scores.resize(cols * band.len(), UNSCORED);
        let shape = ScoreShape {
            cols,
            rows: band.len(),
            nbx,
            column: nby * grid.block_len,
            step: (bpx * grid.rows * grid.block_len, bpy * grid.block_len),
            grid_column: grid.rows * grid.block_len,
        };
        if !band.is_empty() {
            score_windows(
                &grid.hist[band.start * shape.step.1..],
                svm,
                &shape,
                row_columns,
                scores,
            );
        }
        (cols, window_rows)
    }
}
