//! The HOG descriptor exactly as OpenCV's `HOGDescriptor::compute` computes it (Dalal-Triggs):
//! gamma correction by square root, [-1, 0, 1] gradients with reflect-101 borders, the colour
//! channel of largest gradient, OpenCV's fast arctangent, unsigned orientation split between
//! the two nearest of `nbins` bins, a Gaussian block window, bilinear spreading over the cells
//! of a block, and L2-Hys normalisation. Layouts follow OpenCV: cells and blocks column-major.

use std::ops::Range;

use multiversion::multiversion;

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
    pub(crate) model: HogModel,
    /// Block pixels: `count1` touching one cell, then two, then four (OpenCV's order).
    pix: Vec<PixData>,
    counts: [usize; 3],
    block_hist_len: usize,
    /// Block offsets within a window and their histogram offsets, column-major.
    blocks: Vec<(usize, usize, usize)>,
}

/// The coefficients of OpenCV's `atan_f32` polynomial (c, c^3, c^5, c^7), in degrees.
pub(crate) const ATAN_POLY: [f32; 4] = {
    const RAD2DEG: f32 = (180.0 / std::f64::consts::PI) as f32;
    [
        0.999_787_841_279_480_7_f64 as f32 * RAD2DEG,
        -0.325_808_397_464_097_5_f64 as f32 * RAD2DEG,
        0.155_578_651_846_328_1_f64 as f32 * RAD2DEG,
        -0.044_326_555_547_921_28_f64 as f32 * RAD2DEG,
    ]
};

/// OpenCV's `atan_f32` (the polynomial behind `fastAtan2`/`cartToPolar`), in degrees [0, 360).
#[inline(always)]
fn fast_atan_deg(y: f32, x: f32) -> f32 {
    let [p1, p3, p5, p7] = ATAN_POLY;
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

/// One pixel's gradient from its [-1, 0, 1] differences: magnitude split over two bins, and the
/// two bins (as floats; exact small integers).
#[inline(always)]
fn orientation(dx: f32, dy: f32, angle_scale: f32, nbins: f32) -> (f32, f32, f32, f32) {
    let deg2rad = (std::f64::consts::PI / 180.0) as f32;
    let mag = (dx * dx + dy * dy).sqrt();
    let mut angle = fast_atan_deg(dy, dx) * deg2rad * angle_scale - 0.5;
    let hidx = angle.floor();
    angle -= hidx;
    let h0 = if hidx < 0.0 {
        hidx + nbins
    } else if hidx >= nbins {
        hidx - nbins
    } else {
        hidx
    };
    let h1 = if h0 + 1.0 < nbins { h0 + 1.0 } else { 0.0 };
    (mag * (1.0 - angle), mag * angle, h0, h1)
}

/// One row of gradients, planar: magnitude shares and bins per pixel.
pub(crate) struct GradientRow<'a> {
    pub m0: &'a mut [f32],
    pub m1: &'a mut [f32],
    pub b0: &'a mut [u8],
    pub b1: &'a mut [u8],
}

/// The gradient of columns `columns` of one row (see [`Hog::gradient_row`]): the rows are
/// `channels` planes of `plane` floats each; every slice is cut to the columns first so that the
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
fn gradient_row_kernel(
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
        if crate::avx512::available() {
            // SAFETY: the CPU has what the kernel needs (checked above); it reads and writes
            // only below `simd_cols / 16 * 16 <= w`, within every slice (all of length w).
            start = unsafe { crate::avx512::gradients_rgb(planes, angle_scale, nbins, &mut out, 0, simd_cols) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present (checked above); the kernel reads and writes only below
            // `simd_cols / 8 * 8 <= w`, within every slice (all of length w).
            start = unsafe { avx2::gradients_rgb(planes, angle_scale, nbins, &mut out, start, simd_cols) };
        }
    }
    gradient_rgb_scalar(planes, angle_scale, nbins, out, start, simd_cols);
}

