//! Every parameter of the frame tracker, with where its value comes from. Loadable from TOML
//! (any subset of the fields; the rest keep these defaults).

use serde::Deserialize;

/// How detections are assigned to trackers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Assignment {
    /// The paper's greedy strategy: repeatedly the best remaining pair above tau.
    Greedy,
    /// The exact optimum: most pairs above tau, then the largest total score (Hungarian).
    Hungarian,
}

/// Frame tracker parameters. Lengths are shares of the target's box height (h); times are
/// seconds (`_s`), rates per second (`_per_s`), random walks per square root of a second
/// (`_per_sqrt_s`). The tracker converts them with the sequence's frame rate and the time
/// actually elapsed between its steps ([`crate::time::TimeBase`]). Where a default says "at
/// 7 frames/s", it is the value the tracker was tuned with on PETS 2009 (7 frames/s) when its
/// parameters were counted in frames, converted so that behaviour there is unchanged.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerConfig {
    /// Particles per target. Breitenstein et al. use 100.
    pub particles: usize,
    /// Spread of a new target's particles around its detection (standard deviation, h). Paper:
    /// "initially proportional to the size of the patch"; 0.08 h is about Breitenstein's 3-6
    /// pixels for 50-80 pixel people.
    pub init_sigma_position: f32,
    /// Spread of a new target's particle velocities (standard deviation, h per second): 0.04 h
    /// per frame at 7 frames/s.
    pub init_sigma_velocity_per_s: f32,
    /// Eq. 1's position noise, a random walk: standard deviation after one second, h (the
    /// spread over `dt` seconds is this times `sqrt(dt)`), for a target just started. At
    /// 7 frames/s the old 0.08 h per frame after one tracked frame: 0.08 * 0.95 * sqrt(7).
    pub sigma_position_per_sqrt_s: f32,
    /// Eq. 2's velocity noise, a random walk: standard deviation of the velocity change after
    /// one second, h per second, for a target just started. At 7 frames/s the old 0.04 h per
    /// frame per frame after one tracked frame: 0.04 * 0.95 * 7^1.5.
    pub sigma_velocity_per_sqrt_s: f32,
    /// The noise shrinks by this factor per second of tracking with detections ("decrease as
    /// the number of successfully tracked frames increases"), applied as `rate^t`: 0.95 per
    /// tracked frame at 7 frames/s, 0.95^7 ...
    pub sigma_decay_per_s: f32,
    /// ... down to this share of its value for a target just started: the old 0.4 of the
    /// per-frame noise, whose first tracked frame already counted (0.4 / 0.95).
    pub sigma_floor: f32,
    /// Eq. 5 weights beta : gamma : eta = 20 : 2 : 1 (the seed paper, after Breitenstein).
    pub beta: f32,
    pub gamma: f32,
    pub eta: f32,
    /// Standard deviation of p_N(p - d*) in Eq. 5, h.
    pub sigma_detection: f32,
    /// Eq. 3: weight of the particles' support for a detection against the classifier's score.
    pub alpha: f32,
    /// Eq. 3 threshold tau: pairs scoring less are never associated.
    pub tau: f32,
    /// Eq. 4 speed (h per second) above which the position gate becomes a cone along the
    /// velocity: 0.05 h per frame at 7 frames/s.
    pub tau_v_per_s: f32,
    /// Eq. 4 size term: standard deviation of the relative height difference.
    pub sigma_size: f32,
    /// Eq. 4 position term: standard deviation of the distance for a prediction over no time,
    /// h; over `dt` seconds it is `sqrt(sigma_gate^2 + (prediction_error_per_s * dt)^2)`, so
    /// that it is 0.25 h at 7 frames/s, chosen there on S2.L1 with our HOG detections (0.4 and
    /// 0.6 gave more identity switches): sqrt(0.25^2 - (0.5 / 7)^2).
    pub sigma_gate: f32,
    /// Eq. 3's particle support: standard deviation of p_N between a detection and the
    /// particles for a prediction over no time, h; it grows with `dt` as the gate does, to
    /// 0.3 h at 7 frames/s: sqrt(0.3^2 - (0.5 / 7)^2).
    pub sigma_particle: f32,
    /// How fast a constant-velocity prediction's error grows, h per second: the growth of the
    /// gate's and the support's spreads with the elapsed time (at 2.33 frames/s the gate is
    /// 0.32 h). 0.5 h/s, about a velocity estimate's error (a tenth of a height of foot
    /// jitter over a fifth of a second); on the S2.L2 twin at 2.33 frames/s (HOG, 3 views) it
    /// kept MOTA (0.602 against 0.601 without growth, 0.571 with 1.05 h/s) and raised IDF1
    /// (0.441 against 0.422).
    pub prediction_error_per_s: f32,
    /// Eq. 4 cone: its width at the target (standard deviation across the velocity, h) ...
    pub sigma_cone: f32,
    /// ... growing by this per pixel along the velocity.
    pub cone_slope: f32,
    /// Eq. 6: standard deviation of p_N between a missed target and the nearest associated
    /// one, h (two people in the same frame: no time).
    pub sigma_occlusion: f32,
    /// Detections scoring below this are ignored.
    pub min_detection_score: f32,
    /// Start targets automatically from detection chains (false: only the targets given with
    /// their ids, the paper's manual initialisation from annotations).
    pub auto_init: bool,
    /// Automatic initialisation: a new target needs a chain of unassociated detections, one
    /// per step, spanning at least this long from its first to its last detection
    /// (Breitenstein: "detections that persist for a few frames"). 0.4 s: the old 4
    /// consecutive frames at 7 frames/s (a span of 3/7 s; 2-3 frames started targets on false
    /// alarms on S2.L1 with our HOG detections) ...
    pub init_span_s: f32,
    /// ... and holding at least this many detections (a count of evidence: one detection is
    /// no chain). 2: at 7 frames/s the span decides; at 2.33 frames/s the span is reached with
    /// two detections, so a chain takes the same time at both rates (3 lowered the S2.L2
    /// twin's MOTA there from 0.602 to 0.565).
    pub init_detections: u32,
    /// A chain is extended by a detection overlapping its last one with at least this IoU ...
    pub init_iou: f32,
    /// ... or else by the nearest detection of similar height whose foot lies within
    /// `(init_link_radius + init_link_speed_per_s * dt) * h` of the chain's last foot, `dt`
    /// the seconds since that detection: at low frame rates a walker's boxes no longer
    /// overlap. The base radius (h) would allow for the detector's jitter; 0, since the IoU
    /// link covers jitter and any base would change how chains form at 7 frames/s.
    pub init_link_radius: f32,
    /// Fastest walk a chain follows, h per second: 1.7 m/s for a 1.7 m person, a brisk walk
    /// (1.4 m/s is 0.8 h/s), at 2.33 frames/s a reach of 0.43 h. Not more: at 7 frames/s the
    /// reach (1/7 h) with `init_link_height` then lies inside what the IoU link accepts for
    /// boxes of one shape, so chains form there as before (1.2 h/s changed them on the twin).
    pub init_link_speed_per_s: f32,
    /// Largest relative height difference between a chain's last detection and the one the
    /// distance link adds: 0.1, a HOG detector's jitter of about two pyramid steps (1.05).
    pub init_link_height: f32,
    /// Termination: a target with no associated detection for longer than this stops (the
    /// paper: "no associated detection results for a while"). 1.5 s: the old 10 frames at
    /// 7 frames/s (10/7 <= 1.5 < 11/7).
    pub max_missed_s: f32,
    /// ... or this long while the fuser feeds its position back (the person is occluded here
    /// but other views see it: Sec. III.C's feedback carries it through). 7.2 s: the old 50
    /// frames at 7 frames/s.
    pub max_missed_fed_back_s: f32,
    /// Targets are reported while their last associated detection is at most this old. 0.2 s:
    /// the old 1 frame at 7 frames/s, chosen on S2.L1 (longer coasting in the image adds more
    /// false positives than it recovers).
    pub report_missed_s: f32,
    /// Two targets overlapping more than this in steps at least `duplicate_s` apart (and in
    /// every step between): the younger stops.
    pub duplicate_iou: f32,
    /// 0.25 s: the old 3 consecutive frames at 7 frames/s (a span of 2/7 s).
    pub duplicate_s: f32,
    /// Share of its box size a target keeps at each associated detection, the rest from the
    /// detection: an average over detections (a count of evidence, not a time: it smooths
    /// the detector's jitter, which comes per detection). 0.5 as at 7 frames/s; as a time
    /// constant (halfway per 1/7 s) it lowered the S2.L2 twin's MOTA at 2.33 frames/s from
    /// 0.602 to 0.598 and IDF1 from 0.441 to 0.432.
    pub size_memory: f32,
    /// Feedback: standard deviation of the Gaussian around the fed-back position, h.
    pub sigma_feedback: f32,
    pub assignment: Assignment,
    /// With pixels: a per-target online boosting classifier scores detections (Eq. 3) and
    /// particles (Eq. 5), updated every frame the target is associated.
    pub classifier: bool,
    /// Selectors and weak-classifier pool of each classifier. Grabner and Bischof use 50 / 250;
    /// 30 / 100 with 2 negatives tracks S2.L1 about as well (image MOTA 0.755 against 0.763 with
    /// 50 / 250 / 4, and 0.752 without pixels) at well under half the cost per frame.
    pub boosting_selectors: usize,
    pub boosting_pool: usize,
    /// Background patches (the target's box shifted sideways and nearby targets' boxes) per
    /// classifier update, as negatives.
    pub classifier_negatives: usize,
    /// With pixels: the colour signature of each target with a detection that no nearer
    /// person covers, sent to the fuser to re-identify people across views and absences.
    pub signatures: bool,
    /// A person in front covers a target when their box covers more than this share of its box.
    pub signature_cover: f32,
    /// Seed of every random draw.
    pub seed: u64,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            particles: 100,
            init_sigma_position: 0.08,
            init_sigma_velocity_per_s: 0.28,
            sigma_position_per_sqrt_s: 0.201_077_1,
            sigma_velocity_per_sqrt_s: 0.703_769_8,
            sigma_decay_per_s: 0.698_337_3,
            sigma_floor: 0.421_052_6,
            beta: 20.0,
            gamma: 2.0,
            eta: 1.0,
            sigma_detection: 0.1,
            alpha: 1.0,
            tau: 0.1,
            tau_v_per_s: 0.35,
            sigma_size: 0.2,
            sigma_gate: 0.239_578_7,
            sigma_particle: 0.291_372_5,
            prediction_error_per_s: 0.5,
            sigma_cone: 0.15,
            cone_slope: 0.5,
            sigma_occlusion: 0.3,
            min_detection_score: f32::NEG_INFINITY,
            auto_init: true,
            init_span_s: 0.4,
            init_detections: 2,
            init_iou: 0.4,
            init_link_radius: 0.0,
            init_link_speed_per_s: 1.0,
            init_link_height: 0.1,
            max_missed_s: 1.5,
            max_missed_fed_back_s: 7.2,
            report_missed_s: 0.2,
            duplicate_iou: 0.6,
            duplicate_s: 0.25,
            size_memory: 0.5,
            sigma_feedback: 0.1,
            assignment: Assignment::Greedy,
            classifier: true,
            boosting_selectors: 30,
            boosting_pool: 100,
            classifier_negatives: 2,
            signatures: true,
            signature_cover: 0.1,
            seed: 1,
        }
    }
}

