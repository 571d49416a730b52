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

/// Fuser parameters. Distances are metres, times seconds, speeds metres per second; frame
/// counts appear nowhere: a time is converted with the sequence's frame rate ([`Self::fps`])
/// and the frame numbers of what the fuser sees, so skipped frames count. Each default says
/// where it comes from; those tuned at PETS 2009's 7 frames/s lie strictly between the frame
/// thresholds they replace, so 7 frames/s behaves as the frame counts did.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FuserConfig {
    /// The sequence's frame rate (frames per second): a time between frames t0 and t1 is
    /// `(t1 - t0) / fps`. Not read from TOML: the stage takes the sequence manifest's (`--fps`
    /// overrides it); 7 (PETS 2009) for `fuser bench` and the tests unless set.
    #[serde(skip)]
    pub fps: f64,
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
    /// principal axis the gate widens to the ground length of the feet's uncertainty. It holds
    /// for a prediction `link_gate_step_s` ahead of the pedestrian's last position ...
    pub link_gate_m: f64,
    /// ... (1/7 s: one frame of PETS 2009, the step 1 m was set for when the fuser was
    /// written) ...
    pub link_gate_step_s: f64,
    /// ... and grows by this much per second the prediction reaches further (m/s): the
    /// prediction's error grows with the time it spans, most for a young pedestrian, whose
    /// velocity is smoothed up from zero. 0.7 m/s: about half S2.L2's walking speed (1.3 m/s,
    /// 18 m in 14 s), the error of a velocity that has taken one step of a walk; it is also
    /// what `lost_gate_growth_mps` adds. At 2.33 frames/s it widens the 1 m gate to 1.2 m.
    pub link_gate_growth_mps: f64,
    /// How far a track's foot point may be off vertically, as a share of its box height (on
    /// the S2.L2 twin 95% of tracked boxes' bottoms are within 0.12-0.14 of the height).
    pub foot_uncertainty: f64,
    /// The link gate of a pedestrian no view supports grows by this much per second unseen
    /// (m/s, up to the keep gate): its prediction is less sure the longer nobody sees it ...
    /// 0.7 m/s: 0.1 m a frame at 7 frames/s, set when the fuser was written.
    pub lost_gate_growth_mps: f64,
    /// ... and its velocity shrinks by this factor per second, applied as `rate^dt` (people
    /// stop more than they run). 0.2097152 = 0.8^7: 0.8 a frame at 7 frames/s, set when the
    /// fuser was written.
    pub lost_velocity_decay_per_s: f64,
    /// A view track supports its pedestrian while its tracker's last detection is at most this
    /// old (seconds; the trackers send the frames since it, `Particle::missed`); older, the
    /// track coasts: it keeps its link and receives feedback, but places nobody. 0.2 s: one
    /// missed frame at 7 frames/s (1/7 = 0.14 s <= 0.2 < 2/7 s), as long as the frame tracker
    /// reported its own targets when this was chosen.
    pub support_missed_s: f64,
    /// A linked view track whose feet stay farther than this from its pedestrian's prediction
    /// ...
    pub keep_gate_m: f64,
    /// ... for this long (seconds, from the first such frame; frames where the track coasts
    /// add nothing) is unlinked. 0.2 s: the third frame in a row at 7 frames/s (2/7 s), as
    /// `break_frames = 2` chose on ten seeds of the S2.L2 twin.
    pub break_s: f64,
    /// A view track no pedestrian takes for this long (seconds from its first frame unlinked)
    /// starts a new pedestrian ... 0.2 s: its third frame at 7 frames/s (2/7 s), as
    /// `birth_frames = 3` chose on three seeds of the S2.L2 twin (better than 2).
    pub birth_s: f64,
    /// ... unless an existing pedestrian stands within this distance (a second track of the
    /// same person in that view).
    pub birth_clearance_m: f64,
    /// A track seen by its view alone starts a pedestrian only if no pedestrian its view
    /// already tracks stands within this distance (metres); there another view must agree.
    pub crowd_radius_m: f64,
    /// Two pedestrians seen by different views standing within this distance (metres) ...
    pub merge_gate_m: f64,
    /// ... for this long (seconds, from the first frame they did) are one person: they merge.
    /// 0.1 s: their second frame together at 7 frames/s (1/7 s), as `merge_frames = 2` (3 made
    /// no measurable difference on the S2.L2 twin, 5 cost MOTA).
    pub merge_s: f64,
    /// A pedestrian no view has supported for longer than this (seconds since its last
    /// support) ends; until then a track reappearing near its predicted position rejoins it
    /// with its id. 1.5 s: 10 frames at 7 frames/s (10/7 = 1.43 <= 1.5 < 11/7 s), set when the
    /// fuser was written.
    pub end_s: f64,
    /// An ended pedestrian is remembered this long (seconds since it ended): a track starting
    /// where it could have walked to (the lost gate keeps growing, up to `return_gate_m`) gets
    /// its id back. With re-identification on, only pedestrians whose signature is too thin to
    /// judge (under `reid_min_observations`) or that never moved from their birth point (static
    /// clutter) return by position; the others are left to [`reid`](Self::reid), because near
    /// an edge where many leave and come back the nearest lost pedestrian is more often than
    /// not someone else. 5.8 s: 40 frames at 7 frames/s (40/7 = 5.71 <= 5.8 < 41/7 s), the
    /// window returns were measured with (on against off, five seeds of the S2.L2 twin).
    pub return_s: f64,
    pub return_gate_m: f64,
    /// Unsupported pedestrians are still reported (at their predicted position) until nobody
    /// has supported them for longer than this (seconds). 0: never (0 frames).
    pub report_unsupported_s: f64,
    /// A pedestrian no view supports moves to the mean of the simulator's samples for it (the
    /// simulator as the occlusion prior) instead of coasting on its own velocity; without
    /// samples for it, it coasts. Off by default: measured in docs/frame-rates.md.
    pub coast_on_simulator: bool,
    /// Automatic correspondence: do not report a pedestrian that more views should see than
    /// do. A view should see it when its box lies wholly in the image, no pedestrian nearer
    /// the camera covers `ghost_cover` of it, and none of the view's tracks stands there;
    /// static occluders are unknown, so the evidence must outweigh the supporting views.
    pub ghost_check: bool,
    pub ghost_cover: f64,
    /// The evidence is averaged over time with this time constant (seconds): a frame's evidence
    /// weighs `1 - exp(-dt / ghost_memory_s)`, dt the time since the previous fused frame.
    /// 0.64 s = (1/7) / ln(1/0.8): a memory of 0.8 a frame at 7 frames/s, set when the ghost
    /// check was written ...
    pub ghost_memory_s: f64,
    /// ... and a pedestrian whose average reaches this is not reported.
    pub ghost_threshold: f64,
    /// Automatic correspondence: a pedestrian that has stayed within `static_radius_m` of
    /// where it was born for this long (seconds; 0: never) is static clutter (a tree or a post
    /// the detector fires on) and is not reported until it moves. A person who walks in and
    /// then waits has moved since birth and stays reported; one standing still from first
    /// sight is hidden until they move. 14.2 s: 100 frames at 7 frames/s (99/7 < 14.2 <=
    /// 100/7 s), chosen on ten seeds of the S2.L2 twin (a walker covers 18 m meanwhile).
    pub static_s: f64,
    pub static_radius_m: f64,
    /// A pedestrian three views or more support is placed again without the track whose feet
    /// lie beyond the link gate of the first estimate (a view tracker that swapped people).
    pub reject_outliers: bool,
    /// Automatic correspondence: re-identification by colour signature (sent by trackers that
    /// have pixels). A pedestrian at most `reid_window_s` old whose signature matches one of
    /// the pedestrians that ended in the last `reid_memory_s` ...
    pub reid: bool,
    /// 8.6 s: 60 frames at 7 frames/s (60/7 = 8.57 <= 8.6 < 61/7 s), set with
    /// re-identification.
    pub reid_window_s: f64,
    /// 142.9 s: 1000 frames at 7 frames/s (1000/7 = 142.86 <= 142.9 < 1001/7 = 143 s), set
    /// with re-identification.
    pub reid_memory_s: f64,
    /// ... at least this well (Bhattacharyya coefficient, mean of torso and legs; on the S2.L2
    /// twin one person's signatures in two presences agree to 0.94-0.999, but a third of other
    /// pairs reach 0.9: dark clothes look alike) ...
    pub reid_similarity: f64,
    /// ... and better by this margin than any other of them ...
    pub reid_margin: f64,
    /// ... both signatures averaged over at least this many observations (one per supporting
    /// view track per frame; an ended pedestrian with this many no longer returns by position).
    /// A count, not a time: what makes an average of colour histograms trustworthy is how many
    /// images went into it (three views give three a frame), whatever the frame rate ...
    pub reid_min_observations: u32,
    /// ... and that was born where the ended one could have walked to (the return gate plus
    /// this many metres per second unseen), takes its id: a person who left and came back.
    /// 2.1 m/s: 0.3 m a frame at 7 frames/s, set with re-identification.
    pub reid_speed_mps: f64,
    /// Signatures are averaged over about this many observations (later ones weigh 1 / this).
    /// A count for the same reason as `reid_min_observations`: it is the number of images the
    /// average forgets over, not a time.
    pub signature_horizon: u32,
    /// Automatic correspondence: the revised tracks (see [`crate::Revision`]) are written this
    /// late (seconds; held as the fewest frames that last this long at the sequence's rate),
    /// so that identity decisions taken within that time correct the frames before them (0:
    /// written as fused, unrevised). The live tracks are not delayed. 9 s: 63 frames at 7
    /// frames/s, the re-identification window (60 frames) plus `backfill_s` (3), so a
    /// re-identification renames every row its young pedestrian was written with.
    pub report_lag_s: f64,
    /// A pedestrian born (or back) is written over the frames up to this long before, at its
    /// first position: its view tracks were there, waiting `birth_s` to be confirmed. 0.5 s:
    /// 3 frames at 7 frames/s (3/7 = 0.43 <= 0.5 < 4/7 s), the frames a birth waited.
    pub backfill_s: f64,
    /// Gaps in a pedestrian's rows are filled by linear interpolation, inside the area, when
    /// its rows either side are at most this far apart (seconds; a pedestrian nobody supported
    /// for a moment, or withheld as a ghost for a moment, is not reported meanwhile). 0.9 s:
    /// 5 missing frames at 7 frames/s (rows 6/7 = 0.86 <= 0.9 < 7/7 s apart; 10 was tried on
    /// the S2.L2 twin, no better).
    pub fill_gap_s: f64,
    /// A pedestrian merged into another is withdrawn from the frames up to `duplicate_s`
    /// before the merge wherever it stood within `duplicate_gate_m` of that one: two reports
    /// of one person. 1.5 s: 10 frames at 7 frames/s (10/7 = 1.43 <= 1.5 < 11/7 s; 20, near
    /// or not, cost MOTA on the S2.L2 twin).
    pub duplicate_s: f64,
    pub duplicate_gate_m: f64,
    /// A pedestrian that ends (or merges away) with fewer rows than this lasts (seconds, a
    /// row lasting a frame: rows / fps; backfilled and interpolated ones included), all of them
    /// still held back, is withdrawn: a fragment too short to be a person's track. 2.1 s: 15
    /// rows at 7 frames/s (14/7 = 2 < 2.1 <= 15/7 s; 20 was tried on the S2.L2 twin, no better).
    pub min_track_s: f64,
    /// Velocity from the fused history, metres per second: v = s v + (1 - s) (G_t - G_t0) / dt
    /// with s = exp(-dt / velocity_smoothing_s), dt the time since the previous position.
    /// 0.206 s = (1/7) / ln 2: s = 0.5 a frame at 7 frames/s, set when the fuser was written.
    pub velocity_smoothing_s: f64,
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

