//! Reference data compiled into the binaries, so that the defaults (the demo's S2.L2 twin, the
//! ablation) work from any folder and after the binaries are moved or installed: PETS 2009's
//! calibrations of views 1-4 and S2.L2's ground truth. Each is a copy of a file of the
//! repository's `data/` folder, whose README gives its provenance and terms.

use std::path::Path;

use crate::annotations::{AnnotationError, TrackTable, parse_tracks};
use crate::geometry::{CalibrationError, TsaiCamera};

/// A file built into the binaries: its name under `data/` and its text.
#[derive(Clone, Copy, Debug)]
pub struct BuiltinFile {
    /// The file's path under the repository's `data/` folder.
    pub name: &'static str,
    pub text: &'static str,
}

impl BuiltinFile {
    /// How errors name it: `built-in data/<name>`.
    pub fn source(&self) -> String {
        format!("built-in data/{}", self.name)
    }

    /// The file as a PETS 2009 calibration.
    pub fn camera(&self) -> Result<TsaiCamera, CalibrationError> {
        TsaiCamera::from_xml_str(self.text, self.source())
    }

    /// The file as tracks or annotations (the formats `read_tracks` reads).
    pub fn tracks(&self) -> Result<TrackTable, AnnotationError> {
        parse_tracks(self.text, Path::new(self.name)).map(|(t, _)| t)
    }
}

macro_rules! builtin {
    ($name:literal) => {
        BuiltinFile {
            name: $name,
            text: include_str!(concat!("../../data/", $name)),
        }
    };
}

/// The official Tsai calibrations of PETS 2009 views 1-4 (world in millimetres, ground z = 0).
pub const PETS2009_CALIBRATIONS: [BuiltinFile; 4] = [
    builtin!("pets2009/calibration/View_001.xml"),
    builtin!("pets2009/calibration/View_002.xml"),
    builtin!("pets2009/calibration/View_003.xml"),
    builtin!("pets2009/calibration/View_004.xml"),
];

/// PETS 2009 S2.L2's ground truth in MOTChallenge CSV, ground-plane metres in the world columns:
/// the motion of the demo's twin.
pub const PETS2009_S2L2_GT: BuiltinFile = builtin!("pets2009/mot/PETS09-S2L2/gt/gt.txt");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_cameras_and_truth_parse() {
        for f in &PETS2009_CALIBRATIONS {
            let cam = f.camera().unwrap();
            assert_eq!((cam.width(), cam.height()), (768, 576), "{}", f.name);
        }
        let gt = PETS2009_S2L2_GT.tracks().unwrap();
        assert!(gt.has_ground());
        assert_eq!(gt.num_frames(), 436);
    }
}
