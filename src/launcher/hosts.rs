//! Runs across hosts: from a pipeline with `[hosts]`, what one host's launcher runs (the
//! per-view stages of its cameras, the other stages placed on it, and a bridge), which views'
//! frames it publishes, and which streams its bridge sends to and receives from other hosts.

use std::collections::{BTreeMap, BTreeSet};

use anyhow::{Context, bail};
use crowdtrack_shared::transport::StreamKind;

use super::pipeline::{Pipeline, StageSpec};
use crate::bridge::{Incoming, Outgoing, StreamRef};

/// What one host of a run across hosts does.
#[derive(Clone, Debug, PartialEq)]
pub struct HostPlan {
    pub host: String,
    /// For each view of the run, whether its camera is on this host (its frames are read and
    /// published here, its per-view stages run here).
    pub local_views: Vec<bool>,
    /// Streams produced here that stages on other hosts read, and those hosts.
    pub send: Vec<Outgoing>,
    /// Streams produced elsewhere that stages here read.
    pub receive: Vec<Incoming>,
}

impl HostPlan {
    /// One line for the launcher's log: this host's views and what crosses.
    pub fn describe(&self, views: &[String]) -> String {
        let or_nothing = |items: Vec<String>| {
            if items.is_empty() {
                "nothing".to_string()
            } else {
                items.join(", ")
            }
        };
        format!(
            "host {}: views {}; sends {}; receives {}",
            self.host,
            views
                .iter()
                .zip(&self.local_views)
                .filter(|(_, l)| **l)
                .map(|(v, _)| v.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            or_nothing(
                self.send
                    .iter()
                    .map(|o| format!("{} to {}", o.stream, o.to.join(", ")))
                    .collect()
            ),
            or_nothing(
                self.receive
                    .iter()
                    .map(|i| format!("{} from {}", i.stream, i.from))
                    .collect()
            )
        )
    }
}

/// The session of a run across hosts when `--session` is not given: the pipeline file's name,
/// made a valid key chunk.
pub fn default_session(pipeline: &std::path::Path) -> String {
    pipeline
        .file_stem()
        .map(|s| {
            s.to_string_lossy()
                .replace(|c: char| !c.is_ascii_alphanumeric() && c != '-', "_")
        })
        .unwrap_or_else(|| "crowdtrack".into())
}

/// The streams a stage instance of `kinds` touches: per-view kinds for its view, or for every
/// view when the stage is not per view.
fn refs(kinds: &[StreamKind], view: Option<usize>, views: usize) -> Vec<StreamRef> {
    let mut out = Vec::new();
    for &kind in kinds {
        if kind.per_view() {
            match view {
                Some(v) => out.push(StreamRef {
                    kind,
                    view: Some(v as u16),
                }),
                None => out.extend((0..views).map(|v| StreamRef {
                    kind,
                    view: Some(v as u16),
                })),
            }
        } else {
            out.push(StreamRef { kind, view: None });
        }
    }
    out
}

/// Whether every launcher opens a reader of this stream (it does for tracks and detections):
/// a bridge publishing it here waits for that reader too.
fn launcher_reads(kind: StreamKind) -> bool {
    matches!(kind, StreamKind::Tracks | StreamKind::Detections)
}

/// `host`'s share of `pipeline` over `views`, and the pipeline it runs: the stages placed
/// there, plus a `bridge` stage (`crowdtrack bridge`) when streams cross to other hosts.
pub fn plan(pipeline: &Pipeline, views: &[String], host: &str, session: &str) -> anyhow::Result<(Pipeline, HostPlan)> {
    crate::bridge::check_chunk(session).context("--session")?;
    let file = pipeline.path.display();
    if pipeline.hosts.is_empty() {
        bail!("--host {host}: {file} has no [hosts] table");
    }
    let Some(me) = pipeline.hosts.iter().find(|h| h.name == host) else {
        bail!(
            "--host {host}: {file} has no host `{host}` (its hosts: {})",
            pipeline
                .hosts
                .iter()
                .map(|h| h.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
    };
    let view_host = views
        .iter()
        .map(|v| {
            pipeline
                .hosts
                .iter()
                .find(|h| h.views.contains(v))
                .map(|h| h.name.clone())
                .with_context(|| format!("{file}: view {v} of the run is on no host of [hosts]"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    // Every stage instance and its host.
    let mut instances = Vec::new();
    for s in &pipeline.stages {
        if s.per_view {
            for (v, h) in view_host.iter().enumerate() {
                instances.push((s, Some(v), h.clone()));
            }
        } else {
            let h = s.host.clone().context("checked when the file was read")?;
            instances.push((s, None, h));
        }
    }
    let mut producer: BTreeMap<StreamRef, (String, String)> = BTreeMap::new();
    for (v, h) in view_host.iter().enumerate() {
        producer.insert(
            StreamRef {
                kind: StreamKind::Frames,
                view: Some(v as u16),
            },
            (h.clone(), "the launcher".into()),
        );
    }
    for (s, view, h) in &instances {
        for r in refs(&s.outputs, *view, views.len()) {
            if let Some((other, by)) = producer.get(&r)
                && other != h
            {
                bail!(
                    "{file}: {r} is published on host {other} (by {by}) and on host {h} (by {})",
                    s.name
                );
            }
            producer.insert(r, (h.clone(), s.name.clone()));
        }
    }
    // Readers per stream: (host, stage) pairs, each stage instance once.
    let mut readers: BTreeMap<StreamRef, BTreeSet<(String, String)>> = BTreeMap::new();
    for (s, view, h) in &instances {
        for r in refs(&s.inputs, *view, views.len()) {
            readers.entry(r).or_default().insert((h.clone(), s.name.clone()));
        }
    }
    let mut send = Vec::new();
    let mut receive = Vec::new();
    for (r, list) in &readers {
        let Some((from, by)) = producer.get(r) else {
            continue;
        };
        if let Some((h, stage)) = list.iter().find(|(h, _)| h != from)
            && r.kind == StreamKind::Frames
        {
            bail!(
                "{file}: stage {stage} on host {h} reads {r}, but frames stay on their camera's host ({from}): run it there"
            );
        }
        if from == host {
            let to: BTreeSet<String> = list.iter().filter(|(h, _)| h != host).map(|(h, _)| h.clone()).collect();
            if !to.is_empty() {
                send.push(Outgoing {
                    stream: *r,
                    to: to.into_iter().collect(),
                });
            }
        }
        let here: Vec<&str> = list
            .iter()
            .filter(|(h, _)| h == host)
            .map(|(_, s)| s.as_str())
            .collect();
        if from != host && !here.is_empty() {
            // The bridge waits for a stream's readers once, at the start: a restarted reader
            // would miss what was forwarded while it was down.
            if let Some(s) = pipeline
                .stages
                .iter()
                .find(|s| here.contains(&s.name.as_str()) && s.max_restarts > 0)
            {
                bail!(
                    "{file}: stage {} reads {r} from host {from} (published there by {by}); a stage reading another host's stream cannot be restarted: remove its `restart`",
                    s.name
                );
            }
            receive.push(Incoming {
                stream: *r,
                from: from.clone(),
                subscribers: here.len() + usize::from(launcher_reads(r.kind)),
            });
        }
    }
    let mut local = pipeline.clone();
    local.stages.retain(|s| s.per_view || s.host.as_deref() == Some(host));
    if !send.is_empty() || !receive.is_empty() {
        // Each pair of hosts is joined once: the later name connects to the earlier.
        let connect: Vec<String> = pipeline
            .hosts
            .iter()
            .filter(|h| h.name.as_str() < host)
            .map(|h| h.endpoint.clone())
            .collect();
        let mut command = format!(
            "{{bin}} bridge {{common}} --session {session} --host {host} --listen {} --wait-s {:.0} --block-s {:.0} --out {{out}}",
            me.endpoint,
            (pipeline.ready_timeout_s * 0.9).max(1.0),
            pipeline.stall_timeout_s.max(1.0)
        );
        for (flag, items) in [
            ("--connect", connect),
            ("--send", send.iter().map(|o| o.to_string()).collect()),
            ("--receive", receive.iter().map(|i| i.to_string()).collect()),
        ] {
            if !items.is_empty() {
                command.push_str(&format!(" {flag} {}", items.join(",")));
            }
        }
        local.stages.push(StageSpec {
            name: "bridge".into(),
            command,
            per_view: false,
            skip_frames: false,
            nice: 0,
            outputs: Vec::new(),
            shadow: false,
            max_restarts: 0,
            inputs: send.iter().map(|o| o.stream.kind).collect(),
            host: Some(host.to_string()),
            gates: false,
        });
    }
    Ok((
        local,
        HostPlan {
            host: host.to_string(),
            local_views: view_host.iter().map(|h| h == host).collect(),
            send,
            receive,
        },
    ))
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    const TWO_HOSTS: &str = r#"
ready_timeout_s = 30

[hosts.cams]
endpoint = "tcp/10.10.0.1:7447"
views = ["V1", "V2"]

[hosts.fusion]
endpoint = "tcp/10.10.0.2:7447"
views = ["V3"]

[[stage]]
name = "detector"
per_view = true
command = "d {common}"
inputs = ["frames"]
outputs = ["detections", "confidence"]

[[stage]]
name = "tracker"
per_view = true
command = "t {common}"
inputs = ["frames", "detections", "confidence", "feedback"]
outputs = ["particles", "appearance"]

[[stage]]
name = "crowd-sim"
host = "fusion"
command = "c {common}"
inputs = ["tracks"]
outputs = ["samples"]

[[stage]]
name = "fuser"
host = "fusion"
command = "f {common}"
inputs = ["particles", "appearance", "samples"]
outputs = ["tracks", "feedback"]
"#;

    fn views() -> Vec<String> {
        ["V1", "V2", "V3"].map(String::from).to_vec()
    }

    #[test]
    fn cameras_keep_their_pixels_and_only_small_streams_cross() {
        let p = Pipeline::parse(TWO_HOSTS, Path::new("p.toml")).unwrap();
        let (cams, share) = plan(&p, &views(), "cams", "s1").unwrap();
        assert_eq!(share.local_views, vec![true, true, false]);
        let names: Vec<String> = share.send.iter().map(|o| o.to_string()).collect();
        assert_eq!(
            names,
            [
                "particles/0@fusion",
                "particles/1@fusion",
                "appearance/0@fusion",
                "appearance/1@fusion"
            ]
        );
        let got: Vec<String> = share.receive.iter().map(|i| i.to_string()).collect();
        assert_eq!(got, ["feedback/0@fusion=1", "feedback/1@fusion=1"]);
        let stages: Vec<&str> = cams.stages.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(stages, ["detector", "tracker", "bridge"]);
        let bridge = cams.stages.last().unwrap();
        assert!(!bridge.gates);
        assert!(
            bridge.command.contains("--listen tcp/10.10.0.1:7447"),
            "{}",
            bridge.command
        );
        assert!(
            !bridge.command.contains("--connect"),
            "cams sorts first: it only listens"
        );

        let (fusion, share) = plan(&p, &views(), "fusion", "s1").unwrap();
        assert_eq!(share.local_views, vec![false, false, true]);
        let names: Vec<String> = share.send.iter().map(|o| o.to_string()).collect();
        assert_eq!(names, ["feedback/0@cams", "feedback/1@cams"]);
        assert_eq!(share.receive.len(), 4);
        assert!(share.receive.iter().all(|i| i.from == "cams" && i.subscribers == 1));
        let stages: Vec<&str> = fusion.stages.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(stages, ["detector", "tracker", "crowd-sim", "fuser", "bridge"]);
        assert!(
            fusion
                .stages
                .last()
                .unwrap()
                .command
                .contains("--connect tcp/10.10.0.1:7447")
        );
    }

    #[test]
    fn bad_host_plans_are_named() {
        let p = Pipeline::parse(TWO_HOSTS, Path::new("p.toml")).unwrap();
        let e = plan(&p, &views(), "nope", "s").unwrap_err().to_string();
        assert!(e.contains("no host `nope`") && e.contains("cams, fusion"), "{e}");
        let e = plan(&p, &["V1".into(), "V4".into()], "cams", "s")
            .unwrap_err()
            .to_string();
        assert!(e.contains("view V4 of the run is on no host"), "{e}");
        // A tracker reading another host's frames would move pixels.
        let moved = TWO_HOSTS.replace(
            "inputs = [\"particles\", \"appearance\", \"samples\"]",
            "inputs = [\"particles\", \"appearance\", \"samples\", \"frames\"]",
        );
        let p = Pipeline::parse(&moved, Path::new("p.toml")).unwrap();
        let e = plan(&p, &views(), "fusion", "s").unwrap_err().to_string();
        assert!(e.contains("frames stay on their camera's host"), "{e}");
        for (text, says) in [
            (
                TWO_HOSTS.replace("host = \"fusion\"\ncommand = \"c", "command = \"c"),
                "say on which of [hosts]",
            ),
            (
                TWO_HOSTS.replace("host = \"fusion\"\ncommand = \"c", "host = \"x\"\ncommand = \"c"),
                "`x` is not in [hosts]",
            ),
            (
                TWO_HOSTS.replace("views = [\"V3\"]", "views = [\"V2\"]"),
                "also on host `cams`",
            ),
            (
                TWO_HOSTS.replace(
                    "per_view = true\ncommand = \"d",
                    "per_view = true\nhost = \"cams\"\ncommand = \"d",
                ),
                "runs on the host of its view",
            ),
        ] {
            let e = Pipeline::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
            assert!(e.contains(says), "{says}: {e}");
        }
        let restarted = TWO_HOSTS.replace(
            "name = \"tracker\"\nper_view = true",
            "name = \"tracker\"\nper_view = true\nrestart = \"on-failure\"",
        );
        let p = Pipeline::parse(&restarted, Path::new("p.toml")).unwrap();
        let e = plan(&p, &views(), "cams", "s").unwrap_err().to_string();
        assert!(e.contains("cannot be restarted"), "{e}");
        let no_hosts = "[[stage]]\nname = \"a\"\nhost = \"h\"\ncommand = \"x\"\n";
        let e = Pipeline::parse(no_hosts, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("no [hosts] table"), "{e}");
    }
}
