//! Tracker configuration files damaged many ways: each loads (and then passes
//! `TrackerConfig::validate`) or is refused with an error naming the file, never a panic.

use crowdtrack_shared::mutate::{cases, survive};
use frame_tracker::config::TrackerConfig;

/// Every field with its default, as a user's override file would set them.
const CONFIG: &str = "\
particles = 100
sigma_position = 0.08
sigma_velocity = 0.04
sigma_decay = 0.95
sigma_floor = 0.4
beta = 20.0
gamma = 2.0
eta = 1.0
sigma_detection = 0.1
alpha = 1.0
tau = 0.1
init_frames = 4
init_iou = 0.4
max_missed = 10
max_missed_fed_back = 50
report_missed = 1
duplicate_iou = 0.6
sigma_feedback = 0.1
assignment = \"greedy\"
classifier = true
boosting_selectors = 30
boosting_pool = 100
signatures = true
seed = 1
";

#[test]
fn damaged_configs_are_refused_by_name() {
    assert!(TrackerConfig::from_toml(CONFIG, "tracker.toml").is_ok());
    let dir = tempfile::tempdir().unwrap();
    let s = survive(dir.path(), "tracker.toml", CONFIG.as_bytes(), cases(2000), 1, |p| {
        let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
        let c = TrackerConfig::from_toml(&text, &p.display().to_string())?;
        c.validate().map_err(|e| format!("{}: {e}", p.display()))
    })
    .unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "tracker.toml: {} refused with the file named, {} accepted",
        s.refused, s.accepted
    );
}
