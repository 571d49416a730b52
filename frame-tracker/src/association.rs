//! Data association (Eqs. 3-4): the matching score of a detection for a tracker, its gating by
//! size and position (a cone along the velocity for fast targets), and the assignment.

use crowdtrack_shared::eval::match_min_cost;

use crate::config::{Assignment, TrackerConfig};
use crate::detection::Detection;
use crate::motion::Particle;

/// An unnormalised Gaussian: 1 at 0.
#[inline]
pub fn gauss(d: f32, sigma: f32) -> f32 {
    (-0.5 * (d / sigma) * (d / sigma)).exp()
}

/// What association needs of a tracker: its predicted foot point, velocity (pixels per
/// second), box height, particles, and the seconds its prediction spans.
pub struct TrackerView<'a> {
    pub foot: [f32; 2],
    pub velocity: [f32; 2],
    pub height: f32,
    pub particles: &'a [Particle],
    pub elapsed_s: f32,
}

/// A spread about a prediction over `dt` seconds: `sqrt(base^2 + (growth_per_s * dt)^2)`, the
/// detector's error (`base`) and the prediction's, which grows with the time it spans.
pub fn grown_sigma(base: f32, growth_per_s: f32, dt: f32) -> f32 {
    base.hypot(growth_per_s * dt)
}

/// Eq. 4's position spread for a prediction over `dt` seconds, in box heights.
pub fn gate_sigma(c: &TrackerConfig, dt: f32) -> f32 {
    grown_sigma(c.sigma_gate, c.prediction_error_per_s, dt)
}

/// Eq. 3's particle-support spread for a prediction over `dt` seconds, in box heights.
pub fn support_sigma(c: &TrackerConfig, dt: f32) -> f32 {
    grown_sigma(c.sigma_particle, c.prediction_error_per_s, dt)
}

/// Eq. 4: size term times position term; the position term is a cone along the velocity when
/// the target moves faster than `tau_v_per_s`. The position spread grows with the time the
/// prediction spans ([`gate_sigma`]).
pub fn gate(tr: &TrackerView, d: &Detection, c: &TrackerConfig) -> f32 {
    let size = gauss((tr.height - d.h) / tr.height, c.sigma_size);
    let f = d.foot();
    let (dx, dy) = (f[0] - tr.foot[0], f[1] - tr.foot[1]);
    let speed = tr.velocity[0].hypot(tr.velocity[1]);
    let sigma = gate_sigma(c, tr.elapsed_s) * tr.height;
    let position = if speed < c.tau_v_per_s * tr.height {
        gauss(dx.hypot(dy), sigma)
    } else {
        // Distance from the detection to the line along the velocity; the cone widens ahead.
        let (ux, uy) = (tr.velocity[0] / speed, tr.velocity[1] / speed);
        let along = dx * ux + dy * uy;
        let across = (dx * uy - dy * ux).abs();
        if along < 0.0 {
            gauss(dx.hypot(dy), sigma)
        } else {
            // Narrow at the target, widening ahead; beyond twice the displacement expected
            // over the elapsed time the gate falls off as the slow target's does.
            let width = c.sigma_cone * tr.height + c.cone_slope * along;
            gauss(across, width) * gauss((along - 2.0 * speed * tr.elapsed_s).max(0.0), sigma)
        }
    };
    size * position
}

/// Eq. 3: `g(tr, d) * (c_tr(d) + alpha * mean_p p_N(d - p))`, given the pair's gate `g`
/// ([`gate`]). The particles' support is their mean rather than their sum so that alpha does not
/// depend on the particle count; its spread grows with the elapsed time ([`support_sigma`]).
pub fn score(tr: &TrackerView, d: &Detection, g: f32, classifier: f32, c: &TrackerConfig) -> f32 {
    if g < 1e-6 {
        return 0.0;
    }
    let f = d.foot();
    let sigma = support_sigma(c, tr.elapsed_s) * tr.height;
    let support = if tr.particles.is_empty() {
        0.0
    } else {
        tr.particles
            .iter()
            .map(|p| gauss((f[0] - p.x).hypot(f[1] - p.y), sigma))
            .sum::<f32>()
            / tr.particles.len() as f32
    };
    g * (classifier + c.alpha * support)
}

/// Buffers of [`assign`], reused from frame to frame.
#[derive(Default)]
pub struct AssignScratch {
    order: Vec<usize>,
    used_t: Vec<bool>,
    used_d: Vec<bool>,
    costs: Vec<f64>,
}

