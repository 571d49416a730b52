//! Frame-by-frame event accumulation, as py-motmetrics' `MOTAccumulator` does it.

use std::collections::{HashMap, HashSet};

use super::assignment::match_min_cost;
use super::events::{MotEvent, MotEventKind};
use super::metrics::MotMetrics;

/// Per ground-truth object: occurrences, frames tracked, and fragmentation state.
#[derive(Clone, Debug, Default)]
struct ObjectHistory {
    occurrences: u64,
    tracked: u64,
    fragmentations: u64,
    ever_tracked: bool,
    in_miss_run: bool,
}

impl ObjectHistory {
    fn tracked(&mut self) {
        self.occurrences += 1;
        self.tracked += 1;
        // A run of misses between two tracked frames is one fragmentation.
        if self.in_miss_run {
            self.fragmentations += 1;
            self.in_miss_run = false;
        }
        self.ever_tracked = true;
    }

    fn missed(&mut self) {
        self.occurrences += 1;
        if self.ever_tracked {
            self.in_miss_run = true;
        }
    }
}

/// Accumulates MATCH / SWITCH / MISS / FP events over frames and turns them into
/// [`MotMetrics`]. Feed it every frame in order with [`MotAccumulator::update`].
#[derive(Debug, Default)]
pub struct MotAccumulator {
    /// Object -> hypothesis of its latest match.
    object_to_hyp: HashMap<i64, i64>,
    /// Hypothesis -> object of its latest match (found by the assignment step).
    hyp_to_object: HashMap<i64, i64>,
    /// Objects matched at least once.
    matched_objects: HashSet<i64>,
    /// Hypotheses matched at least once.
    matched_hyps: HashSet<i64>,
    objects: HashMap<i64, ObjectHistory>,
    frames: u64,
    num_matches: u64,
    num_switches: u64,
    num_false_positives: u64,
    num_misses: u64,
    num_transfer: u64,
    num_ascend: u64,
    num_migrate: u64,
    num_predictions: u64,
    /// Distances of every MATCH and SWITCH, in event order.
    matched_distances: Vec<f64>,
    /// Identity counts: frames per object and per hypothesis, and frames in which a pair is
    /// within the threshold.
    object_frames: HashMap<i64, u64>,
    hyp_frames: HashMap<i64, u64>,
    pair_frames: HashMap<(i64, i64), u64>,
    // Scratch reused across frames.
    object_used: Vec<bool>,
    hyp_used: Vec<bool>,
    masked: Vec<f64>,
}

impl MotAccumulator {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one frame: ground-truth ids `objects`, hypothesis ids `hyps`, and their
    /// `objects.len() x hyps.len()` row-major distances, NaN where a pair is beyond the
    /// threshold.
    pub fn update(&mut self, objects: &[i64], hyps: &[i64], distances: &[f64]) {
        // The no-op sink compiles away: the default path records nothing.
        self.update_with(objects, hyps, distances, |_, _, _, _| {});
    }

    /// [`MotAccumulator::update`] that also appends the frame's events to `events`, in
    /// py-motmetrics' order (kept matches, assigned matches and switches, misses, false
    /// positives), each tagged with `frame`.
    pub fn update_logged(
        &mut self,
        frame: u32,
        objects: &[i64],
        hyps: &[i64],
        distances: &[f64],
        events: &mut Vec<MotEvent>,
    ) {
        self.update_with(objects, hyps, distances, |kind, object, hyp, distance| {
            events.push(MotEvent {
                frame,
                kind,
                object,
                hyp,
                distance,
            })
        });
    }

