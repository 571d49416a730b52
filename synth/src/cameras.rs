//! Generated cameras (a ring looking at the area, written in the PETS Tsai format) and the
//! check that a camera sees the people at all.

use crowdtrack_shared::geometry::{GroundPoint, TsaiCamera};
use nalgebra::Vector3;

use crate::SynthError;
use crate::scene::Area;

/// A ring of `count` cameras around `area`, each `distance_m` from its centre (horizontally)
/// and `height_m` up, facing the centre and looking down at the centre (or `tilt_deg` below the
/// horizon), with the narrowest field of view that still shows the whole area at head height.
#[derive(Clone, Copy, Debug)]
pub struct RingSpec {
    pub count: usize,
    pub area: Area,
    pub distance_m: f64,
    pub height_m: f64,
    /// Angle of the optical axis below the horizon, degrees (`None`: aimed at the centre).
    pub tilt_deg: Option<f64>,
    pub width: u32,
    pub height: u32,
}

/// Builds the ring; camera k is named `View_00{k+1}`.
pub fn ring(spec: &RingSpec) -> Result<Vec<TsaiCamera>, SynthError> {
    if spec.count == 0 {
        return Err(SynthError::BadArgument("--cameras: at least one camera".into()));
    }
    if !(spec.height_m > 0.5 && spec.distance_m > 0.0) {
        return Err(SynthError::BadArgument(format!(
            "cameras {:.1} m up and {:.1} m away cannot look down at the area",
            spec.height_m, spec.distance_m
        )));
    }
    let (cx, cy) = spec.area.centre();
    let mut out = Vec::with_capacity(spec.count);
    for k in 0..spec.count {
        let angle = std::f64::consts::FRAC_PI_4 + k as f64 * std::f64::consts::TAU / spec.count as f64;
        let centre = Vector3::new(
            (cx + spec.distance_m * angle.cos()) * 1000.0,
            (cy + spec.distance_m * angle.sin()) * 1000.0,
            spec.height_m * 1000.0,
        );
        let target = Vector3::new(cx * 1000.0, cy * 1000.0, 0.0);
        let forward = match spec.tilt_deg {
            None => (target - centre).normalize(),
            Some(t) => {
                if !(0.0..90.0).contains(&t) {
                    return Err(SynthError::BadArgument(format!(
                        "--camera-tilt {t}: the tilt must be at least 0 and under 90 degrees"
                    )));
                }
                let h = Vector3::new(target.x - centre.x, target.y - centre.y, 0.0).normalize();
                let t = t.to_radians();
                Vector3::new(h.x * t.cos(), h.y * t.cos(), -t.sin())
            }
        };
        // The focal length is fitted below; the rotation does not depend on it.
        let unit = TsaiCamera::looking_along(String::new(), centre, forward, spec.width, spec.height, 1.0)
            .ok_or_else(|| SynthError::BadArgument(format!("camera {} would look straight down", k + 1)))?;
        let (r, t) = (*unit.rotation(), *unit.translation());
        // Fit the focal length: every area corner, at the feet and 2 m up, inside the image.
        let mut tan_x: f64 = 0.0;
        let mut tan_y: f64 = 0.0;
        for [x, y] in spec.area.corners() {
            for z in [0.0, 2000.0] {
                let c = r * Vector3::new(x * 1000.0, y * 1000.0, z) + t;
                if c.z <= 0.0 {
                    return Err(SynthError::BadArgument(format!(
                        "camera {} at {:.1} m cannot see the whole area: a corner is behind it (move it farther away)",
                        k + 1,
                        spec.distance_m
                    )));
                }
                tan_x = tan_x.max((c.x / c.z).abs());
                tan_y = tan_y.max((c.y / c.z).abs());
            }
        }
        let focal_px = 0.95 * (spec.width as f64 / 2.0 / tan_x).min(spec.height as f64 / 2.0 / tan_y);
        out.push(
            TsaiCamera::looking_along(
                format!("View_{:03}", k + 1),
                centre,
                forward,
                spec.width,
                spec.height,
                focal_px,
            )
            .expect("the direction was accepted above"),
        );
    }
    Ok(out)
}

/// Fails unless at least one of `positions` (ground, metres) projects into `camera`'s image.
pub fn check_sees(camera: &TsaiCamera, positions: &[[f64; 2]]) -> Result<usize, SynthError> {
    let seen = positions
        .iter()
        .filter(|p| {
            camera
                .ground_to_pixel(&GroundPoint::new(p[0], p[1]))
                .is_some_and(|q| camera.in_image(&q))
        })
        .count();
    if seen == 0 {
        return Err(SynthError::CameraMissesArea {
            camera: camera.name.clone(),
            positions: positions.len(),
            width: camera.width(),
            height: camera.height(),
        });
    }
    Ok(seen)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_cameras_look_at_the_area_from_around_it() {
        let spec = RingSpec {
            count: 4,
            area: Area::square(16.0),
            distance_m: 16.0,
            height_m: 7.0,
            tilt_deg: None,
            width: 768,
            height: 576,
        };
        let cams = ring(&spec).unwrap();
        assert_eq!(cams.len(), 4);
        for c in &cams {
            let centre = c.ground_to_pixel(&GroundPoint::new(0.0, 0.0)).unwrap();
            assert!(
                (centre.x - 384.0).abs() < 1e-6 && (centre.y - 288.0).abs() < 1e-6,
                "{centre:?}"
            );
            for [x, y] in spec.area.corners() {
                let p = c.ground_to_pixel(&GroundPoint::new(x, y)).unwrap();
                assert!(c.in_image(&p), "{} {p:?}", c.name);
            }
            let up = c.centre();
            assert!((up.z - 7000.0).abs() < 1e-6 && (up.x.hypot(up.y) - 16000.0).abs() < 1e-6);
            // Written and read back in the PETS format, the camera projects the same.
            let again = TsaiCamera::from_xml_str(&c.to_xml(), "ring.xml").unwrap();
            let q = again.ground_to_pixel(&GroundPoint::new(3.0, -2.0)).unwrap();
            let p = c.ground_to_pixel(&GroundPoint::new(3.0, -2.0)).unwrap();
            assert!((p.x - q.x).abs() < 1e-6 && (p.y - q.y).abs() < 1e-6);
        }
        // A given tilt: the horizon's height in the image follows it.
        let tilted = ring(&RingSpec {
            tilt_deg: Some(30.0),
            ..spec
        })
        .unwrap();
        let axis = tilted[0].rotation().row(2);
        assert!((axis[2] + 0.5).abs() < 1e-9, "30 degrees down: {axis:?}");
        assert!(
            ring(&RingSpec {
                tilt_deg: Some(95.0),
                ..spec
            })
            .is_err()
        );
        let far = check_sees(&cams[0], &[[500.0, 500.0]]).unwrap_err();
        assert!(
            far.to_string().contains("View_001: the camera does not see the area"),
            "{far}"
        );
    }
}
