//! The links from each view's tracks to the global pedestrians, kept across frames while the
//! tracks live.

use crowdtrack_shared::appearance::SignatureModel;

/// One view track's link state, kept across frames while the track lives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackLink {
    pub track_id: u32,
    /// The pedestrian it is linked to.
    pub pedestrian: Option<u32>,
    /// The pedestrian it was last linked to (a relink to another is an identity switch).
    pub previous: Option<u32>,
    /// The first frame of its current run of frames without a link (`None`: linked, or not yet
    /// seen by the births step).
    pub unlinked_since: Option<u32>,
    /// How long its feet have been beyond the keep gate of its pedestrian, in a row (seconds
    /// from the first such frame, frames it coasted adding nothing; `None`: near).
    pub far_s: Option<f64>,
    /// This frame's observation of it, if the view reported it.
    pub observation: Option<usize>,
    /// What its person looks like in this view, from the signatures its tracker sent.
    pub appearance: SignatureModel,
}

impl TrackLink {
    pub fn new(track_id: u32) -> TrackLink {
        TrackLink {
            track_id,
            pedestrian: None,
            previous: None,
            unlinked_since: None,
            far_s: None,
            observation: None,
            appearance: SignatureModel::default(),
        }
    }

    /// Whether its feet are within the keep gate of its pedestrian (or it has none).
    pub fn near(&self) -> bool {
        self.far_s.is_none()
    }
}

/// Every view's track links, each view's sorted by track id.
#[derive(Clone, Debug, Default)]
pub struct LinkTable {
    views: Vec<Vec<TrackLink>>,
}

impl LinkTable {
    pub fn new(views: usize) -> LinkTable {
        LinkTable {
            views: vec![Vec::new(); views],
        }
    }

    /// Starts a frame: no track has been observed yet.
    pub fn begin_frame(&mut self) {
        for v in &mut self.views {
            for l in v.iter_mut() {
                l.observation = None;
            }
        }
    }

    /// Records that `track_id` of `view` was observed as observation `obs`; its link.
    pub fn observe(&mut self, view: usize, track_id: u32, obs: usize) -> &mut TrackLink {
        let links = &mut self.views[view];
        let k = match links.binary_search_by_key(&track_id, |l| l.track_id) {
            Ok(k) => k,
            Err(k) => {
                links.insert(k, TrackLink::new(track_id));
                k
            }
        };
        links[k].observation = Some(obs);
        &mut links[k]
    }

    /// Forgets tracks their view no longer reports (their tracker stopped).
    pub fn end_frame_observations(&mut self) {
        for v in &mut self.views {
            v.retain(|l| l.observation.is_some());
        }
    }

    pub fn view(&self, view: usize) -> &[TrackLink] {
        &self.views[view]
    }

    pub fn view_mut(&mut self, view: usize) -> &mut [TrackLink] {
        &mut self.views[view]
    }

    pub fn views(&self) -> usize {
        self.views.len()
    }

    /// Moves every track linked to `from` to `to` (two pedestrians were one person).
    pub fn merge(&mut self, from: u32, to: u32) {
        for v in &mut self.views {
            for l in v.iter_mut().filter(|l| l.pedestrian == Some(from)) {
                l.pedestrian = Some(to);
                l.previous = Some(to);
            }
        }
    }

    /// Unlinks every track linked to `pedestrian` (it ended).
    pub fn forget(&mut self, pedestrian: u32) {
        for v in &mut self.views {
            for l in v.iter_mut().filter(|l| l.pedestrian == Some(pedestrian)) {
                l.previous = l.pedestrian.take();
                l.far_s = None;
            }
        }
    }
}
