//! Command-line interface definition.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Multi-camera pedestrian tracking with crowd simulation (after Jin & Bhanu).
#[derive(Debug, Parser)]
#[command(name = "crowdtrack", version, about, after_help = EXAMPLES)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

const EXAMPLES: &str = "\
Examples:
  crowdtrack eval --gt data/motmetrics/TUD-Campus/gt.txt \\
                  --hyp data/motmetrics/TUD-Campus/test.txt --iou 0.5
  crowdtrack ground-truth --annotations data/pets2009/annotations/PETS2009-S2L2.xml \\
                  --calibration data/pets2009/calibration/View_001.xml --out s2l2-ground.csv";

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The whole method on a short twin of PETS 2009 S2.L2 made on the spot: renders it, runs
    /// the multi-view pipeline, scores the ground-plane tracks and draws pictures of them.
    #[command(after_help = crate::commands::demo::EXAMPLES)]
    Demo(crate::commands::demo::DemoArgs),
    /// The seed paper's experiment: the S2.L2 twin per seed through the pipeline with ORCA, no
    /// simulator and constant velocity, scored on the ground plane; the paper's tables beside ours.
    #[command(after_help = crate::commands::ablation::EXAMPLES)]
    Ablation(crate::commands::ablation::AblationArgs),
    /// CLEAR-MOT and identity metrics of tracks against ground truth (equal to py-motmetrics).
    #[command(after_help = EVAL_EXAMPLES)]
    Eval(EvalArgs),
    /// Ground-plane ground truth (frame,id,x,y in metres) from a view's box annotations.
    #[command(name = "ground-truth", after_help = GROUND_TRUTH_EXAMPLES)]
    GroundTruth(GroundTruthArgs),
    /// Runs a pipeline over a recorded sequence: stages as processes over shared memory.
    #[command(after_help = RUN_EXAMPLES)]
    Run(RunArgs),
    /// Renders a multi-view sequence with exact ground truth from a real ground truth or an
    /// ORCA crowd, through real PETS 2009 calibrations or a generated ring of cameras.
    #[command(after_help = crate::commands::synth::EXAMPLES)]
    Synth(crate::commands::synth::SynthArgs),
    /// Removes the shared-memory files of crowdtrack runs whose launcher died.
    #[command(after_help = crate::commands::cleanup::EXAMPLES)]
    Cleanup(crate::commands::cleanup::CleanupArgs),
    /// Measuring tools.
    #[command(
        subcommand,
        after_help = "Examples:\n  crowdtrack bench transport\n  crowdtrack bench transport --views 3 --frames 1000 --rate 30 --json"
    )]
    Bench(BenchCommand),
    /// The stage that joins the hosts of a run: forwards chosen streams to other hosts over
    /// Zenoh and publishes theirs here (the launcher starts it on every host of a pipeline
    /// with [hosts]).
    #[command(after_help = crate::bridge::EXAMPLES)]
    Bridge(crate::bridge::BridgeArgs),
    /// Reference stage programs the launcher starts (replayed detections, baselines).
    #[command(
        subcommand,
        after_help = "Examples (in a pipeline file):\n  command = \"{bin} stage replay-detector {common}\"\n  command = \"{bin} stage feet-average {common}\""
    )]
    Stage(crate::stages::StageCommand),
}

const RUN_EXAMPLES: &str = "\
Examples:
  # The whole method (built in) on a sequence of your own or a twin (crowdtrack synth --s2l2-twin)
  crowdtrack run multiview --sequence twin/sequence.toml --out runs/multiview
  crowdtrack run pipelines/replay.toml --sequence ~/.cache/crowdtrack/pets2009-s2l1/sequence.toml --out runs/s2l1
  crowdtrack run pipelines/replay.toml --out runs/paced --fps 7 --json
  # A live camera at 25 frames/s: frames the pipeline cannot take in time are skipped, counted
  crowdtrack run pipelines/multiview.toml --sequence twin/sequence.toml --out runs/live --fps 25 --live
  # Record the detectors' outputs once, then rerun trackers and fuser on them without detecting
  crowdtrack run pipelines/multiview.toml --sequence twin/sequence.toml --out runs/a --record detections,confidence
  crowdtrack run pipelines/multiview.toml --sequence twin/sequence.toml --out runs/b --replay runs/a/recording
  # Measure OpenCV's detector (a Python stage) beside ours on the same frames, both scored
  crowdtrack run pipelines/multiview.toml --sequence twin/sequence.toml --out runs/s \\
      --shadow 'detector={pipeline_dir}/../scripts/python-stage.sh opencv_detector {common} --upscale 2'
  # One run over two hosts (pipeline with [hosts]): start each host's launcher
  crowdtrack run pipelines/multiview-two-hosts.toml --sequence twin/sequence.toml --out runs/cams --host cams --session s1
  crowdtrack run pipelines/multiview-two-hosts.toml --sequence twin/sequence.toml --out runs/fusion --host fusion --session s1

