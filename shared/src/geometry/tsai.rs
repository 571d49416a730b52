//! The Tsai camera model with one radial distortion term, as the PETS 2009 calibrations
//! define it (R. Tsai 1987, in Reg Willson's implementation). See
//! docs/pets2009-calibration.md for the equations.
//!
//! The model knows nothing of files: `calibration_xml` reads the PETS 2009 XML into a
//! [`TsaiCamera`] and writes one back.

use nalgebra::{Matrix3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::bbox::{GroundPoint, ImagePoint};
use super::homography::Homography;

/// Sensor geometry (`<Geometry>`): image size in pixels and pixel pitch in millimetres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TsaiGeometry {
    pub width: f64,
    pub height: f64,
    pub ncx: f64,
    pub nfx: f64,
    pub dx: f64,
    pub dy: f64,
    pub dpx: f64,
    pub dpy: f64,
}

/// Intrinsics (`<Intrinsic>`): focal length (mm), radial distortion kappa1 (1/mm^2), principal
/// point (pixels) and horizontal scale factor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TsaiIntrinsic {
    pub focal: f64,
    pub kappa1: f64,
    pub cx: f64,
    pub cy: f64,
    pub sx: f64,
}

/// Extrinsics (`<Extrinsic>`): translation (mm) and rotation angles (radians), world to camera.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TsaiExtrinsic {
    pub tx: f64,
    pub ty: f64,
    pub tz: f64,
    pub rx: f64,
    pub ry: f64,
    pub rz: f64,
}

impl TsaiExtrinsic {
    /// The Tsai angles and translation of a world-to-camera rotation `r` and translation `t`
    /// (mm): the inverse of the rotation [`TsaiCamera::new`] builds (`r7 = -sin ry`,
    /// `r8 = cos ry sin rx`, `r9 = cos rx cos ry`, `r1 = cos ry cos rz`, `r4 = cos ry sin rz`).
    pub fn from_rotation(r: &Matrix3<f64>, t: &Vector3<f64>) -> Self {
        TsaiExtrinsic {
            tx: t.x,
            ty: t.y,
            tz: t.z,
            rx: r[(2, 1)].atan2(r[(2, 2)]),
            ry: (-r[(2, 0)]).clamp(-1.0, 1.0).asin(),
            rz: r[(1, 0)].atan2(r[(0, 0)]),
        }
    }
}

/// A calibrated PETS 2009 camera: world (mm, ground plane z = 0) <-> pixels, with kappa1
/// radial distortion.
#[derive(Clone, Debug)]
pub struct TsaiCamera {
    /// The `name` attribute of `<Camera>`, for example `View_001`.
    pub name: String,
    pub geometry: TsaiGeometry,
    pub intrinsic: TsaiIntrinsic,
    pub extrinsic: TsaiExtrinsic,
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
}

impl TsaiCamera {
    /// A camera from its parameters; the rotation matrix is built once here.
    pub fn new(name: String, geometry: TsaiGeometry, intrinsic: TsaiIntrinsic, extrinsic: TsaiExtrinsic) -> Self {
        let (sa, ca) = extrinsic.rx.sin_cos();
        let (sb, cb) = extrinsic.ry.sin_cos();
        let (sg, cg) = extrinsic.rz.sin_cos();
        #[rustfmt::skip]
        let rotation = Matrix3::new(
            cb * cg, cg * sa * sb - ca * sg, sa * sg + ca * cg * sb,
            cb * sg, sa * sb * sg + ca * cg, ca * sb * sg - cg * sa,
            -sb,     cb * sa,                ca * cb,
        );
        let translation = Vector3::new(extrinsic.tx, extrinsic.ty, extrinsic.tz);
        Self {
            name,
            geometry,
            intrinsic,
            extrinsic,
            rotation,
            translation,
        }
    }

