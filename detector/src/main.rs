//! `detector`: the HOG people detector as a command-line tool and a pipeline stage.

mod app;

use clap::{Parser, Subcommand};

/// HOG people detector compatible with OpenCV's HOGDescriptor models.
#[derive(Parser)]
#[command(
    name = "detector",
    version,
    about,
    after_help = "Examples:
  detector detect --frames DIR/View_001/img --json                  (OpenCV's people model, built in)
  detector detect --model data/opencv/hog_default_people.yml --frames DIR --json
  detector detect --frames DIR --upscale 2 --threads 2 --out detections.jsonl
  detector evaluate --detections dets.jsonl --annotations PETS2009-S2L1.xml --calibration View_001.xml
  detector bench --frames DIR --count 20 --upscale 1,2 --threads 1,2 --json
  detector train --frames DIR --annotations PETS2009-S2L1.xml --first 1 --last 400 --out s2l1.yml
  detector stage {common}            (in a pipeline file)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Detects people in every image of a folder; JSON lines `{"frame": N, "boxes": [[x, y, w, h, score], ...]}`.
    #[command(after_help = "Examples:
  detector detect --frames ~/.cache/crowdtrack/pets2009-s2l1/View_001/img --upscale 2 --nms 0.8 --nms-overlap min-area --out dets.jsonl
  detector detect --frames DIR --upscale 2 --calibration View_001.xml --area=-14.07,-14.27,4.98,1.73 --every 4 --out dets.jsonl")]
    Detect(app::detect::DetectArgs),
    /// Precision and recall of detections against annotated people on the ground plane.
    #[command(after_help = "Examples:
  detector evaluate --detections dets.jsonl --annotations PETS2009-S2L1.xml --calibration View_001.xml --foot 0.875
  detector evaluate --detections dets.jsonl --annotations PETS2009-S2L1.xml --calibration View_001.xml --area=-14.07,-14.27,4.98,1.73 --json
  detector evaluate --detections dets.jsonl --annotations PETS2009-S2L1.xml --iou 0.5")]
    Evaluate(app::evaluate::EvaluateArgs),
    /// Frames per second of multi-scale detection on real frames, per upscale and thread count.
    #[command(after_help = "Examples:
  detector bench --frames ~/.cache/crowdtrack/pets2009-s2l1/View_001/img --count 10 --upscale 1,2 --threads 1,2
  detector bench --frames DIR --upscale 2 --threads 1 --calibration View_001.xml --json   (full pyramid and plan side by side)")]
    Bench(app::bench::BenchArgs),
    /// Trains a people model (linear SVM on HOG, hard-negative mining) from annotated frames;
    /// writes an OpenCV model file.
    #[command(after_help = "Examples:
  detector train --frames DIR --annotations PETS2009-S2L1.xml --first 1 --last 400 --out s2l1.yml
  detector train --frames DIR --annotations gt.txt --every 2 --upscale 2 --rounds 3 --seed 7 --out model.yml")]
    Train(app::train::TrainArgs),
    /// The pipeline stage: a view's frames in, detections and confidence map out.
    #[command(after_help = "Examples (in a pipeline file):
  command = \"{bin_dir}/detector stage {common} --upscale 2 --nms 0.8 --nms-overlap min-area\"
  command = \"{bin_dir}/detector stage {common} --upscale 2 --full-pyramid --cache {out}/../detections\"")]
    Stage(app::stage::StageCli),
}

fn main() -> std::process::ExitCode {
    let result = match Cli::parse().command {
        Command::Detect(args) => app::detect::run(&args),
        Command::Bench(args) => app::bench::run(&args),
        Command::Evaluate(args) => app::evaluate::run(&args),
        Command::Stage(args) => app::stage::run(args),
        Command::Train(args) => app::train::run(&args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
