//! Frames of a video file, decoded by ffmpeg as a child process into caller buffers.
//!
//! ffmpeg decodes the first video stream on one thread (so its log follows the frame order),
//! converts to packed RGB8 and writes raw frames to a pipe; its `showinfo` filter logs each
//! frame's timestamp on stderr, which a reader thread parses. A frame is numbered by its
//! timestamp (`round(pts_time x frame rate)`, from 0; frame `k` of the video is sequence frame
//! `k + 1`), so a frame the decoder drops leaves a gap that is reported as missing rather than
//! shifting every later frame. Decoder errors logged before a frame (a corrupt packet: "ac-tex
//! damaged", "ignoring overflow", ...) mark that frame damaged: the caller reports it and
//! publishes no pixels for it.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};

use thiserror::Error;

/// Why a video cannot be read; names the file.
#[derive(Debug, Error)]
pub enum VideoError {
    #[error("{path}: cannot run {program} (is ffmpeg installed? Debian: apt-get install ffmpeg): {source}")]
    Spawn {
        path: PathBuf,
        program: &'static str,
        source: std::io::Error,
    },
    #[error("{path}: not a readable video: {message}")]
    Probe { path: PathBuf, message: String },
    #[error("{path}: ffmpeg stopped mid-frame {frame} ({message})")]
    Read { path: PathBuf, frame: u64, message: String },
}

/// What became of one requested frame.
#[derive(Clone, Debug, PartialEq)]
pub enum VideoFrame {
    /// Decoded cleanly into the buffer.
    Decoded,
    /// Decoded, but the decoder reported errors on it (its messages): the pixels are concealed
    /// guesses and must not be used.
    Damaged(String),
    /// The video has no frame with this number (dropped by the decoder, or past its end).
    Missing(String),
}

enum Event {
    /// One output frame: its timestamp and the decoder errors logged since the previous one.
    Frame { pts_time: f64, errors: Vec<String> },
}

/// An open video: ffmpeg running, frames read on demand and in order.
pub struct VideoDecoder {
    path: PathBuf,
    width: u32,
    height: u32,
    rate: f64,
    child: Child,
    stdout: ChildStdout,
    events: Receiver<Event>,
    /// A frame whose header has been taken but whose bytes are not read yet.
    pending: Option<(u64, Vec<String>)>,
    /// The last frame number the video produced.
    last: Option<u64>,
    /// Where frames before the requested one are read to and dropped (allocated once).
    skipped: Vec<u8>,
    tail: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

/// Size and frame rate of a video's first video stream, by ffprobe.
pub fn probe(path: &Path) -> Result<(u32, u32, f64), VideoError> {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=width,height,r_frame_rate", "-of", "csv=p=0"])
        .arg(path)
        .output()
        .map_err(|source| VideoError::Spawn {
            path: path.into(),
            program: "ffprobe",
            source,
        })?;
    let text = String::from_utf8_lossy(&out.stdout);
    let probe_err = |message: String| VideoError::Probe {
        path: path.into(),
        message,
    };
    if !out.status.success() {
        return Err(probe_err(String::from_utf8_lossy(&out.stderr).trim().to_string()));
    }
    let fields: Vec<&str> = text.trim().split(',').collect();
    let [w, h, rate] = fields[..] else {
        return Err(probe_err(format!("no video stream (ffprobe said `{}`)", text.trim())));
    };
    let (w, h): (u32, u32) = match (w.parse(), h.parse()) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 && w <= 16384 && h <= 16384 => (w, h),
        _ => return Err(probe_err(format!("frame size {w}x{h} is not 1-16384 pixels a side"))),
    };
    let rate = match rate.split_once('/') {
        Some((n, d)) => n.parse::<f64>().ok().zip(d.parse::<f64>().ok()).map(|(n, d)| n / d),
        None => rate.parse().ok(),
    }
    .filter(|r| r.is_finite() && *r > 0.0)
    .ok_or_else(|| probe_err(format!("frame rate `{rate}` is not a positive rate")))?;
    Ok((w, h, rate))
}

/// The `pts_time` of a showinfo frame line, if it is one.
fn showinfo_pts_time(line: &str) -> Option<f64> {
    if !line.contains("Parsed_showinfo") {
        return None;
    }
    let rest = &line[line.find(" n:")?..];
    let t = rest.split_whitespace().find_map(|w| w.strip_prefix("pts_time:"))?;
    t.parse().ok()
}

/// Whether a log line (ffmpeg's `-loglevel level+info` form) reports a decoding error.
fn is_error(line: &str) -> bool {
    ["[error]", "[fatal]", "[panic]"].iter().any(|l| line.contains(l))
}

/// The decoder's errors on one frame in a line: how many, and the first two distinct ones
/// without ffmpeg's `[codec @ 0x...] [error]` prefix (`codec: message`).
fn summarise(errors: &[String]) -> String {
    let mut distinct: Vec<String> = Vec::new();
    for e in errors {
        let codec = e
            .strip_prefix('[')
            .and_then(|r| r.split_once(" @ "))
            .map_or("", |(c, _)| c);
        let message = e.rsplit_once("] ").map_or(e.as_str(), |(_, m)| m).trim();
        let line = if codec.is_empty() {
            message.to_string()
        } else {
            format!("{codec}: {message}")
        };
        if !distinct.contains(&line) {
            distinct.push(line);
        }
    }
    let shown: Vec<&str> = distinct.iter().take(2).map(String::as_str).collect();
    format!(
        "{} decoder error{}: {}{}",
        errors.len(),
        if errors.len() == 1 { "" } else { "s" },
        shown.join("; "),
        if distinct.len() > 2 { "; ..." } else { "" }
    )
}

