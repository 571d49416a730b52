//! Drawn frames into an MP4 by ffmpeg as a child process: raw RGB frames go down its stdin,
//! as the sequence reader takes raw frames from its stdout (shared/src/sequence/video.rs).

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use image::RgbImage;

/// The ffmpeg lines kept for error messages.
const TAIL_LINES: usize = 6;

/// The encoder a video is written with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoder {
    /// H.264 (libx264): small files every player reads.
    X264,
    /// ffmpeg's built-in MPEG-4 part 2, when ffmpeg was built without libx264.
    Mpeg4,
}

impl Encoder {
    fn args(self) -> &'static [&'static str] {
        match self {
            // A fixed thread count: the output does not depend on the machine's cores.
            Encoder::X264 => &["-c:v", "libx264", "-preset", "medium", "-crf", "23", "-threads", "4"],
            Encoder::Mpeg4 => &["-c:v", "mpeg4", "-q:v", "4", "-threads", "1"],
        }
    }
}

/// The encoder this machine's ffmpeg offers (libx264, else mpeg4), or why videos cannot be
/// written: ffmpeg missing from PATH, or built with neither encoder.
pub fn find_encoder() -> Result<Encoder, String> {
    let out = Command::new("ffmpeg")
        .args(["-hide_banner", "-nostdin", "-encoders"])
        .stdin(Stdio::null())
        .output();
    let out = match out {
        Ok(out) => out,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err("ffmpeg is not installed: not found on PATH (Debian: apt-get install ffmpeg)".into());
        }
        Err(e) => return Err(format!("cannot run ffmpeg: {e} (Debian: apt-get install ffmpeg)")),
    };
    let list = String::from_utf8_lossy(&out.stdout);
    let has = |name: &str| list.lines().any(|l| l.split_whitespace().nth(1) == Some(name));
    if has("libx264") {
        Ok(Encoder::X264)
    } else if has("mpeg4") {
        Ok(Encoder::Mpeg4)
    } else {
        Err("this ffmpeg has neither the libx264 nor the mpeg4 encoder (Debian's ffmpeg has both)".into())
    }
}

/// An MP4 being written: ffmpeg running, fed one frame at a time in order.
pub struct VideoWriter {
    path: PathBuf,
    size: (u32, u32),
    frames: usize,
    child: Child,
    stdin: Option<ChildStdin>,
    tail: Arc<Mutex<Vec<String>>>,
    reader: Option<JoinHandle<()>>,
}

impl VideoWriter {
    /// Starts ffmpeg writing `path` from `size` RGB frames at `fps`. Odd sizes are padded by a
    /// pixel (yuv420p needs even sides).
    pub fn create(path: &Path, size: (u32, u32), fps: f64, encoder: Encoder) -> anyhow::Result<VideoWriter> {
        let mut child = Command::new("ffmpeg")
            .args(["-hide_banner", "-nostdin", "-nostats", "-loglevel", "error", "-y"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24", "-s"])
            .arg(format!("{}x{}", size.0, size.1))
            .arg("-r")
            .arg(format!("{fps}"))
            .args(["-i", "-", "-an", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .args(encoder.args())
            .args(["-pix_fmt", "yuv420p", "-movflags", "+faststart", "-map_metadata", "-1"])
            .args(["-fflags", "+bitexact", "-flags:v", "+bitexact"])
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                anyhow::anyhow!(
                    "writing {}: cannot run ffmpeg ({e}; Debian: apt-get install ffmpeg)",
                    path.display()
                )
            })?;
        let stdin = child.stdin.take();
        let stderr = child.stderr.take().expect("piped stderr");
        let tail = Arc::new(Mutex::new(Vec::new()));
        let keep = tail.clone();
        let reader = std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if let Ok(mut t) = keep.lock() {
                    t.push(line);
                    let n = t.len();
                    if n > TAIL_LINES {
                        t.drain(..n - TAIL_LINES);
                    }
                }
            }
        });
        Ok(VideoWriter {
            path: path.into(),
            size,
            frames: 0,
            child,
            stdin,
            tail,
            reader: Some(reader),
        })
    }

    /// ffmpeg's last stderr lines, or a note that it printed none.
    fn tail(&mut self) -> String {
        if let Some(r) = self.reader.take() {
            let _ = r.join();
        }
        let lines = self.tail.lock().map(|t| t.join(" | ")).unwrap_or_default();
        if lines.is_empty() {
            "ffmpeg printed nothing".into()
        } else {
            lines
        }
    }

    /// The error of a failed ffmpeg, with its exit status and last lines.
    fn failed(&mut self, what: String) -> anyhow::Error {
        self.stdin.take();
        let status = self
            .child
            .wait()
            .map(|s| s.to_string())
            .unwrap_or_else(|e| e.to_string());
        let tail = self.tail();
        anyhow::anyhow!("writing {}: {what}; ffmpeg {status}: {tail}", self.path.display())
    }

    /// Sends the next frame; it must have the size the writer was created with.
    pub fn write(&mut self, frame: &RgbImage) -> anyhow::Result<()> {
        if frame.dimensions() != self.size {
            anyhow::bail!(
                "writing {}: frame {} is {}x{}, the video {}x{}",
                self.path.display(),
                self.frames + 1,
                frame.width(),
                frame.height(),
                self.size.0,
                self.size.1
            );
        }
        let stdin = self.stdin.as_mut().expect("open until finished");
        if let Err(e) = stdin.write_all(frame.as_raw()) {
            return Err(self.failed(format!("ffmpeg stopped reading at frame {} ({e})", self.frames + 1)));
        }
        self.frames += 1;
        Ok(())
    }

    /// Closes ffmpeg's input, waits for it and returns the file's size in bytes.
    pub fn finish(mut self) -> anyhow::Result<u64> {
        self.stdin.take();
        let status = self
            .child
            .wait()
            .map_err(|e| anyhow::anyhow!("writing {}: waiting for ffmpeg: {e}", self.path.display()))?;
        if !status.success() {
            let tail = self.tail();
            return Err(anyhow::anyhow!(
                "writing {}: ffmpeg {status}: {tail}",
                self.path.display()
            ));
        }
        let bytes = std::fs::metadata(&self.path)
            .map_err(|e| anyhow::anyhow!("writing {}: ffmpeg left no file ({e})", self.path.display()))?
            .len();
        Ok(bytes)
    }
}

