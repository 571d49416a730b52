//! Plays the sequence into shared memory: paces frames at the requested rate, keeps at most
//! `max_in_flight` unfinished, skips frames in a live run when the pipeline is busy, decodes
//! each view's frame straight into a loaned sample, and judges a stall.

use std::time::{Duration, Instant};

use anyhow::{Context, anyhow};
use crowdtrack_shared::messages::{FrameHeader, NO_PIXELS, PixelFormat, Stamps, monotonic_ns};
use crowdtrack_shared::sequence::{FrameSource, SequenceManifest, VideoDecoder, VideoFrame, decode_frame_into};
use crowdtrack_shared::transport::{FramesStream, Outbox};
use iceoryx2::prelude::*;

use super::collector::Collector;
use super::latency::LatencyCollector;
use super::progress::Progress;
use super::setup::Setup;
use super::spacing::LiveSpacing;
use super::summary::{UnusableFrame, stage_fault};
use super::supervisor::Supervisor;

/// How frames are paced: at `fps` if given, as fast as the pipeline takes them otherwise;
/// `live` skips frames instead of waiting (see [`super::setup::RunOptions::live`]).
#[derive(Clone, Copy)]
pub(super) struct Pace {
    pub(super) fps: Option<f64>,
    pub(super) live: bool,
}

/// The frames' publishers and decoders, and what could not be decoded.
pub(super) struct Player<'a> {
    manifest: &'a SequenceManifest,
    views: &'a [String],
    sizes: &'a [(u32, u32)],
    local_views: &'a [bool],
    max_in_flight: usize,
    stall_timeout: Duration,
    frames: Vec<Outbox<FramesStream>>,
    /// Per view, its video decoder when the view is a video file.
    videos: Vec<Option<VideoDecoder>>,
    /// Frames the launcher could not decode and published without pixels: (view, frame, why).
    pub(super) unusable: Vec<UnusableFrame>,
    pub(super) frames_published: u64,
}

