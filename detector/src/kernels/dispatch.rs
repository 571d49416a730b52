//! The kernels the HOG code calls, each compiled for AVX-512, AVX2 and SSE4.1 by `multiversion`
//! and choosing at run time the hand-vectorised AVX-512 or AVX2 kernel when the CPU has it, the
//! portable code otherwise.

use std::ops::Range;

use multiversion::multiversion;

use super::gradient::{GradientRow, gradient_rgb_scalar, orientation, taps};
use super::score::{ScoreShape, dot, kept_columns};
#[cfg(target_arch = "x86_64")]
use super::{avx2, avx512};

/// The gradient of columns `columns` of one row (see `Hog::gradient_row` in the HOG code): the
/// rows are `channels` planes of `plane` floats each; every slice is cut to the columns first so that the
/// loops carry no bounds checks and vectorise, compiled for AVX-512, AVX2 and SSE4.1 and chosen at run
/// time. Colour: the channel of largest magnitude, ties to the first looked at. OpenCV 4.14's
/// SIMD path (columns below 4 * floor(width / 4), width `out.m0.len()`: the image's in the
/// reference path, the columns blocks use in the streaming one, the same boundary since cells
/// are a multiple of 4 wide) looks at blue, green,
/// red; its scalar tail at red, green, blue. Our pixels are RGB.
#[multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
pub(crate) fn gradient_row_kernel(
    rows: [&[f32]; 3],
    channels: usize,
    plane: usize,
    angle_scale: f32,
    nbins: f32,
    out: GradientRow,
    columns: Range<usize>,
) {
    let row_len = out.m0.len();
    let (a, b) = (columns.start.min(row_len), columns.end.min(row_len));
    let mut out = GradientRow {
        m0: &mut out.m0[a..b],
        m1: &mut out.m1[a..b],
        b0: &mut out.b0[a..b],
        b1: &mut out.b1[a..b],
    };
    let w = b - a;
    if channels == 1 {
        let [l, r, u, d] = taps(rows, plane, a, w, 0);
        let (m0, m1, b0, b1) = (out.m0, &mut out.m1[..w], &mut out.b0[..w], &mut out.b1[..w]);
        for x in 0..w {
            let (a, b, h0, h1) = orientation(r[x] - l[x], d[x] - u[x], angle_scale, nbins);
            (m0[x], m1[x], b0[x], b1[x]) = (a, b, h0 as u8, h1 as u8);
        }
        return;
    }
    let planes = [0, 1, 2].map(|c| taps(rows, plane, a, w, c));
    // OpenCV's SIMD columns of the whole row, counted from `a`.
    let simd_cols = (row_len / 4 * 4).saturating_sub(a).min(w);
    let mut start = 0;
    #[cfg(target_arch = "x86_64")]
    {
        if avx512::available() {
            // SAFETY: the CPU has what the kernel needs (checked above); it reads and writes
            // only below `simd_cols / 16 * 16 <= w`, within every slice (all of length w).
            start = unsafe { avx512::gradients_rgb(planes, angle_scale, nbins, &mut out, 0, simd_cols) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present (checked above); the kernel reads and writes only below
            // `simd_cols / 8 * 8 <= w`, within every slice (all of length w).
            start = unsafe { avx2::gradients_rgb(planes, angle_scale, nbins, &mut out, start, simd_cols) };
        }
    }
    gradient_rgb_scalar(planes, angle_scale, nbins, out, start, simd_cols);
}

/// Every window's score, `w . descriptor + bias`, row-major (windows outside `row_columns`, when
/// given, keep what `scores` held: the HOG code's `UNSCORED`); compiled for AVX-512, AVX2 and
/// SSE4.1 and chosen once per level (the dot products inline into it).
#[multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
pub(crate) fn score_windows(
    hist: &[f32],
    svm: &[f32],
    shape: &ScoreShape,
    row_columns: Option<&[std::ops::Range<usize>]>,
    scores: &mut [f32],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if avx512::available() {
            // SAFETY: the CPU has what the kernel needs (checked above).
            unsafe { avx512::score_windows(hist, svm, shape, row_columns, scores) };
            return;
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: AVX2 and FMA are present (checked above).
            unsafe { avx2::score_windows_fma(hist, svm, shape, row_columns, scores) };
            return;
        }
    }
    let bias = svm[svm.len() - 1];
    let column = shape.column;
    for (r, line) in scores.chunks_exact_mut(shape.cols.max(1)).enumerate().take(shape.rows) {
        let kept = kept_columns(row_columns, r, shape.cols);
        for (c, score) in line.iter_mut().enumerate().take(kept.end).skip(kept.start) {
            let mut s = 0.0f32;
            let base = c * shape.step.0 + r * shape.step.1;
            for j in 0..shape.nbx {
                let start = base + j * shape.grid_column;
                s += dot(&hist[start..start + column], &svm[j * column..(j + 1) * column]);
            }
            *score = s + bias;
        }
    }
}
