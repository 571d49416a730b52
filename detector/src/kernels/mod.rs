//! The detector's numeric kernels, below the HOG code that calls them: one pixel's gradient and
//! the colour gradient of a row, and the SVM scores of a level's windows, each as portable code
//! and as AVX2 and AVX-512 intrinsics chosen at run time. Nothing here knows the HOG types.

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod dispatch;
mod gradient;
mod score;

pub(crate) use dispatch::{gradient_row_kernel, score_windows};
pub(crate) use gradient::GradientRow;
/// The portable pieces of the gradient kernel, for tests that compare against them.
#[cfg(test)]
pub(crate) use gradient::{gradient_rgb_scalar, taps};
pub(crate) use score::ScoreShape;
