//! Where every person is in every frame: ground position (metres), walking direction and the
//! phase of the walking cycle, from a real ground truth or from an ORCA crowd.

use std::collections::BTreeMap;

use crowd_sim::orca::{AgentParams, Simulator, Vec2};
use crowdtrack_shared::annotations::TrackTable;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::SynthError;
use crate::scene::Occluder;

// The ground rectangle belongs to the scene; named here too, as crowds are kept in one.
pub use crate::scene::Area;

/// Ground distance of one full walking cycle (two steps), metres.
pub const STRIDE_CYCLE_M: f64 = 1.3;
/// Below this speed (m/s) a person counts as standing: legs together, heading kept.
pub const STANDING_SPEED: f64 = 0.25;
/// Gaps in a ground truth track up to this many frames are bridged by linear interpolation.
pub const MAX_GAP_FRAMES: u32 = 4;

/// One person in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundPose {
    /// Position on the ground plane, metres.
    pub x: f64,
    pub y: f64,
    /// Walking direction, radians from the x axis.
    pub heading: f64,
    /// Phase of the walking cycle, radians (advances 2 pi per [`STRIDE_CYCLE_M`]).
    pub phase: f64,
    /// Ground speed, m/s.
    pub speed: f64,
}

/// A person's contiguous stretch of frames (a person leaving and re-entering has several).
#[derive(Clone, Debug, PartialEq)]
pub struct PersonTrack {
    pub id: i64,
    /// Frame of `poses[0]`, 1-based.
    pub first_frame: u32,
    pub poses: Vec<GroundPose>,
}

impl PersonTrack {
    /// The pose at `frame`, if the person is present then.
    pub fn at(&self, frame: u32) -> Option<&GroundPose> {
        frame
            .checked_sub(self.first_frame)
            .and_then(|k| self.poses.get(k as usize))
    }
}

/// Every person's trajectory over frames `1..=frames`.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectories {
    pub frames: u32,
    pub fps: f64,
    pub people: Vec<PersonTrack>,
}

impl Trajectories {
    /// The people present at `frame`: (track index, pose).
    pub fn at(&self, frame: u32) -> impl Iterator<Item = (usize, &GroundPose)> {
        self.people
            .iter()
            .enumerate()
            .filter_map(move |(i, p)| p.at(frame).map(|g| (i, g)))
    }

    /// Every ground position of every person (for coverage checks).
    pub fn positions(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        self.people.iter().flat_map(|p| p.poses.iter().map(|g| [g.x, g.y]))
    }

    /// The same motion seen at every `step`-th frame (frames 1, 1 + step, ...), renumbered
    /// from 1, at `fps / step`: the motion is subsampled, not slowed, so a low-rate sequence
    /// keeps real walking speeds. A stretch with no sampled frame is left out.
    pub fn every(&self, step: u32) -> Trajectories {
        let step = step.max(1);
        let kept = |f: u32| (f - 1).is_multiple_of(step);
        let people = self
            .people
            .iter()
            .filter_map(|p| {
                let frames = p.first_frame..p.first_frame + p.poses.len() as u32;
                let first = frames.clone().find(|&f| kept(f))?;
                Some(PersonTrack {
                    id: p.id,
                    first_frame: (first - 1) / step + 1,
                    poses: frames
                        .zip(&p.poses)
                        .filter(|(f, _)| kept(*f))
                        .map(|(_, g)| *g)
                        .collect(),
                })
            })
            .collect();
        Trajectories {
            frames: self.frames.div_ceil(step),
            fps: self.fps / step as f64,
            people,
        }
    }

    /// Number of distinct ids.
    pub fn num_ids(&self) -> usize {
        let mut ids: Vec<i64> = self.people.iter().map(|p| p.id).collect();
        ids.sort_unstable();
        ids.dedup();
        ids.len()
    }
}

