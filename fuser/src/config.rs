//! Every parameter of the fuser, with where its value comes from. Loadable from TOML (any
//! subset of the fields; the rest keep these defaults) and checked when read.

use serde::Deserialize;
use thiserror::Error;

/// How view-local tracks become global pedestrians.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Correspondence {
    /// The paper's protocol: every view's trackers were started from the annotations, so a
    /// view track's id already is the person's global id.
    Annotations,
    /// View tracks are linked to global pedestrians by ground-plane distance; the fuser
    /// creates, keeps and ends global pedestrians and owns their ids.
    Automatic,
}

/// A value of the configuration that cannot be used.
#[derive(Debug, Error, PartialEq)]
pub enum ConfigError {
    #[error("{source_name}:{line}: {message}")]
    Syntax {
        source_name: String,
        line: usize,
        message: String,
    },
    #[error("{field} = {value}: {rule}")]
    OutOfRange {
        field: &'static str,
        value: String,
        rule: &'static str,
    },
}

/// Fuser parameters.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FuserConfig {
    /// Eq. 12's delta: how much the simulator's term counts against the views' weights. The
    /// paper sets delta = 2 eta, eta being Eq. 5's classifier coefficient; the trackers publish
    /// weights as shares of Eq. 5's maximum (beta + gamma + eta = 20 + 2 + 1), so in those
    /// units 2 eta = 2 / 23. 0 is the paper's "without crowd simulator".
    pub delta: f64,
    /// Eq. 11's normal density: standard deviation in metres. 0.3 m: the fused positions the
    /// simulator starts from are off by about that much, and it is half the 0.6 m between
    /// people walking side by side, so a neighbour's samples barely count.
    pub sigma_sim_m: f64,
    /// Eq. 10: particle pairs per pair of views, per particle of a tracker (the paper: 2N).
    pub pairs_per_particle: usize,
    /// Axes crossing at less than this many degrees are skipped (counted): a pixel of error
    /// would move their intersection metres away.
    pub min_axis_angle_deg: f64,
    /// Multiply Eq. 10's weight by sin^2 of the angle the two axes cross at (the inverse of
    /// how much a sideways error of either axis moves the crossing).
    pub angle_weighting: bool,
    pub correspondence: Correspondence,
    /// Automatic correspondence: a view track joins a pedestrian whose predicted position is
    /// within this distance of the track's feet on the ground (metres); along the track's
    /// principal axis the gate widens to the ground length of the feet's uncertainty.
    pub link_gate_m: f64,
    /// How far a track's foot point may be off vertically, as a share of its box height (on
    /// the S2.L2 twin 95% of tracked boxes' bottoms are within 0.12-0.14 of the height).
    pub foot_uncertainty: f64,
    /// The link gate of a pedestrian no view supports grows by this much per frame (up to the
    /// keep gate): its prediction is less sure the longer nobody sees it ...
    pub lost_gate_growth_m: f64,
    /// ... and its velocity shrinks by this factor per frame (people stop more than they run).
    pub lost_velocity_decay: f64,
    /// A view track supports its pedestrian while its tracker has gone at most this many
    /// frames without a detection (the frame tracker reports its own targets so long: 1);
    /// coasting longer, it keeps its link and receives feedback, but places nobody.
    pub support_missed: u32,
    /// A linked view track whose feet stay farther than this from its pedestrian's prediction
    /// ...
    pub keep_gate_m: f64,
    /// ... for more than this many frames in a row is unlinked.
    pub break_frames: u32,
    /// A view track no pedestrian takes for this many frames starts a new pedestrian ...
    pub birth_frames: u32,
    /// ... unless an existing pedestrian stands within this distance (a second track of the
    /// same person in that view).
    pub birth_clearance_m: f64,
    /// A track seen by its view alone starts a pedestrian only if no pedestrian its view
    /// already tracks stands within this distance (metres); there another view must agree.
    pub crowd_radius_m: f64,
    /// Two pedestrians seen by different views standing within this distance (metres) ...
    pub merge_gate_m: f64,
    /// ... for this many frames in a row are one person: they merge.
    pub merge_frames: u32,
    /// A pedestrian no view supports for more than this many frames ends; until then a track
    /// reappearing near its predicted position rejoins it with its id.
    pub end_frames: u32,
    /// An ended pedestrian is remembered this many frames: a track starting where it could
    /// have walked to (the lost gate keeps growing, up to `return_gate_m`) gets its id back.
    /// With re-identification on, only pedestrians whose signature is too thin to judge
    /// (under `reid_min_observations`) or that never moved from their birth point (static
    /// clutter) return by position; the others are left to [`reid`](Self::reid), because near
    /// an edge where many leave and come back the nearest lost pedestrian is more often than
    /// not someone else.
    pub return_frames: u32,
    pub return_gate_m: f64,
    /// Unsupported pedestrians are still reported (at their predicted position) for this many
    /// frames.
    pub report_unsupported: u32,
    /// Automatic correspondence: do not report a pedestrian that more views should see than
    /// do. A view should see it when its box lies wholly in the image, no pedestrian nearer
    /// the camera covers `ghost_cover` of it, and none of the view's tracks stands there;
    /// static occluders are unknown, so the evidence must outweigh the supporting views.
    pub ghost_check: bool,
    pub ghost_cover: f64,
    /// The evidence is averaged over frames with this memory (each frame weighs 1 - memory) ...
    pub ghost_memory: f64,
    /// ... and a pedestrian whose average reaches this is not reported.
    pub ghost_threshold: f64,
    /// Automatic correspondence: a pedestrian that has stayed within `static_radius_m` of
    /// where it was born for this many frames (0: never) is static clutter (a tree or a post
    /// the detector fires on) and is not reported until it moves. A person who walks in and
    /// then waits has moved since birth and stays reported; one standing still from first
    /// sight is hidden until they move. 100 frames: 14 s of PETS 2009 (a walker covers 18 m).
    pub static_frames: u32,
    pub static_radius_m: f64,
    /// A pedestrian three views or more support is placed again without the track whose feet
    /// lie beyond the link gate of the first estimate (a view tracker that swapped people).
    pub reject_outliers: bool,
    /// Automatic correspondence: re-identification by colour signature (sent by trackers that
    /// have pixels). A pedestrian at most `reid_window_frames` old whose signature matches one
    /// of the pedestrians that ended in the last `reid_memory_frames` frames ...
    pub reid: bool,
    pub reid_window_frames: u32,
    pub reid_memory_frames: u32,
    /// ... at least this well (Bhattacharyya coefficient, mean of torso and legs; on the S2.L2
    /// twin one person's signatures in two presences agree to 0.94-0.999, but a third of other
    /// pairs reach 0.9: dark clothes look alike) ...
    pub reid_similarity: f64,
    /// ... and better by this margin than any other of them ...
    pub reid_margin: f64,
    /// ... both signatures averaged over at least this many observations (one per supporting
    /// view track per frame; an ended pedestrian with this many no longer returns by position) ...
    pub reid_min_observations: u32,
    /// ... and that was born where the ended one could have walked to (the return gate plus
    /// this many metres per frame unseen), takes its id: a person who left and came back.
    pub reid_speed_m: f64,
    /// Signatures are averaged over about this many observations (later ones weigh 1 / this).
    pub signature_horizon: u32,
    /// Automatic correspondence: the revised tracks (see [`crate::Revision`]) are written this
    /// many frames late, so that identity decisions taken within that time correct the frames
    /// before them (0: written as fused, unrevised). The live tracks are not delayed. 63: the
    /// re-identification window plus `backfill_frames`, so a re-identification renames every
    /// row its young pedestrian was written with.
    pub report_lag_frames: u32,
    /// A pedestrian born (or back) is written this many frames before, at its first position:
    /// its view tracks were there, waiting `birth_frames` to be confirmed.
    pub backfill_frames: u32,
    /// Gaps of at most this many frames in a pedestrian's rows are filled by linear
    /// interpolation, inside the area (a pedestrian nobody supported for a moment, or withheld
    /// as a ghost for a moment, is not reported meanwhile).
    pub fill_gap_frames: u32,
    /// A pedestrian merged into another is withdrawn from the last `duplicate_frames` frames
    /// before the merge wherever it stood within `duplicate_gate_m` of that one: two reports
    /// of one person.
    pub duplicate_frames: u32,
    pub duplicate_gate_m: f64,
    /// A pedestrian that ends (or merges away) with fewer rows than this (backfilled and
    /// interpolated ones included), all of them still held back, is withdrawn: a fragment too
    /// short to be a person's track.
    pub min_track_frames: u32,
    /// Velocity from the fused history: v = s v + (1 - s) (G_t - G_t-1), metres per frame.
    pub velocity_smoothing: f64,
    /// Boxes drawn for fused positions in views where no track is linked: a person this tall
    /// (metres) ...
    pub person_height_m: f64,
    /// ... and this wide for their height (PETS 2009 S2.L2 annotations: about 0.4).
    pub box_aspect: f64,
    /// The ground tracked, `[x0, y0, x1, y1]` metres (the stage takes the sequence manifest's
    /// `area` when this is unset): pedestrians start and are reported only inside it.
    pub area: Option<[f64; 4]>,
    /// Seed of every random draw (Eq. 10's pairs).
    pub seed: u64,
}