impl Drop for VideoWriter {
    fn drop(&mut self) {
        // Unfinished (an error elsewhere): stop ffmpeg rather than leave it waiting.
        if self.stdin.take().is_some() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frames of a moving square, odd-sized to test the padding.
    fn frames(n: u32) -> Vec<RgbImage> {
        (0..n)
            .map(|i| {
                RgbImage::from_fn(65, 49, |x, y| {
                    let inside = x >= i * 4 && x < i * 4 + 16 && (10..26).contains(&y);
                    if inside {
                        image::Rgb([250, 200, 0])
                    } else {
                        image::Rgb([20, 40, 90])
                    }
                })
            })
            .collect()
    }

    /// This machine's encoder, or `None` (saying so) where ffmpeg is missing: CI installs it.
    fn encoder_or_skip() -> Option<Encoder> {
        find_encoder().map_err(|why| println!("skipped: {why}")).ok()
    }

    #[test]
    fn frames_become_an_mp4_ffmpeg_reads_back() {
        let Some(encoder) = encoder_or_skip() else { return };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("square.mp4");
        let mut w = VideoWriter::create(&path, (65, 49), 7.0, encoder).unwrap();
        for f in &frames(10) {
            w.write(f).unwrap();
        }
        let bytes = w.finish().unwrap();
        assert!(bytes > 500, "{bytes} bytes");
        let probe = Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args([
                "-show_entries",
                "stream=width,height,nb_read_frames,r_frame_rate,codec_name",
            ])
            .args(["-of", "csv=p=0"])
            .arg(&path)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&probe.stdout);
        let want = match encoder {
            Encoder::X264 => "h264,66,50,7/1,10",
            Encoder::Mpeg4 => "mpeg4,66,50,7/1,10",
        };
        assert_eq!(text.trim(), want, "{}", String::from_utf8_lossy(&probe.stderr));
    }

    #[test]
    fn a_frame_of_the_wrong_size_or_a_failing_ffmpeg_names_the_file() {
        let Some(encoder) = encoder_or_skip() else { return };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.mp4");
        let mut w = VideoWriter::create(&path, (64, 48), 7.0, encoder).unwrap();
        let e = w.write(&RgbImage::new(65, 49)).unwrap_err().to_string();
        assert!(e.contains("a.mp4") && e.contains("65x49"), "{e}");
        drop(w);
        // A folder that does not exist: ffmpeg fails and its own words are in the error.
        let path = dir.path().join("missing/b.mp4");
        let mut w = VideoWriter::create(&path, (64, 48), 7.0, encoder).unwrap();
        let frame = RgbImage::new(64, 48);
        let e = match (0..50).try_for_each(|_| w.write(&frame)) {
            Err(e) => e,
            Ok(()) => w.finish().unwrap_err(),
        }
        .to_string();
        assert!(e.contains("missing/b.mp4") && e.contains("No such file"), "{e}");
    }
}
