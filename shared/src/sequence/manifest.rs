//! The sequence manifest (`sequence.toml`): which views a sequence has, where their frames,
//! calibrations and annotations are, its frame rate and range, and the pedestrian radius.
//!
//! ```toml
//! name = "PETS09-S2L1"
//! fps = 7.0
//! first_frame = 1            # MOTChallenge numbering
//! last_frame = 795
//! pedestrian_radius_m = 0.5  # optional, default 0.5
//! ground_truth = "ground_truth.csv"   # optional: frame,id,x,y (metres) or MOT15 CSV with metres
//! area = [-18.0, -16.0, 17.0, 21.0]   # optional: the ground tracked, [x0, y0, x1, y1] metres
//!
//! [[views]]
//! name = "View_001"
//! frames = "View_001/img"             # relative paths are relative to this file
//! pattern = "{frame:06}.jpg"          # file of frame N; {frame} or {frame:0W}
//! calibration = "View_001.xml"        # PETS 2009 Tsai XML
//! annotations = "View_001/gt.txt"     # optional: PETS XML or MOTChallenge CSV, image boxes
//!
//! [[views]]
//! name = "View_002"
//! video = "View_002.avi"              # instead of frames + pattern: a video file (MP4, AVI, ...)
//! calibration = "View_002.xml"        # decoded by ffmpeg; its first frame is frame 1
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

/// Default pedestrian radius on the ground plane, metres: with the seed paper's Eq. 15 a
/// match is allowed while the distance is under 2 r, which makes 0.5 m the usual 1 m gate.
pub const DEFAULT_PEDESTRIAN_RADIUS_M: f64 = 0.5;

/// The most frames a sequence may have.
pub const MAX_FRAMES: u32 = 10_000_000;
/// The most views a sequence may have (stream views are 16-bit; reports list every one).
pub const MAX_VIEWS: usize = 256;

/// Why a manifest could not be used; names the file and, for syntax and type errors, the
/// line and field.
#[derive(Debug, Error)]
pub enum ManifestError {
    #[error("{path}: cannot read manifest{hint}", hint = crate::data_paths::how_to_get(.path, .source))]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
}

/// A sequence manifest, with every path resolved against the manifest's folder.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SequenceManifest {
    pub name: String,
    /// Frames per second of the recording.
    pub fps: f64,
    /// First frame number (MOTChallenge numbering, usually 1).
    pub first_frame: u32,
    /// Last frame number, inclusive.
    pub last_frame: u32,
    /// Radius of a pedestrian on the ground plane, metres (crowd simulator, Eq. 15).
    #[serde(default = "default_radius")]
    pub pedestrian_radius_m: f64,
    /// Ground-plane ground truth: `frame,id,x,y` CSV in metres, or MOTChallenge CSV with
    /// metres in its world columns.
    #[serde(default)]
    pub ground_truth: Option<PathBuf>,
    /// The part of the ground that is tracked (and annotated), `[x0, y0, x1, y1]` in metres: a
    /// region of interest, as multi-camera benchmarks define one. The fuser starts and reports
    /// pedestrians only inside it.
    #[serde(default)]
    pub area: Option<[f64; 4]>,
    pub views: Vec<ViewSpec>,
}

/// One camera of a sequence.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ViewSpec {
    pub name: String,
    /// Folder holding the view's frames (with `pattern`), or ...
    #[serde(default)]
    pub frames: Option<PathBuf>,
    /// ... the file name of each frame, with `{frame}` or `{frame:0W}` for its number.
    #[serde(default)]
    pub pattern: Option<FramePattern>,
    /// ... a video file instead: decoded by ffmpeg, its first frame is frame 1.
    #[serde(default)]
    pub video: Option<PathBuf>,
    /// PETS 2009 Tsai calibration XML.
    pub calibration: PathBuf,
    /// Image-plane annotations: PETS XML or MOTChallenge CSV.
    #[serde(default)]
    pub annotations: Option<PathBuf>,
}

/// Where a view's pixels come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameSource<'a> {
    /// One image file per frame.
    Folder { dir: &'a Path, pattern: &'a FramePattern },
    /// A video file; its frame `k` (from 0, in presentation order) is frame `k + 1`.
    Video(&'a Path),
}

fn default_radius() -> f64 {
    DEFAULT_PEDESTRIAN_RADIUS_M
}

