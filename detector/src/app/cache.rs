//! The detector stage's result cache (`--cache DIR`): one file per view and frame holding the
//! frame's detections and confidence map, keyed by a hash of the frame's pixels and of every
//! detection setting. Runs over the same frames with the same settings (the ablation runs each
//! variant of the pipeline on one twin) detect once; any change of pixels or settings misses
//! and overwrites. Files are bincode 2 (standard configuration) of [`CachedFrame`].

use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::{Path, PathBuf};

use detector::confidence::ConfidenceMap;
use detector::multiscale::Detection;
use serde::{Deserialize, Serialize};

/// Bumped whenever [`CachedFrame`]'s layout changes.
const FORMAT: u32 = 1;

/// One frame's results as cached.
#[derive(Serialize, Deserialize)]
pub struct CachedFrame {
    format: u32,
    key: u64,
    /// The scale the boxes were found at (the upscale factor).
    pub scale: f32,
    /// x, y, w, h, score.
    pub detections: Vec<(i32, i32, i32, i32, f32)>,
    pub map_width: usize,
    pub map_height: usize,
    pub map_cell_px: usize,
    pub map_cells: Vec<f32>,
}

/// A short fingerprint of some bytes (for keys, not for security).
pub fn digest(bytes: &[u8]) -> u64 {
    let mut h = DefaultHasher::new();
    bytes.hash(&mut h);
    h.finish()
}

/// A frame as the cache keys it: its pixels and size.
#[derive(Clone, Copy)]
pub struct FramePixels<'a> {
    pub pixels: &'a [u8],
    pub width: u32,
    pub height: u32,
}

/// The cache folder of one view.
pub struct DetectionCache {
    dir: PathBuf,
    settings: u64,
}

impl DetectionCache {
    /// The cache of `view` under `dir` for detections made with `settings` (a description of
    /// every option that changes the result).
    pub fn open(dir: &Path, view: &str, settings: &str) -> anyhow::Result<DetectionCache> {
        let dir = dir.join(view);
        std::fs::create_dir_all(&dir)
            .map_err(|e| anyhow::anyhow!("creating the detection cache {}: {e}", dir.display()))?;
        let mut h = DefaultHasher::new();
        settings.hash(&mut h);
        Ok(DetectionCache {
            dir,
            settings: h.finish(),
        })
    }

    fn key(&self, f: FramePixels) -> u64 {
        let mut h = DefaultHasher::new();
        self.settings.hash(&mut h);
        (f.width, f.height).hash(&mut h);
        f.pixels.hash(&mut h);
        h.finish()
    }

    fn path(&self, frame: u32) -> PathBuf {
        self.dir.join(format!("{frame:06}.bin"))
    }

    /// The cached results of `frame` if they were made from these pixels with these settings.
    pub fn load(&self, frame: u32, pixels: FramePixels) -> Option<CachedFrame> {
        let bytes = std::fs::read(self.path(frame)).ok()?;
        let (cached, _): (CachedFrame, usize) =
            bincode::serde::decode_from_slice(&bytes, bincode::config::standard()).ok()?;
        (cached.format == FORMAT && cached.key == self.key(pixels)).then_some(cached)
    }

    /// Stores `frame`'s results (best effort: a cache that cannot be written only costs time).
    pub fn store(&self, frame: u32, pixels: FramePixels, scale: f32, found: &[Detection], map: &ConfidenceMap) {
        let cached = CachedFrame {
            format: FORMAT,
            key: self.key(pixels),
            scale,
            detections: found.iter().map(|d| (d.x, d.y, d.w, d.h, d.score)).collect(),
            map_width: map.width,
            map_height: map.height,
            map_cell_px: map.cell_px,
            map_cells: map.cells.clone(),
        };
        if let Ok(bytes) = bincode::serde::encode_to_vec(&cached, bincode::config::standard()) {
            let path = self.path(frame);
            let tmp = path.with_extension("tmp");
            if std::fs::write(&tmp, bytes).is_ok() {
                let _ = std::fs::rename(&tmp, &path);
            }
        }
    }
}

impl CachedFrame {
    /// The cached detections and map, into the stage's buffers.
    pub fn restore(&self, found: &mut Vec<Detection>, map: &mut ConfidenceMap) {
        found.clear();
        found.extend(
            self.detections
                .iter()
                .map(|&(x, y, w, h, score)| Detection { x, y, w, h, score }),
        );
        map.width = self.map_width;
        map.height = self.map_height;
        map.cell_px = self.map_cell_px;
        map.cells.clear();
        map.cells.extend_from_slice(&self.map_cells);
    }
}