    /// The update itself; `log` hears every event (kind, object, hypothesis, distance).
    #[inline(always)]
    fn update_with(
        &mut self,
        objects: &[i64],
        hyps: &[i64],
        distances: &[f64],
        mut log: impl FnMut(MotEventKind, Option<i64>, Option<i64>, Option<f64>),
    ) {
        let (n, k) = (objects.len(), hyps.len());
        assert_eq!(distances.len(), n * k, "distance matrix is not objects x hyps");
        self.frames += 1;
        self.count_identities(objects, hyps, distances);

        self.object_used.clear();
        self.object_used.resize(n, false);
        self.hyp_used.clear();
        self.hyp_used.resize(k, false);

        if n > 0 && k > 0 {
            // 1. Keep last matches that are still within the threshold.
            for i in 0..n {
                let Some(&prev) = self.object_to_hyp.get(&objects[i]) else {
                    continue;
                };
                let Some(j) = (0..k).find(|&j| !self.hyp_used[j] && hyps[j] == prev) else {
                    continue;
                };
                let d = distances[i * k + j];
                if d.is_finite() {
                    self.object_used[i] = true;
                    self.hyp_used[j] = true;
                    self.matched_objects.insert(objects[i]);
                    self.matched_hyps.insert(hyps[j]);
                    self.record_match(objects[i], d, false);
                    log(MotEventKind::Match, Some(objects[i]), Some(hyps[j]), Some(d));
                }
            }
            // 2. Assign the rest at minimum total distance.
            self.masked.clear();
            self.masked.extend_from_slice(distances);
            for i in 0..n {
                for j in 0..k {
                    if self.object_used[i] || self.hyp_used[j] {
                        self.masked[i * k + j] = f64::NAN;
                    }
                }
            }
            for (i, j) in match_min_cost(n, k, &self.masked) {
                let (o, h) = (objects[i], hyps[j]);
                let d = self.masked[i * k + j];
                let is_switch = self.object_to_hyp.get(&o).is_some_and(|&prev| prev != h);
                if is_switch && !self.matched_hyps.contains(&h) {
                    self.num_ascend += 1;
                }
                if self.hyp_to_object.get(&h).is_some_and(|&prev| prev != o) {
                    if !self.matched_objects.contains(&o) {
                        self.num_migrate += 1;
                    }
                    self.num_transfer += 1;
                }
                self.matched_hyps.insert(h);
                self.matched_objects.insert(o);
                self.record_match(o, d, is_switch);
                let kind = if is_switch {
                    MotEventKind::Switch
                } else {
                    MotEventKind::Match
                };
                log(kind, Some(o), Some(h), Some(d));
                self.object_used[i] = true;
                self.hyp_used[j] = true;
                self.object_to_hyp.insert(o, h);
                self.hyp_to_object.insert(h, o);
            }
        }
        // 3. Unmatched objects are misses, 4. unmatched hypotheses false positives.
        for (i, &o) in objects.iter().enumerate() {
            if !self.object_used[i] {
                self.num_misses += 1;
                self.objects.entry(o).or_default().missed();
                log(MotEventKind::Miss, Some(o), None, None);
            }
        }
        for (j, &h) in hyps.iter().enumerate() {
            if !self.hyp_used[j] {
                self.num_false_positives += 1;
                log(MotEventKind::FalsePositive, None, Some(h), None);
            }
        }
        self.num_predictions += k as u64;
    }

    fn record_match(&mut self, object: i64, distance: f64, is_switch: bool) {
        if is_switch {
            self.num_switches += 1;
        } else {
            self.num_matches += 1;
        }
        self.matched_distances.push(distance);
        self.objects.entry(object).or_default().tracked();
    }

    fn count_identities(&mut self, objects: &[i64], hyps: &[i64], distances: &[f64]) {
        let k = hyps.len();
        for (i, &o) in objects.iter().enumerate() {
            if !objects[..i].contains(&o) {
                *self.object_frames.entry(o).or_default() += 1;
            }
            for (j, &h) in hyps.iter().enumerate() {
                if distances[i * k + j].is_finite() {
                    *self.pair_frames.entry((o, h)).or_default() += 1;
                }
            }
        }
        for (j, &h) in hyps.iter().enumerate() {
            if !hyps[..j].contains(&h) {
                *self.hyp_frames.entry(h).or_default() += 1;
            }
        }
    }

    /// Frames seen so far.
    pub fn num_frames(&self) -> u64 {
        self.frames
    }

    /// Distances of all matches and switches so far, in the order they happened.
    pub fn matched_distances(&self) -> &[f64] {
        &self.matched_distances
    }

    /// The metrics so far. `motp` is the mean matched distance, as py-motmetrics reports it.
    pub fn metrics(&self) -> MotMetrics {
        let num_objects: u64 = self.objects.values().map(|o| o.occurrences).sum();
        let num_detections = self.num_matches + self.num_switches;
        let ratio = |o: &ObjectHistory| o.tracked as f64 / o.occurrences as f64;
        let (idtp, idfp, idfn) = self.identity_counts(num_objects);
        MotMetrics {
            num_frames: self.frames,
            num_objects,
            num_predictions: self.num_predictions,
            num_unique_objects: self.objects.len() as u64,
            num_matches: self.num_matches,
            num_switches: self.num_switches,
            num_false_positives: self.num_false_positives,
            num_misses: self.num_misses,
            num_detections,
            num_fragmentations: self.objects.values().map(|o| o.fragmentations).sum(),
            num_transfer: self.num_transfer,
            num_ascend: self.num_ascend,
            num_migrate: self.num_migrate,
            mostly_tracked: self.objects.values().filter(|o| ratio(o) >= 0.8).count() as u64,
            partially_tracked: self.objects.values().filter(|o| (0.2..0.8).contains(&ratio(o))).count() as u64,
            mostly_lost: self.objects.values().filter(|o| ratio(o) < 0.2).count() as u64,
            idtp,
            idfp,
            idfn,
            ..MotMetrics::NO_RATIOS
        }
        .with_ratios(self.matched_distances.iter().sum())
    }

