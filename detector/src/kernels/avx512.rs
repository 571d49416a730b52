//! AVX-512 versions of the detector's two hand-vectorised kernels, window scores and colour
//! gradients. Each lane does the same IEEE operations in the same order as the AVX2 kernels
//! in [`super::avx2`], so the results are identical bit for bit; they are chosen at run time when
//! the CPU has AVX-512 (F, DQ, BW and VL).

use std::arch::x86_64::*;
use std::ops::Range;

use super::gradient::{ATAN_POLY, GradientRow};
use super::score::{ScoreShape, kept_columns};

/// Whether this CPU runs the kernels of this module.
pub(crate) fn available() -> bool {
    is_x86_feature_detected!("avx2")
        && is_x86_feature_detected!("avx512f")
        && is_x86_feature_detected!("avx512dq")
        && is_x86_feature_detected!("avx512bw")
        && is_x86_feature_detected!("avx512vl")
        && is_x86_feature_detected!("fma")
}

/// Windows scored together: they share each load of the SVM's weights.
const BATCH: usize = 4;

/// `dispatch::score_windows` with one 16-lane accumulator per window. Lane i < 8 sums what the AVX2
/// kernel's first accumulator sums in its lane i, lane 8 + i what its second one does, and the
/// two halves are added and summed in the same order, so each score is the AVX2 kernel's. Four
/// windows of a row are scored at once, sharing the loads of the weights.
///
/// # Safety
/// The CPU must have the features [`available`] checks.
#[target_feature(enable = "avx512f,avx512dq,avx512bw,avx512vl,avx2,fma")]
pub(crate) unsafe fn score_windows(
    hist: &[f32],
    svm: &[f32],
    shape: &ScoreShape,
    row_columns: Option<&[Range<usize>]>,
    scores: &mut [f32],
) {
    let bias = svm[svm.len() - 1];
    let column = shape.column;
    let body = column / 16 * 16;
    for (r, line) in scores.chunks_exact_mut(shape.cols.max(1)).enumerate().take(shape.rows) {
        let kept = kept_columns(row_columns, r, shape.cols);
        let mut c = kept.start;
        while c < kept.end {
            let n = BATCH.min(kept.end - c);
            let bases: [usize; BATCH] = std::array::from_fn(|i| (c + i.min(n - 1)) * shape.step.0 + r * shape.step.1);
            let mut acc = [_mm512_setzero_ps(); BATCH];
            let mut tail = [0.0f32; BATCH];
            for j in 0..shape.nbx {
                let b = &svm[j * column..(j + 1) * column];
                let a: [&[f32]; BATCH] = std::array::from_fn(|i| {
                    let start = bases[i] + j * shape.grid_column;
                    &hist[start..start + column]
                });
                let mut k = 0;
                while k < body {
                    // SAFETY: k + 16 <= body <= column, the length of b and of every a[i].
                    unsafe {
                        let w = _mm512_loadu_ps(b.as_ptr().add(k));
                        for i in 0..BATCH {
                            acc[i] = _mm512_fmadd_ps(_mm512_loadu_ps(a[i].as_ptr().add(k)), w, acc[i]);
                        }
                    }
                    k += 16;
                }
                for i in 0..n {
                    tail[i] += a[i][body..].iter().zip(&b[body..]).map(|(x, y)| x * y).sum::<f32>();
                }
            }
            for i in 0..n {
                let halves = _mm256_add_ps(_mm512_castps512_ps256(acc[i]), _mm512_extractf32x8_ps::<1>(acc[i]));
                let mut lanes = [0.0f32; 8];
                // SAFETY: lanes holds 8 floats.
                unsafe { _mm256_storeu_ps(lanes.as_mut_ptr(), halves) };
                line[c + i] = lanes.iter().sum::<f32>() + tail[i] + bias;
            }
            c += n;
        }
    }
}

