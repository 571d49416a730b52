//! Where crowdtrack finds the files it does not embed, and how to say where to get one that is
//! missing. Defaults need nothing here (they are built in: [`crate::builtin`]); the reference
//! files of the repository's `data/` folder are read from `$CROWDTRACK_DATA` by the tests,
//! benchmarks and examples, and downloads (the S2.L1 frames) live in a cache.

use std::path::{Path, PathBuf};

use thiserror::Error;

/// The variable that names a copy of the repository's `data/` folder. The repository's
/// `.cargo/config.toml` sets it for what cargo runs (tests, benchmarks, examples).
pub const DATA_VAR: &str = "CROWDTRACK_DATA";

/// Why a reference file could not be found.
#[derive(Debug, Error)]
pub enum DataError {
    #[error(
        "data/{relative}: {DATA_VAR} is not set; point it at the data/ folder of crowdtrack's repository (cargo sets it for tests, benchmarks and examples run in a clone)"
    )]
    NotSet { relative: String },
    #[error(
        "{path} (data/{relative} under {DATA_VAR}={dir}): no such file; data/README.md of crowdtrack's repository lists the files that folder holds"
    )]
    Missing {
        path: PathBuf,
        relative: String,
        dir: PathBuf,
    },
}

/// A file or folder of the data folder `$CROWDTRACK_DATA` names, for example
/// `pets2009/calibration/View_001.xml`, checked to exist.
pub fn data_file(relative: &str) -> Result<PathBuf, DataError> {
    let dir = std::env::var_os(DATA_VAR)
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .ok_or_else(|| DataError::NotSet {
            relative: relative.to_string(),
        })?;
    let path = dir.join(relative);
    if path.exists() {
        Ok(path)
    } else {
        Err(DataError::Missing {
            path,
            relative: relative.to_string(),
            dir,
        })
    }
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

/// Folders of the repository's `data/` folder, by what they hold.
const DATA_FOLDERS: [(&str, &str); 3] = [
    (
        "pets2009/",
        "PETS 2009's calibrations, annotations and MOT ground truth",
    ),
    ("motmetrics/", "py-motmetrics' TUD cases"),
    (
        "opencv/",
        "OpenCV's default people model, which the detector has built in (omit --model)",
    ),
];

/// How to get `path` when reading it failed with `error` because it is missing: `"; <how>"`
/// for files crowdtrack ships or fetches, empty otherwise. Errors naming a file append it.
pub fn how_to_get(path: &Path, error: &std::io::Error) -> String {
    if error.kind() != std::io::ErrorKind::NotFound {
        return String::new();
    }
    how_to_get_missing(path)
}

/// [`how_to_get`] for a file known to be missing.
fn how_to_get_missing(path: &Path) -> String {
    let text = path.to_string_lossy();
    if text.contains("pets2009-s2l1/") {
        return "; the real S2.L1 frames and their manifest are fetched by scripts/get-pets2009-s2l1.sh in crowdtrack's repository (it prints the manifest's path)".into();
    }
    if text.ends_with("vtest.avi") {
        return "; scripts/get-pets2009-s2l1.sh in crowdtrack's repository fetches vtest.avi (PETS 2009 S2.L1 View_001) into the cache".into();
    }
    for (folder, holds) in DATA_FOLDERS {
        if let Some(at) = text.find(&format!("data/{folder}")) {
            return format!(
                "; {} is in the data/ folder of crowdtrack's repository, with {holds}: run from the clone's root or give the path to the clone's copy",
                &text[at..]
            );
        }
    }
    String::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_files_of_the_data_folder_say_where_they_are() {
        let missing = std::io::Error::from(std::io::ErrorKind::NotFound);
        let denied = std::io::Error::from(std::io::ErrorKind::PermissionDenied);
        let calibration = Path::new("/somewhere/data/pets2009/calibration/View_001.xml");
        let hint = how_to_get(calibration, &missing);
        assert!(hint.contains("data/pets2009/calibration/View_001.xml"), "{hint}");
        assert!(hint.contains("repository"), "{hint}");
        assert_eq!(how_to_get(calibration, &denied), "");
        let hint = how_to_get(
            Path::new("/home/u/.cache/crowdtrack/pets2009-s2l1/sequence.toml"),
            &missing,
        );
        assert!(hint.contains("scripts/get-pets2009-s2l1.sh"), "{hint}");
        assert_eq!(how_to_get(Path::new("my/own/calibration.xml"), &missing), "");
    }
}
