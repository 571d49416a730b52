//! The revision of the written tracks: each later identity decision corrects the frames held
//! back, and nothing else changes.

use crowdtrack_shared::geometry::BBox;
use crowdtrack_shared::messages::Track;
use fuser::{
    Correspondence, EventKind, FrameOutput, FuserConfig, IdentityEvent, RevisedFrame, Revision, RevisionStats, ViewBox,
};

/// One view; a pedestrian `id` at (x, y) has a box at x pixels.
fn output(rows: &[(u32, f64, f64)], events: &[(EventKind, u32, Option<u32>)]) -> FrameOutput {
    let mut rows = rows.to_vec();
    rows.sort_by_key(|r| r.0);
    FrameOutput {
        tracks: rows
            .iter()
            .map(|&(id, x, y)| Track {
                id,
                _reserved: 0,
                x,
                y,
                vx: 0.1,
                vy: 0.0,
            })
            .collect(),
        boxes: vec![
            rows.iter()
                .map(|&(id, x, _)| ViewBox {
                    id,
                    bbox: BBox::new(100.0 * x, 50.0, 40.0, 100.0),
                })
                .collect(),
        ],
        events: events
            .iter()
            .map(|&(kind, pedestrian, other)| IdentityEvent {
                kind,
                pedestrian,
                view: None,
                track_id: None,
                other,
            })
            .collect(),
        ..FrameOutput::default()
    }
}

/// Only the rule under test: every other revision off.
fn only(f: impl FnOnce(&mut FuserConfig)) -> FuserConfig {
    let mut c = FuserConfig {
        // 60 frames at 7 frames/s; every other window 0.
        report_lag_s: 60.0 / 7.0,
        backfill_s: 0.0,
        fill_gap_s: 0.0,
        duplicate_s: 0.0,
        min_track_s: 0.0,
        ..FuserConfig::default()
    };
    f(&mut c);
    c
}

/// Pushes frames 1, 2, ... and returns what was written, and when (the frame being pushed).
fn revise(config: &FuserConfig, frames: &[FrameOutput]) -> Vec<(u32, RevisedFrame)> {
    revise_counted(config, frames).0
}

/// [`revise`], and what the revision counted.
fn revise_counted(config: &FuserConfig, frames: &[FrameOutput]) -> (Vec<(u32, RevisedFrame)>, RevisionStats) {
    let mut r = Revision::new(config, 1);
    let mut written = Vec::new();
    for (i, out) in frames.iter().enumerate() {
        let now = i as u32 + 1;
        r.push(now, out, |f| written.push((now, f.clone())));
    }
    r.finish(|f| written.push((u32::MAX, f.clone())));
    (written, *r.stats())
}

fn ids(f: &RevisedFrame) -> Vec<u32> {
    f.tracks.iter().map(|t| t.id).collect()
}

fn box_ids(f: &RevisedFrame) -> Vec<u32> {
    f.boxes[0].iter().map(|b| b.id).collect()
}

#[test]
fn without_a_lag_every_frame_is_written_at_once_and_as_fused() {
    let frames: Vec<FrameOutput> = (0..5)
        .map(|i| {
            output(
                &[(1, i as f64, 0.0), (2, 5.0, i as f64)],
                &[(EventKind::Birth, 2, None), (EventKind::End, 3, None)],
            )
        })
        .collect();
    let mut c = FuserConfig {
        report_lag_s: 0.0,
        ..FuserConfig::default()
    };
    let written = revise(&c, &frames);
    assert_eq!(written.len(), 5);
    for (i, (now, f)) in written.iter().enumerate() {
        assert_eq!((*now, f.frame), (i as u32 + 1, i as u32 + 1));
        assert_eq!(f.tracks, frames[i].tracks);
        assert_eq!(f.boxes, frames[i].boxes);
    }
    // Annotated ids are given: nothing to revise, whatever the lag.
    c.report_lag_s = 60.0 / 7.0;
    c.correspondence = Correspondence::Annotations;
    assert_eq!(revise(&c, &frames), written);
}

#[test]
fn a_lag_holds_frames_back_and_the_end_releases_them_in_order() {
    let frames: Vec<FrameOutput> = (0..6).map(|i| output(&[(1, i as f64, 0.0)], &[])).collect();
    let written = revise(&only(|c| c.report_lag_s = 3.0 / 7.0), &frames);
    let when: Vec<(u32, u32)> = written.iter().map(|(now, f)| (*now, f.frame)).collect();
    assert_eq!(
        when,
        [(4, 1), (5, 2), (6, 3), (u32::MAX, 4), (u32::MAX, 5), (u32::MAX, 6)]
    );
    for (i, (_, f)) in written.iter().enumerate() {
        assert_eq!(f.tracks, frames[i].tracks);
    }
}

