//! The global tracker of the seed paper's Sec. III.C, one frame at a time: every view's
//! particle sets and the simulator's samples in; every pedestrian's ground position, the
//! feedback for each view's trackers and the fused tracks' boxes in each view out.

use crowdtrack_shared::appearance::SignatureModel;
use crowdtrack_shared::geometry::{BBox, GroundPoint, TsaiCamera};
use crowdtrack_shared::messages::{Appearance, Feedback, GroundSample, Particle, Track, weighted_foot};
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::Serialize;

use crate::config::{Correspondence, FuserConfig};
use crate::estimate::{Estimate, fuse};
use crate::identity::{LinkTable, Pedestrian};
use crate::intersection::{
    AxisSet, PairCounts, PairScratch, PairSettings, WeightedPoint, feet_on_ground, intersect_views,
};
use crate::simulation::SampleIndex;
use crate::view::ViewGeometry;

/// One view's particle sets of a frame: trackers of `per_tracker` consecutive particles, and
/// the colour signatures its tracker sent (of some of those trackers; none without pixels).
#[derive(Clone, Copy, Debug)]
pub struct ViewParticles<'a> {
    pub particles: &'a [Particle],
    pub per_tracker: usize,
    pub signatures: &'a [Appearance],
}

/// The simulator's samples of a frame: pedestrians of `per_pedestrian` consecutive samples.
#[derive(Clone, Copy, Debug)]
pub struct FrameSamples<'a> {
    pub samples: &'a [GroundSample],
    pub per_pedestrian: usize,
}

impl FrameSamples<'_> {
    /// No samples (no simulator, or the first frame).
    pub const NONE: FrameSamples<'static> = FrameSamples {
        samples: &[],
        per_pedestrian: 0,
    };
}

/// A fused track's box in one view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewBox {
    pub id: u32,
    pub bbox: BBox,
}

/// How a frame went.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FrameStats {
    /// View tracks the views reported.
    pub view_tracks: u64,
    /// Of those, how many came with a colour signature (their tracker had a clean view).
    pub signatures: u64,
    /// Pedestrians reported.
    pub reported: u64,
    /// Pedestrians placed by principal-axis intersections (two views or more).
    pub by_axes: u64,
    /// Pedestrians only one view supported: placed by that view's feet.
    pub one_view: u64,
    /// Pedestrians seen by several views whose axes never crossed at a usable angle: placed by
    /// their feet.
    pub parallel_fallback: u64,
    /// Pedestrians reported at their prediction (no view supported them).
    pub coasting: u64,
    /// Pedestrians not reported because views that should see them do not (see
    /// [`FuserConfig::ghost_check`]).
    pub ghosts: u64,
    /// Pedestrians not reported because they have not moved since birth (static clutter, see
    /// [`FuserConfig::static_frames`]).
    pub static_clutter: u64,
    /// Pedestrians not reported because they stood outside the tracked area.
    pub outside_area: u64,
    pub births: u64,
    /// Pedestrians that ended and came back with their id (a track appeared where one had
    /// been lost not long before; with re-identification on, only those it cannot judge).
    pub returns: u64,
    /// Young pedestrians recognised by their colour signature as one that had ended, who took
    /// that one's id (see [`FuserConfig::reid`]).
    pub reidentified: u64,
    pub ends: u64,
    /// Pairs of pedestrians found to be one person (seen by different views) and merged.
    pub merges: u64,
    /// A view track linked to a pedestrian other than the one it had before (identity switch).
    pub relinks: u64,
    /// Links broken because a track drifted from its pedestrian.
    pub link_breaks: u64,
    /// Placements that left out one view's track because it stood away from where the other
    /// views agreed (see [`FuserConfig::reject_outliers`]).
    pub outlier_tracks: u64,
    pub pairs: PairCounts,
    /// What the simulator's term did (Eq. 12): over pedestrians placed with samples, the summed
    /// distance it moved G, ...
    pub sim_shift_sum_m: f64,
    /// ... how many such placements there were, ...
    pub sim_placements: u64,
    /// ... how many it moved by more than 0.1 m, ...
    pub sim_shifts_over_10cm: u64,
    /// ... and the same for placements where the views were unsure (mean w0 below 0.05:
    /// a view without a detection).
    pub weak_vision_placements: u64,
    pub weak_vision_shift_sum_m: f64,
}

impl FrameStats {
    fn add(&mut self, o: &FrameStats) {
        self.view_tracks += o.view_tracks;
        self.signatures += o.signatures;
        self.reported += o.reported;
        self.by_axes += o.by_axes;
        self.one_view += o.one_view;
        self.parallel_fallback += o.parallel_fallback;
        self.coasting += o.coasting;
        self.ghosts += o.ghosts;
        self.static_clutter += o.static_clutter;
        self.outside_area += o.outside_area;
        self.births += o.births;
        self.returns += o.returns;
        self.reidentified += o.reidentified;
        self.ends += o.ends;
        self.merges += o.merges;
        self.relinks += o.relinks;
        self.link_breaks += o.link_breaks;
        self.outlier_tracks += o.outlier_tracks;
        self.pairs.add(&o.pairs);
        self.sim_shift_sum_m += o.sim_shift_sum_m;
        self.sim_placements += o.sim_placements;
        self.sim_shifts_over_10cm += o.sim_shifts_over_10cm;
        self.weak_vision_placements += o.weak_vision_placements;
        self.weak_vision_shift_sum_m += o.weak_vision_shift_sum_m;
    }
}

/// Totals over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RunStats {
    pub frames: u64,
    #[serde(flatten)]
    pub totals: FrameStats,
}

