//! Generated cameras and particle sets of people at known ground positions, for the tests and
//! the benchmark.

use crowdtrack_shared::appearance::{SIGNATURE_BINS, Signature};
use crowdtrack_shared::geometry::{GroundPoint, TsaiCamera};
use crowdtrack_shared::messages::{GroundSample, Particle};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

use crate::frame::ViewParticles;
use crate::view::ViewGeometry;

/// `n` distortion-free 768x576 cameras 8 m up around a 20 m square centred on the origin,
/// aimed at its centre: up to four at its corners (view k at `45 + 90 k` degrees, so any two
/// look across each other at right angles), more spread evenly round it.
pub fn cameras(n: usize) -> Vec<TsaiCamera> {
    let step = if n <= 4 {
        std::f64::consts::FRAC_PI_2
    } else {
        std::f64::consts::TAU / n as f64
    };
    (0..n)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_4 + k as f64 * step;
            let centre = Vector3::new(18_000.0 * a.cos(), 18_000.0 * a.sin(), 8_000.0);
            TsaiCamera::looking_along(format!("View_{:03}", k + 1), centre, -centre, 768, 576, 600.0)
                .expect("a camera above the ground looking at it")
        })
        .collect()
}

/// How a generated tracker's particles spread around a person's feet.
#[derive(Clone, Copy, Debug)]
pub struct Cloud {
    pub count: usize,
    /// Standard deviation around the true foot point, pixels.
    pub spread_px: f64,
    /// Every particle's weight (a share of Eq. 5's maximum).
    pub weight: f32,
}

/// Appends the particle set a tracker in `view` would hold for a person 1.75 m tall standing
/// at `g`: `cloud.count` particles around the true foot point (Gaussian), boxes of the person's
/// height and 0.4 times as wide. Returns false (and appends nothing) when the person's feet are
/// not in the image.
pub fn person_particles(
    view: &ViewGeometry,
    track_id: u32,
    g: &GroundPoint,
    cloud: Cloud,
    rng: &mut StdRng,
    out: &mut Vec<Particle>,
) -> bool {
    let Cloud {
        count,
        spread_px,
        weight,
    } = cloud;
    let Some(b) = view.person_box(g, 1.75, 0.4) else {
        return false;
    };
    let (fx, fy) = (b.x + b.w / 2.0, b.y + b.h);
    if !view.in_image(&crowdtrack_shared::geometry::ImagePoint::new(fx, fy)) {
        return false;
    }
    for _ in 0..count {
        let (dx, dy) = (gaussian(rng) * spread_px, gaussian(rng) * spread_px);
        out.push(Particle {
            track_id,
            box_w: b.w as f32,
            box_h: b.h as f32,
            x: (fx + dx) as f32,
            y: (fy + dy) as f32,
            u: 0.0,
            v: 0.0,
            weight,
            missed: 0,
        });
    }
    true
}

/// The fuser's inputs from every view's particles (trackers of `per_tracker` consecutive
/// particles), without colour signatures.
pub fn inputs(particles: &[Vec<Particle>], per_tracker: usize) -> Vec<ViewParticles<'_>> {
    particles
        .iter()
        .map(|p| ViewParticles {
            particles: p,
            per_tracker,
            signatures: &[],
        })
        .collect()
}

/// Appends `count` samples of pedestrian `id` spread `spread_m` (Gaussian) around `at`.
pub fn samples_around(
    id: u32,
    at: &GroundPoint,
    count: usize,
    spread_m: f64,
    rng: &mut StdRng,
    out: &mut Vec<GroundSample>,
) {
    for _ in 0..count {
        out.push(GroundSample {
            pedestrian_id: id,
            _reserved: 0,
            x: at.x + gaussian(rng) * spread_m,
            y: at.y + gaussian(rng) * spread_m,
        });
    }
}

/// `people` ground positions on a grid over the central 14 m square at `t_s` seconds: each row
/// walks back and forth along x (1 m either way, at most 0.7 m/s), alternate rows in opposite
/// directions.
pub fn crowd(people: usize, t_s: f64) -> Vec<GroundPoint> {
    let side = (people as f64).sqrt().ceil() as usize;
    let step = 14.0 / side.max(1) as f64;
    let phase = t_s * 0.7;
    (0..people)
        .map(|i| {
            let (r, c) = (i / side, i % side);
            let dir = if r % 2 == 0 { 1.0 } else { -1.0 };
            let x = -7.0 + (c as f64 + 0.5) * step + dir * phase.sin();
            GroundPoint::new(x, -7.0 + (r as f64 + 0.5) * step)
        })
        .collect()
}

/// The benchmark's frame: `people` of the walking [`crowd`] at `frame` (at the fuser's frame
/// rate) in every view of `fuser` (view track id = person index + 1, `particles` particles
/// each, 3 pixels apart, weight 0.6) into `particles`, and 2N samples around each of the
/// fuser's last tracks' position a frame later into `samples` (the simulator works from the
/// previous frame's ids).
pub fn crowd_frame(
    fuser: &crate::Fuser,
    people: usize,
    particles_per_tracker: usize,
    frame: u32,
    rng: &mut StdRng,
    particles: &mut [Vec<Particle>],
    samples: &mut Vec<GroundSample>,
) {
    let fps = fuser.config().fps;
    let crowd = crowd(people, frame as f64 / fps);
    for (v, out) in particles.iter_mut().enumerate() {
        out.clear();
        for (i, g) in crowd.iter().enumerate() {
            let cloud = Cloud {
                count: particles_per_tracker,
                spread_px: 3.0,
                weight: 0.6,
            };
            person_particles(&fuser.views()[v], i as u32 + 1, g, cloud, rng, out);
        }
    }
    samples.clear();
    for t in &fuser.last_output().tracks {
        let next = GroundPoint::new(t.x + t.vx / fps, t.y + t.vy / fps);
        samples_around(t.id, &next, 2 * particles_per_tracker, 0.15, rng, samples);
    }
}

/// A colour signature of someone whose torso is mostly colour bin `top` and legs mostly bin
/// `legs` (0.8 of each band there, the rest spread evenly): distinct bins, distinct looks.
pub fn plain_signature(top: usize, legs: usize) -> Signature {
    use crowdtrack_shared::appearance::BAND_BINS;
    let rest = 0.2 / (BAND_BINS - 1) as f32;
    let mut s = [rest; SIGNATURE_BINS];
    s[top % BAND_BINS] = 0.8;
    s[BAND_BINS + legs % BAND_BINS] = 0.8;
    s
}

/// A seeded generator for the helpers above.
pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

fn gaussian(rng: &mut StdRng) -> f64 {
    StandardNormal.sample(rng)
}
