//! Every subcommand of every binary ends its `--help` with examples, nested ones included.

use std::path::PathBuf;
use std::process::Command;

/// The subcommands a `--help` lists under `Commands:` (without `help`).
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(String::from)
        .collect()
}

#[test]
fn every_subcommand_help_shows_examples() {
    let dir = PathBuf::from(env!("CARGO_BIN_EXE_crowdtrack"))
        .parent()
        .unwrap()
        .to_path_buf();
    let mut missing = Vec::new();
    let mut checked = 0;
    for bin in ["crowdtrack", "detector", "frame-tracker", "crowd-sim", "fuser"] {
        let exe = dir.join(bin);
        assert!(
            exe.exists(),
            "{} not built (cargo test --workspace builds it)",
            exe.display()
        );
        let mut todo = vec![Vec::<String>::new()];
        while let Some(path) = todo.pop() {
            let out = Command::new(&exe).args(&path).arg("--help").output().unwrap();
            let text = String::from_utf8_lossy(&out.stdout).into_owned();
            assert!(out.status.success(), "{bin} {path:?} --help failed");
            checked += 1;
            if !text.contains("Example") {
                missing.push(format!("{bin} {}", path.join(" ")));
            }
            for sub in subcommands(&text) {
                let mut next = path.clone();
                next.push(sub);
                todo.push(next);
            }
        }
    }
    assert!(checked > 30, "only {checked} help texts found");
    assert!(missing.is_empty(), "no examples in --help of: {}", missing.join(", "));
}
