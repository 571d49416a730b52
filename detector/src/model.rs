//! HOG models in OpenCV's persistence formats, as `cv::HOGDescriptor::save` writes them (YAML
//! or XML), so a model trained with OpenCV works here and ours work in OpenCV.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// HOG parameters and the linear SVM, with OpenCV's names and meanings.
#[derive(Clone, Debug, PartialEq)]
pub struct HogModel {
    /// Detection window (width, height) in pixels.
    pub win_size: (u32, u32),
    pub block_size: (u32, u32),
    pub block_stride: (u32, u32),
    pub cell_size: (u32, u32),
    pub nbins: u32,
    pub deriv_aperture: i32,
    /// Gaussian block window sigma; negative means OpenCV's default `(block w + h) / 8`.
    pub win_sigma: f64,
    /// 0 = L2-Hys (the only type OpenCV implements).
    pub histogram_norm_type: i32,
    pub l2_hys_threshold: f64,
    pub gamma_correction: bool,
    pub nlevels: u32,
    pub signed_gradient: bool,
    /// SVM weights followed by the bias (`descriptor_len() + 1` values), or empty.
    pub svm_detector: Vec<f32>,
}

/// OpenCV's default people detector (Dalal-Triggs HOG and linear SVM, trained on INRIA Person),
/// as `HOGDescriptor.save` writes it: the detector's default model, built in so that it works
/// from any folder.
pub const DEFAULT_PEOPLE_MODEL: &str = include_str!("../../data/opencv/hog_default_people.yml");

/// How errors and reports name [`DEFAULT_PEOPLE_MODEL`].
pub const DEFAULT_PEOPLE_MODEL_NAME: &str = "built-in data/opencv/hog_default_people.yml";

