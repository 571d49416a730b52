//! One view's frames: the static background copied, every present person drawn with depth,
//! their full figure measured for the ground-truth box and visibility, then sensor effects
//! (blur, noise) applied. Everything a frame needs is in a reusable [`FrameScratch`].

use crowdtrack_shared::geometry::TsaiCamera;

use crate::appearance::Appearance;
use crate::background::{Surroundings, render_background};
use crate::figure::{Capsule, figure};
use crate::hash::{hash3, mix};
use crate::raster::{Canvas, Coverage, Projected, Rect, light_in_camera, project};
use crate::scene::{Area, Occluder};
use crate::trajectory::Trajectories;

/// Sensor effects applied to every frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorOptions {
    /// Standard deviation of per-pixel noise, grey levels (0: none).
    pub noise: f32,
    /// Passes of a [1 2 1] / 4 blur (0: none): real footage is never pixel-sharp.
    pub blur: u32,
}

impl Default for SensorOptions {
    fn default() -> Self {
        SensorOptions { noise: 3.0, blur: 1 }
    }
}

/// One person's ground truth in one view and frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewBox {
    pub id: i64,
    /// Tight box around every pixel of the figure, visible or not (may reach outside the image).
    pub rect: Rect,
    /// Pixels of the whole figure (inside and outside the image).
    pub figure_pixels: u32,
    /// Pixels where the figure is seen (inside the image and in front of everything else).
    pub visible_pixels: u32,
}

impl ViewBox {
    /// Visible fraction of the figure, MOT17's `visibility`.
    pub fn visibility(&self) -> f64 {
        if self.figure_pixels == 0 {
            0.0
        } else {
            self.visible_pixels as f64 / self.figure_pixels as f64
        }
    }
}

/// Buffers reused from frame to frame (one per worker thread).
#[derive(Default)]
pub struct FrameScratch {
    canvas: Option<Canvas>,
    parts: Vec<Capsule>,
    projected: Vec<Projected>,
    coverage: Coverage,
    counts: Vec<u32>,
    blur: Vec<u8>,
}

/// A view ready to render frames: its camera and pre-rendered background.
pub struct ViewRenderer {
    pub camera: TsaiCamera,
    background: Canvas,
    light: [f32; 3],
    seed: u64,
    view_index: u64,
}

impl ViewRenderer {
    pub fn new(
        camera: TsaiCamera,
        view_index: usize,
        area: &Area,
        world: &Surroundings,
        occluders: &[Occluder],
        seed: u64,
    ) -> Self {
        let background = render_background(&camera, area, world, occluders, seed);
        let light = light_in_camera(&camera);
        ViewRenderer {
            camera,
            background,
            light,
            seed,
            view_index: view_index as u64,
        }
    }

    pub fn width(&self) -> usize {
        self.background.width
    }

    pub fn height(&self) -> usize {
        self.background.height
    }

