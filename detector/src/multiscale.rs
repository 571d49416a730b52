//! Multi-scale detection as OpenCV's `HOGDescriptor::detectMultiScale`: an image pyramid with
//! scale step `scale0` (levels while the image still holds a window, at most `nlevels`), every
//! window on a `win_stride` grid scored by the linear SVM, hits above `hit_threshold` mapped back
//! to the image, and the hits grouped as `groupRectangles` does.

use std::sync::Mutex;

use rayon::prelude::*;

use crate::confidence::{ConfidenceMap, ConfidenceParams, confidence};
use crate::dense::DenseScratch;
use crate::hog::{BlockGrid, Hog, ImageView, UNSCORED};
use crate::plan::{DetectionPlan, LevelPlan, block_rows};
use crate::pyramid::cv_round;
pub use crate::pyramid::{MultiScaleParams, Nms, Overlap, level_scales};
use crate::resize::{ResizePart, ResizeTables, repeated_rows, resize_bilinear_rows};

/// A detection: box in image pixels (top-left, size) and its SVM score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
    pub score: f32,
}

/// One worker thread's buffers for a pyramid level.
#[derive(Default)]
struct LevelScratch {
    level: Vec<u8>,
    tables: ResizeTables,
    dense: DenseScratch,
    grid: BlockGrid,
    scores: Vec<f32>,
}

/// Reusable buffers of a detector (no allocation per frame once warm): one set per rayon
/// worker, and each level's hits, concatenated in level order so that the result does not
/// depend on the number of threads.
#[derive(Default)]
pub struct Workspace {
    workers: Vec<Mutex<LevelScratch>>,
    levels: Vec<Mutex<LevelOut>>,
    hits: Vec<Detection>,
    /// Levels to compute: scale, and the index of its plan level when planned.
    bands: Vec<(f64, Option<usize>)>,
    /// Per row of the frame, whether it repeats the row above (for every level's resize).
    repeated: Vec<bool>,
}

/// What one pyramid level found: its hits and, when asked for, its confidence map.
#[derive(Default)]
struct LevelOut {
    hits: Vec<Detection>,
    map: ConfidenceMap,
}

/// Detects people in `img`; grouped detections are appended to `out` (cleared first). Levels
/// run in parallel on the current rayon pool.
pub fn detect_multi_scale(
    hog: &Hog,
    img: &ImageView,
    params: &MultiScaleParams,
    ws: &mut Workspace,
    out: &mut Vec<Detection>,
) {
    detect_with_confidence(hog, img, params, None, ws, out);
}

/// [`detect_multi_scale`], and the confidence map of the frame when `map` is given (see
/// [`crate::confidence`]).
pub fn detect_with_confidence(
    hog: &Hog,
    img: &ImageView,
    params: &MultiScaleParams,
    map: Option<(&mut ConfidenceMap, ConfidenceParams)>,
    ws: &mut Workspace,
    out: &mut Vec<Detection>,
) {
    detect_planned(hog, img, params, None, map, ws, out);
}

/// [`detect_with_confidence`] scoring only the windows `plan` keeps (`None`: every window).
/// Kept windows score exactly as in the full pyramid; skipped ones give no hit and leave the
/// confidence map's cells at 0 (no evidence). The plan must be for this image's size, window
/// stride and model geometry (it panics otherwise: its block columns hold only for them).
pub fn detect_planned(
    hog: &Hog,
    img: &ImageView,
    params: &MultiScaleParams,
    plan: Option<&DetectionPlan>,
    map: Option<(&mut ConfidenceMap, ConfidenceParams)>,
    ws: &mut Workspace,
    out: &mut Vec<Detection>,
) {
    detect_upscaled(hog, img, 1, params, plan, map, ws, out);
}