/// What one frame produced; valid until the next call.
#[derive(Clone, Debug, Default)]
pub struct FrameOutput {
    /// Every reported pedestrian, by id: global id, position (m), velocity (m per frame).
    pub tracks: Vec<Track>,
    /// Per view: the fused position of each linked track's pedestrian, for that track.
    pub feedback: Vec<Vec<Feedback>>,
    /// Per view: the reported pedestrians' boxes that fall in the image.
    pub boxes: Vec<Vec<ViewBox>>,
    /// Which view tracks supported which pedestrian this frame.
    pub links: Vec<Link>,
    /// Identity decisions taken this frame, in order.
    pub events: Vec<IdentityEvent>,
    pub stats: FrameStats,
}

/// What happened to an identity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EventKind {
    /// A pedestrian started (from the view track named).
    Birth,
    /// A pedestrian that had ended came back (from the view track named) with its old id.
    Return,
    /// A young pedestrian was recognised by its colour signature as one that had ended, and
    /// took that one's id (`other`: the id it had).
    Reidentify,
    /// A view track joined a pedestrian.
    Link,
    /// A view track left its pedestrian (it drifted away from it).
    Break,
    /// The pedestrian was found to be the same person as `other` and joined it.
    Merge,
    /// No view supported the pedestrian for too long.
    End,
}

/// One identity decision: who, which view track, and for merges the pedestrian kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IdentityEvent {
    pub kind: EventKind,
    pub pedestrian: u32,
    pub view: Option<u16>,
    pub track_id: Option<u32>,
    pub other: Option<u32>,
}

impl IdentityEvent {
    fn new(kind: EventKind, pedestrian: u32, view: Option<usize>, track_id: Option<u32>) -> IdentityEvent {
        IdentityEvent {
            kind,
            pedestrian,
            view: view.map(|v| v as u16),
            track_id,
            other: None,
        }
    }
}

/// View `view`'s track `track_id` supported pedestrian `pedestrian` this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Link {
    pub pedestrian: u32,
    pub view: u16,
    pub track_id: u32,
}

/// One view track seen this frame.
#[derive(Clone, Copy, Debug)]
struct Observation {
    view: usize,
    track_id: u32,
    /// Its particles: `views[view].particles[start..start + len]`.
    start: usize,
    len: usize,
    box_w: f32,
    box_h: f32,
    /// Frames since its tracker last had a detection.
    missed: u32,
    /// Its colour signature this frame: `views[view].signatures[i]`.
    signature: Option<usize>,
    /// The weighted mean of its particles' feet, on the ground.
    foot: Option<GroundPoint>,
    /// Unit direction of its principal axis on the ground at the foot (towards the camera or
    /// away: the sign does not matter).
    along: [f64; 2],
    /// How far along the axis its foot may be off: the ground length of `foot_uncertainty`
    /// box heights at the foot (metres).
    along_m: f64,
}

impl Observation {
    /// How far ground point `p` is from where this track puts its person, in units of the
    /// gate: the offset across the track's principal axis over `gate` metres, and the offset
    /// along it over the larger of `gate` and the ground length of the feet's uncertainty
    /// there (a far view's foot pixel spans metres of depth, its axis still points at the
    /// person). `None` without feet on the ground.
    fn gated_distance(&self, p: &GroundPoint, gate: f64) -> Option<f64> {
        let f = self.foot?;
        let (dx, dy) = (p.x - f.x, p.y - f.y);
        let along = dx * self.along[0] + dy * self.along[1];
        let across = dx * self.along[1] - dy * self.along[0];
        Some(((across / gate).powi(2) + (along / gate.max(self.along_m)).powi(2)).sqrt())
    }
}

/// How a pedestrian was placed this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Placement {
    Axes,
    OneView,
    ParallelFallback,
}

/// The global tracker.
pub struct Fuser {
    config: FuserConfig,
    views: Vec<ViewGeometry>,
    /// Each camera's centre projected straight down onto the ground (metres).
    camera_feet: Vec<GroundPoint>,
    /// Per pedestrian and view (`k * views + v`): where it is in that view this frame.
    projections: Vec<Option<Projection>>,
    pedestrians: Vec<Pedestrian>,
    /// Pedestrians that ended not long ago, oldest first, as they were when they ended.
    lost: Vec<Pedestrian>,
    links: LinkTable,
    next_id: u32,
    totals: RunStats,
    // Per-frame buffers, reused.
    samples: SampleIndex,
    observations: Vec<Observation>,
    axes: Vec<AxisSet>,
    /// (pedestrian index, observation index) of every usable link, sorted.
    support: Vec<(usize, usize)>,
    /// Per pedestrian: how it was placed this frame (`None`: no view supported it).
    placed: Vec<Option<Placement>>,
    /// Per pedestrian: the views supporting it this frame, as a bit set.
    view_sets: Vec<u64>,
    linked_in_view: Vec<bool>,
    candidates: Vec<(f64, usize, usize)>,
    points: Vec<WeightedPoint>,
    pair_scratch: PairScratch,
    group: Vec<usize>,
    /// Births: the other views' tracks (view, index in the link table) joining the newborn.
    pending_links: Vec<(usize, usize)>,
    out: FrameOutput,
}

impl Fuser {
    /// A fuser over these cameras (view index = position in the list).
    pub fn new(config: FuserConfig, cameras: Vec<TsaiCamera>) -> Fuser {
        let n = cameras.len();
        let camera_feet = cameras
            .iter()
            .map(|c| {
                let o = c.centre();
                GroundPoint::new(o.x / 1000.0, o.y / 1000.0)
            })
            .collect();
        let config_cell = config.sigma_sim_m / 5.0;
        Fuser {
            config,
            views: cameras.into_iter().map(ViewGeometry::new).collect(),
            camera_feet,
            projections: Vec::new(),
            pedestrians: Vec::new(),
            lost: Vec::new(),
            links: LinkTable::new(n),
            next_id: 1,
            totals: RunStats::default(),
            samples: SampleIndex::new(config_cell),
            observations: Vec::new(),
            axes: Vec::new(),
            support: Vec::new(),
            placed: Vec::new(),
            view_sets: Vec::new(),
            linked_in_view: Vec::new(),
            candidates: Vec::new(),
            points: Vec::new(),
            pair_scratch: PairScratch::default(),
            group: Vec::new(),
            pending_links: Vec::new(),
            out: FrameOutput {
                feedback: vec![Vec::new(); n],
                boxes: vec![Vec::new(); n],
                ..FrameOutput::default()
            },
        }
    }

