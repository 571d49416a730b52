//! Multi-scale detection as OpenCV's `HOGDescriptor::detectMultiScale`: an image pyramid with
//! scale step `scale0` (levels while the image still holds a window, at most `nlevels`), every
//! window on a `win_stride` grid scored by the linear SVM, hits above `hit_threshold` mapped back
//! to the image, and the hits grouped as `groupRectangles` does.

use std::sync::Mutex;

use rayon::prelude::*;

use crate::dense::DenseScratch;
use crate::hog::{BlockGrid, Hog, ImageView};

/// A detection: box in image pixels (top-left, size) and its SVM score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    pub x: i32,
    pub y: i32,
    pub w: i32,
    pub h: i32,
    pub score: f32,
}

/// detectMultiScale's parameters, with OpenCV's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MultiScaleParams {
    pub hit_threshold: f32,
    pub win_stride: (usize, usize),
    pub scale0: f64,
    /// groupRectangles' minimum neighbours (OpenCV's `finalThreshold`, default 2); 0 keeps
    /// every hit ungrouped.
    pub group_threshold: usize,
    /// groupRectangles' eps.
    pub eps: f64,
}

impl Default for MultiScaleParams {
    fn default() -> Self {
        MultiScaleParams {
            hit_threshold: 0.0,
            win_stride: (8, 8),
            scale0: 1.05,
            group_threshold: 2,
            eps: 0.2,
        }
    }
}

/// C's `lround` as OpenCV's `cvRound` (half away from zero on these positive values).
fn cv_round(v: f64) -> i32 {
    v.round() as i32
}

/// One worker thread's buffers for a pyramid level.
#[derive(Default)]
struct LevelScratch {
    level: Vec<u8>,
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
    level_hits: Vec<Mutex<Vec<Detection>>>,
    hits: Vec<Detection>,
}

/// Bilinear resize as OpenCV's INTER_LINEAR_EXACT (what detectMultiScale uses for its
/// pyramid): pixel-centre mapping, 8-bit fixed-point weights per axis, one rounded sum.
/// (OpenCV switches to area averaging for exact 2x downscaling, which the 1.05 pyramid never does.)
pub fn resize_bilinear(src: &ImageView, dw: usize, dh: usize, out: &mut Vec<u8>) {
    let cn = src.channels;
    out.resize(dw * dh * cn, 0);
    // (first index, second index, weight of the second in 1/256).
    let table = |len: usize, dlen: usize| -> Vec<(usize, usize, u32)> {
        (0..dlen)
            .map(|d| {
                // Exact rational coordinate ((2d + 1) len - dlen) / (2 dlen).
                let num = (2 * d as i64 + 1) * len as i64 - dlen as i64;
                let den = 2 * dlen as i64;
                let i = num.div_euclid(den);
                if i < 0 {
                    return (0, 0, 0);
                }
                let i = i as usize;
                if i >= len - 1 {
                    return (len - 1, len - 1, 0);
                }
                let frac = num.rem_euclid(den) as f64 / den as f64;
                (i, i + 1, (frac * 256.0).round() as u32)
            })
            .collect()
    };
    let xs = table(src.width, dw);
    let ys = table(src.height, dh);
    let row = src.width * cn;
    for (y, &(y0, y1, wy)) in ys.iter().enumerate() {
        let (r0, r1) = (&src.data[y0 * row..][..row], &src.data[y1 * row..][..row]);
        let (cy0, cy1) = (256 - wy, wy);
        for (x, &(x0, x1, wx)) in xs.iter().enumerate() {
            let (cx0, cx1) = (256 - wx, wx);
            for c in 0..cn {
                let top = r0[x0 * cn + c] as u32 * cx0 + r0[x1 * cn + c] as u32 * cx1;
                let bottom = r1[x0 * cn + c] as u32 * cx0 + r1[x1 * cn + c] as u32 * cx1;
                out[(y * dw + x) * cn + c] = ((top * cy0 + bottom * cy1 + (1 << 15)) >> 16).min(255) as u8;
            }
        }
    }
}

/// The pyramid's scales (OpenCV's level list).
pub fn level_scales(hog: &Hog, width: usize, height: usize, scale0: f64) -> Vec<f64> {
    let (ww, wh) = (hog.model().win_size.0 as i32, hog.model().win_size.1 as i32);
    let mut scales = Vec::new();
    let mut scale = 1.0f64;
    for _ in 0..hog.model().nlevels {
        scales.push(scale);
        if cv_round(width as f64 / scale) < ww || cv_round(height as f64 / scale) < wh || scale0 <= 1.0 {
            break;
        }
        scale *= scale0;
    }
    scales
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
    out.clear();
    let scales = level_scales(hog, img.width, img.height, params.scale0);
    let workers = rayon::current_num_threads();
    while ws.workers.len() < workers {
        ws.workers.push(Mutex::default());
    }
    while ws.level_hits.len() < scales.len() {
        ws.level_hits.push(Mutex::default());
    }
    let (workers, level_hits) = (&ws.workers, &ws.level_hits);
    scales.par_iter().enumerate().for_each(|(l, &scale)| {
        let worker = rayon::current_thread_index().unwrap_or(0) % workers.len();
        let mut scratch = workers[worker].lock().unwrap_or_else(|e| e.into_inner());
        let mut hits = level_hits[l].lock().unwrap_or_else(|e| e.into_inner());
        hits.clear();
        detect_level(hog, img, scale, params, &mut scratch, &mut hits);
    });
    ws.hits.clear();
    for hits in &ws.level_hits[..scales.len()] {
        ws.hits
            .extend_from_slice(&hits.lock().unwrap_or_else(|e| e.into_inner()));
    }
    if params.group_threshold == 0 {
        out.extend_from_slice(&ws.hits);
    } else {
        group_rectangles(&ws.hits, params.group_threshold, params.eps, out);
    }
}

/// The hits of one pyramid level, in image coordinates.
fn detect_level(
    hog: &Hog,
    img: &ImageView,
    scale: f64,
    params: &MultiScaleParams,
    s: &mut LevelScratch,
    hits: &mut Vec<Detection>,
) {
    let (ww, wh) = (hog.model().win_size.0 as usize, hog.model().win_size.1 as usize);
    let (w, h) = (
        cv_round(img.width as f64 / scale) as usize,
        cv_round(img.height as f64 / scale) as usize,
    );
    if w < ww || h < wh {
        return;
    }
    let level = if (w, h) == (img.width, img.height) {
        *img
    } else {
        resize_bilinear(img, w, h, &mut s.level);
        ImageView {
            width: w,
            height: h,
            channels: img.channels,
            data: &s.level,
        }
    };
    hog.image_block_grid(&level, (0, 0), &mut s.dense, &mut s.grid);
    let (cols, _) = hog.window_scores(&s.grid, params.win_stride, &mut s.scores);
    let (sw, sh) = (cv_round(ww as f64 * scale), cv_round(wh as f64 * scale));
    for (k, &score) in s.scores.iter().enumerate() {
        if score >= params.hit_threshold {
            let (x, y) = ((k % cols) * params.win_stride.0, (k / cols) * params.win_stride.1);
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
