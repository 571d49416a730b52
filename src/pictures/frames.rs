//! A view's frames with the fused tracks drawn on them, and the overview picture.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use crowdtrack_shared::annotations::TrackTable;
use crowdtrack_shared::sequence::ViewSpec;
use image::RgbImage;
use plotters::prelude::*;
use rayon::prelude::*;

use super::{drawing, id_colour};

/// Each id's foot points (frame, pixel) in frame order.
type Trails = BTreeMap<i64, Vec<(u32, (i32, i32))>>;

/// What to draw on one view's frames.
pub struct FrameOverlay<'a> {
    pub view: &'a ViewSpec,
    /// The fused tracks' boxes in this view (MOTChallenge rows with ids).
    pub boxes: &'a TrackTable,
    pub first_frame: u32,
    pub last_frame: u32,
    /// Frames of foot positions drawn behind each box.
    pub trail: u32,
}

/// Draws every frame of the view with its boxes, ids and trails into `out_dir/<frame>.png`;
/// returns the files written, in frame order. Frames are drawn in parallel.
pub fn draw_view_frames(overlay: &FrameOverlay, out_dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    // Each id's feet by frame, for the trails.
    let mut feet = Trails::new();
    for r in overlay.boxes.rows() {
        if let Some(b) = r.bbox {
            feet.entry(r.id)
                .or_default()
                .push((r.frame, ((b.x + b.w / 2.0) as i32, (b.y + b.h) as i32)));
        }
    }
    for v in feet.values_mut() {
        v.sort_by_key(|p| p.0);
    }
    let text_ok = AtomicBool::new(true);
    let frames: Vec<u32> = (overlay.first_frame..=overlay.last_frame).collect();
    let written = frames
        .par_iter()
        .map(|&frame| {
            let src = overlay.view.frame_path(frame).with_context(|| {
                format!(
                    "view {} is a video file: pictures are drawn on frame folders only",
                    overlay.view.name
                )
            })?;
            let mut img = image::open(&src)
                .with_context(|| format!("reading {}", src.display()))?
                .to_rgb8();
            draw_frame(&mut img, frame, overlay, &feet, &text_ok)?;
            let dst = out_dir.join(format!("{frame:06}.png"));
            img.save(&dst).with_context(|| format!("writing {}", dst.display()))?;
            Ok(dst)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    if !text_ok.load(Ordering::Relaxed) {
        eprintln!("pictures: no usable font (install fonts-dejavu-core): boxes drawn without ids");
    }
    Ok(written)
}

fn draw_frame(
    img: &mut RgbImage,
    frame: u32,
    overlay: &FrameOverlay,
    feet: &Trails,
    text_ok: &AtomicBool,
) -> anyhow::Result<()> {
    let (w, h) = img.dimensions();
    let root = BitMapBackend::with_buffer(img.as_mut(), (w, h)).into_drawing_area();
    for r in overlay.boxes.frame(frame) {
        let Some(b) = r.bbox else { continue };
        let colour = id_colour(r.id);
        if let Some(trail) = feet.get(&r.id) {
            let points: Vec<(i32, i32)> = trail
                .iter()
                .filter(|(f, _)| *f + overlay.trail >= frame && *f <= frame)
                .map(|(_, p)| *p)
                .collect();
            drawing("a trail", root.draw(&PathElement::new(points, colour.stroke_width(2))))?;
        }
        let (x0, y0, x1, y1) = (b.x as i32, b.y as i32, (b.x + b.w) as i32, (b.y + b.h) as i32);
        drawing(
            "a box",
            root.draw(&Rectangle::new([(x0, y0), (x1, y1)], colour.stroke_width(2))),
        )?;
        if text_ok.load(Ordering::Relaxed) {
            let label = Text::new(
                r.id.to_string(),
                (x0, (y0 - 15).max(0)),
                ("sans-serif", 14).into_font().color(&colour),
            );
            if root.draw(&label).is_err() {
                text_ok.store(false, Ordering::Relaxed);
            }
        }
    }
    if text_ok.load(Ordering::Relaxed) {
        let caption = format!("{} frame {frame}", overlay.view.name);
        let _ = root.draw(&Text::new(
            caption,
            (8, 8),
            ("sans-serif", 18).into_font().color(&WHITE),
        ));
    }
    drawing("a frame", root.present())
}

/// One picture: `views` (one drawn frame of each view) side by side at half size above the
/// bird's-eye plot `birdseye`.
pub fn draw_overview(views: &[PathBuf], birdseye: &Path, out: &Path) -> anyhow::Result<()> {
    let mut tiles = Vec::new();
    for p in views {
        let img = image::open(p)
            .with_context(|| format!("reading {}", p.display()))?
            .to_rgb8();
        let (w, h) = img.dimensions();
        tiles.push(image::imageops::resize(
            &img,
            w / 2,
            h / 2,
            image::imageops::FilterType::Triangle,
        ));
    }
    let plot = image::open(birdseye)
        .with_context(|| format!("reading {}", birdseye.display()))?
        .to_rgb8();
    let row_w: u32 = tiles.iter().map(|t| t.width()).sum();
    let row_h = tiles.iter().map(|t| t.height()).max().unwrap_or(0);
    let width = row_w.max(plot.width());
    let mut canvas = RgbImage::from_pixel(width, row_h + plot.height(), image::Rgb([255, 255, 255]));
    let mut x = 0;
    for t in &tiles {
        image::imageops::overlay(&mut canvas, t, x as i64, 0);
        x += t.width();
    }
    image::imageops::overlay(&mut canvas, &plot, ((width - plot.width()) / 2) as i64, row_h as i64);
    canvas.save(out).with_context(|| format!("writing {}", out.display()))
}
