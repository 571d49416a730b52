//! The ground plane seen from above, cropped to where the people walk: the fused tracks
//! coloured by id, the truth over them, where the scorer counted misses, false positives and
//! identity switches, where the cameras stand, and a legend explaining each with its count.

use std::path::Path;

use crowdtrack_shared::annotations::TrackTable;
use crowdtrack_shared::eval::{MotEvent, MotMetrics};
use crowdtrack_shared::geometry::GroundPoint;
use image::RgbImage;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::drawing;
use super::ground::{
    ErrorMarks, Extent, LabelRect, Paths, Point, clip_path, error_marks, paths, place_labels, plot_extent,
};
use super::style::{draw_label, id_colour, label_font, label_size};

/// What the bird's-eye plot shows.
pub struct BirdseyeInput<'a> {
    /// Ground-plane tracks (metres).
    pub tracks: &'a TrackTable,
    /// Ground truth, drawn dark over the tracks.
    pub truth: Option<&'a TrackTable>,
    /// The sequence's tracked area `[x0, y0, x1, y1]` (manifest `area`), outlined.
    pub area: Option<[f64; 4]>,
    /// The scorer's matching of `tracks` to `truth`, and its metrics: error marks and counts.
    pub scoring: Option<(&'a MotMetrics, &'a [MotEvent])>,
    /// The match gate the scoring used, metres (for the legend).
    pub gate_m: f64,
    /// Each camera's name and its position on the ground.
    pub cameras: &'a [(String, GroundPoint)],
    pub title: String,
}

const TRUTH: RGBColor = RGBColor(45, 45, 45);
const MISS: RGBColor = RGBColor(225, 0, 0);
const STAR: RGBColor = RGBColor(255, 205, 0);
const AREA: RGBColor = RGBColor(30, 80, 200);

/// Sizes in pixels for a picture `width` pixels wide: text (title, legend, id labels), a
/// track's line width and a switch star's radius. The overview's tile is drawn smaller.
fn sizes(width: u32) -> ((u32, u32, u32), i32, i32) {
    if width < 1000 {
        ((15, 12, 11), 4, 8)
    } else {
        ((19, 14, 13), 5, 10)
    }
}

/// The ground shown on `plot_px` pixels: where the people walk plus 1.5 m, at equal scales.
fn plot_range(truth: &Paths, tracks: &Paths, area: Option<Extent>, plot_px: (f64, f64)) -> Extent {
    plot_extent(truth, tracks, area, 1.5).fit_aspect(plot_px.0, plot_px.1)
}

/// Draws the plot into `out` (PNG) at `size` pixels.
pub fn draw_birdseye(input: &BirdseyeInput, out: &Path, size: (u32, u32)) -> anyhow::Result<RgbImage> {
    let img = birdseye_image(input, size)?;
    img.save(out)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", out.display()))?;
    Ok(img)
}