    /// IDTP, IDFP, IDFN from the global identity assignment: the bipartite matching of
    /// objects to hypotheses that maximises the frames in which paired ids are within the
    /// threshold (equivalently, py-motmetrics' min-cost assignment of FP + FN).
    fn identity_counts(&self, num_objects: u64) -> (f64, f64, f64) {
        let mut objects: Vec<i64> = self.object_frames.keys().copied().collect();
        let mut hyps: Vec<i64> = self.hyp_frames.keys().copied().collect();
        objects.sort_unstable();
        hyps.sort_unstable();
        let object_index: HashMap<i64, usize> = objects.iter().enumerate().map(|(i, &o)| (o, i)).collect();
        let hyp_index: HashMap<i64, usize> = hyps.iter().enumerate().map(|(j, &h)| (h, j)).collect();
        let (n, k) = (objects.len(), hyps.len());
        let mut shared = vec![0.0; n * k];
        for (&(o, h), &count) in &self.pair_frames {
            shared[object_index[&o] * k + hyp_index[&h]] = count as f64;
        }
        let best_shared: f64 = if n > 0 && k > 0 {
            let neg: Vec<f64> = shared.iter().map(|c| -c).collect();
            match_min_cost(n, k, &neg)
                .into_iter()
                .map(|(i, j)| shared[i * k + j])
                .sum()
        } else {
            0.0
        };
        let object_frames: u64 = self.object_frames.values().sum();
        let hyp_frames: u64 = self.hyp_frames.values().sum();
        let idfn = object_frames as f64 - best_shared;
        let idfp = hyp_frames as f64 - best_shared;
        (num_objects as f64 - idfn, idfp, idfn)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: f64 = f64::NAN;

    /// The py-motmetrics README walk-through (three frames, two objects, three hypotheses);
    /// expected values printed by py-motmetrics 1.4.0 itself.
    #[test]
    fn motmetrics_readme_example() {
        let mut acc = MotAccumulator::new();
        acc.update(&[1, 2], &[1, 2, 3], &[0.1, N, 0.3, 0.5, 0.2, 0.3]);
        acc.update(&[1, 2], &[1], &[0.2, 0.4]);
        acc.update(&[1, 2], &[1, 3], &[0.6, 0.2, 0.1, 0.6]);
        let m = acc.metrics();
        assert_eq!(
            (
                m.num_frames,
                m.num_matches,
                m.num_switches,
                m.num_false_positives,
                m.num_misses
            ),
            (3, 4, 1, 1, 1)
        );
        assert!((m.mota - (1.0 - 3.0 / 6.0)).abs() < 1e-12);
        // Frame 3 keeps 1-1 (0.6 is within the threshold) and switches 2 to 3.
        assert!((m.motp - (0.1 + 0.2 + 0.2 + 0.6 + 0.6) / 5.0).abs() < 1e-12);
        assert_eq!((m.idtp, m.idfp, m.idfn, m.num_fragmentations), (5.0, 1.0, 1.0, 1));
        assert!((m.idf1 - 5.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn a_miss_between_tracked_frames_is_one_fragmentation() {
        let mut acc = MotAccumulator::new();
        for d in [0.1, N, N, 0.1, N] {
            acc.update(&[7], &[3], &[d]);
        }
        let m = acc.metrics();
        assert_eq!((m.num_fragmentations, m.num_misses, m.num_false_positives), (1, 3, 3));
        assert_eq!((m.mostly_tracked, m.partially_tracked, m.mostly_lost), (0, 1, 0));
    }

    #[test]
    fn identity_switch_counts_once_and_idf1_follows_the_best_identity() {
        let mut acc = MotAccumulator::new();
        // Object 1 is followed by hypothesis 10 for three frames, then by 20 for one.
        for h in [10, 10, 10, 20] {
            acc.update(&[1], &[h], &[0.0]);
        }
        let m = acc.metrics();
        assert_eq!(m.num_switches, 1);
        assert_eq!((m.idtp, m.idfp, m.idfn), (3.0, 1.0, 1.0));
        assert!((m.idf1 - 0.75).abs() < 1e-12);
    }
}