#[test]
fn a_reidentified_pedestrian_carries_its_old_id_from_its_birth() {
    // Pedestrian 7 is born at frame 1; at frame 5 the colours say it is 3, who had left.
    let mut frames: Vec<FrameOutput> = (0..4)
        .map(|i| output(&[(7, i as f64, 0.0), (9, 8.0, 0.0)], &[]))
        .collect();
    frames.push(output(
        &[(3, 4.0, 0.0), (9, 8.0, 0.0)],
        &[(EventKind::Reidentify, 3, Some(7))],
    ));
    let written = revise(&only(|_| {}), &frames);
    for (_, f) in &written {
        assert_eq!(ids(f), [3, 9], "frame {}", f.frame);
        assert_eq!(box_ids(f), [3, 9], "frame {}", f.frame);
        assert_eq!(f.tracks[0].x, f.frame as f64 - 1.0, "positions kept");
    }
    // Frames written before the decision keep the young id.
    let written = revise(&only(|c| c.report_lag_s = 2.0 / 7.0), &frames);
    let first: Vec<u32> = written.iter().map(|(_, f)| f.tracks[0].id).collect();
    assert_eq!(first, [7, 7, 3, 3, 3]);
}

#[test]
fn a_newborn_is_written_from_the_frames_its_tracks_waited() {
    let mut frames: Vec<FrameOutput> = (0..5).map(|_| output(&[(1, 0.0, 0.0)], &[])).collect();
    frames.push(output(&[(1, 0.0, 0.0), (2, 3.0, 4.0)], &[(EventKind::Birth, 2, None)]));
    let written = revise(&only(|c| c.backfill_s = 0.5), &frames);
    let has: Vec<bool> = written.iter().map(|(_, f)| ids(f).contains(&2)).collect();
    assert_eq!(has, [false, false, true, true, true, true]);
    for (_, f) in &written[2..5] {
        let t = f.tracks[1];
        assert_eq!((t.id, t.x, t.y, t.vx, t.vy), (2, 3.0, 4.0, 0.0, 0.0));
        assert_eq!(f.boxes[0][1], written[5].1.boxes[0][1], "the birth frame's box");
    }
    // A pedestrian coming back with its old id waited the same way.
    let last = frames.len() - 1;
    frames[last].events[0].kind = EventKind::Return;
    let returned = revise(&only(|c| c.backfill_s = 0.5), &frames);
    assert_eq!(returned, written);
}

#[test]
fn short_gaps_are_interpolated_and_long_ones_left() {
    // 1 is missing in frames 2-3 (a gap of 2), 2 in frames 2-8 (7).
    let mut frames = Vec::new();
    for f in 1..=9u32 {
        let mut rows = Vec::new();
        if !(2..=3).contains(&f) {
            rows.push((1, f as f64, 0.0));
        }
        if !(2..=8).contains(&f) {
            rows.push((2, 0.0, f as f64));
        }
        frames.push(output(&rows, &[]));
    }
    let written = revise(&only(|c| c.fill_gap_s = 0.9), &frames);
    for (_, f) in &written {
        let one = f.tracks.iter().find(|t| t.id == 1).expect("1 in every frame");
        assert!((one.x - f.frame as f64).abs() < 1e-9, "frame {}: {}", f.frame, one.x);
        let b = f.boxes[0].iter().find(|b| b.id == 1).expect("and its box");
        assert!((b.bbox.x - 100.0 * f.frame as f64).abs() < 1e-9);
        assert_eq!(ids(f).contains(&2), !(2..=8).contains(&f.frame), "frame {}", f.frame);
    }
    // The boundary: 5 missing frames at 7 frames/s (rows 0.86 s apart) are filled, 6 (1 s) are
    // not.
    for (gap, filled) in [(5u32, true), (6, false)] {
        let frames: Vec<FrameOutput> = (1..=gap + 2)
            .map(|f| {
                if f == 1 || f == gap + 2 {
                    output(&[(1, f as f64, 0.0)], &[])
                } else {
                    output(&[], &[])
                }
            })
            .collect();
        let written = revise(&only(|c| c.fill_gap_s = 0.9), &frames);
        let rows = written.iter().filter(|(_, f)| !f.tracks.is_empty()).count() as u32;
        assert_eq!(rows, if filled { gap + 2 } else { 2 }, "gap {gap}");
    }
    // Not outside the tracked area: 1 walks out along x and back.
    let frames: Vec<FrameOutput> = (1..=5u32)
        .map(|f| match f {
            1 => output(&[(1, 0.0, 0.0)], &[]),
            5 => output(&[(1, 4.0, 0.0)], &[]),
            _ => output(&[], &[]),
        })
        .collect();
    let written = revise(
        &only(|c| {
            c.fill_gap_s = 0.9;
            c.area = Some([-1.0, -1.0, 2.5, 1.0]);
        }),
        &frames,
    );
    let xs: Vec<f64> = written.iter().flat_map(|(_, f)| f.tracks.iter().map(|t| t.x)).collect();
    assert_eq!(xs, [0.0, 1.0, 2.0, 4.0]);
}