impl<'a> Player<'a> {
    /// Opens a frames publisher per view and a decoder per video view of this host.
    pub(super) fn open(node: &Node<ipc::Service>, setup: &'a Setup) -> anyhow::Result<Self> {
        let (manifest, views, sizes) = (&setup.manifest, &setup.views, &setup.sizes);
        let stall_timeout = Duration::from_secs_f64(setup.pipeline.stall_timeout_s);
        let frames = sizes
            .iter()
            .enumerate()
            .map(|(v, &(w, h))| {
                Outbox::<FramesStream>::open(
                    node,
                    &setup.prefix,
                    Some(v as u16),
                    w as usize * h as usize * 3,
                    false,
                    stall_timeout,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let videos = views
            .iter()
            .zip(&setup.local_views)
            .map(|(v, local)| match manifest.view(v).unwrap().source() {
                _ if !local => Ok(None),
                FrameSource::Video(path) => VideoDecoder::open(path)
                    .map(Some)
                    .with_context(|| format!("video of view {v}")),
                FrameSource::Folder { .. } => Ok(None),
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        Ok(Player {
            manifest,
            views,
            sizes,
            local_views: &setup.local_views,
            max_in_flight: setup.pipeline.max_in_flight,
            stall_timeout,
            frames,
            videos,
            unusable: Vec::new(),
            frames_published: 0,
        })
    }

    /// Publishes every frame, at most `max_in_flight` unfinished at a time, paced at `fps` if
    /// given; `live` skips frames instead of waiting (see [`RunOptions::live`]).
    pub(super) fn play(
        &mut self,
        pace: Pace,
        supervisor: &mut Supervisor,
        collector: &mut Collector<'_>,
        progress: &mut Progress,
    ) -> anyhow::Result<()> {
        let Pace { fps, live } = pace;
        let waitset = collector.waitset()?;
        let _g1 = waitset
            .attach_notification(collector.timing_listener())
            .map_err(|e| anyhow!("{e:?}"))?;
        let _g2 = waitset
            .attach_notification(collector.tracks_listener())
            .map_err(|e| anyhow!("{e:?}"))?;
        let total = progress.done.len();
        let bar = indicatif::ProgressBar::new(total as u64).with_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} playing {pos}/{len} frames [{bar:30}] {per_sec} eta {eta}",
            )
            .unwrap()
            .progress_chars("=> "),
        );
        progress.started = Instant::now();
        let mut last_progress = Instant::now();
        let mut spacing = LiveSpacing::default();
        loop {
            collector.drain(progress)?;
            supervisor.check_processes(collector, progress)?;
            let next = progress.next;
            while progress.oldest < next && progress.frame_complete(progress.oldest) {
                progress.oldest += 1;
                last_progress = Instant::now();
                bar.set_position(progress.oldest as u64);
            }
            let oldest = progress.oldest;
            let now_s = progress.started.elapsed().as_secs_f64();
            spacing.finished_before(oldest, now_s);
            let restarting = supervisor.restart_due(next - oldest, progress)?;
            // Waiting for a restarted stage to be ready is timed by ready_timeout_s; waiting
            // for the frames in flight before restarting it, by the stall timeout as always.
            if supervisor.respawning_since.is_some() {
                last_progress = Instant::now();
            }
            if oldest == total && progress.end_sent && progress.finished.iter().all(|f| *f) {
                bar.finish_and_clear();
                return Ok(());
            }
            let due = fps.is_none_or(|f| now_s * f >= next as f64);
            // Live, a frame also waits until the pipeline's recent time per frame has passed
            // since the last one, so that the frames played are evenly spaced.
            let room = next - oldest < self.max_in_flight && !restarting && (!live || spacing.spaced(now_s));
            if next < total && due && live {
                // A live camera keeps only its newest frame: frames that fell due while the
                // pipeline was full are skipped when a later one is due.
                let newest = fps.map_or(next, |f| (progress.started.elapsed().as_secs_f64() * f) as usize);
                let newest = newest.clamp(next, total - 1);
                if !room && newest > next {
                    progress.skip(next);
                    progress.next += 1;
                    continue;
                }
            }
            if next < total && room && due {
                self.publish(next, progress.first_frame, &mut collector.latency)?;
                spacing.admitted(next, now_s);
                progress.next += 1;
                continue;
            }
            if next == total && !progress.end_sent && !restarting {
                for f in &self.frames {
                    f.send_end(self.manifest.last_frame)?;
                }
                progress.end_sent = true;
            }
            if last_progress.elapsed() > self.stall_timeout {
                let waiting: Vec<&str> = if oldest < total {
                    progress
                        .instances
                        .iter()
                        .zip(&progress.done[oldest])
                        .filter(|(i, d)| i.gates && !**d)
                        .map(|(i, _)| i.name.as_str())
                        .collect()
                } else {
                    progress
                        .instances
                        .iter()
                        .zip(&progress.finished)
                        .filter(|(_, f)| !**f)
                        .map(|(i, _)| i.name.as_str())
                        .collect()
                };
                let what = if oldest < total {
                    format!("frame {}", progress.first_frame as usize + oldest)
                } else {
                    "the end of the stream".into()
                };
                return Err(stage_fault(
                    waiting.iter().map(|w| w.to_string()).collect(),
                    format!(
                        "stall: {} did not finish {what} within {:.0} s",
                        waiting.join(", "),
                        self.stall_timeout.as_secs_f64()
                    ),
                ));
            }
            collector.wait(&waitset)?;
        }
    }

    /// Decodes frame `index` of every view straight into a loaned shared-memory slice and sends it.
    fn publish(&mut self, index: usize, first_frame: u32, latency: &mut LatencyCollector) -> anyhow::Result<()> {
        let frame = first_frame + index as u32;
        let start = monotonic_ns();
        for (v, name) in self.views.iter().enumerate() {
            if !self.local_views[v] {
                continue;
            }
            let (w, h) = self.sizes[v];
            let decode_start = monotonic_ns();
            let stamps = Stamps {
                source_ns: start,
                work_start_ns: decode_start,
                ..Stamps::default()
            };
            let set = |hdr: &mut FrameHeader| {
                hdr.width = w;
                hdr.height = h;
                hdr.pixel_format = PixelFormat::Rgb8 as u32;
                hdr.stride = w * 3;
            };
            let unusable = match &mut self.videos[v] {
                None => {
                    let path = self.manifest.view(name).unwrap().frame_path(frame).unwrap();
                    self.frames[v]
                        .send_filled(frame, w as usize * h as usize * 3, stamps, |hdr, bytes| {
                            decode_frame_into(&path, w, h, bytes).map(|_| set(hdr))
                        })?
                        .err()
                        .map(|e| e.to_string())
                }
                Some(video) => {
                    // Sequence frame f is the video's frame f - 1.
                    let index = frame as u64 - 1;
                    let mut status = Ok(VideoFrame::Decoded);
                    let outcome =
                        self.frames[v].send_filled(frame, w as usize * h as usize * 3, stamps, |hdr, bytes| {
                            status = video.frame_into(index, bytes);
                            match &status {
                                Ok(VideoFrame::Decoded) => {
                                    set(hdr);
                                    Ok(())
                                }
                                _ => Err(()),
                            }
                        })?;
                    match (outcome, status) {
                        (Ok(()), _) => None,
                        (Err(()), Ok(VideoFrame::Damaged(why))) => Some(format!("damaged ({why})")),
                        (Err(()), Ok(VideoFrame::Missing(why))) => Some(format!("missing: {why}")),
                        (Err(()), Err(e)) => return Err(anyhow!(e).context(format!("view {name}, frame {frame}"))),
                        (Err(()), Ok(VideoFrame::Decoded)) => unreachable!("a decoded frame is sent"),
                    }
                }
            };
            if let Some(why) = unusable {
                // No pixels for this frame: every stage answers it empty and counts it dropped.
                eprintln!("view {name}, frame {frame}: {why}; published without pixels");
                self.frames[v].send(frame, 0, stamps, |hdr, _| {
                    hdr.pixel_format = NO_PIXELS;
                })?;
                self.unusable.push(UnusableFrame {
                    view: name.clone(),
                    frame,
                    reason: why,
                });
            }
        }
        latency.published(frame, start, monotonic_ns());
        self.frames_published += 1;
        Ok(())
    }
}
