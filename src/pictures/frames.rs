//! A view's frames with the fused tracks drawn on them (into a video, PNG files, or both), and
//! the overview picture.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::sync_channel;

use anyhow::Context;
use crowdtrack_shared::annotations::{TrackRow, TrackTable};
use crowdtrack_shared::sequence::ViewSpec;
use image::RgbImage;
use plotters::prelude::*;
use rayon::prelude::*;

use super::drawing;
use super::ground::place_labels;
use super::style::{draw_label, id_colour, label_font, label_place, label_size};
use super::video::{Encoder, VideoWriter};

/// Each id's foot points (frame, pixel) in frame order.
type Trails = BTreeMap<i64, Vec<(u32, (i32, i32))>>;

/// Pixel size of the id labels on frames: legible on 768x576 frames in a crowd.
const ID_PX: u32 = 17;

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

/// An MP4 to write a view's drawn frames into.
pub struct VideoTarget<'a> {
    pub path: &'a Path,
    pub encoder: Encoder,
    pub fps: f64,
}

/// Where a view's drawn frames go: any of a video, a folder of PNGs, and one frame kept in
/// memory (for the overview). With neither a video nor a folder only that frame is drawn.
pub struct FrameOutputs<'a> {
    pub video: Option<VideoTarget<'a>>,
    /// `<frame>.png` files, as `000012.png`.
    pub png_dir: Option<&'a Path>,
    pub keep: Option<u32>,
}

/// What [`draw_view`] wrote.
pub struct ViewDrawn {
    /// Frames drawn.
    pub frames: usize,
    /// The video's size in bytes, when one was written.
    pub video_bytes: Option<u64>,
    /// PNG files written and their total bytes.
    pub pngs: usize,
    pub png_bytes: u64,
    /// The frame asked for with `keep`, drawn.
    pub kept: Option<RgbImage>,
}

/// Draws the view's frames with boxes, ids and trails into `outputs`. Frames are drawn in
/// parallel a chunk at a time and reach the video in frame order, while the next chunk is
/// drawn; at most two chunks are in memory.
pub fn draw_view(overlay: &FrameOverlay, outputs: &FrameOutputs) -> anyhow::Result<ViewDrawn> {
    if let Some(dir) = outputs.png_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let feet = trails(overlay.boxes);
    let text_ok = AtomicBool::new(true);
    let frames: Vec<u32> = if outputs.video.is_none() && outputs.png_dir.is_none() {
        outputs.keep.into_iter().collect()
    } else {
        (overlay.first_frame..=overlay.last_frame).collect()
    };
    let chunk = (rayon::current_num_threads() * 2).clamp(4, 32);
    let (tx, rx) = sync_channel::<RgbImage>(chunk);
    let mut drawn = ViewDrawn {
        frames: 0,
        video_bytes: None,
        pngs: 0,
        png_bytes: 0,
        kept: None,
    };
    let (drawing_result, video_result) = std::thread::scope(|s| {
        let writer = outputs.video.as_ref().map(|v| {
            s.spawn(move || -> anyhow::Result<u64> {
                let mut w: Option<VideoWriter> = None;
                for frame in rx {
                    let writer = match &mut w {
                        Some(w) => w,
                        None => w.insert(VideoWriter::create(v.path, frame.dimensions(), v.fps, v.encoder)?),
                    };
                    writer.write(&frame)?;
                }
                match w {
                    Some(w) => w.finish(),
                    None => anyhow::bail!("writing {}: no frame to write", v.path.display()),
                }
            })
        });
        let mut tx = writer.is_some().then_some(tx);
        let result = (|| -> anyhow::Result<()> {
            for part in frames.chunks(chunk) {
                let images = part
                    .par_iter()
                    .map(|&frame| {
                        let img = draw_frame_file(overlay, frame, &feet, &text_ok)?;
                        let bytes = match outputs.png_dir {
                            Some(dir) => save_png(&img, &dir.join(format!("{frame:06}.png")))?,
                            None => 0,
                        };
                        Ok((frame, img, bytes))
                    })
                    .collect::<anyhow::Result<Vec<_>>>()?;
                for (frame, img, bytes) in images {
                    drawn.frames += 1;
                    if outputs.png_dir.is_some() {
                        drawn.pngs += 1;
                        drawn.png_bytes += bytes;
                    }
                    if outputs.keep == Some(frame) {
                        drawn.kept = Some(img.clone());
                    }
                    if let Some(t) = &tx
                        && t.send(img).is_err()
                    {
                        // The writer stopped: its error says why.
                        tx = None;
                        return Ok(());
                    }
                }
            }
            Ok(())
        })();
        drop(tx);
        let video = writer.map(|w| w.join().expect("the video writer panicked"));
        (result, video)
    });
    drawing_result?;
    if let Some(v) = video_result {
        drawn.video_bytes = Some(v?);
    }
    if !text_ok.load(Ordering::Relaxed) {
        eprintln!("pictures: no usable font (install fonts-dejavu-core): boxes drawn without ids");
    }
    Ok(drawn)
}