    pub fn config(&self) -> &FuserConfig {
        &self.config
    }

    pub fn views(&self) -> &[ViewGeometry] {
        &self.views
    }

    /// The live pedestrians, by id.
    pub fn pedestrians(&self) -> &[Pedestrian] {
        &self.pedestrians
    }

    /// What the last [`Self::step`] produced.
    pub fn last_output(&self) -> &FrameOutput {
        &self.out
    }

    /// Totals of every frame so far.
    pub fn totals(&self) -> &RunStats {
        &self.totals
    }

    /// Fuses frame `frame`: `views[v]` holds view v's particle sets (Eq. 5 weights as shares
    /// of their maximum), `samples` the simulator's possible positions for this frame.
    pub fn step(&mut self, frame: u32, views: &[ViewParticles], samples: FrameSamples) -> &FrameOutput {
        assert_eq!(views.len(), self.views.len(), "one particle message per view");
        let mut stats = FrameStats::default();
        self.out.events.clear();
        self.samples.fill(samples.samples, samples.per_pedestrian);
        self.observe(views);
        stats.view_tracks = self.observations.len() as u64;
        stats.signatures = self.observations.iter().filter(|o| o.signature.is_some()).count() as u64;
        match self.config.correspondence {
            Correspondence::Annotations => self.link_by_id(frame, &mut stats),
            Correspondence::Automatic => self.link_by_distance(frame, &mut stats),
        }
        // Place every supported pedestrian (Eqs. 10-13).
        self.collect_support();
        self.placed.clear();
        self.placed.resize(self.pedestrians.len(), None);
        let mut s = 0;
        while s < self.support.len() {
            let k = self.support[s].0;
            let e = self.support[s..].iter().take_while(|x| x.0 == k).count();
            self.group.clear();
            self.group.extend(self.support[s..s + e].iter().map(|x| x.1));
            self.place(frame, k, views, &mut stats);
            s += e;
        }
        if self.config.correspondence == Correspondence::Automatic {
            self.births(frame, views, &mut stats);
            self.merge_twins(frame, views, &mut stats);
            self.learn_appearance(views);
            if self.config.reid {
                self.reidentify(frame, &mut stats);
            }
        }
        self.retire(frame, &mut stats);
        self.project_all();
        if self.config.correspondence == Correspondence::Automatic {
            self.track_movement();
            if self.config.ghost_check {
                self.judge_ghosts();
            }
        }
        self.report(frame, &mut stats);
        self.out.stats = stats;
        self.totals.frames += 1;
        self.totals.totals.add(&stats);
        &self.out
    }

    /// This frame's view tracks: their particles' axes and feet on the ground.
    fn observe(&mut self, views: &[ViewParticles]) {
        self.observations.clear();
        self.links.begin_frame();
        for (v, input) in views.iter().enumerate() {
            let per = input.per_tracker.max(1);
            for (c, chunk) in input.particles.chunks(per).enumerate() {
                let (fx, fy) = weighted_foot(chunk);
                let index = self.observations.len();
                let view = &self.views[v];
                let foot = view.foot(fx, fy).filter(|g| g.x.is_finite() && g.y.is_finite());
                let box_h = chunk[0].box_h as f64;
                // The axis direction and the ground length of the foot's vertical uncertainty.
                let (along, along_m) = match (foot, view.foot(fx, fy + 1.0)) {
                    (Some(a), Some(b)) if b.distance(&a) > 0.0 => {
                        let d = b.distance(&a);
                        (
                            [(b.x - a.x) / d, (b.y - a.y) / d],
                            d * self.config.foot_uncertainty * box_h.max(1.0),
                        )
                    }
                    _ => ([1.0, 0.0], 0.0),
                };
                let track_id = chunk[0].track_id;
                let signature = input.signatures.iter().position(|a| a.track_id == track_id);
                self.observations.push(Observation {
                    view: v,
                    track_id,
                    start: c * per,
                    len: chunk.len(),
                    box_w: chunk[0].box_w,
                    box_h: chunk[0].box_h,
                    missed: chunk[0].missed,
                    signature,
                    foot,
                    along,
                    along_m,
                });
                if self.axes.len() <= index {
                    self.axes.push(AxisSet::default());
                }
                self.axes[index].fill(&self.views[v], chunk);
                let link = self.links.observe(v, track_id, index);
                if let Some(i) = signature {
                    link.appearance
                        .add(&input.signatures[i].signature, self.config.signature_horizon);
                }
            }
        }
        self.links.end_frame_observations();
    }

    /// Whether observation `o` is evidence this frame: its tracker had a detection recently.
    fn usable(&self, o: usize) -> bool {
        self.observations[o].missed <= self.config.support_missed
    }

    fn pedestrian_index(&self, id: u32) -> Option<usize> {
        self.pedestrians.binary_search_by_key(&id, |p| p.id).ok()
    }

    /// Adds a pedestrian (ids only grow, so the list stays sorted unless annotations give
    /// an older id); returns its index.
    fn add_pedestrian(&mut self, id: u32, frame: u32, at: GroundPoint) -> usize {
        let p = Pedestrian {
            id,
            position: at,
            velocity: [0.0, 0.0],
            frame,
            born: frame,
            unsupported: 0,
            twin: None,
            ghost: 0.0,
            anchor: at,
            moved: false,
            appearance: SignatureModel::default(),
            recognised: false,
        };
        let k = self.pedestrians.partition_point(|q| q.id < id);
        self.pedestrians.insert(k, p);
        self.next_id = self.next_id.max(id.saturating_add(1));
        k
    }

