//! Removing what a run leaves in /dev/shm and iceoryx2's folders. Every file of a run starts
//! with its prefix, so this never touches another run's files.

use std::path::Path;

use super::names::RunPrefix;

/// iceoryx2's default root folder (node monitors, service descriptions, event sockets).
pub const ICEORYX_ROOT: &str = "/tmp/iceoryx2";

/// Files of the run `prefix` still present, in /dev/shm and under [`ICEORYX_ROOT`].
pub fn run_files(prefix: &RunPrefix) -> Vec<std::path::PathBuf> {
    let start = prefix.file_prefix();
    let mut found = Vec::new();
    let mut visit = vec![
        Path::new("/dev/shm").to_path_buf(),
        Path::new(ICEORYX_ROOT).to_path_buf(),
    ];
    while let Some(dir) = visit.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
            if is_dir && dir != Path::new("/dev/shm") {
                visit.push(path);
            } else if e.file_name().to_string_lossy().starts_with(&start) {
                found.push(path);
            }
        }
    }
    found
}

/// Removes the run's remaining files: after a clean run only iceoryx2's per-prefix
/// `global_mgmt` segment, after a crash whatever the dead stages left. Returns how many files
/// other than `global_mgmt` had to be removed (0 after a clean run). Empty per-node folders
/// left behind are removed too.
pub fn remove_run_files(prefix: &RunPrefix) -> usize {
    let mut unexpected = 0;
    for path in run_files(prefix) {
        if !path.to_string_lossy().ends_with("global_mgmt") {
            unexpected += 1;
        }
        let _ = std::fs::remove_file(&path);
        if let Some(parent) = path
            .parent()
            .filter(|p| p.parent() == Some(Path::new(ICEORYX_ROOT).join("nodes").as_path()))
        {
            let _ = std::fs::remove_dir(parent);
        }
    }
    unexpected
}
