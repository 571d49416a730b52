//! `crowdtrack synth`: renders a multi-view sequence with exact ground truth (the synth crate)
//! from a real ground truth or a simulated crowd, through real or generated cameras.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::{feet_on_ground, read_tracks};
use crowdtrack_shared::builtin::{PETS2009_CALIBRATIONS, PETS2009_S2L2_GT};
use crowdtrack_shared::geometry::TsaiCamera;
use serde::Serialize;
use synth::cameras::{RingSpec, ring};
use synth::render::SensorOptions;
use synth::scene::place_occluders;
use synth::sequence::{SequenceSpec, write_sequence};
use synth::trajectory::{Area, CrowdSpec, from_ground_table, simulate_crowd};

pub const EXAMPLES: &str = "\
Examples:
  # The twin of PETS 2009 S2.L2: its real crowd motion through the real calibrations of views 1-3
  # (both built in)
  crowdtrack synth --s2l2-twin --frames 436 --seed 1 --out s2l2-twin
  # The same from the repository's files, with view 4 added
  crowdtrack synth --from-gt data/pets2009/mot/PETS09-S2L2/gt/gt.txt \\
      --calibrations data/pets2009/calibration/View_001.xml,data/pets2009/calibration/View_002.xml,data/pets2009/calibration/View_003.xml,data/pets2009/calibration/View_004.xml \\
      --frames 436 --seed 1 --out s2l2-twin-4
  # 30 simulated people (ORCA) in a 20 m square watched by a ring of 4 cameras
  crowdtrack synth --crowd 30 --cameras 4 --frames 300 --seed 7 --out crowd30
  # The same walks seen at a third of the rate (2.33 frames/s), as the benchmarks' cameras see them
  crowdtrack synth --s2l2-twin --frame-step 3 --seed 1 --out s2l2-twin-every-3rd
  # Then: crowdtrack run pipelines/replay.toml --sequence s2l2-twin/sequence.toml --out runs/twin

Writes DIR/sequence.toml, DIR/ground_truth.csv (frame,id,x,y metres), and per view
DIR/<view>/img/000001.jpg..., DIR/<view>/calibration.xml (PETS Tsai) and DIR/<view>/gt.txt
(MOT17: frame,id,x,y,w,h,consider,class,visibility; visibility = visible share of the figure).";