    /// Annotations: a track's id is its pedestrian's.
    fn link_by_id(&mut self, frame: u32, stats: &mut FrameStats) {
        for v in 0..self.links.views() {
            for l in self.links.view_mut(v) {
                l.pedestrian = Some(l.track_id);
                l.far = 0;
            }
        }
        for o in 0..self.observations.len() {
            let ob = self.observations[o];
            if self.pedestrian_index(ob.track_id).is_none() {
                let at = ob.foot.unwrap_or(GroundPoint::new(0.0, 0.0));
                self.add_pedestrian(ob.track_id, frame, at);
                stats.births += 1;
                self.out.events.push(IdentityEvent::new(
                    EventKind::Birth,
                    ob.track_id,
                    Some(ob.view),
                    Some(ob.track_id),
                ));
            }
        }
    }

    /// Automatic: keep links whose tracks stay near their pedestrians, then link free tracks
    /// to pedestrians without a track in that view, nearest pairs first, within the gate.
    fn link_by_distance(&mut self, frame: u32, stats: &mut FrameStats) {
        let c = &self.config;
        let n = self.pedestrians.len();
        for v in 0..self.links.views() {
            self.linked_in_view.clear();
            self.linked_in_view.resize(n, false);
            for l in self.links.view_mut(v) {
                let Some(id) = l.pedestrian else { continue };
                let Ok(k) = self.pedestrians.binary_search_by_key(&id, |p| p.id) else {
                    l.previous = l.pedestrian.take();
                    continue;
                };
                let predicted = self.pedestrians[k].predicted(frame);
                // A coasting track keeps its link as it is: it is no evidence either way.
                let coasting = l
                    .observation
                    .is_some_and(|o| self.observations[o].missed > c.support_missed);
                let near = l
                    .observation
                    .and_then(|o| self.observations[o].gated_distance(&predicted, c.keep_gate_m))
                    .is_some_and(|d| d <= 1.0);
                if near {
                    l.far = 0;
                } else if !coasting {
                    l.far += 1;
                    if l.far > c.break_frames {
                        l.previous = l.pedestrian.take();
                        l.far = 0;
                        l.unlinked = 0;
                        stats.link_breaks += 1;
                        self.out
                            .events
                            .push(IdentityEvent::new(EventKind::Break, id, Some(v), Some(l.track_id)));
                        continue;
                    }
                }
                self.linked_in_view[k] = true;
            }
            self.candidates.clear();
            for (t, l) in self.links.view(v).iter().enumerate() {
                if l.pedestrian.is_some() {
                    continue;
                }
                let Some(o) = l
                    .observation
                    .filter(|&o| self.observations[o].missed <= c.support_missed)
                else {
                    continue;
                };
                for (k, p) in self.pedestrians.iter().enumerate() {
                    if self.linked_in_view[k] {
                        continue;
                    }
                    // A pedestrian nobody has seen for a while may be farther from its prediction.
                    let gate = c.lost_gate_m(p.unsupported, c.keep_gate_m);
                    let d = self.observations[o].gated_distance(&p.predicted(frame), gate);
                    if let Some(d) = d.filter(|d| *d <= 1.0) {
                        self.candidates.push((d, t, k));
                    }
                }
            }
            self.candidates
                .sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
            for &(_, t, k) in &self.candidates {
                let id = self.pedestrians[k].id;
                let l = &mut self.links.view_mut(v)[t];
                if l.pedestrian.is_some() || self.linked_in_view[k] {
                    continue;
                }
                if l.previous.is_some_and(|p| p != id) {
                    stats.relinks += 1;
                }
                l.pedestrian = Some(id);
                l.previous = Some(id);
                l.far = 0;
                l.unlinked = 0;
                let track_id = l.track_id;
                self.linked_in_view[k] = true;
                self.out
                    .events
                    .push(IdentityEvent::new(EventKind::Link, id, Some(v), Some(track_id)));
            }
        }
    }

    /// Every usable link as (pedestrian index, observation index), sorted.
    fn collect_support(&mut self) {
        self.support.clear();
        for v in 0..self.links.views() {
            for l in self.links.view(v) {
                let (Some(id), Some(o), 0) = (l.pedestrian, l.observation, l.far) else {
                    continue;
                };
                if !self.usable(o) {
                    continue;
                }
                if let Some(k) = self.pedestrian_index(id) {
                    self.support.push((k, o));
                }
            }
        }
        self.support.sort_unstable();
    }

    /// Eqs. 10-13 for pedestrian `k` from the observations in `self.group`; updates its state.
    fn place(&mut self, frame: u32, k: usize, views: &[ViewParticles], stats: &mut FrameStats) -> bool {
        let Some((mut estimate, mut placement)) = self.estimate_group(frame, k, views, stats) else {
            return false;
        };
        // A track on someone else (its tracker swapped people) while two or more views agree:
        // placed without it.
        if self.config.reject_outliers && self.group.len() >= 3 && placement == Placement::Axes {
            let worst = self
                .group
                .iter()
                .enumerate()
                .filter_map(|(i, &o)| {
                    self.observations[o]
                        .gated_distance(&estimate.position, self.config.link_gate_m)
                        .map(|d| (d, i))
                })
                .max_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((d, i)) = worst
                && d > 1.0
            {
                self.group.remove(i);
                stats.outlier_tracks += 1;
                if let Some(again) = self.estimate_group(frame, k, views, stats) {
                    (estimate, placement) = again;
                }
            }
        }
        if estimate.mean_sim > 0.0 {
            stats.sim_placements += 1;
            stats.sim_shift_sum_m += estimate.sim_shift_m;
            if estimate.sim_shift_m > 0.1 {
                stats.sim_shifts_over_10cm += 1;
            }
            if estimate.mean_w0 < 0.05 {
                stats.weak_vision_placements += 1;
                stats.weak_vision_shift_sum_m += estimate.sim_shift_m;
            }
        }
        self.update(frame, k, &estimate);
        self.placed[k] = Some(placement);
        true
    }

