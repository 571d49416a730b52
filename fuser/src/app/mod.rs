//! The subcommands.

pub mod bench;
mod outputs;
pub mod stage;

use anyhow::Context;
use fuser::{Correspondence, FuserConfig};

/// Options every subcommand shares: a config file and the parameters worth a flag.
#[derive(Debug, clap::Args)]
pub struct ConfigArgs {
    /// TOML file overriding any fuser parameter (see fuser/src/config.rs).
    #[arg(long, value_name = "TOML")]
    pub config: Option<std::path::PathBuf>,
    /// Eq. 12's delta, the simulator's weight (default 2/23: the paper's 2 eta; 0: without
    /// the simulator).
    #[arg(long)]
    pub delta: Option<f64>,
    /// Eq. 11's standard deviation, metres.
    #[arg(long, value_name = "M")]
    pub sigma_sim: Option<f64>,
    /// How view tracks become pedestrians: `automatic` (ground-plane distance) or
    /// `annotations` (trackers started from the annotations share ids).
    #[arg(long, value_enum)]
    pub correspondence: Option<Correspondence>,
    /// Automatic correspondence: the link gate, metres.
    #[arg(long, value_name = "M")]
    pub link_gate: Option<f64>,
    /// Seed of every random draw.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The sequence's frame rate, frames per second: every time of the configuration is
    /// converted with it (the stage's default: the sequence manifest's `fps`; the bench's: 7,
    /// PETS 2009's).
    #[arg(long, value_name = "FPS")]
    pub fps: Option<f64>,
    /// Track everywhere the views see, ignoring the sequence manifest's `area`.
    #[arg(long)]
    pub everywhere: bool,
}

impl ConfigArgs {
    pub fn config(&self) -> anyhow::Result<FuserConfig> {
        let mut c = match &self.config {
            Some(p) => {
                let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
                FuserConfig::from_toml(&text, &p.display().to_string())?
            }
            None => FuserConfig::default(),
        };
        if let Some(d) = self.delta {
            c.delta = d;
        }
        if let Some(s) = self.sigma_sim {
            c.sigma_sim_m = s;
        }
        if let Some(k) = self.correspondence {
            c.correspondence = k;
        }
        if let Some(g) = self.link_gate {
            c.link_gate_m = g;
            c.keep_gate_m = c.keep_gate_m.max(g);
        }
        if let Some(s) = self.seed {
            c.seed = s;
        }
        if let Some(f) = self.fps {
            c.fps = f;
        }
        c.validate().context("fuser options")?;
        Ok(c)
    }
}
