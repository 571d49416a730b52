//! The ground plane seen from above: fused tracks coloured by id over the truth in grey, and
//! where the cameras stand.

use std::collections::BTreeMap;
use std::path::Path;

use crowdtrack_shared::annotations::TrackTable;
use crowdtrack_shared::geometry::GroundPoint;
use plotters::prelude::*;

use super::{drawing, id_colour};

/// What the bird's-eye plot shows.
pub struct BirdseyeInput<'a> {
    /// Ground-plane tracks (metres).
    pub tracks: &'a TrackTable,
    /// Ground truth, drawn thin and grey beneath.
    pub truth: Option<&'a TrackTable>,
    /// Each camera's name and its position on the ground.
    pub cameras: &'a [(String, GroundPoint)],
    pub title: String,
}

fn paths(table: &TrackTable) -> BTreeMap<i64, Vec<(f64, f64)>> {
    let mut out: BTreeMap<i64, Vec<(u32, f64, f64)>> = BTreeMap::new();
    for r in table.rows() {
        if let Some(g) = r.ground {
            out.entry(r.id).or_default().push((r.frame, g.x, g.y));
        }
    }
    out.into_iter()
        .map(|(id, mut v)| {
            v.sort_by_key(|p| p.0);
            (id, v.into_iter().map(|p| (p.1, p.2)).collect())
        })
        .collect()
}

/// Draws the plot into `out` (PNG) at `size` pixels.
pub fn draw_birdseye(input: &BirdseyeInput, out: &Path, size: (u32, u32)) -> anyhow::Result<()> {
    let tracks = paths(input.tracks);
    let truth = input.truth.map(paths).unwrap_or_default();
    let mut xs: Vec<f64> = Vec::new();
    let mut ys: Vec<f64> = Vec::new();
    for p in truth.values().chain(tracks.values()).flatten() {
        xs.push(p.0);
        ys.push(p.1);
    }
    let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min) - 2.0;
    let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 2.0;
    let (mut x0, mut x1, mut y0, mut y1) = if xs.is_empty() {
        (-10.0, 10.0, -10.0, 10.0)
    } else {
        (lo(&xs), hi(&xs), lo(&ys), hi(&ys))
    };
    // Equal scales on both axes: widen the narrower range.
    let plot_w = size.0 as f64 - 80.0;
    let plot_h = size.1 as f64 - 90.0;
    let (sx, sy) = ((x1 - x0) / plot_w, (y1 - y0) / plot_h);
    if sx > sy {
        let extra = (sx * plot_h - (y1 - y0)) / 2.0;
        (y0, y1) = (y0 - extra, y1 + extra);
    } else {
        let extra = (sy * plot_w - (x1 - x0)) / 2.0;
        (x0, x1) = (x0 - extra, x1 + extra);
    }
    let root = BitMapBackend::new(out, size).into_drawing_area();
    drawing("the background", root.fill(&WHITE))?;
    let mut chart = drawing(
        "the axes",
        ChartBuilder::on(&root)
            .caption(&input.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(x0..x1, y0..y1),
    )?;
    drawing(
        "the grid",
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .light_line_style(RGBColor(235, 235, 235))
            .draw(),
    )?;
    let grey = RGBColor(170, 170, 170);
    for path in truth.values() {
        drawing(
            "the truth",
            chart.draw_series(LineSeries::new(path.iter().copied(), grey.stroke_width(1))),
        )?;
    }
    for (id, path) in &tracks {
        let colour = id_colour(*id);
        drawing(
            "a track",
            chart.draw_series(LineSeries::new(path.iter().copied(), colour.stroke_width(2))),
        )?;
        if let Some(&(x, y)) = path.last() {
            drawing(
                "a track's id",
                chart.draw_series(std::iter::once(Text::new(
                    id.to_string(),
                    (x, y),
                    ("sans-serif", 12).into_font().color(&colour),
                ))),
            )?;
        }
    }
    // Cameras usually stand outside the area: each is drawn where the line from the area's
    // centre to it leaves the plot, with its distance from the centre.
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    for (name, c) in input.cameras {
        let (dx, dy) = (c.x - cx, c.y - cy);
        let reach = [
            if dx > 0.0 {
                (x1 - cx) / dx
            } else if dx < 0.0 {
                (x0 - cx) / dx
            } else {
                f64::INFINITY
            },
            if dy > 0.0 {
                (y1 - cy) / dy
            } else if dy < 0.0 {
                (y0 - cy) / dy
            } else {
                f64::INFINITY
            },
        ];
        let t = reach[0].min(reach[1]).min(1.0) * 0.97;
        let at = (cx + t * dx, cy + t * dy);
        let label = if t < 0.97 {
            format!("{name} ({:.0} m away)", dx.hypot(dy))
        } else {
            name.clone()
        };
        drawing(
            "a camera",
            chart.draw_series(std::iter::once(TriangleMarker::new(at, 8, BLACK.filled()))),
        )?;
        drawing(
            "a camera's name",
            chart.draw_series(std::iter::once(Text::new(label, at, ("sans-serif", 14).into_font()))),
        )?;
    }
    drawing(
        "the legend",
        root.draw(&Text::new(
            "grey: ground truth; colours: fused tracks (id at the end); triangles: towards the cameras",
            (60, size.1 as i32 - 18),
            ("sans-serif", 13).into_font(),
        )),
    )?;
    drawing("the plot", root.present())
}