impl TrackerConfig {
    /// Reads a TOML file of overrides; errors name the file and line, or the field whose value
    /// cannot be used.
    pub fn from_toml(text: &str, name: &str) -> Result<TrackerConfig, String> {
        let config: TrackerConfig = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start].lines().count().max(1)).unwrap_or(0);
            format!("{name}:{line}: {}", e.message())
        })?;
        config.validate().map_err(|e| format!("{name}: {e}"))?;
        Ok(config)
    }

    /// Checks every value against the range it can be used in: `field = value: rule`.
    pub fn validate(&self) -> Result<(), String> {
        fn check(ok: bool, field: &str, value: impl std::fmt::Display, rule: &str) -> Result<(), String> {
            if ok {
                Ok(())
            } else {
                Err(format!("{field} = {value}: {rule}"))
            }
        }
        let share = |v: f32| v.is_finite() && (0.0..=1.0).contains(&v);
        let positive = |v: f32| v.is_finite() && v > 0.0 && v <= 100.0;
        let non_negative = |v: f32| v.is_finite() && (0.0..=1e6).contains(&v);
        check(
            (1..=10_000).contains(&self.particles),
            "particles",
            self.particles,
            "must be 1 to 10000",
        )?;
        for (field, v) in [
            ("init_sigma_position", self.init_sigma_position),
            ("init_sigma_velocity_per_s", self.init_sigma_velocity_per_s),
            ("sigma_position_per_sqrt_s", self.sigma_position_per_sqrt_s),
            ("sigma_velocity_per_sqrt_s", self.sigma_velocity_per_sqrt_s),
        ] {
            check(
                v.is_finite() && (0.0..=10.0).contains(&v),
                field,
                v,
                "must be in [0, 10] box heights (per second, per square root of a second)",
            )?;
        }
        check(
            self.sigma_decay_per_s.is_finite() && self.sigma_decay_per_s > 0.0 && self.sigma_decay_per_s <= 1.0,
            "sigma_decay_per_s",
            self.sigma_decay_per_s,
            "must be in (0, 1] (a factor per second)",
        )?;
        check(
            share(self.sigma_floor),
            "sigma_floor",
            self.sigma_floor,
            "must be in [0, 1]",
        )?;
        for (field, v) in [
            ("beta", self.beta),
            ("gamma", self.gamma),
            ("eta", self.eta),
            ("alpha", self.alpha),
        ] {
            check(non_negative(v), field, v, "must be in [0, 1e6]")?;
        }
        check(
            self.beta + self.gamma + self.eta > 0.0,
            "beta + gamma + eta",
            self.beta + self.gamma + self.eta,
            "must be above 0 (published weights are shares of it)",
        )?;
        for (field, v) in [
            ("sigma_detection", self.sigma_detection),
            ("sigma_size", self.sigma_size),
            ("sigma_gate", self.sigma_gate),
            ("sigma_cone", self.sigma_cone),
            ("sigma_particle", self.sigma_particle),
            ("sigma_occlusion", self.sigma_occlusion),
            ("sigma_feedback", self.sigma_feedback),
        ] {
            check(positive(v), field, v, "must be in (0, 100]")?;
        }
        for (field, v) in [
            ("tau", self.tau),
            ("tau_v_per_s", self.tau_v_per_s),
            ("cone_slope", self.cone_slope),
            ("prediction_error_per_s", self.prediction_error_per_s),
            ("init_link_radius", self.init_link_radius),
            ("init_link_speed_per_s", self.init_link_speed_per_s),
        ] {
            check(non_negative(v), field, v, "must be in [0, 1e6]")?;
        }
        check(
            !self.min_detection_score.is_nan(),
            "min_detection_score",
            self.min_detection_score,
            "must be a number",
        )?;
        for (field, v) in [
            ("init_iou", self.init_iou),
            ("init_link_height", self.init_link_height),
            ("size_memory", self.size_memory),
            ("duplicate_iou", self.duplicate_iou),
            ("signature_cover", self.signature_cover),
        ] {
            check(share(v), field, v, "must be in [0, 1]")?;
        }
        for (field, v) in [
            ("init_span_s", self.init_span_s),
            ("max_missed_s", self.max_missed_s),
            ("max_missed_fed_back_s", self.max_missed_fed_back_s),
            ("report_missed_s", self.report_missed_s),
            ("duplicate_s", self.duplicate_s),
        ] {
            check(
                v.is_finite() && (0.0..=3600.0).contains(&v),
                field,
                v,
                "must be in [0, 3600] seconds",
            )?;
        }
        check(
            (1..=100_000).contains(&self.init_detections),
            "init_detections",
            self.init_detections,
            "must be 1 to 100000 detections",
        )?;
        check(
            (1..=10_000).contains(&self.boosting_pool),
            "boosting_pool",
            self.boosting_pool,
            "must be 1 to 10000",
        )?;
        check(
            (1..=self.boosting_pool).contains(&self.boosting_selectors),
            "boosting_selectors",
            self.boosting_selectors,
            "must be 1 to boosting_pool",
        )?;
        check(
            self.classifier_negatives <= 100,
            "classifier_negatives",
            self.classifier_negatives,
            "must be at most 100",
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_unusable_values_are_named() {
        TrackerConfig::default().validate().unwrap();
        for (toml, named) in [
            ("particles = 0", "particles = 0: must be 1 to 10000"),
            ("particles = 100000000", "particles = 100000000"),
            ("boosting_pool = 0", "boosting_pool = 0"),
            (
                "boosting_selectors = 200",
                "boosting_selectors = 200: must be 1 to boosting_pool",
            ),
            ("sigma_gate = 0.0", "sigma_gate = 0"),
            ("sigma_decay_per_s = 1.5", "sigma_decay_per_s = 1.5"),
            ("init_iou = nan", "init_iou = NaN"),
            ("beta = 0.0\ngamma = 0.0\neta = 0.0", "beta + gamma + eta = 0"),
            ("init_detections = 0", "init_detections = 0: must be 1 to 100000"),
            ("max_missed_s = -1.0", "max_missed_s = -1: must be in [0, 3600] seconds"),
            ("sigma_decay_per_s = 0.0", "sigma_decay_per_s = 0"),
            ("prediction_error_per_s = inf", "prediction_error_per_s = inf"),
        ] {
            let e = TrackerConfig::from_toml(toml, "t.toml").unwrap_err();
            assert!(e.starts_with("t.toml: ") && e.contains(named), "{toml}: {e}");
        }
        assert!(TrackerConfig::from_toml("particles = 50", "t.toml").is_ok());
        // The parameters once counted in frames are refused under their old names.
        for old in [
            "max_missed = 10",
            "init_frames = 4",
            "duplicate_frames = 3",
            "tau_v = 0.05",
        ] {
            let e = TrackerConfig::from_toml(old, "t.toml").unwrap_err();
            assert!(e.starts_with("t.toml:1: unknown field"), "{old}: {e}");
        }
    }
}