/// Pairs (tracker, detection) associated from the `trackers x detections` score matrix: greedy
/// as the paper (best remaining pair while above tau) or Hungarian (most pairs above tau, then
/// the largest total score).
pub fn assign(
    scores: &[f32],
    trackers: usize,
    detections: usize,
    c: &TrackerConfig,
    scratch: &mut AssignScratch,
    out: &mut Vec<(usize, usize)>,
) {
    out.clear();
    if trackers == 0 || detections == 0 {
        return;
    }
    match c.assignment {
        Assignment::Greedy => {
            let AssignScratch {
                order, used_t, used_d, ..
            } = scratch;
            order.clear();
            order.extend((0..scores.len()).filter(|&k| scores[k] > c.tau));
            order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
            used_t.clear();
            used_t.resize(trackers, false);
            used_d.clear();
            used_d.resize(detections, false);
            for &k in order.iter() {
                let (t, d) = (k / detections, k % detections);
                if !used_t[t] && !used_d[d] {
                    used_t[t] = true;
                    used_d[d] = true;
                    out.push((t, d));
                }
            }
        }
        Assignment::Hungarian => {
            scratch.costs.clear();
            scratch
                .costs
                .extend(scores.iter().map(|&s| if s > c.tau { -(s as f64) } else { f64::NAN }));
            out.extend(match_min_cost(trackers, detections, &scratch.costs));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(fx: f32, fy: f32, h: f32) -> Detection {
        Detection {
            x: fx - 0.2 * h,
            y: fy - h,
            w: 0.4 * h,
            h,
            score: 1.0,
        }
    }

    #[test]
    fn gating_rejects_far_and_wrongly_sized_detections() {
        let c = TrackerConfig::default();
        let still = TrackerView {
            foot: [100.0, 200.0],
            velocity: [0.0, 0.0],
            height: 80.0,
            particles: &[],
            elapsed_s: 1.0 / 7.0,
        };
        let near = gate(&still, &det(104.0, 202.0, 82.0), &c);
        assert!(near > 0.9, "{near}");
        assert!(gate(&still, &det(260.0, 200.0, 80.0), &c) < 1e-3, "far");
        assert!(gate(&still, &det(100.0, 200.0, 40.0), &c) < 0.05, "half the size");
        // A fast target (70 px/s): a detection ahead along the velocity passes, one as far to
        // the side does not.
        let fast = TrackerView {
            velocity: [70.0, 0.0],
            ..still
        };
        let ahead = gate(&fast, &det(140.0, 200.0, 80.0), &c);
        let aside = gate(&fast, &det(100.0, 240.0, 80.0), &c);
        assert!(ahead > 0.5 && aside < 0.05, "ahead {ahead} aside {aside}");
        assert!(
            gate(&still, &det(140.0, 200.0, 80.0), &c) < ahead,
            "the cone reaches further ahead"
        );
    }

    #[test]
    fn the_position_spreads_grow_with_the_time_a_prediction_spans() {
        let c = TrackerConfig::default();
        // At 7 frames/s, the values once tuned per frame: 0.25 h and 0.3 h.
        assert!((gate_sigma(&c, 1.0 / 7.0) - 0.25).abs() < 1e-6);
        assert!((support_sigma(&c, 1.0 / 7.0) - 0.3).abs() < 1e-6);
        // At 2.33 frames/s (3/7 s per step): sqrt(sigma_gate^2 + (0.5 h/s * 3/7 s)^2), 0.32 h.
        let slow = gate_sigma(&c, 3.0 / 7.0);
        assert!((slow - c.sigma_gate.hypot(0.5 * 3.0 / 7.0)).abs() < 1e-6, "{slow}");
        assert!((slow - 0.3214).abs() < 1e-3, "{slow}");
        // A still target's detection 0.5 h away: gated to 0.14 after 1/7 s, 0.3 after 3/7 s.
        let view = |elapsed_s| TrackerView {
            foot: [100.0, 200.0],
            velocity: [0.0, 0.0],
            height: 80.0,
            particles: &[],
            elapsed_s,
        };
        let d = det(140.0, 200.0, 80.0);
        let (fast, slow) = (gate(&view(1.0 / 7.0), &d, &c), gate(&view(3.0 / 7.0), &d, &c));
        assert!(fast < 0.14 && slow > 0.28, "{fast} {slow}");
    }

    #[test]
    fn greedy_and_hungarian_assignments_differ_where_greedy_is_suboptimal() {
        // Tracker 0 likes both detections, tracker 1 only detection 0.
        let scores = [0.9, 0.8, 0.7, 0.0];
        let mut c = TrackerConfig::default();
        let (mut out, mut scratch) = (Vec::new(), AssignScratch::default());
        assign(&scores, 2, 2, &c, &mut scratch, &mut out);
        assert_eq!(out, vec![(0, 0)]);
        c.assignment = Assignment::Hungarian;
        assign(&scores, 2, 2, &c, &mut scratch, &mut out);
        assert_eq!(out, vec![(0, 1), (1, 0)]);
    }
}