/// The AVX2 kernel `avx2::gradients_rgb` 16 pixels at a time: pixels `start..` in steps of
/// 16 while below `simd_cols` (at most the slices' length); returns the first pixel not done.
///
/// # Safety
/// The CPU must have the features [`available`] checks.
#[target_feature(enable = "avx512f,avx512dq,avx512bw,avx512vl,avx2,fma")]
pub(crate) unsafe fn gradients_rgb(
    planes: [[&[f32]; 4]; 3],
    angle_scale: f32,
    nbins: f32,
    out: &mut GradientRow,
    start: usize,
    simd_cols: usize,
) -> usize {
    let (m0, m1, b0, b1) = (&mut *out.m0, &mut *out.m1, &mut *out.b0, &mut *out.b1);
    let [p1, p3, p5, p7] = ATAN_POLY.map(|p| _mm512_set1_ps(p));
    let eps = _mm512_set1_ps(f64::EPSILON as f32);
    let deg2rad = _mm512_set1_ps((std::f64::consts::PI / 180.0) as f32);
    let scale = _mm512_set1_ps(angle_scale);
    let (half, one, zero) = (_mm512_set1_ps(0.5), _mm512_set1_ps(1.0), _mm512_setzero_ps());
    let (d90, d180, d360) = (_mm512_set1_ps(90.0), _mm512_set1_ps(180.0), _mm512_set1_ps(360.0));
    let nb = _mm512_set1_ps(nbins);
    let limit = simd_cols.min(m0.len());
    let end = start + limit.saturating_sub(start) / 16 * 16;
    let mut x = start;
    while x < end {
        // SAFETY (all loads and stores): x + 16 <= end <= the length of every slice.
        unsafe {
            let grad = |p: [&[f32]; 4]| {
                let ld = |s: &[f32]| _mm512_loadu_ps(s.as_ptr().add(x));
                let dx = _mm512_sub_ps(ld(p[1]), ld(p[0]));
                let dy = _mm512_sub_ps(ld(p[3]), ld(p[2]));
                let mag = _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy));
                (dx, dy, mag)
            };
            let (red, green, blue) = (grad(planes[0]), grad(planes[1]), grad(planes[2]));
            let pick = |a: (__m512, __m512, __m512), b: (__m512, __m512, __m512)| {
                let better = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a.2, b.2);
                (
                    _mm512_mask_blend_ps(better, a.0, b.0),
                    _mm512_mask_blend_ps(better, a.1, b.1),
                    _mm512_mask_blend_ps(better, a.2, b.2),
                )
            };
            let (dx, dy, sq) = pick(pick(blue, green), red);
            let mag = _mm512_sqrt_ps(sq);
            let (ax, ay) = (_mm512_abs_ps(dx), _mm512_abs_ps(dy));
            let c = _mm512_div_ps(_mm512_min_ps(ax, ay), _mm512_add_ps(_mm512_max_ps(ax, ay), eps));
            let c2 = _mm512_mul_ps(c, c);
            let mut a = _mm512_add_ps(_mm512_mul_ps(p7, c2), p5);
            a = _mm512_add_ps(_mm512_mul_ps(a, c2), p3);
            a = _mm512_add_ps(_mm512_mul_ps(a, c2), p1);
            a = _mm512_mul_ps(a, c);
            a = _mm512_mask_blend_ps(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(ax, ay), a, _mm512_sub_ps(d90, a));
            a = _mm512_mask_blend_ps(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(dx, zero), a, _mm512_sub_ps(d180, a));
            a = _mm512_mask_blend_ps(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(dy, zero), a, _mm512_sub_ps(d360, a));
            let angle = _mm512_sub_ps(_mm512_mul_ps(_mm512_mul_ps(a, deg2rad), scale), half);
            let hidx = _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(angle);
            let frac = _mm512_sub_ps(angle, hidx);
            let below = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(hidx, zero);
            let above = _mm512_cmp_ps_mask::<_CMP_GE_OQ>(hidx, nb);
            let mut h0 = _mm512_mask_blend_ps(above, hidx, _mm512_sub_ps(hidx, nb));
            h0 = _mm512_mask_blend_ps(below, h0, _mm512_add_ps(hidx, nb));
            let next = _mm512_add_ps(h0, one);
            let h1 = _mm512_mask_blend_ps(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(next, nb), zero, next);
            _mm512_storeu_ps(m0.as_mut_ptr().add(x), _mm512_mul_ps(mag, _mm512_sub_ps(one, frac)));
            _mm512_storeu_ps(m1.as_mut_ptr().add(x), _mm512_mul_ps(mag, frac));
            // Bins 0..nbins fit a byte: truncate each 32-bit lane to its low byte.
            _mm_storeu_si128(
                b0.as_mut_ptr().add(x).cast(),
                _mm512_cvtepi32_epi8(_mm512_cvttps_epi32(h0)),
            );
            _mm_storeu_si128(
                b1.as_mut_ptr().add(x).cast(),
                _mm512_cvtepi32_epi8(_mm512_cvttps_epi32(h1)),
            );
        }
        x += 16;
    }
    end
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::avx2;

    /// A small deterministic generator of test values.
    fn values(seed: u32, n: usize, levels: u32) -> Vec<f32> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
                ((state >> 16) % levels) as f32 / 7.0 - 1.5
            })
            .collect()
    }

    #[test]
    fn window_scores_equal_the_avx2_kernel_to_the_bit() {
        if !available() {
            eprintln!("no AVX-512 on this CPU: nothing to compare");
            return;
        }
        // OpenCV's people geometry: 7 x 15 blocks of 36 per window (a column of 540 floats:
        // 33 steps of 16 and a tail of 12), windows one block apart; 11 columns of windows.
        let (nbx, nby, block) = (7, 15, 36);
        let (grid_cols, grid_rows) = (nbx + 10, nby + 2);
        let hist = values(7, grid_cols * grid_rows * block, 1000);
        let svm = values(11, nbx * nby * block + 1, 977);
        let shape = ScoreShape {
            cols: 11,
            rows: 3,
            nbx,
            column: nby * block,
            step: (grid_rows * block, block),
            grid_column: grid_rows * block,
        };
        // Rows of batches of 4, 4 and 3 windows, then of 2, then of 1; and with a row empty.
        let (some, empty) = ([0..11, 2..4, 5..6], [0..11, 2..4, 5..5]);
        for row_columns in [None, Some(&some[..]), Some(&empty[..])] {
            // Windows a row does not keep must keep what they held.
            let (mut ours, mut theirs) = (vec![f32::NAN; 33], vec![f32::NAN; 33]);
            // SAFETY: available() above; AVX-512 implies AVX2 and FMA was checked with it.
            unsafe {
                score_windows(&hist, &svm, &shape, row_columns, &mut ours);
                avx2::score_windows_fma(&hist, &svm, &shape, row_columns, &mut theirs);
            }
            assert_eq!(
                ours.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                theirs.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                "{row_columns:?}"
            );
            let scored = ours.iter().filter(|v| v.is_finite()).count();
            assert_eq!(
                scored,
                row_columns.map_or(33, |r| r.iter().map(|c| c.len()).sum()),
                "{row_columns:?}"
            );
        }
    }

    #[test]
    fn gradients_equal_the_avx2_kernel_to_the_bit() {
        if !available() {
            eprintln!("no AVX-512 on this CPU: nothing to compare");
            return;
        }
        let w = 70;
        // Few levels, so that ties between channels and zero gradients are common.
        let planes: Vec<Vec<f32>> = (0..12).map(|k| values(100 + k, w, 6)).collect();
        let taps = |c: usize| [0, 1, 2, 3].map(|t| planes[4 * c + t].as_slice());
        let run = |wide: bool, start: usize| {
            let (mut m0, mut m1, mut b0, mut b1) = (vec![0.0; w], vec![0.0; w], vec![0u8; w], vec![0u8; w]);
            let mut out = GradientRow {
                m0: &mut m0,
                m1: &mut m1,
                b0: &mut b0,
                b1: &mut b1,
            };
            let angle_scale = (9.0 / std::f64::consts::PI) as f32;
            // SAFETY: available() above.
            let done = unsafe {
                let from = if wide {
                    gradients_rgb([0, 1, 2].map(taps), angle_scale, 9.0, &mut out, start, 68)
                } else {
                    start
                };
                avx2::gradients_rgb([0, 1, 2].map(taps), angle_scale, 9.0, &mut out, from, 68)
            };
            (done, m0, m1, b0, b1)
        };
        for start in [0, 8, 16] {
            let (ours, theirs) = (run(true, start), run(false, start));
            assert_eq!(ours.0, 64, "both stop at the last multiple of 8 below 68");
            assert_eq!(ours, theirs, "from pixel {start}");
        }
    }
}