    /// A distortion-free camera at `centre` (world mm) looking along `forward` with the image's
    /// x axis level (along `forward x up`), `focal_px` pixels of focal length and the principal
    /// point at the image centre: generated cameras (synthetic sequences, tests, benchmarks).
    /// `None` when `forward` is vertical or not finite.
    pub fn looking_along(
        name: String,
        centre: Vector3<f64>,
        forward: Vector3<f64>,
        width: u32,
        height: u32,
        focal_px: f64,
    ) -> Option<TsaiCamera> {
        const PITCH_MM: f64 = 0.01;
        let forward = forward.try_normalize(1e-12)?;
        let right = forward.cross(&Vector3::z()).try_normalize(1e-9)?;
        let down = forward.cross(&right);
        let r = Matrix3::from_rows(&[right.transpose(), down.transpose(), forward.transpose()]);
        let t = -(r * centre);
        let (w, h) = (width as f64, height as f64);
        Some(TsaiCamera::new(
            name,
            TsaiGeometry {
                width: w,
                height: h,
                ncx: w,
                nfx: w,
                dx: PITCH_MM,
                dy: PITCH_MM,
                dpx: PITCH_MM,
                dpy: PITCH_MM,
            },
            TsaiIntrinsic {
                focal: focal_px * PITCH_MM,
                kappa1: 0.0,
                cx: w / 2.0,
                cy: h / 2.0,
                sx: 1.0,
            },
            TsaiExtrinsic::from_rotation(&r, &t),
        ))
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.geometry.width as u32
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.geometry.height as u32
    }

    /// Whether pixel `p` lies inside the image.
    pub fn in_image(&self, p: &ImagePoint) -> bool {
        p.x >= 0.0 && p.y >= 0.0 && p.x < self.geometry.width && p.y < self.geometry.height
    }

    /// World-to-camera rotation R (camera = R world + T).
    pub fn rotation(&self) -> &Matrix3<f64> {
        &self.rotation
    }

    /// World-to-camera translation T, in millimetres.
    pub fn translation(&self) -> &Vector3<f64> {
        &self.translation
    }

    /// The camera centre in world coordinates (mm): -R^T T.
    pub fn centre(&self) -> Point3<f64> {
        Point3::from(-(self.rotation.transpose() * self.translation))
    }

    /// Projects a world point (mm) to a pixel, distortion included. `None` if the point is
    /// behind the camera or beyond the radius the distortion model can represent.
    pub fn world_to_pixel(&self, world: &Point3<f64>) -> Option<ImagePoint> {
        let c = self.rotation * world.coords + self.translation;
        if c.z <= 0.0 {
            return None;
        }
        let f = self.intrinsic.focal;
        let (xd, yd) = self.distort_sensor(f * c.x / c.z, f * c.y / c.z)?;
        Some(self.sensor_to_pixel(xd, yd))
    }

    /// Back-projects a pixel onto the horizontal plane z = `z_mm` (world mm). `None` if the
    /// viewing ray does not meet that plane in front of the camera.
    pub fn pixel_to_world(&self, pixel: &ImagePoint, z_mm: f64) -> Option<Point3<f64>> {
        let (xd, yd) = self.pixel_to_sensor(pixel);
        let (xu, yu) = self.undistort_sensor(xd, yd);
        let ray_world = self.rotation.transpose() * Vector3::new(xu, yu, self.intrinsic.focal);
        let centre = self.centre();
        if ray_world.z.abs() < 1e-12 {
            return None;
        }
        let t = (z_mm - centre.z) / ray_world.z;
        if t <= 0.0 {
            return None;
        }
        Some(centre + ray_world * t)
    }

    /// The viewing ray of a pixel in world coordinates: the camera centre (mm) and a unit
    /// direction, distortion removed. Renderers cast it against scene geometry.
    pub fn pixel_ray(&self, pixel: &ImagePoint) -> (Point3<f64>, Vector3<f64>) {
        let (xd, yd) = self.pixel_to_sensor(pixel);
        let (xu, yu) = self.undistort_sensor(xd, yd);
        let dir = self.rotation.transpose() * Vector3::new(xu, yu, self.intrinsic.focal);
        (self.centre(), dir.normalize())
    }

    /// A world point (mm) in camera coordinates: `R world + T` (z is the depth along the
    /// optical axis).
    pub fn world_to_camera(&self, world: &Point3<f64>) -> Vector3<f64> {
        self.rotation * world.coords + self.translation
    }

    /// Projects a point given in camera coordinates (mm) to a pixel, distortion included;
    /// `None` behind the camera or beyond the distortion model's reach.
    pub fn camera_to_pixel(&self, c: &Vector3<f64>) -> Option<ImagePoint> {
        if c.z <= 0.0 {
            return None;
        }
        let f = self.intrinsic.focal;
        let (xd, yd) = self.distort_sensor(f * c.x / c.z, f * c.y / c.z)?;
        Some(self.sensor_to_pixel(xd, yd))
    }

