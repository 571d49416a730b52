//! `crowdtrack stage constant-velocity`: the crowd-sim role without a crowd model: each
//! pedestrian's next position is its current one plus its last velocity.

use crowdtrack_shared::messages::{GroundSample, Stamps, monotonic_ns};
use crowdtrack_shared::transport::{Flow, SamplesStream, StageArgs, StageRuntime, TracksStream};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub stage: StageArgs,
    /// Samples per pedestrian (the paper's 2N; all equal here).
    #[arg(long, default_value_t = 2)]
    pub samples: u32,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let rt = StageRuntime::connect(&args.stage)?;
    let tracks = rt.inbox::<TracksStream>(None)?;
    let samples = rt.outbox::<SamplesStream>(None, 64 * args.samples as usize)?;
    let n = args.samples.max(1);
    rt.ready()?;
    let mut handled = 0u64;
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
            // Samples for the next frame.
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
                            x: t.x + t.vx,
                            y: t.y + t.vy,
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
