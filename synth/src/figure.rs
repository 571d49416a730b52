//! A walking person as capsules (tapered cylinders with round ends) in world millimetres:
//! legs with a walking cycle and knee bend, pelvis, torso, shoulders, arms swinging against the
//! legs, neck, head and hair. Proportions follow standard anthropometry as fractions of height.

use nalgebra::{Point3, Vector3};

use crate::appearance::{Appearance, Material};
use crate::trajectory::GroundPose;

/// A capsule: segment `a`-`b` (world mm), radius `ra` at `a` and `rb` at `b` (mm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub ra: f64,
    pub rb: f64,
    pub material: Material,
}

/// Peak leg swing (radians) at full walking speed.
const LEG_SWING: f64 = 0.42;
/// Peak arm swing (radians).
const ARM_SWING: f64 = 0.35;
/// Walking speed (m/s) at which the swing is full; slower walkers swing less.
const FULL_SWING_SPEED: f64 = 1.2;

/// Appends the capsules of a person with look `look` standing or walking at `pose` to `out`.
pub fn figure(pose: &GroundPose, look: &Appearance, out: &mut Vec<Capsule>) {
    let h = look.height_m * 1000.0;
    let foot = Point3::new(pose.x * 1000.0, pose.y * 1000.0, 0.0);
    let fw = Vector3::new(pose.heading.cos(), pose.heading.sin(), 0.0);
    let side = Vector3::new(-pose.heading.sin(), pose.heading.cos(), 0.0);
    let up = Vector3::z();
    let amp = (pose.speed / FULL_SWING_SPEED).clamp(0.0, 1.0);
    let (s, c) = pose.phase.sin_cos();
    let scale = look.height_m / 1.75;
    let dir = |angle: f64| fw * angle.sin() - up * angle.cos();
    let cap = |a: Point3<f64>, b: Point3<f64>, ra: f64, rb: f64, material: Material| Capsule {
        a,
        b,
        ra: ra * scale,
        rb: rb * scale,
        material,
    };

    // Legs relative to the hips; then the whole body drops so the lower ankle is at its
    // standing height (the stance leg touches the ground).
    let hip_z = 0.52 * h;
    let (thigh, shin) = (0.245 * h, 0.235 * h);
    let mut legs = [(Point3::origin(), Point3::origin(), Point3::origin()); 2];
    for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
        let theta = sign * LEG_SWING * amp * s;
        // The leg swinging forward bends at the knee.
        let bend = 0.6 * amp * (sign * c).max(0.0);
        let hip = foot + up * hip_z + side * (sign * 85.0 * scale);
        let knee = hip + dir(theta) * thigh;
        let ankle = knee + dir(theta - bend) * shin;
        legs[k] = (hip, knee, ankle);
    }
    let rest = hip_z - thigh - shin;
    let drop = legs[0].2.z.min(legs[1].2.z) - rest;
    let down = -up * drop;
    for (hip, knee, ankle) in legs {
        let (hip, knee, ankle) = (hip + down, knee + down, ankle + down);
        out.push(cap(hip, knee, 82.0, 64.0, look.legs));
        out.push(cap(knee, ankle, 60.0, 48.0, look.legs));
        let toe = ankle + fw * (150.0 * scale) - up * (rest * 0.4);
        out.push(cap(ankle, toe, 42.0, 38.0, look.shoes));
    }
    let body = |z: f64, across: f64| foot + up * z + side * across + down;
    out.push(cap(
        body(0.53 * h, -85.0 * scale),
        body(0.53 * h, 85.0 * scale),
        110.0,
        110.0,
        look.legs,
    ));
    for across in [-75.0 * scale, 75.0 * scale] {
        out.push(cap(
            body(0.57 * h, across),
            body(0.78 * h, across),
            124.0,
            134.0,
            look.top,
        ));
    }
    let shoulder = look.shoulder_m * 1000.0;
    out.push(cap(
        body(0.795 * h, -(shoulder - 55.0)),
        body(0.795 * h, shoulder - 55.0),
        72.0,
        72.0,
        look.top,
    ));
    out.push(cap(body(0.81 * h, 0.0), body(0.875 * h, 0.0), 52.0, 50.0, look.skin));
    let head = body(0.935 * h, 0.0);
    out.push(cap(head, head, 105.0, 105.0, look.skin));
    let hair = head + up * (12.0 * scale) - fw * (16.0 * scale);
    out.push(cap(hair, hair, 108.0, 108.0, look.hair));
    // Arms swing against the legs: the left arm with the right leg.
    for sign in [1.0, -1.0] {
        let alpha = -sign * ARM_SWING * amp * s;
        let shoulder_joint = body(0.80 * h, sign * (shoulder - 20.0));
        let out_dir = side * (sign * 0.08);
        let elbow = shoulder_joint + (dir(alpha) + out_dir) * (0.186 * h);
        let wrist = elbow + (dir(alpha + 0.25) + out_dir) * (0.146 * h);
        out.push(cap(shoulder_joint, elbow, 50.0, 44.0, look.top));
        out.push(cap(elbow, wrist, 42.0, 36.0, look.forearm));
        let hand = wrist + dir(alpha + 0.25) * (45.0 * scale);
        out.push(cap(hand, hand, 44.0, 44.0, look.skin));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::appearance::appearance;

    #[test]
    fn figures_stand_on_the_ground_at_their_height() {
        let look = appearance(1, 1);
        for (speed, phase) in [(0.0, 0.0), (1.4, 0.3), (1.4, 1.7), (1.0, 4.0)] {
            let pose = GroundPose {
                x: 2.0,
                y: -1.0,
                heading: 0.7,
                phase,
                speed,
            };
            let mut parts = Vec::new();
            figure(&pose, &look, &mut parts);
            let low = parts
                .iter()
                .map(|c| (c.a.z - c.ra).min(c.b.z - c.rb))
                .fold(f64::INFINITY, f64::min);
            let high = parts
                .iter()
                .map(|c| (c.a.z + c.ra).max(c.b.z + c.rb))
                .fold(0.0, f64::max);
            assert!(low > -5.0 && low < 40.0, "feet on the ground: {low}");
            let h = look.height_m * 1000.0;
            assert!(high < 1.01 * h && high > 0.94 * h, "height {high} vs {h}");
            // Every part stays within 0.6 m of the person's position.
            for c in &parts {
                for p in [c.a, c.b] {
                    assert!((p.x - 2000.0).hypot(p.y + 1000.0) < 600.0);
                }
            }
        }
    }
}
