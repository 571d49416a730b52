//! Where crowdtrack finds the reference data it never copies: `../shared` beside the repository.

use std::path::PathBuf;

/// The folder holding `data/` and `docs/`: `$CROWDTRACK_SHARED` if set, else `../shared`
/// relative to the workspace root (the layout CI and development machines use).
pub fn shared_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("CROWDTRACK_SHARED") {
        return PathBuf::from(dir);
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared")
}

/// A file or folder under `shared/data`, for example `pets2009/calibration/View_001.xml`.
pub fn shared_data(relative: &str) -> PathBuf {
    shared_dir().join("data").join(relative)
}

/// The crowdtrack download cache: `$CROWDTRACK_CACHE`, else `$XDG_CACHE_HOME/crowdtrack`,
/// else `~/.cache/crowdtrack` (where `scripts/get-pets2009-s2l1.sh` puts the S2.L1 frames).
pub fn cache_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("CROWDTRACK_CACHE") {
        return PathBuf::from(dir);
    }
    if let Some(dir) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(dir).join("crowdtrack");
    }
    let home = std::env::var_os("HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."));
    home.join(".cache/crowdtrack")
}

/// The manifest `scripts/get-pets2009-s2l1.sh` writes for the real S2.L1 View_001 frames.
pub fn pets2009_s2l1_manifest() -> PathBuf {
    cache_dir().join("pets2009-s2l1/sequence.toml")
}
