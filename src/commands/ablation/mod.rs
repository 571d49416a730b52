//! `crowdtrack ablation`: the seed paper's experiment, reproducible. For each seed (and each
//! frame step: the twin rendered from every k-th frame of the motion) it renders the S2.L2
//! twin (views 1-3), runs the multi-view pipeline with each crowd-simulator variant (ORCA,
//! none, constant velocity) under automatic correspondence and, at the full rate, under the
//! paper's protocol (trackers on views 1 and 2 started from the annotations), scores every run
//! on the ground plane against the twin's truth, and prints per frame rate the scores, the
//! paired differences between variants with their 95% intervals, and the paper's two tables
//! with ours beside them; writes results.json and charts.

mod peer;
mod stats;
mod summary;
mod tables;

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate, feet_accuracy};
use crowdtrack_shared::geometry::TsaiCamera;
use crowdtrack_shared::sequence::SequenceManifest;
use serde::Serialize;

use super::demo::{GroundScores, check_stage_binaries, final_tracks, ground_scores, run_pipeline};
use super::synth::{SynthArgs, render};
use crate::pictures::{ChartSeries, RateSeries, draw_ablation_chart, draw_frame_rate_chart};
use summary::{Paired, SeedSplit, Summary, pair, summarise};

pub const EXAMPLES: &str = "\
Examples:
  crowdtrack ablation --seeds 5 --out runs/ablation
  crowdtrack ablation --seeds 2 --frames 200 --variants orca,none --out runs/ablation-short
  crowdtrack ablation --seeds 5 --no-paper-protocol --json
  crowdtrack ablation --seeds 10 --frame-steps 1,2,3,4 --out runs/ablation-rates
  crowdtrack ablation --seeds 10 --first-seed 11 --frame-steps 3 --no-paper-protocol \
      --peer-command 'scripts/peer-bytetrack.sh {twin} {detections} {out} --fps {fps}'

