//! `crowdtrack demo`: the whole method on a short twin of PETS 2009 S2.L2, made on the spot:
//! renders the twin (its real motion through the real calibrations of views 1-3), runs the
//! multi-view pipeline (detector, frame-tracker, crowd-sim and fuser processes), scores the
//! ground-plane tracks against the twin's truth and draws pictures of them.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::{TrackTable, read_tracks};
use crowdtrack_shared::eval::{EvalOptions, Measure, MotMetrics, evaluate, evaluate_events};
use crowdtrack_shared::geometry::{GroundPoint, TsaiCamera};
use crowdtrack_shared::sequence::SequenceManifest;
use serde::Serialize;

use crate::commands::synth::{SynthArgs, print_report, render};
use crate::pictures::{
    BirdseyeInput, FrameOutputs, FrameOverlay, VideoTarget, birdseye_image, draw_birdseye, draw_overview, draw_view,
    find_encoder,
};
use crate::report::{percent, two_columns};

pub const EXAMPLES: &str = "\
Examples:
  crowdtrack demo                          # 120 frames into runs/demo
  crowdtrack demo --frames 436 --seed 2 --out runs/demo-full
  crowdtrack demo --pipeline multiview-vision-only --out runs/demo-vision-only   # built in
  crowdtrack demo --pipeline pipelines/multiview-constant-velocity.toml --out runs/demo-cv
  crowdtrack demo --frames 40 --frame-pictures   # also every drawn frame as a PNG

Writes DIR/twin/ (the rendered sequence and its truth), DIR/run/ (revised_tracks.csv, the
tracks scored and drawn; tracks.csv, the live tracks; per-view fused boxes, latency.json,
trace.json, logs), DIR/pictures/<view>.mp4 (each view's frames with the fused tracks: box, id,
trail; encoded by ffmpeg, skipped with a note if it is not installed), DIR/pictures/birdseye.png
(the ground tracks against the truth, with the misses, false positives and identity switches
the scores count), DIR/pictures/overview.png (each view's middle frame and the bird's-eye plot)
and DIR/demo.json (the scores). With --frame-pictures also DIR/pictures/<view>/<frame>.png.
The stage binaries must sit beside crowdtrack: build with `cargo build --release --workspace`.";

/// The stage programs the multi-view pipeline starts from `{bin_dir}`.
pub const STAGE_BINARIES: [&str; 4] = ["detector", "frame-tracker", "crowd-sim", "fuser"];

#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "runs/demo")]
    pub out: PathBuf,
    /// Frames of the twin to render and track (S2.L2 has 436).
    #[arg(long, default_value_t = 120, value_parser = clap::value_parser!(u32).range(8..=436))]
    pub frames: u32,
    /// Seed of the twin's rendering (clothing, heights, occluders, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run this pipeline file, or built-in pipeline (multiview-vision-only, ...), instead of the
    /// built-in multi-view pipeline.
    #[arg(long, value_name = "TOML")]
    pub pipeline: Option<PathBuf>,
    /// Skip drawing the pictures (videos, plots, overview).
    #[arg(long)]
    pub no_pictures: bool,
    /// Also write every drawn frame as DIR/pictures/<view>/<frame>.png (about 0.6 MB a frame).
    #[arg(long, conflicts_with = "no_pictures")]
    pub frame_pictures: bool,
    /// Service prefix of the run (default: unique per run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Ground-plane scores of a run, as `demo.json` and `ablation` report them.
#[derive(Clone, Debug, Serialize)]
pub struct GroundScores {
    pub mota: f64,
    pub idf1: f64,
    /// Mean distance of matched positions, metres.
    pub motp_m: f64,
    pub precision: f64,
    pub recall: f64,
    pub identity_switches: u64,
    pub false_positives: u64,
    pub misses: u64,
}

impl GroundScores {
    pub fn of(m: &MotMetrics) -> GroundScores {
        GroundScores {
            mota: m.mota,
            idf1: m.idf1,
            motp_m: m.motp,
            precision: m.precision,
            recall: m.recall,
            identity_switches: m.num_switches,
            false_positives: m.num_false_positives,
            misses: m.num_misses,
        }
    }
}

