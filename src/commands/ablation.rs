//! `crowdtrack ablation`: the seed paper's experiment, reproducible. For each seed it renders
//! the S2.L2 twin (views 1-3), runs the multi-view pipeline with each crowd-simulator variant
//! (ORCA, none, constant velocity) under automatic correspondence and under the paper's
//! protocol (trackers on views 1 and 2 started from the annotations), scores every run on the
//! ground plane against the twin's truth, and prints the paper's two tables with ours beside
//! them; writes results.json and a chart.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::read_tracks;
use crowdtrack_shared::eval::{EvalOptions, Measure, evaluate, feet_accuracy};
use crowdtrack_shared::geometry::TsaiCamera;
use crowdtrack_shared::sequence::SequenceManifest;
use serde::Serialize;

use super::demo::{GroundScores, check_stage_binaries, final_tracks, ground_scores, run_pipeline, twin};
use crate::pictures::{ChartSeries, draw_ablation_chart};

pub const EXAMPLES: &str = "\
Examples:
  crowdtrack ablation --seeds 5 --out runs/ablation
  crowdtrack ablation --seeds 2 --frames 200 --variants orca,none --out runs/ablation-short
  crowdtrack ablation --seeds 5 --no-paper-protocol --json

Per seed s, DIR/seed-s/twin/ holds the twin, DIR/seed-s/<run>/ each run (revised_tracks.csv,
the tracks scored; tracks.csv, the live ones; per-view fused boxes, latency.json, logs), DIR/seed-s/detector-cache/ the detections every run of that
twin shares (the detector runs once per seed). DIR/results.json has every score, DIR/ablation.png
the chart. A twin already rendered in DIR and the detection cache are reused (the cache is keyed
by the frames' pixels and the detector's settings); every pipeline runs again.";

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
}