#[test]
fn a_merged_duplicate_is_withdrawn_where_it_stood_with_the_one_it_joined() {
    // 5 follows 4 at 0.3 m in frames 3-6, 2 m away before; merges into 4 at frame 7.
    let mut frames = Vec::new();
    for f in 1..=6u32 {
        let gap = if f >= 3 { 0.3 } else { 2.0 };
        frames.push(output(&[(4, 0.0, f as f64), (5, gap, f as f64)], &[]));
    }
    frames.push(output(&[(4, 0.0, 7.0)], &[(EventKind::Merge, 5, Some(4))]));
    let written = revise(
        &only(|c| {
            c.duplicate_s = 1.5;
            c.duplicate_gate_m = 1.0;
        }),
        &frames,
    );
    let has: Vec<bool> = written.iter().map(|(_, f)| ids(f).contains(&5)).collect();
    assert_eq!(has, [true, true, false, false, false, false, false]);
    assert!(written.iter().all(|(_, f)| ids(f) == box_ids(f)));
    // Only the frames up to duplicate_s before the merge (2 frames at 7 frames/s).
    let written = revise(
        &only(|c| {
            c.duplicate_s = 0.3;
            c.duplicate_gate_m = 1.0;
        }),
        &frames,
    );
    let has: Vec<bool> = written.iter().map(|(_, f)| ids(f).contains(&5)).collect();
    assert_eq!(has, [true, true, true, true, false, false, false]);
}

#[test]
fn a_pedestrian_that_ends_as_a_fragment_is_withdrawn_unless_already_written() {
    // 6 lives 4 frames, 8 lives 20; both end at frame 21.
    let mut frames = Vec::new();
    for f in 1..=20u32 {
        let mut rows = vec![(8, 0.0, f as f64)];
        if f > 16 {
            rows.push((6, 5.0, f as f64));
        }
        frames.push(output(&rows, &[]));
    }
    frames.push(output(&[], &[(EventKind::End, 6, None), (EventKind::End, 8, None)]));
    let written = revise(&only(|c| c.min_track_s = 2.1), &frames);
    assert!(
        written
            .iter()
            .all(|(_, f)| !ids(f).contains(&6) && box_ids(f) == ids(f))
    );
    assert_eq!(written.iter().filter(|(_, f)| ids(f).contains(&8)).count(), 20);
    // With a lag of 2, two of 6's rows were written before it ended: it stays.
    let written = revise(
        &only(|c| {
            c.min_track_s = 2.1;
            c.report_lag_s = 2.0 / 7.0;
        }),
        &frames,
    );
    assert_eq!(written.iter().filter(|(_, f)| ids(f).contains(&6)).count(), 4);
}

#[test]
fn the_statistics_count_what_changed() {
    // 2 is born at frame 4 (3 rows backfilled) and merges into 1 at frame 6 after standing
    // 0.5 m from it: 4 duplicates (frames 1-4; 1 is missing in frame 5), then its one row
    // left is withdrawn as a fragment; 7, born at 1, is re-identified as 3 at frame 6 (5 rows
    // renamed); 1's frame 5 is interpolated.
    let mut frames = Vec::new();
    for f in 1..=6u32 {
        let mut rows = vec![(if f == 6 { 3 } else { 7 }, 9.0, f as f64)];
        if f != 5 {
            rows.push((1, 0.0, 0.0));
        }
        if (4..=5).contains(&f) {
            rows.push((2, 0.5, 0.0));
        }
        let mut events = Vec::new();
        if f == 4 {
            events.push((EventKind::Birth, 2, None));
        }
        if f == 6 {
            events.push((EventKind::Merge, 2, Some(1)));
            events.push((EventKind::Reidentify, 3, Some(7)));
        }
        frames.push(output(&rows, &events));
    }
    let c = only(|c| {
        c.backfill_s = 0.5;
        c.fill_gap_s = 0.9;
        c.duplicate_s = 1.5;
        c.duplicate_gate_m = 1.0;
        c.min_track_s = 2.1;
    });
    let (_, s) = revise_counted(&c, &frames);
    assert_eq!(
        (
            s.backfilled_rows,
            s.duplicate_rows,
            s.withdrawn_pedestrians,
            s.withdrawn_rows,
            s.renamed_rows,
            s.interpolated_rows,
            s.rename_collisions,
        ),
        (3, 4, 1, 1, 5, 1, 0),
        "{s:?}"
    );
}

