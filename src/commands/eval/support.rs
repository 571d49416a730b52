//! `crowdtrack eval --links`: where a fused run's errors come from. Every reported row is
//! classed by how many views supported it that frame (the run's `links.csv`), and every miss by
//! what stood near it: a false positive within twice the threshold (the person was tracked but
//! placed too far off), another object's match within the threshold (one pedestrian covering
//! two people), or nothing (nobody tracked there).

use std::collections::{HashMap, HashSet};
use std::path::Path;

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::TrackTable;
use crowdtrack_shared::eval::{MotEvent, MotEventKind};
use crowdtrack_shared::geometry::GroundPoint;
use serde::Serialize;

/// How many views supported each pedestrian in each frame: `(frame, pedestrian) -> views`.
pub type Support = HashMap<(u32, i64), usize>;

/// The reported rows supported by one number of views, and how many of them matched nobody.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SupportRow {
    pub views: usize,
    pub rows: u64,
    pub false_positives: u64,
}

/// What stood near each missed object.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MissCauses {
    /// A false positive within twice the threshold: tracked, placed too far off.
    pub misplaced: u64,
    /// Otherwise, a hypothesis matched to another object within the threshold: covered by
    /// someone else's pedestrian.
    pub covered: u64,
    /// Nothing within those distances.
    pub untracked: u64,
}

/// The breakdown of one evaluation.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SupportBreakdown {
    /// By number of supporting views, fewest first (0: no link that frame: coasting, or an id
    /// the revision renamed).
    pub by_views: Vec<SupportRow>,
    pub misses: MissCauses,
}

/// Reads a run's `links.csv` (`frame,pedestrian,view,track`, one row per usable link).
pub fn read_links(path: &Path) -> anyhow::Result<Support> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading links {}", path.display()))?;
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.trim() == "frame,pedestrian,view,track" => {}
        _ => bail!(
            "{}:1: not a links table (expected the header frame,pedestrian,view,track, as a run's links.csv)",
            path.display()
        ),
    }
    let mut views: HashMap<(u32, i64), HashSet<&str>> = HashMap::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed = match fields.as_slice() {
            [f, p, v, t] => f
                .parse::<u32>()
                .ok()
                .zip(p.parse::<i64>().ok())
                .filter(|_| !v.is_empty() && t.parse::<i64>().is_ok())
                .map(|(f, p)| (f, p, *v)),
            _ => None,
        };
        let Some((frame, pedestrian, view)) = parsed else {
            bail!(
                "{}:{}: expected frame,pedestrian,view,track (integers and a view name), got {line:?}",
                path.display(),
                i + 1
            );
        };
        views.entry((frame, pedestrian)).or_default().insert(view);
    }
    Ok(views.into_iter().map(|(k, v)| (k, v.len())).collect())
}