/// Trajectories from a ground truth with ground positions in metres (MOTChallenge world columns,
/// `frame,id,x,y` CSV, or boxes already projected to the ground). Positions are smoothed over 5
/// frames (annotated feet jitter by about 0.1 m), gaps up to [`MAX_GAP_FRAMES`] interpolated;
/// the smoothed positions are what is rendered and written as ground truth. Frames after
/// `max_frames` are dropped.
pub fn from_ground_table(
    table: &TrackTable,
    source_name: &str,
    max_frames: Option<u32>,
    fps: f64,
) -> Result<Trajectories, SynthError> {
    let mut by_id: BTreeMap<i64, Vec<(u32, f64, f64)>> = BTreeMap::new();
    for r in table.rows() {
        if let Some(g) = r.ground
            && max_frames.is_none_or(|m| r.frame <= m)
        {
            by_id.entry(r.id).or_default().push((r.frame, g.x, g.y));
        }
    }
    if by_id.is_empty() {
        return Err(SynthError::NoPeople {
            source_name: source_name.into(),
        });
    }
    let mut people = Vec::new();
    let mut last = 0;
    for (id, mut rows) in by_id {
        rows.sort_by_key(|r| r.0);
        rows.dedup_by_key(|r| r.0);
        let mut segment: Vec<(u32, f64, f64)> = Vec::new();
        for r in rows {
            if let Some(&(f, x, y)) = segment.last() {
                let gap = r.0 - f;
                if gap > MAX_GAP_FRAMES + 1 {
                    people.push(track_from_positions(id, &segment, fps));
                    segment.clear();
                } else {
                    for k in 1..gap {
                        let t = k as f64 / gap as f64;
                        segment.push((f + k, x + (r.1 - x) * t, y + (r.2 - y) * t));
                    }
                }
            }
            last = last.max(r.0);
            segment.push(r);
        }
        people.push(track_from_positions(id, &segment, fps));
    }
    Ok(Trajectories {
        frames: max_frames.unwrap_or(last).min(last),
        fps,
        people,
    })
}

fn track_from_positions(id: i64, rows: &[(u32, f64, f64)], fps: f64) -> PersonTrack {
    let n = rows.len();
    let smooth: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 2).min(n - 1));
            let k = (b - a + 1) as f64;
            let sx: f64 = rows[a..=b].iter().map(|r| r.1).sum();
            let sy: f64 = rows[a..=b].iter().map(|r| r.2).sum();
            [sx / k, sy / k]
        })
        .collect();
    PersonTrack {
        id,
        first_frame: rows[0].0,
        poses: poses_from_positions(&smooth, fps, None),
    }
}

/// Headings, speeds and walking phases of a sampled path (one position per frame); `initial`
/// is the heading to use while the person stands before first moving.
fn poses_from_positions(p: &[[f64; 2]], fps: f64, initial: Option<f64>) -> Vec<GroundPose> {
    let n = p.len();
    let mut out = Vec::with_capacity(n);
    let velocity = |i: usize| {
        let (a, b) = (i.saturating_sub(2), (i + 2).min(n - 1));
        if a == b {
            return [0.0, 0.0];
        }
        let dt = (b - a) as f64 / fps;
        [(p[b][0] - p[a][0]) / dt, (p[b][1] - p[a][1]) / dt]
    };
    // Until the person first moves, face the direction of their first movement.
    let first_heading = (0..n)
        .map(velocity)
        .find(|v| v[0].hypot(v[1]) > STANDING_SPEED)
        .map(|v| v[1].atan2(v[0]));
    let mut heading = initial.or(first_heading).unwrap_or(0.0);
    let mut walked = 0.0;
    for i in 0..n {
        if i > 0 {
            walked += (p[i][0] - p[i - 1][0]).hypot(p[i][1] - p[i - 1][1]);
        }
        let v = velocity(i);
        let speed = v[0].hypot(v[1]);
        if speed > STANDING_SPEED {
            heading = v[1].atan2(v[0]);
        }
        out.push(GroundPose {
            x: p[i][0],
            y: p[i][1],
            heading,
            phase: walked / STRIDE_CYCLE_M * std::f64::consts::TAU,
            speed,
        });
    }
    out
}

