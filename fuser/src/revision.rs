//! The fused tracks held back a few seconds, so that identity decisions the fuser takes later
//! correct the frames before them (a fixed-lag smoother over identities). The live tracks
//! (to the simulator, and the launcher's tracks.csv) cannot wait; the files a user scores and
//! looks at can. Within the lag:
//!
//! - a young pedestrian re-identified as one that had ended carries the old id from its birth,
//!   not only from the frame the colours decided;
//! - a pedestrian merged into another is withdrawn from the frames where both stood together
//!   (two reports of one person);
//! - a newborn is written from the frames its view tracks waited to be confirmed;
//! - short gaps in a pedestrian's rows (a moment nobody supported it) are interpolated;
//! - a pedestrian that ends before it has a track's worth of rows is withdrawn.
//!
//! Nothing is revised once written: a decision taken later than the lag changes only the
//! frames after it, as in the live tracks. Every window is a time (seconds, see
//! [`FuserConfig`]), measured between frame numbers at the sequence's frame rate; the lag is
//! held as the fewest frames that last it.

use std::collections::{HashMap, VecDeque};

use crowdtrack_shared::geometry::{BBox, GroundPoint};
use crowdtrack_shared::messages::Track;
use serde::Serialize;

use crate::config::{Correspondence, FuserConfig};
use crate::identity::events::EventKind;
use crate::output::{FrameOutput, ViewBox};

/// One frame as finally reported: pedestrians by id, and per view their boxes by id.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RevisedFrame {
    pub frame: u32,
    pub tracks: Vec<Track>,
    pub boxes: Vec<Vec<ViewBox>>,
}

impl RevisedFrame {
    fn track(&self, id: u32) -> Option<&Track> {
        self.tracks
            .binary_search_by_key(&id, |t| t.id)
            .ok()
            .map(|i| &self.tracks[i])
    }

    fn box_in(&self, view: usize, id: u32) -> Option<BBox> {
        let b = &self.boxes[view];
        b.binary_search_by_key(&id, |x| x.id).ok().map(|i| b[i].bbox)
    }

    /// Inserts a row and its boxes (per view, `None` where it has none) unless `id` has one.
    fn insert(&mut self, track: Track, boxes: impl Iterator<Item = Option<BBox>>) -> bool {
        let Err(at) = self.tracks.binary_search_by_key(&track.id, |t| t.id) else {
            return false;
        };
        self.tracks.insert(at, track);
        for (view, bbox) in self.boxes.iter_mut().zip(boxes) {
            if let (Some(bbox), Err(at)) = (bbox, view.binary_search_by_key(&track.id, |x| x.id)) {
                view.insert(at, ViewBox { id: track.id, bbox });
            }
        }
        true
    }

    /// Removes `id`'s row and boxes; whether it had a row.
    fn remove(&mut self, id: u32) -> bool {
        let Ok(at) = self.tracks.binary_search_by_key(&id, |t| t.id) else {
            return false;
        };
        self.tracks.remove(at);
        for view in &mut self.boxes {
            if let Ok(at) = view.binary_search_by_key(&id, |x| x.id) {
                view.remove(at);
            }
        }
        true
    }

    /// Gives `from`'s row and boxes the id `to` (dropped if `to` already has a row here);
    /// `scratch` holds the boxes meanwhile. `None` if `from` has no row here, else whether
    /// the row was kept.
    fn rename(&mut self, from: u32, to: u32, scratch: &mut Vec<Option<BBox>>) -> Option<bool> {
        let mut t = self.track(from).copied()?;
        self.boxes_of(from, scratch);
        self.remove(from);
        t.id = to;
        Some(self.insert(t, scratch.iter().copied()))
    }

    /// `id`'s box in every view (`None` where it has none), into `out`.
    fn boxes_of(&self, id: u32, out: &mut Vec<Option<BBox>>) {
        out.clear();
        out.extend((0..self.boxes.len()).map(|v| self.box_in(v, id)));
    }
}

/// What the revision changed over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RevisionStats {
    /// How many frames late the revised tracks are written (`report_lag_s` at the sequence's
    /// frame rate, rounded up to whole frames).
    pub lag_frames: u32,
    /// Rows given a re-identified pedestrian's old id ...
    pub renamed_rows: u64,
    /// ... and rows dropped instead, because the old id already had a row in that frame (one
    /// written before its birth, see `backfill_s`).
    pub rename_collisions: u64,
    /// Rows written before a pedestrian's birth, while its tracks waited.
    pub backfilled_rows: u64,
    /// Rows interpolated in short gaps.
    pub interpolated_rows: u64,
    /// Rows of a merged-away pedestrian withdrawn where it stood with the one it joined.
    pub duplicate_rows: u64,
    /// Pedestrians withdrawn for ending with fewer rows than `min_track_s` lasts ...
    pub withdrawn_pedestrians: u64,
    /// ... and their rows.
    pub withdrawn_rows: u64,
}

