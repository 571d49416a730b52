//! The observation model of Eq. 5 and the inter-object occlusion reasoning of Eq. 6.
//!
//! `w(tr, p) = beta I(tr) p_N(p - d*) + gamma d_c(p) p_o(tr) + eta c_tr(p)`: the associated
//! detection, the detector's confidence map (scaled to [0, 1]) and the target's classifier. Without
//! pixels (public detections only) the last two terms are off.

use crate::association::gauss;
use crate::config::TrackerConfig;
use crate::motion::Particle;

/// The detector's confidence at a foot point, in [0, 1] (`d_c(p)` of Eq. 5).
pub trait ConfidenceMap {
    fn at(&self, x: f32, y: f32) -> f32;
}

/// Eq. 6: 1 for an associated target; otherwise the closeness (p_N of the distance) to the
/// nearest associated target, or 0 when no target is associated.
pub fn occlusion_term(foot: [f32; 2], associated: bool, associated_feet: &[[f32; 2]], sigma: f32) -> f32 {
    if associated {
        return 1.0;
    }
    associated_feet
        .iter()
        .map(|a| gauss((foot[0] - a[0]).hypot(foot[1] - a[1]), sigma))
        .fold(0.0, f32::max)
}

/// What weighs one target's particles this frame.
pub struct Observation<'a> {
    /// Foot point of the associated detection d*, if any (I(tr) = 1).
    pub detection: Option<[f32; 2]>,
    /// p_o(tr) of Eq. 6.
    pub occlusion: f32,
    pub confidence: Option<&'a dyn ConfidenceMap>,
    /// The target's classifier score of each particle's patch (`c_tr(p)`, in [0, 1]), in
    /// particle order.
    pub classifier: Option<&'a [f32]>,
}

/// Eq. 5 for every particle into `weights`; the target's box height scales the Gaussian.
pub fn weigh(particles: &[Particle], obs: &Observation, height: f32, c: &TrackerConfig, weights: &mut Vec<f32>) {
    weights.clear();
    let sigma = c.sigma_detection * height;
    for (k, p) in particles.iter().enumerate() {
        let mut w = 0.0;
        if let Some(d) = obs.detection {
            w += c.beta * gauss((p.x - d[0]).hypot(p.y - d[1]), sigma);
        }
        if let Some(map) = obs.confidence {
            w += c.gamma * map.at(p.x, p.y) * obs.occlusion;
        }
        if let Some(cls) = obs.classifier {
            w += c.eta * cls[k];
        }
        weights.push(w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn occlusion_reasoning_follows_eq_6() {
        assert_eq!(occlusion_term([0.0, 0.0], true, &[], 10.0), 1.0);
        assert_eq!(occlusion_term([0.0, 0.0], false, &[], 10.0), 0.0);
        let near = occlusion_term([0.0, 0.0], false, &[[100.0, 0.0], [5.0, 0.0]], 10.0);
        assert!((near - gauss(5.0, 10.0)).abs() < 1e-6);
    }

    #[test]
    fn weights_peak_at_the_detection_and_include_the_confidence_map() {
        struct Flat;
        impl ConfidenceMap for Flat {
            fn at(&self, x: f32, _: f32) -> f32 {
                if x > 0.0 { 1.0 } else { 0.0 }
            }
        }
        let ps = [
            Particle {
                x: 0.0,
                y: 0.0,
                ..Default::default()
            },
            Particle {
                x: 10.0,
                y: 0.0,
                ..Default::default()
            },
            Particle {
                x: -10.0,
                y: 0.0,
                ..Default::default()
            },
        ];
        let c = TrackerConfig::default();
        let mut w = Vec::new();
        let obs = Observation {
            detection: Some([0.0, 0.0]),
            occlusion: 1.0,
            confidence: Some(&Flat),
            classifier: None,
        };
        weigh(&ps, &obs, 100.0, &c, &mut w);
        assert!(w[0] > w[1] && w[1] > w[2], "{w:?}");
        assert!((w[1] - w[2] - c.gamma).abs() < 1e-5);
    }
}
