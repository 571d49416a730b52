//! `detector stage`: the detection stage of the pipeline, one process per view. It reads each
//! frame in place in shared memory (no copy, even with `--upscale`: the pyramid reads the frame
//! as if upscaled), runs multi-scale detection on a rayon pool, and publishes the frame's
//! detections and confidence map. A bad frame (unknown pixel format, padded rows, a payload that does not match its
//! header) is reported on stderr, counted as dropped, and answered with empty outputs so that
//! downstream stages keep in step.
//!
//! One process per view, because views are independent and arrive together: the launcher then
//! runs them concurrently, a stalled or crashed view is isolated and named, and each process's
//! timings are its view's. Each process gets `cores / views` worker threads (at least one) by
//! default, so the views share the machine instead of oversubscribing it.

use anyhow::Context;
use crowdtrack_shared::messages::{Detection as DetectionRecord, NO_PIXELS, PixelFormat, Stamps, monotonic_ns};
use crowdtrack_shared::transport::{
    ConfidenceStream, DetectionsStream, Flow, FramesStream, StageArgs, StageError, StageRuntime,
};
use detector::confidence::{ConfidenceMap, ConfidenceParams};
use detector::hog::ImageView;
use detector::multiscale::{Detection, Workspace, detect_upscaled};

use super::options::{DetectorOptions, PlanCache, PlanOptions, pool};

#[derive(Debug, clap::Args)]
pub struct StageCli {
    #[command(flatten)]
    pub stage: StageArgs,
    #[command(flatten)]
    pub detector: DetectorOptions,
    /// Score every window of the pyramid. By default the stage scores only the windows a
    /// standing person can fill (calibration-aware detection, docs/detector.md), planned from
    /// the view's calibration and the manifest's area unless --calibration / --area say
    /// otherwise.
    #[arg(long)]
    pub full_pyramid: bool,
    #[command(flatten)]
    pub plan_options: PlanOptions,
    /// Upscale each frame by this integer factor (pixel duplication) before detecting, for
    /// people smaller than the 64x128 window; outputs are in the frame's own pixels.
    #[arg(long, default_value_t = 1)]
    pub upscale: usize,
    /// Worker threads; default: cores / views (at least 1).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Image pixels per confidence-map cell.
    #[arg(long, default_value_t = 8)]
    pub cell_px: usize,
    /// Logistic temperature turning SVM scores into confidences (see detector::confidence).
    #[arg(long, default_value_t = 0.5)]
    pub temperature: f32,
    /// Reuse results of identical frames across runs: DIR/<view>/<frame>.bin, keyed by the
    /// frame's pixels and every detection setting (runs of pipeline variants on one sequence
    /// detect once).
    #[arg(long, value_name = "DIR")]
    pub cache: Option<std::path::PathBuf>,
}

/// Why a frame could not be used.
fn check_frame(width: u32, height: u32, format: u32, stride: u32, len: usize) -> Result<usize, String> {
    if format == NO_PIXELS {
        return Err("no pixels (the launcher could not decode this frame)".into());
    }
    let Some(format) = PixelFormat::from_u32(format) else {
        return Err(format!("unknown pixel format {format}"));
    };
    let channels = format.bytes_per_pixel();
    if width == 0 || height == 0 {
        return Err(format!("empty {width}x{height} frame"));
    }
    if stride as usize != width as usize * channels {
        return Err(format!(
            "rows of {stride} bytes for {width} pixels of {channels} bytes (padded rows are not supported)"
        ));
    }
    let expected = stride as usize * height as usize;
    if len != expected {
        return Err(format!(
            "{len} bytes for a {width}x{height} frame of {expected} bytes (truncated or wrong size)"
        ));
    }
    Ok(channels)
}