    /// Renders `frame`; returns its RGB pixels (in `scratch`) and appends the ground truth of
    /// every person whose figure reaches into the image to `boxes`.
    pub fn render<'s>(
        &self,
        frame: u32,
        trajectories: &Trajectories,
        looks: &[Appearance],
        sensor: &SensorOptions,
        scratch: &'s mut FrameScratch,
        boxes: &mut Vec<ViewBox>,
    ) -> &'s [u8] {
        let bg = &self.background;
        // One scratch serves views of different sizes (real camera networks mix them).
        if scratch
            .canvas
            .as_ref()
            .is_none_or(|c| (c.width, c.height) != (bg.width, bg.height))
        {
            scratch.canvas = Some(Canvas::new(bg.width, bg.height));
        }
        let canvas = scratch.canvas.as_mut().expect("made above");
        canvas.rgb.copy_from_slice(&bg.rgb);
        canvas.depth.copy_from_slice(&bg.depth);
        canvas.ids.fill(0);
        let image = canvas.rect();
        let first_box = boxes.len();
        // Nothing larger than this many image sizes is a person we can see sensibly.
        let limit = Rect {
            x0: -2 * image.x1,
            y0: -2 * image.y1,
            x1: 3 * image.x1,
            y1: 3 * image.y1,
        };
        for (k, pose) in trajectories.at(frame) {
            let person = &trajectories.people[k];
            scratch.parts.clear();
            figure(pose, &looks[k], &mut scratch.parts);
            scratch.projected.clear();
            let mut bounds = Rect::EMPTY;
            let mut complete = true;
            for part in &scratch.parts {
                match project(&self.camera, part) {
                    Some(p) => {
                        bounds = bounds.union(&p.bounds());
                        scratch.projected.push(p);
                    }
                    None => complete = false,
                }
            }
            if !complete || bounds.intersect(&image).is_empty() || bounds.intersect(&limit) != bounds {
                continue;
            }
            scratch.coverage.reset(bounds);
            for p in &scratch.projected {
                scratch.coverage.cover(p);
            }
            let (figure_pixels, Some(rect)) = scratch.coverage.extent() else {
                continue;
            };
            if rect.intersect(&image).is_empty() {
                continue;
            }
            let tag = (boxes.len() - first_box + 1) as u32;
            for p in &scratch.projected {
                canvas.draw(p, &self.light, tag);
            }
            boxes.push(ViewBox {
                id: person.id,
                rect,
                figure_pixels,
                visible_pixels: 0,
            });
        }
        let n = boxes.len() - first_box;
        scratch.counts.clear();
        scratch.counts.resize(n + 1, 0);
        for &id in &canvas.ids {
            scratch.counts[id as usize] += 1;
        }
        for (b, &c) in boxes[first_box..].iter_mut().zip(&scratch.counts[1..]) {
            b.visible_pixels = c;
        }
        apply_sensor(
            &mut canvas.rgb,
            &mut scratch.blur,
            bg.width,
            bg.height,
            sensor,
            hash3(self.seed, self.view_index, frame as u64),
        );
        &canvas.rgb
    }
}

impl FrameScratch {
    /// The canvas of the last rendered frame (pixels, depth and which person each pixel shows).
    pub fn canvas(&self) -> Option<&Canvas> {
        self.canvas.as_ref()
    }
}

/// Blur passes then additive uniform noise of standard deviation `noise`, deterministic in `seed`.
fn apply_sensor(rgb: &mut [u8], tmp: &mut Vec<u8>, w: usize, h: usize, sensor: &SensorOptions, seed: u64) {
    for _ in 0..sensor.blur {
        tmp.resize(rgb.len(), 0);
        // Horizontal then vertical [1 2 1] / 4, edges clamped.
        for y in 0..h {
            let row = &rgb[y * w * 3..(y + 1) * w * 3];
            let out = &mut tmp[y * w * 3..(y + 1) * w * 3];
            for x in 0..w {
                let (l, r) = (x.saturating_sub(1), (x + 1).min(w - 1));
                for k in 0..3 {
                    let v = row[3 * l + k] as u32 + 2 * row[3 * x + k] as u32 + row[3 * r + k] as u32;
                    out[3 * x + k] = ((v + 2) / 4) as u8;
                }
            }
        }
        let stride = w * 3;
        for y in 0..h {
            let (u, d) = (y.saturating_sub(1), (y + 1).min(h - 1));
            for i in 0..stride {
                let v = tmp[u * stride + i] as u32 + 2 * tmp[y * stride + i] as u32 + tmp[d * stride + i] as u32;
                rgb[y * stride + i] = ((v + 2) / 4) as u8;
            }
        }
    }
    if sensor.noise > 0.0 {
        // Uniform noise on [-a, a] has standard deviation a / sqrt(3).
        let a = sensor.noise * 3f32.sqrt();
        for (p, px) in rgb.chunks_exact_mut(3).enumerate() {
            let r = mix(seed ^ (p as u64).wrapping_mul(0x9E37_79B9));
            for (k, v) in px.iter_mut().enumerate() {
                let u = ((r >> (21 * k)) & 0x1F_FFFF) as f32 / 0x1F_FFFF as f32;
                *v = (*v as f32 + a * (2.0 * u - 1.0)).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}
