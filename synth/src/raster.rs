//! Drawing capsules into an image with a depth buffer: each capsule is projected through the
//! camera (centres exactly, radii at their depth) and filled per pixel with its depth (the
//! round surface towards the camera), a Lambert-shaded colour and its material's texture.
//! One inside test serves drawing and coverage counting, so a person's ground-truth box
//! always encloses every pixel drawn for them.

use crowdtrack_shared::geometry::TsaiCamera;
use nalgebra::Vector3;

use crate::appearance::{Material, Pattern, Rgb};
use crate::figure::Capsule;
use crate::hash::value_noise;

/// Ambient and diffuse shares of the light.
pub const AMBIENT: f32 = 0.42;
pub const DIFFUSE: f32 = 0.7;

/// A capsule in pixels: end centres, pixel radii and camera depths (mm).
#[derive(Clone, Copy, Debug)]
pub struct Projected {
    pa: [f32; 2],
    pb: [f32; 2],
    rpa: f32,
    rpb: f32,
    za: f32,
    zb: f32,
    ra: f32,
    rb: f32,
    len_mm: f32,
    material: Material,
}

/// Pixel bounds, inclusive of x0/y0 and exclusive of x1/y1; may reach outside the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl Rect {
    pub const EMPTY: Rect = Rect {
        x0: i32::MAX,
        y0: i32::MAX,
        x1: i32::MIN,
        y1: i32::MIN,
    };

    pub fn union(&self, o: &Rect) -> Rect {
        Rect {
            x0: self.x0.min(o.x0),
            y0: self.y0.min(o.y0),
            x1: self.x1.max(o.x1),
            y1: self.y1.max(o.y1),
        }
    }

    pub fn intersect(&self, o: &Rect) -> Rect {
        Rect {
            x0: self.x0.max(o.x0),
            y0: self.y0.max(o.y0),
            x1: self.x1.min(o.x1),
            y1: self.y1.min(o.y1),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    pub fn width(&self) -> i32 {
        (self.x1 - self.x0).max(0)
    }

    pub fn height(&self) -> i32 {
        (self.y1 - self.y0).max(0)
    }
}

/// Nearest depth (mm) a capsule may have: anything closer to the camera is not drawn.
const NEAR_MM: f64 = 300.0;

/// Projects `c` through `camera`; `None` if any part is behind or too near the camera or
/// outside the distortion model's reach.
pub fn project(camera: &TsaiCamera, c: &Capsule) -> Option<Projected> {
    let (ca, cb) = (camera.world_to_camera(&c.a), camera.world_to_camera(&c.b));
    if ca.z < NEAR_MM + c.ra || cb.z < NEAR_MM + c.rb {
        return None;
    }
    let (pa, pb) = (camera.camera_to_pixel(&ca)?, camera.camera_to_pixel(&cb)?);
    let f = camera.focal_px();
    Some(Projected {
        pa: [pa.x as f32, pa.y as f32],
        pb: [pb.x as f32, pb.y as f32],
        rpa: (c.ra * f / ca.z) as f32,
        rpb: (c.rb * f / cb.z) as f32,
        za: ca.z as f32,
        zb: cb.z as f32,
        ra: c.ra as f32,
        rb: c.rb as f32,
        len_mm: (c.b - c.a).norm() as f32,
        material: c.material,
    })
}

impl Projected {
    /// The pixels this capsule may touch.
    pub fn bounds(&self) -> Rect {
        let r = self.rpa.max(self.rpb) + 1.0;
        Rect {
            x0: (self.pa[0].min(self.pb[0]) - r).floor() as i32,
            y0: (self.pa[1].min(self.pb[1]) - r).floor() as i32,
            x1: (self.pa[0].max(self.pb[0]) + r).ceil() as i32 + 1,
            y1: (self.pa[1].max(self.pb[1]) + r).ceil() as i32 + 1,
        }
    }

    /// Calls `f(x, y, t, across, bulge)` for every pixel centre of `clip` inside the capsule:
    /// `t` in [0, 1] along the axis, `across` the signed offset over the pixel radius (x, y
    /// components) and `bulge` the surface's height towards the camera over its radius.
    #[inline]
    pub fn for_each_pixel(&self, clip: &Rect, mut f: impl FnMut(i32, i32, f32, [f32; 2], f32)) {
        let area = self.bounds().intersect(clip);
        if area.is_empty() {
            return;
        }
        let (ax, ay) = (self.pa[0], self.pa[1]);
        let (dx, dy) = (self.pb[0] - ax, self.pb[1] - ay);
        let len2 = dx * dx + dy * dy;
        let inv_len2 = if len2 > 1e-12 { 1.0 / len2 } else { 0.0 };
        for y in area.y0..area.y1 {
            let py = y as f32 + 0.5 - ay;
            for x in area.x0..area.x1 {
                let px = x as f32 + 0.5 - ax;
                let t = ((px * dx + py * dy) * inv_len2).clamp(0.0, 1.0);
                let (ox, oy) = (px - t * dx, py - t * dy);
                let rp = self.rpa + t * (self.rpb - self.rpa);
                let d2 = ox * ox + oy * oy;
                if d2 < rp * rp {
                    let inv = 1.0 / rp;
                    let bulge = (1.0 - d2 * inv * inv).max(0.0).sqrt();
                    f(x, y, t, [ox * inv, oy * inv], bulge);
                }
            }
        }
    }

    /// Camera depth (mm) of the surface at axis position `t` with `bulge`.
    #[inline]
    pub fn depth(&self, t: f32, bulge: f32) -> f32 {
        self.za + t * (self.zb - self.za) - (self.ra + t * (self.rb - self.ra)) * bulge
    }

    /// The shaded colour of the surface at (`t`, `across`, `bulge`) under light `light`
    /// (camera coordinates, towards the light, unit length).
    #[inline]
    pub fn shade(&self, t: f32, across: [f32; 2], bulge: f32, light: &[f32; 3]) -> Rgb {
        let lambert = (across[0] * light[0] + across[1] * light[1] - bulge * light[2]).max(0.0);
        let k = AMBIENT + DIFFUSE * lambert;
        let m = &self.material;
        let s_mm = t * self.len_mm;
        let base = match m.pattern {
            Pattern::Plain => m.colour,
            Pattern::Stripes { period_mm, second } => {
                if ((s_mm / period_mm) as i32) % 2 == 0 {
                    m.colour
                } else {
                    second
                }
            }
            Pattern::Mottled { cell_mm, amplitude } => {
                // Along the axis and across it (spheres: both across), in millimetres.
                let r = self.ra + t * (self.rb - self.ra);
                let (u, v) = (across[0] * r, s_mm + across[1] * r);
                let n = value_noise(m.seed, (v / cell_mm) as f64, (u / cell_mm) as f64);
                let g = 1.0 + amplitude * (2.0 * n - 1.0);
                m.colour.map(|c| c * g)
            }
        };
        base.map(|c| c * k)
    }
}

/// The light in a camera's coordinates: sun from high up and one side (world direction towards
/// the sun), rotated into the camera.
pub fn light_in_camera(camera: &TsaiCamera) -> [f32; 3] {
    let sun = Vector3::new(-0.45, -0.3, 0.84).normalize();
    let l = camera.rotation() * sun;
    [l.x as f32, l.y as f32, l.z as f32]
}

/// An RGB image with depth (camera mm) and, per pixel, the id of the person drawn there
/// (0: scenery).
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
    pub depth: Vec<f32>,
    pub ids: Vec<u32>,
}

