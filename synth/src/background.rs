//! The static scene of one view, rendered once per view: paved ground with slab joints and
//! grain, grass beyond the walking area, a ring of building façades with windows, sky, and
//! the occluders (trees, posts) with their depth, so people are composited behind them.

use crowdtrack_shared::geometry::{ImagePoint, TsaiCamera};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

use crate::appearance::{Material, Pattern, Rgb};
use crate::figure::Capsule;
use crate::hash::{hash3, unit, value_noise};
use crate::raster::{AMBIENT, Canvas, DIFFUSE, light_in_camera, project};
use crate::scene::{Area, Occluder, OccluderKind};

/// Side of a paving slab, metres.
const SLAB_M: f64 = 0.75;
/// Height of the façades around the scene, metres.
const FACADE_M: f64 = 14.0;

/// Where the façades stand: a circle around the area's centre, beyond the area and every camera.
#[derive(Clone, Copy, Debug)]
pub struct Surroundings {
    pub centre: [f64; 2],
    pub radius_m: f64,
}

impl Surroundings {
    pub fn new(area: &Area, cameras: &[TsaiCamera]) -> Surroundings {
        let (cx, cy) = area.centre();
        let half_diag = 0.5 * (area.x1 - area.x0).hypot(area.y1 - area.y0);
        let farthest_camera = cameras
            .iter()
            .map(|c| {
                let p = c.centre();
                (p.x / 1000.0 - cx).hypot(p.y / 1000.0 - cy)
            })
            .fold(0.0, f64::max);
        Surroundings {
            centre: [cx, cy],
            radius_m: (2.0 * half_diag).max(farthest_camera * 1.3).max(35.0),
        }
    }
}

/// Albedo of the ground at (x, y) metres: paving inside the area (and a 3 m margin), grass beyond.
fn ground_colour(x: f64, y: f64, area: &Area, seed: u64) -> Rgb {
    let margin = 3.0;
    let inside = x > area.x0 - margin && x < area.x1 + margin && y > area.y0 - margin && y < area.y1 + margin;
    let broad = 0.9 + 0.2 * value_noise(seed ^ 11, x / 3.0, y / 3.0);
    if !inside {
        let n = value_noise(seed ^ 12, x * 8.0, y * 8.0);
        return [0.27, 0.36, 0.17].map(|c| c * broad * (0.8 + 0.4 * n));
    }
    let (sx, sy) = (x / SLAB_M, y / SLAB_M);
    let (fx, fy) = (sx - sx.floor(), sy - sy.floor());
    let slab = 0.92 + 0.16 * unit(hash3(seed ^ 13, sx.floor() as i64 as u64, sy.floor() as i64 as u64));
    let joint = if fx < 0.04 || fy < 0.04 { 0.72 } else { 1.0 };
    let grain = 0.94 + 0.12 * value_noise(seed ^ 14, x * 20.0, y * 20.0);
    let k = slab * joint * grain * broad;
    [0.58 * k, 0.55 * k, 0.51 * k]
}

/// Colour of a façade at angle `angle` (radians around the centre) and height `z` metres.
fn facade_colour(angle: f64, z: f64, radius: f64, seed: u64) -> Rgb {
    let arc = angle * radius;
    let building = (arc / 22.0).floor() as i64 as u64;
    let tone = unit(hash3(seed ^ 21, building, 0));
    let base: Rgb = match (tone * 4.0) as u32 {
        0 => [0.62, 0.55, 0.45],
        1 => [0.52, 0.30, 0.24],
        2 => [0.55, 0.56, 0.58],
        _ => [0.70, 0.66, 0.56],
    };
    let height = 8.0 + 6.0 * unit(hash3(seed ^ 22, building, 1)) as f64;
    if z > height {
        return sky(z);
    }
    let (floor, col) = (z / 3.2, arc / 2.6);
    let (ff, fc) = (floor - floor.floor(), col - col.floor());
    if z > 3.0 && (0.3..0.78).contains(&ff) && (0.2..0.8).contains(&fc) {
        let lit = unit(hash3(seed ^ 23, col.floor() as i64 as u64, floor.floor() as i64 as u64));
        return [0.14, 0.17, 0.21].map(|c| c * (0.8 + 0.5 * lit));
    }
    if z < 3.0 && (0.25..0.75).contains(&fc) && z < 2.4 {
        return [0.10, 0.10, 0.11];
    }
    base
}

fn sky(z: f64) -> Rgb {
    let t = (z / 60.0).clamp(0.0, 1.0) as f32;
    [0.78 - 0.1 * t, 0.82 - 0.08 * t, 0.87 - 0.03 * t]
}

