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
    /// Reads a TOML file of overrides; errors name the file and line.
    pub fn from_toml(text: &str, name: &str) -> Result<TrackerConfig, String> {
        toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start].lines().count().max(1)).unwrap_or(0);
            format!("{name}:{line}: {}", e.message())
        })
    }
}
