//! The bootstrap filter's motion model (Eqs. 1-2: constant velocity with zero-mean Gaussian
//! noise) and systematic resampling.

use rand::RngExt;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

/// One particle: foot point (x, y) and velocity (u, v), pixels and pixels per second.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Particle {
    pub x: f32,
    pub y: f32,
    pub u: f32,
    pub v: f32,
}

/// Eqs. 1-2 for every particle over the `dt` seconds since the last step:
/// `(x, y) += (u, v) dt + eps_xy`, `(u, v) += eps_uv`, the noise a random walk's, whose
/// standard deviations after one second are `sigma_xy` (pixels) and `sigma_uv` (pixels per
/// second), grown by `sqrt(dt)`: one step over a gap spreads as the steps it stands for.
pub fn propagate(particles: &mut [Particle], sigma_xy: f32, sigma_uv: f32, dt: f32, rng: &mut StdRng) {
    let spread = dt.sqrt();
    let (sigma_xy, sigma_uv) = (sigma_xy * spread, sigma_uv * spread);
    for p in particles {
        let n: [f32; 4] = [
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
        ];
        p.x += p.u * dt + sigma_xy * n[0];
        p.y += p.v * dt + sigma_xy * n[1];
        p.u += sigma_uv * n[2];
        p.v += sigma_uv * n[3];
    }
}

/// Systematic (low-variance) resampling: one uniform draw, `n` evenly spaced pointers into the
/// cumulative weights. Uniform weights when they sum to zero. `scratch` holds the old set.
pub fn resample(particles: &mut [Particle], weights: &[f32], scratch: &mut Vec<Particle>, rng: &mut StdRng) {
    let n = particles.len();
    let total: f32 = weights.iter().sum();
    if n == 0 || !(total > 0.0 && total.is_finite()) {
        return;
    }
    scratch.clear();
    scratch.extend_from_slice(particles);
    let step = total / n as f32;
    let mut pointer = rng.random::<f32>() * step;
    let (mut i, mut cumulative) = (0, weights[0]);
    for out in particles.iter_mut() {
        while pointer > cumulative && i + 1 < n {
            i += 1;
            cumulative += weights[i];
        }
        *out = scratch[i];
        pointer += step;
    }
}

/// Weighted mean of the particles (uniform when weights sum to zero).
pub fn mean(particles: &[Particle], weights: &[f32]) -> Particle {
    let total: f32 = weights.iter().sum();
    let uniform = !(total > 0.0 && total.is_finite());
    let mut m = Particle::default();
    for (p, &w) in particles.iter().zip(weights) {
        let w = if uniform {
            1.0 / particles.len() as f32
        } else {
            w / total
        };
        m.x += w * p.x;
        m.y += w * p.y;
        m.u += w * p.u;
        m.v += w * p.v;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn resampling_follows_the_weights() {
        let mut rng = StdRng::seed_from_u64(1);
        let mut ps: Vec<Particle> = (0..100)
            .map(|i| Particle {
                x: i as f32,
                ..Default::default()
            })
            .collect();
        // All the weight on particles 10 and 20, three times as much on 20.
        let mut w = vec![0.0; 100];
        w[10] = 1.0;
        w[20] = 3.0;
        let mut scratch = Vec::new();
        resample(&mut ps, &w, &mut scratch, &mut rng);
        let at20 = ps.iter().filter(|p| p.x == 20.0).count();
        let at10 = ps.iter().filter(|p| p.x == 10.0).count();
        assert_eq!(at10 + at20, 100);
        assert!((74..=76).contains(&at20), "{at20}");
    }

    #[test]
    fn constant_velocity_moves_the_cloud() {
        let mut rng = StdRng::seed_from_u64(2);
        let mut ps = vec![
            Particle {
                x: 0.0,
                y: 0.0,
                u: 2.0,
                v: -1.0
            };
            1000
        ];
        for _ in 0..10 {
            propagate(&mut ps, 0.5, 0.0, 1.0, &mut rng);
        }
        let m = mean(&ps, &vec![1.0; 1000]);
        assert!((m.x - 20.0).abs() < 0.2 && (m.y + 10.0).abs() < 0.2, "{m:?}");
    }

    #[test]
    fn one_step_over_three_sevenths_of_a_second_moves_and_spreads_as_three_steps_at_7_fps() {
        let start = Particle {
            x: 0.0,
            y: 0.0,
            u: 14.0,
            v: -7.0,
        };
        let spread = |ps: &[Particle], f: fn(&Particle) -> f32| {
            let m = ps.iter().map(f).sum::<f32>() / ps.len() as f32;
            (ps.iter().map(|p| (f(p) - m).powi(2)).sum::<f32>() / ps.len() as f32).sqrt()
        };
        let n = 8000;
        let mut rng = StdRng::seed_from_u64(3);
        // Position noise alone (a velocity walk also leaks into later positions).
        let mut three = vec![start; n];
        for _ in 0..3 {
            propagate(&mut three, 1.5, 0.0, 1.0 / 7.0, &mut rng);
        }
        let mut one = vec![start; n];
        propagate(&mut one, 1.5, 0.0, 3.0 / 7.0, &mut rng);
        let (a, b) = (mean(&three, &vec![1.0; n]), mean(&one, &vec![1.0; n]));
        // 14 px/s for 3/7 s is 6 px; -7 px/s is -3 px.
        assert!((a.x - 6.0).abs() < 0.05 && (b.x - 6.0).abs() < 0.05, "{a:?} {b:?}");
        assert!((b.y + 3.0).abs() < 0.05, "{b:?}");
        // 1.5 px per square root of a second over 3/7 s: 0.98 px either way.
        let expected = 1.5 * (3.0f32 / 7.0).sqrt();
        for s in [spread(&three, |p| p.x), spread(&one, |p| p.x)] {
            assert!((s - expected).abs() < 0.03, "{s} vs {expected}");
        }
        // The velocity walk likewise.
        let mut three = vec![start; n];
        for _ in 0..3 {
            propagate(&mut three, 0.0, 4.0, 1.0 / 7.0, &mut rng);
        }
        let mut one = vec![start; n];
        propagate(&mut one, 0.0, 4.0, 3.0 / 7.0, &mut rng);
        let expected = 4.0 * (3.0f32 / 7.0).sqrt();
        for s in [spread(&three, |p| p.u), spread(&one, |p| p.u)] {
            assert!((s - expected).abs() < 0.08, "{s} vs {expected}");
        }
    }
}
