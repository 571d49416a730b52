//! The fuser's record of who is who: the live pedestrians (and how each was placed this frame),
//! those that ended not long ago, the view tracks' links and the next id; and the placement of
//! every pedestrian the links support.

use crowdtrack_shared::appearance::SignatureModel;
use crowdtrack_shared::geometry::GroundPoint;

use super::links::LinkTable;
use super::pedestrian::Pedestrian;
use crate::frame::FrameContext;
use crate::placement::{Placement, Placer};
use crate::stats::FrameStats;

/// The global pedestrians and the links from the view tracks to them. The identity steps of a
/// frame are its methods, each in the module of the step.
#[derive(Debug)]
pub(crate) struct Roster {
    /// The live pedestrians, by id.
    pub pedestrians: Vec<Pedestrian>,
    /// Per pedestrian: how it was placed this frame (`None`: no view supported it).
    pub placed: Vec<Option<Placement>>,
    /// Pedestrians that ended not long ago, oldest first, as they were when they ended.
    pub lost: Vec<Pedestrian>,
    pub links: LinkTable,
    pub next_id: u32,
    // Per-frame buffers, reused.
    /// (pedestrian index, observation index) of every usable link, sorted.
    support: Vec<(usize, usize)>,
    /// Per pedestrian: the views supporting it this frame, as a bit set.
    pub(super) view_sets: Vec<u64>,
    pub(super) linked_in_view: Vec<bool>,
    pub(super) candidates: Vec<(f64, usize, usize)>,
    /// Births: the other views' tracks (view, index in the link table) joining the newborn.
    pub(super) pending_links: Vec<(usize, usize)>,
}

impl Roster {
    /// No pedestrian yet, no track of any of `views` views.
    pub fn new(views: usize) -> Roster {
        Roster {
            pedestrians: Vec::new(),
            placed: Vec::new(),
            lost: Vec::new(),
            links: LinkTable::new(views),
            next_id: 1,
            support: Vec::new(),
            view_sets: Vec::new(),
            linked_in_view: Vec::new(),
            candidates: Vec::new(),
            pending_links: Vec::new(),
        }
    }

    pub(super) fn pedestrian_index(&self, id: u32) -> Option<usize> {
        self.pedestrians.binary_search_by_key(&id, |p| p.id).ok()
    }

    /// Adds a pedestrian (ids only grow, so the list stays sorted unless annotations give
    /// an older id); returns its index.
    pub(super) fn add_pedestrian(&mut self, id: u32, frame: u32, at: GroundPoint) -> usize {
        let p = Pedestrian {
            id,
            position: at,
            velocity: [0.0, 0.0],
            frame,
            born: frame,
            last_seen: frame,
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

    /// Places every pedestrian some usable link supports (Eqs. 10-13), from all of its
    /// supporting tracks; the others are left unplaced this frame.
    pub fn place_supported(&mut self, ctx: &FrameContext, placer: &mut Placer, stats: &mut FrameStats) {
        self.collect_support(ctx);
        self.placed.clear();
        self.placed.resize(self.pedestrians.len(), None);
        let mut s = 0;
        while s < self.support.len() {
            let k = self.support[s].0;
            let e = self.support[s..].iter().take_while(|x| x.0 == k).count();
            placer.group.clear();
            placer.group.extend(self.support[s..s + e].iter().map(|x| x.1));
            self.place(ctx, k, placer, stats);
            s += e;
        }
    }

    /// Every usable link as (pedestrian index, observation index), sorted.
    fn collect_support(&mut self, ctx: &FrameContext) {
        self.support.clear();
        for v in 0..self.links.views() {
            for l in self.links.view(v) {
                let (Some(id), Some(o)) = (l.pedestrian, l.observation) else {
                    continue;
                };
                if !l.near() || !ctx.usable(o) {
                    continue;
                }
                if let Some(k) = self.pedestrian_index(id) {
                    self.support.push((k, o));
                }
            }
        }
        self.support.sort_unstable();
    }

    /// Eqs. 10-13 for pedestrian `k` from the observations in `placer.group`; updates its
    /// state and records how it was placed.
    pub(super) fn place(&mut self, ctx: &FrameContext, k: usize, placer: &mut Placer, stats: &mut FrameStats) {
        if let Some(placement) = placer.place(ctx, &mut self.pedestrians[k], stats) {
            self.placed[k] = Some(placement);
        }
    }
}
