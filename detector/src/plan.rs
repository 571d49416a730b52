//! Calibration-aware detection: on a calibrated view, a standing person of a known range of
//! heights has, at each image row, a narrow range of image heights. So at each pyramid level only
//! the rows of windows whose size matches a person standing there (with feet inside the tracked
//! area) can hold a detection, and within a row only the columns whose feet are on that ground.
//! A [`DetectionPlan`] lists them once per view; the detector scores only those windows (and
//! computes only the pixels they need), with exactly the scores the full pyramid gives them.

use std::ops::Range;

use crowdtrack_shared::geometry::{GroundPoint, ImagePoint, TsaiCamera};
use nalgebra::Point3;

use crate::hog::Hog;
use crate::pyramid::{MultiScaleParams, level_scales};

/// What a plan keeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanParams {
    /// Standing heights looked for, metres.
    pub person_height_m: [f64; 2],
    /// A window is kept when the person it holds is between the shortest person's image height
    /// divided by this and the tallest's times this: HOG scores people a little off the
    /// window's scale, and the pyramid steps by `scale0`.
    pub slack: f64,
    /// The person's share of the window height (OpenCV's people model: 96 of 128 pixels) ...
    pub person_share: f64,
    /// ... and where the feet are: this share of the window height above its bottom.
    pub foot_margin: f64,
    /// Ground area `[x0, y0, x1, y1]` (metres): feet outside it are not looked for.
    pub area: Option<[f64; 4]>,
    /// Detection-image pixels per camera pixel (the detector's upscale factor).
    pub upscale: f64,
}

impl Default for PlanParams {
    fn default() -> Self {
        PlanParams {
            person_height_m: [1.5, 2.0],
            slack: 1.0,
            person_share: 0.75,
            foot_margin: 16.0 / 128.0,
            area: None,
            upscale: 1.0,
        }
    }
}

/// One pyramid level's share of a plan.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelPlan {
    /// The level's scale (detection-image pixels per level pixel).
    pub scale: f64,
    /// Window rows to score (of the level's window grid), and how many the level has.
    pub window_rows: Range<usize>,
    pub total_rows: usize,
    /// Window columns per row of the level's grid.
    pub columns: usize,
    /// The columns to score in each row of `window_rows` (possibly empty).
    pub row_columns: Vec<Range<usize>>,
    /// For each block row of [`block_rows`]`(window_rows)`, the block columns the kept windows
    /// over it cover (possibly empty): the only blocks the detector computes there.
    pub block_columns: Vec<Range<usize>>,
    /// For each row of the level's image, the columns those blocks read
    /// ([`Hog::pixels_read`]): the only pixels the level's resize makes.
    pub pixels: Vec<Range<usize>>,
}

impl LevelPlan {
    /// Whether the window at (`column`, `row`) of the level's grid is scored.
    pub fn keeps(&self, column: usize, row: usize) -> bool {
        self.window_rows.contains(&row) && self.row_columns[row - self.window_rows.start].contains(&column)
    }

    /// Windows of the level the plan scores.
    pub fn windows(&self) -> usize {
        self.row_columns.iter().map(|c| c.len()).sum()
    }
}

/// Which windows of the pyramid of one view can hold a person: per level, a band of window
/// rows. Computed once per view from its calibration, reused every frame.
#[derive(Clone, Debug, PartialEq)]
pub struct DetectionPlan {
    /// The detection image size the plan is for.
    pub width: usize,
    pub height: usize,
    /// The window stride and the model's window, block and block-stride sizes it was made
    /// for: its block columns hold only for them.
    pub win_stride: (usize, usize),
    pub geometry: [u32; 6],
    /// Every level of the full pyramid, in order (levels with nothing to score have an empty
    /// band).
    pub levels: Vec<LevelPlan>,
}

impl DetectionPlan {
    /// Changes whenever the same options plan other windows (detection caches key on it).
    pub const VERSION: u32 = 2;

