//! Cameras and the ground plane: the PETS 2009 Tsai camera model, image <-> ground
//! homographies, and principal axes projected onto the ground.
//!
//! Units: world coordinates of the Tsai model are millimetres (ground plane z = 0), as in
//! the PETS calibration files; everything crowdtrack exchanges on the ground plane is in
//! metres ([`GroundPoint`]); image coordinates are pixels, x right and y down.
//!
//! Distortion: the Tsai model has one radial term (kappa1). The map between the ground plane
//! and *undistorted* pixels is exactly a homography ([`TsaiCamera::ground_to_image_homography`]),
//! so exact pipelines undistort raw pixels first ([`TsaiCamera::undistort_pixel`]) and apply the
//! homography to the result. A homography estimated from raw pixel pairs
//! ([`Homography::estimate`], the seed paper's four hand-picked points) ignores distortion.

mod bbox;
mod calibration_xml;
mod homography;
mod principal_axis;
mod tsai;

pub use bbox::{BBox, GroundPoint, ImagePoint};
pub use calibration_xml::CalibrationError;
pub use homography::{Homography, HomographyError};
pub use principal_axis::{AxisIntersectError, GroundLine, principal_axis, principal_axis_at};
pub use tsai::{TsaiCamera, TsaiExtrinsic, TsaiGeometry, TsaiIntrinsic};
