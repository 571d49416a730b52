//! The run's latency profile: per-stage work time and per-edge transport time from the
//! stages' timing records, end-to-end time from frame publication to fused track, as a table,
//! a JSON report and a Chrome trace-event file (Perfetto opens it).

use std::collections::BTreeMap;

use hdrhistogram::Histogram;
use serde::Serialize;

/// Percentiles of one distribution, microseconds.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Percentiles {
    pub count: u64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub mean_us: f64,
}

/// A histogram of nanosecond durations (1 ns to 1 h, 3 significant digits).
pub struct Durations(Histogram<u64>);

impl Default for Durations {
    fn default() -> Self {
        Durations(Histogram::new_with_bounds(1, 3_600_000_000_000, 3).expect("valid bounds"))
    }
}

impl Durations {
    pub fn record(&mut self, ns: u64) {
        self.0.saturating_record(ns.max(1));
    }

    pub fn percentiles(&self) -> Percentiles {
        let us = |ns: u64| ns as f64 / 1e3;
        Percentiles {
            count: self.0.len(),
            p50_us: us(self.0.value_at_quantile(0.5)),
            p90_us: us(self.0.value_at_quantile(0.9)),
            p99_us: us(self.0.value_at_quantile(0.99)),
            max_us: us(self.0.max()),
            mean_us: self.0.mean() / 1e3,
        }
    }
}

/// A stage instance as the report names it.
#[derive(Clone, Debug)]
pub struct InstanceInfo {
    pub name: String,
    pub view: Option<String>,
}

/// One slice of the trace.
struct Slice {
    tid: usize,
    frame: u32,
    start_ns: u64,
    end_ns: u64,
}

/// Everything measured during a run.
#[derive(Default)]
pub struct LatencyCollector {
    instances: Vec<InstanceInfo>,
    work: Vec<Durations>,
    frames: Vec<u64>,
    dropped: Vec<u64>,
    edges: BTreeMap<(String, usize), Durations>,
    /// Every message's (receiving stage, sent, received), to split edge time afterwards.
    arrivals: Vec<(usize, u64, u64)>,
    end_to_end: Durations,
    publish: Durations,
    slices: Vec<Slice>,
    origin_ns: u64,
}

#[derive(Serialize)]
pub struct StageLatency {
    pub stage: String,
    pub view: Option<String>,
    pub frames: u64,
    pub dropped: u64,
    pub work: Percentiles,
}

#[derive(Serialize)]
pub struct EdgeLatency {
    pub stream: String,
    pub to: String,
    pub latency: Percentiles,
}

/// Where a frame's time goes, summed over every stage and every edge, per frame (means).
/// A message's edge time is split in two: the time its receiver was busy working on other
/// frames (queued: pipelining, not transport) and the rest (in transit: notification,
/// wake-up, taking it off the queue).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PipelineOverhead {
    /// The stages' own work per frame, all stages, ms.
    pub work_ms_per_frame: f64,
    /// Messages' time between stages per frame, all edges, ms ...
    pub edges_ms_per_frame: f64,
    /// ... of which the receiver was busy with other frames ...
    pub queued_ms_per_frame: f64,
    /// ... and the rest, in transit.
    pub transit_ms_per_frame: f64,
    /// In-transit time as a share of the work.
    pub transit_share_of_work: f64,
}

/// The JSON latency report (`latency.json`).
#[derive(Serialize)]
pub struct LatencyReport {
    pub frames_published: u64,
    pub wall_s: f64,
    pub frames_per_s: f64,
    pub frames_dropped: u64,
    pub launcher_decode_publish: Percentiles,
    pub end_to_end: Option<Percentiles>,
    pub stages: Vec<StageLatency>,
    pub edges: Vec<EdgeLatency>,
    pub overhead: PipelineOverhead,
}

impl LatencyCollector {
    pub fn new(instances: Vec<InstanceInfo>, origin_ns: u64) -> Self {
        let n = instances.len();
        LatencyCollector {
            work: (0..n).map(|_| Durations::default()).collect(),
            frames: vec![0; n],
            dropped: vec![0; n],
            instances,
            origin_ns,
            ..Default::default()
        }
    }

    /// A stage's work on a frame.
    pub fn work(&mut self, stage: usize, frame: u32, start_ns: u64, end_ns: u64) {
        if let Some(h) = self.work.get_mut(stage) {
            h.record(end_ns.saturating_sub(start_ns));
            self.frames[stage] += 1;
            self.slices.push(Slice {
                tid: stage + 1,
                frame,
                start_ns,
                end_ns,
            });
        }
    }

