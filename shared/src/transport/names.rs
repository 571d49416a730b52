//! Run prefixes and service names: everything a run creates is named after its prefix, so two
//! runs (or two tests) never collide and a run's leftovers can be found and removed.

use iceoryx2::prelude::*;
use thiserror::Error;

use super::streams::StreamKind;

/// A run's prefix: 1-40 characters of `[a-z0-9_]`, starting with a letter. It prefixes every
/// iceoryx2 file of the run (`/dev/shm/<prefix>_...`, `/tmp/iceoryx2/.../<prefix>_...`) and
/// every service name.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct RunPrefix(String);

/// Why a string is not a run prefix.
#[derive(Debug, Error, PartialEq)]
#[error("run prefix `{0}` must be 1-40 characters of a-z, 0-9 and _, starting with a letter")]
pub struct RunPrefixError(pub String);

impl RunPrefix {
    /// Checks and wraps `prefix`.
    pub fn new(prefix: &str) -> Result<RunPrefix, RunPrefixError> {
        let ok = (1..=40).contains(&prefix.len())
            && prefix.starts_with(|c: char| c.is_ascii_lowercase())
            && prefix
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if ok {
            Ok(RunPrefix(prefix.to_string()))
        } else {
            Err(RunPrefixError(prefix.to_string()))
        }
    }

    /// A fresh prefix `ct_<pid>_<nanos>` for one run.
    pub fn unique() -> RunPrefix {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        RunPrefix(format!("ct_{}_{:x}", std::process::id(), nanos & 0xffff_ffff_ffff))
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The run id carried in every message header: a hash of the prefix (FNV-1a).
    pub fn run_id(&self) -> u64 {
        self.0.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
        })
    }

    /// The file-name prefix iceoryx2 uses for this run's files: `<prefix>_`.
    pub fn file_prefix(&self) -> String {
        format!("{}_", self.0)
    }
}

impl std::fmt::Display for RunPrefix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// `crowdtrack/<prefix>/<stream>[/<view>]`.
pub fn service_name(prefix: &RunPrefix, stream: StreamKind, view: Option<u16>) -> String {
    side_service_name(prefix, stream, view, Side::Main)
}

/// Which copy of a stream a service carries: the pipeline's own, or a shadow stage's outputs
/// (`crowdtrack run --shadow`), which nothing downstream reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Side {
    #[default]
    Main,
    Shadow,
}

/// `crowdtrack/<prefix>/<stream>[/<view>]`, or `crowdtrack/<prefix>/shadow/<stream>[/<view>]`.
pub fn side_service_name(prefix: &RunPrefix, stream: StreamKind, view: Option<u16>, side: Side) -> String {
    let side = match side {
        Side::Main => "",
        Side::Shadow => "shadow/",
    };
    match view {
        Some(v) => format!("crowdtrack/{}/{}{}/{}", prefix, side, stream.name(), v),
        None => format!("crowdtrack/{}/{}{}", prefix, side, stream.name()),
    }
}

/// The iceoryx2 configuration of a run: default settings, files prefixed with the run's prefix.
pub fn iceoryx_config(prefix: &RunPrefix) -> Config {
    let mut config = Config::default();
    config.global.prefix = FileName::new(prefix.file_prefix().as_bytes()).expect("run prefixes are valid file names");
    config
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_checked_and_unique() {
        assert!(RunPrefix::new("run_1").is_ok());
        assert!(RunPrefix::new("1run").is_err());
        assert!(RunPrefix::new("Run").is_err());
        assert!(RunPrefix::new("a/b").is_err());
        assert!(RunPrefix::new("").is_err());
        let (a, b) = (RunPrefix::unique(), RunPrefix::unique());
        assert_ne!(a, b);
        assert_ne!(a.run_id(), b.run_id());
        assert_eq!(
            service_name(&a, StreamKind::Frames, Some(2)),
            format!("crowdtrack/{a}/frames/2")
        );
        assert_eq!(
            service_name(&a, StreamKind::Tracks, None),
            format!("crowdtrack/{a}/tracks")
        );
        assert_eq!(
            side_service_name(&a, StreamKind::Detections, Some(1), Side::Shadow),
            format!("crowdtrack/{a}/shadow/detections/1")
        );
    }
}
