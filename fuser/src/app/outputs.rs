//! The fuser stage's files (`--out DIR`): the revised tracks and each view's fused boxes
//! (MOTChallenge), written as the revision releases them, and the links from view tracks to
//! pedestrians and the identity events, written live; write errors are kept and reported at
//! the end, naming the file.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;
use crowdtrack_shared::annotations::{GROUND_CSV_HEADER, write_ground_row};
use crowdtrack_shared::geometry::GroundPoint;
use fuser::{FrameOutput, RevisedFrame};

/// One output file.
struct Sink {
    file: BufWriter<File>,
    path: PathBuf,
}

impl Sink {
    fn create(path: PathBuf, header: Option<&str>) -> anyhow::Result<Sink> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let mut file = BufWriter::new(File::create(&path).with_context(|| format!("creating {}", path.display()))?);
        if let Some(h) = header {
            writeln!(file, "{h}").with_context(|| format!("writing {}", path.display()))?;
        }
        Ok(Sink { file, path })
    }
}

/// Every file the stage writes per frame.
pub struct Outputs {
    names: Vec<String>,
    fused: Vec<Sink>,
    tracks: Sink,
    links: Sink,
    events: Sink,
    error: Option<(std::io::Error, PathBuf)>,
}

impl Outputs {
    /// Creates DIR/views/<view>/fused.txt for every view, DIR/revised_tracks.csv,
    /// DIR/links.csv and DIR/identity_events.csv.
    pub fn create(dir: &Path, names: &[String]) -> anyhow::Result<Outputs> {
        Ok(Outputs {
            names: names.to_vec(),
            fused: names
                .iter()
                .map(|v| Sink::create(dir.join("views").join(v).join("fused.txt"), None))
                .collect::<anyhow::Result<_>>()?,
            tracks: Sink::create(dir.join("revised_tracks.csv"), Some(GROUND_CSV_HEADER))?,
            links: Sink::create(dir.join("links.csv"), Some("frame,pedestrian,view,track"))?,
            events: Sink::create(
                dir.join("identity_events.csv"),
                Some("frame,event,pedestrian,view,track,other"),
            )?,
            error: None,
        })
    }

    /// Writes a revised frame's tracks and boxes.
    pub fn write_revised(&mut self, out: &RevisedFrame) {
        let frame = out.frame;
        for t in &out.tracks {
            let line = write_ground_row(&mut self.tracks.file, frame, t.id.into(), GroundPoint::new(t.x, t.y));
            keep(&mut self.error, line, &self.tracks.path);
        }
        for (v, sink) in self.fused.iter_mut().enumerate() {
            for b in &out.boxes[v] {
                // Tracks and boxes come in pedestrian order, by id.
                let (wx, wy) = out
                    .tracks
                    .binary_search_by_key(&b.id, |t| t.id)
                    .map_or((-1.0, -1.0), |i| (out.tracks[i].x, out.tracks[i].y));
                let r = &b.bbox;
                let line = writeln!(
                    sink.file,
                    "{frame},{},{:.2},{:.2},{:.2},{:.2},1,{wx:.4},{wy:.4},0",
                    b.id, r.x, r.y, r.w, r.h
                );
                keep(&mut self.error, line, &sink.path);
            }
        }
    }

    /// Writes `frame`'s links and identity events (as they happened, not revised).
    pub fn write_live(&mut self, frame: u32, out: &FrameOutput) {
        let names = &self.names;
        for l in &out.links {
            let line = writeln!(
                self.links.file,
                "{frame},{},{},{}",
                l.pedestrian, names[l.view as usize], l.track_id
            );
            keep(&mut self.error, line, &self.links.path);
        }
        for e in &out.events {
            let kind = serde_json::to_value(e.kind).ok();
            let kind = kind.as_ref().and_then(|k| k.as_str()).unwrap_or("?");
            let view = e.view.map(|v| names[v as usize].as_str()).unwrap_or("");
            let track = e.track_id.map(|t| t.to_string()).unwrap_or_default();
            let other = e.other.map(|t| t.to_string()).unwrap_or_default();
            let line = writeln!(
                self.events.file,
                "{frame},{kind},{},{view},{track},{other}",
                e.pedestrian
            );
            keep(&mut self.error, line, &self.events.path);
        }
    }

    /// Flushes every file; the first write error, naming its file.
    pub fn finish(mut self) -> anyhow::Result<()> {
        for sink in self
            .fused
            .iter_mut()
            .chain([&mut self.tracks, &mut self.links, &mut self.events])
        {
            let flushed = sink.file.flush();
            keep(&mut self.error, flushed, &sink.path);
        }
        match self.error {
            Some((e, path)) => Err(anyhow::Error::new(e).context(format!("writing {}", path.display()))),
            None => Ok(()),
        }
    }
}

fn keep(error: &mut Option<(std::io::Error, PathBuf)>, r: std::io::Result<()>, path: &Path) {
    if let Err(e) = r {
        error.get_or_insert((e, path.to_path_buf()));
    }
}