/// The frames of an id's first and last rows (its rows were written iff the first is older
/// than every held frame).
#[derive(Clone, Copy, Debug)]
struct RowSpan {
    first: u32,
    last: u32,
}

/// The revision's state: the frames held back and what is known of each id.
pub struct Revision {
    /// The lag in frames.
    lag: u32,
    /// The sequence's frame rate: seconds are frame differences over it.
    fps: f64,
    backfill_s: f64,
    fill_gap_s: f64,
    duplicate_s: f64,
    duplicate_gate_m: f64,
    min_track_s: f64,
    /// The tracked area: interpolated rows outside it are not written.
    area: Option<[f64; 4]>,
    views: usize,
    held: VecDeque<RevisedFrame>,
    /// Frames already written, kept for their buffers.
    spare: Vec<RevisedFrame>,
    /// Per id: the frames of its first and last rows.
    rows: HashMap<u32, RowSpan>,
    /// Boxes of one id per view, and of two frames (interpolation), reused.
    boxes: Vec<Option<BBox>>,
    later_boxes: Vec<Option<BBox>>,
    stats: RevisionStats,
}

impl Revision {
    /// The revision of a fuser with this configuration over `views` views (its `fps` turns
    /// the windows into frames). With annotated correspondence the ids are given and nothing
    /// is revised (lag 0).
    pub fn new(config: &FuserConfig, views: usize) -> Revision {
        let lag = match config.correspondence {
            Correspondence::Automatic => frames_lasting(config.report_lag_s, config.fps),
            Correspondence::Annotations => 0,
        };
        Revision {
            lag,
            fps: config.fps,
            backfill_s: config.backfill_s,
            fill_gap_s: config.fill_gap_s,
            duplicate_s: config.duplicate_s,
            duplicate_gate_m: config.duplicate_gate_m,
            min_track_s: config.min_track_s,
            area: config.area,
            views,
            held: VecDeque::new(),
            spare: Vec::new(),
            rows: HashMap::new(),
            boxes: Vec::new(),
            later_boxes: Vec::new(),
            stats: RevisionStats {
                lag_frames: lag,
                ..RevisionStats::default()
            },
        }
    }

    pub fn stats(&self) -> &RevisionStats {
        &self.stats
    }

    /// Takes the fuser's output of `frame` (frames in increasing order), revises the frames
    /// held back by its identity decisions, and hands every frame now `lag` frames old to
    /// `emit`, oldest first.
    pub fn push(&mut self, frame: u32, out: &FrameOutput, mut emit: impl FnMut(&RevisedFrame)) {
        assert!(
            self.held.back().is_none_or(|f| f.frame < frame),
            "frames must come in increasing order"
        );
        let mut f = self.spare.pop().unwrap_or_default();
        f.frame = frame;
        f.tracks.clear();
        f.tracks.extend_from_slice(&out.tracks);
        f.boxes.resize_with(self.views, Vec::new);
        for (mine, theirs) in f.boxes.iter_mut().zip(&out.boxes) {
            mine.clear();
            mine.extend_from_slice(theirs);
        }
        self.held.push_back(f);
        // In the order the fuser decided them (births, merges, re-identifications, ends): a
        // merge into a pedestrian re-identified in the same frame finds it under its young id.
        for e in &out.events {
            match (e.kind, e.other) {
                (EventKind::Birth | EventKind::Return, _) => self.backfill(e.pedestrian),
                (EventKind::Merge, Some(kept)) => {
                    self.withdraw_duplicates(e.pedestrian, kept);
                    self.withdraw_if_short(e.pedestrian);
                }
                (EventKind::Reidentify, Some(young)) => self.rename(young, e.pedestrian),
                (EventKind::End, _) => self.withdraw_if_short(e.pedestrian),
                _ => {}
            }
        }
        self.fill_gaps();
        while self.held.front().is_some_and(|f| frame - f.frame >= self.lag) {
            self.write_oldest(&mut emit);
        }
    }

    /// Hands every frame still held to `emit` (the sequence ended).
    pub fn finish(&mut self, mut emit: impl FnMut(&RevisedFrame)) {
        while !self.held.is_empty() {
            self.write_oldest(&mut emit);
        }
    }

    /// The time `frames` frames last.
    fn seconds(&self, frames: u32) -> f64 {
        frames as f64 / self.fps
    }

    fn write_oldest(&mut self, emit: &mut impl FnMut(&RevisedFrame)) {
        let f = self.held.pop_front().expect("a held frame");
        emit(&f);
        self.spare.push(f);
    }

    /// `young` was `old` all along: its held rows take the old id.
    fn rename(&mut self, young: u32, old: u32) {
        let newest = self.held.len() - 1;
        for f in self.held.range_mut(..newest) {
            match f.rename(young, old, &mut self.boxes) {
                Some(true) => self.stats.renamed_rows += 1,
                Some(false) => self.stats.rename_collisions += 1,
                None => {}
            }
        }
        if let Some(y) = self.rows.remove(&young) {
            let o = self.rows.entry(old).or_insert(y);
            o.first = o.first.min(y.first);
            o.last = o.last.max(y.last);
        }
    }