#[test]
fn a_merge_into_a_pedestrian_re_identified_in_the_same_frame_still_withdraws_the_duplicate() {
    // 5 stands beside 4; in frame 4 the fuser merges 5 into 4, then re-identifies 4 as 2.
    let mut frames: Vec<FrameOutput> = (1..=3u32)
        .map(|f| output(&[(4, 0.0, f as f64), (5, 0.2, f as f64)], &[]))
        .collect();
    frames.push(output(
        &[(2, 0.0, 4.0)],
        &[(EventKind::Merge, 5, Some(4)), (EventKind::Reidentify, 2, Some(4))],
    ));
    let written = revise(
        &only(|c| {
            c.duplicate_s = 1.5;
            c.duplicate_gate_m = 1.0;
        }),
        &frames,
    );
    for (_, f) in &written {
        assert_eq!(ids(f), [2], "frame {}", f.frame);
    }
}

#[test]
fn the_default_lag_renames_every_row_of_a_pedestrian_re_identified_at_the_end_of_the_window() {
    // Born at frame 4 (rows backfilled before), re-identified at the last frame the
    // re-identification window allows: at PETS 2009's rate and at a third of it, the lag (a
    // time) covers the window and the backfill (times too).
    for fps in [7.0, 7.0 / 3.0] {
        let c = FuserConfig {
            fps,
            ..FuserConfig::default()
        };
        let within = |s: f64| (s * fps + 1e-6).floor() as u32;
        let decided = 4 + within(c.reid_window_s);
        let frames: Vec<FrameOutput> = (1..=decided + 5)
            .map(|f| {
                let rows = match f {
                    f if f < 4 => vec![],
                    f if f < decided => vec![(7, 1.0, f as f64)],
                    _ => vec![(3, 1.0, f as f64)],
                };
                let events = match f {
                    4 => vec![(EventKind::Birth, 7, None)],
                    f if f == decided => vec![(EventKind::Reidentify, 3, Some(7))],
                    _ => vec![],
                };
                output(&rows, &events)
            })
            .collect();
        let (written, stats) = revise_counted(&c, &frames);
        assert_eq!(written.len() as u32, decided + 5);
        let backfilled = within(c.backfill_s).min(3);
        for (_, f) in &written {
            let expected: &[u32] = if f.frame + backfilled >= 4 { &[3] } else { &[] };
            assert_eq!(ids(f), expected, "{fps} frames/s, frame {}", f.frame);
        }
        assert_eq!(stats.backfilled_rows, backfilled as u64, "{fps} frames/s");
        assert!(backfilled > 0, "{fps} frames/s");
    }
}

#[test]
fn a_row_renamed_onto_one_the_old_id_already_has_is_dropped_and_counted() {
    // 3 is last seen in frames 1-2; 7 is born at frame 4, written from frame 1 (backfill),
    // and re-identified as 3 at frame 6: frames 1-2 keep 3's own rows.
    let frames = [
        output(&[(3, 0.0, 0.0)], &[]),
        output(&[(3, 0.0, 0.0)], &[]),
        output(&[], &[]),
        output(&[(7, 0.3, 0.0)], &[(EventKind::Birth, 7, None)]),
        output(&[(7, 0.3, 0.0)], &[]),
        output(&[(3, 0.3, 0.0)], &[(EventKind::Reidentify, 3, Some(7))]),
    ];
    let c = only(|c| c.backfill_s = 0.5);
    let (written, stats) = revise_counted(&c, &frames);
    for (_, f) in &written {
        assert_eq!(ids(f), [3], "frame {}", f.frame);
        assert_eq!(box_ids(f), [3], "frame {}", f.frame);
    }
    assert_eq!(written[0].1.tracks[0].x, 0.0, "3's own row kept");
    assert_eq!(written[2].1.tracks[0].x, 0.3, "7's backfilled row renamed");
    assert_eq!((stats.renamed_rows, stats.rename_collisions), (3, 2));
}
