//! `crowdtrack stage constant-velocity`: the crowd-sim role without a crowd model: each
//! pedestrian's next position is its current one plus its last velocity (m/s) times the time
//! until the frame the fuser fuses next: one frame at the sequence's rate, or, when frames are
//! skipped, the gap between the last two fused frames (as crowd-sim predicts).

use anyhow::Context;
use crowdtrack_shared::messages::{GroundSample, Stamps, monotonic_ns};
use crowdtrack_shared::sequence::SequenceManifest;
use crowdtrack_shared::transport::{Flow, SamplesStream, StageArgs, StageRuntime, TracksStream};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub stage: StageArgs,
    /// Samples per pedestrian (the paper's 2N; all equal here).
    #[arg(long, default_value_t = 2)]
    pub samples: u32,
    /// Frame rate; default: the sequence manifest's.
    #[arg(long)]
    pub fps: Option<f64>,
}

/// The longest gap predicted over, in frames: beyond it the last gap is no guide to the next.
const MAX_GAP_FRAMES: u32 = 10;

pub fn run(args: Args) -> anyhow::Result<()> {
    let fps = match args.fps {
        Some(fps) => fps,
        None => {
            let path = args
                .stage
                .manifest
                .as_ref()
                .context("--fps or --manifest is required")?;
            SequenceManifest::load(path)?.fps
        }
    };
    if !(fps.is_finite() && fps > 0.0) {
        anyhow::bail!("--fps {fps}: not a frame rate");
    }
    let rt = StageRuntime::connect(&args.stage)?;
    let tracks = rt.inbox::<TracksStream>(None)?;
    let samples = rt.outbox::<SamplesStream>(None, 64 * args.samples as usize)?;
    let n = args.samples.max(1);
    rt.ready()?;
    let mut handled = 0u64;
    let (mut last, mut gap) = (None::<u32>, 1u32);
    let outcome = rt.run(&[tracks.listener()], |_| {
        while let Some(msg) = tracks.receive()? {
            let h = *msg.header();
            if msg.is_end() {
                samples.send_end(h.frame + 1)?;
                return Ok(Flow::Finish);
            }
            let start = monotonic_ns();
            rt.arrived(None, &msg)?;
            let people = msg.records();
            if let Some(l) = last {
                gap = h.frame.saturating_sub(l).clamp(1, MAX_GAP_FRAMES);
            }
            last = Some(h.frame);
            let horizon_s = gap as f64 / fps;
            // Samples for the frame fused next.
            samples.send(
                h.frame + 1,
                people.len() * n as usize,
                Stamps::work_done(h.stamps.source_ns, msg.received_ns, start),
                |hdr, out| {
                    hdr.pedestrians = people.len() as u32;
                    hdr.samples_per_pedestrian = n;
                    for (chunk, t) in out.chunks_exact_mut(n as usize).zip(people) {
                        chunk.fill(GroundSample {
                            pedestrian_id: t.id,
                            _reserved: 0,
                            x: t.x + t.vx * horizon_s,
                            y: t.y + t.vy * horizon_s,
                        });
                    }
                },
            )?;
            rt.work(h.frame, start, monotonic_ns())?;
            handled += 1;
        }
        Ok(Flow::Continue)
    });
    Ok(rt.conclude(outcome, handled, tracks.lost())?)
}
