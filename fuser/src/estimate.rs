//! Eqs. 12 and 13: each candidate position's final weight adds the simulator's term to the
//! views' weight, and the pedestrian's ground position is the weighted mean of the candidates.
//!
//! Units that keep delta's meaning fixed: a candidate's vision weight w0 is a product of
//! particle weights that are shares of Eq. 5's maximum (so w0 is in [0, 1]), and sim(g) is a
//! mean over the samples of peak-normalised densities (also in [0, 1], see
//! [`crate::simulation`]). Neither depends on the number of particles, samples or views, so
//! `w' = w0 + delta sim` compares the same two things in every pipeline. Both stay absolute
//! within a frame (not rescaled to sum to 1 per pedestrian): where the views are sure (w0
//! near one) the simulator barely moves the estimate, where they are not (an occluded
//! person's particles weigh little) it decides, the behaviour the paper's delta = 2 eta gives.

use crowdtrack_shared::geometry::GroundPoint;

use crate::intersection::WeightedPoint;
use crate::simulation::{Samples, sim};

/// A pedestrian's fused position and what it was made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// G of Eq. 13 (metres).
    pub position: GroundPoint,
    /// Candidates it was computed from.
    pub candidates: usize,
    /// Mean vision weight w0 over the candidates.
    pub mean_w0: f64,
    /// Mean simulation term sim(g) over the candidates (0 without samples).
    pub mean_sim: f64,
    /// How far the simulator's term moved G: the distance to the estimate with delta = 0.
    pub sim_shift_m: f64,
}

/// Eq. 12 (w' = w0 + delta sim(g)) for every candidate and Eq. 13 (G = sum w' g / Z). With no
/// weight anywhere (Z = 0) the candidates' plain mean; `None` without candidates.
pub fn fuse(points: &[WeightedPoint], samples: Option<Samples>, delta: f64, sigma_sim: f64) -> Option<Estimate> {
    if points.is_empty() {
        return None;
    }
    let samples = samples.filter(|s| !s.is_empty() && delta > 0.0);
    let (mut z, mut gx, mut gy, mut w0_sum, mut sim_sum) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut vx, mut vy) = (0.0, 0.0);
    for p in points {
        let s = samples.map_or(0.0, |q| sim((p.x, p.y), q, sigma_sim));
        let w = p.w0 + delta * s;
        z += w;
        gx += w * p.x;
        gy += w * p.y;
        w0_sum += p.w0;
        sim_sum += s;
        vx += p.w0 * p.x;
        vy += p.w0 * p.y;
    }
    let n = points.len() as f64;
    let position = if z > 0.0 && z.is_finite() {
        GroundPoint::new(gx / z, gy / z)
    } else {
        GroundPoint::new(
            points.iter().map(|p| p.x).sum::<f64>() / n,
            points.iter().map(|p| p.y).sum::<f64>() / n,
        )
    };
    let vision = if w0_sum > 0.0 && w0_sum.is_finite() && samples.is_some() {
        GroundPoint::new(vx / w0_sum, vy / w0_sum)
    } else {
        position
    };
    Some(Estimate {
        position,
        candidates: points.len(),
        mean_w0: w0_sum / n,
        mean_sim: sim_sum / n,
        sim_shift_m: position.distance(&vision),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64, w0: f64) -> WeightedPoint {
        WeightedPoint { x, y, w0 }
    }

    #[test]
    fn eqs_12_and_13_on_a_hand_computed_case() {
        // Two candidates; one sample sitting on the second.
        let points = [p(0.0, 0.0, 0.3), p(1.0, 0.0, 0.1)];
        let (xs, ys, ws) = ([1.0f32], [0.0f32], [1.0f32]);
        let q = Samples {
            xs: &xs,
            ys: &ys,
            ws: &ws,
            count: 1,
        };
        let sigma = 1.0;
        let delta = 0.5;
        // sim(g1) = exp(-1/2), sim(g2) = 1; w'1 = 0.3 + 0.5 e^-0.5, w'2 = 0.1 + 0.5.
        let w1 = 0.3 + 0.5 * (-0.5f64).exp();
        let w2 = 0.6;
        let e = fuse(&points, Some(q), delta, sigma).unwrap();
        assert!((e.position.x - w2 / (w1 + w2)).abs() < 1e-6, "{e:?}");
        assert_eq!(e.position.y, 0.0);
        assert!((e.mean_w0 - 0.2).abs() < 1e-12);
        assert!((e.mean_sim - ((-0.5f64).exp() + 1.0) / 2.0).abs() < 1e-6);
        // Without the simulator: the vision-weighted mean, 0.1 / 0.4.
        let v = fuse(&points, Some(q), 0.0, sigma).unwrap();
        assert!((v.position.x - 0.25).abs() < 1e-12);
        assert_eq!(fuse(&points, None, delta, sigma).unwrap().position, v.position);
    }

    #[test]
    fn weightless_candidates_give_their_plain_mean_and_none_give_nothing() {
        let e = fuse(&[p(0.0, 2.0, 0.0), p(2.0, 0.0, 0.0)], None, 0.1, 0.3).unwrap();
        assert_eq!(e.position, GroundPoint::new(1.0, 1.0));
        assert!(fuse(&[], None, 0.1, 0.3).is_none());
    }
}
