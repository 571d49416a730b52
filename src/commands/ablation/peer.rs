//! An outside multi-view tracker measured in the ablation's own run (`--peer-command`): per seed
//! and frame step it gets the twin, the same HOG detections the pipelines saw (as person
//! boxes, one MOTChallenge file per view) and the frame rate, writes ground-plane tracks, and
//! is scored like every variant.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, bail};
use crowdtrack_shared::annotations::{TrackRow, read_tracks, write_mot_csv};
use crowdtrack_shared::sequence::SequenceManifest;

use crate::launcher::{describe_exit, file_tail};

/// What `{...}` in a peer command stands for.
pub const PLACEHOLDERS: &str = "{twin} (the twin's folder: sequence.toml, <view>/calibration.xml), \
{detections} (a folder of <view>.txt: the pipelines' HOG detections as person boxes, MOTChallenge \
rows), {fps} (the twin's frame rate) and {out} (the frame,id,x,y CSV in metres it must write)";

/// Where one peer run reads and writes.
pub struct PeerRun<'a> {
    pub twin_dir: &'a Path,
    pub manifest: &'a SequenceManifest,
    /// A finished pipeline run of the same twin: its `views/<view>/detections.txt` are the
    /// detections every variant shared.
    pub detections_of: &'a Path,
    /// The peer's own folder (detections/, tracks.csv, peer.log).
    pub dir: &'a Path,
}

/// Replaces each placeholder of `command` by its shell-quoted value; fails on an unknown one.
pub fn expand(command: &str, values: &[(&str, &str)]) -> anyhow::Result<String> {
    let mut out = String::with_capacity(command.len());
    let mut rest = command;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let Some(close) = rest[open..].find('}') else {
            bail!("--peer-command: unmatched `{{` in {command:?}");
        };
        let key = &rest[open + 1..open + close];
        let Some((_, value)) = values.iter().find(|(k, _)| *k == key) else {
            bail!("--peer-command: unknown placeholder {{{key}}} in {command:?}; known: {PLACEHOLDERS}");
        };
        out.push_str(&shlex::try_quote(value)?);
        rest = &rest[open + close + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Writes `to/<view>.txt` for every view: the run's HOG windows as the persons inside them
/// (what the frame trackers track, and what box trackers scored on tight boxes expect).
fn person_detections(run: &PeerRun, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for view in &run.manifest.views {
        let from = run.detections_of.join("views").join(&view.name).join("detections.txt");
        let (table, _) = read_tracks(&from).with_context(|| format!("reading the detections {}", from.display()))?;
        let rows: Vec<TrackRow> = table
            .rows()
            .iter()
            .map(|r| TrackRow {
                bbox: r.bbox.map(|b| b.person_in_hog_window()),
                ..r.clone()
            })
            .collect();
        let path = to.join(format!("{}.txt", view.name));
        let file = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        write_mot_csv(std::io::BufWriter::new(file), &rows).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// Runs `command` (through `sh -c`) on one twin; returns its tracks' path and its frames per
/// second (frames over its wall time, detections excluded: they are the pipelines').
pub fn run_peer(command: &str, run: &PeerRun) -> anyhow::Result<(PathBuf, f64)> {
    let detections = run.dir.join("detections");
    person_detections(run, &detections)?;
    let out = run.dir.join("tracks.csv");
    let _ = std::fs::remove_file(&out);
    let fps = format!("{}", run.manifest.fps);
    let (twin, dets, out_s) = (
        run.twin_dir.to_string_lossy(),
        detections.to_string_lossy(),
        out.to_string_lossy(),
    );
    let line = expand(
        command,
        &[
            ("twin", twin.as_ref()),
            ("detections", dets.as_ref()),
            ("fps", fps.as_str()),
            ("out", out_s.as_ref()),
        ],
    )?;
    let log = run.dir.join("peer.log");
    let log_file = std::fs::File::create(&log).with_context(|| format!("creating {}", log.display()))?;
    let start = Instant::now();
    let status = Command::new("sh")
        .arg("-c")
        .arg(&line)
        .stdin(std::process::Stdio::null())
        .stdout(log_file.try_clone()?)
        .stderr(log_file)
        .status()
        .with_context(|| format!("starting the peer: sh -c {line:?}"))?;
    let wall = start.elapsed().as_secs_f64();
    if !status.success() {
        bail!(
            "the peer failed ({}): {line}\n{}\n(whole log: {})",
            describe_exit(&status),
            file_tail(&log, 5),
            log.display()
        );
    }
    if !out.exists() {
        bail!(
            "the peer exited without writing {} ({line}; log: {})",
            out.display(),
            log.display()
        );
    }
    Ok((out, run.manifest.last_frame as f64 / wall.max(1e-9)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_are_replaced_quoted_and_unknown_ones_refused() {
        let values = [("twin", "/a b/twin"), ("out", "/o.csv"), ("fps", "2.3333333333333335")];
        assert_eq!(
            expand("peer {twin} {out} --fps {fps}", &values).unwrap(),
            "peer '/a b/twin' /o.csv --fps 2.3333333333333335"
        );
        let e = expand("peer {twn}", &values).unwrap_err().to_string();
        assert!(e.contains("{twn}") && e.contains("{detections}"), "{e}");
        assert!(expand("peer {twin", &values).is_err());
    }
}
