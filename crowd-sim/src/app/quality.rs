//! `crowd-sim quality`: how well each model predicts the next position on ground-plane tracks,
//! each prediction over the real interval to the next frame (frames / `--fps`).

use std::path::PathBuf;

use anyhow::Context;
use crowd_sim::models::Model;
use crowd_sim::orca::Vec2;
use crowd_sim::sampling::SamplingConfig;

#[derive(Debug, clap::Args)]
pub struct QualityArgs {
    /// Ground-plane tracks: MOT15 gt.txt with metres, or frame,id,x,y CSV.
    #[arg(long)]
    pub tracks: PathBuf,
    /// Frame rate of the tracks' frame numbers (PETS 2009: 7).
    #[arg(long, default_value_t = 7.0)]
    pub fps: f64,
    #[arg(long, default_value_t = 200, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10000))]
    pub samples: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &QualityArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.fps.is_finite() && args.fps > 0.0,
        "--fps {} is not positive",
        args.fps
    );
    let (table, _) = crowdtrack_shared::annotations::read_tracks(&args.tracks)
        .with_context(|| format!("reading {}", args.tracks.display()))?;
    if !table.has_ground() {
        anyhow::bail!("{} has no ground-plane positions", args.tracks.display());
    }
    let frames: Vec<(u32, Vec<(u32, Vec2)>)> = table
        .frames()
        .map(|(f, rows)| {
            (
                f,
                rows.iter()
                    .filter_map(|r| r.ground.map(|g| (r.id as u32, Vec2::new(g.x as f32, g.y as f32))))
                    .collect(),
            )
        })
        .collect();
    let config = SamplingConfig {
        fps: args.fps,
        samples: args.samples,
        ..SamplingConfig::default()
    };
    let results: Vec<_> = [Model::Orca, Model::ConstantVelocity]
        .into_iter()
        .map(|m| crowd_sim::quality::evaluate(m, config, args.seed, &frames))
        .collect();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
    } else {
        let mut t = comfy_table::Table::new();
        t.set_header(vec!["model", "predictions", "coverage", "mean error (m)", "ms/frame"]);
        for r in &results {
            t.add_row(vec![
                r.model.clone(),
                r.predictions.to_string(),
                format!("{:.1}%", 100.0 * r.coverage),
                format!("{:.3}", r.mean_error_m),
                format!("{:.2}", r.ms_per_frame),
            ]);
        }
        println!("{t}");
    }
    Ok(())
}