pub fn run(cli: StageCli) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=8).contains(&cli.upscale),
        "--upscale {}: must be 1 to 8",
        cli.upscale
    );
    let hog = cli.detector.hog()?;
    let params = cli.detector.params();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = cli
        .threads
        .unwrap_or_else(|| (cores / cli.stage.views.len().max(1)).max(1));
    let pool = pool(threads)?;
    let map_params = ConfidenceParams {
        cell_px: cli.cell_px.max(1) * cli.upscale,
        temperature: cli.temperature,
    };
    let rt = StageRuntime::connect(&cli.stage)?;
    let view = rt.view()?;
    let mut plan_options = cli.plan_options.clone();
    if cli.full_pyramid {
        plan_options.calibration = None;
    } else if let Some(path) = &cli.stage.manifest {
        let manifest = crowdtrack_shared::sequence::SequenceManifest::load(path)
            .with_context(|| format!("reading {}", path.display()))?;
        let spec = manifest
            .views
            .get(view as usize)
            .with_context(|| format!("{}: no view {view}", path.display()))?;
        plan_options.calibration.get_or_insert_with(|| spec.calibration.clone());
        if plan_options.area.is_none() {
            plan_options.area = manifest.area.map(|a| a.to_vec());
        }
    }
    let mut plans = PlanCache::default();
    let frames = rt.inbox::<FramesStream>(Some(view))?;
    let detections = rt.outbox::<DetectionsStream>(Some(view), 64)?;
    let confidence = rt.outbox::<ConfidenceStream>(Some(view), 96 * 72)?;
    let (mut ws, mut found, mut map) = (Workspace::default(), Vec::<Detection>::new(), ConfidenceMap::default());
    let (mut handled, mut bad, mut cached) = (0u64, 0u64, 0u64);
    let cache = match &cli.cache {
        Some(dir) => {
            let name = cli
                .stage
                .views
                .get(view as usize)
                .with_context(|| format!("view index {view} is not in --views"))?;
            // Every setting, and the model's own bytes (a retrained model at the same path).
            let model_bytes = cli.detector.model_bytes()?;
            let settings = format!(
                "{:?} {:?} upscale {} cells {} temperature {} model {}",
                params,
                cli.detector,
                cli.upscale,
                cli.cell_px,
                cli.temperature,
                super::cache::digest(&model_bytes)
            );
            let settings = if plan_options.calibration.is_some() {
                format!(
                    "{settings} plan v{} {plan_options:?}",
                    detector::plan::DetectionPlan::VERSION
                )
            } else {
                settings
            };
            Some(super::cache::DetectionCache::open(dir, name, &settings)?)
        }
        None => None,
    };
    rt.ready()?;
    let outcome = rt.run(&[frames.listener()], |_| {
        while let Some(msg) = frames.receive()? {
            let h = *msg.header();
            let frame = h.stream.frame;
            if msg.is_end() {
                detections.send_end(frame)?;
                confidence.send_end(frame)?;
                return Ok(Flow::Finish);
            }
            let start = monotonic_ns();
            rt.arrived(Some(view), &msg)?;
            let pixels = msg.records();
            match check_frame(h.width, h.height, h.pixel_format, h.stride, pixels.len()) {
                Ok(channels) => {
                    let (w, hh) = (h.width as usize, h.height as usize);
                    // Read in place, as if upscaled (the larger image is never made).
                    let img = ImageView {
                        width: w,
                        height: hh,
                        channels,
                        data: pixels,
                    };
                    let (upscale, k) = (cli.upscale, cli.upscale as f32);
                    let key = super::cache::FramePixels {
                        pixels,
                        width: h.width,
                        height: h.height,
                    };
                    // An entry found at another scale is stale (grey frames were once detected at 1x
                    // whatever --upscale said): detected again.
                    match cache
                        .as_ref()
                        .and_then(|c| c.load(frame, key))
                        .filter(|hit| hit.scale == k)
                    {
                        Some(hit) => {
                            hit.restore(&mut found, &mut map);
                            cached += 1;
                        }
                        None => {
                            let (planned, fresh) = plans
                                .for_size(&plan_options, &hog, &params, (w * upscale, hh * upscale), upscale)
                                .map_err(|e| StageError::stage(format!("{e:#}")))?;
                            if let (Some(p), true) = (planned, fresh) {
                                eprintln!(
                                    "{}: the plan scores {} of {} windows per frame",
                                    cli.stage.stage_name,
                                    p.windows(),
                                    p.full_windows()
                                );
                            }
                            pool.install(|| {
                                detect_upscaled(
                                    &hog,
                                    &img,
                                    upscale,
                                    &params,
                                    planned,
                                    Some((&mut map, map_params)),
                                    &mut ws,
                                    &mut found,
                                )
                            });
                            if let Some(c) = &cache {
                                c.store(frame, key, k, &found, &map);
                            }
                        }
                    }
                    send(
                        &detections,
                        &confidence,
                        frame,
                        &found,
                        &map,
                        k,
                        Stamps::work_done(h.stream.stamps.source_ns, msg.received_ns, start),
                    )?;
                }
                Err(why) => {
                    bad += 1;
                    eprintln!(
                        "{}: frame {frame}: {why}; skipped ({bad} bad so far)",
                        cli.stage.stage_name
                    );
                    map.reset(0, 0, 1);
                    send(
                        &detections,
                        &confidence,
                        frame,
                        &[],
                        &map,
                        1.0,
                        Stamps::work_done(h.stream.stamps.source_ns, msg.received_ns, start),
                    )?;
                }
            }
            rt.work(frame, start, monotonic_ns())?;
            handled += 1;
        }
        Ok(Flow::Continue)
    });
    if bad > 0 {
        eprintln!("{}: {bad} bad frame(s) skipped", cli.stage.stage_name);
    }
    if cache.is_some() {
        eprintln!(
            "{}: {cached} of {handled} frames' detections from the cache",
            cli.stage.stage_name
        );
    }
    // A malformed frame arrives without pixels, so `bad` counts it already.
    rt.conclude(outcome, handled, frames.lost() - frames.malformed() + bad)
        .context("detector stage")?;
    Ok(())
}

