//! A global pedestrian: where it is and how it moves, since when it exists, and what the
//! identity steps remember of it.

use crowdtrack_shared::appearance::SignatureModel;
use crowdtrack_shared::geometry::GroundPoint;

/// A global pedestrian.
#[derive(Clone, Debug, PartialEq)]
pub struct Pedestrian {
    /// Global id, owned by the fuser (annotations: the annotated id).
    pub id: u32,
    /// Ground position at `frame` (fused, or predicted while no view supports it), metres.
    pub position: GroundPoint,
    /// Metres per frame, from the fused history.
    pub velocity: [f64; 2],
    /// The frame `position` refers to.
    pub frame: u32,
    pub born: u32,
    /// Frames in a row without any view's support.
    pub unsupported: u32,
    /// Another pedestrian it has stood next to, seen by other views, and for how many frames
    /// in a row (two pedestrians of one person, to be merged).
    pub twin: Option<(u32, u32)>,
    /// How consistently views that should see it have not (a moving average of 0/1 evidence).
    pub ghost: f64,
    /// Where it was born, and whether it has ever been farther than
    /// [`FuserConfig::static_radius_m`](crate::config::FuserConfig) from there.
    pub anchor: GroundPoint,
    pub moved: bool,
    /// What it looks like: the colour signatures its linked tracks sent, averaged.
    pub appearance: SignatureModel,
    /// Whether it was recognised as a pedestrian that had ended and took its id.
    pub recognised: bool,
}

impl Pedestrian {
    /// The last frame a view supported it.
    pub fn last_seen(&self) -> u32 {
        self.frame.saturating_sub(self.unsupported)
    }

    /// Where it should be at `frame` by constant velocity.
    pub fn predicted(&self, frame: u32) -> GroundPoint {
        let dt = frame.saturating_sub(self.frame) as f64;
        GroundPoint::new(
            self.position.x + self.velocity[0] * dt,
            self.position.y + self.velocity[1] * dt,
        )
    }
}
