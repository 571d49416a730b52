//! detector: a HOG people detector (Dalal-Triggs descriptor, linear SVM) compatible with
//! OpenCV's `HOGDescriptor`. [`model`] reads and writes OpenCV's model files.

pub mod confidence;
pub mod dense;
pub mod hog;
mod kernels;
pub mod model;
pub mod multiscale;
pub mod plan;
mod pyramid;
pub mod resize;
pub mod svm;
pub mod windows;