/// Publishes one frame's detections (in the frame's pixels: image boxes divided by `k`) and map.
fn send(
    detections: &crowdtrack_shared::transport::Outbox<DetectionsStream>,
    confidence: &crowdtrack_shared::transport::Outbox<ConfidenceStream>,
    frame: u32,
    found: &[Detection],
    map: &ConfidenceMap,
    k: f32,
    stamps: Stamps,
) -> Result<(), crowdtrack_shared::transport::StageError> {
    detections.send(frame, found.len(), stamps, |_, out| {
        for (r, d) in out.iter_mut().zip(found) {
            *r = DetectionRecord {
                x: d.x as f32 / k,
                y: d.y as f32 / k,
                w: d.w as f32 / k,
                h: d.h as f32 / k,
                score: d.score,
                id: -1,
            };
        }
    })?;
    confidence.send(frame, map.cells.len(), stamps, |hdr, cells| {
        hdr.width = map.width as u32;
        hdr.height = map.height as u32;
        hdr.cell_px = map.cell_px as f32 / k;
        cells.copy_from_slice(&map.cells);
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::check_frame;

    #[test]
    fn bad_frames_are_named_not_fatal() {
        assert_eq!(check_frame(768, 576, 1, 768 * 3, 768 * 576 * 3), Ok(3));
        assert_eq!(check_frame(768, 576, 2, 768, 768 * 576), Ok(1));
        let truncated = check_frame(768, 576, 1, 768 * 3, 1000).unwrap_err();
        assert!(
            truncated.contains("1000 bytes") && truncated.contains("truncated"),
            "{truncated}"
        );
        assert!(
            check_frame(768, 576, 9, 768 * 3, 768 * 576 * 3)
                .unwrap_err()
                .contains("pixel format 9")
        );
        assert!(
            check_frame(768, 576, 1, 800 * 3, 800 * 576 * 3)
                .unwrap_err()
                .contains("padded rows")
        );
        assert!(check_frame(0, 576, 1, 0, 0).unwrap_err().contains("empty"));
        assert!(check_frame(0, 0, 0, 0, 0).unwrap_err().contains("could not decode"));
    }
}
