//! What the fuser counts: per frame (placements, identity decisions, the simulator's effect)
//! and summed over a run.

use serde::Serialize;

use crate::intersection::PairCounts;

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
    /// Unsupported pedestrians moved to the simulator's prediction (`coast_on_simulator`).
    pub simulator_coasts: u64,
    /// Pedestrians not reported because views that should see them do not (see
    /// [`FuserConfig::ghost_check`](crate::config::FuserConfig::ghost_check)).
    pub ghosts: u64,
    /// Pedestrians not reported because they have not moved since birth (static clutter, see
    /// [`FuserConfig::static_s`](crate::config::FuserConfig::static_s)).
    pub static_clutter: u64,
    /// Pedestrians not reported because they stood outside the tracked area.
    pub outside_area: u64,
    pub births: u64,
    /// Pedestrians that ended and came back with their id (a track appeared where one had
    /// been lost not long before; with re-identification on, only those it cannot judge).
    pub returns: u64,
    /// Young pedestrians recognised by their colour signature as one that had ended, who took
    /// that one's id (see [`FuserConfig::reid`](crate::config::FuserConfig::reid)).
    pub reidentified: u64,
    pub ends: u64,
    /// Pairs of pedestrians found to be one person (seen by different views) and merged.
    pub merges: u64,
    /// A view track linked to a pedestrian other than the one it had before (identity switch).
    pub relinks: u64,
    /// Links broken because a track drifted from its pedestrian.
    pub link_breaks: u64,
    /// Placements that left out one view's track because it stood away from where the other
    /// views agreed (see [`FuserConfig::reject_outliers`](crate::config::FuserConfig::reject_outliers)).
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
    /// Adds another frame's counts.
    pub(crate) fn add(&mut self, o: &FrameStats) {
        self.view_tracks += o.view_tracks;
        self.signatures += o.signatures;
        self.reported += o.reported;
        self.by_axes += o.by_axes;
        self.one_view += o.one_view;
        self.parallel_fallback += o.parallel_fallback;
        self.coasting += o.coasting;
        self.simulator_coasts += o.simulator_coasts;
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
