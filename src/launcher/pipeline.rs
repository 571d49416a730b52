//! The pipeline file: which sequence to play, which views, and the command line of every stage.
//!
//! ```toml
//! sequence = "sequence.toml"        # relative to this file; optional with --sequence
//! views = ["View_001", "View_002"]  # optional: default every view of the sequence
//! max_in_flight = 2                 # frames published ahead of the slowest stage
//! ready_timeout_s = 20              # stages must report ready within this
//! stall_timeout_s = 30              # a frame not finished by every stage within this is a stall
//!
//! [[stage]]
//! name = "detector"
//! per_view = true                   # one process per view
//! command = "{bin} stage replay-detector {common}"
//! skip_frames = false               # may this stage miss frames under load? (default false)
//! nice = 0                          # run this many steps nicer than the launcher, as nice -n (-20 to 19; below 0 needs privilege)
//! outputs = ["detections", "confidence"]  # the streams it publishes: `--replay` can stand in for it
//! restart = "on-failure"            # restart it when it crashes ("never", the default, fails the run)
//! max_restarts = 3                  # restarts allowed per instance (0-100; default 3)
//! inputs = ["frames"]               # the streams it reads (needed to run across hosts)
//! host = "fusion"                   # with [hosts]: where a stage that is not per view runs
//!
//! [hosts.cams]                      # optional: the run spans hosts (crowdtrack run --host)
//! endpoint = "tcp/10.10.0.1:7447"   # where this host's bridge listens (Zenoh)
//! views = ["View_001", "View_002"]  # its cameras: their per-view stages run there
//! ```
//!
//! Placeholders in `command`: see [`super::command_line`].

use std::path::{Path, PathBuf};

use crowdtrack_shared::sequence::line_column;
use crowdtrack_shared::transport::{Side, StreamKind};
use serde::Deserialize;
use thiserror::Error;

