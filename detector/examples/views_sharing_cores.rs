//! How should the detectors of several views share the cores: one process with one rayon pool
//! over every view and pyramid level, or a detector per view with `cores / views` threads (at
//! least 1), as the pipeline runs them (a process per view)? Both detect the same frames of a
//! sequence (2x, the calibration-aware plan of each view, NMS 0.8 min-area, as
//! pipelines/multiview.toml), in alternating rounds; prints view-frames per second of each.
//!
//!   cargo run --release -p detector --example views_sharing_cores -- SEQUENCE.toml [FRAMES] [ROUNDS]

use std::time::Instant;

use anyhow::Context;
use crowdtrack_shared::data_paths::data_file;
use crowdtrack_shared::geometry::TsaiCamera;
use crowdtrack_shared::sequence::SequenceManifest;
use detector::hog::{Hog, ImageView};
use detector::model::HogModel;
use detector::multiscale::{MultiScaleParams, Nms, Overlap, Workspace, detect_planned};
use detector::plan::{DetectionPlan, PlanParams};
use rayon::prelude::*;

const UPSCALE: usize = 2;

/// One view: its frames upscaled by pixel duplication, and its plan.
struct View {
    frames: Vec<Vec<u8>>,
    size: (usize, usize),
    plan: DetectionPlan,
}

fn upscaled(path: &std::path::Path) -> anyhow::Result<(Vec<u8>, (usize, usize))> {
    let img = image::open(path).with_context(|| path.display().to_string())?.to_rgb8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let (uw, uh) = (w * UPSCALE, h * UPSCALE);
    let mut up = vec![0u8; uw * uh * 3];
    for (y, row) in up.chunks_exact_mut(uw * 3).enumerate() {
        let src = &img.as_raw()[(y / UPSCALE) * w * 3..][..w * 3];
        for (x, px) in row.chunks_exact_mut(3).enumerate() {
            px.copy_from_slice(&src[(x / UPSCALE) * 3..][..3]);
        }
    }
    Ok((up, (uw, uh)))
}

/// Frame `f` of view `v` as the detector reads it.
fn image(v: &View, f: usize) -> ImageView<'_> {
    ImageView {
        width: v.size.0,
        height: v.size.1,
        channels: 3,
        data: &v.frames[f],
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let manifest_path = args
        .get(1)
        .context("usage: views_sharing_cores SEQUENCE.toml [FRAMES] [ROUNDS]")?;
    let count: usize = args.get(2).map_or(Ok(20), |s| s.parse())?;
    let rounds: usize = args.get(3).map_or(Ok(3), |s| s.parse())?;
    let manifest = SequenceManifest::load(manifest_path)?;
    let hog = Hog::new(HogModel::load(data_file("opencv/hog_default_people.yml").unwrap())?);
    let params = MultiScaleParams {
        nms: Some(Nms {
            threshold: 0.8,
            overlap: Overlap::MinArea,
        }),
        ..MultiScaleParams::default()
    };
    let numbers: Vec<u32> = manifest.frame_numbers().collect();
    let step = (numbers.len() / count.max(1)).max(1);
    let views = manifest
        .views
        .iter()
        .map(|v| {
            let camera = TsaiCamera::from_xml_file(&v.calibration)?;
            let mut frames = Vec::new();
            let mut size = (0, 0);
            for &n in numbers.iter().step_by(step).take(count) {
                let path = v
                    .frame_path(n)
                    .ok_or_else(|| anyhow::anyhow!("this example reads frame folders, not videos"))?;
                let (px, s) = upscaled(&path)?;
                frames.push(px);
                size = s;
            }
            let plan_params = PlanParams {
                upscale: UPSCALE as f64,
                area: manifest.area,
                ..PlanParams::default()
            };
            let plan = DetectionPlan::new(&hog, &camera, size.0, size.1, &params, &plan_params);
            Ok(View { frames, size, plan })
        })
        .collect::<anyhow::Result<Vec<View>>>()?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let per_view = (cores / views.len().max(1)).max(1);
    let frames = views.iter().map(|v| v.frames.len()).min().unwrap_or(0);
    let view_frames = (frames * views.len()) as f64;
    println!(
        "{} views x {frames} frames, {cores} cores: one pool of {cores} threads, or {per_view} thread(s) per view",
        views.len()
    );
    for round in 1..=rounds {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(cores).build()?;
        let mut work: Vec<(Workspace, Vec<_>)> = views.iter().map(|_| Default::default()).collect();
        let start = Instant::now();
        for f in 0..frames {
            pool.install(|| {
                work.par_iter_mut().zip(&views).for_each(|((ws, out), v)| {
                    detect_planned(&hog, &image(v, f), &params, Some(&v.plan), None, ws, out)
                })
            });
        }
        let one_pool = view_frames / start.elapsed().as_secs_f64();
        let start = Instant::now();
        std::thread::scope(|scope| {
            for v in &views {
                let (hog, params) = (&hog, &params);
                scope.spawn(move || {
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(per_view)
                        .build()
                        .expect("a thread pool");
                    let (mut ws, mut out) = (Workspace::default(), Vec::new());
                    for f in 0..frames {
                        pool.install(|| {
                            detect_planned(hog, &image(v, f), params, Some(&v.plan), None, &mut ws, &mut out)
                        });
                    }
                });
            }
        });
        let per_view_pools = view_frames / start.elapsed().as_secs_f64();
        println!("round {round}: one pool {one_pool:.2} view-frames/s, a pool per view {per_view_pools:.2}");
    }
    Ok(())
}