/// PETS 2009's frame rate, where every default given in frames was tuned.
pub const PETS_FPS: f64 = 7.0;

impl Default for FuserConfig {
    fn default() -> Self {
        FuserConfig {
            fps: PETS_FPS,
            delta: 2.0 / 23.0,
            sigma_sim_m: 0.3,
            pairs_per_particle: 2,
            min_axis_angle_deg: 20.0,
            angle_weighting: false,
            correspondence: Correspondence::Automatic,
            link_gate_m: 1.0,
            link_gate_step_s: 1.0 / PETS_FPS,
            link_gate_growth_mps: 0.7,
            foot_uncertainty: 0.15,
            lost_gate_growth_mps: 0.7,
            lost_velocity_decay_per_s: 0.2097152,
            support_missed_s: 0.2,
            keep_gate_m: 1.5,
            break_s: 0.2,
            birth_s: 0.2,
            birth_clearance_m: 0.5,
            crowd_radius_m: 1.0,
            merge_gate_m: 0.6,
            merge_s: 0.1,
            end_s: 1.5,
            return_s: 5.8,
            return_gate_m: 3.0,
            report_unsupported_s: 0.0,
            coast_on_simulator: false,
            ghost_check: true,
            ghost_cover: 0.4,
            ghost_memory_s: time_constant(0.8, PETS_FPS),
            ghost_threshold: 0.5,
            static_s: 14.2,
            static_radius_m: 2.5,
            reject_outliers: true,
            reid: true,
            reid_window_s: 8.6,
            reid_memory_s: 142.9,
            reid_similarity: 0.98,
            reid_margin: 0.01,
            reid_min_observations: 8,
            reid_speed_mps: 2.1,
            signature_horizon: 50,
            report_lag_s: 9.0,
            backfill_s: 0.5,
            fill_gap_s: 0.9,
            duplicate_s: 1.5,
            duplicate_gate_m: 1.0,
            min_track_s: 2.1,
            velocity_smoothing_s: time_constant(0.5, PETS_FPS),
            person_height_m: 1.75,
            box_aspect: 0.4,
            area: None,
            seed: 1,
        }
    }
}

