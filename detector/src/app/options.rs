//! Options shared by the commands: the model and detectMultiScale's parameters.

use std::path::PathBuf;

use anyhow::Context;
use detector::hog::Hog;
use detector::model::HogModel;
use detector::multiscale::{MultiScaleParams, Nms, Overlap};

/// The model file and OpenCV's detectMultiScale parameters (OpenCV's defaults).
#[derive(Debug, Clone, clap::Args)]
pub struct DetectorOptions {
    /// An OpenCV HOG model (YAML or XML as `HOGDescriptor.save` writes it); default: OpenCV's
    /// default people model in ../shared/data/opencv/hog_default_people.yml.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Minimum SVM score of a window (OpenCV's hitThreshold).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub hit_threshold: f32,
    /// Pyramid scale step (OpenCV's scale).
    #[arg(long, default_value_t = 1.05)]
    pub scale: f64,
    /// Window stride in pixels, a multiple of the block stride (OpenCV's winStride).
    #[arg(long, default_value_t = 8)]
    pub win_stride: usize,
    /// groupRectangles' minimum neighbours (OpenCV's finalThreshold); 0 keeps every hit.
    #[arg(long, default_value_t = 2)]
    pub group_threshold: usize,
    /// Non-maximum suppression instead of groupRectangles: drop a box overlapping a stronger
    /// one by more than this (for dense crowds, where grouping merges or drops neighbours).
    #[arg(long, value_name = "OVERLAP")]
    pub nms: Option<f64>,
    /// How --nms measures overlap: `iou`, or `min-area` (intersection over the smaller box:
    /// drops the same person found at another scale, keeps neighbours side by side).
    #[arg(long, value_enum, default_value = "iou")]
    pub nms_overlap: NmsOverlap,
}

/// Overlap measure of --nms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum NmsOverlap {
    Iou,
    MinArea,
}

impl DetectorOptions {
    /// The model, loaded; errors name the file and line.
    pub fn hog(&self) -> anyhow::Result<Hog> {
        let path = self.model.clone().unwrap_or_else(default_model);
        let model = HogModel::load(&path).with_context(|| format!("loading the model {}", path.display()))?;
        anyhow::ensure!(
            model.svm_detector.len() == model.descriptor_len() + 1,
            "{}: the model has no SVM detector ({} values for a {}-long descriptor)",
            path.display(),
            model.svm_detector.len(),
            model.descriptor_len()
        );
        let stride = model.block_stride.0 as usize;
        anyhow::ensure!(
            self.win_stride > 0 && self.win_stride.is_multiple_of(stride),
            "--win-stride {} is not a multiple of the model's block stride {stride}",
            self.win_stride
        );
        Ok(Hog::new(model))
    }

    pub fn params(&self) -> MultiScaleParams {
        MultiScaleParams {
            hit_threshold: self.hit_threshold,
            win_stride: (self.win_stride, self.win_stride),
            scale0: self.scale,
            group_threshold: self.group_threshold,
            nms: self.nms.map(|threshold| Nms {
                threshold,
                overlap: match self.nms_overlap {
                    NmsOverlap::Iou => Overlap::Iou,
                    NmsOverlap::MinArea => Overlap::MinArea,
                },
            }),
            ..MultiScaleParams::default()
        }
    }
}

/// OpenCV's default people model in the shared data folder beside the repository (or
/// `$CROWDTRACK_SHARED/data`).
pub fn default_model() -> PathBuf {
    crowdtrack_shared::data_paths::shared_data("opencv/hog_default_people.yml")
}

/// A rayon pool of `threads` workers (0 = one per core).
pub fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the worker threads")
}
