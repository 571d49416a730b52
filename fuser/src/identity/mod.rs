//! Who is who across views: the global pedestrians the fuser keeps and the links from each
//! view's tracks to them.
//!
//! With [`Correspondence::Annotations`](crate::config::Correspondence) a view track's id is the
//! pedestrian's id. With automatic correspondence a view track is linked to the pedestrian
//! whose predicted position is nearest its feet on the ground (within a gate, one track per
//! view per pedestrian, nearest pairs first); a link holds while the track stays near its
//! pedestrian, so identities follow the view trackers through crossings; a track nobody takes
//! for a moment starts a pedestrian (with the other views' free tracks standing there);
//! a pedestrian no view supports for a while ends.
//!
//! The state is a `roster::Roster` (the pedestrians, the ended ones, the links); each step of a
//! frame is a method of it in the module named after the step: `correspondence`, `births`,
//! `merges`, `reidentification`, `retirement`, `ghosts`.

mod births;
mod correspondence;
pub(crate) mod events;
mod ghosts;
pub(crate) mod links;
mod merges;
pub(crate) mod pedestrian;
mod reidentification;
mod retirement;
pub(crate) mod roster;

pub use links::{LinkTable, TrackLink};
pub use pedestrian::Pedestrian;
