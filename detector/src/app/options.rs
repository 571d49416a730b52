//! Options shared by the commands: the model and detectMultiScale's parameters.

use std::path::PathBuf;

use anyhow::Context;
use detector::hog::Hog;
use detector::model::{DEFAULT_PEOPLE_MODEL, DEFAULT_PEOPLE_MODEL_NAME, HogModel};
use detector::multiscale::{MultiScaleParams, Nms, Overlap};
use detector::plan::{DetectionPlan, PlanParams};

/// The model file and OpenCV's detectMultiScale parameters (OpenCV's defaults).
#[derive(Debug, Clone, clap::Args)]
pub struct DetectorOptions {
    /// An OpenCV HOG model (YAML or XML as `HOGDescriptor.save` writes it); default: OpenCV's
    /// default people model, built in (data/opencv/hog_default_people.yml).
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

/// Calibration-aware detection: score only the windows that can hold a standing person.
#[derive(Debug, Clone, clap::Args)]
pub struct PlanOptions {
    /// The view's camera (Tsai XML): with it, each pyramid level scores only the rows of
    /// windows whose size matches a person standing there (docs/detector.md, the plan).
    #[arg(long, value_name = "XML")]
    pub calibration: Option<PathBuf>,
    /// Standing heights looked for, metres.
    #[arg(long, value_name = "MIN,MAX", value_delimiter = ',', default_values_t = [1.5, 2.0])]
    pub person_height: Vec<f64>,
    /// Only feet inside this ground rectangle (metres) are looked for.
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    pub area: Option<Vec<f64>>,
    /// How far off a window's scale a person may be and still be looked for (a factor; 1 =
    /// only the height range itself, the pyramid's 1.05 steps and `--person-height` give the
    /// tolerance; docs/detector.md has the figures behind the default).
    #[arg(long, default_value_t = 1.0)]
    pub plan_slack: f64,
}

impl PlanOptions {
    /// The plan for detection images of `width` x `height` (the frame upscaled by `upscale`),
    /// or `None` without --calibration.
    pub fn plan(
        &self,
        hog: &Hog,
        params: &MultiScaleParams,
        (width, height): (usize, usize),
        upscale: usize,
    ) -> anyhow::Result<Option<DetectionPlan>> {
        let Some(path) = &self.calibration else {
            return Ok(None);
        };
        let camera = crowdtrack_shared::geometry::TsaiCamera::from_xml_file(path)
            .with_context(|| format!("--calibration {}", path.display()))?;
        let [lo, hi] = match self.person_height[..] {
            [lo, hi] => [lo, hi],
            _ => anyhow::bail!("--person-height wants MIN,MAX (metres), got {:?}", self.person_height),
        };
        anyhow::ensure!(
            lo.is_finite() && hi.is_finite() && 0.3 <= lo && lo <= hi && hi <= 3.0,
            "--person-height {lo},{hi}: want 0.3 <= MIN <= MAX <= 3 metres"
        );
        anyhow::ensure!(
            self.plan_slack.is_finite() && (1.0..=4.0).contains(&self.plan_slack),
            "--plan-slack {}: want 1 to 4",
            self.plan_slack
        );
        let area = parse_area(self.area.as_deref())?;
        let p = PlanParams {
            person_height_m: [lo, hi],
            slack: self.plan_slack,
            area,
            upscale: upscale as f64,
            ..PlanParams::default()
        };
        Ok(Some(DetectionPlan::new(hog, &camera, width, height, params, &p)))
    }
}

/// The plan of the current detection image size, made on the first frame and again only when
/// a frame's size differs.
#[derive(Default)]
pub struct PlanCache {
    made: Option<((usize, usize), Option<DetectionPlan>)>,
}

impl PlanCache {
    /// The plan for detection images of `size` (`None` without --calibration), and whether it
    /// was made just now.
    pub fn for_size(
        &mut self,
        options: &PlanOptions,
        hog: &Hog,
        params: &MultiScaleParams,
        size: (usize, usize),
        upscale: usize,
    ) -> anyhow::Result<(Option<&DetectionPlan>, bool)> {
        let fresh = self.made.as_ref().is_none_or(|(s, _)| *s != size);
        if fresh {
            self.made = Some((size, options.plan(hog, params, size, upscale)?));
        }
        Ok((self.current(), fresh))
    }

    /// The plan made last.
    pub fn current(&self) -> Option<&DetectionPlan> {
        self.made.as_ref().and_then(|(_, p)| p.as_ref())
    }
}

/// Overlap measure of --nms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum NmsOverlap {
    Iou,
    MinArea,
}

impl DetectorOptions {
    /// The model, loaded (the built-in people model without --model); errors name the file
    /// and line.
    pub fn hog(&self) -> anyhow::Result<Hog> {
        let (model, path) = match &self.model {
            Some(path) => (
                HogModel::load(path).with_context(|| format!("loading the model --model {}", path.display()))?,
                path.display().to_string(),
            ),
            None => (HogModel::default_people(), DEFAULT_PEOPLE_MODEL_NAME.to_string()),
        };
        anyhow::ensure!(
            model.svm_detector.len() == model.descriptor_len() + 1,
            "{path}: the model has no SVM detector ({} values for a {}-long descriptor)",
            model.svm_detector.len(),
            model.descriptor_len()
        );
        anyhow::ensure!(
            self.scale.is_finite() && self.scale > 1.0 && self.scale <= 2.0,
            "--scale {}: the pyramid step must be in (1, 2]",
            self.scale
        );
        anyhow::ensure!(
            self.hit_threshold.is_finite(),
            "--hit-threshold {}: must be a number",
            self.hit_threshold
        );
        anyhow::ensure!(
            self.nms.is_none_or(|t| t.is_finite() && (0.0..=1.0).contains(&t)),
            "--nms {}: the overlap must be in [0, 1]",
            self.nms.unwrap_or_default()
        );
        let stride = model.block_stride.0 as usize;
        anyhow::ensure!(
            self.win_stride > 0 && self.win_stride.is_multiple_of(stride),
            "--win-stride {} is not a multiple of the model's block stride {stride}",
            self.win_stride
        );
        Ok(Hog::new(model))
    }

    /// The model's bytes as read (the built-in model's without --model), to key caches on.
    pub fn model_bytes(&self) -> anyhow::Result<Vec<u8>> {
        match &self.model {
            Some(path) => std::fs::read(path).with_context(|| format!("reading --model {}", path.display())),
            None => Ok(DEFAULT_PEOPLE_MODEL.as_bytes().to_vec()),
        }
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

/// The ground rectangle of an `--area X0,Y0,X1,Y1` option (metres), checked.
pub fn parse_area(area: Option<&[f64]>) -> anyhow::Result<Option<[f64; 4]>> {
    match area {
        Some(a) if a.len() != 4 => anyhow::bail!("--area wants X0,Y0,X1,Y1 (metres), got {a:?}"),
        Some(a) => {
            anyhow::ensure!(
                a.iter().all(|v| v.is_finite()) && a[0] < a[2] && a[1] < a[3],
                "--area {a:?}: want X0 < X1 and Y0 < Y1"
            );
            Ok(Some([a[0], a[1], a[2], a[3]]))
        }
        None => Ok(None),
    }
}

/// A rayon pool of `threads` workers (0 = one per core).
pub fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the worker threads")
}
