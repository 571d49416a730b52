//! Removing what a run leaves in /dev/shm and iceoryx2's folders. Every file of a run starts
//! with its prefix, so this never touches another run's files; runs whose launcher died are
//! found by their iceoryx2 nodes (all dead) and removed by `crowdtrack cleanup` or the next run.

use std::collections::BTreeMap;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use serde::Serialize;

use super::names::{RunPrefix, iceoryx_config};

/// iceoryx2's default root folder (node monitors, service descriptions, event sockets).
pub const ICEORYX_ROOT: &str = "/tmp/iceoryx2";

/// Whether an iceoryx2 file name is of run `prefix` exactly: `run`'s files are not `run_1`'s,
/// though both start with `run_`.
fn belongs_to(name: &str, prefix: &str) -> bool {
    let Some(rest) = name.strip_prefix(prefix).and_then(|r| r.strip_prefix('_')) else {
        return false;
    };
    match prefix_of(name) {
        Some(p) => p == prefix,
        // Names without an id (`<prefix>_node.details`): nothing between the prefix and the suffix.
        None => !rest.split('.').next().unwrap_or("").contains('_'),
    }
}

/// Files of the run `prefix` still present, in /dev/shm and under [`ICEORYX_ROOT`].
pub fn run_files(prefix: &RunPrefix) -> Vec<std::path::PathBuf> {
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
            } else if belongs_to(&e.file_name().to_string_lossy(), prefix.as_str()) {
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

/// Takes group and other permissions off every file of the run (iceoryx2 creates its
/// management segment world-writable); returns how many files were changed.
pub fn restrict_run_files(prefix: &RunPrefix) -> std::io::Result<usize> {
    let mut changed = 0;
    for path in run_files(prefix) {
        let meta = match std::fs::symlink_metadata(&path) {
            Ok(m) if m.file_type().is_file() => m,
            _ => continue,
        };
        let mode = meta.permissions().mode();
        if mode & 0o077 != 0 {
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode & 0o700))?;
            changed += 1;
        }
    }
    Ok(changed)
}

/// The run prefix in an iceoryx2 file name made with a crowdtrack prefix: what precedes
/// `_<40 hex digits>` (service hashes) or `_<digits>.<suffix>` (node, port and event ids).
fn prefix_of(name: &str) -> Option<&str> {
    let bytes = name.as_bytes();
    for (i, _) in name.match_indices('_') {
        let rest = &bytes[i + 1..];
        if rest.len() >= 40
            && rest[..40]
                .iter()
                .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase())
        {
            let end = rest.get(40).copied();
            if matches!(end, None | Some(b'_') | Some(b'.')) && i > 0 {
                return Some(&name[..i]);
            }
        }
    }
    let (stem, _suffix) = name.split_once('.')?;
    let (head, digits) = stem.rsplit_once('_')?;
    (!head.is_empty() && !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())).then_some(head)
}

/// What one run prefix has on this machine.
#[derive(Clone, Debug, Serialize)]
pub struct RunFiles {
    pub prefix: String,
    pub files: Vec<PathBuf>,
    pub bytes: u64,
    /// Its iceoryx2 nodes whose process is alive, and those whose process died.
    pub alive_nodes: usize,
    pub dead_nodes: usize,
    /// Seconds since its newest file was modified.
    pub idle_s: f64,
    /// Whether its services are crowdtrack's (`crowdtrack/<prefix>/...`) or its prefix is one
    /// `crowdtrack run` makes (`ct_<pid>_<hex>`): other iceoryx2 users' files are never touched.
    pub crowdtrack: bool,
}

/// What cleaning found for one prefix.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunState {
    /// A process of the run is alive: left alone.
    Live,
    /// Every node of the run is dead (or it has none and has been idle a while): removable.
    Dead,
    /// Nodeless and recently modified (a run starting): left alone this time.
    Recent,
    /// Not crowdtrack's (and more than a nodeless management segment): left alone.
    Foreign,
}

fn made_by_run_prefix_unique(prefix: &str) -> bool {
    let mut parts = prefix.split('_');
    parts.next() == Some("ct")
        && parts
            .next()
            .is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
        && parts
            .next()
            .is_some_and(|h| !h.is_empty() && h.bytes().all(|b| b.is_ascii_hexdigit()))
        && parts.next().is_none()
}

/// The run's iceoryx2 nodes: (alive, dead). A node not known to be dead counts as alive, and
/// so does the whole run when the node list cannot be read.
fn count_nodes(prefix: &RunPrefix) -> (usize, usize) {
    let (mut alive, mut dead) = (0, 0);
    let listed = Node::<ipc::Service>::list(&iceoryx_config(prefix), |state| {
        match state {
            NodeState::Dead(_) => dead += 1,
            _ => alive += 1,
        }
        CallbackProgression::Continue
    });
    if listed.is_err() {
        alive += 1;
    }
    (alive, dead)
}

