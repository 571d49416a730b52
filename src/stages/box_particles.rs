//! `crowdtrack stage box-particles`: the frame-tracker role without a motion model: every
//! identified box becomes a tracker whose particles all sit at its feet.

use crowdtrack_shared::messages::{Particle, Stamps, monotonic_ns};
use crowdtrack_shared::transport::{DetectionsStream, FeedbackStream, Flow, ParticlesStream, StageArgs, StageRuntime};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub stage: StageArgs,
    /// Particles per tracker.
    #[arg(long, default_value_t = 20)]
    pub particles: u32,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let rt = StageRuntime::connect(&args.stage)?;
    let view = rt.view()?;
    let detections = rt.inbox::<DetectionsStream>(Some(view))?;
    let feedback = rt.inbox::<FeedbackStream>(Some(view))?;
    let particles = rt.outbox::<ParticlesStream>(Some(view), 64 * args.particles as usize)?;
    let n = args.particles.max(1);
    rt.ready()?;
    let mut handled = 0u64;
    let outcome = rt.run(&[detections.listener(), feedback.listener()], |_| {
        while let Some(fb) = feedback.receive()? {
            if !fb.is_end() {
                rt.arrived(Some(view), &fb)?;
            }
        }
        while let Some(msg) = detections.receive()? {
            let h = *msg.header();
            if msg.is_end() {
                particles.send_end(h.frame)?;
                return Ok(Flow::Finish);
            }
            let start = monotonic_ns();
            rt.arrived(Some(view), &msg)?;
            let boxes = msg.records();
            let trackers = boxes.iter().filter(|d| d.id >= 0).count();
            particles.send(
                h.frame,
                trackers * n as usize,
                Stamps::work_done(h.stamps.source_ns, msg.received_ns, start),
                |hdr, out| {
                    hdr.trackers = trackers as u32;
                    hdr.particles_per_tracker = n;
                    for (chunk, d) in out.chunks_exact_mut(n as usize).zip(boxes.iter().filter(|d| d.id >= 0)) {
                        chunk.fill(Particle {
                            track_id: d.id as u32,
                            box_w: d.w,
                            box_h: d.h,
                            x: d.x + d.w / 2.0,
                            y: d.y + d.h,
                            u: 0.0,
                            v: 0.0,
                            weight: 1.0,
                            missed: 0,
                        });
                    }
                },
            )?;
            rt.work(h.frame, start, monotonic_ns())?;
            handled += 1;
        }
        Ok(Flow::Continue)
    });
    Ok(rt.conclude(outcome, handled, detections.lost() + feedback.lost())?)
}