    /// The plan for detection images of `width` x `height` (camera pixels times
    /// `plan.upscale`) seen by `camera`, for the pyramid `params` describes.
    pub fn new(
        hog: &Hog,
        camera: &TsaiCamera,
        width: usize,
        height: usize,
        params: &MultiScaleParams,
        plan: &PlanParams,
    ) -> DetectionPlan {
        let m = hog.model();
        let (ww, wh) = (m.win_size.0 as f64, m.win_size.1 as f64);
        let levels = level_scales(hog, width, height, params.scale0)
            .into_iter()
            .map(|scale| {
                let (columns, total_rows) = window_grid(hog, width, height, scale, params.win_stride);
                let (sx, sy) = (params.win_stride.0 as f64, params.win_stride.1 as f64);
                // Per window row, the first and last column whose window can hold a person.
                let holding: Vec<Option<(usize, usize)>> = (0..total_rows)
                    .map(|j| {
                        let top = j as f64 * sy * scale;
                        let foot_v = (top + wh * (1.0 - plan.foot_margin) * scale) / plan.upscale;
                        let person_px = wh * plan.person_share * scale / plan.upscale;
                        let holds = |c: &usize| {
                            let u = (*c as f64 * sx + ww / 2.0) * scale / plan.upscale;
                            holds_person(camera, u, foot_v, person_px, plan)
                        };
                        let first = (0..columns).find(holds)?;
                        let last = (first..columns).rev().find(holds).unwrap_or(first);
                        Some((first, last))
                    })
                    .collect();
                // One more row and column either side: feet between two rows or columns of
                // windows still have their window. A row's columns are those of its
                // neighbours too.
                let (window_rows, row_columns) = match (
                    holding.iter().position(Option::is_some),
                    holding.iter().rposition(Option::is_some),
                ) {
                    (Some(a), Some(b)) => {
                        let rows = a.saturating_sub(1)..(b + 2).min(total_rows);
                        let cols = rows
                            .clone()
                            .map(|j| {
                                let near = &holding[j.saturating_sub(1)..(j + 2).min(total_rows)];
                                let lo = near.iter().flatten().map(|h| h.0).min();
                                let hi = near.iter().flatten().map(|h| h.1).max();
                                match (lo, hi) {
                                    (Some(lo), Some(hi)) => lo.saturating_sub(1)..(hi + 2).min(columns),
                                    _ => 0..0,
                                }
                            })
                            .collect();
                        (rows, cols)
                    }
                    _ => (0..0, Vec::new()),
                };
                let block_columns = block_columns(hog, params.win_stride, &window_rows, &row_columns);
                let mut pixels = Vec::new();
                let level = (
                    (width as f64 / scale).round() as usize,
                    (height as f64 / scale).round() as usize,
                );
                let blocks = block_rows(hog, params.win_stride, &window_rows);
                hog.pixels_read(level, (0, 0), blocks, Some(&block_columns), &mut pixels);
                LevelPlan {
                    scale,
                    window_rows,
                    total_rows,
                    columns,
                    row_columns,
                    block_columns,
                    pixels,
                }
            })
            .collect();
        DetectionPlan {
            width,
            height,
            win_stride: params.win_stride,
            geometry: geometry(hog),
            levels,
        }
    }

    /// Windows the plan scores per frame.
    pub fn windows(&self) -> usize {
        self.levels.iter().map(LevelPlan::windows).sum()
    }

    /// Windows the full pyramid scores per frame.
    pub fn full_windows(&self) -> usize {
        self.levels.iter().map(|l| l.total_rows * l.columns).sum()
    }
}

/// The model sizes a plan depends on: window, block and block stride.
pub fn geometry(hog: &Hog) -> [u32; 6] {
    let m = hog.model();
    [
        m.win_size.0,
        m.win_size.1,
        m.block_size.0,
        m.block_size.1,
        m.block_stride.0,
        m.block_stride.1,
    ]
}