/// Removes what the exited process `pid` left of its iceoryx2 node (its ports, so its
/// publishers' slots and subscribers' queues are free again), waiting up to `wait` for iceoryx2
/// to see the node dead. Whether no node of `pid` is left. Call it before reaping the process:
/// stages count a peer dead only once its pid is gone, so none sees this one die.
pub fn remove_node_of(node: &Node<ipc::Service>, pid: u32, wait: Duration) -> bool {
    let start = std::time::Instant::now();
    loop {
        let mut left = false;
        let listed = Node::<ipc::Service>::list(node.config(), |state| {
            let of_pid = |id: &iceoryx2::identifiers::UniqueNodeId| {
                id.pid::<ipc::Service>().is_ok_and(|p| p.value() as u32 == pid)
            };
            match state {
                NodeState::Dead(view) if of_pid(view.id()) => {
                    left = true;
                    let _ = view.blocking_remove_stale_resources(Duration::ZERO);
                }
                NodeState::Alive(view) if of_pid(view.id()) => left = true,
                _ => {}
            }
            CallbackProgression::Continue
        });
        if listed.is_ok() && !left {
            return true;
        }
        if start.elapsed() > wait {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Every run prefix with files in /dev/shm or under [`ICEORYX_ROOT`], with its nodes' states.
pub fn scan_runs() -> Vec<RunFiles> {
    let mut by_prefix: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    let mut visit = vec![PathBuf::from("/dev/shm"), PathBuf::from(ICEORYX_ROOT)];
    while let Some(dir) = visit.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                if dir != Path::new("/dev/shm") {
                    visit.push(path);
                }
                continue;
            }
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(p) = prefix_of(&name) {
                by_prefix.entry(p.to_string()).or_default().push(path);
            }
        }
    }
    let now = SystemTime::now();
    by_prefix
        .into_iter()
        .map(|(prefix, files)| {
            let (mut bytes, mut newest) = (0, SystemTime::UNIX_EPOCH);
            for f in &files {
                if let Ok(m) = std::fs::symlink_metadata(f) {
                    bytes += m.len();
                    newest = newest.max(m.modified().unwrap_or(SystemTime::UNIX_EPOCH));
                }
            }
            let mine = format!("service_name = \"crowdtrack/{prefix}/");
            let crowdtrack = made_by_run_prefix_unique(&prefix)
                || files.iter().any(|f| {
                    f.extension().is_some_and(|e| e == "service")
                        && std::fs::read_to_string(f).is_ok_and(|t| t.contains(&mine))
                });
            let (alive_nodes, dead_nodes) = match RunPrefix::new(&prefix) {
                Ok(p) => count_nodes(&p),
                Err(_) => (0, 0),
            };
            RunFiles {
                prefix,
                files,
                bytes,
                alive_nodes,
                dead_nodes,
                idle_s: now.duration_since(newest).unwrap_or_default().as_secs_f64(),
                crowdtrack,
            }
        })
        .collect()
}

impl RunFiles {
    /// Whether the run may be removed: crowdtrack's, no node alive, and either a dead node or
    /// idle for at least `min_idle` (a nodeless run may be one being set up).
    pub fn state(&self, min_idle: Duration) -> RunState {
        // All a run leaves when its stages outlive a killed launcher: they release its node, and
        // iceoryx2's per-prefix management segment (16 bytes, no node, no service) stays.
        let only_management = self.files.iter().all(|f| f.to_string_lossy().ends_with(".global_mgmt"));
        let stale_management = only_management && self.alive_nodes == 0;
        if !(self.crowdtrack || stale_management) {
            RunState::Foreign
        } else if self.alive_nodes > 0 {
            RunState::Live
        } else if self.dead_nodes > 0 || self.idle_s >= min_idle.as_secs_f64() {
            RunState::Dead
        } else {
            RunState::Recent
        }
    }
}

/// Removes a dead run's files: iceoryx2 first releases each dead node's ports and services,
/// then whatever is left goes. Returns how many files were removed.
pub fn remove_dead_run(run: &RunFiles) -> usize {
    let Ok(prefix) = RunPrefix::new(&run.prefix) else {
        return 0;
    };
    // A run may have started under the same prefix since the scan.
    if count_nodes(&prefix).0 > 0 {
        return 0;
    }
    let _ = Node::<ipc::Service>::list(&iceoryx_config(&prefix), |state| {
        if let NodeState::Dead(view) = state {
            let _ = view.try_remove_stale_resources();
        }
        CallbackProgression::Continue
    });
    let before = run.files.len();
    remove_run_files(&prefix);
    before - run_files(&prefix).len().min(before)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_prefixes_are_read_from_iceoryx2_file_names() {
        let hash = "9204dd183d1c4d8e1ff592a30766ffa6765aa8b5";
        for (name, prefix) in [
            (format!("ct_12_ab3f_{hash}_node.0_10_0.global_mgmt"), Some("ct_12_ab3f")),
            (
                format!("cttest_bench_5608_0_{hash}_1029966216193123573072071261654.data"),
                Some("cttest_bench_5608_0"),
            ),
            (
                format!("cttest_bench_5608_0_{hash}.service"),
                Some("cttest_bench_5608_0"),
            ),
            ("run_1_103507654689960583265750.node_monitor".into(), Some("run_1")),
            ("run_1_792281728650324629856431668694.event".into(), Some("run_1")),
            ("something_else".into(), None),
            ("no_digits_here.data".into(), None),
        ] {
            assert_eq!(prefix_of(&name), prefix, "{name}");
        }
        // `run`'s files are not `run_1`'s.
        assert!(belongs_to(&format!("run_{hash}_1.data"), "run"));
        assert!(!belongs_to(&format!("run_1_{hash}_1.data"), "run"));
        assert!(belongs_to("run_1_8812.node_monitor", "run_1"));
        assert!(!belongs_to("run_1_8812.node_monitor", "run"));
        assert!(belongs_to("run_node.details", "run"));
        assert!(!belongs_to("run_1_node.details", "run"));
        assert!(!belongs_to("runner_1.event", "run"));
        assert!(made_by_run_prefix_unique("ct_4411_1f2e3d"));
        assert!(!made_by_run_prefix_unique("ct_run"));
        assert!(!made_by_run_prefix_unique("iox2"));
    }
}