#[derive(Serialize)]
struct DemoSummary {
    twin: PathBuf,
    run: PathBuf,
    frames: u32,
    frames_per_s: f64,
    frames_dropped: u64,
    /// CLEAR-MOT within 1 m on the ground and IDF1, against the twin's truth, of the final
    /// tracks (revised by the fuser when it wrote them) ...
    ground: GroundScores,
    /// ... and of the live tracks, when those are not the same file.
    #[serde(skip_serializing_if = "Option::is_none")]
    live: Option<GroundScores>,
    pictures: Option<PathBuf>,
    /// The videos and pictures written, with their sizes.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    picture_files: Vec<PictureFile>,
    /// Why no videos were written, if none were (ffmpeg missing).
    #[serde(skip_serializing_if = "Option::is_none")]
    videos_skipped: Option<String>,
}

/// One file (or folder of frames) the pictures step wrote.
#[derive(Clone, Debug, Serialize)]
pub struct PictureFile {
    pub path: PathBuf,
    pub bytes: u64,
    /// Frames it holds: a video's or a folder's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<usize>,
    /// A folder of `<frame>.png` files rather than one file.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub folder: bool,
}

impl PictureFile {
    /// `path (3.1 MB, 120 frames)`, as the demo prints it.
    pub fn describe(&self) -> String {
        let size = if self.bytes >= 100_000 {
            format!("{:.1} MB", self.bytes as f64 / 1e6)
        } else {
            format!("{:.0} kB", self.bytes as f64 / 1e3)
        };
        match (self.frames, self.folder) {
            (Some(n), true) => format!("{}/<frame>.png ({size}, {n} frames)", self.path.display()),
            (Some(n), false) => format!("{} ({size}, {n} frames)", self.path.display()),
            (None, _) => format!("{} ({size})", self.path.display()),
        }
    }
}

/// What [`draw_pictures`] wrote.
#[derive(Clone, Debug, Default)]
pub struct PicturesWritten {
    pub files: Vec<PictureFile>,
    /// Why the videos were skipped, if they were.
    pub videos_skipped: Option<String>,
}

/// A run's final tracks: the fuser's revised tracks when it wrote them (later identity
/// decisions applied), else the live tracks the launcher collected.
pub fn final_tracks(run_dir: &Path) -> PathBuf {
    let revised = run_dir.join("revised_tracks.csv");
    if revised.is_file() {
        revised
    } else {
        run_dir.join("tracks.csv")
    }
}

/// Fails, naming what to build, unless every stage binary sits beside this executable.
pub fn check_stage_binaries() -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the crowdtrack executable")?;
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    let missing: Vec<&str> = STAGE_BINARIES
        .iter()
        .copied()
        .filter(|b| !dir.join(b).is_file())
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} not found beside crowdtrack in {}: build every stage with `cargo build --release --workspace` (scripts/demo.sh does), or install them all with scripts/install.sh",
            missing.join(", "),
            dir.display()
        );
    }
    Ok(dir)
}

/// CLEAR-MOT within 1 m and IDF1 of a run's tracks against a ground-plane truth.
pub fn ground_scores(truth: &Path, tracks: &Path) -> anyhow::Result<MotMetrics> {
    let (gt, _) = read_tracks(truth).with_context(|| format!("ground truth {}", truth.display()))?;
    let (hyp, _) = read_tracks(tracks).with_context(|| format!("tracks {}", tracks.display()))?;
    evaluate(&gt, &hyp, &Measure::Euclidean { max_m: 1.0 }, &EvalOptions::default())
        .with_context(|| format!("evaluating {} against {}", tracks.display(), truth.display()))
}

/// Renders the twin of S2.L2 (first `frames` frames, `seed`) into `dir` unless it is there.
pub fn twin(dir: &Path, frames: u32, seed: u64, quiet: bool) -> anyhow::Result<PathBuf> {
    let manifest = dir.join("sequence.toml");
    let report = render(&SynthArgs::s2l2_twin(dir.to_path_buf(), frames, seed), !quiet)?;
    if !quiet {
        print_report(&report);
    }
    Ok(manifest)
}