Per seed s, DIR/seed-s/twin/ holds the twin, DIR/seed-s/<run>/ each run (revised_tracks.csv,
the tracks scored; tracks.csv, the live ones; per-view fused boxes, latency.json, logs), DIR/seed-s/detector-cache/ the detections every run of that
twin shares (the detector runs once per seed). DIR/results.json has every score, DIR/ablation.png
the chart. With --frame-steps K,..., each step k > 1 has its own DIR/every-k/seed-s/ (the twin
from every k-th frame of the motion, at 7/k frames/s), DIR/ablation-every-k.png its chart and
DIR/frame-rates.png the scores against the frame rate. A twin already rendered in DIR and the detection cache are reused (the cache is keyed
by the frames' pixels and the detector's settings); every pipeline runs again. With
--tuned-seeds (default 1-10, the seeds the defaults were chosen on) the tables show the tuning
seeds and the others (report) apart as well as together. With
--peer-command, an outside tracker runs on each twin too (DIR/.../seed-s/peer/) and is scored
and paired with the variants as `peer`. Its placeholders: {twin} (the twin's folder), {detections}
(a folder of <view>.txt, the pipelines' HOG detections as person boxes in MOTChallenge rows),
{fps} (the twin's frame rate), {out} (the frame,id,x,y CSV in metres it must write).";

/// The paper's figures (Jin & Bhanu, Tables I and II).
const PAPER_FEET_WITH: [f64; 3] = [0.869, 0.871, 0.823];
const PAPER_FEET_WITHOUT: [f64; 3] = [0.764, 0.777, 0.725];
const PAPER_MOTP: [f64; 2] = [0.571, 0.592];
const PAPER_MOTA: [f64; 2] = [0.319, 0.0979];

/// What fills the crowd-sim role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// The paper: ORCA from sampled desired velocities (Sec. III.B).
    Orca,
    /// No simulator: the paper's "without crowd simulator" (delta = 0).
    None,
    /// Every sample at the constant-velocity prediction.
    ConstantVelocity,
    /// Not a crowd-sim variant: the outside tracker of --peer-command.
    #[value(skip)]
    Peer,
}

impl Variant {
    fn name(self) -> &'static str {
        match self {
            Variant::Orca => "orca",
            Variant::None => "none",
            Variant::ConstantVelocity => "constant-velocity",
            Variant::Peer => "peer",
        }
    }

    /// The crowd-sim stage's arguments; none for the peer, which is no pipeline.
    fn crowd_sim_args(self) -> Option<&'static str> {
        match self {
            Variant::Orca => Some("--model orca --samples 200"),
            Variant::None => Some("--model none"),
            Variant::ConstantVelocity => Some("--model constant-velocity --samples 200"),
            Variant::Peer => None,
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct AblationArgs {
    /// Twins to render and track (seeds 1..=N, from --first-seed).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub seeds: u64,
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Frames of each twin (S2.L2 has 436).
    #[arg(long, default_value_t = 436, value_parser = clap::value_parser!(u32).range(8..=436))]
    pub frames: u32,
    /// Crowd-simulator variants to compare.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "orca,none,constant-velocity"
    )]
    pub variants: Vec<Variant>,
    /// Frame steps: per step k the twin is rendered from every k-th frame of the motion
    /// (--frames counts the motion's frames), so the same walks are seen at 7/k frames/s.
    #[arg(long, value_delimiter = ',', default_value = "1", value_parser = clap::value_parser!(u32).range(1..=20))]
    pub frame_steps: Vec<u32>,
    /// Skip the paper's protocol (trackers on views 1 and 2 started from the annotations; run
    /// at frame step 1 only).
    #[arg(long)]
    pub no_paper_protocol: bool,
    /// Also run this outside tracker on every twin (through `sh -c`), scored and paired with
    /// the variants as `peer`. Placeholders: {twin}, {detections}, {fps}, {out} (listed below).
    #[arg(long, value_name = "COMMAND")]
    pub peer_command: Option<String>,
    /// The seeds the defaults were chosen on (comma-separated seeds and ranges); runs of these
    /// are summarised apart ("tuning") from the others ("report"). 1-10: the S2.L2 twins the
    /// fuser's and crowd-sim's settings were chosen on.
    #[arg(long, value_name = "SEEDS", default_value = "1-10", value_parser = parse_seeds)]
    pub tuned_seeds: SeedList,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "runs/ablation")]
    pub out: PathBuf,
    /// Service prefix of the runs, each suffixed with its number (default: unique per run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Print the results as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One run's scores under the paper's protocol.
#[derive(Clone, Debug, Serialize)]
pub struct PaperScores {
    /// Eq. 15 with r = the pedestrian radius: MOTA, and MOTP as the paper's percentage.
    pub mota: f64,
    pub motp: f64,
    /// Eq. 14 per view (views 1-3), pooled over the people tracked in that view.
    pub feet_area: Vec<f64>,
}

/// Seeds, as `--tuned-seeds` lists them.
#[derive(Clone, Debug, Default)]
pub struct SeedList(Vec<std::ops::RangeInclusive<u64>>);

impl SeedList {
    fn contains(&self, seed: u64) -> bool {
        self.0.iter().any(|r| r.contains(&seed))
    }
}

/// `1-10,15`: seeds and inclusive ranges; empty for none.
fn parse_seeds(text: &str) -> Result<SeedList, String> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let num = |t: &str| {
            t.trim()
                .parse::<u64>()
                .map_err(|_| format!("{part:?} is not a seed or a range like 1-10"))
        };
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (num(a)?, num(b)?),
            None => (num(part)?, num(part)?),
        };
        if a > b {
            return Err(format!("{part:?}: the range runs backwards"));
        }
        out.push(a..=b);
    }
    Ok(SeedList(out))
}

#[derive(Clone, Debug, Serialize)]
struct RunResult {
    seed: u64,
    /// Whether the defaults were chosen on this seed (`--tuned-seeds`).
    tuned: bool,
    /// The twin shows every `frame_step`-th frame of the motion, at `fps` frames per second.
    frame_step: u32,
    fps: f64,
    variant: Variant,
    /// `automatic` or `paper`.
    protocol: &'static str,
    dir: PathBuf,
    frames_per_s: f64,
    frames_dropped: u64,
    /// Scores of the final (revised) tracks ...
    ground: GroundScores,
    /// ... and of the live ones.
    live: GroundScores,
    #[serde(skip_serializing_if = "Option::is_none")]
    paper: Option<PaperScores>,
}