Writes DIR/tracks.csv (frame,id,x,y in metres), DIR/views/<view>/detections.txt (MOTChallenge
CSV of each view's detections), DIR/latency.json, DIR/trace.json (open it in
https://ui.perfetto.dev), DIR/run.json and DIR/logs/<stage>.log. Exit status is non-zero when a
stage fails, stalls or never becomes ready, and what arrived is still written (run.json says
`status`, `failed_stages`, `frames_tracked`); the run's shared memory is removed in every case.";

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The pipeline file (TOML: sequence, views and the command line of each stage), or the
    /// name of a built-in one: multiview, multiview-vision-only, multiview-constant-velocity,
    /// pets2009-s2l1-single-view (pipelines/ has their files).
    pub pipeline: PathBuf,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Play at this many frames per second instead of as fast as the pipeline allows.
    #[arg(long)]
    pub fps: Option<f64>,
    /// With --fps, play like a live camera: frames never wait for the pipeline. When
    /// `max_in_flight` frames are unfinished, a frame that falls due replaces the one waiting;
    /// the replaced frame is skipped, counted and listed in run.json.
    #[arg(long, requires = "fps")]
    pub live: bool,
    /// Play this sequence manifest instead of the pipeline file's `sequence`.
    #[arg(long, value_name = "TOML")]
    pub sequence: Option<PathBuf>,
    /// Service prefix for this run (default: unique per run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Hold /dev/cpu_dma_latency at 0 us for the run (needs root): idle cores poll instead of
    /// sleeping, which cuts each stage's wake-up latency on machines with deep idle states.
    #[arg(long)]
    pub low_latency: bool,
    /// Record these streams (comma-separated: detections, confidence, particles, appearance,
    /// feedback, samples, tracks, or frames) to DIR/recording/ for a later --replay.
    #[arg(long, value_name = "STREAM,...")]
    pub record: Option<String>,
    /// Replace every stage whose declared `outputs` are all in this recording (DIR/recording of
    /// an earlier run) by a replayer that publishes them with their original frame numbers.
    #[arg(long, value_name = "DIR")]
    pub replay: Option<PathBuf>,
    /// Run a second implementation of stage ROLE beside it on the same inputs: COMMAND is a
    /// stage command line (placeholders as in pipeline files); its outputs go to DIR/shadow/,
    /// never downstream, and the report sets both stages' latency and scores side by side.
    #[arg(long, value_name = "ROLE=COMMAND")]
    pub shadow: Option<String>,
    /// Run this host's share of a pipeline with [hosts]: the per-view stages of its cameras,
    /// the stages placed on it, and a bridge to the other hosts (start the launcher of every
    /// host, each with its own --host; the one with the fuser writes the tracks).
    #[arg(long, value_name = "NAME")]
    pub host: Option<String>,
    /// With --host: the name the hosts' launchers share for this run (part of every Zenoh key;
    /// default: the pipeline file's name).
    #[arg(long, value_name = "NAME", requires = "host")]
    pub session: Option<String>,
    /// Print the run summary as JSON.
    #[arg(long)]
    pub json: bool,
}

const EVAL_EXAMPLES: &str = "\
Examples:
  # Image boxes, IoU >= 0.5 (MOTChallenge's 2-D protocol)
  crowdtrack eval --gt gt.txt --hyp results.txt --iou 0.5
  # Ground-plane tracks against PETS 2009 XML boxes projected through View_001
  crowdtrack eval --gt PETS2009-S2L2.xml --calibration View_001.xml --hyp tracks.csv --dist 1.0
  # The seed paper's protocol: Eq. 15 distance with r = 0.5 m, plus Eq. 14 feet-area accuracy
  crowdtrack eval --gt PETS2009-S2L2.xml --calibration View_001.xml --hyp tracks.csv \\
                  --paper-radius 0.5 --feet-area --json
  # Every sequence of a MOTChallenge layout (DIR/<SEQ>/gt/gt.txt against RESULTS/<SEQ>.txt),
  # per sequence and combined, as py-motmetrics' eval_motchallenge
  crowdtrack eval --gt-folder MOT17/train --hyp-folder results/ --iou 0.5 --json
  # 3D ground truth (box -1, world x,y in columns 8-9) against ground-plane tracks
  crowdtrack eval --gt PETS09-S2L1/gt/gt.txt --hyp tracks.csv --dist 1.0
  # Where a fused run's errors come from: rows by supporting views, misses by what stood near
  crowdtrack eval --gt twin/ground_truth.csv --hyp runs/multiview/tracks.csv \\
                  --links runs/multiview/links.csv --dist 1.0

