//! Static occluders standing on the ground: trees (trunk and crown, like the tree in PETS
//! View_003 that hides people) and posts. Placed from the seed inside the people's area.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::trajectory::Area;

/// What an occluder is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OccluderKind {
    /// A trunk of `trunk_height` m and radius `trunk_radius` under a crown of radius `crown_radius`.
    Tree {
        trunk_height: f64,
        trunk_radius: f64,
        crown_radius: f64,
    },
    /// A lamp post or pole.
    Post { height: f64, radius: f64 },
}

/// An occluder at ground position (x, y), metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Occluder {
    pub x: f64,
    pub y: f64,
    pub kind: OccluderKind,
}

impl Occluder {
    /// Radius of what stands on the ground (people walk around it in simulated crowds).
    pub fn footprint_radius(&self) -> f64 {
        match self.kind {
            OccluderKind::Tree { trunk_radius, .. } => trunk_radius,
            OccluderKind::Post { radius, .. } => radius,
        }
    }
}

/// `count` occluders inside the inner 80% of `area`, at least 3 m apart: the first a tree, the
/// rest posts.
pub fn place_occluders(area: &Area, count: usize, seed: u64) -> Vec<Occluder> {
    let mut rng = StdRng::seed_from_u64(seed ^ 0x0CC1_0DE5);
    let (mx, my) = ((area.x1 - area.x0) * 0.1, (area.y1 - area.y0) * 0.1);
    let mut out: Vec<Occluder> = Vec::with_capacity(count);
    for i in 0..count {
        let mut p = (0.0, 0.0);
        for _ in 0..100 {
            p = (
                rng.random_range(area.x0 + mx..area.x1 - mx),
                rng.random_range(area.y0 + my..area.y1 - my),
            );
            if out.iter().all(|o| (o.x - p.0).hypot(o.y - p.1) > 3.0) {
                break;
            }
        }
        let kind = if i == 0 {
            OccluderKind::Tree {
                trunk_height: rng.random_range(2.4..3.2),
                trunk_radius: rng.random_range(0.15..0.25),
                crown_radius: rng.random_range(1.6..2.2),
            }
        } else {
            OccluderKind::Post {
                height: rng.random_range(3.0..4.5),
                radius: rng.random_range(0.06..0.1),
            }
        };
        out.push(Occluder { x: p.0, y: p.1, kind });
    }
    out
}