/// [`detect_planned`] on `img` upscaled `upscale` times by pixel duplication (as OpenCV users
/// do with INTER_NEAREST to find small people), without making that image: every level reads
/// `img` as if it were. Boxes, the confidence map and the plan are in the upscaled image's
/// pixels, and all equal what [`detect_planned`] gives on the upscaled image.
#[allow(clippy::too_many_arguments)]
pub fn detect_upscaled(
    hog: &Hog,
    img: &ImageView,
    upscale: usize,
    params: &MultiScaleParams,
    plan: Option<&DetectionPlan>,
    mut map: Option<(&mut ConfidenceMap, ConfidenceParams)>,
    ws: &mut Workspace,
    out: &mut Vec<Detection>,
) {
    out.clear();
    ws.bands.clear();
    let k = upscale.max(1);
    let (width, height) = (img.width * k, img.height * k);
    match plan {
        Some(p) => {
            assert_eq!(
                (p.width, p.height),
                (width, height),
                "the plan is for another image size"
            );
            assert_eq!(
                (p.win_stride, p.geometry),
                (params.win_stride, crate::plan::geometry(hog)),
                "the plan is for another window stride or model geometry"
            );
            ws.bands.extend(
                p.levels
                    .iter()
                    .enumerate()
                    .filter(|(_, l)| !l.window_rows.is_empty())
                    .map(|(i, l)| (l.scale, Some(i))),
            );
        }
        None => ws.bands.extend(
            level_scales(hog, width, height, params.scale0)
                .into_iter()
                .map(|s| (s, None)),
        ),
    }
    let scales = &ws.bands;
    let workers = rayon::current_num_threads();
    while ws.workers.len() < workers {
        ws.workers.push(Mutex::default());
    }
    while ws.levels.len() < scales.len() {
        ws.levels.push(Mutex::default());
    }
    let map_params = map.as_ref().map(|(_, p)| *p);
    repeated_rows(img, &mut ws.repeated);
    let (workers, levels, repeated) = (&ws.workers, &ws.levels, ws.repeated.as_slice());
    scales
        .par_iter()
        .enumerate()
        .with_max_len(1)
        .for_each(|(l, (scale, rows))| {
            let worker = rayon::current_thread_index().unwrap_or(0) % workers.len();
            let mut scratch = workers[worker].lock().unwrap_or_else(|e| e.into_inner());
            let mut level = levels[l].lock().unwrap_or_else(|e| e.into_inner());
            let level = &mut *level;
            level.hits.clear();
            let map = map_params.map(|p| {
                level.map.reset(width, height, p.cell_px);
                (&mut level.map, p)
            });
            detect_level(
                hog,
                img,
                k,
                repeated,
                *scale,
                rows.and_then(|i| plan.map(|p| &p.levels[i])),
                params,
                map,
                &mut scratch,
                &mut level.hits,
            );
        });
    ws.hits.clear();
    if let Some((m, p)) = map.as_mut() {
        m.reset(width, height, p.cell_px);
    }
    for level in &ws.levels[..scales.len()] {
        let level = level.lock().unwrap_or_else(|e| e.into_inner());
        ws.hits.extend_from_slice(&level.hits);
        if let Some((m, _)) = map.as_mut() {
            m.max_with(&level.map);
        }
    }
    if let Some(nms) = params.nms {
        non_maximum_suppression(&ws.hits, &nms, out);
    } else if params.group_threshold == 0 {
        out.extend_from_slice(&ws.hits);
    } else {
        group_rectangles(&ws.hits, params.group_threshold, params.eps, out);
    }
}

fn overlap(a: &Detection, b: &Detection, how: Overlap) -> f64 {
    let (x0, y0) = (a.x.max(b.x), a.y.max(b.y));
    let (x1, y1) = ((a.x + a.w).min(b.x + b.w), (a.y + a.h).min(b.y + b.h));
    let inter = ((x1 - x0).max(0) as f64) * ((y1 - y0).max(0) as f64);
    let (area_a, area_b) = (a.w as f64 * a.h as f64, b.w as f64 * b.h as f64);
    let base = match how {
        Overlap::Iou => area_a + area_b - inter,
        Overlap::MinArea => area_a.min(area_b),
    };
    if base > 0.0 { inter / base } else { 0.0 }
}

/// Greedy non-maximum suppression: boxes by falling score (ties: input order), each kept
/// unless it overlaps a kept one by more than `nms.threshold`. Appends the kept boxes to `out`.
pub fn non_maximum_suppression(rects: &[Detection], nms: &Nms, out: &mut Vec<Detection>) {
    let mut order: Vec<usize> = (0..rects.len()).collect();
    order.sort_by(|&a, &b| rects[b].score.total_cmp(&rects[a].score).then(a.cmp(&b)));
    let start = out.len();
    for i in order {
        let r = rects[i];
        if out[start..]
            .iter()
            .all(|k| overlap(k, &r, nms.overlap) <= nms.threshold)
        {
            out.push(r);
        }
    }
}