    /// A message of `stream` (e.g. `frames[View_001]`) reaching `stage`.
    pub fn edge(&mut self, stream: String, stage: usize, sent_ns: u64, received_ns: u64) {
        self.arrivals.push((stage, sent_ns, received_ns));
        self.edges
            .entry((stream, stage))
            .or_default()
            .record(received_ns.saturating_sub(sent_ns));
    }

    /// A stage process's Finished record: its dropped inputs add to those of the instance's
    /// earlier processes (a restarted stage has several).
    pub fn finished(&mut self, stage: usize, dropped: u64) {
        self.lost(stage, dropped);
    }

    /// Frames a stage lost, counted as dropped by it (a crashed stage's unfinished frames).
    pub fn lost(&mut self, stage: usize, frames: u64) {
        if let Some(d) = self.dropped.get_mut(stage) {
            *d += frames;
        }
    }

    /// The launcher decoding and publishing a frame of all views.
    pub fn published(&mut self, frame: u32, start_ns: u64, end_ns: u64) {
        self.publish.record(end_ns.saturating_sub(start_ns));
        self.slices.push(Slice {
            tid: 0,
            frame,
            start_ns,
            end_ns,
        });
    }

    /// Fused tracks of a frame reaching the launcher, `source_ns` being when the frame was
    /// published.
    pub fn end_to_end(&mut self, source_ns: u64, received_ns: u64) {
        if source_ns > 0 {
            self.end_to_end.record(received_ns.saturating_sub(source_ns));
        }
    }

    pub fn report(&self, frames_published: u64, wall_s: f64) -> LatencyReport {
        let label = |i: usize| self.instances[i].name.clone();
        LatencyReport {
            frames_published,
            wall_s,
            frames_per_s: if wall_s > 0.0 {
                frames_published as f64 / wall_s
            } else {
                0.0
            },
            frames_dropped: self.dropped.iter().sum(),
            launcher_decode_publish: self.publish.percentiles(),
            end_to_end: (!self.end_to_end.0.is_empty()).then(|| self.end_to_end.percentiles()),
            stages: (0..self.instances.len())
                .map(|i| StageLatency {
                    stage: label(i),
                    view: self.instances[i].view.clone(),
                    frames: self.frames[i],
                    dropped: self.dropped[i],
                    work: self.work[i].percentiles(),
                })
                .collect(),
            edges: self
                .edges
                .iter()
                .map(|((stream, to), h)| EdgeLatency {
                    stream: stream.clone(),
                    to: label(*to),
                    latency: h.percentiles(),
                })
                .collect(),
            overhead: self.overhead(frames_published),
        }
    }

    /// Sums work and edge time over the run and splits edge time by the receivers' work
    /// slices (see [`PipelineOverhead`]).
    fn overhead(&self, frames: u64) -> PipelineOverhead {
        // Per stage, its work intervals sorted by start (a stage works on one frame at a time).
        let mut busy: Vec<Vec<(u64, u64)>> = vec![Vec::new(); self.instances.len()];
        let mut work_ns = 0u64;
        for s in self.slices.iter().filter(|s| s.tid > 0) {
            busy[s.tid - 1].push((s.start_ns, s.end_ns));
            work_ns += s.end_ns.saturating_sub(s.start_ns);
        }
        for b in &mut busy {
            b.sort_unstable();
        }
        let (mut edge_ns, mut queued_ns) = (0u64, 0u64);
        for &(stage, sent, received) in &self.arrivals {
            let received = received.max(sent);
            edge_ns += received - sent;
            let Some(b) = busy.get(stage) else { continue };
            let first = b.partition_point(|&(_, end)| end <= sent);
            queued_ns += b[first..]
                .iter()
                .take_while(|&&(start, _)| start < received)
                .map(|&(start, end)| end.min(received).saturating_sub(start.max(sent)))
                .sum::<u64>();
        }
        let per_frame = |ns: u64| ns as f64 / 1e6 / frames.max(1) as f64;
        let transit = edge_ns.saturating_sub(queued_ns);
        PipelineOverhead {
            work_ms_per_frame: per_frame(work_ns),
            edges_ms_per_frame: per_frame(edge_ns),
            queued_ms_per_frame: per_frame(queued_ns),
            transit_ms_per_frame: per_frame(transit),
            transit_share_of_work: if work_ns > 0 {
                transit as f64 / work_ns as f64
            } else {
                0.0
            },
        }
    }