fn save_png(img: &RgbImage, path: &Path) -> anyhow::Result<u64> {
    img.save(path).with_context(|| format!("writing {}", path.display()))?;
    Ok(std::fs::metadata(path).map(|m| m.len()).unwrap_or(0))
}

/// Each id's feet by frame, for the trails.
fn trails(boxes: &TrackTable) -> Trails {
    let mut feet = Trails::new();
    for r in boxes.rows() {
        if let Some(b) = r.bbox {
            feet.entry(r.id)
                .or_default()
                .push((r.frame, ((b.x + b.w / 2.0) as i32, (b.y + b.h) as i32)));
        }
    }
    for v in feet.values_mut() {
        v.sort_by_key(|p| p.0);
    }
    feet
}

/// Frame `frame` of the view, read and drawn on.
fn draw_frame_file(
    overlay: &FrameOverlay,
    frame: u32,
    feet: &Trails,
    text_ok: &AtomicBool,
) -> anyhow::Result<RgbImage> {
    let src = overlay.view.frame_path(frame).with_context(|| {
        format!(
            "view {} is a video file: pictures are drawn on frame folders only",
            overlay.view.name
        )
    })?;
    let mut img = image::open(&src)
        .with_context(|| format!("reading {}", src.display()))?
        .to_rgb8();
    draw_frame(&mut img, frame, overlay, feet, text_ok)?;
    Ok(img)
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
    let rows = overlay.boxes.frame(frame);
    // Trails and boxes first, then every label on top, so no box line crosses an id.
    for r in rows {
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
        // A dark line outside the coloured one keeps pale boxes visible on pale pavement.
        drawing(
            "a box",
            root.draw(&Rectangle::new(
                [(x0 - 2, y0 - 2), (x1 + 2, y1 + 2)],
                BLACK.mix(0.6).stroke_width(1),
            )),
        )?;
        drawing(
            "a box",
            root.draw(&Rectangle::new([(x0, y0), (x1, y1)], colour.stroke_width(3))),
        )?;
    }
    if !text_ok.load(Ordering::Relaxed) {
        return drawing("a frame", root.present());
    }
    let font = label_font(ID_PX);
    let bounds = (0, 0, w as i32, h as i32);
    // People nearer the camera (lower box bottoms) choose first; a label that would cover
    // another tries the box's other top corner, then just inside its top, then below it, and
    // where none is free it takes its first place anyway: every box keeps its id.
    let mut order: Vec<&TrackRow> = rows.iter().filter(|r| r.bbox.is_some()).collect();
    order.sort_by(|a, b| {
        let bottom = |r: &TrackRow| r.bbox.map_or(0.0, |b| b.y + b.h);
        bottom(b).total_cmp(&bottom(a)).then(a.id.cmp(&b.id))
    });
    let mut texts = Vec::new();
    let mut wanted = Vec::new();
    for r in &order {
        let b = r.bbox.expect("filtered");
        let text = r.id.to_string();
        let Some(size) = label_size(&root, &text, &font, (4, 1)) else {
            text_ok.store(false, Ordering::Relaxed);
            return drawing("a frame", root.present());
        };
        let (x0, y0, x1, y1) = (
            b.x as i32 - 2,
            b.y as i32 - 1,
            (b.x + b.w) as i32 + 2,
            (b.y + b.h) as i32,
        );
        let rect = |(x, y): (i32, i32)| (x, y, size.0, size.1);
        wanted.push(vec![
            rect(label_place((x0, y0), size, bounds)),
            rect(label_place((x1 - size.0, y0), size, bounds)),
            rect(label_place((x0, y0 + size.1 + 3), size, bounds)),
            rect(label_place((x0, y1 + size.1 + 2), size, bounds)),
        ]);
        texts.push((text, r.id));
    }
    let placed = place_labels(&wanted, bounds, 1);
    // Drawn back to front, so a label that had to overlap lies under the nearer person's.
    for (((text, id), place), choices) in texts.iter().zip(&placed).zip(&wanted).rev() {
        let (x, y, lw, lh) = place.unwrap_or(choices[0]);
        if draw_label(&root, text, &font, id_colour(*id), (x, y), (lw, lh)).is_err() {
            text_ok.store(false, Ordering::Relaxed);
            break;
        }
    }
    let caption = format!("{}  frame {frame}", overlay.view.name);
    let caption_font = label_font(16);
    if let Some(size) = label_size(&root, &caption, &caption_font, (6, 3)) {
        let _ = draw_label(&root, &caption, &caption_font, RGBColor(25, 25, 25), (6, 6), size);
    }
    drawing("a frame", root.present())
}