/// Whether a person whose feet are at pixel (`u`, `foot_v`) of `camera` and who is `person_px`
/// pixels tall in the image can be a standing person of the plan's heights inside its area.
fn holds_person(camera: &TsaiCamera, u: f64, foot_v: f64, person_px: f64, plan: &PlanParams) -> bool {
    let foot = ImagePoint::new(u, foot_v);
    if !camera.in_image(&foot) {
        return false;
    }
    let Some(g) = camera.pixel_to_world(&foot, 0.0) else {
        return false;
    };
    if plan
        .area
        .is_some_and(|a| !GroundPoint::new(g.x / 1000.0, g.y / 1000.0).within(&a))
    {
        return false;
    }
    let height_px = |h_m: f64| {
        camera
            .world_to_pixel(&Point3::new(g.x, g.y, h_m * 1000.0))
            .map(|head| foot_v - head.y)
    };
    match (height_px(plan.person_height_m[0]), height_px(plan.person_height_m[1])) {
        (Some(lo), Some(hi)) if lo > 0.0 && hi > 0.0 => {
            person_px >= lo.min(hi) / plan.slack && person_px <= lo.max(hi) * plan.slack
        }
        _ => false,
    }
}

/// (window columns, window rows) of the level at `scale`, as the detector's window grid has
/// them.
pub fn window_grid(hog: &Hog, width: usize, height: usize, scale: f64, win_stride: (usize, usize)) -> (usize, usize) {
    let m = hog.model();
    let (w, h) = (
        (width as f64 / scale).round() as usize,
        (height as f64 / scale).round() as usize,
    );
    let (bw, bh) = (m.block_size.0 as usize, m.block_size.1 as usize);
    let (bsx, bsy) = (m.block_stride.0 as usize, m.block_stride.1 as usize);
    let (ww, wh) = (m.win_size.0 as usize, m.win_size.1 as usize);
    let axis = |len: usize, block: usize, stride: usize, win: usize, step: usize| {
        if len < block || len < win {
            return 0;
        }
        let grid = (len - block) / stride + 1;
        let per_window = (win - block) / stride + 1;
        let step = (step / stride).max(1);
        if grid >= per_window {
            (grid - per_window) / step + 1
        } else {
            0
        }
    };
    (axis(w, bw, bsx, ww, win_stride.0), axis(h, bh, bsy, wh, win_stride.1))
}

/// Windows the full pyramid of a `width` x `height` image scores.
pub fn pyramid_windows(hog: &Hog, width: usize, height: usize, params: &MultiScaleParams) -> usize {
    level_scales(hog, width, height, params.scale0)
        .into_iter()
        .map(|s| {
            let (c, r) = window_grid(hog, width, height, s, params.win_stride);
            c * r
        })
        .sum()
}

/// Per block row of [`block_rows`]`(window_rows)`, the hull of the block columns covered by the
/// windows `row_columns` keeps in the window rows over it.
fn block_columns(
    hog: &Hog,
    win_stride: (usize, usize),
    window_rows: &Range<usize>,
    row_columns: &[Range<usize>],
) -> Vec<Range<usize>> {
    let m = hog.model();
    let (bsx, bsy) = (m.block_stride.0 as usize, m.block_stride.1 as usize);
    let per_window = |win: u32, block: u32, stride: usize| (win as usize - block as usize) / stride + 1;
    let (nbx, nby) = (
        per_window(m.win_size.0, m.block_size.0, bsx),
        per_window(m.win_size.1, m.block_size.1, bsy),
    );
    let (step_x, step_y) = ((win_stride.0 / bsx).max(1), (win_stride.1 / bsy).max(1));
    let blocks = block_rows(hog, win_stride, window_rows);
    let mut hull = vec![(usize::MAX, 0); blocks.len()];
    for (j, cols) in window_rows.clone().zip(row_columns) {
        if cols.is_empty() {
            continue;
        }
        let (lo, hi) = (cols.start * step_x, (cols.end - 1) * step_x + nbx);
        for h in &mut hull[j * step_y - blocks.start..][..nby] {
            *h = (h.0.min(lo), h.1.max(hi));
        }
    }
    hull.into_iter()
        .map(|(lo, hi)| if lo < hi { lo..hi } else { 0..0 })
        .collect()
}

/// The block rows the windows of `window_rows` cover.
pub fn block_rows(hog: &Hog, win_stride: (usize, usize), window_rows: &Range<usize>) -> Range<usize> {
    let m = hog.model();
    let bsy = m.block_stride.1 as usize;
    let per_window = (m.win_size.1 as usize - m.block_size.1 as usize) / bsy + 1;
    let step = (win_stride.1 / bsy).max(1);
    if window_rows.is_empty() {
        return 0..0;
    }
    window_rows.start * step..(window_rows.end - 1) * step + per_window
}