/// The plot as an image of `size` pixels.
pub fn birdseye_image(input: &BirdseyeInput, size: (u32, u32)) -> anyhow::Result<RgbImage> {
    let mut img = RgbImage::new(size.0, size.1);
    {
        let root = BitMapBackend::with_buffer(img.as_mut(), size).into_drawing_area();
        draw(&root, input, size)?;
        drawing("the plot", root.present())?;
    }
    Ok(img)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    input: &BirdseyeInput,
    size: (u32, u32),
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let ((title_px, legend_px, id_px), track_px, star_px) = sizes(size.0);
    drawing("the background", root.fill(&WHITE))?;
    let panel_w = (size.0 as f64 * 0.28).clamp(220.0, 330.0) as u32;
    let (left, panel) = root.split_horizontally(size.0 - panel_w);
    let plot_area = drawing(
        "the title",
        left.titled(&input.title, ("sans-serif", title_px, FontStyle::Bold)),
    )?;
    let tracks = paths(input.tracks);
    let truth = input.truth.map(paths).unwrap_or_default();
    let area = input.area.map(Extent::from_area);
    let (margin, x_lab, y_lab) = (10u32, 34u32, 44u32);
    let (pw, ph) = plot_area.dim_in_pixel();
    let (plot_w, plot_h) = ((pw - 2 * margin - y_lab) as f64, (ph - 2 * margin - x_lab) as f64);
    let e = plot_range(&truth, &tracks, area, (plot_w, plot_h));
    let mut chart = drawing(
        "the axes",
        ChartBuilder::on(&plot_area)
            .margin(margin)
            .x_label_area_size(x_lab)
            .y_label_area_size(y_lab)
            .build_cartesian_2d(e.x0..e.x1, e.y0..e.y1),
    )?;
    drawing(
        "the grid",
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(("sans-serif", legend_px))
            .bold_line_style(RGBColor(225, 225, 225))
            .light_line_style(RGBColor(243, 243, 243))
            .draw(),
    )?;
    let clipped =
        |parts: &Vec<Vec<Point>>| -> Vec<Vec<Point>> { parts.iter().flat_map(|p| clip_path(p, &e)).collect() };
    // The outline of the tracked area, else of the truth's extent.
    let outline = area.or_else(|| Extent::of(truth.values().flatten().flatten().collect::<Vec<_>>()));
    if let Some(a) = outline {
        let ring = vec![(a.x0, a.y0), (a.x1, a.y0), (a.x1, a.y1), (a.x0, a.y1), (a.x0, a.y0)];
        for part in clip_path(&ring, &e) {
            drawing(
                "the area",
                chart.draw_series(DashedLineSeries::new(part, 8, 5, AREA.stroke_width(2))),
            )?;
        }
    }
    // Tracks thick, then the truth thinner and dark on top: where a track follows a person the
    // colour shows on both sides of the dark line.
    let to_px = |p: Point| chart.backend_coord(&p);
    for (id, parts) in &tracks {
        for line in clipped(parts) {
            let line: Vec<(i32, i32)> = line.into_iter().map(to_px).collect();
            thick_line(root, &line, id_colour(*id), track_px)?;
        }
    }
    for parts in truth.values() {
        for line in clipped(parts) {
            let line: Vec<(i32, i32)> = line.into_iter().map(to_px).collect();
            drawing("the truth", root.draw(&PathElement::new(line, TRUTH.stroke_width(2))))?;
        }
    }
    let marks = match (input.scoring, input.truth) {
        (Some((_, events)), Some(t)) => error_marks(events, t, input.tracks),
        _ => ErrorMarks::default(),
    };
    for &p in marks.misses.iter().filter(|p| e.contains(**p)) {
        drawing("a miss", root.draw(&Cross::new(to_px(p), 3, MISS.stroke_width(2))))?;
    }
    for &p in marks.false_positives.iter().filter(|p| e.contains(**p)) {
        drawing(
            "a false positive",
            root.draw(&Circle::new(to_px(p), 4, BLACK.stroke_width(1))),
        )?;
    }
    for &p in marks.switches.iter().filter(|p| e.contains(**p)) {
        draw_star(root, to_px(p), star_px)?;
    }
    // Id labels at each track's start (its first point in the plot), longest tracks first;
    // a label that would cover another moves to another corner of its point, or is left out.
    let font = label_font(id_px);
    let mut starts: Vec<(i64, usize, (i32, i32))> = tracks
        .iter()
        .filter_map(|(id, parts)| {
            let first = parts.iter().flatten().copied().find(|p| e.contains(*p))?;
            Some((*id, parts.iter().map(Vec::len).sum(), to_px(first)))
        })
        .collect();
    starts.sort_by_key(|s| (std::cmp::Reverse(s.1), s.0));
    let plot_px = chart.plotting_area().get_pixel_range();
    let bounds = (plot_px.0.start, plot_px.1.start, plot_px.0.end, plot_px.1.end);
    let mut texts = Vec::new();
    let mut wanted: Vec<Vec<LabelRect>> = Vec::new();
    for (id, _, (x, y)) in &starts {
        let text = id.to_string();
        let Some((w, h)) = label_size(root, &text, &font, (3, 0)) else {
            break;
        };
        wanted.push(vec![
            (x + 4, y - h - 4, w, h),
            (x - w - 4, y - h - 4, w, h),
            (x + 4, y + 4, w, h),
            (x - w - 4, y + 4, w, h),
        ]);
        texts.push((text, *id, (*x, *y)));
    }
    for ((text, id, p), place) in texts.iter().zip(place_labels(&wanted, bounds, 2)) {
        drawing(
            "a track's start",
            root.draw(&Circle::new(*p, 3, id_colour(*id).filled())),
        )?;
        if let Some((x, y, w, h)) = place {
            draw_label(root, text, &font, id_colour(*id), (x, y), (w, h))
                .map_err(|e| anyhow::anyhow!("drawing an id: {e}"))?;
        }
    }
    draw_cameras(root, input.cameras, &e, &to_px, bounds, legend_px)?;
    let legend = Legend {
        counts: input.scoring.map(|(m, _)| m),
        gate_m: input.gate_m,
        area_from_manifest: area.is_some(),
        has_truth: input.truth.is_some(),
        px: legend_px,
    };
    legend.draw(&panel)
}

