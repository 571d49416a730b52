//! The geometry behind the bird's-eye plot: which part of the ground it shows, paths clipped
//! to it, where the scorer's errors happened, and which id labels fit without piling up.

use std::collections::{BTreeMap, HashMap};

use crowdtrack_shared::annotations::TrackTable;
use crowdtrack_shared::eval::{MotEvent, MotEventKind};

/// A point on the ground, metres.
pub type Point = (f64, f64);

/// Each id's positions in frame order, split where the id is absent for more than
/// [`MAX_GAP`] frames (so a reappearing id draws no line across the plot).
pub type Paths = BTreeMap<i64, Vec<Vec<Point>>>;

/// Frames an id may be absent before its path is broken.
pub const MAX_GAP: u32 = 3;

/// A rectangle of the ground, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Extent {
    /// The bounding box of `points`, or `None` without any.
    pub fn of<'a>(points: impl IntoIterator<Item = &'a Point>) -> Option<Extent> {
        let mut e: Option<Extent> = None;
        for &(x, y) in points {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            let n = e.get_or_insert(Extent {
                x0: x,
                y0: y,
                x1: x,
                y1: y,
            });
            (n.x0, n.y0, n.x1, n.y1) = (n.x0.min(x), n.y0.min(y), n.x1.max(x), n.y1.max(y));
        }
        e
    }

    /// From a manifest's `[x0, y0, x1, y1]`.
    pub fn from_area(a: [f64; 4]) -> Extent {
        Extent {
            x0: a[0],
            y0: a[1],
            x1: a[2],
            y1: a[3],
        }
    }

    /// Grown by `m` metres on every side.
    pub fn grow(self, m: f64) -> Extent {
        Extent {
            x0: self.x0 - m,
            y0: self.y0 - m,
            x1: self.x1 + m,
            y1: self.y1 + m,
        }
    }

    pub fn contains(&self, p: Point) -> bool {
        (self.x0..=self.x1).contains(&p.0) && (self.y0..=self.y1).contains(&p.1)
    }

    pub fn centre(&self) -> Point {
        ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0)
    }

    /// Widened about its centre along one axis so that it maps onto `w x h` pixels at the same
    /// scale on both axes.
    pub fn fit_aspect(self, w: f64, h: f64) -> Extent {
        let (sx, sy) = ((self.x1 - self.x0) / w, (self.y1 - self.y0) / h);
        let mut e = self;
        if sx > sy {
            let extra = (sx * h - (self.y1 - self.y0)) / 2.0;
            (e.y0, e.y1) = (self.y0 - extra, self.y1 + extra);
        } else {
            let extra = (sy * w - (self.x1 - self.x0)) / 2.0;
            (e.x0, e.x1) = (self.x0 - extra, self.x1 + extra);
        }
        e
    }
}

/// Each id's ground positions of `table` as paths.
pub fn paths(table: &TrackTable) -> Paths {
    let mut by_id: BTreeMap<i64, Vec<(u32, Point)>> = BTreeMap::new();
    for r in table.rows() {
        if let Some(g) = r.ground {
            by_id.entry(r.id).or_default().push((r.frame, (g.x, g.y)));
        }
    }
    by_id
        .into_iter()
        .map(|(id, mut v)| {
            v.sort_by_key(|p| p.0);
            let mut parts: Vec<Vec<Point>> = Vec::new();
            let mut last = None;
            for (f, p) in v {
                match (parts.last_mut(), last) {
                    (Some(part), Some(l)) if f - l <= MAX_GAP => part.push(p),
                    _ => parts.push(vec![p]),
                }
                last = Some(f);
            }
            (id, parts)
        })
        .collect()
}

/// The ground the plot shows: the truth's extent (where the people walk) plus `margin`
/// metres; without truth, the sequence's tracked `area`, else the tracks' extent. Cameras,
/// stray tracks and an area wider than the walking do not widen it.
pub fn plot_extent(truth: &Paths, tracks: &Paths, area: Option<Extent>, margin: f64) -> Extent {
    let points = |p: &Paths| Extent::of(p.values().flatten().flatten().collect::<Vec<_>>());
    match points(truth).or(area).or_else(|| points(tracks)) {
        Some(e) => e.grow(margin),
        None => Extent {
            x0: -10.0,
            y0: -10.0,
            x1: 10.0,
            y1: 10.0,
        },
    }
}