impl VideoDecoder {
    /// Probes `path` and starts decoding it.
    pub fn open(path: &Path) -> Result<VideoDecoder, VideoError> {
        let (width, height, rate) = probe(path)?;
        let mut child = Command::new("ffmpeg")
            .args([
                "-nostdin",
                "-hide_banner",
                "-nostats",
                "-loglevel",
                "level+info",
                "-threads",
                "1",
                "-i",
            ])
            .arg(path)
            .args(["-map", "0:v:0", "-vf", "showinfo", "-fps_mode", "passthrough"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| VideoError::Spawn {
                path: path.into(),
                program: "ffmpeg",
                source,
            })?;
        let stdout = child.stdout.take().expect("piped stdout");
        let stderr = child.stderr.take().expect("piped stderr");
        let (tx, events) = channel();
        let tail = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let keep = tail.clone();
        std::thread::spawn(move || {
            let mut errors = Vec::new();
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if let Some(pts_time) = showinfo_pts_time(&line) {
                    let event = Event::Frame {
                        pts_time,
                        errors: std::mem::take(&mut errors),
                    };
                    if tx.send(event).is_err() {
                        break;
                    }
                } else if is_error(&line) {
                    errors.push(line.clone());
                }
                if !line.contains("Parsed_showinfo")
                    && let Ok(mut t) = keep.lock()
                {
                    t.push(line);
                    let n = t.len();
                    if n > 8 {
                        t.drain(..n - 8);
                    }
                }
            }
        });
        Ok(VideoDecoder {
            path: path.into(),
            width,
            height,
            rate,
            child,
            stdout,
            events,
            pending: None,
            last: None,
            skipped: Vec::new(),
            tail,
        })
    }

    pub fn dimensions(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Frames per second the video's timestamps count in.
    pub fn rate(&self) -> f64 {
        self.rate
    }

    fn frame_bytes(&self) -> usize {
        self.width as usize * self.height as usize * 3
    }

    fn read_into(&mut self, index: u64, out: Option<&mut [u8]>) -> Result<(), VideoError> {
        let read = match out {
            Some(buf) => self.stdout.read_exact(buf),
            None => {
                self.skipped.resize(self.frame_bytes(), 0);
                self.stdout.read_exact(&mut self.skipped)
            }
        };
        read.map_err(|e| VideoError::Read {
            path: self.path.clone(),
            frame: index,
            message: format!("{e}; its last lines: {}", self.log_tail()),
        })
    }

    /// ffmpeg's last log lines (for error messages).
    pub fn log_tail(&self) -> String {
        self.tail.lock().map(|t| t.join(" | ")).unwrap_or_default()
    }

    /// Decodes video frame `index` (from 0; frames must be asked for in increasing order)
    /// into `out`, which holds `width x height x 3` bytes; earlier frames are skipped.
    pub fn frame_into(&mut self, index: u64, out: &mut [u8]) -> Result<VideoFrame, VideoError> {
        assert_eq!(out.len(), self.frame_bytes(), "frame buffer size");
        loop {
            let (at, errors) = match self.pending.take() {
                Some(p) => p,
                None => match self.events.recv() {
                    Ok(Event::Frame { pts_time, errors }) => ((pts_time * self.rate).round().max(0.0) as u64, errors),
                    Err(_) => {
                        return Ok(VideoFrame::Missing(match self.last {
                            Some(l) => format!("the video ends at its frame {l}"),
                            None => format!("ffmpeg decoded no frame ({})", self.log_tail()),
                        }));
                    }
                },
            };
            if at < index || self.last.is_some_and(|l| at <= l) {
                self.read_into(at, None)?;
                self.last = Some(self.last.map_or(at, |l| l.max(at)));
                continue;
            }
            if at > index {
                self.pending = Some((at, errors));
                return Ok(VideoFrame::Missing(format!(
                    "the decoder produced no frame with this timestamp (the next is frame {at})"
                )));
            }
            self.read_into(at, Some(out))?;
            self.last = Some(at);
            return Ok(if errors.is_empty() {
                VideoFrame::Decoded
            } else {
                VideoFrame::Damaged(summarise(&errors))
            });
        }
    }
}

impl Drop for VideoDecoder {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn showinfo_lines_give_timestamps_and_errors_are_told_apart() {
        let frame = "[Parsed_showinfo_0 @ 0x5] [info] n:  12 pts:     12 pts_time:1.2     pos: 3 fmt:yuv420p";
        assert_eq!(showinfo_pts_time(frame), Some(1.2));
        assert_eq!(
            showinfo_pts_time("[Parsed_showinfo_0 @ 0x5] [info] config in time_base: 1/10, frame_rate: 10/1"),
            None
        );
        assert_eq!(showinfo_pts_time("[info] frame= 3 fps=0.0"), None);
        assert!(is_error("[msmpeg4 @ 0x56] [error] ignoring overflow at 39 12"));
        assert!(!is_error("[info]   Stream #0:0: Video: msmpeg4v3"));
        let errors = [
            "[msmpeg4 @ 0x56] [error] ignoring overflow at 39 12".to_string(),
            "[msmpeg4 @ 0x56] [error] ignoring overflow at 39 12".to_string(),
            "[msmpeg4 @ 0x56] [error] ac-tex damaged at 22 17".to_string(),
        ];
        assert_eq!(
            summarise(&errors),
            "3 decoder errors: msmpeg4: ignoring overflow at 39 12; msmpeg4: ac-tex damaged at 22 17"
        );
    }
}
