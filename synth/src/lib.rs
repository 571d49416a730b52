//! `crowdtrack synth`'s renderer: multi-view pedestrian sequences with exact ground truth.
//!
//! People walk on the ground plane along trajectories taken from a real ground truth
//! ([`trajectory::from_ground_table`]) or simulated with ORCA ([`trajectory::simulate_crowd`]);
//! each is drawn as an upright articulated figure of real height (head, torso, arms, legs with a
//! walking cycle, per-person clothing) through the full Tsai camera model of real PETS 2009
//! calibrations or of generated cameras ([`cameras::ring`]), with a depth buffer for occlusion
//! by each other and by static occluders. [`sequence::write_sequence`] writes the folder the rest
//! of crowdtrack reads (manifest, JPEG frames, calibrations, MOT17 `gt.txt` per view with
//! visibility, ground-plane `ground_truth.csv`). Every random choice comes from one seed.

pub mod appearance;
pub mod background;
pub mod cameras;
mod error;
pub mod figure;
pub mod hash;
pub mod raster;
pub mod render;
pub mod scene;
pub mod sequence;
pub mod trajectory;

pub use error::SynthError;