/// The parts of polyline `path` inside `e` (Liang-Barsky on each segment), as polylines.
pub fn clip_path(path: &[Point], e: &Extent) -> Vec<Vec<Point>> {
    let mut out: Vec<Vec<Point>> = Vec::new();
    let mut open = false;
    if path.len() == 1 {
        if e.contains(path[0]) {
            out.push(vec![path[0]]);
        }
        return out;
    }
    for seg in path.windows(2) {
        let Some((a, b)) = clip_segment(seg[0], seg[1], e) else {
            open = false;
            continue;
        };
        match out.last_mut() {
            Some(line) if open && line.last() == Some(&a) => line.push(b),
            _ => out.push(vec![a, b]),
        }
        // The line goes on only if this segment ended inside, unclipped.
        open = b == seg[1];
    }
    out
}

fn clip_segment(a: Point, b: Point, e: &Extent) -> Option<(Point, Point)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - e.x0), (dx, e.x1 - a.0), (-dy, a.1 - e.y0), (dy, e.y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// Where the scorer's errors happened on the ground.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErrorMarks {
    /// Truth positions with no track within the gate.
    pub misses: Vec<Point>,
    /// Track positions with no truth within the gate.
    pub false_positives: Vec<Point>,
    /// Truth positions where the person's track id changed.
    pub switches: Vec<Point>,
}

/// The positions of `events`' misses, false positives and switches, looked up in the tables
/// the events came from (rows without a ground position are skipped).
pub fn error_marks(events: &[MotEvent], truth: &TrackTable, tracks: &TrackTable) -> ErrorMarks {
    let index = |t: &TrackTable| -> HashMap<(u32, i64), Point> {
        let mut m = HashMap::new();
        for r in t.rows() {
            if let Some(g) = r.ground {
                m.entry((r.frame, r.id)).or_insert((g.x, g.y));
            }
        }
        m
    };
    let (at_truth, at_track) = (index(truth), index(tracks));
    let mut marks = ErrorMarks::default();
    for e in events {
        let (list, at) = match e.kind {
            MotEventKind::Match => continue,
            MotEventKind::Miss => (&mut marks.misses, e.object.and_then(|o| at_truth.get(&(e.frame, o)))),
            MotEventKind::Switch => (&mut marks.switches, e.object.and_then(|o| at_truth.get(&(e.frame, o)))),
            MotEventKind::FalsePositive => (
                &mut marks.false_positives,
                e.hyp.and_then(|h| at_track.get(&(e.frame, h))),
            ),
        };
        if let Some(&p) = at {
            list.push(p);
        }
    }
    marks
}

/// A label's rectangle in pixels: left, top, width, height.
pub type LabelRect = (i32, i32, i32, i32);

