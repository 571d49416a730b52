//! Principal axes (Sec. III.C of the seed paper): the vertical line through the middle of a
//! person's box, projected onto the ground plane, and where the axes of two views cross.

use nalgebra::Vector3;
use thiserror::Error;

use super::bbox::{BBox, GroundPoint, ImagePoint};
use super::homography::Homography;
use super::tsai::TsaiCamera;

/// A line on the ground plane, `a x + b y + c = 0` in metres, with `a^2 + b^2 = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundLine {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

/// Why two ground lines give no usable intersection.
#[derive(Debug, Error, PartialEq)]
pub enum AxisIntersectError {
    /// The lines cross at less than the minimum angle, so a pixel of error moves the crossing
    /// arbitrarily far (parallel lines have angle 0).
    #[error("axes are near-parallel ({angle_deg:.3} deg apart, minimum {min_deg:.3} deg)")]
    NearParallel { angle_deg: f64, min_deg: f64 },
}

impl GroundLine {
    /// The line through two distinct points; `None` if they coincide.
    pub fn through(p: &GroundPoint, q: &GroundPoint) -> Option<GroundLine> {
        Self::from_homogeneous(Vector3::new(p.x, p.y, 1.0).cross(&Vector3::new(q.x, q.y, 1.0)))
    }

    /// The ground line seen as the image line through `p` and `q` (undistorted pixels), given
    /// the ground-to-image homography: a line `l` in the image is `H^T l` on the ground.
    pub fn from_image_line(p: &ImagePoint, q: &ImagePoint, ground_to_image: &Homography) -> Option<GroundLine> {
        let image_line = Vector3::new(p.x, p.y, 1.0).cross(&Vector3::new(q.x, q.y, 1.0));
        Self::from_homogeneous(ground_to_image.matrix().transpose() * image_line)
    }

    fn from_homogeneous(l: Vector3<f64>) -> Option<GroundLine> {
        let n = (l.x * l.x + l.y * l.y).sqrt();
        (n > 1e-12 * l.z.abs().max(1.0) && n.is_finite()).then(|| GroundLine {
            a: l.x / n,
            b: l.y / n,
            c: l.z / n,
        })
    }

    /// Unsigned distance from `p` to the line, in metres.
    pub fn distance_to(&self, p: &GroundPoint) -> f64 {
        (self.a * p.x + self.b * p.y + self.c).abs()
    }

    /// The angle between two lines, in [0, pi/2] radians.
    pub fn angle_to(&self, other: &GroundLine) -> f64 {
        let cross = (self.a * other.b - self.b * other.a).abs();
        let dot = (self.a * other.a + self.b * other.b).abs();
        cross.atan2(dot)
    }

    /// Where the two lines cross, unless they meet at less than `min_angle` radians.
    pub fn intersect(&self, other: &GroundLine, min_angle: f64) -> Result<GroundPoint, AxisIntersectError> {
        // For unit normals |a b' - b a'| is the sine of the angle between the lines, which
        // grows with the angle on [0, pi/2]: compare sines, take the arc tangent only to report.
        let det = self.a * other.b - self.b * other.a;
        if det.abs() < min_angle.min(std::f64::consts::FRAC_PI_2).sin() || det == 0.0 {
            return Err(AxisIntersectError::NearParallel {
                angle_deg: self.angle_to(other).to_degrees(),
                min_deg: min_angle.to_degrees(),
            });
        }
        Ok(GroundPoint::new(
            (self.b * other.c - other.b * self.c) / det,
            (other.a * self.c - self.a * other.c) / det,
        ))
    }
}

/// The principal axis of `bbox` in `camera`'s view, projected onto the ground plane: the
/// vertical line through the box's middle, undistorted, mapped by the exact homography.
/// It passes through the ground point of the box's foot. `None` for a degenerate box.
pub fn principal_axis(bbox: &BBox, camera: &TsaiCamera) -> Option<GroundLine> {
    principal_axis_at(&bbox.foot(), bbox.h, camera, &camera.ground_to_image_homography())
}

/// [`principal_axis`] of a box whose foot point is `foot` (raw pixels) and height `height`
/// pixels, with the camera's [`TsaiCamera::ground_to_image_homography`] computed once by the
/// caller (the fuser projects thousands of particles' axes per frame).
pub fn principal_axis_at(
    foot: &ImagePoint,
    height: f64,
    camera: &TsaiCamera,
    ground_to_image: &Homography,
) -> Option<GroundLine> {
    if height.is_nan() || height <= 0.0 {
        return None;
    }
    let top = camera.undistort_pixel(&ImagePoint::new(foot.x, foot.y - height));
    let foot = camera.undistort_pixel(foot);
    GroundLine::from_image_line(&top, &foot, ground_to_image)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_lines_meet_where_expected() {
        let a = GroundLine::through(&GroundPoint::new(0.0, 0.0), &GroundPoint::new(2.0, 2.0)).unwrap();
        let b = GroundLine::through(&GroundPoint::new(0.0, 2.0), &GroundPoint::new(2.0, 0.0)).unwrap();
        let p = a.intersect(&b, 1f64.to_radians()).unwrap();
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        assert!((a.angle_to(&b) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn parallel_and_near_parallel_lines_are_reported() {
        let a = GroundLine::through(&GroundPoint::new(0.0, 0.0), &GroundPoint::new(10.0, 0.0)).unwrap();
        let parallel = GroundLine::through(&GroundPoint::new(0.0, 1.0), &GroundPoint::new(10.0, 1.0)).unwrap();
        assert!(
            matches!(a.intersect(&parallel, 0.0), Err(AxisIntersectError::NearParallel { angle_deg, .. }) if angle_deg == 0.0)
        );
        let shallow = GroundLine::through(&GroundPoint::new(0.0, 1.0), &GroundPoint::new(10.0, 1.1)).unwrap();
        let err = a.intersect(&shallow, 2f64.to_radians()).unwrap_err();
        assert!(
            err.to_string()
                .contains("near-parallel (0.573 deg apart, minimum 2.000 deg)"),
            "{err}"
        );
        assert!(a.intersect(&shallow, 0.1f64.to_radians()).is_ok());
        assert!(GroundLine::through(&GroundPoint::new(1.0, 1.0), &GroundPoint::new(1.0, 1.0)).is_none());
    }
}