/// Left, right, up and down neighbours of channel `c` for pixels `a..a + w` of a row, each cut
/// to length `w` so that loops over them carry no bounds checks.
fn taps(rows: [&[f32]; 3], plane: usize, a: usize, w: usize, c: usize) -> [&[f32]; 4] {
    let [p, q, r] = rows.map(|s| &s[c * plane + a..]);
    [&q[..w], &q[2..w + 2], &p[1..w + 1], &r[1..w + 1]]
}

/// The colour gradient of pixels `start..` of a row from each channel's [`taps`], one at a time
/// (the reference for the vector kernel, and the tail it leaves); pixels below `simd_cols` look
/// at the channels in OpenCV's SIMD order.
#[inline(always)]
fn gradient_rgb_scalar(
    planes: [[&[f32]; 4]; 3],
    angle_scale: f32,
    nbins: f32,
    out: GradientRow,
    start: usize,
    simd_cols: usize,
) {
    let w = out.m0.len();
    let (m0, m1, b0, b1) = (out.m0, &mut out.m1[..w], &mut out.b0[..w], &mut out.b1[..w]);
    let [[l0, r0, u0, d0], [l1, r1, u1, d1], [l2, r2, u2, d2]] = planes;
    #[inline(always)]
    fn take(better: bool, a: (f32, f32, f32), b: (f32, f32, f32)) -> (f32, f32, f32) {
        (
            if better { b.0 } else { a.0 },
            if better { b.1 } else { a.1 },
            if better { b.2 } else { a.2 },
        )
    }
    for x in start..w {
        let g = |l: &[f32], r: &[f32], u: &[f32], d: &[f32]| {
            let (dx, dy) = (r[x] - l[x], d[x] - u[x]);
            (dx, dy, dx * dx + dy * dy)
        };
        let (red, green, blue) = (g(l0, r0, u0, d0), g(l1, r1, u1, d1), g(l2, r2, u2, d2));
        let (first, last) = if x < simd_cols { (blue, red) } else { (red, blue) };
        let best = take(first.2 < green.2, first, green);
        let best = take(best.2 < last.2, best, last);
        let (a, b, h0, h1) = orientation(best.0, best.1, angle_scale, nbins);
        (m0[x], m1[x], b0[x], b1[x]) = (a, b, h0 as u8, h1 as u8);
    }
}

