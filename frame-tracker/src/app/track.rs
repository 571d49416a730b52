//! `frame-tracker track`: MOTChallenge detections in, MOTChallenge tracks out.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::{TrackRow, read_mot_csv, read_tracks, write_mot_csv};
use crowdtrack_shared::geometry::BBox;
use crowdtrack_shared::sequence::{FramePattern, decode_frame_into};
use frame_tracker::tracker::Pixels;
use frame_tracker::{Detection, FrameTracker, TimeBase};

use super::ConfigArgs;

pub const EXAMPLES: &str = "\
Examples:
  frame-tracker track --detections data/pets2009/mot/PETS09-S2L2/det/det.txt --out s2l2.txt
  crowdtrack eval --gt data/pets2009/mot/PETS09-S2L2/gt/gt.txt --hyp s2l2.txt --iou 0.5
  frame-tracker track --detections det.txt --out tracks.txt --assignment hungarian --min-score 10
  frame-tracker track --detections every-third-frame.txt --fps 2.333 --out tracks.txt";

#[derive(Debug, clap::Args)]
pub struct TrackArgs {
    /// MOTChallenge detections: frame,-1,x,y,w,h,score[,...].
    #[arg(long, value_name = "FILE")]
    pub detections: PathBuf,
    /// Where to write MOTChallenge tracks (frame,id,x,y,w,h,1,-1,-1,-1).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Frame rate of the detections' sequence, frames per second: the tracker's motion, noise,
    /// gates and time windows are in seconds. The default, 7, is PETS 2009's (and so
    /// MOTChallenge's PETS09-S2L2); give the rate of any other sequence (MOTChallenge's
    /// seqinfo.ini calls it frameRate).
    #[arg(long, default_value_t = 7.0)]
    pub fps: f64,
    /// Image size (targets leaving it stop).
    #[arg(long, default_value_t = 768)]
    pub width: u32,
    #[arg(long, default_value_t = 576)]
    pub height: u32,
    /// Last frame (default: the last frame with a detection); at most 10,000,000.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10_000_000))]
    pub last_frame: Option<u32>,
    /// The frames (folder): with pixels, each target's online boosting classifier scores
    /// detections and particles (Eqs. 3 and 5).
    #[arg(long, value_name = "DIR")]
    pub frames: Option<PathBuf>,
    /// File name of frame N in --frames.
    #[arg(long, default_value = "{frame:06}.jpg")]
    pub pattern: String,
    /// The paper's manual initialisation: start a target with each annotated id (PETS XML or
    /// MOTChallenge gt) at its first annotated box, and no others.
    #[arg(long, value_name = "FILE")]
    pub init_from: Option<PathBuf>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(serde::Serialize)]
struct Summary {
    frames: u32,
    detections: usize,
    associated: usize,
    tracks: usize,
    track_rows: usize,
    seconds: f64,
    ms_per_frame: f64,
}

pub fn run(args: &TrackArgs) -> anyhow::Result<()> {
    let mut config = args.config.config()?;
    let init = match &args.init_from {
        Some(p) => {
            config.auto_init = false;
            Some(
                read_tracks(p)
                    .with_context(|| format!("--init-from {}", p.display()))?
                    .0,
            )
        }
        None => None,
    };
    let pattern = FramePattern::parse(&args.pattern).map_err(|e| anyhow::anyhow!("--pattern: {e}"))?;
    let mut rgb: Vec<u8> = vec![0; args.width as usize * args.height as usize * 3];
    let table = read_mot_csv(&args.detections).with_context(|| format!("detections {}", args.detections.display()))?;
    if table.is_empty() {
        bail!("{}: no detections", args.detections.display());
    }
    let last = args
        .last_frame
        .unwrap_or_else(|| table.rows().iter().map(|r| r.frame).max().unwrap_or(1));
    let time = TimeBase::new(args.fps).map_err(|e| anyhow::anyhow!("--fps: {e}"))?;
    let mut tracker = FrameTracker::new(config, args.width, args.height, time);
    let mut rows: Vec<TrackRow> = Vec::new();
    let mut dets: Vec<Detection> = Vec::new();
    let (mut n_det, mut n_assoc) = (0, 0);
    let start = std::time::Instant::now();
    for frame in 1..=last {
        dets.clear();
        dets.extend(
            table
                .frame(frame)
                .iter()
                .filter_map(|r| r.bbox.map(|b| Detection::from_bbox(&b, r.confidence as f32))),
        );
        if let Some(init) = &init {
            tracker.start_annotated(frame, init.frame(frame));
        }
        let pixels = match &args.frames {
            Some(dir) => {
                let path = dir.join(pattern.file_name(frame));
                decode_frame_into(&path, args.width, args.height, &mut rgb)?;
                Some(Pixels {
                    rgb: &rgb,
                    width: args.width as usize,
                    height: args.height as usize,
                })
            }
            None => None,
        };
        let (out, stats) = tracker.step(frame, &dets, pixels.as_ref(), None);
        n_det += stats.detections;
        n_assoc += stats.associated;
        for t in out {
            let b = t.bbox;
            rows.push(TrackRow::with_box(
                frame,
                t.id,
                BBox::new(b.x as f64, b.y as f64, b.w as f64, b.h as f64),
            ));
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    let mut file = std::io::BufWriter::new(
        std::fs::File::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?,
    );
    write_mot_csv(&mut file, &rows).with_context(|| format!("writing {}", args.out.display()))?;
    file.flush()
        .with_context(|| format!("writing {}", args.out.display()))?;
    let mut ids: Vec<i64> = rows.iter().map(|r| r.id).collect();
    ids.sort_unstable();
    ids.dedup();
    let s = Summary {
        frames: last,
        detections: n_det,
        associated: n_assoc,
        tracks: ids.len(),
        track_rows: rows.len(),
        seconds,
        ms_per_frame: 1000.0 * seconds / last as f64,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        let mut t = comfy_table::Table::new();
        t.set_header(vec![
            "frames",
            "detections",
            "associated",
            "tracks",
            "track rows",
            "ms / frame",
        ]);
        t.add_row(vec![
            s.frames.to_string(),
            s.detections.to_string(),
            s.associated.to_string(),
            s.tracks.to_string(),
            s.track_rows.to_string(),
            format!("{:.3}", s.ms_per_frame),
        ]);
        println!("{t}");
        eprintln!("tracks written to {}", args.out.display());
    }
    Ok(())
}
