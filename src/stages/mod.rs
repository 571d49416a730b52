//! Reference stage programs, run by the launcher as separate processes: a detector that
//! replays annotated or recorded boxes, a tracker that turns boxes into particle sets, a
//! fuser that places feet on the ground and averages views, and a constant-velocity simulator.
//! They exercise every stream of the pipeline with real data, serve as baselines and as
//! stand-ins while the real stages are built, and each is swapped by editing one line.

mod box_particles;
mod constant_velocity;
mod feet_average;
mod replay_detector;
mod replay_recording;

use clap::Subcommand;

#[derive(Debug, Subcommand)]
pub enum StageCommand {
    /// Detector role: replays boxes of the view's annotations (or --detections) per frame.
    #[command(after_help = "Examples (in a pipeline file):
  command = \"{bin} stage replay-detector {common}\"                     (the view's annotations)
  command = \"{bin} stage replay-detector {common} --detections '{pipeline_dir}/dets.txt'\"")]
    ReplayDetector(replay_detector::Args),
    /// Frame-tracker role: one particle set per replayed box, all particles at its feet.
    #[command(after_help = "Example (in a pipeline file):
  command = \"{bin} stage box-particles {common} --particles 50\"")]
    BoxParticles(box_particles::Args),
    /// Fuser role: every tracker's weighted feet on the ground, averaged over views.
    #[command(after_help = "Example (in a pipeline file):
  command = \"{bin} stage feet-average {common}\"")]
    FeetAverage(feet_average::Args),
    /// Crowd-sim role: each pedestrian's next position by constant velocity.
    #[command(after_help = "Example (in a pipeline file):
  command = \"{bin} stage constant-velocity {common} --samples 200\"")]
    ConstantVelocity(constant_velocity::Args),
    /// Any role: publishes a stage's recorded outputs (`crowdtrack run --record`) in step with
    /// the frames; `crowdtrack run --replay` puts it in place of every stage it can stand in for.
    #[command(
        after_help = "Example (what `crowdtrack run --replay runs/a/recording` writes for the detector):
  command = \"{bin} stage replay-recording {common} --recording runs/a/recording --streams detections,confidence\""
    )]
    ReplayRecording(replay_recording::Args),
}

pub fn run(cmd: StageCommand) -> anyhow::Result<()> {
    match cmd {
        StageCommand::ReplayDetector(a) => replay_detector::run(a),
        StageCommand::BoxParticles(a) => box_particles::run(a),
        StageCommand::FeetAverage(a) => feet_average::run(a),
        StageCommand::ConstantVelocity(a) => constant_velocity::run(a),
        StageCommand::ReplayRecording(a) => replay_recording::run(a),
    }
}

/// Kills this process with SIGKILL (fault-injection for tests of the launcher).
fn die_now() -> ! {
    // SAFETY: kill/getpid have no memory preconditions.
    unsafe { libc::kill(libc::getpid(), libc::SIGKILL) };
    unreachable!("SIGKILL cannot be caught")
}
