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
    /// Metres per second, from the fused history.
    pub velocity: [f64; 2],
    /// The frame `position` refers to.
    pub frame: u32,
    /// The frame it was born in.
    pub born: u32,
    /// The last frame a view supported it (placed it).
    pub last_seen: u32,
    /// Another pedestrian it has stood next to, seen by other views, and for how long in a row
    /// (seconds from the first frame they did, frames it was not placed adding nothing; two
    /// pedestrians of one person, to be merged).
    pub twin: Option<(u32, f64)>,
    /// How consistently views that should see it have not (a moving average of 0/1 evidence
    /// over time, see [`FuserConfig::ghost_memory_s`](crate::config::FuserConfig)).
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
    /// Where it should be at `frame` by constant velocity, at `fps` frames per second.
    pub fn predicted(&self, frame: u32, fps: f64) -> GroundPoint {
        let dt = frame.saturating_sub(self.frame) as f64 / fps;
        GroundPoint::new(
            self.position.x + self.velocity[0] * dt,
            self.position.y + self.velocity[1] * dt,
        )
    }
}