    /// Horizontal focal length in pixels (`sx f / dpx`): the size in pixels of 1 mm at 1 mm depth.
    pub fn focal_px(&self) -> f64 {
        self.intrinsic.sx * self.intrinsic.focal / self.geometry.dpx
    }

    /// Projects a ground-plane point (metres) to a pixel, distortion included.
    pub fn ground_to_pixel(&self, ground: &GroundPoint) -> Option<ImagePoint> {
        self.world_to_pixel(&Point3::new(ground.x * 1000.0, ground.y * 1000.0, 0.0))
    }

    /// Back-projects a pixel onto the ground plane (metres). `None` at or above the horizon.
    pub fn pixel_to_ground(&self, pixel: &ImagePoint) -> Option<GroundPoint> {
        self.pixel_to_world(pixel, 0.0)
            .map(|w| GroundPoint::new(w.x / 1000.0, w.y / 1000.0))
    }

    /// Removes lens distortion: the pixel where `pixel` would appear through an ideal
    /// pinhole camera with the same intrinsics. Apply before a calibration-derived homography.
    pub fn undistort_pixel(&self, pixel: &ImagePoint) -> ImagePoint {
        let (xd, yd) = self.pixel_to_sensor(pixel);
        let (xu, yu) = self.undistort_sensor(xd, yd);
        self.sensor_to_pixel(xu, yu)
    }

    /// Adds lens distortion to an undistorted pixel (the inverse of [`Self::undistort_pixel`]).
    /// `None` beyond the radius the distortion model can represent.
    pub fn distort_pixel(&self, undistorted: &ImagePoint) -> Option<ImagePoint> {
        let (xu, yu) = self.pixel_to_sensor(undistorted);
        let (xd, yd) = self.distort_sensor(xu, yu)?;
        Some(self.sensor_to_pixel(xd, yd))
    }

    /// The exact homography from the ground plane (metres) to *undistorted* pixels:
    /// `K diag(f, f, 1) [r1 r2 T]`. Undistort raw pixels before applying its inverse.
    pub fn ground_to_image_homography(&self) -> Homography {
        let g = &self.geometry;
        let i = &self.intrinsic;
        #[rustfmt::skip]
        let k = Matrix3::new(
            i.sx * i.focal / g.dpx, 0.0,              i.cx,
            0.0,                    i.focal / g.dpy,  i.cy,
            0.0,                    0.0,              1.0,
        );
        let r = &self.rotation;
        let mut m = Matrix3::zeros();
        m.set_column(0, &(r.column(0) * 1000.0));
        m.set_column(1, &(r.column(1) * 1000.0));
        m.set_column(2, &self.translation);
        Homography::from_matrix(k * m).expect("a calibrated camera's ground homography is invertible")
    }

    fn pixel_to_sensor(&self, p: &ImagePoint) -> (f64, f64) {
        let g = &self.geometry;
        let i = &self.intrinsic;
        (g.dpx * (p.x - i.cx) / i.sx, g.dpy * (p.y - i.cy))
    }

    fn sensor_to_pixel(&self, x: f64, y: f64) -> ImagePoint {
        let g = &self.geometry;
        let i = &self.intrinsic;
        ImagePoint::new(i.sx * x / g.dpx + i.cx, y / g.dpy + i.cy)
    }

    /// Distorted -> undistorted sensor coordinates (mm): `Xu = Xd (1 + kappa1 Rd^2)`.
    fn undistort_sensor(&self, xd: f64, yd: f64) -> (f64, f64) {
        let s = 1.0 + self.intrinsic.kappa1 * (xd * xd + yd * yd);
        (xd * s, yd * s)
    }

    /// Undistorted -> distorted sensor coordinates (mm), solving `Ru = Rd (1 + kappa1 Rd^2)`
    /// for Rd by Cardan's method.
    fn distort_sensor(&self, xu: f64, yu: f64) -> Option<(f64, f64)> {
        let ru = xu.hypot(yu);
        let k = self.intrinsic.kappa1;
        if ru == 0.0 || k == 0.0 {
            return Some((xu, yu));
        }
        let rd = distorted_radius(ru, k)?;
        let scale = rd / ru;
        Some((xu * scale, yu * scale))
    }
}