/// What one viewing ray sees: albedo-times-light colour and camera depth (mm).
fn trace(camera: &TsaiCamera, px: f64, py: f64, area: &Area, world: &Surroundings, seed: u64) -> (Rgb, f32) {
    let (c, d) = camera.pixel_ray(&ImagePoint::new(px, py));
    let (c, d) = (c / 1000.0, d); // metres
    let depth_of = |t: f64| {
        // Camera z of the hit: the ray's length times the cosine to the optical axis.
        let axis = camera.rotation().row(2).transpose();
        (t * 1000.0 * d.dot(&axis)) as f32
    };
    // The façade cylinder (the camera is inside it).
    let (ox, oy) = (c.x - world.centre[0], c.y - world.centre[1]);
    let a = d.x * d.x + d.y * d.y;
    let b = 2.0 * (ox * d.x + oy * d.y);
    let cc = ox * ox + oy * oy - world.radius_m * world.radius_m;
    let t_wall = if a > 1e-12 {
        (-b + (b * b - 4.0 * a * cc).max(0.0).sqrt()) / (2.0 * a)
    } else {
        f64::INFINITY
    };
    let t_ground = if d.z < -1e-9 { -c.z / d.z } else { f64::INFINITY };
    let sun = light_in_world();
    if t_ground < t_wall {
        let (x, y) = (c.x + t_ground * d.x, c.y + t_ground * d.y);
        let k = AMBIENT + DIFFUSE * sun.z as f32;
        return (ground_colour(x, y, area, seed).map(|v| v * k), depth_of(t_ground));
    }
    let z = c.z + t_wall * d.z;
    if t_wall.is_finite() && z < FACADE_M {
        let (hx, hy) = (
            c.x + t_wall * d.x - world.centre[0],
            c.y + t_wall * d.y - world.centre[1],
        );
        let angle = hy.atan2(hx);
        // The façade faces the centre; its light is the sun's component along that normal.
        let normal = Vector3::new(-hx, -hy, 0.0).normalize();
        let k = AMBIENT + DIFFUSE * 0.6 * normal.dot(&sun).max(0.0) as f32;
        return (
            facade_colour(angle, z, world.radius_m, seed).map(|v| v * k),
            depth_of(t_wall),
        );
    }
    (sky(z.max(FACADE_M)), f32::INFINITY)
}

fn light_in_world() -> Vector3<f64> {
    Vector3::new(-0.45, -0.3, 0.84).normalize()
}

/// The capsules of the occluders (world mm).
pub fn occluder_parts(occluders: &[Occluder], seed: u64) -> Vec<Capsule> {
    let mut out = Vec::new();
    for (k, o) in occluders.iter().enumerate() {
        let s = hash3(seed, k as u64, 0x0CC);
        let at = |z: f64, dx: f64, dy: f64| Point3::new((o.x + dx) * 1000.0, (o.y + dy) * 1000.0, z * 1000.0);
        match o.kind {
            OccluderKind::Tree {
                trunk_height,
                trunk_radius,
                crown_radius,
            } => {
                let bark = Material {
                    colour: [0.30, 0.22, 0.15],
                    pattern: Pattern::Mottled {
                        cell_mm: 60.0,
                        amplitude: 0.3,
                    },
                    seed: s,
                };
                let r = trunk_radius * 1000.0;
                out.push(Capsule {
                    a: at(0.0, 0.0, 0.0),
                    b: at(trunk_height + 0.5, 0.0, 0.0),
                    ra: r,
                    rb: r * 0.7,
                    material: bark,
                });
                let leaves = Material {
                    colour: [0.18, 0.30, 0.12],
                    pattern: Pattern::Mottled {
                        cell_mm: 140.0,
                        amplitude: 0.45,
                    },
                    seed: s ^ 1,
                };
                let cz = trunk_height + 0.85 * crown_radius;
                let cr = crown_radius;
                let lobes = [
                    (0.0, 0.0, 0.0, 1.0),
                    (0.55, 0.0, -0.1, 0.7),
                    (-0.5, 0.2, 0.0, 0.7),
                    (0.1, -0.55, 0.1, 0.7),
                    (0.0, 0.45, 0.3, 0.65),
                ];
                for (dx, dy, dz, rr) in lobes {
                    let p = at(cz + dz * cr, dx * cr, dy * cr);
                    out.push(Capsule {
                        a: p,
                        b: p,
                        ra: rr * cr * 1000.0,
                        rb: rr * cr * 1000.0,
                        material: leaves,
                    });
                }
            }
            OccluderKind::Post { height, radius } => {
                let metal = Material {
                    colour: [0.22, 0.23, 0.25],
                    pattern: Pattern::Plain,
                    seed: s,
                };
                let r = radius * 1000.0;
                out.push(Capsule {
                    a: at(0.0, 0.0, 0.0),
                    b: at(height, 0.0, 0.0),
                    ra: r,
                    rb: r * 0.8,
                    material: metal,
                });
                let lamp = at(height + 0.1, 0.0, 0.0);
                out.push(Capsule {
                    a: lamp,
                    b: lamp,
                    ra: 2.2 * r,
                    rb: 2.2 * r,
                    material: Material {
                        colour: [0.85, 0.85, 0.8],
                        pattern: Pattern::Plain,
                        seed: s,
                    },
                });
            }
        }
    }
    out
}

/// Renders the static scene as `camera` sees it (2x2 samples per pixel for the colour, the
/// pixel centre's depth), occluders included.
pub fn render_background(
    camera: &TsaiCamera,
    area: &Area,
    world: &Surroundings,
    occluders: &[Occluder],
    seed: u64,
) -> Canvas {
    let (w, h) = (camera.width() as usize, camera.height() as usize);
    let mut canvas = Canvas::new(w, h);
    canvas
        .rgb
        .par_chunks_mut(w * 3)
        .zip(canvas.depth.par_chunks_mut(w))
        .enumerate()
        .for_each(|(y, (rgb, depth))| {
            for x in 0..w {
                let mut sum = [0.0f32; 3];
                for (sx, sy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    let (c, _) = trace(camera, x as f64 + sx, y as f64 + sy, area, world, seed);
                    for k in 0..3 {
                        sum[k] += c[k] * 0.25;
                    }
                }
                let (_, z) = trace(camera, x as f64 + 0.5, y as f64 + 0.5, area, world, seed);
                depth[x] = z;
                for k in 0..3 {
                    rgb[3 * x + k] = (sum[k] * 255.0).clamp(0.0, 255.0) as u8;
                }
            }
        });
    let light = light_in_camera(camera);
    for part in occluder_parts(occluders, seed) {
        if let Some(p) = project(camera, &part) {
            canvas.draw(&p, &light, 0);
        }
    }
    canvas
}
