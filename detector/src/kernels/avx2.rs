//! The colour gradient kernel with AVX2 intrinsics, 8 pixels at a time: the same IEEE operations
//! in the same order as the scalar code (no fused multiply-adds), so the results are identical.
//! Also the window scores with fused multiply-adds.

use std::arch::x86_64::*;

use super::gradient::{ATAN_POLY, GradientRow};
use super::score::{ScoreShape, kept_columns};

/// [`super::dispatch::score_windows`] with fused multiply-adds, 16 floats per step in two
/// accumulators (OpenCV's own SIMD dot products use FMA where the CPU has it).
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn score_windows_fma(
    hist: &[f32],
    svm: &[f32],
    shape: &ScoreShape,
    row_columns: Option<&[std::ops::Range<usize>]>,
    scores: &mut [f32],
) {
    let bias = svm[svm.len() - 1];
    let column = shape.column;
    let body = column / 16 * 16;
    for (r, line) in scores.chunks_exact_mut(shape.cols.max(1)).enumerate().take(shape.rows) {
        let kept = kept_columns(row_columns, r, shape.cols);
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
    out: &mut GradientRow,
    start: usize,
    simd_cols: usize,
) -> usize {
    let (m0, m1, b0, b1) = (&mut *out.m0, &mut *out.m1, &mut *out.b0, &mut *out.b1);
    let [p1, p3, p5, p7] = ATAN_POLY.map(|p| _mm256_set1_ps(p));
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
