//! The ablation's summaries: per frame step, seed split, protocol and variant the mean and
//! spread over seeds, and every pair of variants compared seed by seed. Seeds the defaults were
//! chosen on (`--tuned-seeds`) are summarised apart from the others, so that a figure fit to
//! its seeds is never reported as the method's.

use serde::Serialize;

use super::stats::{PairedDifference, Spread};
use super::{PaperScores, RunResult, Variant};

/// Which of a run's seeds a summary covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SeedSplit {
    /// Every seed run.
    All,
    /// Seeds the defaults were chosen on (`--tuned-seeds`): fit, not reported.
    Tuning,
    /// Seeds no default was chosen on: the figures to report.
    Report,
}

impl SeedSplit {
    fn holds(self, r: &RunResult) -> bool {
        match self {
            SeedSplit::All => true,
            SeedSplit::Tuning => r.tuned,
            SeedSplit::Report => !r.tuned,
        }
    }

    /// How the tables name it.
    pub fn label(self) -> &'static str {
        match self {
            SeedSplit::All => "",
            SeedSplit::Tuning => ", tuning seeds",
            SeedSplit::Report => ", report seeds",
        }
    }
}

/// All seeds, and the tuning and report seeds apart when the runs have both.
fn splits(runs: &[RunResult]) -> Vec<SeedSplit> {
    let tuned = runs.iter().any(|r| r.tuned);
    let untuned = runs.iter().any(|r| !r.tuned);
    if tuned && untuned {
        vec![SeedSplit::All, SeedSplit::Tuning, SeedSplit::Report]
    } else {
        vec![SeedSplit::All]
    }
}

#[derive(Serialize)]
pub(super) struct Summary {
    pub frame_step: u32,
    /// Which seeds: all of them, or those the defaults were chosen on (tuning) or not (report).
    pub seeds: SeedSplit,
    pub fps: f64,
    pub protocol: &'static str,
    pub variant: Variant,
    pub mota: Spread,
    pub idf1: Spread,
    pub identity_switches: Spread,
    /// The same of the live tracks (before the fuser's revision).
    pub live_mota: Spread,
    pub live_idf1: Spread,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper_mota: Option<Spread>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper_motp: Option<Spread>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub feet_area: Vec<Spread>,
}

/// Variant `a` against variant `b` at one frame step: the paired differences of their scores
/// (a - b) over the seeds both ran.
#[derive(Serialize)]
pub(super) struct Paired {
    pub frame_step: u32,
    pub seeds: SeedSplit,
    pub a: Variant,
    pub b: Variant,
    pub mota: PairedDifference,
    pub idf1: PairedDifference,
    pub live_mota: PairedDifference,
    pub live_idf1: PairedDifference,
}