/// The time constant (seconds) of an exponential memory that keeps `per_frame` of the old
/// value each frame at `fps` frames per second: `(1 / fps) / ln(1 / per_frame)`.
pub fn time_constant(per_frame: f64, fps: f64) -> f64 {
    (1.0 / fps) / (1.0 / per_frame).ln()
}

/// The share of an exponential memory with time constant `tau_s` left after `dt_s` seconds:
/// `exp(-dt / tau)` (0 without memory, `tau_s = 0`).
pub fn kept_share(dt_s: f64, tau_s: f64) -> f64 {
    if tau_s > 0.0 { (-dt_s / tau_s).exp() } else { 0.0 }
}

impl FuserConfig {
    /// Whether ground point `p` lies in the tracked area (everywhere without one).
    pub fn in_area(&self, p: &crowdtrack_shared::geometry::GroundPoint) -> bool {
        self.area.is_none_or(|a| p.within(&a))
    }

    /// Seconds from frame `from` to frame `to` at the sequence's frame rate (0 if `to` is not
    /// later): skipped or missing frames in between count.
    pub fn elapsed_s(&self, from: u32, to: u32) -> f64 {
        to.saturating_sub(from) as f64 / self.fps
    }

    /// The link gate of a pedestrian nobody has seen for `unseen_s` seconds: it grows by
    /// `lost_gate_growth_mps` from `link_gate_m`, up to `cap` metres.
    pub fn lost_gate_m(&self, unseen_s: f64, cap: f64) -> f64 {
        (self.link_gate_m + self.lost_gate_growth_mps * unseen_s).min(cap)
    }