/// Runs `pipeline` (a file or a built-in pipeline's name; default the built-in multi-view one)
/// over `sequence`.
pub fn run_pipeline(
    pipeline: Option<&Path>,
    sequence: &Path,
    out: &Path,
    prefix: Option<String>,
    quiet: bool,
) -> anyhow::Result<crate::launcher::RunSummary> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // A folder used before may hold an earlier run's revised tracks, which this run's pipeline
    // need not write: they must not be scored as this run's.
    let stale = out.join("revised_tracks.csv");
    if stale.exists() {
        std::fs::remove_file(&stale).with_context(|| format!("removing {}", stale.display()))?;
    }
    let pipeline = crate::launcher::builtin::resolve_pipeline(pipeline.unwrap_or(Path::new("multiview")), out)?;
    crate::launcher::run(&crate::launcher::RunOptions {
        pipeline,
        out: out.to_path_buf(),
        fps: None,
        live: false,
        sequence: Some(sequence.to_path_buf()),
        prefix,
        json: quiet,
        hold_cpu_awake: false,
        record: Vec::new(),
        replay: None,
        shadow: None,
        host: None,
        session: None,
    })
}

pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    check_stage_binaries()?;
    let twin_dir = args.out.join("twin");
    let run_dir = args.out.join("run");
    if !args.json {
        eprintln!(
            "rendering the first {} frames of the PETS 2009 S2.L2 twin (views 1-3) into {}",
            args.frames,
            twin_dir.display()
        );
    }
    let manifest_path = twin(&twin_dir, args.frames, args.seed, args.json)?;
    if !args.json {
        eprintln!(
            "running the multi-view pipeline (detector, frame-tracker, crowd-sim, fuser) into {}",
            run_dir.display()
        );
    }
    let summary = run_pipeline(
        args.pipeline.as_deref(),
        &manifest_path,
        &run_dir,
        args.prefix.clone(),
        args.json,
    )?;
    let truth = twin_dir.join("ground_truth.csv");
    let tracks = final_tracks(&run_dir);
    let metrics = ground_scores(&truth, &tracks)?;
    let live_tracks = run_dir.join("tracks.csv");
    let live = if tracks != live_tracks {
        Some(GroundScores::of(&ground_scores(&truth, &live_tracks)?))
    } else {
        None
    };
    let (pictures, written) = if args.no_pictures {
        (None, PicturesWritten::default())
    } else {
        let dir = args.out.join("pictures");
        let written = draw_pictures(&manifest_path, &run_dir, &dir, args.frame_pictures, args.json)?;
        (Some(dir), written)
    };
    let ground = GroundScores::of(&metrics);
    let demo = DemoSummary {
        twin: twin_dir,
        run: run_dir,
        frames: args.frames,
        frames_per_s: summary.latency.frames_per_s,
        frames_dropped: summary.latency.frames_dropped,
        ground,
        live,
        pictures,
        picture_files: written.files,
        videos_skipped: written.videos_skipped,
    };
    std::fs::write(args.out.join("demo.json"), serde_json::to_string_pretty(&demo)?)
        .with_context(|| format!("writing {}", args.out.join("demo.json").display()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&demo)?);
        return Ok(());
    }
    let g = &demo.ground;
    println!(
        "{} frames x {} views in {:.1} s ({:.1} frames/s), {} inputs dropped",
        summary.frames,
        summary.views.len(),
        summary.latency.wall_s,
        summary.latency.frames_per_s,
        summary.latency.frames_dropped
    );
    println!(
        "ground plane, matched within 1 m, against the twin's truth ({}):",
        tracks.display()
    );
    println!(
        "{}",
        two_columns(&[
            ("MOTA", percent(g.mota)),
            ("IDF1", percent(g.idf1)),
            ("mean distance of matches", format!("{:.3} m", g.motp_m)),
            (
                "precision / recall",
                format!("{} / {}", percent(g.precision), percent(g.recall))
            ),
            ("identity switches", g.identity_switches.to_string()),
            (
                "false positives / misses",
                format!("{} / {}", g.false_positives, g.misses)
            ),
        ])
    );
    if let Some(l) = &demo.live {
        println!(
            "live tracks (tracks.csv, before the fuser's revision): MOTA {}, IDF1 {}, {} identity switches",
            percent(l.mota),
            percent(l.idf1),
            l.identity_switches
        );
    }
    for f in &demo.picture_files {
        println!("pictures: {}", f.describe());
    }
    if let Some(why) = &demo.videos_skipped {
        println!("pictures: videos skipped: {why}");
    }
    Ok(())
}