Files: PETS 2009 XML, MOTChallenge (frame,id,x,y,w,h,conf[,wx,wy,wz], or frame,id,-1,-1,-1,
-1,conf,x,y,z in the 3D layout) or ground-plane tracks (frame,id,x,y in metres), detected from
the content; fields separated by commas or by whitespace. Frames are 1-based; PETS XML frame
n is frame n+1. An empty ground truth is an error; an empty hypothesis is scored (every object
missed) with a warning.";

const GROUND_TRUTH_EXAMPLES: &str = "\
Examples:
  crowdtrack ground-truth --annotations PETS2009-S2L2.xml --calibration View_001.xml \\
                          --out s2l2-ground.csv --compare PETS09-S2L2/gt/gt.txt";

/// How ground truth and hypotheses are matched; one of them (default: --dist 1.0).
#[derive(Debug, Args)]
#[group(multiple = false)]
pub struct MeasureArgs {
    /// Match image boxes while IoU >= T; MOTP is the mean 1 - IoU.
    #[arg(long, value_name = "T")]
    pub iou: Option<f64>,
    /// Match ground-plane points within M metres; MOTP is the mean distance in metres.
    #[arg(long, value_name = "M")]
    pub dist: Option<f64>,
    /// The seed paper's Eq. 15 with pedestrian radius R metres: match while d < 2R, MOTP
    /// reported as 1 - mean(max(0, d/R - 1)).
    #[arg(long, value_name = "R")]
    pub paper_radius: Option<f64>,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Ground truth (PETS XML, MOTChallenge gt.txt or ground-plane CSV).
    #[arg(
        long,
        value_name = "FILE",
        required_unless_present = "gt_folder",
        conflicts_with = "gt_folder"
    )]
    pub gt: Option<PathBuf>,
    /// Hypothesis tracks (MOTChallenge results or ground-plane CSV).
    #[arg(
        long,
        value_name = "FILE",
        required_unless_present = "hyp_folder",
        conflicts_with = "hyp_folder"
    )]
    pub hyp: Option<PathBuf>,
    /// The MOTChallenge / TrackEval layout: DIR/<SEQUENCE>/gt/gt.txt for every sequence (with
    /// --hyp-folder; the measure defaults to --iou 0.5, as py-motmetrics' eval_motchallenge).
    #[arg(long, value_name = "DIR", requires = "hyp_folder", conflicts_with_all = ["calibration", "feet_area"])]
    pub gt_folder: Option<PathBuf>,
    /// Results as DIR/<SEQUENCE>.txt (files named eval* are not results); every sequence with
    /// both is scored, then all of them combined.
    #[arg(long, value_name = "DIR", requires = "gt_folder")]
    pub hyp_folder: Option<PathBuf>,
    #[command(flatten)]
    pub measure: MeasureArgs,
    /// PETS 2009 calibration of the view the boxes are in: boxes without ground positions are
    /// placed on the ground at their feet, and --feet-area projects tracks into this view.
    #[arg(long, value_name = "XML")]
    pub calibration: Option<PathBuf>,
    /// Also report the seed paper's Eq. 14 accuracy: ground-plane tracks projected into the
    /// view must fall in the feet area of the same id's box (needs --calibration).
    #[arg(long, requires = "calibration")]
    pub feet_area: bool,
    /// Ground-truth rows with a confidence below this are ignored (py-motmetrics uses 1).
    #[arg(long, value_name = "C", default_value_t = 1.0)]
    pub min_gt_confidence: f64,
    /// A fused run's links.csv (with its live tracks.csv as --hyp, on the ground with --dist):
    /// also break the errors down by how many views supported each row, and each miss by what
    /// stood near it (a false positive: placed too far off; another's match: covered; nothing).
    #[arg(long, value_name = "CSV", conflicts_with = "gt_folder")]
    pub links: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct GroundTruthArgs {
    /// Box annotations of one view (PETS XML or MOTChallenge gt.txt).
    #[arg(long, value_name = "FILE")]
    pub annotations: PathBuf,
    /// That view's PETS 2009 calibration.
    #[arg(long, value_name = "XML")]
    pub calibration: PathBuf,
    /// Where to write frame,id,x,y (metres).
    #[arg(long, value_name = "CSV")]
    pub out: PathBuf,
    /// A table with ground positions for the same ids (e.g. MOT15 gt.txt with world columns)
    /// to compare with.
    #[arg(long, value_name = "FILE")]
    pub compare: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Cross-process latency of frames and small messages over shared memory vs a Unix socket.
    #[command(
        after_help = "Examples:\n  crowdtrack bench transport\n  crowdtrack bench transport --views 3 --frames 1000 --rate 30 --json\n  crowdtrack bench transport --width 1536 --height 1152 --frames 300"
    )]
    Transport(crate::bench::transport::TransportArgs),
    /// The receiving side of `bench transport` (started by it).
    #[command(hide = true)]
    TransportReceiver(crate::bench::transport::ReceiverArgs),
}