/// Why a model file could not be used; names the file and, where it applies, the line.
#[derive(Debug, Error)]
pub enum ModelError {
    #[error("{path}: cannot read model{hint}", hint = crowdtrack_shared::data_paths::how_to_get(.path, .source))]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}:{line}: {message}")]
    Syntax {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{path}: missing `{key}`")]
    Missing { path: PathBuf, key: &'static str },
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

impl HogModel {
    /// Length of one window's descriptor: blocks per window x cells per block x bins.
    pub fn descriptor_len(&self) -> usize {
        let bx = (self.win_size.0 - self.block_size.0) / self.block_stride.0 + 1;
        let by = (self.win_size.1 - self.block_size.1) / self.block_stride.1 + 1;
        let cells = (self.block_size.0 / self.cell_size.0) * (self.block_size.1 / self.cell_size.1);
        (bx * by * cells * self.nbins) as usize
    }

    /// The Gaussian window sigma OpenCV uses (`getWinSigma`).
    pub fn effective_win_sigma(&self) -> f64 {
        if self.win_sigma >= 0.0 {
            self.win_sigma
        } else {
            (self.block_size.0 + self.block_size.1) as f64 / 8.0
        }
    }

    /// Reads a model written by `HOGDescriptor::save` (YAML or XML, by content).
    pub fn load(path: impl AsRef<Path>) -> Result<HogModel, ModelError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.into(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses a model held in memory (YAML or XML, by content); `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<HogModel, ModelError> {
        if text.trim_start().starts_with('<') {
            Self::parse_xml(text, path)
        } else {
            Self::parse_yaml(text, path)
        }
    }

    /// OpenCV's default people detector, built into the binary (`data/opencv/hog_default_people.yml`).
    pub fn default_people() -> HogModel {
        Self::parse_yaml(DEFAULT_PEOPLE_MODEL, Path::new(DEFAULT_PEOPLE_MODEL_NAME))
            .expect("the built-in people model parses (tested)")
    }

    /// Parses OpenCV's YAML persistence (`%YAML:1.0`, one top-level map of scalars and `[ ]`
    /// lists that may span lines).
    pub fn parse_yaml(text: &str, path: &Path) -> Result<HogModel, ModelError> {
        let mut fields: Vec<(String, String, usize)> = Vec::new();
        let mut open: Option<(String, String, usize)> = None;
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = raw.trim();
            if let Some((key, mut value, start)) = open.take() {
                value.push(' ');
                value.push_str(line);
                if line.contains(']') {
                    fields.push((key, value, start))
                } else {
                    open = Some((key, value, start))
                }
                continue;
            }
            if line.is_empty() || line.starts_with('%') || line == "---" || line.starts_with('#') {
                continue;
            }
            let Some((key, value)) = line.split_once(':') else {
                return Err(ModelError::Syntax {
                    path: path.into(),
                    line: line_no,
                    message: format!("expected `key: value`, found `{line}`"),
                });
            };
            let (key, value) = (key.trim().to_string(), value.trim().to_string());
            if value.starts_with('[') && !value.contains(']') {
                open = Some((key, value, line_no));
            } else {
                fields.push((key, value, line_no));
            }
        }
        if let Some((key, _, start)) = open {
            return Err(ModelError::Syntax {
                path: path.into(),
                line: start,
                message: format!("list `{key}` is never closed"),
            });
        }
        Self::from_fields(
            fields
                .into_iter()
                .map(|(k, v, l)| (k, v.trim_start_matches('[').trim_end_matches(']').replace(',', " "), l)),
            path,
        )
    }

    /// Parses OpenCV's XML persistence (`<opencv_storage><name type_id=...>` with one element
    /// per field, lists as whitespace-separated numbers).
    pub fn parse_xml(text: &str, path: &Path) -> Result<HogModel, ModelError> {
        let doc = roxmltree::Document::parse(text).map_err(|e| ModelError::Syntax {
            path: path.into(),
            line: e.pos().row as usize,
            message: e.to_string(),
        })?;
        let storage = doc.root_element();
        let model = storage
            .children()
            .find(|n| n.is_element())
            .ok_or_else(|| ModelError::Invalid {
                path: path.into(),
                message: "no model element inside <opencv_storage>".into(),
            })?;
        let fields = model.children().filter(|n| n.is_element()).map(|n| {
            let line = doc.text_pos_at(n.range().start).row as usize;
            (
                n.tag_name().name().to_string(),
                n.text().unwrap_or("").to_string(),
                line,
            )
        });
        Self::from_fields(fields, path)
    }

    fn from_fields(fields: impl Iterator<Item = (String, String, usize)>, path: &Path) -> Result<HogModel, ModelError> {
        let mut m = HogModel::default();
        let (mut seen_win, mut seen_block) = (false, false);
        for (key, value, line) in fields {
            let bad = |what: &str| {
                // A long value (the SVM's thousands of weights) is cut to its start.
                let found: String = value.trim().chars().take(60).collect();
                let more = if value.trim().chars().count() > 60 { "..." } else { "" };
                ModelError::Syntax {
                    path: path.into(),
                    line,
                    message: format!("`{key}`: {what}, found `{found}{more}`"),
                }
            };
            let nums = || -> Vec<&str> { value.split_whitespace().collect() };
            let pair = || -> Result<(u32, u32), ModelError> {
                match nums()[..] {
                    [a, b] => Ok((
                        a.parse().map_err(|_| bad("expected two positive integers"))?,
                        b.parse().map_err(|_| bad("expected two positive integers"))?,
                    )),
                    _ => Err(bad("expected two positive integers")),
                }
            };
            let float =
                || -> Result<f64, ModelError> { value.trim().parse::<f64>().map_err(|_| bad("expected a number")) };
            let int =
                || -> Result<i64, ModelError> { value.trim().parse::<i64>().map_err(|_| bad("expected an integer")) };
            match key.as_str() {
                "winSize" => {
                    m.win_size = pair()?;
                    seen_win = true;
                }
                "blockSize" => {
                    m.block_size = pair()?;
                    seen_block = true;
                }
                "blockStride" => m.block_stride = pair()?,
                "cellSize" => m.cell_size = pair()?,
                "nbins" => m.nbins = int()?.try_into().map_err(|_| bad("expected a positive integer"))?,
                "derivAperture" => m.deriv_aperture = int()? as i32,
                "winSigma" => m.win_sigma = float()?,
                "histogramNormType" => m.histogram_norm_type = int()? as i32,
                "L2HysThreshold" => m.l2_hys_threshold = float()?,
                "gammaCorrection" => m.gamma_correction = int()? != 0,
                "nlevels" => m.nlevels = int()?.try_into().map_err(|_| bad("expected a positive integer"))?,
                "signedGradient" => m.signed_gradient = int()? != 0,
                "SVMDetector" => {
                    m.svm_detector = nums()
                        .iter()
                        .map(|s| s.parse::<f32>())
                        .collect::<Result<_, _>>()
                        .map_err(|_| {
                            let first = nums()
                                .into_iter()
                                .find(|v| v.parse::<f32>().is_err())
                                .unwrap_or_default();
                            bad(&format!("expected numbers (`{first}` is not one)"))
                        })?;
                }
                k if k.starts_with("opencv_") || k == "opencv_storage" => {}
                // The model's own name line (`any_name: !!opencv-object-detector-hog`).
                _ if value.is_empty() || value.starts_with("!!opencv-object-detector-hog") => {}
                _ => {
                    return Err(ModelError::Syntax {
                        path: path.into(),
                        line,
                        message: format!("unknown field `{key}`"),
                    });
                }
            }
        }
        if !seen_win {
            return Err(ModelError::Missing {
                path: path.into(),
                key: "winSize",
            });
        }
        if !seen_block {
            return Err(ModelError::Missing {
                path: path.into(),
                key: "blockSize",
            });
        }
        m.validate(path)?;
        Ok(m)
    }

    fn validate(&self, path: &Path) -> Result<(), ModelError> {
        let invalid = |message: String| ModelError::Invalid {
            path: path.into(),
            message,
        };
        let positive = |(a, b): (u32, u32)| a > 0 && b > 0;
        if ![self.win_size, self.block_size, self.block_stride, self.cell_size]
            .into_iter()
            .all(positive)
            || self.nbins == 0
        {
            return Err(invalid("sizes and nbins must be positive".into()));
        }
        if self.block_size.0 > self.win_size.0 || self.block_size.1 > self.win_size.1 {
            return Err(invalid(format!(
                "blockSize {:?} is larger than winSize {:?}",
                self.block_size, self.win_size
            )));
        }
        if !self.block_size.0.is_multiple_of(self.cell_size.0) || !self.block_size.1.is_multiple_of(self.cell_size.1) {
            return Err(invalid(format!(
                "blockSize {:?} is not a multiple of cellSize {:?}",
                self.block_size, self.cell_size
            )));
        }
        if !(self.win_size.0 - self.block_size.0).is_multiple_of(self.block_stride.0)
            || !(self.win_size.1 - self.block_size.1).is_multiple_of(self.block_stride.1)
        {
            return Err(invalid(format!(
                "blocks with stride {:?} do not tile winSize {:?}",
                self.block_stride, self.win_size
            )));
        }
        if let Some(i) = self.svm_detector.iter().position(|w| !w.is_finite()) {
            return Err(invalid(format!(
                "SVMDetector value {i} is {} (every weight and the bias must be numbers)",
                self.svm_detector[i]
            )));
        }
        if !self.svm_detector.is_empty() && self.svm_detector.len() != self.descriptor_len() + 1 {
            return Err(invalid(format!(
                "SVMDetector has {} values, expected {} weights + 1 bias",
                self.svm_detector.len(),
                self.descriptor_len()
            )));
        }
        Ok(())
    }

    /// The model in OpenCV's YAML persistence, as `HOGDescriptor::save("x.yml")` writes it.
    pub fn to_yaml(&self, name: &str) -> String {
        let mut s = format!("%YAML:1.0\n---\n{name}: !!opencv-object-detector-hog\n");
        let _ = writeln!(s, "   winSize: [ {}, {} ]", self.win_size.0, self.win_size.1);
        let _ = writeln!(s, "   blockSize: [ {}, {} ]", self.block_size.0, self.block_size.1);
        let _ = writeln!(
            s,
            "   blockStride: [ {}, {} ]",
            self.block_stride.0, self.block_stride.1
        );
        let _ = writeln!(s, "   cellSize: [ {}, {} ]", self.cell_size.0, self.cell_size.1);
        let _ = writeln!(s, "   nbins: {}", self.nbins);
        let _ = writeln!(s, "   derivAperture: {}", self.deriv_aperture);
        let _ = writeln!(s, "   winSigma: {:?}", self.win_sigma);
        let _ = writeln!(s, "   histogramNormType: {}", self.histogram_norm_type);
        let _ = writeln!(s, "   L2HysThreshold: {:?}", self.l2_hys_threshold);
        let _ = writeln!(s, "   gammaCorrection: {}", self.gamma_correction as i32);
        let _ = writeln!(s, "   nlevels: {}", self.nlevels);
        let _ = writeln!(s, "   signedGradient: {}", self.signed_gradient as i32);
        if !self.svm_detector.is_empty() {
            s.push_str("   SVMDetector: [");
            for (i, v) in self.svm_detector.iter().enumerate() {
                if i % 6 == 0 && i > 0 {
                    s.push_str("\n      ");
                }
                let _ = write!(s, " {v:?}{}", if i + 1 < self.svm_detector.len() { "," } else { "" });
            }
            s.push_str(" ]\n");
        }
        s
    }
}

impl Default for HogModel {
    /// OpenCV's `HOGDescriptor()` defaults: the people detector's geometry, no SVM.
    fn default() -> Self {
        HogModel {
            win_size: (64, 128),
            block_size: (16, 16),
            block_stride: (8, 8),
            cell_size: (8, 8),
            nbins: 9,
            deriv_aperture: 1,
            win_sigma: -1.0,
            histogram_norm_type: 0,
            l2_hys_threshold: 0.2,
            gamma_correction: true,
            nlevels: 64,
            signed_gradient: false,
            svm_detector: Vec::new(),
        }
    }
}

#[cfg(test)]
mod built_in_model {
    use super::*;

    #[test]
    fn the_built_in_people_model_is_opencvs_default() {
        let m = HogModel::default_people();
        assert_eq!(
            (m.win_size, m.block_size, m.block_stride, m.cell_size),
            ((64, 128), (16, 16), (8, 8), (8, 8))
        );
        assert_eq!(m.nbins, 9);
        assert_eq!(m.svm_detector.len(), m.descriptor_len() + 1);
        assert_eq!(m.descriptor_len(), 3780);
    }
}