/// The overview layout: `tiles` pictures in a grid of `columns`, `gap` pixels apart, each in
/// a cell the size of the largest.
fn grid(tiles: &[&RgbImage], columns: usize, gap: u32) -> RgbImage {
    let cell_w = tiles.iter().map(|t| t.width()).max().unwrap_or(0);
    let cell_h = tiles.iter().map(|t| t.height()).max().unwrap_or(0);
    let rows = tiles.len().div_ceil(columns.max(1));
    let width = columns as u32 * cell_w + (columns as u32).saturating_sub(1) * gap;
    let height = rows as u32 * cell_h + (rows as u32).saturating_sub(1) * gap;
    let mut canvas = RgbImage::from_pixel(width, height, image::Rgb([255, 255, 255]));
    for (i, t) in tiles.iter().enumerate() {
        let (c, r) = ((i % columns) as u32, (i / columns) as u32);
        image::imageops::overlay(
            &mut canvas,
            *t,
            (c * (cell_w + gap)) as i64,
            (r * (cell_h + gap)) as i64,
        );
    }
    canvas
}

/// Columns of the overview for `tiles` pictures: as square a grid as fits them (2 x 2 for
/// three views and the plot).
pub fn overview_columns(tiles: usize) -> usize {
    (1..=tiles.max(1)).find(|c| c * c >= tiles).unwrap_or(1)
}

/// One picture: `views` (one drawn frame of each view) at full size and the bird's-eye plot
/// `birdseye` as the last tile, in a near-square grid; written to `out` (PNG).
pub fn draw_overview(views: &[RgbImage], birdseye: &RgbImage, out: &Path) -> anyhow::Result<u64> {
    let mut tiles: Vec<&RgbImage> = views.iter().collect();
    tiles.push(birdseye);
    let canvas = grid(&tiles, overview_columns(tiles.len()), 6);
    save_png(&canvas, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_overview_is_a_near_square_grid_of_full_size_tiles() {
        assert_eq!(
            (overview_columns(4), overview_columns(2), overview_columns(5)),
            (2, 2, 3)
        );
        let view = RgbImage::from_pixel(768, 576, image::Rgb([9, 9, 9]));
        let plot = RgbImage::from_pixel(768, 576, image::Rgb([200, 0, 0]));
        let canvas = grid(&[&view, &view, &view, &plot], 2, 6);
        assert_eq!(canvas.dimensions(), (1542, 1158));
        // The views are not shrunk: the second view's pixels fill its whole cell.
        assert_eq!(canvas.get_pixel(774, 0).0, [9, 9, 9]);
        assert_eq!(canvas.get_pixel(1541, 575).0, [9, 9, 9]);
        assert_eq!(canvas.get_pixel(770, 0).0, [255, 255, 255]);
        assert_eq!(canvas.get_pixel(1541, 1157).0, [200, 0, 0]);
    }
}