#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("motion").required(true).args(["from_gt", "crowd", "s2l2_twin"])))]
pub struct SynthArgs {
    /// PETS 2009 S2.L2's real motion (its ground truth, built in), through the real
    /// calibrations of views 1-3 (built in) unless --calibrations or --cameras are given.
    #[arg(long)]
    pub s2l2_twin: bool,
    /// Trajectories from a ground truth: MOTChallenge gt.txt with metres in its world columns,
    /// frame,id,x,y CSV (metres), or PETS XML boxes (placed on the ground through --gt-calibration).
    #[arg(long, value_name = "FILE")]
    pub from_gt: Option<PathBuf>,
    /// Simulate this many people walking across the area (ORCA); leavers are replaced.
    #[arg(long, value_name = "N")]
    pub crowd: Option<usize>,
    /// Real cameras: comma-separated PETS 2009 calibration files.
    #[arg(long, value_name = "XML,...", value_delimiter = ',', conflicts_with = "cameras")]
    pub calibrations: Vec<PathBuf>,
    /// Generated cameras: a ring of C cameras around the area, looking at its centre.
    #[arg(long, value_name = "C")]
    pub cameras: Option<usize>,
    /// Height of generated cameras, metres.
    #[arg(long, default_value_t = 8.0)]
    pub camera_height: f64,
    /// Angle of generated cameras' optical axes below the horizon, degrees (default: each aims
    /// at the area's centre).
    #[arg(long)]
    pub camera_tilt: Option<f64>,
    /// Horizontal distance of generated cameras from the area's centre, metres (default: the
    /// area's half diagonal plus 6 m).
    #[arg(long)]
    pub camera_distance: Option<f64>,
    /// Image size of generated cameras.
    #[arg(long, default_value_t = 768)]
    pub width: u32,
    #[arg(long, default_value_t = 576)]
    pub height: u32,
    /// Calibration that places PETS XML boxes on the ground (default: the first of --calibrations).
    #[arg(long, value_name = "XML")]
    pub gt_calibration: Option<PathBuf>,
    /// Side of the square area a simulated crowd walks in, metres.
    #[arg(long, default_value_t = 20.0)]
    pub area: f64,
    /// Frames to render (default: all frames of the ground truth; 300 for a crowd).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Frames per second of the motion (PETS 2009: 7).
    #[arg(long, default_value_t = 7.0)]
    pub fps: f64,
    /// Render every K-th frame of the motion, renumbered from 1, at --fps / K: the motion is
    /// subsampled, not slowed (K = 3 makes S2.L2's 7 frames/s a 2.33 frames/s sequence).
    /// --frames counts frames of the motion.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub frame_step: u32,
    /// Static occluders in the area: the first a tree, the others posts.
    #[arg(long, default_value_t = 3)]
    pub occluders: usize,
    /// Seed of every random choice (clothing, heights, occluders, crowd, noise).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Per-pixel noise, standard deviation in grey levels.
    #[arg(long, default_value_t = 3.0)]
    pub noise: f32,
    /// Passes of a 3x3 blur.
    #[arg(long, default_value_t = 1)]
    pub blur: u32,
    /// JPEG quality, 1-100.
    #[arg(long, default_value_t = 90, value_parser = clap::value_parser!(u8).range(1..=100))]
    pub jpeg_quality: u8,
    /// Output folder (created).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One view of a rendered sequence.
#[derive(Serialize)]
pub struct ViewReport {
    name: String,
    boxes: usize,
    half_visible: usize,
    hidden: usize,
    mean_visibility: f64,
}

/// What `synth` rendered.
#[derive(Serialize)]
pub struct Report {
    pub out: PathBuf,
    pub manifest: PathBuf,
    pub frames: u32,
    pub views: Vec<ViewReport>,
    pub people: usize,
    pub ground_rows: usize,
    pub seconds: f64,
    pub frames_per_second: f64,
}

impl SynthArgs {
    /// The twin of PETS 2009 S2.L2: its real motion through the real calibrations of views 1-3
    /// (both built in), its first `frames` frames, rendered with `seed` into `out`.
    pub fn s2l2_twin(out: PathBuf, frames: u32, seed: u64) -> SynthArgs {
        SynthArgs {
            s2l2_twin: true,
            from_gt: None,
            crowd: None,
            calibrations: Vec::new(),
            cameras: None,
            camera_height: 8.0,
            camera_tilt: None,
            camera_distance: None,
            width: 768,
            height: 576,
            gt_calibration: None,
            area: 20.0,
            frames: Some(frames),
            fps: 7.0,
            frame_step: 1,
            occluders: 3,
            seed,
            noise: 3.0,
            blur: 1,
            jpeg_quality: 90,
            out,
            json: false,
        }
    }
}

pub fn run(args: &SynthArgs) -> anyhow::Result<()> {
    let report = render(args, !args.json)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    print_report(&report);
    Ok(())
}

/// Renders the sequence `args` describe; shows a progress bar if `progress`.
pub fn render(args: &SynthArgs, progress: bool) -> anyhow::Result<Report> {
    let started = Instant::now();
    if !(args.fps.is_finite() && args.fps > 0.0 && args.fps <= 1000.0) {
        bail!("--fps must be a frame rate in (0, 1000], got {}", args.fps);
    }
    // Every count and size has a bound, checked before anything is allocated.
    let bounds: [(&str, u64, u64, u64); 7] = [
        ("--width", args.width as u64, 16, 8192),
        ("--height", args.height as u64, 16, 8192),
        ("--frames", args.frames.unwrap_or(1) as u64, 1, 100_000),
        ("--crowd", args.crowd.unwrap_or(1) as u64, 1, 1000),
        ("--cameras", args.cameras.unwrap_or(1) as u64, 1, 64),
        ("--occluders", args.occluders as u64, 0, 1000),
        ("--frame-step", args.frame_step as u64, 1, 1000),
    ];
    for (name, value, lo, hi) in bounds {
        if !(lo..=hi).contains(&value) {
            bail!("{name} {value}: must be {lo} to {hi}");
        }
    }
    let mut cameras = Vec::new();
    for p in &args.calibrations {
        cameras.push(TsaiCamera::from_xml_file(p).with_context(|| format!("--calibrations {}", p.display()))?);
    }
    if cameras.is_empty() && args.cameras.is_none() && args.s2l2_twin {
        for file in &PETS2009_CALIBRATIONS[..3] {
            cameras.push(file.camera().with_context(|| file.source())?);
        }
    }
    if cameras.is_empty() && args.cameras.is_none() {
        bail!("give the cameras: --calibrations A.xml,B.xml,... or --cameras C");
    }
    let motion = if args.s2l2_twin {
        Some((
            PETS2009_S2L2_GT.tracks().with_context(|| PETS2009_S2L2_GT.source())?,
            PETS2009_S2L2_GT.source(),
        ))
    } else if let Some(gt) = &args.from_gt {
        let (table, _) = read_tracks(gt).with_context(|| format!("--from-gt {}", gt.display()))?;
        Some((table, gt.display().to_string()))
    } else {
        None
    };
    let (trajectories, area, occluders) = if let Some((table, source)) = motion {
        let table = if table.has_ground() {
            table
        } else {
            let calib = args
                .gt_calibration
                .as_ref()
                .or(args.calibrations.first())
                .with_context(|| {
                    format!("--from-gt {source}: its boxes need --gt-calibration to be placed on the ground")
                })?;
            let cam =
                TsaiCamera::from_xml_file(calib).with_context(|| format!("--gt-calibration {}", calib.display()))?;
            feet_on_ground(&table, &cam).0
        };
        let t = from_ground_table(&table, &source, args.frames, args.fps)?;
        if let Some(f) = args.frames.filter(|&f| f > t.frames) {
            bail!("--frames {f}: {source} has people in frames 1-{} only", t.frames);
        }
        let area = Area::bounding(t.positions());
        let occluders = place_occluders(&area, args.occluders, args.seed);
        (t, area, occluders)
    } else {
        let count = args
            .crowd
            .context("give the motion: --s2l2-twin, --from-gt FILE or --crowd N")?;
        if !(args.area.is_finite() && args.area >= 4.0) {
            bail!("--area {}: the area must be at least 4 m across", args.area);
        }
        let area = Area::square(args.area);
        let occluders = place_occluders(&area, args.occluders, args.seed);
        let spec = CrowdSpec {
            count,
            area,
            frames: args.frames.unwrap_or(300),
            fps: args.fps,
            seed: args.seed,
        };
        (simulate_crowd(&spec, &occluders)?, area, occluders)
    };
    let trajectories = if args.frame_step > 1 {
        trajectories.every(args.frame_step)
    } else {
        trajectories
    };
    if trajectories.frames == 0 {
        bail!("--frames 0: nothing to render");
    }
    if let Some(c) = args.cameras {
        let half_diag = 0.5 * (area.x1 - area.x0).hypot(area.y1 - area.y0);
        cameras = ring(&RingSpec {
            count: c,
            area,
            distance_m: args.camera_distance.unwrap_or(half_diag + 6.0),
            height_m: args.camera_height,
            tilt_deg: args.camera_tilt,
            width: args.width,
            height: args.height,
        })?;
    }
    let mut provenance = vec![format!(
        "written by crowdtrack {}",
        std::env::args().skip(1).collect::<Vec<_>>().join(" ")
    )];
    provenance.push(format!("seed {}; occluders (x, y metres): {}", args.seed, {
        let list: Vec<String> = occluders.iter().map(|o| format!("({:.2}, {:.2})", o.x, o.y)).collect();
        list.join(", ")
    }));
    let spec = SequenceSpec {
        name: synth::sequence::default_name(&args.out),
        cameras,
        trajectories,
        area,
        occluders,
        seed: args.seed,
        sensor: SensorOptions {
            noise: args.noise,
            blur: args.blur,
        },
        jpeg_quality: args.jpeg_quality,
        provenance,
    };
    let total = spec.trajectories.frames as u64 * spec.cameras.len() as u64;
    let bar = indicatif::ProgressBar::new(total).with_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} rendering {pos}/{len} frames [{bar:30}] {per_sec} eta {eta}",
        )
        .unwrap()
        .progress_chars("=> "),
    );
    if !progress {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let summary =
        write_sequence(&spec, &args.out, &|n| bar.inc(n)).with_context(|| format!("--out {}", args.out.display()))?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    let report = Report {
        out: args.out.clone(),
        manifest: args.out.join("sequence.toml"),
        frames: summary.frames,
        views: summary
            .views
            .iter()
            .map(|v| ViewReport {
                name: v.name.clone(),
                boxes: v.boxes,
                half_visible: v.half_visible,
                hidden: v.hidden,
                mean_visibility: v.mean_visibility,
            })
            .collect(),
        people: summary.people,
        ground_rows: summary.ground_rows,
        seconds,
        frames_per_second: total as f64 / seconds,
    };
    Ok(report)
}

/// The per-view table and a summary line.
pub fn print_report(report: &Report) {
    let mut t = crate::report::table(&["view", "boxes", "visibility >= 0.5", "fully hidden", "mean visibility"]);
    for v in &report.views {
        t.add_row(vec![
            v.name.clone(),
            v.boxes.to_string(),
            v.half_visible.to_string(),
            v.hidden.to_string(),
            format!("{:.3}", v.mean_visibility),
        ]);
    }
    println!("{t}");
    println!(
        "{} frames x {} views, {} people, in {:.1} s ({:.1} frames/s) -> {}",
        report.frames,
        report.views.len(),
        report.people,
        report.seconds,
        report.frames_per_second,
        report.manifest.display()
    );
}