/// Mean and spread over seeds per frame step, protocol and variant.
pub(super) fn summarise(runs: &[RunResult], steps: &[u32], variants: &[Variant]) -> Vec<Summary> {
    let mut summary = Vec::new();
    for &step in steps {
        for split in splits(runs) {
            for protocol in ["automatic", "paper"] {
                for &variant in variants {
                    let of: Vec<&RunResult> = runs
                        .iter()
                        .filter(|r| {
                            r.frame_step == step && r.protocol == protocol && r.variant == variant && split.holds(r)
                        })
                        .collect();
                    if of.is_empty() {
                        continue;
                    }
                    let pick = |f: &dyn Fn(&RunResult) -> f64| Spread::of(&of.iter().map(|r| f(r)).collect::<Vec<_>>());
                    let papers: Vec<&PaperScores> = of.iter().filter_map(|r| r.paper.as_ref()).collect();
                    summary.push(Summary {
                        frame_step: step,
                        seeds: split,
                        fps: of[0].fps,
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
        }
    }
    summary
}

/// Per frame step, every pair of automatic-correspondence variants (in the order given: the
/// first named minus the later), differences taken seed by seed.
pub(super) fn pair(runs: &[RunResult], steps: &[u32], variants: &[Variant]) -> Vec<Paired> {
    let mut paired = Vec::new();
    for &step in steps {
        for split in splits(runs) {
            let scores = |v: Variant| -> Vec<&RunResult> {
                runs.iter()
                    .filter(|r| r.frame_step == step && r.protocol == "automatic" && r.variant == v && split.holds(r))
                    .collect()
            };
            for (i, &a) in variants.iter().enumerate() {
                for &b in &variants[i + 1..] {
                    let (ra, rb) = (scores(a), scores(b));
                    let d = |f: &dyn Fn(&RunResult) -> f64| {
                        PairedDifference::of(
                            &ra.iter().map(|r| f(r)).collect::<Vec<_>>(),
                            &rb.iter().map(|r| f(r)).collect::<Vec<_>>(),
                        )
                    };
                    if let (Some(mota), Some(idf1), Some(live_mota), Some(live_idf1)) = (
                        d(&|r| r.ground.mota),
                        d(&|r| r.ground.idf1),
                        d(&|r| r.live.mota),
                        d(&|r| r.live.idf1),
                    ) {
                        paired.push(Paired {
                            frame_step: step,
                            seeds: split,
                            a,
                            b,
                            mota,
                            idf1,
                            live_mota,
                            live_idf1,
                        });
                    }
                }
            }
        }
    }
    paired
}

#[cfg(test)]
mod tests {
    use super::super::{GroundScores, RunResult, Variant, parse_seeds};
    use super::*;

    fn run(seed: u64, tuned: bool, variant: Variant, mota: f64) -> RunResult {
        let g = GroundScores {
            mota,
            idf1: mota,
            motp_m: 0.2,
            precision: 0.9,
            recall: 0.8,
            identity_switches: 3,
            false_positives: 1,
            misses: 2,
        };
        RunResult {
            seed,
            tuned,
            frame_step: 1,
            fps: 7.0,
            variant,
            protocol: "automatic",
            dir: Default::default(),
            frames_per_s: 1.0,
            frames_dropped: 0,
            ground: g.clone(),
            live: g,
            paper: None,
        }
    }

    #[test]
    fn tuning_and_report_seeds_are_summarised_apart_and_together() {
        let tuned = parse_seeds("1-2").unwrap();
        let mut runs = Vec::new();
        for seed in 1..=4 {
            let t = tuned.contains(seed);
            // Fit seeds score high, the others low: the split must show it.
            runs.push(run(seed, t, Variant::Orca, if t { 0.9 } else { 0.5 }));
            runs.push(run(seed, t, Variant::None, if t { 0.8 } else { 0.5 }));
        }
        let s = summarise(&runs, &[1], &[Variant::Orca, Variant::None]);
        let orca = |split| {
            s.iter()
                .find(|x| x.variant == Variant::Orca && x.seeds == split)
                .unwrap()
                .mota
                .mean
        };
        assert!((orca(SeedSplit::All) - 0.7).abs() < 1e-12);
        assert!((orca(SeedSplit::Tuning) - 0.9).abs() < 1e-12);
        assert!((orca(SeedSplit::Report) - 0.5).abs() < 1e-12);
        let p = pair(&runs, &[1], &[Variant::Orca, Variant::None]);
        let gain = |split| p.iter().find(|x| x.seeds == split).unwrap().mota.mean;
        assert!((gain(SeedSplit::Tuning) - 0.1).abs() < 1e-12);
        assert!(gain(SeedSplit::Report).abs() < 1e-12);
        // Only tuned seeds: one summary per variant, over all of them.
        let only: Vec<RunResult> = runs.into_iter().filter(|r| r.tuned).collect();
        let s = summarise(&only, &[1], &[Variant::Orca, Variant::None]);
        assert_eq!(s.len(), 2);
        assert!(s.iter().all(|x| x.seeds == SeedSplit::All));
    }

    #[test]
    fn seed_lists_take_seeds_and_ranges_and_refuse_the_rest() {
        let s = parse_seeds("1-3, 7").unwrap();
        assert!(s.contains(1) && s.contains(3) && s.contains(7));
        assert!(!s.contains(4) && !s.contains(0));
        assert!(!parse_seeds("").unwrap().contains(1));
        assert!(parse_seeds("3-1").is_err());
        assert!(parse_seeds("a").unwrap_err().contains("\"a\""));
    }
}