    /// Interpolates every pedestrian of the newest frame back to its previous row, when that
    /// is at most `fill_gap_s` before and still held.
    fn fill_gaps(&mut self) {
        let newest = self.held.len() - 1;
        let frame = self.held[newest].frame;
        for i in 0..self.held[newest].tracks.len() {
            let t = self.held[newest].tracks[i];
            let span = self.rows.entry(t.id).or_insert(RowSpan {
                first: frame,
                last: frame,
            });
            // A new id's last row is this frame: no gap.
            let last = std::mem::replace(&mut span.last, frame);
            if frame - last <= 1 || self.seconds(frame - last) > self.fill_gap_s {
                continue;
            }
            let Some(from) = self.held.iter().position(|f| f.frame == last) else {
                continue;
            };
            let Some(a) = self.held[from].track(t.id).copied() else {
                continue;
            };
            let span = (frame - last) as f64;
            self.held[from].boxes_of(t.id, &mut self.boxes);
            self.held[newest].boxes_of(t.id, &mut self.later_boxes);
            for k in from + 1..newest {
                let s = (self.held[k].frame - last) as f64 / span;
                let row = Track {
                    x: a.x + s * (t.x - a.x),
                    y: a.y + s * (t.y - a.y),
                    vx: a.vx + s * (t.vx - a.vx),
                    vy: a.vy + s * (t.vy - a.vy),
                    ..t
                };
                if self.area.is_some_and(|r| !GroundPoint::new(row.x, row.y).within(&r)) {
                    continue;
                }
                let boxes = self.boxes.iter().zip(&self.later_boxes).map(|e| match e {
                    (Some(p), Some(q)) => Some(BBox::new(
                        p.x + s * (q.x - p.x),
                        p.y + s * (q.y - p.y),
                        p.w + s * (q.w - p.w),
                        p.h + s * (q.h - p.h),
                    )),
                    _ => None,
                });
                if self.held[k].insert(row, boxes) {
                    self.stats.interpolated_rows += 1;
                }
            }
        }
    }

    /// A pedestrian that started in the newest frame is written over the held frames up to
    /// `backfill_s` before, at its first position and boxes.
    fn backfill(&mut self, id: u32) {
        let newest = self.held.len() - 1;
        let Some(t) = self.held[newest].track(id).copied() else {
            return;
        };
        let frame = self.held[newest].frame;
        self.held[newest].boxes_of(id, &mut self.boxes);
        let still = Track { vx: 0.0, vy: 0.0, ..t };
        for k in (0..newest).rev() {
            if self.seconds(frame - self.held[k].frame) > self.backfill_s {
                break;
            }
            if self.held[k].insert(still, self.boxes.iter().copied()) {
                self.stats.backfilled_rows += 1;
                let span = self.rows.entry(id).or_insert(RowSpan {
                    first: frame,
                    last: frame,
                });
                span.first = span.first.min(self.held[k].frame);
            }
        }
    }

    /// `gone` merged into `kept`: its rows of the frames up to `duplicate_s` before, standing
    /// within `duplicate_gate_m` of `kept`, reported the same person twice.
    fn withdraw_duplicates(&mut self, gone: u32, kept: u32) {
        let frame = self.held.back().expect("the newest frame").frame;
        let (fps, window_s) = (self.fps, self.duplicate_s);
        for f in self.held.iter_mut().rev() {
            if (frame - f.frame) as f64 / fps > window_s {
                break;
            }
            let (Some(a), Some(b)) = (f.track(gone), f.track(kept)) else {
                continue;
            };
            if (a.x - b.x).hypot(a.y - b.y) <= self.duplicate_gate_m && f.remove(gone) {
                self.stats.duplicate_rows += 1;
            }
        }
    }

    /// `id` ended: withdrawn if none of its rows was written and those held last less than
    /// `min_track_s` (a row lasting a frame).
    fn withdraw_if_short(&mut self, id: u32) {
        let oldest_held = self.held.front().expect("the newest frame").frame;
        if self.rows.get(&id).is_some_and(|r| r.first < oldest_held) {
            return;
        }
        let held = self.held.iter().filter(|f| f.track(id).is_some()).count() as u32;
        if held == 0 || self.seconds(held) >= self.min_track_s {
            return;
        }
        for f in &mut self.held {
            f.remove(id);
        }
        self.rows.remove(&id);
        self.stats.withdrawn_pedestrians += 1;
        self.stats.withdrawn_rows += held as u64;
    }
}

/// The fewest whole frames at `fps` that last at least `seconds` (a millionth of a frame of
/// rounding forgiven, so 9 s at 7 frames/s is 63 frames).
pub fn frames_lasting(seconds: f64, fps: f64) -> u32 {
    (seconds * fps - 1e-6).ceil().max(0.0) as u32
}