/// Why a pipeline file cannot be used; names file, line and field.
#[derive(Debug, Error)]
pub enum PipelineError {
    #[error("{path}: cannot read pipeline file")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        path: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{path}: {field}: {message}")]
    Invalid {
        path: PathBuf,
        field: String,
        message: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PipelineToml {
    #[serde(default)]
    sequence: Option<PathBuf>,
    #[serde(default)]
    views: Option<Vec<String>>,
    #[serde(default = "default_in_flight")]
    max_in_flight: usize,
    #[serde(default = "default_ready_timeout")]
    ready_timeout_s: f64,
    #[serde(default = "default_stall_timeout")]
    stall_timeout_s: f64,
    #[serde(default)]
    stage: Vec<StageToml>,
    #[serde(default)]
    hosts: std::collections::BTreeMap<String, HostToml>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HostToml {
    endpoint: String,
    #[serde(default)]
    views: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StageToml {
    name: String,
    command: String,
    #[serde(default)]
    per_view: bool,
    #[serde(default)]
    skip_frames: bool,
    #[serde(default)]
    nice: i32,
    #[serde(default)]
    outputs: Vec<String>,
    #[serde(default)]
    restart: RestartToml,
    #[serde(default = "default_max_restarts")]
    max_restarts: u32,
    #[serde(default)]
    inputs: Vec<String>,
    #[serde(default)]
    host: Option<String>,
}

#[derive(Debug, Default, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum RestartToml {
    #[default]
    Never,
    OnFailure,
}

fn default_max_restarts() -> u32 {
    3
}

/// The most restarts a pipeline file may allow one stage instance.
pub const MAX_RESTARTS: u32 = 100;

/// The most frames a pipeline may have in flight.
pub const MAX_IN_FLIGHT: usize = 64;
/// The longest ready or stall timeout, seconds (an hour).
pub const MAX_TIMEOUT_S: f64 = 3600.0;
/// The most `[[stage]]` entries of a pipeline.
pub const MAX_STAGES: usize = 64;

fn default_in_flight() -> usize {
    2
}
fn default_ready_timeout() -> f64 {
    20.0
}
fn default_stall_timeout() -> f64 {
    30.0
}

/// One stage as written in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct StageSpec {
    pub name: String,
    pub command: String,
    pub per_view: bool,
    pub skip_frames: bool,
    /// How many steps nicer than the launcher the stage's processes run (as `nice -n`;
    /// inherited by all their threads): a throughput stage at a higher value yields its core
    /// to the short stages downstream.
    pub nice: i32,
    /// The streams the stage publishes, if declared: a recording holding all of them can
    /// replace the stage (`crowdtrack run --replay`).
    pub outputs: Vec<StreamKind>,
    /// A shadow stage (`crowdtrack run --shadow`): it publishes on the shadow services.
    pub shadow: bool,
    /// Restarts allowed per instance after a crash (`restart = "on-failure"`); 0: a crash
    /// fails the run. Meant for stateless stages (detectors): a restarted stage starts afresh.
    pub max_restarts: u32,
    /// The streams it reads, if declared: which streams must cross between hosts.
    pub inputs: Vec<StreamKind>,
    /// With [hosts]: the host a stage that is not per view runs on (per-view stages run on
    /// the host of their view).
    pub host: Option<String>,
    /// Whether a frame waits for this stage before it counts as finished (false for the bridge,
    /// which only carries other stages' messages).
    pub gates: bool,
}

impl StageSpec {
    /// The services it publishes on: the shadow ones for a shadow stage.
    pub fn side(&self) -> Side {
        if self.shadow { Side::Shadow } else { Side::Main }
    }
}

/// A checked pipeline file.
#[derive(Clone, Debug, PartialEq)]
pub struct Pipeline {
    pub path: PathBuf,
    /// The sequence manifest; `None` when the file leaves it to `--sequence`.
    pub sequence: Option<PathBuf>,
    pub views: Option<Vec<String>>,
    pub max_in_flight: usize,
    pub ready_timeout_s: f64,
    pub stall_timeout_s: f64,
    pub stages: Vec<StageSpec>,
    /// The hosts a run spans (`[hosts.NAME]`), by name; empty for a run on one host.
    pub hosts: Vec<HostSpec>,
}

/// One host of a run across hosts.
#[derive(Clone, Debug, PartialEq)]
pub struct HostSpec {
    pub name: String,
    /// The Zenoh endpoint its bridge listens on (`tcp/ADDRESS:PORT`).
    pub endpoint: String,
    /// The views whose cameras it holds: their per-view stages and frames are there.
    pub views: Vec<String>,
}

impl Pipeline {
    pub fn load(path: &Path) -> Result<Pipeline, PipelineError> {
        let text = std::fs::read_to_string(path).map_err(|source| PipelineError::Io {
            path: path.into(),
            source,
        })?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Pipeline, PipelineError> {
        let raw: PipelineToml = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| line_column(text, s.start)).unwrap_or((0, 0));
            PipelineError::Syntax {
                path: path.into(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        let invalid = |field: String, message: String| PipelineError::Invalid {
            path: path.into(),
            field,
            message,
        };
        if !(1..=MAX_IN_FLIGHT).contains(&raw.max_in_flight) {
            return Err(invalid(
                "max_in_flight".into(),
                format!(
                    "{} is not 1 to {MAX_IN_FLIGHT} (each frame in flight holds a frame per view per consumer in shared memory)",
                    raw.max_in_flight
                ),
            ));
        }
        for (field, v) in [
            ("ready_timeout_s", raw.ready_timeout_s),
            ("stall_timeout_s", raw.stall_timeout_s),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= MAX_TIMEOUT_S) {
                return Err(invalid(
                    field.into(),
                    format!("{v} is not a number of seconds in (0, {MAX_TIMEOUT_S}]"),
                ));
            }
        }
        if raw.stage.len() > MAX_STAGES {
            return Err(invalid(
                "stage".into(),
                format!("{} stages: at most {MAX_STAGES}", raw.stage.len()),
            ));
        }
        if raw.stage.is_empty() {
            return Err(invalid(
                "stage".into(),
                "a pipeline needs at least one [[stage]]".into(),
            ));
        }
        for (i, s) in raw.stage.iter().enumerate() {
            if s.name.is_empty()
                || !s
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            {
                return Err(invalid(
                    format!("stage[{i}].name"),
                    format!("`{}` must be letters, digits, - or _", s.name),
                ));
            }
            if raw.stage[..i].iter().any(|o| o.name == s.name) {
                return Err(invalid(
                    format!("stage[{i}].name"),
                    format!("`{}` is used twice", s.name),
                ));
            }
            if !(-20..=19).contains(&s.nice) {
                return Err(invalid(
                    format!("stage[{i}].nice"),
                    format!("{} is not within -20 to 19", s.nice),
                ));
            }
            for o in &s.outputs {
                if !StreamKind::ALL
                    .iter()
                    .any(|k| k.name() == o && !matches!(k, StreamKind::Frames | StreamKind::Timing))
                {
                    return Err(invalid(
                        format!("stage[{i}].outputs"),
                        format!(
                            "`{o}` is not a stage's output stream (detections, confidence, particles, appearance, feedback, samples, tracks)"
                        ),
                    ));
                }
            }
            if s.max_restarts > MAX_RESTARTS {
                return Err(invalid(
                    format!("stage[{i}].max_restarts"),
                    format!("{} is more than {MAX_RESTARTS}", s.max_restarts),
                ));
            }
            if s.restart == RestartToml::OnFailure && s.outputs.is_empty() {
                return Err(invalid(
                    format!("stage[{i}].restart"),
                    "a restarted stage's lost frames are answered empty on its declared `outputs`: declare them".into(),
                ));
            }
            for o in &s.inputs {
                if !StreamKind::ALL
                    .iter()
                    .any(|k| k.name() == o && *k != StreamKind::Timing)
                {
                    return Err(invalid(
                        format!("stage[{i}].inputs"),
                        format!(
                            "`{o}` is not a stream (frames, detections, confidence, particles, appearance, feedback, samples, tracks)"
                        ),
                    ));
                }
            }
            if !raw.hosts.is_empty() && s.inputs.is_empty() {
                return Err(invalid(
                    format!("stage[{i}].inputs"),
                    format!(
                        "a run across hosts needs each stage's `inputs` and `outputs` (to know which streams cross): `{}` declares no inputs",
                        s.name
                    ),
                ));
            }
            match (&s.host, raw.hosts.is_empty(), s.per_view) {
                (Some(h), false, false) if raw.hosts.contains_key(h) => {}
                (Some(h), false, false) => {
                    return Err(invalid(
                        format!("stage[{i}].host"),
                        format!(
                            "`{h}` is not in [hosts] ({})",
                            raw.hosts.keys().cloned().collect::<Vec<_>>().join(", ")
                        ),
                    ));
                }
                (Some(_), true, _) => {
                    return Err(invalid(
                        format!("stage[{i}].host"),
                        "the file has no [hosts] table to name a host from".into(),
                    ));
                }
                (Some(_), false, true) => {
                    return Err(invalid(
                        format!("stage[{i}].host"),
                        "a per-view stage runs on the host of its view ([hosts.NAME] views); remove `host`".into(),
                    ));
                }
                (None, false, false) => {
                    return Err(invalid(
                        format!("stage[{i}].host"),
                        format!("`{}` is not per view: say on which of [hosts] it runs", s.name),
                    ));
                }
                (None, _, _) => {}
            }
            if shlex::split(&s.command).is_none_or(|w| w.is_empty()) {
                return Err(invalid(
                    format!("stage[{i}].command"),
                    "empty or unbalanced quotes".into(),
                ));
            }
        }
        let mut hosts = Vec::new();
        for (name, h) in &raw.hosts {
            let field = format!("hosts.{name}");
            crate::bridge::check_chunk(name).map_err(|e| invalid(field.clone(), e.to_string()))?;
            if h.endpoint.trim().is_empty() {
                return Err(invalid(format!("{field}.endpoint"), "empty".into()));
            }
            for v in &h.views {
                if let Some((other, _)) = raw.hosts.iter().find(|(o, oh)| *o < name && oh.views.contains(v)) {
                    return Err(invalid(
                        format!("{field}.views"),
                        format!("`{v}` is also on host `{other}`: a camera is on one host"),
                    ));
                }
            }
            hosts.push(HostSpec {
                name: name.clone(),
                endpoint: h.endpoint.trim().to_string(),
                views: h.views.clone(),
            });
        }
        let stream_kinds = |names: &[String]| -> Vec<StreamKind> {
            names
                .iter()
                .filter_map(|o| StreamKind::ALL.into_iter().find(|k| k.name() == o))
                .collect()
        };
        let base = path.parent().unwrap_or(Path::new("."));
        Ok(Pipeline {
            path: path.into(),
            sequence: raw.sequence.map(|s| base.join(s)),
            views: raw.views,
            max_in_flight: raw.max_in_flight,
            ready_timeout_s: raw.ready_timeout_s,
            stall_timeout_s: raw.stall_timeout_s,
            stages: raw
                .stage
                .into_iter()
                .map(|s| StageSpec {
                    name: s.name,
                    command: s.command,
                    per_view: s.per_view,
                    skip_frames: s.skip_frames,
                    nice: s.nice,
                    outputs: stream_kinds(&s.outputs),
                    inputs: stream_kinds(&s.inputs),
                    host: s.host,
                    gates: true,
                    shadow: false,
                    max_restarts: match s.restart {
                        RestartToml::Never => 0,
                        RestartToml::OnFailure => s.max_restarts,
                    },
                })
                .collect(),
            hosts,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
sequence = "seq/sequence.toml"
max_in_flight = 3

[[stage]]
name = "detector"
per_view = true
command = "{bin} stage replay-detector {common} --detections '{pipeline_dir}/d e.csv'"
"#;

    #[test]
    fn parses_the_sequence_and_stages() {
        let p = Pipeline::parse(GOOD, Path::new("/p/pipe.toml")).unwrap();
        assert_eq!(p.sequence, Some(PathBuf::from("/p/seq/sequence.toml")));
        assert_eq!(p.stages.len(), 1);
        assert!(p.stages[0].per_view && p.stages[0].command.contains("{pipeline_dir}/d e.csv"));
    }

    #[test]
    fn a_stage_niceness_is_read_and_checked() {
        let two = format!("{GOOD}\n[[stage]]\nname = \"fuser\"\ncommand = \"{{bin}} stage feet-average {{common}}\"\n");
        let p = Pipeline::parse(
            &two.replacen("[[stage]]\n", "[[stage]]\nnice = 5\n", 1),
            Path::new("/p/pipe.toml"),
        )
        .unwrap();
        assert_eq!((p.stages[0].nice, p.stages[1].nice), (5, 0));
        let e = Pipeline::parse(
            &GOOD.replacen("[[stage]]\n", "[[stage]]\nnice = 25\n", 1),
            Path::new("/p/pipe.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("stage[0].nice") && e.contains("25"), "{e}");
    }

    #[test]
    fn a_restart_policy_is_read_and_checked() {
        let with = |lines: &str| {
            Pipeline::parse(
                &GOOD.replacen("[[stage]]\n", &format!("[[stage]]\n{lines}\n"), 1),
                Path::new("p.toml"),
            )
        };
        assert_eq!(with("").unwrap().stages[0].max_restarts, 0);
        let p = with("restart = \"on-failure\"\noutputs = [\"detections\"]").unwrap();
        assert_eq!(p.stages[0].max_restarts, 3);
        let p = with("restart = \"on-failure\"\nmax_restarts = 7\noutputs = [\"detections\"]").unwrap();
        assert_eq!(p.stages[0].max_restarts, 7);
        // A limit without the policy restarts nothing.
        assert_eq!(with("max_restarts = 7").unwrap().stages[0].max_restarts, 0);
        let e = with("restart = \"on-failure\"").unwrap_err().to_string();
        assert!(e.contains("stage[0].restart") && e.contains("outputs"), "{e}");
        let e = with("restart = \"always\"").unwrap_err().to_string();
        assert!(e.contains("p.toml:") && e.contains("always"), "{e}");
        let e = with("restart = \"on-failure\"\nmax_restarts = 1000\noutputs = [\"detections\"]")
            .unwrap_err()
            .to_string();
        assert!(e.contains("stage[0].max_restarts: 1000 is more than 100"), "{e}");
    }

    #[test]
    fn counts_and_times_have_bounds() {
        for (from, to, named) in [
            (
                "max_in_flight = 3",
                "max_in_flight = 10000000",
                "max_in_flight: 10000000 is not 1 to 64",
            ),
            (
                "max_in_flight = 3",
                "max_in_flight = 0",
                "max_in_flight: 0 is not 1 to 64",
            ),
        ] {
            let e = Pipeline::parse(&GOOD.replace(from, to), Path::new("p.toml"))
                .unwrap_err()
                .to_string();
            assert!(e.contains(named), "{e}");
        }
        let e = Pipeline::parse(&format!("stall_timeout_s = 1e9\n{GOOD}"), Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("stall_timeout_s: 1000000000 is not a number of seconds in (0, 3600]"),
            "{e}"
        );
    }

    #[test]
    fn stage_outputs_are_read_and_checked() {
        let p = Pipeline::parse(
            &GOOD.replacen(
                "[[stage]]\n",
                "[[stage]]\noutputs = [\"detections\", \"confidence\"]\n",
                1,
            ),
            Path::new("/p/pipe.toml"),
        )
        .unwrap();
        assert_eq!(
            p.stages[0].outputs,
            vec![StreamKind::Detections, StreamKind::Confidence]
        );
        for bad in ["boxes", "frames", "timing"] {
            let e = Pipeline::parse(
                &GOOD.replacen("[[stage]]\n", &format!("[[stage]]\noutputs = [\"{bad}\"]\n"), 1),
                Path::new("/p/pipe.toml"),
            )
            .unwrap_err()
            .to_string();
            assert!(e.contains("stage[0].outputs") && e.contains(&format!("`{bad}`")), "{e}");
        }
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = Pipeline::parse(
            &GOOD.replace("max_in_flight = 3", "max_in_flight = \"x\""),
            Path::new("p.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("p.toml:3:"), "{e}");
        let e = Pipeline::parse(&GOOD.replace("per_view", "per_vew"), Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("p.toml:7:") && e.contains("per_vew"), "{e}");
        let e = Pipeline::parse(
            &GOOD.replace("name = \"detector\"", "name = \"a b\""),
            Path::new("p.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("p.toml: stage[0].name"), "{e}");
    }

    #[test]
    fn damaged_pipeline_files_are_refused_by_name() {
        let original = crate::launcher::builtin::MULTIVIEW.as_bytes();
        let dir = tempfile::tempdir().unwrap();
        let n = crowdtrack_shared::mutate::cases(1500);
        let s = crowdtrack_shared::mutate::survive(dir.path(), "multiview.toml", original, n, 1, |p| {
            Pipeline::load(p).map(|_| ()).map_err(|e| e.to_string())
        })
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(s.refused > n / 2, "{s:?}");
    }
}