/// The colour gradient kernel with AVX2 intrinsics, 8 pixels at a time: the same IEEE operations
/// in the same order as the scalar code (no fused multiply-adds), so the results are identical.
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use std::arch::x86_64::*;

    /// [`super::score_windows`] with fused multiply-adds, 16 floats per step in two
    /// accumulators (OpenCV's own SIMD dot products use FMA where the CPU has it).
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn score_windows_fma(
        hist: &[f32],
        svm: &[f32],
        shape: &super::ScoreShape,
        row_columns: Option<&[std::ops::Range<usize>]>,
        scores: &mut [f32],
    ) {
        let bias = svm[svm.len() - 1];
        let column = shape.column;
        let body = column / 16 * 16;
        for (r, line) in scores.chunks_exact_mut(shape.cols.max(1)).enumerate().take(shape.rows) {
            let kept = super::kept_columns(row_columns, r, shape.cols);
            for (c, score) in line.iter_mut().enumerate().take(kept.end).skip(kept.start) {
                let base = c * shape.step.0 + r * shape.step.1;
                let (mut acc0, mut acc1) = (_mm256_setzero_ps(), _mm256_setzero_ps());
                let mut tail = 0.0f32;
                for j in 0..shape.nbx {
                    let start = base + j * shape.grid_column;
                    let (a, b) = (&hist[start..start + column], &svm[j * column..(j + 1) * column]);
                    let mut k = 0;
                    while k < body {
                        // SAFETY: k + 16 <= body <= column, the length of a and b.
                        unsafe {
                            let (pa, pb) = (a.as_ptr().add(k), b.as_ptr().add(k));
                            acc0 = _mm256_fmadd_ps(_mm256_loadu_ps(pa), _mm256_loadu_ps(pb), acc0);
                            acc1 = _mm256_fmadd_ps(_mm256_loadu_ps(pa.add(8)), _mm256_loadu_ps(pb.add(8)), acc1);
                        }
                        k += 16;
                    }
                    tail += a[body..].iter().zip(&b[body..]).map(|(x, y)| x * y).sum::<f32>();
                }
                let mut lanes = [0.0f32; 8];
                // SAFETY: lanes holds 8 floats.
                unsafe { _mm256_storeu_ps(lanes.as_mut_ptr(), _mm256_add_ps(acc0, acc1)) };
                *score = lanes.iter().sum::<f32>() + tail + bias;
            }
        }
    }

    /// Gradients of pixels `start..` in steps of 8 while below `simd_cols` (blue-first channel
    /// order, OpenCV's SIMD columns; `simd_cols` at most the slices' length, `start` a multiple
    /// of 8); returns the first pixel not done.
    #[target_feature(enable = "avx2")]
    pub(crate) unsafe fn gradients_rgb(
        planes: [[&[f32]; 4]; 3],
        angle_scale: f32,
        nbins: f32,
        out: &mut super::GradientRow,
        start: usize,
        simd_cols: usize,
    ) -> usize {
        let (m0, m1, b0, b1) = (&mut *out.m0, &mut *out.m1, &mut *out.b0, &mut *out.b1);
        let [p1, p3, p5, p7] = super::ATAN_POLY.map(|p| _mm256_set1_ps(p));
        let eps = _mm256_set1_ps(f64::EPSILON as f32);
        let deg2rad = _mm256_set1_ps((std::f64::consts::PI / 180.0) as f32);
        let scale = _mm256_set1_ps(angle_scale);
        let (half, one, zero) = (_mm256_set1_ps(0.5), _mm256_set1_ps(1.0), _mm256_setzero_ps());
        let (d90, d180, d360) = (_mm256_set1_ps(90.0), _mm256_set1_ps(180.0), _mm256_set1_ps(360.0));
        let nb = _mm256_set1_ps(nbins);
        let sign = _mm256_set1_ps(-0.0);
        let end = start.max(simd_cols.min(m0.len()) / 8 * 8);
        let mut x = start;
        while x < end {
            // SAFETY (all loads and stores): x + 8 <= end <= the length of every slice.
            unsafe {
                let grad = |p: [&[f32]; 4]| {
                    let ld = |s: &[f32]| _mm256_loadu_ps(s.as_ptr().add(x));
                    let dx = _mm256_sub_ps(ld(p[1]), ld(p[0]));
                    let dy = _mm256_sub_ps(ld(p[3]), ld(p[2]));
                    let mag = _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy));
                    (dx, dy, mag)
                };
                let (red, green, blue) = (grad(planes[0]), grad(planes[1]), grad(planes[2]));
                let pick = |a: (__m256, __m256, __m256), b: (__m256, __m256, __m256)| {
                    let better = _mm256_cmp_ps::<_CMP_LT_OQ>(a.2, b.2);
                    (
                        _mm256_blendv_ps(a.0, b.0, better),
                        _mm256_blendv_ps(a.1, b.1, better),
                        _mm256_blendv_ps(a.2, b.2, better),
                    )
                };
                let (dx, dy, sq) = pick(pick(blue, green), red);
                let mag = _mm256_sqrt_ps(sq);
                let (ax, ay) = (_mm256_andnot_ps(sign, dx), _mm256_andnot_ps(sign, dy));
                let c = _mm256_div_ps(_mm256_min_ps(ax, ay), _mm256_add_ps(_mm256_max_ps(ax, ay), eps));
                let c2 = _mm256_mul_ps(c, c);
                let mut a = _mm256_add_ps(_mm256_mul_ps(p7, c2), p5);
                a = _mm256_add_ps(_mm256_mul_ps(a, c2), p3);
                a = _mm256_add_ps(_mm256_mul_ps(a, c2), p1);
                a = _mm256_mul_ps(a, c);
                a = _mm256_blendv_ps(a, _mm256_sub_ps(d90, a), _mm256_cmp_ps::<_CMP_LT_OQ>(ax, ay));
                a = _mm256_blendv_ps(a, _mm256_sub_ps(d180, a), _mm256_cmp_ps::<_CMP_LT_OQ>(dx, zero));
                a = _mm256_blendv_ps(a, _mm256_sub_ps(d360, a), _mm256_cmp_ps::<_CMP_LT_OQ>(dy, zero));
                let angle = _mm256_sub_ps(_mm256_mul_ps(_mm256_mul_ps(a, deg2rad), scale), half);
                let hidx = _mm256_floor_ps(angle);
                let frac = _mm256_sub_ps(angle, hidx);
                let below = _mm256_cmp_ps::<_CMP_LT_OQ>(hidx, zero);
                let above = _mm256_cmp_ps::<_CMP_GE_OQ>(hidx, nb);
                let mut h0 = _mm256_blendv_ps(hidx, _mm256_sub_ps(hidx, nb), above);
                h0 = _mm256_blendv_ps(h0, _mm256_add_ps(hidx, nb), below);
                let next = _mm256_add_ps(h0, one);
                let h1 = _mm256_blendv_ps(zero, next, _mm256_cmp_ps::<_CMP_LT_OQ>(next, nb));
                _mm256_storeu_ps(m0.as_mut_ptr().add(x), _mm256_mul_ps(mag, _mm256_sub_ps(one, frac)));
                _mm256_storeu_ps(m1.as_mut_ptr().add(x), _mm256_mul_ps(mag, frac));
                // Bins to bytes: per 128-bit lane, [h0 x4, h1 x4] as 16-bit, then as 8-bit.
                let words = _mm256_packs_epi32(_mm256_cvttps_epi32(h0), _mm256_cvttps_epi32(h1));
                let bytes = _mm256_packus_epi16(words, _mm256_setzero_si256());
                let put = |dst: &mut [u8], v: i32| dst.copy_from_slice(&v.to_le_bytes());
                put(&mut b0[x..x + 4], _mm256_extract_epi32::<0>(bytes));
                put(&mut b1[x..x + 4], _mm256_extract_epi32::<1>(bytes));
                put(&mut b0[x + 4..x + 8], _mm256_extract_epi32::<4>(bytes));
                put(&mut b1[x + 4..x + 8], _mm256_extract_epi32::<5>(bytes));
            }
            x += 8;
        }
        end
    }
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

/// Where a level's windows are in its block grid (see [`Hog::window_scores`]).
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

/// The score of a window the plan does not score: below every threshold.
pub const UNSCORED: f32 = f32::NEG_INFINITY;

/// Every window's score, `w . descriptor + bias`, row-major (windows outside `row_columns`, when
/// given, keep [`UNSCORED`]); compiled for AVX-512, AVX2 and SSE4.1 and chosen once per level (the dot
/// products inline into it).
#[multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512vl+avx512dq+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn score_windows(
    hist: &[f32],
    svm: &[f32],
    shape: &ScoreShape,
    row_columns: Option<&[std::ops::Range<usize>]>,
    scores: &mut [f32],
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::avx512::available() {
            // SAFETY: the CPU has what the kernel needs (checked above).
            unsafe { crate::avx512::score_windows(hist, svm, shape, row_columns, scores) };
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

    /// `HOGDescriptor::compute` of an image exactly the window's size (one window, no padding).
    pub fn compute(&self, img: &ImageView) -> Vec<f32> {
        let mut grads = Gradients::default();
        self.gradients(img, (0, 0), &mut grads);
        let mut out = vec![0.0; self.descriptor_len()];
        self.window(&grads, 0, 0, &mut out);
        out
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