/// Solves `k Rd^3 + Rd - Ru = 0` for the distorted radius, taking the root that tends to
/// `Ru` as `Ru -> 0` (the physically meaningful one). `None` if no positive root exists
/// (beyond the largest radius a negative kappa1 can reach).
fn distorted_radius(ru: f64, k: f64) -> Option<f64> {
    // Depressed cubic t^3 + p t + q = 0 with p = 1/k, q = -Ru/k.
    let p = 1.0 / k;
    let q = -ru / k;
    let half_q = q / 2.0;
    let third_p = p / 3.0;
    let disc = half_q * half_q + third_p * third_p * third_p;
    let root = if disc >= 0.0 {
        // One real root; real cube roots of negative numbers stay real (f64::cbrt).
        let sqrt_disc = disc.sqrt();
        let rd = (-half_q + sqrt_disc).cbrt() + (-half_q - sqrt_disc).cbrt();
        (rd > 0.0).then_some(rd)
    } else {
        // Three real roots (only for k < 0): take the smallest positive one.
        let m = 2.0 * (-third_p).sqrt();
        let theta = ((3.0 * q) / (p * m)).clamp(-1.0, 1.0).acos() / 3.0;
        (0..3)
            .map(|j| m * (theta - 2.0 * std::f64::consts::PI * j as f64 / 3.0).cos())
            .filter(|&r| r > 0.0)
            .min_by(f64::total_cmp)
    }?;
    // The closed form cancels badly near the axis; Newton steps restore full precision.
    let mut rd = root;
    for _ in 0..3 {
        rd -= (rd * (1.0 + k * rd * rd) - ru) / (1.0 + 3.0 * k * rd * rd);
    }
    Some(rd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_calibrations_survive_angles_and_xml_round_trips() {
        for v in 1..=4 {
            let path = crate::data_paths::data_file(&format!("pets2009/calibration/View_00{v}.xml")).unwrap();
            let cam = TsaiCamera::from_xml_file(&path).unwrap();
            let e = TsaiExtrinsic::from_rotation(cam.rotation(), cam.translation());
            let again = TsaiCamera::new(cam.name.clone(), cam.geometry, cam.intrinsic, e);
            assert!((again.rotation() - cam.rotation()).amax() < 1e-12, "{path:?}");
            let read = TsaiCamera::from_xml_str(&cam.to_xml(), "written.xml").unwrap();
            assert_eq!(read.name, cam.name);
            let p = Point3::new(1234.0, -5678.0, 900.0);
            let (a, b) = (cam.world_to_pixel(&p).unwrap(), read.world_to_pixel(&p).unwrap());
            assert!((a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6, "{a:?} {b:?}");
            // The pixel ray passes through the world point it came from.
            let (c, d) = cam.pixel_ray(&a);
            let to_p = (p - c).normalize();
            assert!((to_p - d).norm() < 1e-6, "{to_p:?} {d:?}");
            let cc = cam.world_to_camera(&p);
            let q = cam.camera_to_pixel(&cc).unwrap();
            assert!((q.x - a.x).abs() < 1e-9 && (q.y - a.y).abs() < 1e-9);
        }
    }

    #[test]
    fn distorted_radius_solves_the_cubic_for_both_signs_of_kappa() {
        for &k in &[5.1e-3, 3.8e-2, -1.2e-2, -1.0e-4] {
            for &ru in &[1e-6, 0.1, 1.0, 2.5, 4.0] {
                let Some(rd) = distorted_radius(ru, k) else {
                    assert!(k < 0.0, "no root for k={k} ru={ru}");
                    continue;
                };
                assert!((rd * (1.0 + k * rd * rd) - ru).abs() < 1e-12, "k={k} ru={ru} rd={rd}");
            }
        }
        // Near the axis the distorted radius tends to the undistorted one.
        assert!((distorted_radius(1e-6, -1.2e-2).unwrap() - 1e-6).abs() < 1e-15);
        // A negative kappa1 cannot reach radii beyond 2/(3 sqrt(3|k|)).
        assert!(distorted_radius(10.0, -1.2e-2).is_none());
    }
}