    /// The gate within which a free view track joins a pedestrian predicted `step_s` seconds
    /// ahead of its last position, after `unseen_s` seconds unsupported up to that position:
    /// the lost gate, widened by `link_gate_growth_mps` for every second the prediction
    /// reaches beyond `link_gate_step_s`, up to the keep gate.
    pub fn link_gate_at(&self, unseen_s: f64, step_s: f64) -> f64 {
        let longer = (step_s - self.link_gate_step_s).max(0.0);
        (self.lost_gate_m(unseen_s, self.keep_gate_m) + self.link_gate_growth_mps * longer).min(self.keep_gate_m)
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
            self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0,
            "fps",
            self.fps,
            "must be in (0, 1000] frames per second",
        )?;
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
            ("link_gate_step_s", self.link_gate_step_s),
            ("support_missed_s", self.support_missed_s),
            ("break_s", self.break_s),
            ("birth_s", self.birth_s),
            ("merge_s", self.merge_s),
            ("end_s", self.end_s),
            ("return_s", self.return_s),
            ("report_unsupported_s", self.report_unsupported_s),
            ("ghost_memory_s", self.ghost_memory_s),
            ("static_s", self.static_s),
            ("reid_window_s", self.reid_window_s),
            ("reid_memory_s", self.reid_memory_s),
            ("report_lag_s", self.report_lag_s),
            ("backfill_s", self.backfill_s),
            ("fill_gap_s", self.fill_gap_s),
            ("duplicate_s", self.duplicate_s),
            ("min_track_s", self.min_track_s),
            ("velocity_smoothing_s", self.velocity_smoothing_s),
        ] {
            check(
                v.is_finite() && (0.0..=3600.0).contains(&v),
                field,
                v,
                "must be in [0, 3600] seconds",
            )?;
        }
        for (field, v) in [
            ("link_gate_growth_mps", self.link_gate_growth_mps),
            ("lost_gate_growth_mps", self.lost_gate_growth_mps),
            ("reid_speed_mps", self.reid_speed_mps),
        ] {
            check(
                v.is_finite() && (0.0..=100.0).contains(&v),
                field,
                v,
                "must be in [0, 100] metres per second",
            )?;
        }
        check(
            (1..=10_000).contains(&self.reid_min_observations),
            "reid_min_observations",
            self.reid_min_observations,
            "must be 1 to 10000 observations",
        )?;
        check(
            self.report_unsupported_s <= self.end_s,
            "report_unsupported_s",
            self.report_unsupported_s,
            "must be at most end_s",
        )?;
        for (field, v) in [
            ("lost_velocity_decay_per_s", self.lost_velocity_decay_per_s),
            ("ghost_cover", self.ghost_cover),
            ("ghost_threshold", self.ghost_threshold),
            ("reid_similarity", self.reid_similarity),
            ("reid_margin", self.reid_margin),
        ] {
            check(v.is_finite() && (0.0..=1.0).contains(&v), field, v, "must be in [0, 1]")?;
        }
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
        let e = FuserConfig::from_toml("report_lag_s = 20000.0", "f.toml").unwrap_err();
        assert!(
            e.to_string()
                .contains("report_lag_s = 20000: must be in [0, 3600] seconds"),
            "{e}"
        );
        let e = FuserConfig::from_toml("reid_speed_mps = -1.0", "f.toml").unwrap_err();
        assert!(e.to_string().contains("metres per second"), "{e}");
        let e = FuserConfig::from_toml("report_unsupported_s = 2.0", "f.toml").unwrap_err();
        assert!(e.to_string().contains("at most end_s"), "{e}");
        // The frame rate is the sequence's, not a tuning: TOML cannot set it ...
        let e = FuserConfig::from_toml("fps = 7.0", "f.toml").unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
        // ... and the old frame counts are gone.
        let e = FuserConfig::from_toml("end_frames = 10", "f.toml").unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
        let bad = FuserConfig {
            fps: 0.0,
            ..FuserConfig::default()
        };
        assert!(bad.validate().unwrap_err().to_string().starts_with("fps = 0"));
        let e = FuserConfig::from_toml("unknown = 1", "f.toml").unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
        let c = FuserConfig::from_toml("correspondence = \"annotations\"\ndelta = 0.0", "f.toml").unwrap();
        assert_eq!(c.correspondence, Correspondence::Annotations);
        assert_eq!(c.delta, 0.0);
    }
}
