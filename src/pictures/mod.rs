//! Pictures of a run a person would rather look at than read: every view's frames with the
//! fused tracks drawn (box, id, trail), a bird's-eye plot of the ground tracks beside the
//! truth, an overview of both, and the ablation's chart.

mod birdseye;
mod chart;
mod frames;

pub use birdseye::{BirdseyeInput, draw_birdseye};
pub use chart::{ChartSeries, draw_ablation_chart};
pub use frames::{FrameOverlay, draw_overview, draw_view_frames};

use plotters::style::RGBColor;

/// A colour per track id: hues spread by the golden angle, so neighbouring ids differ.
pub fn id_colour(id: i64) -> RGBColor {
    let h = (id as f64 * 137.508).rem_euclid(360.0) / 60.0;
    let (s, v) = (0.85, 0.95);
    let c = v * s;
    let x = c * (1.0 - (h % 2.0 - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let to = |u: f64| ((u + m) * 255.0).round() as u8;
    RGBColor(to(r), to(g), to(b))
}

/// Plotters' errors as anyhow errors naming what was drawn.
fn drawing<T, E: std::fmt::Debug>(what: &str, r: Result<T, E>) -> anyhow::Result<T> {
    r.map_err(|e| anyhow::anyhow!("drawing {what}: {e:?}"))
}