impl Variant {
    fn name(self) -> &'static str {
        match self {
            Variant::Orca => "orca",
            Variant::None => "none",
            Variant::ConstantVelocity => "constant-velocity",
        }
    }

    fn crowd_sim_args(self) -> &'static str {
        match self {
            Variant::Orca => "--model orca --samples 200",
            Variant::None => "--model none",
            Variant::ConstantVelocity => "--model constant-velocity --samples 200",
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
    /// Skip the paper's protocol (trackers on views 1 and 2 started from the annotations).
    #[arg(long)]
    pub no_paper_protocol: bool,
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

#[derive(Clone, Debug, Serialize)]
struct RunResult {
    seed: u64,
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
    runs: Vec<RunResult>,
    /// Mean and standard deviation over seeds per protocol and variant.
    summary: Vec<Summary>,
}

#[derive(Serialize)]
struct Summary {
    protocol: &'static str,
    variant: Variant,
    mota: Spread,
    idf1: Spread,
    identity_switches: Spread,
    /// The same of the live tracks (before the fuser's revision).
    live_mota: Spread,
    live_idf1: Spread,
    #[serde(skip_serializing_if = "Option::is_none")]
    paper_mota: Option<Spread>,
    #[serde(skip_serializing_if = "Option::is_none")]
    paper_motp: Option<Spread>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    feet_area: Vec<Spread>,
}

#[derive(Clone, Copy, Serialize)]
struct Spread {
    mean: f64,
    std: f64,
}

impl Spread {
    fn of(v: &[f64]) -> Spread {
        let n = v.len().max(1) as f64;
        let mean = v.iter().sum::<f64>() / n;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        Spread { mean, std: var.sqrt() }
    }

    fn percent(&self) -> String {
        format!("{:.1} ± {:.1}%", 100.0 * self.mean, 100.0 * self.std)
    }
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
    replace("--model orca --samples 200", variant.crowd_sim_args())?;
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

pub fn run(args: &AblationArgs) -> anyhow::Result<()> {
    check_stage_binaries()?;
    if args.variants.is_empty() {
        bail!("--variants names no variant");
    }
    let seeds: Vec<u64> = (args.first_seed..args.first_seed + args.seeds).collect();
    let mut runs = Vec::new();
    let paper_variants: Vec<Variant> = args
        .variants
        .iter()
        .copied()
        .filter(|v| matches!(v, Variant::Orca | Variant::None))
        .collect();
    let total = seeds.len()
        * (args.variants.len()
            + if args.no_paper_protocol {
                0
            } else {
                paper_variants.len()
            });
    let bar = indicatif::ProgressBar::new(total as u64).with_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} runs, eta {eta}")
            .unwrap()
            .progress_chars("=> "),
    );
    if args.json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    for &seed in &seeds {
        let seed_dir = args.out.join(format!("seed-{seed}"));
        let twin_dir = seed_dir.join("twin");
        let manifest_path = twin_dir.join("sequence.toml");
        let reuse = SequenceManifest::load(&manifest_path).is_ok_and(|m| m.last_frame == args.frames);
        if !reuse {
            bar.set_message(format!("seed {seed}: rendering the twin"));
            twin(&twin_dir, args.frames, seed, true)?;
        }
        let manifest = SequenceManifest::load(&manifest_path)?;
        let cache = seed_dir.join("detector-cache");
        let mut plan: Vec<(Variant, bool)> = args.variants.iter().map(|&v| (v, false)).collect();
        if !args.no_paper_protocol {
            plan.extend(paper_variants.iter().map(|&v| (v, true)));
        }
        for (variant, paper) in plan {
            let name = format!("{}{}", if paper { "paper-" } else { "" }, variant.name());
            bar.set_message(format!("seed {seed}: {name}"));
            let dir = seed_dir.join(&name);
            let prefix = args.prefix.as_ref().map(|p| format!("{p}_{}", runs.len()));
            let (fps, dropped) = run_once(&pipeline_text(variant, &cache, paper)?, &manifest_path, &dir, prefix)
                .with_context(|| format!("seed {seed}, run {name}"))?;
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
    }
    bar.finish_and_clear();
    let mut summary = Vec::new();
    for protocol in ["automatic", "paper"] {
        for &variant in &args.variants {
            let of: Vec<&RunResult> = runs
                .iter()
                .filter(|r| r.protocol == protocol && r.variant == variant)
                .collect();
            if of.is_empty() {
                continue;
            }
            let pick = |f: &dyn Fn(&RunResult) -> f64| Spread::of(&of.iter().map(|r| f(r)).collect::<Vec<_>>());
            let papers: Vec<&PaperScores> = of.iter().filter_map(|r| r.paper.as_ref()).collect();
            summary.push(Summary {
                protocol,
                variant,
                mota: pick(&|r| r.ground.mota),
                idf1: pick(&|r| r.ground.idf1),
                identity_switches: pick(&|r| r.ground.identity_switches as f64),
                live_mota: pick(&|r| r.live.mota),
                live_idf1: pick(&|r| r.live.idf1),
                paper_mota: (!papers.is_empty())
                    .then(|| Spread::of(&papers.iter().map(|p| p.mota).collect::<Vec<_>>())),
                paper_motp: (!papers.is_empty())
                    .then(|| Spread::of(&papers.iter().map(|p| p.motp).collect::<Vec<_>>())),
                feet_area: (0..papers.first().map_or(0, |p| p.feet_area.len()))
                    .map(|v| Spread::of(&papers.iter().map(|p| p.feet_area[v]).collect::<Vec<_>>()))
                    .collect(),
            });
        }
    }
    let results = Results {
        frames: args.frames,
        seeds: seeds.clone(),
        runs,
        summary,
    };
    std::fs::create_dir_all(&args.out)?;
    let json_path = args.out.join("results.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&results)?)
        .with_context(|| format!("writing {}", json_path.display()))?;
    let chart_path = args.out.join("ablation.png");
    let series: Vec<ChartSeries> = results
        .summary
        .iter()
        .map(|s| {
            let of = results
                .runs
                .iter()
                .filter(|r| r.protocol == s.protocol && r.variant == s.variant);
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
    draw_ablation_chart(
        &series,
        &format!(
            "S2.L2 twin, {} frames, {} seed(s): ground plane within 1 m",
            args.frames,
            seeds.len()
        ),
        &chart_path,
    )?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
        return Ok(());
    }
    print_tables(&results, &args.out);
    Ok(())
}

fn print_tables(results: &Results, out: &Path) {
    let table = |header: Vec<String>| {
        let mut t = comfy_table::Table::new();
        t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
        t.set_header(header);
        t
    };
    let seeds = results.seeds.len();
    println!(
        "S2.L2 twin (views 1-3), {} frames, {seeds} seed(s); mean ± standard deviation over seeds",
        results.frames
    );
    let mut t = table(
        [
            "automatic correspondence",
            "MOTA (1 m)",
            "IDF1",
            "identity switches",
            "live MOTA / IDF1",
        ]
        .map(String::from)
        .to_vec(),
    );
    for s in results.summary.iter().filter(|s| s.protocol == "automatic") {
        t.add_row(vec![
            s.variant.name().to_string(),
            s.mota.percent(),
            s.idf1.percent(),
            format!("{:.0} ± {:.0}", s.identity_switches.mean, s.identity_switches.std),
            format!("{} / {}", s.live_mota.percent(), s.live_idf1.percent()),
        ]);
    }
    println!("{t}");
    println!(
        "Scored: the fuser's revised tracks (identity decisions applied to the frames before them, written report_lag_frames late); live: the tracks as fused, frame by frame."
    );
    let paper: Vec<&Summary> = results.summary.iter().filter(|s| s.protocol == "paper").collect();
    let with = paper.iter().find(|s| s.variant == Variant::Orca);
    let without = paper.iter().find(|s| s.variant == Variant::None);
    if with.is_some() || without.is_some() {
        println!("The paper's protocol: trackers on views 1 and 2 started from the annotations, ids shared.");
        let mut t = table(
            ["Table I: feet-area accuracy (Eq. 14)", "View 1", "View 2", "View 3"]
                .map(String::from)
                .to_vec(),
        );
        let paper_row = |name: &str, v: [f64; 3]| {
            let mut row = vec![name.to_string()];
            row.extend(v.iter().map(|x| format!("{:.1}%", 100.0 * x)));
            row
        };
        t.add_row(paper_row("paper, with simulator", PAPER_FEET_WITH));
        t.add_row(paper_row("paper, without simulator", PAPER_FEET_WITHOUT));
        for (name, s) in [
            ("ours, with simulator (orca)", with),
            ("ours, without simulator", without),
        ] {
            if let Some(s) = s {
                let mut row = vec![name.to_string()];
                row.extend(s.feet_area.iter().map(Spread::percent));
                t.add_row(row);
            }
        }
        println!("{t}");
        let mut t = table(
            ["Table II", "MOTP (Eq. 15)", "MOTA (Eq. 15)"]
                .map(String::from)
                .to_vec(),
        );
        t.add_row(vec![
            "paper, with simulator".into(),
            format!("{:.1}%", 100.0 * PAPER_MOTP[0]),
            format!("{:.1}%", 100.0 * PAPER_MOTA[0]),
        ]);
        t.add_row(vec![
            "paper, without simulator".into(),
            format!("{:.1}%", 100.0 * PAPER_MOTP[1]),
            format!("{:.2}%", 100.0 * PAPER_MOTA[1]),
        ]);
        for (name, s) in [
            ("ours, with simulator (orca)", with),
            ("ours, without simulator", without),
        ] {
            if let Some(s) = s {
                t.add_row(vec![
                    name.to_string(),
                    s.paper_motp.map_or("-".into(), |m| m.percent()),
                    s.paper_mota.map_or("-".into(), |m| m.percent()),
                ]);
            }
        }
        println!("{t}");
    }
    println!(
        "results: {}, chart: {}",
        out.join("results.json").display(),
        out.join("ablation.png").display()
    );
}
