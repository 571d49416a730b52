//! CLEAR-MOT and identity metrics computed as py-motmetrics 1.4.0 computes them, on image
//! boxes (IoU), ground-plane points (Euclidean) or the seed paper's radius-based distance
//! (Eq. 15), plus the paper's per-view feet-area accuracy (Eq. 14).
//!
//! The matching follows py-motmetrics' `MOTAccumulator.update` step for step: keep each
//! object's previous hypothesis while it is still within the threshold, solve the rest with
//! the linear sum assignment (the same Jonker-Volgenant variant as SciPy, so ties break the
//! same way), count a switch when an object's hypothesis changes, then misses and false
//! positives. IDF1 is the global min-cost identity assignment of Ristani et al.
//! [`evaluate_events`] also returns the events (py-motmetrics' `events` table), for pictures
//! of where the errors happen.

mod accumulator;
mod assignment;
mod evaluate;
mod events;
mod feet_area;
mod measure;
mod metrics;

pub use accumulator::MotAccumulator;
pub use assignment::match_min_cost;
pub use evaluate::{EvalError, EvalOptions, evaluate, evaluate_events};
pub use events::{MotEvent, MotEventKind};
pub use feet_area::{FeetAccuracy, PersonAccuracy, feet_accuracy};
pub use measure::Measure;
pub use metrics::MotMetrics;