    /// Chrome trace-event JSON: one track (thread) per stage instance plus the launcher, one
    /// complete ("X") slice per frame, times in microseconds from the run's start.
    pub fn trace(&self) -> serde_json::Value {
        let mut events =
            vec![serde_json::json!({"name": "process_name", "ph": "M", "pid": 1, "args": {"name": "crowdtrack run"}})];
        let mut names = vec!["launcher (decode + publish)".to_string()];
        names.extend(self.instances.iter().map(|i| i.name.clone()));
        for (tid, name) in names.iter().enumerate() {
            events.push(
                serde_json::json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": tid, "args": {"name": name}}),
            );
            events.push(serde_json::json!({"name": "thread_sort_index", "ph": "M", "pid": 1, "tid": tid, "args": {"sort_index": tid}}));
        }
        for s in &self.slices {
            events.push(serde_json::json!({
                "name": format!("frame {}", s.frame),
                "cat": "frame",
                "ph": "X",
                "pid": 1,
                "tid": s.tid,
                "ts": s.start_ns.saturating_sub(self.origin_ns) as f64 / 1e3,
                "dur": (s.end_ns.saturating_sub(s.start_ns)) as f64 / 1e3,
                "args": {"frame": s.frame},
            }));
        }
        serde_json::json!({"traceEvents": events, "displayTimeUnit": "ms"})
    }
}

/// The latency table printed at the end of a run.
pub fn table(report: &LatencyReport) -> comfy_table::Table {
    let mut t = comfy_table::Table::new();
    t.load_preset(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header(vec![
        "stage / edge",
        "frames",
        "dropped",
        "p50 us",
        "p90 us",
        "p99 us",
        "max us",
    ]);
    let row = |name: String, frames: String, dropped: String, p: &Percentiles| {
        vec![
            name,
            frames,
            dropped,
            format!("{:.0}", p.p50_us),
            format!("{:.0}", p.p90_us),
            format!("{:.0}", p.p99_us),
            format!("{:.0}", p.max_us),
        ]
    };
    t.add_row(row(
        "launcher decode + publish".into(),
        report.frames_published.to_string(),
        "-".into(),
        &report.launcher_decode_publish,
    ));
    for s in &report.stages {
        t.add_row(row(
            s.stage.clone(),
            s.frames.to_string(),
            s.dropped.to_string(),
            &s.work,
        ));
    }
    for e in &report.edges {
        t.add_row(row(
            format!("  {} -> {}", e.stream, e.to),
            e.latency.count.to_string(),
            "-".into(),
            &e.latency,
        ));
    }
    if let Some(p) = &report.end_to_end {
        t.add_row(row(
            "end to end (frame -> track)".into(),
            p.count.to_string(),
            "-".into(),
            p,
        ));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    fn collector() -> LatencyCollector {
        let stage = |name: &str| InstanceInfo {
            name: name.into(),
            view: None,
        };
        LatencyCollector::new(vec![stage("detector"), stage("tracker")], 0)
    }

    #[test]
    fn edge_time_while_the_receiver_works_on_another_frame_counts_as_queued() {
        let mut c = collector();
        // The tracker works on frame 1 over [100, 200] and on frame 2 over [260, 300] (ns x 1e3).
        c.work(1, 1, 100_000, 200_000);
        c.work(1, 2, 260_000, 300_000);
        c.work(0, 2, 90_000, 150_000);
        // Frame 2's detections leave at 150 and are taken at 250: 50 queued, 50 in transit.
        c.edge("detections".into(), 1, 150_000, 250_000);
        // A message that waits for nobody: all in transit.
        c.edge("detections".into(), 1, 400_000, 410_000);
        let o = c.report(2, 1.0).overhead;
        let ms = |ns: f64| ns / 1e6 / 2.0;
        assert!((o.work_ms_per_frame - ms(200_000.0)).abs() < 1e-12);
        assert!((o.edges_ms_per_frame - ms(110_000.0)).abs() < 1e-12);
        assert!((o.queued_ms_per_frame - ms(50_000.0)).abs() < 1e-12);
        assert!((o.transit_ms_per_frame - ms(60_000.0)).abs() < 1e-12);
        assert!((o.transit_share_of_work - 0.3).abs() < 1e-12);
    }
}
