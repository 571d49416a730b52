//! `crowdtrack stage replay-detector`: the detector role from recorded boxes.

use std::path::PathBuf;

use anyhow::Context;
use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::messages::{Detection, Stamps, monotonic_ns};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{
    ConfidenceStream, DetectionsStream, Flow, FramesStream, StageArgs, StageError, StageRuntime,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub stage: StageArgs,
    /// Boxes to replay (MOTChallenge CSV or PETS XML); default: the view's annotations.
    #[arg(long)]
    pub detections: Option<PathBuf>,
    /// Image pixels per confidence-map cell.
    #[arg(long, default_value_t = 8)]
    pub cell_px: u32,
    /// Fault injection for tests: SIGKILL this process after handling N frames.
    #[arg(long, value_name = "N")]
    pub die_after: Option<u64>,
    /// Fault injection for tests: stop handling frames (stay alive, stall) after N frames.
    #[arg(long, value_name = "N")]
    pub hang_after: Option<u64>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let rt = StageRuntime::connect(&args.stage)?;
    let view = rt.view()?;
    let manifest_path = args.stage.manifest.as_ref().context("--manifest is required")?;
    let manifest = SequenceManifest::load(manifest_path)?;
    let name = args
        .stage
        .views
        .get(view as usize)
        .with_context(|| format!("--view {view} is not in --views"))?;
    let path = match &args.detections {
        Some(p) => p.clone(),
        None => manifest
            .view(name)
            .and_then(|v| v.annotations.clone())
            .with_context(|| format!("view {name} has no annotations; pass --detections"))?,
    };
    let (table, _) = read_tracks(&path).with_context(|| format!("detections of view {name}"))?;
    let frames = rt.inbox::<FramesStream>(Some(view))?;
    let detections = rt.outbox::<DetectionsStream>(Some(view), 64)?;
    let confidence = rt.outbox::<ConfidenceStream>(Some(view), 96 * 72)?;
    rt.ready()?;
    let mut handled = 0u64;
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
            if msg.records().len() != (h.stride * h.height) as usize {
                return Err(StageError::stage(format!(
                    "frame {frame}: {} bytes for a {}x{} frame",
                    msg.records().len(),
                    h.width,
                    h.height
                )));
            }
            let boxes = table.frame(frame);
            let stamps = Stamps::work_done(h.stream.stamps.source_ns, msg.received_ns, start);
            detections.send(frame, boxes.len(), stamps, |_, out| {
                for (d, r) in out.iter_mut().zip(boxes) {
                    let Some(b) = r.bbox else { continue };
                    *d = Detection {
                        x: b.x as f32,
                        y: b.y as f32,
                        w: b.w as f32,
                        h: b.h as f32,
                        score: r.confidence as f32,
                        id: r.id as i32,
                    };
                }
            })?;
            let (mw, mh) = (h.width.div_ceil(args.cell_px), h.height.div_ceil(args.cell_px));
            confidence.send(frame, (mw * mh) as usize, stamps, |hdr, cells| {
                hdr.width = mw;
                hdr.height = mh;
                hdr.cell_px = args.cell_px as f32;
                for r in boxes {
                    if let Some(b) = r.bbox {
                        let (cx, cy) = (
                            ((b.x + b.w / 2.0) / args.cell_px as f64) as i64,
                            ((b.y + b.h) / args.cell_px as f64) as i64,
                        );
                        if (0..mw as i64).contains(&cx) && (0..mh as i64).contains(&cy) {
                            cells[(cy * mw as i64 + cx) as usize] = 1.0;
                        }
                    }
                }
            })?;
            rt.work(frame, start, monotonic_ns())?;
            handled += 1;
            if args.die_after == Some(handled) {
                super::die_now();
            }
            if args.hang_after == Some(handled) {
                loop {
                    std::thread::sleep(std::time::Duration::from_secs(1));
                }
            }
        }
        Ok(Flow::Continue)
    });
    Ok(rt.conclude(outcome, handled, frames.lost())?)
}