    /// Eqs. 10-13 over the observations in `self.group`.
    fn estimate_group(
        &mut self,
        frame: u32,
        k: usize,
        views: &[ViewParticles],
        stats: &mut FrameStats,
    ) -> Option<(Estimate, Placement)> {
        let c = &self.config;
        let id = self.pedestrians[k].id;
        self.points.clear();
        let min_angle = c.min_axis_angle_deg.to_radians();
        let mut placement = Placement::OneView;
        if self.group.len() >= 2 {
            for a in 0..self.group.len() {
                for b in a + 1..self.group.len() {
                    let (oa, ob) = (self.group[a], self.group[b]);
                    let (va, vb) = (self.observations[oa].view, self.observations[ob].view);
                    let n = self.observations[oa].len.max(self.observations[ob].len);
                    let mut rng = StdRng::seed_from_u64(pair_seed(c.seed, frame, id, va, vb));
                    let settings = PairSettings {
                        pairs: c.pairs_per_particle * n,
                        min_angle,
                        angle_weight: c.angle_weighting,
                    };
                    let counts = intersect_views(
                        &self.axes[oa],
                        &self.axes[ob],
                        &settings,
                        &mut rng,
                        &mut self.pair_scratch,
                        &mut self.points,
                    );
                    stats.pairs.add(&counts);
                }
            }
            placement = if self.points.is_empty() {
                Placement::ParallelFallback
            } else {
                Placement::Axes
            };
        }
        if self.points.is_empty() {
            // Several views' feet: each weighs by how precisely its foot pixel places the person
            // in depth (a far view's pixel spans metres), relative to the most precise view.
            let sharpest = self
                .group
                .iter()
                .map(|&o| self.observations[o].along_m.max(0.05))
                .fold(f64::INFINITY, f64::min);
            for &o in &self.group {
                let ob = self.observations[o];
                let particles = &views[ob.view].particles[ob.start..ob.start + ob.len];
                let first = self.points.len();
                feet_on_ground(&self.views[ob.view], particles, &mut self.points);
                let precision = (sharpest / ob.along_m.max(0.05)).powi(2);
                for p in &mut self.points[first..] {
                    p.w0 *= precision;
                }
            }
        }
        fuse(&self.points, self.samples.of(id), c.delta, c.sigma_sim_m).map(|e| (e, placement))
    }

    /// Eq. 13's G becomes the pedestrian's position; velocity from the fused history.
    fn update(&mut self, frame: u32, k: usize, e: &Estimate) {
        let s = self.config.velocity_smoothing;
        let p = &mut self.pedestrians[k];
        if p.born < frame {
            let dt = frame.saturating_sub(p.frame).max(1) as f64;
            let step = [(e.position.x - p.position.x) / dt, (e.position.y - p.position.y) / dt];
            p.velocity = [
                s * p.velocity[0] + (1.0 - s) * step[0],
                s * p.velocity[1] + (1.0 - s) * step[1],
            ];
        }
        p.position = e.position;
        p.frame = frame;
        p.unsupported = 0;
    }

