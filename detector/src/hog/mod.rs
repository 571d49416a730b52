//! The HOG descriptor exactly as OpenCV's `HOGDescriptor::compute` computes it (Dalal-Triggs):
//! gamma correction by square root, [-1, 0, 1] gradients with reflect-101 borders, the colour
//! channel of largest gradient, OpenCV's fast arctangent, unsigned orientation split between
//! the two nearest of `nbins` bins, a Gaussian block window, bilinear spreading over the cells
//! of a block, and L2-Hys normalisation. Layouts follow OpenCV: cells and blocks column-major.
//!
//! `layout` holds the descriptor's geometry (the per-model tables and the block grid),
//! `features` computes gradients, block histograms and descriptors, and `scoring` applies the
//! SVM to a grid's windows. The SIMD kernels they use are in the `kernels` module, below them.

mod features;
mod layout;
mod scoring;

/// The reference block normalisation, for the streaming pass's tests.
#[cfg(test)]
pub(crate) use features::l2_hys;
pub(crate) use features::{GammaRows, reflect101};
pub use features::{Gradients, ImageView};
pub use layout::{BlockGrid, Hog};
pub use scoring::UNSCORED;