/// The breakdown of `events` (the matching of `hyp` against `gt` on the ground within
/// `threshold_m`) by the views in `support`.
pub fn breakdown(
    gt: &TrackTable,
    hyp: &TrackTable,
    events: &[MotEvent],
    support: &Support,
    threshold_m: f64,
) -> SupportBreakdown {
    let mut by_views: Vec<SupportRow> = Vec::new();
    let mut misses = MissCauses::default();
    let mut start = 0;
    while start < events.len() {
        let frame = events[start].frame;
        let end = start + events[start..].iter().take_while(|e| e.frame == frame).count();
        let here = &events[start..end];
        start = end;
        let at = |table: &TrackTable, id: i64| -> Option<GroundPoint> {
            table.frame(frame).iter().find(|r| r.id == id).and_then(|r| r.ground)
        };
        for e in here {
            let Some(h) = e.hyp else { continue };
            let views = support.get(&(frame, h)).copied().unwrap_or(0);
            if by_views.len() <= views {
                by_views.resize_with(views + 1, SupportRow::default);
            }
            let row = &mut by_views[views];
            row.rows += 1;
            if e.kind == MotEventKind::FalsePositive {
                row.false_positives += 1;
            }
        }
        for e in here.iter().filter(|e| e.kind == MotEventKind::Miss) {
            let Some(o) = e.object.and_then(|o| at(gt, o)) else {
                continue;
            };
            let near = |kinds: &[MotEventKind], within: f64| {
                here.iter()
                    .filter(|x| kinds.contains(&x.kind))
                    .filter_map(|x| at(hyp, x.hyp?))
                    .any(|p| p.distance(&o) <= within)
            };
            if near(&[MotEventKind::FalsePositive], 2.0 * threshold_m) {
                misses.misplaced += 1;
            } else if near(&[MotEventKind::Match, MotEventKind::Switch], threshold_m) {
                misses.covered += 1;
            } else {
                misses.untracked += 1;
            }
        }
    }
    for (views, row) in by_views.iter_mut().enumerate() {
        row.views = views;
    }
    SupportBreakdown { by_views, misses }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crowdtrack_shared::annotations::TrackRow;
    use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate_events};

    fn at(frame: u32, id: i64, x: f64, y: f64) -> TrackRow {
        TrackRow::with_ground(frame, id, GroundPoint::new(x, y))
    }

    #[test]
    fn rows_are_classed_by_their_views_and_misses_by_what_stood_near() {
        // Frame 1: object 1 matched by 10 (three views); object 2 missed, 20 (one view) stands
        // 1.5 m off it: misplaced. Frame 2: objects 1 and 2 stand 0.6 m apart and only 10 covers
        // them (two views); object 3 has nothing near.
        let gt = TrackTable::from_rows(vec![
            at(1, 1, 0.0, 0.0),
            at(1, 2, 5.0, 0.0),
            at(2, 1, 0.0, 0.0),
            at(2, 2, 0.6, 0.0),
            at(2, 3, 9.0, 9.0),
        ]);
        let hyp = TrackTable::from_rows(vec![at(1, 10, 0.1, 0.0), at(1, 20, 5.0, 1.5), at(2, 10, 0.1, 0.0)]);
        let measure = Measure::Euclidean { max_m: 1.0 };
        let (_, events) = evaluate_events(&gt, &hyp, &measure, &EvalOptions::default()).unwrap();
        let support: Support = [((1, 10), 3), ((1, 20), 1), ((2, 10), 2)].into_iter().collect();
        let b = breakdown(&gt, &hyp, &events, &support, 1.0);
        let rows: Vec<(usize, u64, u64)> = b
            .by_views
            .iter()
            .map(|r| (r.views, r.rows, r.false_positives))
            .collect();
        assert_eq!(rows, vec![(0, 0, 0), (1, 1, 1), (2, 1, 0), (3, 1, 0)]);
        assert_eq!(
            b.misses,
            MissCauses {
                misplaced: 1,
                covered: 1,
                untracked: 1
            }
        );
    }

    #[test]
    fn links_are_read_per_frame_and_pedestrian_and_bad_rows_named() {
        let dir = std::env::temp_dir().join(format!("ct-links-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("links.csv");
        std::fs::write(
            &good,
            "frame,pedestrian,view,track\n6,1,View_001,1\n6,1,View_002,14\n6,2,View_001,2\n6,1,View_002,15\n",
        )
        .unwrap();
        let s = read_links(&good).unwrap();
        assert_eq!((s[&(6, 1)], s[&(6, 2)], s.len()), (2, 1, 2));
        let bad = dir.join("bad.csv");
        std::fs::write(&bad, "frame,pedestrian,view,track\n6,1,View_001,1\n7,x,View_001,1\n").unwrap();
        let e = read_links(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.csv:3:"), "{e}");
        std::fs::write(&bad, "frame,id,x,y\n").unwrap();
        assert!(read_links(&bad).unwrap_err().to_string().contains("not a links table"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