#[derive(Serialize)]
struct Results {
    frames: u32,
    seeds: Vec<u64>,
    frame_steps: Vec<u32>,
    runs: Vec<RunResult>,
    /// Mean and standard deviation over seeds per frame step, protocol and variant.
    summary: Vec<Summary>,
    /// Per frame step, each pair of automatic-correspondence variants compared seed by seed.
    paired: Vec<Paired>,
}

/// The multi-view pipeline with `variant` in the crowd-sim role, the detector caching into
/// `cache`, and under the paper's protocol only views 1-2 with annotated starts.
fn pipeline_text(variant: Variant, cache: &Path, paper: bool) -> anyhow::Result<String> {
    let mut text = crate::launcher::builtin::MULTIVIEW.to_string();
    let mut replace = |from: &str, to: &str| -> anyhow::Result<()> {
        if !text.contains(from) {
            bail!("the built-in multi-view pipeline has no `{from}`");
        }
        text = text.replace(from, to);
        Ok(())
    };
    let Some(crowd_sim) = variant.crowd_sim_args() else {
        bail!("{} is not a pipeline variant", variant.name());
    };
    replace("--model orca --samples 200", crowd_sim)?;
    replace(
        "--nms-overlap min-area",
        &format!(
            "--nms-overlap min-area --cache {}",
            shlex::try_quote(&cache.to_string_lossy())?
        ),
    )?;
    if paper {
        replace("--hog-windows", "--hog-windows --init-from-annotations")?;
        replace("--out {out}", "--out {out} --correspondence annotations")?;
        replace("max_in_flight", "views = [\"View_001\", \"View_002\"]\nmax_in_flight")?;
    }
    Ok(text)
}

/// Runs one pipeline into `dir`; returns its frames per second and inputs dropped.
fn run_once(text: &str, sequence: &Path, dir: &Path, prefix: Option<String>) -> anyhow::Result<(f64, u64)> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let pipeline = dir.join("pipeline.toml");
    std::fs::write(&pipeline, text).with_context(|| format!("writing {}", pipeline.display()))?;
    let summary = run_pipeline(Some(&pipeline), sequence, dir, prefix, true)?;
    Ok((summary.latency.frames_per_s, summary.latency.frames_dropped))
}

/// Eq. 15 MOTA/MOTP and Eq. 14 per view of a paper-protocol run.
fn paper_scores(manifest: &SequenceManifest, tracks: &Path) -> anyhow::Result<PaperScores> {
    let (gt, _) = read_tracks(manifest.ground_truth.as_ref().context("the twin has no ground truth")?)?;
    let (hyp, _) = read_tracks(tracks)?;
    let m = evaluate(
        &gt,
        &hyp,
        &Measure::PaperRadius {
            radius_m: manifest.pedestrian_radius_m,
        },
        &EvalOptions::default(),
    )?;
    let mut feet_area = Vec::new();
    for view in &manifest.views {
        let boxes = view
            .annotations
            .as_ref()
            .with_context(|| format!("view {} has no annotations", view.name))?;
        let (boxes, _) = read_tracks(boxes)?;
        let cam = TsaiCamera::from_xml_file(&view.calibration)?;
        feet_area.push(feet_accuracy(&boxes, &hyp, &cam).pooled);
    }
    Ok(PaperScores {
        mota: m.mota,
        motp: m.motp,
        feet_area,
    })
}