impl Default for FuserConfig {
    fn default() -> Self {
        FuserConfig {
            delta: 2.0 / 23.0,
            sigma_sim_m: 0.3,
            pairs_per_particle: 2,
            min_axis_angle_deg: 20.0,
            angle_weighting: false,
            correspondence: Correspondence::Automatic,
            link_gate_m: 1.0,
            foot_uncertainty: 0.15,
            lost_gate_growth_m: 0.1,
            lost_velocity_decay: 0.8,
            support_missed: 1,
            keep_gate_m: 1.5,
            break_frames: 2,
            birth_frames: 3,
            birth_clearance_m: 0.5,
            crowd_radius_m: 1.0,
            merge_gate_m: 0.6,
            merge_frames: 2,
            end_frames: 10,
            return_frames: 40,
            return_gate_m: 3.0,
            report_unsupported: 0,
            ghost_check: true,
            ghost_cover: 0.4,
            ghost_memory: 0.8,
            ghost_threshold: 0.5,
            static_frames: 100,
            static_radius_m: 2.5,
            reject_outliers: true,
            reid: true,
            reid_window_frames: 60,
            reid_memory_frames: 1000,
            reid_similarity: 0.98,
            reid_margin: 0.01,
            reid_min_observations: 8,
            reid_speed_m: 0.3,
            signature_horizon: 50,
            report_lag_frames: 63,
            backfill_frames: 3,
            fill_gap_frames: 5,
            duplicate_frames: 10,
            duplicate_gate_m: 1.0,
            min_track_frames: 15,
            velocity_smoothing: 0.5,
            person_height_m: 1.75,
            box_aspect: 0.4,
            area: None,
            seed: 1,
        }
    }
}

