//! One calibrated view as the fuser uses it: a particle's principal axis and feet on the
//! ground, and fused ground positions back in the image.

use crowdtrack_shared::geometry::{
    BBox, GroundLine, GroundPoint, Homography, ImagePoint, TsaiCamera, principal_axis_at,
};
use nalgebra::Point3;

/// A view's camera with its ground-to-image homography computed once.
#[derive(Clone, Debug)]
pub struct ViewGeometry {
    camera: TsaiCamera,
    ground_to_image: Homography,
}

impl ViewGeometry {
    pub fn new(camera: TsaiCamera) -> ViewGeometry {
        let ground_to_image = camera.ground_to_image_homography();
        ViewGeometry {
            camera,
            ground_to_image,
        }
    }

    pub fn camera(&self) -> &TsaiCamera {
        &self.camera
    }

    /// Sec. III.C: the principal axis of a particle's patch (the vertical line through the
    /// middle of the box whose foot point is (x, y) and height `height` pixels) on the ground
    /// plane, distortion removed. It passes through the ground point of the foot.
    pub fn axis(&self, x: f64, y: f64, height: f64) -> Option<GroundLine> {
        principal_axis_at(&ImagePoint::new(x, y), height, &self.camera, &self.ground_to_image)
    }

    /// Where a foot point (pixels) stands on the ground; `None` at or above the horizon.
    pub fn foot(&self, x: f64, y: f64) -> Option<GroundPoint> {
        self.camera.pixel_to_ground(&ImagePoint::new(x, y))
    }

    /// A ground position in the image (pixels, distortion included); `None` behind the camera.
    pub fn project(&self, g: &GroundPoint) -> Option<ImagePoint> {
        self.camera.ground_to_pixel(g)
    }

    /// The box of a person `height_m` tall standing at `g`: foot at the bottom centre, head
    /// projected from `height_m` above it, width `aspect` times the height.
    pub fn person_box(&self, g: &GroundPoint, height_m: f64, aspect: f64) -> Option<BBox> {
        let foot = self.project(g)?;
        let head = self
            .camera
            .world_to_pixel(&Point3::new(g.x * 1000.0, g.y * 1000.0, height_m * 1000.0))?;
        let h = foot.y - head.y;
        (h > 0.0).then(|| BBox::new(foot.x - 0.5 * aspect * h, foot.y - h, aspect * h, h))
    }

    /// Whether an image point lies in the frame.
    pub fn in_image(&self, p: &ImagePoint) -> bool {
        self.camera.in_image(p)
    }
}