/// A polyline `px` pixels wide with round joins, drawn a segment at a time: plotters' wide
/// paths mitre their joins, which shoots spikes off a track that turns back on itself.
fn thick_line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    line: &[(i32, i32)],
    colour: RGBColor,
    px: i32,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let half = px as f64 / 2.0;
    for seg in line.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
        let len = dx.hypot(dy);
        if len < 0.5 {
            continue;
        }
        let (nx, ny) = (-dy / len * half, dx / len * half);
        let corner = |p: (i32, i32), s: f64| {
            (
                (p.0 as f64 + s * nx).round() as i32,
                (p.1 as f64 + s * ny).round() as i32,
            )
        };
        let quad = vec![corner(a, 1.0), corner(b, 1.0), corner(b, -1.0), corner(a, -1.0)];
        drawing("a track", root.draw(&Polygon::new(quad, colour.filled())))?;
    }
    for &p in line {
        drawing("a track", root.draw(&Circle::new(p, (px / 2) as u32, colour.filled())))?;
    }
    Ok(())
}

/// A five-pointed star of outer radius `r` pixels, yellow with a black edge.
fn draw_star<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, at: (i32, i32), r: i32) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let points: Vec<(i32, i32)> = (0..10)
        .map(|k| {
            let radius = if k % 2 == 0 { r as f64 } else { r as f64 * 0.42 };
            let a = std::f64::consts::PI * (k as f64 / 5.0 - 0.5);
            (
                at.0 + (radius * a.cos()).round() as i32,
                at.1 + (radius * a.sin()).round() as i32,
            )
        })
        .collect();
    drawing("a switch", root.draw(&Polygon::new(points.clone(), STAR.filled())))?;
    let mut ring = points;
    ring.push(ring[0]);
    drawing("a switch", root.draw(&PathElement::new(ring, BLACK.stroke_width(1))))
}

/// Cameras usually stand outside the plot: each is drawn where the line from the plot's
/// centre to it leaves the plot, with its distance from the centre.
fn draw_cameras<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cameras: &[(String, GroundPoint)],
    e: &Extent,
    to_px: &dyn Fn(Point) -> (i32, i32),
    bounds: (i32, i32, i32, i32),
    px: u32,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let (cx, cy) = e.centre();
    let font = ("sans-serif", px).into_font().into_text_style(root);
    for (name, c) in cameras {
        let (dx, dy) = (c.x - cx, c.y - cy);
        let reach = |d: f64, lo: f64, hi: f64, centre: f64| {
            if d > 0.0 {
                (hi - centre) / d
            } else if d < 0.0 {
                (lo - centre) / d
            } else {
                f64::INFINITY
            }
        };
        let t = reach(dx, e.x0, e.x1, cx).min(reach(dy, e.y0, e.y1, cy)).min(1.0) * 0.96;
        let at = to_px((cx + t * dx, cy + t * dy));
        let label = if t < 0.96 {
            format!("{name} ({:.0} m away)", dx.hypot(dy))
        } else {
            name.clone()
        };
        drawing("a camera", root.draw(&TriangleMarker::new(at, 8, BLACK.filled())))?;
        if let Some((w, h)) = label_size(root, &label, &font, (3, 1)) {
            // Beside the marker, towards the plot's inside.
            let x = if at.0 + 12 + w < bounds.2 {
                at.0 + 12
            } else {
                at.0 - 12 - w
            };
            let y = (at.1 - h / 2).clamp(bounds.1, bounds.3 - h);
            drawing(
                "a camera's name",
                root.draw(&Rectangle::new([(x, y), (x + w, y + h)], WHITE.mix(0.85).filled())),
            )?;
            drawing(
                "a camera's name",
                root.draw(&Text::new(label, (x + 3, y + 1), font.clone())),
            )?;
        }
    }
    Ok(())
}

/// What the legend explains.
struct Legend<'a> {
    counts: Option<&'a MotMetrics>,
    gate_m: f64,
    area_from_manifest: bool,
    has_truth: bool,
    px: u32,
}