/// What to simulate: `count` people kept in `area`; each enters at a random point of its edge,
/// walks (ORCA, avoiding the others and the occluders) to a random point of another edge and
/// leaves; whoever leaves is replaced by a newcomer with a new id.
#[derive(Clone, Debug)]
pub struct CrowdSpec {
    pub count: usize,
    pub area: Area,
    pub frames: u32,
    pub fps: f64,
    pub seed: u64,
}

/// ORCA sub-steps per frame (PETS runs at 7 fps: 36 ms steps keep ORCA smooth).
const SUBSTEPS: u32 = 4;
/// A person's radius for collision avoidance, metres.
const BODY_RADIUS: f32 = 0.3;

struct Walker {
    id: i64,
    goal: Vec2,
    pref_speed: f32,
    first_frame: u32,
    path: Vec<[f64; 2]>,
    heading: f64,
}

/// Simulates a crowd with ORCA (the crowd-sim crate's RVO2): a deterministic function of `spec`.
pub fn simulate_crowd(spec: &CrowdSpec, occluders: &[Occluder]) -> Result<Trajectories, SynthError> {
    if spec.count == 0 {
        return Err(SynthError::BadArgument(
            "--crowd: the crowd needs at least 1 person".into(),
        ));
    }
    let a = spec.area;
    if (spec.count as f64) > (a.x1 - a.x0) * (a.y1 - a.y0) {
        return Err(SynthError::BadArgument(format!(
            "--crowd {}: too many people for a {:.0} x {:.0} m area (at most one per square metre)",
            spec.count,
            a.x1 - a.x0,
            a.y1 - a.y0
        )));
    }
    let mut rng = StdRng::seed_from_u64(spec.seed ^ 0x5EED_C20D);
    let params = AgentParams {
        neighbor_dist: 5.0,
        max_neighbors: 10,
        time_horizon: 2.0,
        time_horizon_obst: 1.0,
        radius: BODY_RADIUS,
        max_speed: 2.0,
    };
    let dt = (1.0 / (spec.fps * SUBSTEPS as f64)) as f32;
    let mut sim = Simulator::new(dt, params);
    for o in occluders {
        let (cx, cy, r) = (o.x as f32, o.y as f32, o.footprint_radius() as f32);
        let octagon: Vec<Vec2> = (0..8)
            .map(|k| {
                let t = k as f32 * std::f32::consts::TAU / 8.0;
                Vec2::new(cx + r * t.cos(), cy + r * t.sin())
            })
            .collect();
        sim.add_obstacle(&octagon);
    }
    sim.process_obstacles();

    let edge_point = |rng: &mut StdRng, side: u32, out: f64| -> [f64; 2] {
        let t = rng.random_range(0.05..0.95);
        match side {
            0 => [a.x0 + t * (a.x1 - a.x0), a.y0 - out],
            1 => [a.x1 + out, a.y0 + t * (a.y1 - a.y0)],
            2 => [a.x0 + t * (a.x1 - a.x0), a.y1 + out],
            _ => [a.x0 - out, a.y0 + t * (a.y1 - a.y0)],
        }
    };
    let free = |sim: &Simulator, p: [f64; 2], skip: usize| {
        (0..sim.num_agents()).all(|j| {
            j == skip || {
                let q = sim.position(j);
                (q.x as f64 - p[0]).hypot(q.y as f64 - p[1]) > 2.5 * BODY_RADIUS as f64
            }
        }) && occluders
            .iter()
            .all(|o| (o.x - p[0]).hypot(o.y - p[1]) > o.footprint_radius() + 2.0 * BODY_RADIUS as f64)
    };
    let mut walkers: Vec<Walker> = Vec::with_capacity(spec.count);
    let mut next_id = 1;
    for _ in 0..spec.count {
        // Start inside the area, at a free spot, heading for a random edge.
        let mut p = [0.0, 0.0];
        for _ in 0..200 {
            p = [rng.random_range(a.x0..a.x1), rng.random_range(a.y0..a.y1)];
            if free(&sim, p, usize::MAX) {
                break;
            }
        }
        sim.add_agent(Vec2::new(p[0] as f32, p[1] as f32));
        let side = rng.random_range(0..4u32);
        let g = edge_point(&mut rng, side, 1.0);
        walkers.push(Walker {
            id: next_id,
            goal: Vec2::new(g[0] as f32, g[1] as f32),
            pref_speed: rng.random_range(0.9..1.5),
            first_frame: 1,
            path: vec![p],
            heading: (g[1] - p[1]).atan2(g[0] - p[0]),
        });
        next_id += 1;
    }
    let mut finished: Vec<PersonTrack> = Vec::new();
    for frame in 2..=spec.frames {
        for _ in 0..SUBSTEPS {
            for (i, w) in walkers.iter().enumerate() {
                let to_goal = w.goal - sim.position(i);
                let d = to_goal.abs();
                let v = if d > 1e-6 {
                    to_goal * (w.pref_speed.min(d / dt) / d)
                } else {
                    Vec2::ZERO
                };
                sim.set_pref_velocity(i, v);
            }
            sim.step();
        }
        for (i, w) in walkers.iter_mut().enumerate() {
            let q = sim.position(i);
            w.path.push([q.x as f64, q.y as f64]);
            if (w.goal - q).abs() < 0.5 {
                // Left the area: the track ends; a newcomer enters from a random edge.
                let path = std::mem::take(&mut w.path);
                finished.push(PersonTrack {
                    id: w.id,
                    first_frame: w.first_frame,
                    poses: poses_from_positions(&path, spec.fps, Some(w.heading)),
                });
                let mut p = edge_point(&mut rng, 0, 1.0);
                let mut side = 0;
                for _ in 0..50 {
                    side = rng.random_range(0..4u32);
                    p = edge_point(&mut rng, side, 1.0);
                    if free(&sim, p, i) {
                        break;
                    }
                }
                let exit = (side + rng.random_range(1..4u32)) % 4;
                let g = edge_point(&mut rng, exit, 1.0);
                sim.set_position(i, Vec2::new(p[0] as f32, p[1] as f32));
                sim.set_velocity(i, Vec2::ZERO);
                *w = Walker {
                    id: next_id,
                    goal: Vec2::new(g[0] as f32, g[1] as f32),
                    pref_speed: rng.random_range(0.9..1.5),
                    first_frame: frame + 1,
                    path: Vec::new(),
                    heading: (g[1] - p[1]).atan2(g[0] - p[0]),
                };
                next_id += 1;
            }
        }
    }
    for w in walkers {
        if !w.path.is_empty() {
            finished.push(PersonTrack {
                id: w.id,
                first_frame: w.first_frame,
                poses: poses_from_positions(&w.path, spec.fps, Some(w.heading)),
            });
        }
    }
    // Newcomers join at the next frame, starting where they were placed.
    finished.sort_by_key(|p| p.id);
    Ok(Trajectories {
        frames: spec.frames,
        fps: spec.fps,
        people: finished,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crowdtrack_shared::annotations::TrackRow;
    use crowdtrack_shared::geometry::GroundPoint;

    #[test]
    fn every_kth_frame_keeps_the_motion_and_its_speed() {
        let mut rows = Vec::new();
        for f in 1..=20u32 {
            rows.push(TrackRow::with_ground(f, 1, GroundPoint::new(f as f64 * 0.2, 1.0)));
        }
        // Present at frames 5-6 only: between the samples 4 and 7 of a step of 3.
        for f in 5..=6u32 {
            rows.push(TrackRow::with_ground(f, 2, GroundPoint::new(0.0, 0.0)));
        }
        let t = from_ground_table(&TrackTable::from_rows(rows), "t", None, 7.0).unwrap();
        let e = t.every(3);
        assert_eq!((e.frames, e.fps), (7, 7.0 / 3.0));
        assert_eq!(e.people.len(), 1, "the person between samples is left out");
        for n in 1..=7u32 {
            // Frame n of the subsampled motion is frame 3 (n - 1) + 1 of the source, unchanged.
            let (_, g) = e.at(n).next().unwrap();
            assert_eq!(g, t.at(3 * (n - 1) + 1).next().unwrap().1, "frame {n}");
        }
        assert_eq!(t.every(1), t);
    }

    #[test]
    fn ground_truth_tracks_are_smoothed_bridged_and_split() {
        let mut rows = Vec::new();
        for f in 1..=20u32 {
            if f == 8 || f == 9 {
                continue; // a short gap: bridged
            }
            rows.push(TrackRow::with_ground(f, 7, GroundPoint::new(f as f64 * 0.2, 1.0)));
        }
        rows.push(TrackRow::with_ground(40, 7, GroundPoint::new(0.0, 0.0))); // a long gap: new stretch
        let t = from_ground_table(&TrackTable::from_rows(rows), "t", None, 5.0).unwrap();
        assert_eq!(t.frames, 40);
        assert_eq!(t.people.len(), 2);
        let p = &t.people[0];
        assert_eq!((p.first_frame, p.poses.len()), (1, 20));
        let mid = p.at(10).unwrap();
        assert!((mid.x - 2.0).abs() < 1e-9 && (mid.speed - 1.0).abs() < 1e-9, "{mid:?}");
        assert!(mid.heading.abs() < 1e-9);
        // 0.2 m per frame: the phase advances 2 pi per STRIDE_CYCLE_M.
        let d = p.at(11).unwrap().phase - mid.phase;
        assert!((d - 0.2 / STRIDE_CYCLE_M * std::f64::consts::TAU).abs() < 1e-9);
        assert_eq!(t.people[1].first_frame, 40);
        let limited = from_ground_table(&t_rows(), "t", Some(3), 5.0).unwrap();
        assert_eq!(limited.frames, 3);
        assert!(matches!(
            from_ground_table(&TrackTable::from_rows(vec![]), "empty.txt", None, 5.0),
            Err(SynthError::NoPeople { .. })
        ));
    }

    fn t_rows() -> TrackTable {
        TrackTable::from_rows(
            (1..=10)
                .map(|f| TrackRow::with_ground(f, 1, GroundPoint::new(0.0, 0.0)))
                .collect(),
        )
    }

    #[test]
    fn a_simulated_crowd_keeps_its_count_and_people_cross_the_area() {
        let spec = CrowdSpec {
            count: 12,
            area: Area::square(12.0),
            frames: 150,
            fps: 7.0,
            seed: 3,
        };
        let t = simulate_crowd(&spec, &[]).unwrap();
        for f in [1, 50, 150] {
            assert_eq!(t.at(f).count(), 12, "frame {f}");
        }
        assert!(t.num_ids() > 12, "people left and newcomers came: {}", t.num_ids());
        // Nobody overlaps anybody: ORCA keeps bodies apart.
        for f in 1..=150 {
            let here: Vec<_> = t.at(f).map(|(_, g)| (g.x, g.y)).collect();
            for i in 0..here.len() {
                for j in 0..i {
                    let d = (here[i].0 - here[j].0).hypot(here[i].1 - here[j].1);
                    assert!(d > 0.45, "frame {f}: {d}");
                }
            }
        }
        // Walking speeds are those asked for.
        let speeds: Vec<f64> = t
            .people
            .iter()
            .flat_map(|p| p.poses.iter().skip(3).map(|g| g.speed))
            .collect();
        let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
        assert!((0.8..1.6).contains(&mean), "{mean}");
        assert_eq!(t, simulate_crowd(&spec, &[]).unwrap(), "deterministic");
    }
}
