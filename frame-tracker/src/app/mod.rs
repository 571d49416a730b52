//! The subcommands.

pub mod bench;
pub mod stage;
pub mod track;

use anyhow::Context;
use frame_tracker::TrackerConfig;
use frame_tracker::config::Assignment;

/// Options every subcommand shares: a config file and the few parameters worth a flag.
#[derive(Debug, clap::Args)]
pub struct ConfigArgs {
    /// TOML file overriding any tracker parameter (see frame-tracker/src/config.rs).
    #[arg(long, value_name = "TOML")]
    pub config: Option<std::path::PathBuf>,
    /// Detection assignment: the paper's greedy strategy or the exact Hungarian one.
    #[arg(long, value_enum)]
    pub assignment: Option<Assignment>,
    /// Particles per target.
    #[arg(long)]
    pub particles: Option<usize>,
    /// Ignore detections scoring below this.
    #[arg(long, allow_negative_numbers = true)]
    pub min_score: Option<f32>,
    /// Seed of every random draw.
    #[arg(long)]
    pub seed: Option<u64>,
}

impl ConfigArgs {
    pub fn config(&self) -> anyhow::Result<TrackerConfig> {
        let mut c = match &self.config {
            Some(p) => {
                let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
                TrackerConfig::from_toml(&text, &p.display().to_string()).map_err(anyhow::Error::msg)?
            }
            None => TrackerConfig::default(),
        };
        if let Some(a) = self.assignment {
            c.assignment = a;
        }
        if let Some(n) = self.particles {
            anyhow::ensure!(n > 0, "--particles must be at least 1");
            c.particles = n;
        }
        if let Some(s) = self.min_score {
            c.min_detection_score = s;
        }
        if let Some(s) = self.seed {
            c.seed = s;
        }
        c.validate().map_err(|e| anyhow::anyhow!("tracker settings: {e}"))?;
        Ok(c)
    }
}