impl SequenceManifest {
    /// Reads and checks a manifest; relative paths become relative to its folder.
    pub fn load(path: impl AsRef<Path>) -> Result<SequenceManifest, ManifestError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ManifestError::Io {
            path: path.into(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses manifest text; `path` names it in errors and anchors its relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<SequenceManifest, ManifestError> {
        let mut manifest: SequenceManifest = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| line_column(text, s.start)).unwrap_or((0, 0));
            ManifestError::Syntax {
                path: path.into(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        manifest.ground_truth = manifest.ground_truth.map(|p| base.join(p));
        for v in &mut manifest.views {
            v.frames = v.frames.as_ref().map(|p| base.join(p));
            v.video = v.video.as_ref().map(|p| base.join(p));
            v.calibration = base.join(&v.calibration);
            v.annotations = v.annotations.as_ref().map(|p| base.join(p));
        }
        manifest.validate(path)?;
        Ok(manifest)
    }

    fn validate(&self, path: &Path) -> Result<(), ManifestError> {
        let invalid = |field: &str, message: String| ManifestError::Invalid {
            path: path.into(),
            field: field.into(),
            message,
        };
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(invalid("fps", format!("{} is not a frame rate in (0, 1000]", self.fps)));
        }
        if self.first_frame < 1 {
            return Err(invalid("first_frame", "frames are numbered from 1".into()));
        }
        if self.last_frame < self.first_frame {
            return Err(invalid(
                "last_frame",
                format!("{} is before first_frame {}", self.last_frame, self.first_frame),
            ));
        }
        if self.last_frame - self.first_frame >= MAX_FRAMES {
            return Err(invalid(
                "last_frame",
                format!(
                    "{} frames from first_frame {}: a sequence has at most {MAX_FRAMES} (28 hours at 100 frames/s)",
                    self.last_frame as u64 - self.first_frame as u64 + 1,
                    self.first_frame
                ),
            ));
        }
        if self.views.len() > MAX_VIEWS {
            return Err(invalid(
                "views",
                format!("{} views: at most {MAX_VIEWS}", self.views.len()),
            ));
        }
        if !(self.pedestrian_radius_m.is_finite() && self.pedestrian_radius_m > 0.0) {
            return Err(invalid(
                "pedestrian_radius_m",
                format!("{} is not a positive radius", self.pedestrian_radius_m),
            ));
        }
        if let Some([x0, y0, x1, y1]) = self.area
            && !([x0, y0, x1, y1].iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1)
        {
            return Err(invalid(
                "area",
                format!("[{x0}, {y0}, {x1}, {y1}] is not [x0, y0, x1, y1] with x0 < x1 and y0 < y1"),
            ));
        }
        if self.views.is_empty() {
            return Err(invalid("views", "a sequence needs at least one [[views]] entry".into()));
        }
        for (i, v) in self.views.iter().enumerate() {
            if v.name.is_empty() || self.views[..i].iter().any(|w| w.name == v.name) {
                return Err(invalid(
                    &format!("views[{i}].name"),
                    format!("`{}` is empty or not unique", v.name),
                ));
            }
            match (&v.frames, &v.pattern, &v.video) {
                (Some(_), Some(_), None) | (None, None, Some(_)) => {}
                (_, _, Some(_)) => {
                    return Err(invalid(
                        &format!("views[{i}].video"),
                        "a view has either `video` or `frames` and `pattern`, not both".into(),
                    ));
                }
                _ => {
                    return Err(invalid(
                        &format!("views[{i}]"),
                        format!("view `{}` needs `frames` and `pattern`, or `video`", v.name),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Number of frames in the range.
    pub fn num_frames(&self) -> u32 {
        self.last_frame - self.first_frame + 1
    }

    /// Frame numbers of the range, in order.
    pub fn frame_numbers(&self) -> std::ops::RangeInclusive<u32> {
        self.first_frame..=self.last_frame
    }

    /// The view called `name`.
    pub fn view(&self, name: &str) -> Option<&ViewSpec> {
        self.views.iter().find(|v| v.name == name)
    }
}

impl ViewSpec {
    /// Where the view's pixels come from (a checked manifest has one or the other).
    pub fn source(&self) -> FrameSource<'_> {
        match (&self.frames, &self.pattern, &self.video) {
            (Some(dir), Some(pattern), _) => FrameSource::Folder { dir, pattern },
            (_, _, Some(video)) => FrameSource::Video(video),
            _ => unreachable!("manifests are validated when read"),
        }
    }

    /// Path of the file holding frame `frame`; `None` for a video view.
    pub fn frame_path(&self, frame: u32) -> Option<PathBuf> {
        match self.source() {
            FrameSource::Folder { dir, pattern } => Some(dir.join(pattern.file_name(frame))),
            FrameSource::Video(_) => None,
        }
    }
}

/// A frame file-name pattern: literal text around one `{frame}` or `{frame:0W}` placeholder.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePattern {
    prefix: String,
    width: usize,
    suffix: String,
}

impl FramePattern {
    /// Parses a pattern such as `{frame:06}.jpg` or `frame_{frame}.png`.
    pub fn parse(pattern: &str) -> Result<FramePattern, String> {
        let start = pattern
            .find("{frame")
            .ok_or_else(|| format!("`{pattern}` has no {{frame}} placeholder"))?;
        let end = start
            + pattern[start..]
                .find('}')
                .ok_or_else(|| format!("`{pattern}` has an unclosed placeholder"))?;
        let spec = &pattern[start + "{frame".len()..end];
        let width = match spec {
            "" => 0,
            s if s.starts_with(":0") && s.len() > 2 => s[2..]
                .parse()
                .map_err(|_| format!("`{pattern}`: width `{}` is not a number", &s[2..]))?,
            s => {
                return Err(format!(
                    "`{pattern}`: unsupported format `{s}`, use {{frame}} or {{frame:0W}}"
                ));
            }
        };
        let suffix = pattern[end + 1..].to_string();
        if suffix.contains("{frame") {
            return Err(format!("`{pattern}` has more than one placeholder"));
        }
        Ok(FramePattern {
            prefix: pattern[..start].to_string(),
            width,
            suffix,
        })
    }

    /// The file name of frame `frame`.
    pub fn file_name(&self, frame: u32) -> String {
        format!("{}{:0width$}{}", self.prefix, frame, self.suffix, width = self.width)
    }
}

impl<'de> Deserialize<'de> for FramePattern {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        FramePattern::parse(&s).map_err(serde::de::Error::custom)
    }
}

/// The 1-based line and column of byte `offset` in `text` (for errors pointing into TOML files).
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(before.len(), |i| before.len() - i - 1) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MANIFEST: &str = r#"
name = "twin"
fps = 7.0
first_frame = 1
last_frame = 10
ground_truth = "ground_truth.csv"

[[views]]
name = "View_001"
frames = "View_001/img"
pattern = "{frame:06}.jpg"
calibration = "/data/View_001.xml"
annotations = "View_001/gt.txt"
"#;

    fn parse(text: &str) -> Result<SequenceManifest, ManifestError> {
        SequenceManifest::parse(text, Path::new("/seq/sequence.toml"))
    }

    #[test]
    fn resolves_paths_and_patterns() {
        let m = parse(MANIFEST).unwrap();
        assert_eq!(m.pedestrian_radius_m, DEFAULT_PEDESTRIAN_RADIUS_M);
        assert_eq!(m.num_frames(), 10);
        assert_eq!(m.ground_truth.as_deref(), Some(Path::new("/seq/ground_truth.csv")));
        let v = m.view("View_001").unwrap();
        assert_eq!(v.frame_path(7).unwrap(), Path::new("/seq/View_001/img/000007.jpg"));
        assert_eq!(v.calibration, Path::new("/data/View_001.xml"));
        let video = parse(&MANIFEST.replace(
            "frames = \"View_001/img\"\npattern = \"{frame:06}.jpg\"",
            "video = \"cam1.avi\"",
        ))
        .unwrap();
        let v = video.view("View_001").unwrap();
        assert_eq!(v.source(), FrameSource::Video(Path::new("/seq/cam1.avi")));
        assert_eq!(v.frame_path(7), None);
        assert_eq!(FramePattern::parse("f_{frame}.png").unwrap().file_name(12), "f_12.png");
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = |s: &str| parse(s).unwrap_err().to_string();
        let typo = MANIFEST.replace("fps = 7.0", "fps = \"fast\"");
        assert!(
            e(&typo).starts_with("/seq/sequence.toml:3:7: invalid type"),
            "{}",
            e(&typo)
        );
        let unknown = MANIFEST.replace("fps = 7.0", "fps = 7.0\nframerate = 7");
        assert!(
            e(&unknown).starts_with("/seq/sequence.toml:4:1: unknown field `framerate`"),
            "{}",
            e(&unknown)
        );
        let pattern = MANIFEST.replace("{frame:06}", "{index}");
        assert!(
            e(&pattern).contains(":11:") && e(&pattern).contains("no {frame} placeholder"),
            "{}",
            e(&pattern)
        );
        let range = MANIFEST.replace("last_frame = 10", "last_frame = 0");
        assert_eq!(e(&range), "/seq/sequence.toml: last_frame: 0 is before first_frame 1");
        let huge = MANIFEST.replace("last_frame = 10", "last_frame = 4294967295");
        assert!(
            e(&huge).contains("last_frame: 4294967295 frames from first_frame 1: a sequence has at most 10000000"),
            "{}",
            e(&huge)
        );
        let dup = format!(
            "{MANIFEST}\n[[views]]\nname = \"View_001\"\nframes = \"a\"\npattern = \"{{frame}}.png\"\ncalibration = \"c.xml\"\n"
        );
        assert_eq!(
            e(&dup),
            "/seq/sequence.toml: views[1].name: `View_001` is empty or not unique"
        );
        let inverted = MANIFEST.replace("fps = 7.0", "fps = 7.0\narea = [5.0, 0.0, -5.0, 10.0]");
        assert!(
            e(&inverted).contains("area: [5, 0, -5, 10] is not [x0, y0, x1, y1]"),
            "{}",
            e(&inverted)
        );
    }

    #[test]
    fn an_area_is_read_when_given() {
        assert_eq!(parse(MANIFEST).unwrap().area, None);
        let with = MANIFEST.replace("fps = 7.0", "fps = 7.0\narea = [-5.0, -2.5, 5.0, 12.0]");
        assert_eq!(parse(&with).unwrap().area, Some([-5.0, -2.5, 5.0, 12.0]));
    }
}
