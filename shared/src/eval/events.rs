//! An opt-in log of the matching's events, as py-motmetrics' `MOTAccumulator.events` table:
//! which truth object matched which hypothesis in which frame, and every switch, miss and
//! false positive. Pictures place error marks from it; `evaluate_events` records it, `evaluate` records
//! nothing and costs nothing extra.

/// What happened to a truth object or a hypothesis in one frame (py-motmetrics' event types,
/// without its RAW rows and its TRANSFER / ASCEND / MIGRATE refinements of switches).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MotEventKind {
    /// The object is matched to the same hypothesis as before (or to its first one).
    Match,
    /// The object is matched to a hypothesis other than its previous one.
    Switch,
    /// The object has no hypothesis within the threshold.
    Miss,
    /// The hypothesis has no object within the threshold.
    FalsePositive,
}

/// One event: `object` is set for all but false positives, `hyp` for all but misses, and
/// `distance` (the measure's cost of the pair) for matches and switches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotEvent {
    pub frame: u32,
    pub kind: MotEventKind,
    pub object: Option<i64>,
    pub hyp: Option<i64>,
    pub distance: Option<f64>,
}
