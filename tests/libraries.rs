//! Every algorithm library builds without the pipeline's transport: iceoryx2 is a dependency
//! of the stage binaries only (their `stage` feature), never of the libraries.

/// `cargo tree` of `package`'s normal dependencies, with extra arguments.
fn tree(package: &str, extra: &[&str]) -> String {
    let out = std::process::Command::new(env!("CARGO"))
        .args([
            "tree",
            "--offline",
            "--locked",
            "-p",
            package,
            "-e",
            "normal",
            "--prefix",
            "none",
        ])
        .args(extra)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "{package}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn algorithm_libraries_do_not_depend_on_iceoryx2() {
    for package in [
        "crowdtrack-shared",
        "detector",
        "frame-tracker",
        "crowd-sim",
        "fuser",
        "synth",
    ] {
        let t = tree(package, &["--no-default-features"]);
        assert!(t.starts_with(package), "{t}");
        assert!(!t.contains("iceoryx2"), "{package} pulls in iceoryx2:\n{t}");
    }
    // The check can fail: with its stage feature a stage crate does pull iceoryx2 in.
    assert!(tree("fuser", &[]).contains("iceoryx2"));
}
