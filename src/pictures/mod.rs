//! Pictures of a run a person would rather look at than read: every view's frames with the
//! fused tracks drawn (box, id label, trail) as a video per view or PNG files, a bird's-eye
//! plot of the ground tracks against the truth with the scorer's errors marked, an overview
//! of both, and the ablation's chart.

mod birdseye;
mod chart;
mod frames;
mod ground;
mod style;
mod video;

pub use birdseye::{BirdseyeInput, birdseye_image, draw_birdseye};
pub use chart::{ChartSeries, RateSeries, draw_ablation_chart, draw_frame_rate_chart};
pub use frames::{FrameOutputs, FrameOverlay, VideoTarget, draw_overview, draw_view};
pub use video::find_encoder;

/// Plotters' errors as anyhow errors naming what was drawn.
fn drawing<T, E: std::fmt::Debug>(what: &str, r: Result<T, E>) -> anyhow::Result<T> {
    r.map_err(|e| anyhow::anyhow!("drawing {what}: {e:?}"))
}
