//! The in-memory table every reader produces and every evaluator consumes.

use std::collections::HashMap;
use std::path::Path;

use super::error::AnnotationError;
use crate::geometry::{BBox, GroundPoint};

/// One row: where one identified person (or one detection) is in one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackRow {
    /// Frame number, 1-based (MOTChallenge numbering).
    pub frame: u32,
    /// Identity; MOTChallenge detections use -1 (no identity).
    pub id: i64,
    /// Box in image pixels, if the source has one.
    pub bbox: Option<BBox>,
    /// Ground-plane position in metres, if the source has one.
    pub ground: Option<GroundPoint>,
    /// MOTChallenge column 7: the "consider" flag of ground truth (1 or 0) or a detector's
    /// score; 1 where the source has no such column.
    pub confidence: f64,
    /// MOTChallenge 16/17 ground-truth class (column 8 of 9-column files).
    pub class: Option<i32>,
    /// MOTChallenge 16/17 ground-truth visibility in [0, 1] (column 9 of 9-column files).
    pub visibility: Option<f64>,
}

impl TrackRow {
    /// A row with a box and nothing else known.
    pub fn with_box(frame: u32, id: i64, bbox: BBox) -> Self {
        Self {
            frame,
            id,
            bbox: Some(bbox),
            ground: None,
            confidence: 1.0,
            class: None,
            visibility: None,
        }
    }

    /// A row with a ground-plane position and nothing else known.
    pub fn with_ground(frame: u32, id: i64, ground: GroundPoint) -> Self {
        Self {
            frame,
            id,
            bbox: None,
            ground: Some(ground),
            confidence: 1.0,
            class: None,
            visibility: None,
        }
    }
}

/// Rows sorted by frame; rows of one frame keep the order of the source file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackTable {
    rows: Vec<TrackRow>,
}

impl TrackTable {
    /// A table from rows in any order; they are sorted by frame, stably.
    pub fn from_rows(mut rows: Vec<TrackRow>) -> Self {
        rows.sort_by_key(|r| r.frame);
        Self { rows }
    }

    /// All rows, sorted by frame.
    pub fn rows(&self) -> &[TrackRow] {
        &self.rows
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Whether every row has an image box.
    pub fn has_boxes(&self) -> bool {
        self.rows.iter().all(|r| r.bbox.is_some())
    }

    /// Whether every row has a ground-plane position.
    pub fn has_ground(&self) -> bool {
        self.rows.iter().all(|r| r.ground.is_some())
    }

    /// The rows of each frame that has any, in frame order.
    pub fn frames(&self) -> impl Iterator<Item = (u32, &[TrackRow])> {
        self.rows
            .chunk_by(|a, b| a.frame == b.frame)
            .map(|rows| (rows[0].frame, rows))
    }

    /// The rows of frame `frame` (empty if none).
    pub fn frame(&self, frame: u32) -> &[TrackRow] {
        let start = self.rows.partition_point(|r| r.frame < frame);
        let end = self.rows.partition_point(|r| r.frame <= frame);
        &self.rows[start..end]
    }

    /// Distinct frame numbers with rows.
    pub fn num_frames(&self) -> usize {
        self.frames().count()
    }

    /// Distinct identities.
    pub fn num_ids(&self) -> usize {
        let mut ids: Vec<i64> = self.rows.iter().map(|r| r.id).collect();
        ids.sort_unstable();
        ids.dedup();
        ids.len()
    }

    /// The rows whose confidence is at least `min`: MOTChallenge ground truth marks rows to
    /// ignore with 0, and py-motmetrics loads ground truth with `min_confidence = 1`.
    pub fn with_min_confidence(&self, min: f64) -> TrackTable {
        TrackTable {
            rows: self.rows.iter().filter(|r| r.confidence >= min).cloned().collect(),
        }
    }

    /// Applies `f` to every row, keeping the order.
    pub fn map_rows(&self, f: impl FnMut(&TrackRow) -> TrackRow) -> TrackTable {
        TrackTable {
            rows: self.rows.iter().map(f).collect(),
        }
    }
}

/// Checks, row by row as a file is read, that each identity's frames strictly increase
/// (files may be ordered by frame or by identity). Rows with negative ids (anonymous
/// detections) are exempt.
#[derive(Default)]
pub(super) struct OrderCheck {
    last_frame: HashMap<i64, u32>,
}

impl OrderCheck {
    pub(super) fn check(&mut self, path: &Path, line: u64, frame: u32, id: i64) -> Result<(), AnnotationError> {
        if id < 0 {
            return Ok(());
        }
        match self.last_frame.insert(id, frame) {
            Some(prev) if prev == frame => Err(AnnotationError::Duplicate {
                path: path.into(),
                line,
                frame,
                id,
            }),
            Some(prev) if prev > frame => Err(AnnotationError::OutOfOrder {
                path: path.into(),
                line,
                frame,
                previous: prev,
                for_id: format!(" for id {id}"),
            }),
            _ => Ok(()),
        }
    }
}

/// The fields of one line of a MOTChallenge-style text file, as py-motmetrics reads them: split
/// at commas when the line has any (each field trimmed, so empty fields stay visible), else at
/// runs of spaces and tabs (many published results are written that way).
pub(super) fn split_fields(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Parses a frame-number field: a positive integer (written as `12` or `12.0`).
pub(super) fn parse_frame(field: &str) -> Option<u32> {
    let v: f64 = field.trim().parse().ok()?;
    (v.fract() == 0.0 && v >= 1.0 && v <= u32::MAX as f64).then_some(v as u32)
}

/// Parses an identity field: an integer (written as `7` or `7.0`).
pub(super) fn parse_id(field: &str) -> Option<i64> {
    let v: f64 = field.trim().parse().ok()?;
    (v.fract() == 0.0 && v.abs() < 9.0e15).then_some(v as i64)
}

/// Parses a finite number.
pub(super) fn parse_number(field: &str) -> Option<f64> {
    field.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}