impl FuserConfig {
    /// Whether ground point `p` lies in the tracked area (everywhere without one).
    pub fn in_area(&self, p: &crowdtrack_shared::geometry::GroundPoint) -> bool {
        self.area.is_none_or(|a| p.within(&a))
    }

    /// The link gate of a pedestrian nobody has seen for `frames` frames: it grows by
    /// `lost_gate_growth_m` a frame from `link_gate_m`, up to `cap` metres.
    pub fn lost_gate_m(&self, frames: u32, cap: f64) -> f64 {
        (self.link_gate_m + self.lost_gate_growth_m * frames as f64).min(cap)
    }

    /// Reads a TOML file of overrides (`source_name` names it in errors) and checks it.
    pub fn from_toml(text: &str, source_name: &str) -> Result<FuserConfig, ConfigError> {
        let config: FuserConfig = toml::from_str(text).map_err(|e| ConfigError::Syntax {
            source_name: source_name.to_string(),
            line: e.span().map(|s| text[..s.start].lines().count().max(1)).unwrap_or(0),
            message: e.message().to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every value against the range it can be used in.
    pub fn validate(&self) -> Result<(), ConfigError> {
        fn check(ok: bool, field: &'static str, value: impl ToString, rule: &'static str) -> Result<(), ConfigError> {
            if ok {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value: value.to_string(),
                    rule,
                })
            }
        }
        let metres = |v: f64| v.is_finite() && v > 0.0 && v <= 100.0;
        check(
            self.delta.is_finite() && (0.0..=1e6).contains(&self.delta),
            "delta",
            self.delta,
            "must be in [0, 1e6]",
        )?;
        check(
            metres(self.sigma_sim_m),
            "sigma_sim_m",
            self.sigma_sim_m,
            "must be in (0, 100] metres",
        )?;
        check(
            (1..=64).contains(&self.pairs_per_particle),
            "pairs_per_particle",
            self.pairs_per_particle,
            "must be 1 to 64",
        )?;
        check(
            self.min_axis_angle_deg.is_finite() && (0.0..90.0).contains(&self.min_axis_angle_deg),
            "min_axis_angle_deg",
            self.min_axis_angle_deg,
            "must be in [0, 90) degrees",
        )?;
        check(
            metres(self.link_gate_m),
            "link_gate_m",
            self.link_gate_m,
            "must be in (0, 100] metres",
        )?;
        check(
            self.foot_uncertainty.is_finite() && (0.0..=1.0).contains(&self.foot_uncertainty),
            "foot_uncertainty",
            self.foot_uncertainty,
            "must be in [0, 1] box heights",
        )?;
        check(
            metres(self.keep_gate_m) && self.keep_gate_m >= self.link_gate_m,
            "keep_gate_m",
            self.keep_gate_m,
            "must be in (0, 100] metres and at least link_gate_m",
        )?;
        check(
            self.birth_clearance_m.is_finite() && (0.0..=100.0).contains(&self.birth_clearance_m),
            "birth_clearance_m",
            self.birth_clearance_m,
            "must be in [0, 100] metres",
        )?;
        check(
            metres(self.return_gate_m),
            "return_gate_m",
            self.return_gate_m,
            "must be in (0, 100] metres",
        )?;
        check(
            self.crowd_radius_m.is_finite() && (0.0..=100.0).contains(&self.crowd_radius_m),
            "crowd_radius_m",
            self.crowd_radius_m,
            "must be in [0, 100] metres",
        )?;
        check(
            self.duplicate_gate_m.is_finite() && (0.0..=100.0).contains(&self.duplicate_gate_m),
            "duplicate_gate_m",
            self.duplicate_gate_m,
            "must be in [0, 100] metres",
        )?;
        check(
            self.merge_gate_m.is_finite() && (0.0..=100.0).contains(&self.merge_gate_m),
            "merge_gate_m",
            self.merge_gate_m,
            "must be in [0, 100] metres",
        )?;
        for (field, v) in [
            ("merge_frames", self.merge_frames),
            ("return_frames", self.return_frames),
            ("support_missed", self.support_missed),
            ("break_frames", self.break_frames),
            ("birth_frames", self.birth_frames),
            ("end_frames", self.end_frames),
            ("report_unsupported", self.report_unsupported),
            ("static_frames", self.static_frames),
            ("reid_window_frames", self.reid_window_frames),
            ("reid_memory_frames", self.reid_memory_frames),
            ("report_lag_frames", self.report_lag_frames),
            ("backfill_frames", self.backfill_frames),
            ("fill_gap_frames", self.fill_gap_frames),
            ("duplicate_frames", self.duplicate_frames),
            ("min_track_frames", self.min_track_frames),
        ] {
            check(v <= 10_000, field, v, "must be at most 10000 frames")?;
        }
        check(
            (1..=10_000).contains(&self.reid_min_observations),
            "reid_min_observations",
            self.reid_min_observations,
            "must be 1 to 10000 observations",
        )?;
        check(
            self.report_unsupported <= self.end_frames,
            "report_unsupported",
            self.report_unsupported,
            "must be at most end_frames",
        )?;
        check(
            self.lost_gate_growth_m.is_finite() && (0.0..=10.0).contains(&self.lost_gate_growth_m),
            "lost_gate_growth_m",
            self.lost_gate_growth_m,
            "must be in [0, 10] metres per frame",
        )?;
        for (field, v) in [
            ("lost_velocity_decay", self.lost_velocity_decay),
            ("ghost_cover", self.ghost_cover),
            ("ghost_memory", self.ghost_memory),
            ("ghost_threshold", self.ghost_threshold),
            ("reid_similarity", self.reid_similarity),
            ("reid_margin", self.reid_margin),
        ] {
            check(v.is_finite() && (0.0..=1.0).contains(&v), field, v, "must be in [0, 1]")?;
        }
        check(
            self.reid_speed_m.is_finite() && (0.0..=10.0).contains(&self.reid_speed_m),
            "reid_speed_m",
            self.reid_speed_m,
            "must be in [0, 10] metres per frame",
        )?;
        check(
            (1..=10_000).contains(&self.signature_horizon),
            "signature_horizon",
            self.signature_horizon,
            "must be 1 to 10000 observations",
        )?;
        check(
            self.static_radius_m.is_finite() && (0.0..=100.0).contains(&self.static_radius_m),
            "static_radius_m",
            self.static_radius_m,
            "must be in [0, 100] metres",
        )?;
        check(
            (0.0..1.0).contains(&self.velocity_smoothing),
            "velocity_smoothing",
            self.velocity_smoothing,
            "must be in [0, 1)",
        )?;
        check(
            self.person_height_m.is_finite() && (0.5..=3.0).contains(&self.person_height_m),
            "person_height_m",
            self.person_height_m,
            "must be 0.5 to 3 metres",
        )?;
        if let Some([x0, y0, x1, y1]) = self.area {
            check(
                [x0, y0, x1, y1].iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1,
                "area",
                format!("[{x0}, {y0}, {x1}, {y1}]"),
                "must be [x0, y0, x1, y1] with x0 < x1 and y0 < y1",
            )?;
        }
        check(
            self.box_aspect.is_finite() && (0.05..=2.0).contains(&self.box_aspect),
            "box_aspect",
            self.box_aspect,
            "must be 0.05 to 2",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        FuserConfig::default().validate().unwrap();
        let e = FuserConfig::from_toml("delta = -1.0", "f.toml").unwrap_err();
        assert!(e.to_string().contains("delta = -1"), "{e}");
        let e = FuserConfig::from_toml("\n\nsigma_sim_m = \"x\"", "f.toml").unwrap_err();
        assert!(e.to_string().starts_with("f.toml:3:"), "{e}");
        let e = FuserConfig::from_toml("keep_gate_m = 0.5", "f.toml").unwrap_err();
        assert!(e.to_string().contains("at least link_gate_m"), "{e}");
        let e = FuserConfig::from_toml("reid_min_observations = 0", "f.toml").unwrap_err();
        assert!(e.to_string().contains("reid_min_observations = 0"), "{e}");
        let e = FuserConfig::from_toml("duplicate_gate_m = -1.0", "f.toml").unwrap_err();
        assert!(e.to_string().contains("duplicate_gate_m = -1"), "{e}");
        let e = FuserConfig::from_toml("report_lag_frames = 20000", "f.toml").unwrap_err();
        assert!(e.to_string().contains("report_lag_frames = 20000"), "{e}");
        let e = FuserConfig::from_toml("unknown = 1", "f.toml").unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
        let c = FuserConfig::from_toml("correspondence = \"annotations\"\ndelta = 0.0", "f.toml").unwrap();
        assert_eq!(c.correspondence, Correspondence::Annotations);
        assert_eq!(c.delta, 0.0);
    }
}
