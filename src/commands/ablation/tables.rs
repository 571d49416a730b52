//! The ablation's tables: per frame rate the scores of each variant and their paired
//! differences, then the paper's Tables I and II beside ours.

use std::path::Path;

use super::stats::Spread;
use super::summary::SeedSplit;
use super::{PAPER_FEET_WITH, PAPER_FEET_WITHOUT, PAPER_MOTA, PAPER_MOTP, Results, Summary, Variant};

fn table(header: &[&str]) -> comfy_table::Table {
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(header.iter().map(|h| h.to_string()).collect::<Vec<_>>());
    t
}

/// Prints every table and where the results went.
pub(super) fn print_tables(results: &Results, out: &Path) {
    let seeds = results.seeds.len();
    for &step in &results.frame_steps {
        let of_step: Vec<&Summary> = results.summary.iter().filter(|s| s.frame_step == step).collect();
        let fps = of_step.first().map_or(0.0, |s| s.fps);
        println!(
            "S2.L2 twin (views 1-3), {} frames of motion, every {step}: {fps:.2} frames/s, {seeds} seed(s); mean ± standard deviation over seeds",
            results.frames
        );
        let mut t = table(&[
            "automatic correspondence",
            "MOTA (1 m)",
            "IDF1",
            "identity switches",
            "live MOTA / IDF1",
        ]);
        for s in of_step.iter().filter(|s| s.protocol == "automatic") {
            t.add_row(vec![
                format!("{}{}", s.variant.name(), s.seeds.label()),
                s.mota.percent(),
                s.idf1.percent(),
                format!("{:.0} ± {:.0}", s.identity_switches.mean, s.identity_switches.std),
                format!("{} / {}", s.live_mota.percent(), s.live_idf1.percent()),
            ]);
        }
        println!("{t}");
        let paired: Vec<_> = results.paired.iter().filter(|p| p.frame_step == step).collect();
        if !paired.is_empty() {
            let mut t = table(&[
                "paired difference (points, 95% interval)",
                "MOTA",
                "IDF1",
                "live MOTA",
                "live IDF1",
            ]);
            for p in paired {
                t.add_row(vec![
                    format!(
                        "{} - {} ({} {}seeds)",
                        p.a.name(),
                        p.b.name(),
                        p.mota.n,
                        match p.seeds {
                            SeedSplit::All => "",
                            SeedSplit::Tuning => "tuning ",
                            SeedSplit::Report => "report ",
                        }
                    ),
                    p.mota.points(),
                    p.idf1.points(),
                    p.live_mota.points(),
                    p.live_idf1.points(),
                ]);
            }
            println!("{t}");
        }
    }
    println!(
        "Scored: the fuser's revised tracks (identity decisions applied to the frames before them, written report_lag_s late); live: the tracks as fused, frame by frame."
    );
    print_split(results);
    let paper: Vec<&Summary> = results
        .summary
        .iter()
        .filter(|s| s.protocol == "paper" && s.seeds == SeedSplit::All)
        .collect();
    let with = paper.iter().find(|s| s.variant == Variant::Orca);
    let without = paper.iter().find(|s| s.variant == Variant::None);
    if with.is_some() || without.is_some() {
        print_paper_tables(with.copied(), without.copied());
    }
    println!(
        "results: {}, charts: {}",
        out.join("results.json").display(),
        out.join("*.png").display()
    );
}

/// Which seeds chose the defaults and which report on them.
fn print_split(results: &Results) {
    let seeds = |tuned: bool| -> Vec<String> {
        let mut s: Vec<u64> = results
            .runs
            .iter()
            .filter(|r| r.tuned == tuned)
            .map(|r| r.seed)
            .collect();
        s.sort_unstable();
        s.dedup();
        s.iter().map(|s| s.to_string()).collect()
    };
    let (tuning, report) = (seeds(true), seeds(false));
    match (tuning.is_empty(), report.is_empty()) {
        (false, false) => println!(
            "Tuning seeds ({}) are those the defaults were chosen on: their figures are fit. Report seeds ({}) chose nothing: theirs are the method's.",
            tuning.join(", "),
            report.join(", ")
        ),
        (false, true) => println!(
            "Every seed here ({}) is one the defaults were chosen on (--tuned-seeds): these figures are fit to them. Report on others (e.g. --first-seed 11).",
            tuning.join(", ")
        ),
        _ => println!("No seed here chose a default (--tuned-seeds): these figures report the method."),
    }
}

/// Tables I and II of the paper with ours (the paper's protocol, at the full rate).
fn print_paper_tables(with: Option<&Summary>, without: Option<&Summary>) {
    println!("The paper's protocol: trackers on views 1 and 2 started from the annotations, ids shared.");
    let mut t = table(&["Table I: feet-area accuracy (Eq. 14)", "View 1", "View 2", "View 3"]);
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
    let mut t = table(&["Table II", "MOTP (Eq. 15)", "MOTA (Eq. 15)"]);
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