/// The hits of one pyramid level (of the windows `planned` keeps, or all) of `img` upscaled `k`
/// times, in the upscaled image's coordinates.
#[allow(clippy::too_many_arguments)]
fn detect_level(
    hog: &Hog,
    img: &ImageView,
    k: usize,
    repeated: &[bool],
    scale: f64,
    planned: Option<&LevelPlan>,
    params: &MultiScaleParams,
    map: Option<(&mut ConfidenceMap, ConfidenceParams)>,
    s: &mut LevelScratch,
    hits: &mut Vec<Detection>,
) {
    let (ww, wh) = (hog.model().win_size.0 as usize, hog.model().win_size.1 as usize);
    let (w, h) = (
        cv_round((img.width * k) as f64 / scale) as usize,
        cv_round((img.height * k) as f64 / scale) as usize,
    );
    if w < ww || h < wh {
        return;
    }
    let window_rows = planned.map_or(0..usize::MAX, |l| l.window_rows.clone());
    let blocks = if window_rows.end == usize::MAX {
        0..usize::MAX
    } else {
        block_rows(hog, params.win_stride, &window_rows)
    };
    let block_columns = planned.map(|l| l.block_columns.as_slice());
    let level = if k == 1 && (w, h) == (img.width, img.height) {
        *img
    } else {
        // Only the pixels the planned blocks read.
        let pixels = planned.map(|l| l.pixels.as_slice());
        let part = ResizePart {
            rows: 0..h,
            columns: pixels,
            repeated: Some(repeated),
            upscale: k,
        };
        resize_bilinear_rows(img, w, h, part, &mut s.level, &mut s.tables);
        ImageView {
            width: w,
            height: h,
            channels: img.channels,
            data: &s.level,
        }
    };
    hog.image_block_rows(&level, (0, 0), blocks, block_columns, &mut s.dense, &mut s.grid);
    let (cols, total) = hog.window_scores_planned(
        &s.grid,
        params.win_stride,
        window_rows.clone(),
        planned.map(|l| l.row_columns.as_slice()),
        &mut s.scores,
    );
    let first = window_rows.start.min(total);
    let (sw, sh) = (cv_round(ww as f64 * scale), cv_round(wh as f64 * scale));
    if let Some((map, p)) = map {
        for (k, &score) in s.scores.iter().enumerate().filter(|(_, s)| **s != UNSCORED) {
            let (x, y) = (
                (k % cols) * params.win_stride.0,
                (first + k / cols) * params.win_stride.1,
            );
            let foot = ((x as f64 + ww as f64 / 2.0) * scale, (y + wh) as f64 * scale);
            if let Some(cell) = map.cell_of(foot.0, foot.1) {
                let c = confidence(score, params.hit_threshold, p.temperature);
                map.cells[cell] = map.cells[cell].max(c);
            }
        }
    }
    for (k, &score) in s.scores.iter().enumerate() {
        if score >= params.hit_threshold {
            let (x, y) = (
                (k % cols) * params.win_stride.0,
                (first + k / cols) * params.win_stride.1,
            );
            hits.push(Detection {
                x: cv_round(x as f64 * scale),
                y: cv_round(y as f64 * scale),
                w: sw,
                h: sh,
                score,
            });
        }
    }
}

