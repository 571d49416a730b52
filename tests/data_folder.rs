//! The repository carries what it needs: data/README.md lists every file of data/ with its
//! checksum, no tracked file points outside the repository for data, no program finds data
//! through the path it was compiled at, and every `data/...` path a `--help` shows exists.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The repository's tracked files (relative paths).
fn tracked_files() -> Vec<String> {
    let o = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(repo())
        .output()
        .expect("git runs (the tests run in a clone)");
    assert!(
        o.status.success(),
        "git ls-files: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o.stdout
        .split(|&b| b == 0)
        .filter(|p| !p.is_empty())
        .map(|p| String::from_utf8_lossy(p).into_owned())
        .collect()
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

#[test]
fn data_readme_lists_every_file_with_its_checksum() {
    let data = repo().join("data");
    let readme = std::fs::read_to_string(data.join("README.md")).unwrap();
    // Rows of the checksum table: | `relative/path` | `sha256` |
    let listed: BTreeMap<String, String> = readme
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(|c| c.trim().trim_matches('`')).collect();
            (cells.len() == 4 && cells[2].len() == 64 && cells[2].bytes().all(|b| b.is_ascii_hexdigit()))
                .then(|| (cells[1].to_string(), cells[2].to_string()))
        })
        .collect();
    let mut files = Vec::new();
    files_under(&data, &mut files);
    let mut problems = Vec::new();
    let mut seen = 0;
    for f in files {
        let rel = f.strip_prefix(&data).unwrap().to_string_lossy().into_owned();
        if rel == "README.md" {
            continue;
        }
        seen += 1;
        let digest = format!("{:x}", Sha256::digest(std::fs::read(&f).unwrap()));
        match listed.get(&rel) {
            None => problems.push(format!("data/{rel} is not in data/README.md's checksum table")),
            Some(sum) if *sum != digest => problems.push(format!("data/{rel}: SHA-256 {digest}, README says {sum}")),
            Some(_) => {}
        }
    }
    for rel in listed.keys() {
        if !data.join(rel).is_file() {
            problems.push(format!("data/README.md lists {rel}, which is not in data/"));
        }
    }
    assert!(seen >= 15, "only {seen} files in data/");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn nothing_tracked_points_outside_the_repository_or_at_the_build_path() {
    let beside = concat!("..", "/shared");
    let manifest_dir = concat!("env!(\"", "CARGO_MANIFEST_DIR", "\")");
    let mut problems = Vec::new();
    let files = tracked_files();
    assert!(files.len() > 100, "only {} tracked files", files.len());
    for rel in &files {
        let Ok(text) = std::fs::read_to_string(repo().join(rel)) else {
            continue; // binary files
        };
        for (i, line) in text.lines().enumerate() {
            if line.contains(beside) {
                problems.push(format!(
                    "{rel}:{}: names {beside}, which a user's clone does not have",
                    i + 1
                ));
            }
        }
        // Programs (not tests, benchmarks or examples) never derive a run-time path from where
        // their source was compiled: installed or moved binaries would break.
        let is_test =
            rel.starts_with("tests/") || ["/tests/", "/benches/", "/examples/"].iter().any(|d| rel.contains(d));
        if rel.ends_with(".rs") && !is_test && text.contains(manifest_dir) {
            problems.push(format!("{rel}: uses {manifest_dir} outside tests"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn data_paths_in_help_examples_exist() {
    let bins = PathBuf::from(env!("CARGO_BIN_EXE_crowdtrack"))
        .parent()
        .unwrap()
        .to_path_buf();
    let commands: [&[&str]; 9] = [
        &["crowdtrack"],
        &["crowdtrack", "eval"],
        &["crowdtrack", "ground-truth"],
        &["crowdtrack", "synth"],
        &["crowdtrack", "demo"],
        &["detector"],
        &["detector", "detect"],
        &["frame-tracker", "track"],
        &["crowd-sim"],
    ];
    let mut checked = 0;
    let mut missing = Vec::new();
    for cmd in commands {
        let o = Command::new(bins.join(cmd[0]))
            .args(&cmd[1..])
            .arg("--help")
            .output()
            .unwrap();
        let help = String::from_utf8_lossy(&o.stdout);
        for word in help.split(|c: char| c.is_whitespace() || c == ',' || c == '=') {
            let word = word.trim_matches(|c: char| "()`'\";".contains(c)).trim_end_matches('.');
            if let Some(rest) = word.strip_prefix("data/") {
                checked += 1;
                if !repo().join("data").join(rest).exists() {
                    missing.push(format!("{}: {word}", cmd.join(" ")));
                }
            }
        }
    }
    assert!(checked >= 8, "only {checked} data/ paths in the examples");
    assert!(
        missing.is_empty(),
        "examples name files the repository lacks:\n{}",
        missing.join("\n")
    );
}