/// Every view's frames with the fused tracks (an MP4 per view by ffmpeg, and with
/// `frame_pngs` a PNG per frame), the bird's-eye plot with the scorer's errors, and the
/// overview. Without ffmpeg the videos are skipped, saying why, and the rest is drawn.
pub fn draw_pictures(
    manifest_path: &Path,
    run_dir: &Path,
    out: &Path,
    frame_pngs: bool,
    quiet: bool,
) -> anyhow::Result<PicturesWritten> {
    let manifest = SequenceManifest::load(manifest_path)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let middle = manifest.first_frame + (manifest.last_frame - manifest.first_frame) / 2;
    let mut written = PicturesWritten::default();
    if !quiet {
        eprintln!("drawing the pictures into {}", out.display());
    }
    let encoder = match find_encoder() {
        Ok(e) => Some(e),
        Err(why) => {
            eprintln!("pictures: videos skipped: {why}; the bird's-eye plot and the overview are still drawn");
            written.videos_skipped = Some(why);
            None
        }
    };
    let mut middles = Vec::new();
    let mut cameras = Vec::new();
    for view in &manifest.views {
        let fused = run_dir.join("views").join(&view.name).join("fused.txt");
        let boxes = if fused.exists() {
            read_tracks(&fused)
                .with_context(|| format!("reading {}", fused.display()))?
                .0
        } else {
            TrackTable::default()
        };
        let video = out.join(format!("{}.mp4", view.name));
        let png_dir = out.join(&view.name);
        let drawn = draw_view(
            &FrameOverlay {
                view,
                boxes: &boxes,
                first_frame: manifest.first_frame,
                last_frame: manifest.last_frame,
                trail: 20,
            },
            &FrameOutputs {
                video: encoder.map(|encoder| VideoTarget {
                    path: &video,
                    encoder,
                    fps: manifest.fps,
                }),
                png_dir: frame_pngs.then_some(png_dir.as_path()),
                keep: Some(middle),
            },
        )?;
        let mut files = Vec::new();
        if let Some(bytes) = drawn.video_bytes {
            files.push(PictureFile {
                path: video,
                bytes,
                frames: Some(drawn.frames),
                folder: false,
            });
        }
        if frame_pngs {
            files.push(PictureFile {
                path: png_dir,
                bytes: drawn.png_bytes,
                frames: Some(drawn.pngs),
                folder: true,
            });
        }
        written.files.extend(files);
        middles.extend(drawn.kept);
        let cam =
            TsaiCamera::from_xml_file(&view.calibration).with_context(|| format!("calibration of {}", view.name))?;
        let c = cam.centre();
        cameras.push((view.name.clone(), GroundPoint::new(c.x / 1000.0, c.y / 1000.0)));
    }
    let tracks_path = final_tracks(run_dir);
    let (tracks, _) = read_tracks(&tracks_path).context("the run's tracks")?;
    let truth = match &manifest.ground_truth {
        Some(p) => Some(read_tracks(p).with_context(|| format!("reading {}", p.display()))?.0),
        None => None,
    };
    // The same matching as the printed scores (ground_scores), with its events for the marks.
    let gate_m = 1.0;
    let scoring = match &truth {
        Some(t) => Some(
            evaluate_events(
                t,
                &tracks,
                &Measure::Euclidean { max_m: gate_m },
                &EvalOptions::default(),
            )
            .with_context(|| format!("matching {} to the truth", tracks_path.display()))?,
        ),
        None => None,
    };
    let mut input = BirdseyeInput {
        tracks: &tracks,
        truth: truth.as_ref(),
        area: manifest.area,
        scoring: scoring.as_ref().map(|(m, e)| (m, e.as_slice())),
        gate_m,
        cameras: &cameras,
        title: format!(
            "{}: fused tracks on the ground, frames {}-{}",
            manifest.name, manifest.first_frame, manifest.last_frame
        ),
    };
    let birdseye = out.join("birdseye.png");
    draw_birdseye(&input, &birdseye, (1200, 900))?;
    written.files.push(picture_file(birdseye)?);
    // The overview's last tile: the plot drawn at a view's size, not shrunk.
    let tile = middles.first().map_or((768, 576), |m| m.dimensions());
    input.title = format!("Ground plane, frames {}-{}", manifest.first_frame, manifest.last_frame);
    let plot = birdseye_image(&input, tile)?;
    let overview = out.join("overview.png");
    draw_overview(&middles, &plot, &overview)?;
    written.files.push(picture_file(overview)?);
    Ok(written)
}

fn picture_file(path: PathBuf) -> anyhow::Result<PictureFile> {
    let bytes = std::fs::metadata(&path)
        .with_context(|| format!("{} was not written", path.display()))?
        .len();
    Ok(PictureFile {
        path,
        bytes,
        frames: None,
        folder: false,
    })
}