/// The S2.L2 twin of `seed` from every `step`-th of the motion's first `frames` frames, rendered
/// into `dir` unless it is there already; returns its manifest.
fn twin_every(
    dir: &Path,
    frames: u32,
    seed: u64,
    step: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<SequenceManifest> {
    let manifest_path = dir.join("sequence.toml");
    let expected = frames.div_ceil(step);
    if let Ok(m) = SequenceManifest::load(&manifest_path)
        && m.last_frame == expected
    {
        return Ok(m);
    }
    bar.set_message(format!("seed {seed}: rendering the twin (every {step})"));
    let mut synth = SynthArgs::s2l2_twin(dir.to_path_buf(), frames, seed);
    synth.frame_step = step;
    render(&synth, false)?;
    Ok(SequenceManifest::load(&manifest_path)?)
}

/// Where the runs of `seed` at frame step `step` go.
fn seed_dir(out: &Path, step: u32, seed: u64) -> PathBuf {
    if step == 1 {
        out.join(format!("seed-{seed}"))
    } else {
        out.join(format!("every-{step}")).join(format!("seed-{seed}"))
    }
}

pub fn run(args: &AblationArgs) -> anyhow::Result<()> {
    check_stage_binaries()?;
    if args.variants.is_empty() {
        bail!("--variants names no variant");
    }
    let mut steps = args.frame_steps.clone();
    steps.sort_unstable();
    steps.dedup();
    if let Some(&k) = steps.iter().find(|&&k| args.frames / k < 8) {
        bail!(
            "--frame-steps {k}: {} frames of motion leave fewer than 8 frames",
            args.frames
        );
    }
    let seeds: Vec<u64> = (args.first_seed..args.first_seed + args.seeds).collect();
    let mut runs = Vec::new();
    let paper_variants: Vec<Variant> = args
        .variants
        .iter()
        .copied()
        .filter(|v| matches!(v, Variant::Orca | Variant::None))
        .collect();
    let paper_at = |step: u32| !args.no_paper_protocol && step == 1;
    let per_seed: usize = steps
        .iter()
        .map(|&k| {
            args.variants.len()
                + usize::from(args.peer_command.is_some())
                + if paper_at(k) { paper_variants.len() } else { 0 }
        })
        .sum();
    let bar = indicatif::ProgressBar::new((seeds.len() * per_seed) as u64).with_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} runs, eta {eta}")
            .unwrap()
            .progress_chars("=> "),
    );
    if args.json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    for &step in &steps {
        for &seed in &seeds {
            let seed_dir = seed_dir(&args.out, step, seed);
            let twin_dir = seed_dir.join("twin");
            let manifest = twin_every(&twin_dir, args.frames, seed, step, &bar)?;
            let manifest_path = twin_dir.join("sequence.toml");
            let cache = seed_dir.join("detector-cache");
            let mut plan: Vec<(Variant, bool)> = args.variants.iter().map(|&v| (v, false)).collect();
            if paper_at(step) {
                plan.extend(paper_variants.iter().map(|&v| (v, true)));
            }
            for (variant, paper) in plan {
                let name = format!("{}{}", if paper { "paper-" } else { "" }, variant.name());
                bar.set_message(format!("seed {seed}, every {step}: {name}"));
                let dir = seed_dir.join(&name);
                let prefix = args.prefix.as_ref().map(|p| format!("{p}_{}", runs.len()));
                let (fps, dropped) = run_once(&pipeline_text(variant, &cache, paper)?, &manifest_path, &dir, prefix)
                    .with_context(|| format!("seed {seed}, frame step {step}, run {name}"))?;
                let truth = twin_dir.join("ground_truth.csv");
                let tracks = final_tracks(&dir);
                let ground = GroundScores::of(&ground_scores(&truth, &tracks)?);
                let live = GroundScores::of(&ground_scores(&truth, &dir.join("tracks.csv"))?);
                let paper_scores = if paper {
                    Some(paper_scores(&manifest, &tracks)?)
                } else {
                    None
                };
                runs.push(RunResult {
                    seed,
                    tuned: args.tuned_seeds.contains(seed),
                    frame_step: step,
                    fps: manifest.fps,
                    variant,
                    protocol: if paper { "paper" } else { "automatic" },
                    dir,
                    frames_per_s: fps,
                    frames_dropped: dropped,
                    ground,
                    live,
                    paper: paper_scores,
                });
                bar.inc(1);
            }
            if let Some(command) = &args.peer_command {
                bar.set_message(format!("seed {seed}, every {step}: peer"));
                let dir = seed_dir.join("peer");
                let run = peer::PeerRun {
                    twin_dir: &twin_dir,
                    manifest: &manifest,
                    detections_of: &seed_dir.join(args.variants[0].name()),
                    dir: &dir,
                };
                let (tracks, frames_per_s) = peer::run_peer(command, &run)
                    .with_context(|| format!("seed {seed}, frame step {step}, the peer"))?;
                let ground = GroundScores::of(&ground_scores(&twin_dir.join("ground_truth.csv"), &tracks)?);
                runs.push(RunResult {
                    seed,
                    tuned: args.tuned_seeds.contains(seed),
                    frame_step: step,
                    fps: manifest.fps,
                    variant: Variant::Peer,
                    protocol: "automatic",
                    dir,
                    frames_per_s,
                    frames_dropped: 0,
                    live: ground.clone(),
                    ground,
                    paper: None,
                });
                bar.inc(1);
            }
        }
    }
    let mut compared = args.variants.clone();
    if args.peer_command.is_some() {
        compared.push(Variant::Peer);
    }
    bar.finish_and_clear();
    let results = Results {
        frames: args.frames,
        seeds: seeds.clone(),
        frame_steps: steps.clone(),
        summary: summarise(&runs, &steps, &compared),
        paired: pair(&runs, &steps, &compared),
        runs,
    };
    std::fs::create_dir_all(&args.out)?;
    let json_path = args.out.join("results.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&results)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    draw_charts(&results, &args.out)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
        return Ok(());
    }
    tables::print_tables(&results, &args.out);
    Ok(())
}

