//! The static scene on the ground: the area people walk in, and occluders standing in it, trees
//! (trunk and crown, like the tree in PETS View_003 that hides people) and posts, placed from
//! the seed inside the people's area.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// A rectangle on the ground plane, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Area {
    /// Smallest x.
    pub x0: f64,
    /// Smallest y.
    pub y0: f64,
    /// Largest x.
    pub x1: f64,
    /// Largest y.
    pub y1: f64,
}

impl Area {
    /// A square of side `size` centred on the origin.
    pub fn square(size: f64) -> Area {
        Area {
            x0: -size / 2.0,
            y0: -size / 2.0,
            x1: size / 2.0,
            y1: size / 2.0,
        }
    }

    /// The smallest rectangle holding every position (at least 1 m on a side).
    pub fn bounding(points: impl Iterator<Item = [f64; 2]>) -> Area {
        let mut a = Area {
            x0: f64::INFINITY,
            y0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y1: f64::NEG_INFINITY,
        };
        for [x, y] in points {
            a.x0 = a.x0.min(x);
            a.y0 = a.y0.min(y);
            a.x1 = a.x1.max(x);
            a.y1 = a.y1.max(y);
        }
        let (cx, cy) = a.centre();
        Area {
            x0: a.x0.min(cx - 0.5),
            y0: a.y0.min(cy - 0.5),
            x1: a.x1.max(cx + 0.5),
            y1: a.y1.max(cy + 0.5),
        }
    }

    /// The centre point (x, y).
    pub fn centre(&self) -> (f64, f64) {
        ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0)
    }

    /// The four corners, counter-clockwise from (x0, y0).
    pub fn corners(&self) -> [[f64; 2]; 4] {
        [
            [self.x0, self.y0],
            [self.x1, self.y0],
            [self.x1, self.y1],
            [self.x0, self.y1],
        ]
    }
}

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
