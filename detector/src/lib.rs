//! detector: a HOG people detector (Dalal-Triggs descriptor, linear SVM) compatible with
//! OpenCV's `HOGDescriptor`. [`model`] reads and writes OpenCV's model files.

#[cfg(target_arch = "x86_64")]
mod avx512;
pub mod confidence;
pub mod dense;
pub mod hog;
pub mod model;
pub mod multiscale;
pub mod plan;
pub mod resize;
pub mod svm;
pub mod windows;