/// Chooses, for each wanted label (its candidate rectangles, best first), the first candidate
/// that stays inside `bounds` (x0, y0, x1, y1) and clear of every label already placed (with
/// `gap` pixels between); labels that fit nowhere are left out. Earlier labels win.
pub fn place_labels(wanted: &[Vec<LabelRect>], bounds: (i32, i32, i32, i32), gap: i32) -> Vec<Option<LabelRect>> {
    let mut placed: Vec<LabelRect> = Vec::new();
    let clear = |r: &LabelRect, placed: &[LabelRect]| {
        placed.iter().all(|p| {
            r.0 + r.2 + gap <= p.0 || p.0 + p.2 + gap <= r.0 || r.1 + r.3 + gap <= p.1 || p.1 + p.3 + gap <= r.1
        })
    };
    let inside = |r: &LabelRect| r.0 >= bounds.0 && r.1 >= bounds.1 && r.0 + r.2 <= bounds.2 && r.1 + r.3 <= bounds.3;
    wanted
        .iter()
        .map(|candidates| {
            let chosen = candidates.iter().copied().find(|r| inside(r) && clear(r, &placed));
            placed.extend(chosen);
            chosen
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crowdtrack_shared::annotations::TrackRow;
    use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate_events};
    use crowdtrack_shared::geometry::GroundPoint;

    fn at(frame: u32, id: i64, x: f64, y: f64) -> TrackRow {
        TrackRow::with_ground(frame, id, GroundPoint::new(x, y))
    }

    #[test]
    fn the_plot_covers_the_truth_but_not_strays_or_a_wider_area() {
        // People walk in x 0..28, y -2..24; a stray track 30 m off.
        let truth = TrackTable::from_rows(vec![at(1, 1, 0.0, -2.0), at(2, 1, 28.0, 24.0)]);
        let tracks = TrackTable::from_rows(vec![at(1, 5, 1.0, 1.0), at(1, 6, 60.0, -30.0)]);
        let e = plot_extent(&paths(&truth), &paths(&tracks), None, 1.0);
        assert_eq!(
            e,
            Extent {
                x0: -1.0,
                y0: -3.0,
                x1: 29.0,
                y1: 25.0
            }
        );
        // A tracked area wider than the walking does not widen it; without truth it is shown.
        let area = Extent::from_area([-4.0, 0.0, 40.0, 10.0]);
        assert_eq!(plot_extent(&paths(&truth), &paths(&tracks), Some(area), 1.0), e);
        let none = TrackTable::default();
        let e = plot_extent(&paths(&none), &paths(&tracks), Some(area), 1.0);
        assert_eq!(
            e,
            Extent {
                x0: -5.0,
                y0: -1.0,
                x1: 41.0,
                y1: 11.0
            }
        );
        // Without either, the tracks'.
        let e = plot_extent(&paths(&none), &paths(&tracks), None, 1.0);
        assert_eq!(
            e,
            Extent {
                x0: 0.0,
                y0: -31.0,
                x1: 61.0,
                y1: 2.0
            }
        );
        // Equal scales: 30 x 28 m onto 600 x 300 px widens x to 56 m.
        let f = Extent {
            x0: -1.0,
            y0: -3.0,
            x1: 29.0,
            y1: 25.0,
        }
        .fit_aspect(600.0, 300.0);
        assert!(
            (f.x1 - f.x0 - 56.0).abs() < 1e-9 && (f.y1 - f.y0 - 28.0).abs() < 1e-9,
            "{f:?}"
        );
        assert!(!f.contains((60.0, -30.0)));
    }

    #[test]
    fn paths_are_clipped_to_the_plot_and_broken_at_long_gaps() {
        let e = Extent {
            x0: 0.0,
            y0: 0.0,
            x1: 10.0,
            y1: 10.0,
        };
        let path = [(5.0, 5.0), (15.0, 5.0), (15.0, 8.0), (5.0, 8.0), (6.0, 9.0)];
        assert_eq!(
            clip_path(&path, &e),
            vec![vec![(5.0, 5.0), (10.0, 5.0)], vec![(10.0, 8.0), (5.0, 8.0), (6.0, 9.0)]]
        );
        assert!(clip_path(&[(20.0, 20.0), (30.0, 20.0)], &e).is_empty());
        let t = TrackTable::from_rows(vec![at(1, 1, 0.0, 0.0), at(2, 1, 1.0, 0.0), at(9, 1, 2.0, 0.0)]);
        assert_eq!(paths(&t)[&1], vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(2.0, 0.0)]]);
    }

    #[test]
    fn error_marks_sit_where_the_scorer_found_the_errors() {
        let truth = TrackTable::from_rows(vec![at(1, 1, 0.0, 0.0), at(2, 1, 0.5, 0.0), at(3, 1, 1.0, 0.0)]);
        let tracks = TrackTable::from_rows(vec![at(1, 10, 0.1, 0.0), at(2, 10, 3.5, 0.0), at(3, 20, 1.2, 0.0)]);
        let (m, events) = evaluate_events(
            &truth,
            &tracks,
            &Measure::Euclidean { max_m: 1.0 },
            &EvalOptions::default(),
        )
        .unwrap();
        let marks = error_marks(&events, &truth, &tracks);
        assert_eq!(marks.misses, vec![(0.5, 0.0)]);
        assert_eq!(marks.false_positives, vec![(3.5, 0.0)]);
        assert_eq!(marks.switches, vec![(1.0, 0.0)]);
        assert_eq!(
            (marks.misses.len(), marks.false_positives.len(), marks.switches.len()),
            (
                m.num_misses as usize,
                m.num_false_positives as usize,
                m.num_switches as usize
            )
        );
    }

    #[test]
    fn labels_do_not_pile_up() {
        let bounds = (0, 0, 100, 100);
        let wanted = vec![
            vec![(10, 10, 20, 10)],
            // Overlaps the first: its second choice is taken.
            vec![(15, 12, 20, 10), (15, 30, 20, 10)],
            // Overlaps both and has no other place: left out.
            vec![(12, 14, 20, 10)],
            // Outside the plot: left out.
            vec![(95, 50, 20, 10)],
        ];
        assert_eq!(
            place_labels(&wanted, bounds, 2),
            vec![Some((10, 10, 20, 10)), Some((15, 30, 20, 10)), None, None]
        );
    }
}
