//! Tracker configuration files damaged many ways: each loads (and then passes
//! `TrackerConfig::validate`) or is refused with an error naming the file, never a panic.

use crowdtrack_shared::mutate::{cases, survive};
use frame_tracker::config::TrackerConfig;

/// Every field with its default, as a user's override file would set them.
const CONFIG: &str = "\
particles = 100
init_sigma_position = 0.08
init_sigma_velocity_per_s = 0.28
sigma_position_per_sqrt_s = 0.2010771
sigma_velocity_per_sqrt_s = 0.7037698
sigma_decay_per_s = 0.6983373
sigma_floor = 0.4210526
beta = 20.0
gamma = 2.0
eta = 1.0
sigma_detection = 0.1
alpha = 1.0
tau = 0.1
tau_v_per_s = 0.35
sigma_gate = 0.2395787
sigma_particle = 0.2913725
prediction_error_per_s = 0.5
init_span_s = 0.4
init_detections = 2
init_iou = 0.4
init_link_radius = 0.0
init_link_speed_per_s = 1.0
init_link_height = 0.1
max_missed_s = 1.5
max_missed_fed_back_s = 7.2
report_missed_s = 0.2
duplicate_iou = 0.6
duplicate_s = 0.25
size_memory = 0.5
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
