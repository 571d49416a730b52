//! `crowdtrack cleanup`: removes the shared-memory files of crowdtrack runs whose launcher died
//! (every iceoryx2 node of the run dead); live runs and other programs' files are left alone.

use std::time::Duration;

use crowdtrack_shared::transport::{RunState, remove_dead_run, scan_runs};
use serde::Serialize;

/// Examples shown by `crowdtrack cleanup --help`.
pub const EXAMPLES: &str = "\
Examples:
  crowdtrack cleanup --dry-run
  crowdtrack cleanup
  crowdtrack cleanup --json

A run is dead when every iceoryx2 node of it is dead (its processes were killed), or when it
has no node at all and none of its files changed for --min-idle seconds. `crowdtrack run`
does the same at its start, so a killed run's files go with the next run.";

#[derive(Debug, clap::Args)]
pub struct CleanupArgs {
    /// List what would be removed, remove nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// A run with no iceoryx2 node counts as dead once its files are this many seconds old.
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    pub min_idle: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row {
    prefix: String,
    state: RunState,
    files: usize,
    bytes: u64,
    alive_nodes: usize,
    dead_nodes: usize,
    removed: usize,
}

pub fn run(args: &CleanupArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.min_idle.is_finite() && (0.0..=86_400.0 * 365.0).contains(&args.min_idle),
        "--min-idle {}: must be 0 to a year of seconds",
        args.min_idle
    );
    let min_idle = Duration::from_secs_f64(args.min_idle);
    let rows: Vec<Row> = scan_runs()
        .into_iter()
        .map(|r| {
            let state = r.state(min_idle);
            let removed = if state == RunState::Dead && !args.dry_run {
                remove_dead_run(&r)
            } else {
                0
            };
            Row {
                prefix: r.prefix.clone(),
                state,
                files: r.files.len(),
                bytes: r.bytes,
                alive_nodes: r.alive_nodes,
                dead_nodes: r.dead_nodes,
                removed,
            }
        })
        .collect();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED)
        .set_header(vec![
            "run prefix",
            "state",
            "files",
            "MB",
            "nodes alive / dead",
            "removed",
        ]);
    for r in &rows {
        t.add_row(vec![
            r.prefix.clone(),
            format!("{:?}", r.state).to_lowercase(),
            r.files.to_string(),
            format!("{:.1}", r.bytes as f64 / 1e6),
            format!("{} / {}", r.alive_nodes, r.dead_nodes),
            if args.dry_run && r.state == RunState::Dead {
                "(dry run)".into()
            } else {
                r.removed.to_string()
            },
        ]);
    }
    let dead = rows.iter().filter(|r| r.state == RunState::Dead).count();
    if rows.is_empty() {
        println!("no iceoryx2 files of any run");
    } else {
        println!("{t}");
        println!(
            "{dead} dead run(s){}; live, recent and foreign runs are left alone",
            if args.dry_run {
                " (dry run: nothing removed)"
            } else {
                " removed"
            }
        );
    }
    Ok(())
}