/// A legend entry's sample drawing.
#[derive(Clone, Copy)]
enum Sample {
    Truth,
    Tracks,
    Id,
    Area,
    Miss,
    FalsePositive,
    Switch,
    Camera,
}

impl Legend<'_> {
    fn entries(&self) -> Vec<(Sample, String, String)> {
        let gate = format!("{} m", self.gate_m);
        let mut v = Vec::new();
        if self.has_truth {
            v.push((Sample::Truth, "ground truth".into(), "each person's path".into()));
        }
        v.push((Sample::Tracks, "fused tracks".into(), "coloured by id".into()));
        v.push((Sample::Id, "track id".into(), "at the track's start (dot)".into()));
        v.push(if self.area_from_manifest {
            (Sample::Area, "tracked area".into(), "as the sequence gives it".into())
        } else {
            (Sample::Area, "the truth's extent".into(), "where people walk".into())
        });
        if let Some(m) = self.counts {
            v.push((
                Sample::Miss,
                format!("misses: {}", m.num_misses),
                format!("truth, no track within {gate}"),
            ));
            v.push((
                Sample::FalsePositive,
                format!("false positives: {}", m.num_false_positives),
                format!("track, no truth within {gate}"),
            ));
            v.push((
                Sample::Switch,
                format!("identity switches: {}", m.num_switches),
                "a person's track id changed".into(),
            ));
        }
        v.push((Sample::Camera, "camera".into(), "or towards it, with distance".into()));
        v
    }

    fn draw<DB: DrawingBackend>(&self, panel: &DrawingArea<DB, Shift>) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (x0, mut y) = (8, 44);
        let px = self.px as i32;
        let bold = ("sans-serif", self.px + 1, FontStyle::Bold)
            .into_font()
            .into_text_style(panel);
        let plain = ("sans-serif", self.px).into_font().into_text_style(panel);
        let grey = ("sans-serif", self.px).into_font().color(&RGBColor(90, 90, 90));
        drawing("the legend", panel.draw(&Text::new("Legend", (x0, y), bold.clone())))?;
        y += px * 2;
        let row_h = px * 3;
        for (sample, title, detail) in self.entries() {
            let mid = (x0 + 20, y + px / 2 + 1);
            self.sample(panel, sample, mid)?;
            drawing(
                "the legend",
                panel.draw(&Text::new(title, (x0 + 46, y - 1), plain.clone())),
            )?;
            drawing(
                "the legend",
                panel.draw(&Text::new(detail, (x0 + 46, y + px + 2), grey.clone())),
            )?;
            y += row_h;
        }
        if let Some(m) = self.counts {
            y += px / 2;
            let lines = [
                "Errors as the scorer counts them:".to_string(),
                format!("CLEAR-MOT, {} m on the ground.", self.gate_m),
                format!("MOTA {:.1}%, IDF1 {:.1}%", 100.0 * m.mota, 100.0 * m.idf1),
            ];
            for l in lines {
                drawing("the legend", panel.draw(&Text::new(l, (x0, y), grey.clone())))?;
                y += px + 5;
            }
        }
        Ok(())
    }

    fn sample<DB: DrawingBackend>(
        &self,
        panel: &DrawingArea<DB, Shift>,
        s: Sample,
        (x, y): (i32, i32),
    ) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let line = |a: i32, b: i32| vec![(x - 16, y + a), (x + 16, y + b)];
        match s {
            Sample::Truth => drawing(
                "the legend",
                panel.draw(&PathElement::new(line(0, 0), TRUTH.stroke_width(2))),
            ),
            Sample::Tracks => {
                for (k, id) in [1i64, 2, 3].into_iter().enumerate() {
                    let dy = 5 * k as i32 - 5;
                    drawing(
                        "the legend",
                        panel.draw(&PathElement::new(line(dy, dy), id_colour(id).stroke_width(4))),
                    )?;
                }
                Ok(())
            }
            Sample::Id => {
                let font = label_font(self.px.saturating_sub(1).max(9));
                drawing(
                    "the legend",
                    panel.draw(&Circle::new((x - 12, y + 4), 3, id_colour(7).filled())),
                )?;
                match label_size(panel, "7", &font, (3, 0)) {
                    Some((w, h)) => draw_label(panel, "7", &font, id_colour(7), (x - 8, y - h + 1), (w, h))
                        .map_err(|e| anyhow::anyhow!("drawing the legend: {e}")),
                    None => Ok(()),
                }
            }
            Sample::Area => drawing(
                "the legend",
                panel.draw(&DashedPathElement::new(line(0, 0), 8, 5, AREA.stroke_width(2))),
            ),
            Sample::Miss => drawing("the legend", panel.draw(&Cross::new((x, y), 3, MISS.stroke_width(2)))),
            Sample::FalsePositive => drawing("the legend", panel.draw(&Circle::new((x, y), 4, BLACK.stroke_width(1)))),
            Sample::Switch => draw_star(panel, (x, y), 10),
            Sample::Camera => drawing(
                "the legend",
                panel.draw(&TriangleMarker::new((x, y), 8, BLACK.filled())),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crowdtrack_shared::annotations::TrackRow;
    use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate_events};

    fn at(frame: u32, id: i64, x: f64, y: f64) -> TrackRow {
        TrackRow::with_ground(frame, id, GroundPoint::new(x, y))
    }

    /// Two people crossing a 28 x 26 m square, tracked with a miss, a stray far track and an
    /// id switch; cameras 30-40 m away.
    fn scene() -> (TrackTable, TrackTable, Vec<(String, GroundPoint)>) {
        let truth = TrackTable::from_rows(
            (1..=20)
                .flat_map(|f| {
                    let t = f as f64 / 20.0;
                    [
                        at(f, 1, -14.0 + 28.0 * t, -13.0 + 26.0 * t),
                        at(f, 2, 14.0 - 28.0 * t, -13.0 + 26.0 * t),
                    ]
                })
                .collect(),
        );
        let tracks = truth.map_rows(|r| {
            let g = r.ground.unwrap();
            let id = if r.id == 2 && r.frame > 10 { 7 } else { r.id };
            at(r.frame, id, g.x + 0.2, g.y)
        });
        let mut rows = tracks.rows().to_vec();
        rows.retain(|r| !(r.id == 1 && r.frame == 5));
        rows.push(at(3, 9, 60.0, -40.0));
        let cameras = vec![
            ("far".to_string(), GroundPoint::new(-30.0, -35.0)),
            ("near".to_string(), GroundPoint::new(40.0, 0.0)),
        ];
        (truth, TrackTable::from_rows(rows), cameras)
    }

    #[test]
    fn the_plot_shows_where_people_walk_not_the_cameras_or_a_stray_track() {
        let (truth, tracks, _) = scene();
        let e = plot_range(&paths(&truth), &paths(&tracks), None, (800.0, 700.0));
        // The truth's extent (28 x 26 m) with its margin, at equal scales ...
        assert!(e.x0 <= -14.0 && e.x1 >= 14.0 && e.y0 <= -13.0 && e.y1 >= 13.0, "{e:?}");
        assert!(((e.x1 - e.x0) / (e.y1 - e.y0) - 800.0 / 700.0).abs() < 1e-9);
        // ... and no wider: neither the stray at (60, -40) nor cameras 30-40 m out.
        assert!(e.x1 - e.x0 < 33.0 && e.y1 - e.y0 < 30.0, "{e:?}");
        for p in [(60.0, -40.0), (-30.0, -35.0), (40.0, 0.0)] {
            assert!(!e.contains(p), "{p:?} in {e:?}");
        }
    }

    #[test]
    fn the_plot_draws_at_the_overviews_size_and_its_own() {
        let (truth, tracks, cameras) = scene();
        let (m, events) = evaluate_events(
            &truth,
            &tracks,
            &Measure::Euclidean { max_m: 1.0 },
            &EvalOptions::default(),
        )
        .unwrap();
        assert_eq!((m.num_misses, m.num_false_positives, m.num_switches), (1, 1, 1));
        let input = BirdseyeInput {
            tracks: &tracks,
            truth: Some(&truth),
            area: Some([-15.0, -14.0, 15.0, 14.0]),
            scoring: Some((&m, &events)),
            gate_m: 1.0,
            cameras: &cameras,
            title: "test".into(),
        };
        for size in [(768, 576), (1200, 900)] {
            let img = birdseye_image(&input, size).unwrap();
            assert_eq!(img.dimensions(), size);
            // The switch's star is drawn: its yellow is in the picture.
            assert!(img.pixels().any(|p| p.0 == [STAR.0, STAR.1, STAR.2]));
        }
    }
}