/// One bar chart per frame step (`ablation.png` at step 1, `ablation-every-k.png` else) and,
/// with several steps, the scores against the frame rate (`frame-rates.png`).
fn draw_charts(results: &Results, out: &Path) -> anyhow::Result<()> {
    for &step in &results.frame_steps {
        let series: Vec<ChartSeries> = results
            .summary
            .iter()
            .filter(|s| s.frame_step == step && s.seeds == SeedSplit::All)
            .map(|s| {
                let of = results
                    .runs
                    .iter()
                    .filter(|r| r.frame_step == step && r.protocol == s.protocol && r.variant == s.variant);
                ChartSeries {
                    variant: format!(
                        "{}{}",
                        if s.protocol == "paper" { "paper: " } else { "" },
                        s.variant.name()
                    ),
                    mota: of.clone().map(|r| r.ground.mota).collect(),
                    idf1: of.map(|r| r.ground.idf1).collect(),
                }
            })
            .collect();
        let fps = results
            .summary
            .iter()
            .find(|s| s.frame_step == step)
            .map_or(0.0, |s| s.fps);
        let name = if step == 1 {
            "ablation.png".to_string()
        } else {
            format!("ablation-every-{step}.png")
        };
        draw_ablation_chart(
            &series,
            &format!(
                "S2.L2 twin, {} frames of motion at {fps:.2} frames/s, {} seed(s): ground plane within 1 m",
                results.frames,
                results.seeds.len()
            ),
            &out.join(name),
        )?;
    }
    if results.frame_steps.len() > 1 {
        let mut variants: Vec<Variant> = Vec::new();
        for s in results.summary.iter().filter(|s| s.protocol == "automatic") {
            if !variants.contains(&s.variant) {
                variants.push(s.variant);
            }
        }
        let series: Vec<RateSeries> = variants
            .iter()
            .map(|&v| {
                let points = |f: &dyn Fn(&RunResult) -> f64| -> Vec<(f64, f64)> {
                    results
                        .runs
                        .iter()
                        .filter(|r| r.protocol == "automatic" && r.variant == v)
                        .map(|r| (r.fps, f(r)))
                        .collect()
                };
                RateSeries {
                    variant: v.name().to_string(),
                    mota: points(&|r| r.ground.mota),
                    idf1: points(&|r| r.ground.idf1),
                }
            })
            .collect();
        draw_frame_rate_chart(
            &series,
            &format!(
                "S2.L2 twin, {} frames of motion, {} seed(s): ground plane within 1 m",
                results.frames,
                results.seeds.len()
            ),
            &out.join("frame-rates.png"),
        )?;
    }
    Ok(())
}