impl Canvas {
    pub fn new(width: usize, height: usize) -> Canvas {
        Canvas {
            width,
            height,
            rgb: vec![0; width * height * 3],
            depth: vec![f32::INFINITY; width * height],
            ids: vec![0; width * height],
        }
    }

    pub fn rect(&self) -> Rect {
        Rect {
            x0: 0,
            y0: 0,
            x1: self.width as i32,
            y1: self.height as i32,
        }
    }

    /// Draws `c` where it is nearer than what is already there, marking its pixels with `id`.
    pub fn draw(&mut self, c: &Projected, light: &[f32; 3], id: u32) {
        let clip = self.rect();
        let w = self.width;
        c.for_each_pixel(&clip, |x, y, t, across, bulge| {
            let i = y as usize * w + x as usize;
            let z = c.depth(t, bulge);
            if z < self.depth[i] {
                self.depth[i] = z;
                self.ids[i] = id;
                let rgb = c.shade(t, across, bulge, light);
                for (k, v) in rgb.iter().enumerate() {
                    self.rgb[3 * i + k] = (v * 255.0).clamp(0.0, 255.0) as u8;
                }
            }
        });
    }
}

/// Which pixels of a rectangle a set of capsules covers (ignoring anything in front of them):
/// the figure's full extent for its ground-truth box and visibility.
pub struct Coverage {
    rect: Rect,
    mask: Vec<bool>,
}

impl Default for Coverage {
    fn default() -> Self {
        Coverage {
            rect: Rect::EMPTY,
            mask: Vec::new(),
        }
    }
}

impl Coverage {
    /// Clears the mask to `rect` (the buffer is reused).
    pub fn reset(&mut self, rect: Rect) {
        self.rect = rect;
        self.mask.clear();
        self.mask.resize(rect.width() as usize * rect.height() as usize, false);
    }

    pub fn cover(&mut self, c: &Projected) {
        let (r, w) = (self.rect, self.rect.width() as usize);
        c.for_each_pixel(&r, |x, y, _, _, _| {
            self.mask[(y - r.y0) as usize * w + (x - r.x0) as usize] = true;
        });
    }

    /// Covered pixel count and the tight box around them (`None` if nothing is covered).
    pub fn extent(&self) -> (u32, Option<Rect>) {
        let w = self.rect.width() as usize;
        let mut n = 0;
        let mut b = Rect::EMPTY;
        for (k, &m) in self.mask.iter().enumerate() {
            if m {
                n += 1;
                let (x, y) = ((k % w) as i32 + self.rect.x0, (k / w) as i32 + self.rect.y0);
                b = b.union(&Rect {
                    x0: x,
                    y0: y,
                    x1: x + 1,
                    y1: y + 1,
                });
            }
        }
        (n, (n > 0).then_some(b))
    }
}