    /// Automatic: tracks no pedestrian took for `birth_frames` frames start pedestrians, with
    /// the other views' free tracks at the same place.
    fn births(&mut self, frame: u32, views: &[ViewParticles], stats: &mut FrameStats) {
        for v in 0..self.links.views() {
            for l in self.links.view_mut(v) {
                if l.pedestrian.is_none() {
                    l.unlinked += 1;
                }
            }
        }
        for v in 0..self.links.views() {
            let mut t = 0;
            while t < self.links.view(v).len() {
                let l = self.links.view(v)[t];
                t += 1;
                let (None, Some(o)) = (l.pedestrian, l.observation) else {
                    continue;
                };
                if !self.usable(o) {
                    continue;
                }
                let Some(foot) = self.observations[o].foot else {
                    continue;
                };
                if l.unlinked < self.config.birth_frames.max(1) || !self.config.in_area(&foot) {
                    continue;
                }
                let ob = self.observations[o];
                // The other views' free tracks standing there.
                self.group.clear();
                self.group.push(o);
                self.pending_links.clear();
                for w in 0..self.links.views() {
                    if w == v {
                        continue;
                    }
                    let nearest = self
                        .links
                        .view(w)
                        .iter()
                        .enumerate()
                        .filter(|(_, m)| m.pedestrian.is_none() && m.observation.is_some_and(|o| self.usable(o)))
                        .filter_map(|(i, m)| {
                            let d = self.observations[m.observation?].gated_distance(&foot, self.config.link_gate_m)?;
                            (d <= 1.0).then_some((d, i, m.observation?))
                        })
                        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                    if let Some((_, i, mo)) = nearest {
                        self.pending_links.push((w, i));
                        self.group.push(mo);
                    }
                }
                let crowded = self.pedestrians.iter().any(|p| {
                    let at = if p.frame == frame {
                        p.position
                    } else {
                        p.predicted(frame)
                    };
                    ob.gated_distance(&at, self.config.birth_clearance_m)
                        .is_some_and(|d| d < 1.0)
                });
                if crowded {
                    continue;
                }
                // Next to a pedestrian this view already tracks, a lone track is more often a
                // second track of that person than a new person: another view must agree.
                let beside_tracked =
                    self.group.len() < 2
                        && self.pedestrians.iter().any(|p| {
                            p.position.distance(&foot) < self.config.crowd_radius_m
                                && self.links.view(v).iter().any(|m| {
                                    m.pedestrian == Some(p.id) && m.observation.is_some_and(|o| self.usable(o))
                                })
                        });
                if beside_tracked {
                    continue;
                }
                // Someone lost here not long ago comes back with their id.
                let returning = self
                    .lost
                    .iter()
                    .enumerate()
                    .filter(|(_, q)| frame.saturating_sub(q.frame) <= self.config.return_frames)
                    .filter(|(_, q)| {
                        !self.config.reid || !q.moved || q.appearance.observations < self.config.reid_min_observations
                    })
                    .filter_map(|(i, q)| {
                        let lost_for = frame - q.frame.min(frame) + q.unsupported;
                        let gate = self.config.lost_gate_m(lost_for, self.config.return_gate_m);
                        let d = ob.gated_distance(&q.position, gate)?;
                        (d <= 1.0).then_some((d, i))
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                    .map(|(_, i)| self.lost.remove(i));
                let id = returning.as_ref().map_or(self.next_id, |q| q.id);
                let k = self.add_pedestrian(id, frame, foot);
                let kind = if let Some(q) = returning {
                    let p = &mut self.pedestrians[k];
                    p.born = q.born;
                    p.anchor = q.anchor;
                    p.moved = q.moved;
                    p.appearance = q.appearance;
                    stats.returns += 1;
                    EventKind::Return
                } else {
                    stats.births += 1;
                    EventKind::Birth
                };
                self.placed.insert(k, None);
                self.links.view_mut(v)[t - 1].pedestrian = Some(id);
                self.links.view_mut(v)[t - 1].previous = Some(id);
                self.links.view_mut(v)[t - 1].unlinked = 0;
                self.out
                    .events
                    .push(IdentityEvent::new(kind, id, Some(v), Some(l.track_id)));
                for &(w, i) in &self.pending_links {
                    let m = &mut self.links.view_mut(w)[i];
                    if m.previous.is_some_and(|p| p != id) {
                        stats.relinks += 1;
                    }
                    m.pedestrian = Some(id);
                    m.previous = Some(id);
                    m.unlinked = 0;
                    let track_id = m.track_id;
                    self.out
                        .events
                        .push(IdentityEvent::new(EventKind::Link, id, Some(w), Some(track_id)));
                }
                self.place(frame, k, views, stats);
            }
        }
    }

    /// Two supported pedestrians whose views do not overlap and who stand within
    /// `merge_gate_m` of each other for `merge_frames` frames in a row are one person whose
    /// tracks were linked apart (born in different frames, or a gate missed): the younger's
    /// tracks join the older, which is placed again from all of them; the younger ends.
    fn merge_twins(&mut self, frame: u32, views: &[ViewParticles], stats: &mut FrameStats) {
        let gate = self.config.merge_gate_m;
        let n = self.pedestrians.len();
        self.view_sets.clear();
        self.view_sets.resize(n, 0);
        for v in 0..self.links.views() {
            for l in self.links.view(v) {
                if let (Some(id), Some(o), 0) = (l.pedestrian, l.observation, l.far)
                    && self.usable(o)
                    && let Some(k) = self.pedestrian_index(id)
                {
                    self.view_sets[k] |= 1 << v.min(63);
                }
            }
        }
        for a in 0..n {
            if self.placed[a].is_none() {
                continue;
            }
            let pa = &self.pedestrians[a];
            let nearest = (0..n)
                .filter(|&b| b != a && self.placed[b].is_some() && self.view_sets[a] & self.view_sets[b] == 0)
                .map(|b| (self.pedestrians[b].position.distance(&pa.position), b))
                .filter(|(d, _)| *d <= gate)
                .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let twin = nearest.map(|(_, b)| self.pedestrians[b].id);
            let p = &mut self.pedestrians[a];
            p.twin = match (twin, p.twin) {
                (Some(t), Some((u, frames))) if t == u => Some((t, frames + 1)),
                (Some(t), _) => Some((t, 1)),
                (None, _) => None,
            };
        }
        let mut a = 0;
        while a < self.pedestrians.len() {
            let Some((twin, frames)) = self.pedestrians[a].twin else {
                a += 1;
                continue;
            };
            let Some(b) = self.pedestrian_index(twin) else {
                self.pedestrians[a].twin = None;
                a += 1;
                continue;
            };
            let mutual = self.pedestrians[b]
                .twin
                .is_some_and(|(t, _)| t == self.pedestrians[a].id);
            if frames < self.config.merge_frames || !mutual {
                a += 1;
                continue;
            }
            // The older (born first, then lower id) keeps its id.
            let (pa, pb) = (&self.pedestrians[a], &self.pedestrians[b]);
            let (keep, drop) = if (pa.born, pa.id) <= (pb.born, pb.id) {
                (a, b)
            } else {
                (b, a)
            };
            let (keep_id, drop_id) = (self.pedestrians[keep].id, self.pedestrians[drop].id);
            let dropped = self.pedestrians[drop].appearance;
            self.pedestrians[keep].appearance.absorb(&dropped);
            self.links.merge(drop_id, keep_id);
            self.pedestrians[keep].twin = None;
            self.pedestrians.remove(drop);
            self.placed.remove(drop);
            self.view_sets.remove(drop);
            stats.merges += 1;
            stats.ends += 1;
            self.out.events.push(IdentityEvent {
                other: Some(keep_id),
                ..IdentityEvent::new(EventKind::Merge, drop_id, None, None)
            });
            let keep = self.pedestrian_index(keep_id).expect("the kept pedestrian");
            // Place it again from every track it now has.
            self.group.clear();
            for v in 0..self.links.views() {
                for l in self.links.view(v) {
                    if let (Some(id), Some(o), 0) = (l.pedestrian, l.observation, l.far)
                        && id == keep_id
                        && self.usable(o)
                    {
                        self.group.push(o);
                    }
                }
            }
            self.place(frame, keep, views, stats);
            a = 0;
        }
    }

    /// Each pedestrian learns the colour signatures its linked tracks sent this frame (tracks
    /// that support it and stay near it).
    fn learn_appearance(&mut self, views: &[ViewParticles]) {
        let horizon = self.config.signature_horizon;
        for v in 0..self.links.views() {
            for l in self.links.view(v) {
                let (Some(id), Some(o), 0) = (l.pedestrian, l.observation, l.far) else {
                    continue;
                };
                let ob = &self.observations[o];
                if ob.missed > self.config.support_missed {
                    continue;
                }
                if let (Some(i), Ok(k)) = (ob.signature, self.pedestrians.binary_search_by_key(&id, |p| p.id)) {
                    self.pedestrians[k]
                        .appearance
                        .add(&views[ob.view].signatures[i].signature, horizon);
                }
            }
        }
    }

    /// A pedestrian born not long ago who looks like one that ended (clearly more than like
    /// any other that ended) and was born where that one could have walked to, is that one
    /// back: it takes the old id, birth and history.
    fn reidentify(&mut self, frame: u32, stats: &mut FrameStats) {
        let c = &self.config;
        let mut k = 0;
        while k < self.pedestrians.len() {
            let p = &self.pedestrians[k];
            if p.recognised
                || frame.saturating_sub(p.born) > c.reid_window_frames
                || p.appearance.observations < c.reid_min_observations
            {
                k += 1;
                continue;
            }
            let (mut best, mut second) = (None::<(f64, usize)>, 0.0f64);
            for (i, q) in self.lost.iter().enumerate() {
                let gone = q.last_seen();
                if gone >= p.born {
                    continue;
                }
                let reach = c.return_gate_m + c.reid_speed_m * (p.born - gone) as f64;
                if q.position.distance(&p.anchor) > reach {
                    continue;
                }
                let Some(s) = p.appearance.similarity(&q.appearance, c.reid_min_observations) else {
                    continue;
                };
                let s = s as f64;
                match best {
                    Some((b, _)) if s <= b => second = second.max(s),
                    _ => {
                        second = second.max(best.map_or(0.0, |b| b.0));
                        best = Some((s, i));
                    }
                }
            }
            let Some((_, i)) = best.filter(|&(s, _)| s >= c.reid_similarity && s - second >= c.reid_margin) else {
                k += 1;
                continue;
            };
            let q = self.lost.remove(i);
            let mut p = self.pedestrians.remove(k);
            let placed = self.placed.remove(k);
            // Its own birth, anchor and movement stay: whether it is static clutter is a
            // question about this presence.
            let young = p.id;
            p.id = q.id;
            p.recognised = true;
            p.appearance.absorb(&q.appearance);
            let at = self.pedestrians.partition_point(|x| x.id < q.id);
            self.pedestrians.insert(at, p);
            self.placed.insert(at, placed);
            self.links.merge(young, q.id);
            stats.reidentified += 1;
            self.out.events.push(IdentityEvent {
                other: Some(young),
                ..IdentityEvent::new(EventKind::Reidentify, q.id, None, None)
            });
            // The list changed order: look again from the start (each is renamed once).
            k = 0;
        }
    }

    /// Pedestrians no view supported coast on their velocity; those unsupported too long end.
    fn retire(&mut self, frame: u32, stats: &mut FrameStats) {
        let memory = if self.config.reid {
            self.config.return_frames.max(self.config.reid_memory_frames)
        } else {
            self.config.return_frames
        };
        self.lost.retain(|p| frame.saturating_sub(p.frame) <= memory);
        let mut k = 0;
        while k < self.pedestrians.len() {
            if self.placed[k].is_some() {
                k += 1;
                continue;
            }
            let p = &mut self.pedestrians[k];
            p.position = p.predicted(frame);
            p.frame = frame;
            p.unsupported += 1;
            p.velocity = p.velocity.map(|v| v * self.config.lost_velocity_decay);
            if p.unsupported > self.config.end_frames {
                let id = p.id;
                let gone = self.pedestrians.remove(k);
                if memory > 0 {
                    self.lost.push(gone);
                }
                self.placed.remove(k);
                self.links.forget(id);
                stats.ends += 1;
                self.out.events.push(IdentityEvent::new(EventKind::End, id, None, None));
            } else {
                k += 1;
            }
        }
    }

    /// Every pedestrian's box in every view whose image holds its feet, and its distance from
    /// that view's camera on the ground (metres): for the ghost check, the boxes written per
    /// view and the feedback.
    fn project_all(&mut self) {
        let nv = self.views.len();
        self.projections.clear();
        for p in &self.pedestrians {
            for (v, view) in self.views.iter().enumerate() {
                let linked = self
                    .links
                    .view(v)
                    .iter()
                    .find(|l| l.pedestrian == Some(p.id) && l.far == 0)
                    .and_then(|l| l.observation.map(|o| (l.track_id, o)));
                let proj = view.project(&p.position).filter(|q| view.in_image(q)).and_then(|foot| {
                    let bbox = match linked.map(|(_, o)| &self.observations[o]) {
                        Some(o) if o.box_h > 0.0 && o.box_w > 0.0 => {
                            let (w, h) = (o.box_w as f64, o.box_h as f64);
                            Some(BBox::new(foot.x - w / 2.0, foot.y - h, w, h))
                        }
                        _ => view.person_box(&p.position, self.config.person_height_m, self.config.box_aspect),
                    }?;
                    Some(Projection {
                        foot: [foot.x, foot.y],
                        bbox,
                        depth: p.position.distance(&self.camera_feet[v]),
                        linked,
                    })
                });
                self.projections.push(proj);
            }
        }
        debug_assert_eq!(self.projections.len(), self.pedestrians.len() * nv);
    }

    /// Marks the pedestrians that have gone farther than `static_radius_m` from where they
    /// were born (the others may be static clutter, see [`FuserConfig::static_frames`]).
    fn track_movement(&mut self) {
        let r = self.config.static_radius_m;
        for p in &mut self.pedestrians {
            p.moved |= p.position.distance(&p.anchor) > r;
        }
    }

    /// Automatic correspondence: a pedestrian standing where more views should see it than do
    /// (its box wholly in their images, nobody nearer their cameras covering it, and none of
    /// their tracks near it) is a ghost, a false track of one view, and is not reported while
    /// the evidence lasts.
    fn judge_ghosts(&mut self) {
        let nv = self.views.len();
        let c = &self.config;
        for k in 0..self.pedestrians.len() {
            if self.placed[k].is_none() {
                continue;
            }
            let id = self.pedestrians[k].id;
            let position = self.pedestrians[k].position;
            let mut supporting = 0u32;
            let mut unexplained = 0u32;
            for v in 0..nv {
                let supported =
                    self.links.view(v).iter().any(|l| {
                        l.pedestrian == Some(id) && l.far == 0 && l.observation.is_some_and(|o| self.usable(o))
                    });
                if supported {
                    supporting += 1;
                    continue;
                }
                let Some(me) = self.projections[k * nv + v] else {
                    continue;
                };
                let (w, h) = (
                    self.views[v].camera().width() as f64,
                    self.views[v].camera().height() as f64,
                );
                let b = me.bbox;
                if b.x < 0.0 || b.y < 0.0 || b.x + b.w > w || b.y + b.h > h {
                    continue;
                }
                let tracked_here = self
                    .observations
                    .iter()
                    .any(|o| o.view == v && o.gated_distance(&position, c.link_gate_m).is_some_and(|d| d <= 1.0));
                if tracked_here {
                    continue;
                }
                let covered = (0..self.pedestrians.len()).any(|j| {
                    j != k
                        && self.projections[j * nv + v].is_some_and(|other| {
                            other.depth < me.depth && overlap_share(&b, &other.bbox) >= c.ghost_cover
                        })
                });
                if !covered {
                    unexplained += 1;
                }
            }
            let evidence = unexplained >= 2 && unexplained > supporting;
            let p = &mut self.pedestrians[k];
            p.ghost = c.ghost_memory * p.ghost + (1.0 - c.ghost_memory) * if evidence { 1.0 } else { 0.0 };
        }
    }

    /// Tracks, feedback and boxes of the reported pedestrians.
    fn report(&mut self, frame: u32, stats: &mut FrameStats) {
        let nv = self.views.len();
        let out = &mut self.out;
        out.tracks.clear();
        for f in &mut out.feedback {
            f.clear();
        }
        for b in &mut out.boxes {
            b.clear();
        }
        out.links.clear();
        for (k, p) in self.pedestrians.iter().enumerate() {
            let coasting = self.placed[k].is_none();
            // Linked trackers get the fused position whether or not it is reported.
            for v in 0..nv {
                if let Some(Projection {
                    foot,
                    linked: Some((track_id, o)),
                    ..
                }) = self.projections[k * nv + v]
                    && !coasting
                {
                    out.feedback[v].push(Feedback {
                        track_id,
                        _reserved: 0,
                        u: foot[0],
                        v: foot[1],
                        x: p.position.x,
                        y: p.position.y,
                    });
                    if self.observations[o].missed <= self.config.support_missed {
                        out.links.push(Link {
                            pedestrian: p.id,
                            view: v as u16,
                            track_id,
                        });
                    }
                }
            }
            if coasting && p.unsupported > self.config.report_unsupported {
                continue;
            }
            if p.ghost >= self.config.ghost_threshold {
                stats.ghosts += 1;
                continue;
            }
            let c = &self.config;
            let automatic = c.correspondence == Correspondence::Automatic;
            if automatic && c.static_frames > 0 && !p.moved && frame.saturating_sub(p.born) >= c.static_frames {
                stats.static_clutter += 1;
                continue;
            }
            if !self.config.in_area(&p.position) {
                stats.outside_area += 1;
                continue;
            }
            match self.placed[k] {
                Some(Placement::Axes) => stats.by_axes += 1,
                Some(Placement::OneView) => stats.one_view += 1,
                Some(Placement::ParallelFallback) => stats.parallel_fallback += 1,
                None => stats.coasting += 1,
            }
            stats.reported += 1;
            out.tracks.push(Track {
                id: p.id,
                _reserved: 0,
                x: p.position.x,
                y: p.position.y,
                vx: p.velocity[0],
                vy: p.velocity[1],
            });
            for v in 0..nv {
                if let Some(pr) = self.projections[k * nv + v] {
                    out.boxes[v].push(ViewBox {
                        id: p.id,
                        bbox: pr.bbox,
                    });
                }
            }
        }
    }
}

/// A pedestrian's place in one view.
#[derive(Clone, Copy, Debug)]
struct Projection {
    /// Its feet in the image (pixels).
    foot: [f64; 2],
    bbox: BBox,
    /// Its ground distance from the view's camera (metres).
    depth: f64,
    /// The view track linked to it and that track's observation.
    linked: Option<(u32, usize)>,
}

/// The share of box `a` that box `b` covers.
fn overlap_share(a: &BBox, b: &BBox) -> f64 {
    let w = (a.x + a.w).min(b.x + b.w) - a.x.max(b.x);
    let h = (a.y + a.h).min(b.y + b.h) - a.y.max(b.y);
    if w <= 0.0 || h <= 0.0 || a.w * a.h <= 0.0 {
        0.0
    } else {
        w * h / (a.w * a.h)
    }
}

/// A seed for the pair draws of one pedestrian, frame and pair of views, so that results do
/// not depend on the order pedestrians are processed in (SplitMix64 finaliser of the inputs).
fn pair_seed(seed: u64, frame: u32, id: u32, va: usize, vb: usize) -> u64 {
    let mut z = seed
        ^ (frame as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (id as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ ((va as u64) << 48 | (vb as u64) << 56);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
