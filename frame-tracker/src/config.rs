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

/// Frame tracker parameters.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerConfig {
    /// Particles per target. Breitenstein et al. use 100.
    pub particles: usize,
    /// Initial position noise (Eq. 1), standard deviation as a share of the box height per
    /// frame. Paper: "initially proportional to the size of the patch"; 0.08 of the height is
    /// about Breitenstein's 3-6 pixels for 50-80 pixel people.
    pub sigma_position: f32,
    /// Initial velocity noise (Eq. 2), share of the box height per frame.
    pub sigma_velocity: f32,
    /// Per tracked frame the noise shrinks by this factor ("decrease as the number of
    /// successfully tracked frames increases")...
    pub sigma_decay: f32,
    /// ... down to this share of its initial value.
    pub sigma_floor: f32,
    /// Eq. 5 weights beta : gamma : eta = 20 : 2 : 1 (the seed paper, after Breitenstein).
    pub beta: f32,
    pub gamma: f32,
    pub eta: f32,
    /// Standard deviation of p_N(p - d*) in Eq. 5, share of the box height.
    pub sigma_detection: f32,
    /// Eq. 3: weight of the particles' support for a detection against the classifier's score.
    pub alpha: f32,
    /// Eq. 3 threshold tau: pairs scoring less are never associated.
    pub tau: f32,
    /// Eq. 4 speed (pixels per frame, as a share of the box height) above which the position
    /// gate becomes a cone along the velocity.
    pub tau_v: f32,
    /// Eq. 4 size term: standard deviation of the relative height difference.
    pub sigma_size: f32,
    /// Eq. 4 position term: standard deviation of the distance, share of the box height. 0.25
    /// chosen on S2.L1 with our HOG detections (0.4 and 0.6 gave more identity switches).
    pub sigma_gate: f32,
    /// Eq. 4 cone: its width at the target (standard deviation across the velocity, share of
    /// the box height) ...
    pub sigma_cone: f32,
    /// ... growing by this per pixel along the velocity.
    pub cone_slope: f32,
    /// Eq. 6 and the particles' support in Eq. 3: standard deviation of p_N between positions,
    /// share of the box height.
    pub sigma_particle: f32,
    /// Detections scoring below this are ignored.
    pub min_detection_score: f32,
    /// Start targets automatically from detection chains (false: only the targets given with
    /// their ids, the paper's manual initialisation from annotations).
    pub auto_init: bool,
    /// Automatic initialisation: a new target needs a detection chain of this many consecutive
    /// frames (Breitenstein: "detections that persist for a few frames"; 4 chosen on S2.L1
    /// with our HOG detections, where 2-3 started targets on false alarms).
    pub init_frames: u32,
    /// Chain links need at least this IoU between consecutive boxes.
    pub init_iou: f32,
    /// Termination: a target with no associated detection for this many frames stops (the
    /// paper: "no associated detection results for a while").
    pub max_missed: u32,
    /// ... or this many while the fuser feeds its position back every frame (the person is
    /// occluded here but other views see it: Sec. III.C's feedback carries it through).
    pub max_missed_fed_back: u32,
    /// Targets are reported while they have missed at most this many frames (1 chosen on
    /// S2.L1: longer coasting in the image adds more false positives than it recovers).
    pub report_missed: u32,
    /// Two targets overlapping more than this for `duplicate_frames` frames: the younger stops.
    pub duplicate_iou: f32,
    pub duplicate_frames: u32,
    /// Feedback: standard deviation of the Gaussian around the fed-back position, share of the
    /// box height.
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
            sigma_position: 0.08,
            sigma_velocity: 0.04,
            sigma_decay: 0.95,
            sigma_floor: 0.4,
            beta: 20.0,
            gamma: 2.0,
            eta: 1.0,
            sigma_detection: 0.1,
            alpha: 1.0,
            tau: 0.1,
            tau_v: 0.05,
            sigma_size: 0.2,
            sigma_gate: 0.25,
            sigma_cone: 0.15,
            cone_slope: 0.5,
            sigma_particle: 0.3,
            min_detection_score: f32::NEG_INFINITY,
            auto_init: true,
            init_frames: 4,
            init_iou: 0.4,
            max_missed: 10,
            max_missed_fed_back: 50,
            report_missed: 1,
            duplicate_iou: 0.6,
            duplicate_frames: 3,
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
            ("sigma_position", self.sigma_position),
            ("sigma_velocity", self.sigma_velocity),
        ] {
            check(
                v.is_finite() && (0.0..=10.0).contains(&v),
                field,
                v,
                "must be in [0, 10] box heights",
            )?;
        }
        check(
            self.sigma_decay.is_finite() && self.sigma_decay > 0.0 && self.sigma_decay <= 1.0,
            "sigma_decay",
            self.sigma_decay,
            "must be in (0, 1]",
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
            ("sigma_feedback", self.sigma_feedback),
        ] {
            check(positive(v), field, v, "must be in (0, 100]")?;
        }
        for (field, v) in [
            ("tau", self.tau),
            ("tau_v", self.tau_v),
            ("cone_slope", self.cone_slope),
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
            ("duplicate_iou", self.duplicate_iou),
            ("signature_cover", self.signature_cover),
        ] {
            check(share(v), field, v, "must be in [0, 1]")?;
        }
        for (field, v, lo) in [
            ("init_frames", self.init_frames, 1),
            ("duplicate_frames", self.duplicate_frames, 1),
            ("max_missed", self.max_missed, 0),
            ("max_missed_fed_back", self.max_missed_fed_back, 0),
            ("report_missed", self.report_missed, 0),
        ] {
            check(
                (lo..=100_000).contains(&v),
                field,
                v,
                "must be at most 100000 frames (and a positive count)",
            )?;
        }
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
            ("sigma_decay = 1.5", "sigma_decay = 1.5"),
            ("init_iou = nan", "init_iou = NaN"),
            ("beta = 0.0\ngamma = 0.0\neta = 0.0", "beta + gamma + eta = 0"),
            ("init_frames = 0", "init_frames = 0"),
        ] {
            let e = TrackerConfig::from_toml(toml, "t.toml").unwrap_err();
            assert!(e.starts_with("t.toml: ") && e.contains(named), "{toml}: {e}");
        }
        assert!(TrackerConfig::from_toml("particles = 50", "t.toml").is_ok());
    }
}
