//! The seed paper's per-view tracking accuracy (Eq. 14): a ground-plane track is accurate in a
//! view when its position, projected into the view, falls in the feet area of that person's
//! annotation box (half the box's width, centred; the bottom quarter of its height).

use std::collections::{BTreeMap, HashMap};

use serde::Serialize;

use crate::annotations::TrackTable;
use crate::geometry::TsaiCamera;

/// Eq. 14 for one person: accurately tracked frames over tracked frames.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PersonAccuracy {
    pub id: i64,
    pub tracked: u64,
    pub accurate: u64,
    pub accuracy: f64,
}

/// Eq. 14 over one view.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FeetAccuracy {
    /// Frames, over all people, with both a track and an annotation for the person.
    pub tracked: u64,
    pub accurate: u64,
    /// accurate / tracked over all people's frames together.
    pub pooled: f64,
    /// Mean of the per-person accuracies.
    pub mean_per_person: f64,
    pub per_person: Vec<PersonAccuracy>,
}

/// Whether `p` is in the box's feet area, with a micro-pixel of slack so that a track placed
/// exactly on the box's bottom edge (as the feet of the annotation itself are) is not lost to
/// rounding in the pixel -> ground -> pixel round trip.
fn in_feet_area(bbox: &crate::geometry::BBox, p: &crate::geometry::ImagePoint) -> bool {
    const SLACK_PX: f64 = 1e-6;
    let f = bbox.feet_area();
    p.x >= f.x - SLACK_PX && p.x <= f.x + f.w + SLACK_PX && p.y >= f.y - SLACK_PX && p.y <= f.y + f.h + SLACK_PX
}

/// Eq. 14 of the ground-plane `tracks` against one view's box `annotations`. A track and an
/// annotation belong to the same person when their ids are equal (the paper initialises each
/// tracker from the annotations, so ids agree); a person's tracked frames are those where both
/// exist. A position that does not project into the view counts as inaccurate.
pub fn feet_accuracy(annotations: &TrackTable, tracks: &TrackTable, camera: &TsaiCamera) -> FeetAccuracy {
    let boxes: HashMap<(u32, i64), _> = annotations
        .rows()
        .iter()
        .filter_map(|r| r.bbox.map(|b| ((r.frame, r.id), b)))
        .collect();
    let mut people: BTreeMap<i64, (u64, u64)> = BTreeMap::new();
    for t in tracks.rows() {
        let (Some(ground), Some(bbox)) = (t.ground, boxes.get(&(t.frame, t.id))) else {
            continue;
        };
        let entry = people.entry(t.id).or_default();
        entry.0 += 1;
        if camera.ground_to_pixel(&ground).is_some_and(|p| in_feet_area(bbox, &p)) {
            entry.1 += 1;
        }
    }
    let per_person: Vec<PersonAccuracy> = people
        .into_iter()
        .map(|(id, (tracked, accurate))| PersonAccuracy {
            id,
            tracked,
            accurate,
            accuracy: accurate as f64 / tracked as f64,
        })
        .collect();
    let tracked: u64 = per_person.iter().map(|p| p.tracked).sum();
    let accurate: u64 = per_person.iter().map(|p| p.accurate).sum();
    let ratio = |a: f64, b: f64| if b == 0.0 { f64::NAN } else { a / b };
    FeetAccuracy {
        tracked,
        accurate,
        pooled: ratio(accurate as f64, tracked as f64),
        mean_per_person: ratio(per_person.iter().map(|p| p.accuracy).sum(), per_person.len() as f64),
        per_person,
    }
}