/// OpenCV's `groupRectangles` (with weights): clusters of similar boxes (every side within
/// `eps * (min w + min h) / 2`), averaged, kept when they have more than `threshold` members,
/// minus clusters inside a stronger one; the score kept is the cluster's best.
pub fn group_rectangles(rects: &[Detection], threshold: usize, eps: f64, out: &mut Vec<Detection>) {
    let n = rects.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let similar = |a: &Detection, b: &Detection| {
        let delta = eps * (a.w.min(b.w) + a.h.min(b.h)) as f64 * 0.5;
        ((a.x - b.x).abs() as f64) <= delta
            && ((a.y - b.y).abs() as f64) <= delta
            && ((a.x + a.w - b.x - b.w).abs() as f64) <= delta
            && ((a.y + a.h - b.y - b.h).abs() as f64) <= delta
    };
    for i in 0..n {
        for j in i + 1..n {
            if similar(&rects[i], &rects[j]) {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[b] = a;
                }
            }
        }
    }
    // Clusters numbered in order of first appearance, as OpenCV's partition labels them.
    let mut label = vec![usize::MAX; n];
    let mut classes = 0;
    let mut labels = vec![0; n];
    for (i, l) in labels.iter_mut().enumerate() {
        let r = find(&mut parent, i);
        if label[r] == usize::MAX {
            label[r] = classes;
            classes += 1;
        }
        *l = label[r];
    }
    let mut sums = vec![(0i64, 0i64, 0i64, 0i64); classes];
    let mut counts = vec![0usize; classes];
    let mut best = vec![f32::NEG_INFINITY; classes];
    for (r, &c) in rects.iter().zip(&labels) {
        sums[c].0 += r.x as i64;
        sums[c].1 += r.y as i64;
        sums[c].2 += r.w as i64;
        sums[c].3 += r.h as i64;
        counts[c] += 1;
        best[c] = best[c].max(r.score);
    }
    let avg: Vec<Detection> = (0..classes)
        .map(|c| {
            let s = 1.0 / counts[c] as f64;
            let q = |v: i64| cv_round(v as f64 * s);
            Detection {
                x: q(sums[c].0),
                y: q(sums[c].1),
                w: q(sums[c].2),
                h: q(sums[c].3),
                score: best[c],
            }
        })
        .collect();
    for i in 0..classes {
        let (r1, n1) = (avg[i], counts[i]);
        if n1 <= threshold {
            continue;
        }
        let inside_stronger = (0..classes).any(|j| {
            let (r2, n2) = (avg[j], counts[j]);
            if j == i || n2 <= threshold {
                return false;
            }
            let dx = (r2.w as f64 * eps).round() as i32;
            let dy = (r2.h as f64 * eps).round() as i32;
            r1.x >= r2.x - dx
                && r1.y >= r2.y - dy
                && r1.x + r1.w <= r2.x + r2.w + dx
                && r1.y + r1.h <= r2.y + r2.h + dy
                && (n2 > n1.max(3) || n1 < 3)
        });
        if !inside_stronger {
            out.push(r1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_maximum_suppression_keeps_the_best_of_each_overlapping_set() {
        let d = |x: i32, y: i32, score: f32| Detection {
            x,
            y,
            w: 64,
            h: 128,
            score,
        };
        let hits = [d(0, 0, 1.0), d(4, 4, 2.0), d(60, 0, 0.5), d(200, 0, 0.1), d(62, 2, 0.7)];
        let iou = |threshold| Nms {
            threshold,
            overlap: Overlap::Iou,
        };
        let mut out = vec![d(999, 999, 9.0)];
        non_maximum_suppression(&hits, &iou(0.3), &mut out);
        assert_eq!(out, vec![d(999, 999, 9.0), d(4, 4, 2.0), d(62, 2, 0.7), d(200, 0, 0.1)]);
        // Only identical boxes overlap by more than 0.99.
        out.clear();
        non_maximum_suppression(&[d(0, 0, 1.0), d(0, 0, 0.5), d(1, 0, 0.2)], &iou(0.99), &mut out);
        assert_eq!(out, vec![d(0, 0, 1.0), d(1, 0, 0.2)]);
        // A box nested in a stronger one: IoU 0.25 keeps it, the smaller area's share drops it.
        let (big, small) = (
            Detection {
                x: 0,
                y: 0,
                w: 128,
                h: 256,
                score: 2.0,
            },
            d(32, 64, 1.0),
        );
        out.clear();
        non_maximum_suppression(&[big, small], &iou(0.5), &mut out);
        assert_eq!(out.len(), 2);
        out.clear();
        let min_area = Nms {
            threshold: 0.8,
            overlap: Overlap::MinArea,
        };
        non_maximum_suppression(&[big, small], &min_area, &mut out);
        assert_eq!(out, vec![big]);
    }
}
